"""The import direction of the package (docs/ARCHITECTURE.md, "Layers"), read from the source.

core <- adjusters / formulations / qp / validation <- control <- plants <- studies <- figures / commands / cli.
A module may import its own layer and the layers below it, never one above (at module level or
inside a function: both are read here). The deprecated 0.1 names are the only exception, listed.
"""

from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1] / "src" / "zmpmpc"

#: the second component of a module name -> its layer; anything else under zmpmpc is core (0)
LAYER = {
    "adjusters": 1, "formulations": 1, "qp": 1, "validation": 1,
    "control": 2,
    "plants": 3,
    "studies": 4,
    "figures": 5, "commands": 5, "cli": 5,
}
#: (importing module, imported module): the deprecated re-exports of 0.1 names (CHANGELOG.md)
ALLOWED = {("zmpmpc.control.config", "zmpmpc.plants.hrp2")}


def layer(module: str) -> int:
    parts = module.split(".")
    return LAYER.get(parts[1], 0) if len(parts) > 1 else 0


def imports() -> list[tuple[str, str, int]]:
    out = []
    for f in sorted(ROOT.rglob("*.py")):
        parts = f.relative_to(ROOT.parent).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            else:
                continue
            out += [(module, n, node.lineno) for n in names if n == "zmpmpc" or n.startswith("zmpmpc.")]
    return out


def test_the_layer_table_knows_every_subpackage():
    subpackages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()}
    assert subpackages - set(LAYER) == set(), "a new subpackage needs its layer in LAYER (and ARCHITECTURE.md)"


def test_no_module_imports_a_layer_above_its_own():
    found = imports()
    assert len(found) > 200  # the walk saw the package's imports
    upward = [(m, n, line) for m, n, line in found if layer(n) > layer(m) and (m, n) not in ALLOWED]
    assert upward == []


def test_the_controller_imports_no_plant_module():
    assert not [(m, n) for m, n, _ in imports()
                if m.startswith("zmpmpc.control") and n.startswith("zmpmpc.plants") and (m, n) not in ALLOWED]


@pytest.mark.parametrize("module", ["zmpmpc.studies.push_table", "zmpmpc.plants.lipm.adapter"])
def test_layer_of_known_modules(module):
    assert layer(module) == {"zmpmpc.studies.push_table": 4, "zmpmpc.plants.lipm.adapter": 3}[module]


def test_the_package_never_imports_the_top_level_references():
    """The repository's top-level ``formulations/`` (the readable Opti references) sits beside the package and
    is imported by the tests only. The one exception is the deprecated 0.1 names of the references
    (``zmpmpc.formulations._reference.moved``, reached from module ``__getattr__``), by ``importlib``."""
    found = []
    for f in sorted(ROOT.rglob("*.py")):
        text = f.read_text(encoding="utf-8")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                names = [node.module]
            else:
                continue
            found += [(f.name, n) for n in names if n == "formulations" or n.startswith("formulations.")]
        if "import_module" in text and '"formulations.' in text:
            found.append((f.name, "importlib"))
    assert found == [("_reference.py", "importlib")]


def test_one_name_per_class():
    """No two classes of the package share a name (the controller's StateEstimate and the robot estimator's
    RobotStateEstimate were one name in 0.1)."""
    where: dict[str, list[str]] = {}
    for f in sorted(ROOT.rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                where.setdefault(node.name, []).append(str(f.relative_to(ROOT)))
    assert len(where) > 100  # the walk saw the package's classes
    assert {k: v for k, v in where.items() if len(v) > 1} == {}



def test_the_robot_estimate_keeps_its_01_name_for_one_release():
    from zmpmpc.plants.hrp2 import estimator

    with pytest.warns(DeprecationWarning, match="RobotStateEstimate"):
        assert estimator.StateEstimate is estimator.RobotStateEstimate
    with pytest.raises(AttributeError):
        estimator.NotAName  # noqa: B018 - the attribute access is the test


def picture() -> dict[str, tuple[int, set[str]]]:
    """docs/ARCHITECTURE.md's "Layers" block: package -> (its layer, the public modules listed under it; empty when
    the package is named whole). A package is a word ending in '/' and not followed by a comma (or core, cli); the
    comma-separated words after it are its modules (a subpackage among them ends in '/'); [brackets] are comments."""
    import re

    text = (ROOT.parents[1] / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    block = text.split("## Layers", 1)[1].split("```", 2)[1]
    out: dict[str, tuple[int, set[str]]] = {}
    current_layer, current_pkg = -1, None
    for line in block.splitlines():
        line = re.sub(r"\[.*?\]|`.*?`", "", line)
        m = re.match(r"\s*layer (\d)\s+(.*)", line)
        if m:
            current_layer, line = int(m.group(1)), m.group(2)
        for token, comma in re.findall(r"([a-z_0-9/]+)(,?)", line):
            if token in ("core", "cli") or (token.endswith("/") and not comma):
                current_pkg = token.rstrip("/")
                out[current_pkg] = (current_layer, set())
            elif current_pkg is not None and out[current_pkg][0] in (0, 2, 3, 4):
                out[current_pkg][1].add(token)
    return out


def public_modules(pkg: str) -> set[str]:
    folder = ROOT if pkg == "core" else ROOT / pkg
    mods = {f.stem for f in folder.glob("*.py") if not f.stem.startswith("_")}
    mods |= {d.name + "/" for d in folder.iterdir() if (d / "__init__.py").is_file() and pkg != "core"}
    return mods - ({"cli"} if pkg == "core" else set())


def test_the_architecture_picture_is_the_code():
    pic = picture()
    assert {"core", "control", "plants/lipm", "plants/hrp2", "studies", "adjusters", "qp", "cli"} <= set(pic)
    for pkg, (lay, names) in pic.items():
        module = "zmpmpc" if pkg == "core" else "zmpmpc." + pkg.replace("/", ".")
        assert lay == layer(module if pkg != "core" else "zmpmpc.geometry"), (pkg, lay)
        if names:
            assert names == public_modules(pkg), (pkg, names ^ public_modules(pkg))
    # every subpackage with modules of its own is in the picture, listed whole or module by module
    listed = {p.split("/")[0] for p in pic} | set(pic)
    assert {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()} - listed == set()
