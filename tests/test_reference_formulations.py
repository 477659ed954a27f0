"""The top-level ``formulations/`` folder (the readable Opti references) beside the package's fast forms:
each module re-exports its package module's public names (the 0.1 layout), the package's 0.1 names of
the references resolve there with a DeprecationWarning, and importing the folder needs no CasADi."""

from __future__ import annotations

import ast
import importlib
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
MODULES = ["f1_preview_qp", "f2_zmp_mpc", "f3_footsteps", "f4_duration", "f5_adjustment", "f6_two_steps", "mpc"]
#: the names each package module answers through its deprecated ``__getattr__``
MOVED = {m: ("solve_opti",) for m in MODULES} | {"f4_duration": ("solve_opti", "solve_nlp")}


def public_names(module: str) -> set[str]:
    """The public names a package module defines at its top level (functions, classes, assignments)."""
    tree = ast.parse((ROOT / "src" / "zmpmpc" / "formulations" / f"{module}.py").read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            for t in (node.targets if isinstance(node, ast.Assign) else [node.target]):
                if isinstance(t, ast.Name):
                    names.add(t.id)
    return {n for n in names if not n.startswith("_")}


@pytest.mark.parametrize("module", MODULES)
def test_each_reference_module_reexports_the_fast_names(module):
    fast = importlib.import_module(f"zmpmpc.formulations.{module}")
    ref = importlib.import_module(f"formulations.{module}")
    names = public_names(module)
    assert len(names) >= 3  # the walk saw the module's definitions
    missing = sorted(n for n in names if getattr(ref, n, None) is not getattr(fast, n))
    assert missing == []
    assert set(ref.__all__) >= names and all(hasattr(ref, n) for n in ref.__all__)
    for name in MOVED[module]:
        assert callable(getattr(ref, name)) and name in ref.__all__ and name not in names


@pytest.mark.parametrize("module", MODULES)
def test_the_package_names_of_the_references_warn_and_resolve_at_the_top_level(module):
    fast = importlib.import_module(f"zmpmpc.formulations.{module}")
    ref = importlib.import_module(f"formulations.{module}")
    for name in MOVED[module]:
        with pytest.warns(DeprecationWarning, match=f"formulations.{module}.{name}"):
            got = getattr(fast, name)
        assert got is getattr(ref, name)
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        getattr(fast, "not_a_name")


def test_importing_the_references_loads_no_casadi():
    code = ("import sys; import formulations, formulations.mpc, formulations.f4_duration, formulations.f6_two_steps; "
            "print('casadi' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
