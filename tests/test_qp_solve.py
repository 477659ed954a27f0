"""The QP layer: Problem validation, every backend on a known QP, errors, failures reported."""

import numpy as np
import pytest

from zmpmpc.qp import Problem, available_solvers, solve_problem
from zmpmpc.qp.backends.osqp_backend import OSQPWorkspace
from zmpmpc.qp.backends.proxsuite_backend import ProxQPWorkspace
from zmpmpc.qp.solve import check


def known_qp() -> tuple[Problem, np.ndarray]:
    # min 1/2 |x - c|^2 s.t. x0 + x1 <= 1, x2 = 0.5, -1 <= x <= 1 ; c = (2, 0, 0)
    # optimum: x = (1, 0, 0.5) (the box clips x0 after the halfspace would give (1.5, -0.5))
    c = np.array([2.0, 0.0, 0.0])
    pr = Problem(P=np.eye(3), q=-c, G=[[1.0, 1.0, 0.0]], h=[1.0], A=[[0.0, 0.0, 1.0]], b=[0.5],
                 lb=-np.ones(3), ub=np.ones(3))
    # KKT by hand: x0 = 1 (ub active), x1 = 0, x2 = 0.5
    return pr, np.array([1.0, 0.0, 0.5])


@pytest.mark.parametrize("solver", available_solvers())
def test_every_backend_solves_the_known_qp(solver):
    pr, x_star = known_qp()
    sol = solve_problem(pr, solver)
    assert sol.found, sol.summary()
    # the residual check admits a relative stationarity residual of 1e-5; with unit curvature
    # that bounds the error in x by ~1e-5 times the gradient scale (2): allow 5e-5
    np.testing.assert_allclose(sol.x, x_star, atol=5e-5)
    assert sol.primal_residual <= 1e-6


def test_available_solvers_cover_the_required_ones():
    names = set(available_solvers())
    for s in ("osqp", "proxqp_dense", "proxqp_sparse", "qpsolvers:daqp", "qpsolvers:quadprog", "qpsolvers:clarabel",
              "qpsolvers:piqp", "qpsolvers:highs", "qpsolvers:osqp", "qpsolvers:proxqp", "casadi:ipopt"):
        assert s in names


def test_unknown_solver_names_the_installed_ones():
    pr, _ = known_qp()
    with pytest.raises(ValueError, match="installed solvers: .*qpsolvers:daqp"):
        solve_problem(pr, "gurobi")


@pytest.mark.parametrize("solver", ["osqp", "proxqp_dense", "qpsolvers:daqp", "qpsolvers:quadprog",
                                    "qpsolvers:clarabel", "casadi:qpoases"])
def test_infeasible_problem_is_reported_not_returned(solver):
    pr = Problem(P=np.eye(2), q=np.zeros(2), G=[[1.0, 0.0], [-1.0, 0.0]], h=[-1.0, -1.0])  # x0 <= -1 and x0 >= 1
    sol = solve_problem(pr, solver)
    assert not sol.found
    assert sol.status != "solved"
    assert sol.summary().startswith(solver)


def test_inaccurate_solution_is_flagged():
    pr, _ = known_qp()
    sol = solve_problem(pr, "osqp", eps_abs=1e-1, eps_rel=1e-1, polishing=False, max_iter=3)
    assert not sol.found and sol.status in ("inaccurate", "max_iter")


def test_problem_validation_errors():
    with pytest.raises(ValueError, match="P must be a square"):
        Problem(P=np.ones((2, 3)), q=np.zeros(2))
    with pytest.raises(ValueError, match="q must have length 2"):
        Problem(P=np.eye(2), q=np.zeros(3))
    with pytest.raises(ValueError, match="G and h must be given together"):
        Problem(P=np.eye(2), q=np.zeros(2), G=np.eye(2))
    with pytest.raises(ValueError, match="symmetric"):
        Problem(P=[[1.0, 1.0], [0.0, 1.0]], q=np.zeros(2))
    with pytest.raises(ValueError, match="NaN"):
        Problem(P=np.eye(2), q=[np.nan, 0.0])
    with pytest.raises(ValueError, match="lb must be <= ub"):
        Problem(P=np.eye(2), q=np.zeros(2), lb=[1.0, 0.0], ub=[0.0, 0.0])


def test_npz_roundtrip(tmp_path):
    pr, _ = known_qp()
    path = pr.to_npz(tmp_path / "p.npz")
    back = Problem.from_npz(path)
    for k in ("P", "q", "G", "h", "A", "b", "lb", "ub"):
        np.testing.assert_array_equal(Problem.dense_of(getattr(back, k)), Problem.dense_of(getattr(pr, k)))


@pytest.mark.parametrize("ws_cls", [OSQPWorkspace, lambda p: ProxQPWorkspace(p, "dense")])
def test_workspace_update_and_warm_start(ws_cls):
    pr, _ = known_qp()
    ws = ws_cls(pr)
    s1 = check(pr, ws.solve(), "ws")
    pr2 = Problem(P=pr.P, q=np.array([0.0, -2.0, 0.0]), G=pr.G, h=pr.h, A=pr.A, b=pr.b, lb=pr.lb, ub=pr.ub)
    ws.update(pr2)
    s2 = check(pr2, ws.solve(), "ws")
    assert s1.found and s2.found
    np.testing.assert_allclose(s2.x, [0.0, 1.0, 0.5], atol=1e-5)
