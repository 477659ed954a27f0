"""The solver registry: filled once, one family probed per request, typed errors."""

import subprocess
import sys

import numpy as np
import pytest

from zmpmpc.qp import (ParamError, Problem, ProblemError, QPError, SolveError, SolverNotFound, resolve_solver,
                       solve_problem)
from zmpmpc.qp.backends import FAMILIES, canonical_name, family_of


def _run(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()


def test_asking_for_daqp_does_not_import_casadi():
    """(qpsolvers itself imports the osqp and proxsuite packages it wraps; CasADi is ours alone.)"""
    out = _run("import sys; from zmpmpc.qp import Problem, resolve_solver, solve_problem; "
               "print(resolve_solver('qpsolvers:daqp')); "
               "s = solve_problem(Problem(P=[[2.0]], q=[-2.0], ub=[0.5]), 'qpsolvers:daqp'); "
               "print(round(float(s.x[0]), 9)); "
               "print(sorted({'casadi'} & {m.split('.')[0] for m in sys.modules}))")
    assert out.splitlines() == ["qpsolvers:daqp", "0.5", "[]"]


def test_native_daqp_and_quadprog_import_neither_qpsolvers_nor_casadi():
    out = _run("import sys; from zmpmpc.qp import Problem, solve_problem; "
               "pr = Problem(P=[[2.0, 0.0], [0.0, 2.0]], q=[-2.0, 0.0], G=[[1.0, 1.0]], h=[0.5], lb=[-1.0, 0.25]); "
               "a, b = solve_problem(pr, 'daqp'), solve_problem(pr, 'quadprog'); "
               "print(a.found, b.found, [round(float(v), 9) for v in a.x], [round(float(v), 9) for v in b.x]); "
               "print(sorted({'casadi', 'qpsolvers'} & {m.split('.')[0] for m in sys.modules}))")
    # min (x0 - 1)^2 + x1^2 s.t. x0 + x1 <= 0.5, x1 >= 0.25: x1 = 0.25 (bound active), x0 = 0.25 (row active)
    assert out.splitlines() == ["True True [0.25, 0.25] [0.25, 0.25]", "[]"]


def test_native_answers_equal_the_qpsolvers_wrappers_on_recorded_problems():
    """Same library, same arrays: x equal to 1e-12 and the same found flag on the exported set."""
    import pathlib

    root = pathlib.Path(__file__).parents[1] / "docs" / "qp_bench" / "problems"
    files = sorted(root.glob("*/000[0-2].npz"))
    assert len(files) >= 10
    for f in files:
        pr = Problem.from_npz(f)
        for native in ("daqp", "quadprog"):
            a, b = solve_problem(pr, native), solve_problem(pr, f"qpsolvers:{native}")
            assert a.found == b.found, (f, native)
            if a.found:
                np.testing.assert_allclose(a.x, b.x, atol=1e-12, err_msg=f"{f} {native}")
                assert abs(a.primal_residual - b.primal_residual) <= 1e-12


def test_asking_for_osqp_imports_no_qpsolvers_and_no_casadi():
    out = _run("import sys; from zmpmpc.qp import resolve_solver; print(resolve_solver('osqp')); "
               "print(sorted({'casadi', 'qpsolvers', 'proxsuite'} & {m.split('.')[0] for m in sys.modules}))")
    assert out.splitlines() == ["osqp", "[]"]


def test_a_family_is_probed_once():
    fam = FAMILIES["qpsolvers"]
    first = fam.names()
    assert fam.names() is first  # the cached tuple, not a new probe
    assert "qpsolvers:daqp" in first


@pytest.mark.parametrize("given, canonical, family", [
    ("daqp", "daqp", "daqp"), ("quadprog", "quadprog", "quadprog"), ("clarabel", "qpsolvers:clarabel", "qpsolvers"),
    ("qpsolvers:daqp", "qpsolvers:daqp", "qpsolvers"), ("osqp", "osqp", "osqp"),
    ("proxsuite", "proxqp_dense", "proxsuite"),
    ("proxqp_sparse", "proxqp_sparse", "proxsuite"), ("casadi:qpoases", "casadi:qpoases", "casadi"),
    ("qpsolvers:osqp", "qpsolvers:osqp", "qpsolvers")])
def test_names_map_to_one_family(given, canonical, family):
    assert canonical_name(given) == canonical
    assert family_of(canonical).family == family


def test_typed_errors_are_also_the_builtin_types():
    with pytest.raises(SolverNotFound, match="'gurobi' is not installed") as e:
        resolve_solver("gurobi")
    assert isinstance(e.value, ValueError) and isinstance(e.value, QPError)
    assert "qpsolvers:daqp" in e.value.installed
    with pytest.raises(SolverNotFound):
        resolve_solver("mosek:interior")          # no family owns the prefix
    with pytest.raises(ProblemError, match="P must be symmetric"):
        Problem(P=[[1.0, 1.0], [0.0, 1.0]], q=[0.0, 0.0])
    pr = Problem(P=np.eye(2), q=np.zeros(2))
    with pytest.raises(ParamError, match="warm_start x must have length 2"):
        solve_problem(pr, "daqp", warm_start=np.zeros(3))
    with pytest.raises(ParamError, match="primal_tol"):
        solve_problem(pr, "daqp", primal_tol=0.0)


def test_solve_error_carries_the_failed_solution():
    infeasible = Problem(P=np.eye(1), q=[0.0], G=[[1.0], [-1.0]], h=[-1.0, -1.0])  # x <= -1 and x >= 1
    sol = solve_problem(infeasible, "quadprog")
    assert not sol.found
    with pytest.raises(SolveError) as e:
        sol.raise_if_failed()
    assert e.value.solution is sol and isinstance(e.value, RuntimeError)
