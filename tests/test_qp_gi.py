"""The compiled Goldfarb-Idnani solver ("gi"): the optimum of strictly convex QPs (against quadprog, the same
method in Fortran, and against DAQP on the recorded closed-loop problems), its KKT conditions checked directly,
its in-kernel residual check against zmpmpc.qp.solve.check, and its failures reported, never returned."""

import glob
import pathlib

import numpy as np
import pytest

from zmpmpc.qp import Problem, available_solvers, solve_problem
from zmpmpc.qp.backends import gi_backend
from zmpmpc.qp.solve import check

pytestmark = pytest.mark.skipif("gi" not in available_solvers(), reason="no C compiler: the 'gi' kernel is not built")
ROOT = pathlib.Path(__file__).resolve().parents[1]


def _random_qp(rng, n, m, me=0, box=False, duplicate=False):
    A = rng.standard_normal((n, n))
    P = A @ A.T + 1e-2 * np.eye(n)
    x0 = rng.standard_normal(n)                       # a feasible point: every problem has an optimum
    G = h = Ae = be = lb = ub = None
    if m:
        G = rng.standard_normal((m, n))
        if duplicate and m > 1:                       # repeated rows: degenerate active sets
            G[m // 2:] = G[:m - m // 2]
        h = G @ x0 + rng.uniform(0.0, 1.0, m)
    if me:
        Ae = rng.standard_normal((me, n))
        be = Ae @ x0
    if box:
        lb = np.where(rng.random(n) < 0.5, -np.inf, x0 - rng.uniform(0.0, 1.0, n))
        ub = np.where(rng.random(n) < 0.5, np.inf, x0 + rng.uniform(0.0, 1.0, n))
    return Problem(P=P, q=rng.standard_normal(n), G=G, h=h, A=Ae, b=be, lb=lb, ub=ub)


def _kkt(pr: Problem, sol) -> tuple[float, float, float, float]:
    """(primal violation, most negative inequality multiplier, complementarity, stationarity) of a solution."""
    x = sol.x
    r = pr.P @ x + pr.q
    viol, neg, comp = 0.0, 0.0, 0.0
    if pr.G is not None:
        s = pr.G @ x - pr.h
        viol = max(viol, float(s.max()))
        neg = min(neg, float(sol.z.min()))
        comp = max(comp, float(np.abs(sol.z * s).max()))
        r = r + pr.G.T @ sol.z
    if pr.A is not None:
        viol = max(viol, float(np.abs(pr.A @ x - pr.b).max()))
        r = r + pr.A.T @ sol.y
    if pr.has_box:
        lb, ub = pr.box()
        viol = max(viol, float(np.max(lb - x)), float(np.max(x - ub)))
        zn, zp = np.minimum(sol.z_box, 0.0), np.maximum(sol.z_box, 0.0)   # z_box = z_ub - z_lb
        with np.errstate(invalid="ignore"):
            comp = max(comp, float(np.nan_to_num(np.abs(zn * (x - lb))).max()),
                       float(np.nan_to_num(np.abs(zp * (ub - x))).max()))
        r = r + sol.z_box
    return viol, neg, comp, float(np.abs(r).max())


@pytest.mark.parametrize("case", ["rows", "rows_box", "degenerate", "equalities", "box_only"])
def test_optimum_equals_quadprog_and_satisfies_kkt(case):
    rng = np.random.default_rng(["rows", "rows_box", "degenerate", "equalities", "box_only"].index(case))
    for _ in range(150):
        n = int(rng.integers(1, 25))
        kw = dict(rows=dict(m=int(rng.integers(1, 50))), rows_box=dict(m=int(rng.integers(1, 50)), box=True),
                  degenerate=dict(m=int(rng.integers(2, 50)), duplicate=True, box=True),
                  equalities=dict(m=int(rng.integers(0, 30)), me=int(rng.integers(1, min(n, 4) + 1))),
                  box_only=dict(m=0, box=True))[case]
        pr = _random_qp(rng, n, **kw)
        ref = solve_problem(pr, "quadprog")
        sol = gi_backend.solve_checked(pr)
        assert ref.found and sol.found, (ref.summary(), sol.summary())
        # both are exact methods on a strictly convex QP with a unique optimum: they differ by rounding only
        # (conditioning of P up to ~1e4 here: 1e-9 relative is ~1e4 times the double precision's error)
        scale = max(1.0, float(np.abs(ref.x).max()))
        np.testing.assert_allclose(sol.x, ref.x, atol=1e-9 * scale)
        viol, neg, comp, stat = _kkt(pr, sol)
        assert viol <= 1e-10 * scale and neg >= 0.0 and comp <= 1e-8 * scale and stat <= 1e-8 * scale


def test_in_kernel_check_equals_the_python_check():
    """solve_checked's residuals (computed in C) equal zmpmpc.qp.solve.check's on the same answer."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        pr = _random_qp(rng, int(rng.integers(2, 20)), int(rng.integers(1, 30)), me=1, box=True)
        fused = gi_backend.solve_checked(pr)
        raw = gi_backend.solve(pr)
        py = check(pr, raw, "gi")
        assert fused.found == py.found and fused.status == py.status
        np.testing.assert_allclose(fused.x, py.x, rtol=0, atol=0)   # the same kernel call
        for a in ("obj", "primal_residual", "dual_residual", "duality_gap"):
            assert abs(getattr(fused, a) - getattr(py, a)) <= 1e-12 * max(1.0, abs(getattr(py, a))), a
        assert abs(fused.info["relative_dual_residual"] - py.info["relative_dual_residual"]) <= 1e-15


def test_recorded_closed_loop_problems_equal_daqp():
    """The exported f2-f5 problems of the closed loop (docs/qp_bench/problems, the full f4 included)."""
    files = sorted(glob.glob(str(ROOT / "docs" / "qp_bench" / "problems" / "*" / "*.npz")))
    assert len(files) >= 20
    for f in files:
        pr = Problem.from_npz(f)
        ref = solve_problem(pr, "daqp")
        sol = solve_problem(pr, "gi")
        assert ref.found and sol.found, (f, ref.summary(), sol.summary())
        np.testing.assert_allclose(sol.x, ref.x, atol=1e-9 * max(1.0, float(np.abs(ref.x).max())), err_msg=f)


def test_failures_are_reported_not_returned():
    infeasible = Problem(P=np.eye(2), q=np.zeros(2), G=[[1.0, 0.0], [-1.0, 0.0]], h=[-1.0, -1.0])  # x0 <= -1, x0 >= 1
    sol = solve_problem(infeasible, "gi")
    assert not sol.found and sol.status == "infeasible" and sol.x is None
    fused = gi_backend.solve_checked(infeasible)
    assert not fused.found and fused.status == "infeasible"
    indefinite = Problem(P=[[1.0, 0.0], [0.0, -1.0]], q=np.zeros(2), G=[[1.0, 0.0]], h=[1.0])
    sol = solve_problem(indefinite, "gi")
    assert not sol.found and sol.status == "failed" and "positive definite" in sol.solver_status
    capped = _random_qp(np.random.default_rng(3), 10, 40)
    sol = solve_problem(capped, "gi", max_iter=1)
    ref = solve_problem(capped, "quadprog")
    assert ref.found and (sol.found or sol.status == "max_iter")
    with pytest.raises(ValueError, match="tol and max_iter"):
        solve_problem(capped, "gi", eps_abs=1e-3)


def test_sparse_inputs_are_densified():
    import scipy.sparse as sp

    pr = _random_qp(np.random.default_rng(5), 8, 12, box=True)
    sparse = Problem(P=sp.csc_matrix(pr.P), q=pr.q, G=sp.csc_matrix(pr.G), h=pr.h, lb=pr.lb, ub=pr.ub)
    a, b = solve_problem(pr, "gi"), solve_problem(sparse, "gi")
    assert a.found and b.found
    np.testing.assert_allclose(a.x, b.x, atol=1e-12)


def test_the_qp_adjusters_default_to_gi_where_it_is_installed(monkeypatch):
    import zmpmpc.adjusters.qp as qpa
    from zmpmpc.adjusters.qp import DEFAULT_SOLVER, QPAdjuster, default_solver

    for f in ("f3", "f4", "f5"):
        assert QPAdjuster(formulation=f).solver == "gi" == default_solver(f)
    assert default_solver("f6") == DEFAULT_SOLVER["f6"]
    monkeypatch.setattr(qpa, "_installed", lambda name: False)  # no C compiler
    for f in ("f3", "f4", "f5"):
        assert default_solver(f) == DEFAULT_SOLVER[f]
