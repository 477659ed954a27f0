"""Function size, issue 21's goal: at most 100 lines and 8 parameters (self / cls not counted, nor *args /
**kwargs), read from the source, in every module of the package (the C sources aside) and the top-level
references. What remains above the limits is listed with its reason (nothing, now); an entry that no longer
exceeds them must leave the list."""

from __future__ import annotations

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "zmpmpc"
MAX_LINES, MAX_PARAMS = 100, 8

#: "path::qualname" -> why it stays; empty: every function in scope is within the limits (the public entry points
#: that took their settings as flat keywords take parameter objects: GaitTiming, InputSettings, EnumerationSettings,
#: OptiSettings, ProblemParts, KernelRun; CHANGELOG.md, "Deprecated")
ALLOWED: dict[str, str] = {}


def scope() -> list[pathlib.Path]:
    """Every Python module of the package (src/zmpmpc, all layers) and the top-level formulations/."""
    return sorted(PKG.rglob("*.py")) + sorted((ROOT / "formulations").glob("*.py"))


def oversized() -> dict[str, tuple[int, int]]:
    out = {}
    for f in scope():
        rel = f.relative_to(ROOT).as_posix()

        def visit(node: ast.AST, prefix: str) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.ClassDef):
                    visit(child, f"{prefix}{child.name}.")
                elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                    a = child.args
                    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
                    if names and names[0] in ("self", "cls"):
                        names = names[1:]
                    lines = (child.end_lineno or child.lineno) - child.lineno + 1
                    if lines > MAX_LINES or len(names) > MAX_PARAMS:
                        out[f"{rel}::{prefix}{child.name}"] = (lines, len(names))
                    visit(child, f"{prefix}{child.name}.")

        visit(ast.parse(f.read_text(encoding="utf-8")), "")
    return out


def test_no_function_over_the_limits_outside_the_list():
    found = oversized()
    assert len(scope()) > 120  # the walk saw the modules
    assert {k: v for k, v in found.items() if k not in ALLOWED} == {}


def test_every_listed_function_still_exceeds_the_limits():
    found = oversized()
    assert sorted(k for k in ALLOWED if k not in found) == []
