"""Function size in the core, the QP layers, the robot's 1 ms layer and the top-level references: at most 100 lines
and 8 parameters (self / cls not counted, nor *args / **kwargs), read from the source (issue 21's goal). What remains
above the limits is listed with its reason; an entry that no longer exceeds them must leave the list."""

from __future__ import annotations

import ast
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
PKG = ROOT / "src" / "zmpmpc"
MAX_LINES, MAX_PARAMS = 100, 8

#: "path::qualname" -> why it stays (public entry points whose keyword settings are their interface)
ALLOWED = {
    "src/zmpmpc/footsteps.py::FootstepPlan.__init__": "the plan's public constructor (9 keyword fields)",
    "src/zmpmpc/footsteps.py::walk_forward": "public gait builder, keyword settings",
    "src/zmpmpc/footsteps.py::walk_turning": "public gait builder, keyword settings",
    "src/zmpmpc/formulations/common.py::mpc_input_from_plan": "public MPC input builder, keyword settings",
    "src/zmpmpc/formulations/common.py::mpc_input_window": "the cached form of mpc_input_from_plan, same keywords",
    "src/zmpmpc/formulations/f4_duration.py::solve_enumerated": "f4 (b)'s public entry, keyword settings",
    "src/zmpmpc/formulations/f5_adjustment.py::f5_input": "f5's public input builder, keyword settings",
    "src/zmpmpc/formulations/mpc.py::build_problem_cached": "build_problem's keywords plus the held maps",
    "src/zmpmpc/formulations/mpc.py::first_zmp": "unpack's keywords plus the held maps",
    "src/zmpmpc/qp/backends/gi_backend.py::solution_of": "the compiled kernel's outputs, one argument each",
    "src/zmpmpc/qp/problem.py::Problem.unchecked": "the Problem's fields (P, q, G, h, A, b, lb, ub, name, meta)",
    "formulations/mpc.py::solve_opti": "the package's build_problem keywords plus the Opti tolerance and reference",
}


def scope() -> list[pathlib.Path]:
    """The core modules (src/zmpmpc/*.py but the front, cli.py), adjusters/, formulations/, qp/, plants/hrp2/ but
    its model/, and the top-level formulations/."""
    files = [f for f in sorted(PKG.glob("*.py")) if f.name != "cli.py"]
    for sub in ("adjusters", "formulations", "qp", "plants/hrp2/sim"):
        files += sorted((PKG / sub).rglob("*.py"))
    files += sorted((PKG / "plants" / "hrp2").glob("*.py"))  # the robot's 1 ms layer (model/ not yet)
    return files + sorted((ROOT / "formulations").glob("*.py"))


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
    assert len(scope()) > 40  # the walk saw the modules
    assert {k: v for k, v in found.items() if k not in ALLOWED} == {}


def test_every_listed_function_still_exceeds_the_limits():
    found = oversized()
    assert sorted(k for k in ALLOWED if k not in found) == []
