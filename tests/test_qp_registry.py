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
               "print(resolve_solver('daqp')); "
               "s = solve_problem(Problem(P=[[2.0]], q=[-2.0], ub=[0.5]), 'daqp'); print(round(float(s.x[0]), 9)); "
               "print(sorted({'casadi'} & {m.split('.')[0] for m in sys.modules}))")
    assert out.splitlines() == ["qpsolvers:daqp", "0.5", "[]"]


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
    ("daqp", "qpsolvers:daqp", "qpsolvers"), ("osqp", "osqp", "osqp"), ("proxsuite", "proxqp_dense", "proxsuite"),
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
