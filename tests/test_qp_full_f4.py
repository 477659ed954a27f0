"""The full f4 (no blocking) in the sparse form and with the constant-Hessian factor: the same QP."""

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "bench"))

from zmpmpc.adjusters.analytic import AnalyticSettings  # noqa: E402
from zmpmpc.formulations import sparse_mpc  # noqa: E402
from zmpmpc.formulations.mpc import MPCFormulation, MPCWeights, first_zmp  # noqa: E402
from zmpmpc.qp import Problem, solve_problem  # noqa: E402
from zmpmpc.qp.backends import quadprog_backend  # noqa: E402
from zmpmpc.qp.solve import check  # noqa: E402

DATA = pathlib.Path(__file__).parent / "data" / "qp_cycles.npz"


def _full(H=60, k=1):
    from record_qp_cycles import load

    ctx = load(DATA, "f4")[k]
    w = MPCWeights(w_slack=1e4)
    f = MPCFormulation(duration=True, weights=w, landing_area=AnalyticSettings().landing_area, horizon=H,
                       n_blocks=H, stride=1)
    return ctx, f, w, f.build(ctx)


def test_sparse_form_is_the_condensed_problem():
    """Same optimum: the objectives (with their constants) agree to the solvers' accuracy, and so do
    d, nu and p(k_s+1); the sparse P has O(H) nonzeros (here < 25 per variable)."""
    ctx, f, w, po = _full()
    dense = solve_problem(po.problem, "quadprog")
    assert dense.found
    d1, nu1, p1 = first_zmp(dense.x, po.data, ctx.gains, footstep=True, duration=True, weights=w, blocks=f.blocks)
    sp = sparse_mpc.build_sparse_problem(po.data, ctx.gains, duration=True, weights=w, landing=f._landing(ctx))
    assert sp.n == 10 * 60 + 4 and sp.m_eq == 8 * 60
    assert sp.P.nnz < 25 * sp.n
    sol = solve_problem(sp, "qpsolvers:clarabel")
    assert sol.found
    J1 = dense.obj + po.problem.meta["const"]
    J2 = sol.obj + sp.meta["const"]
    assert abs(J1 - J2) <= 1e-6 * max(1.0, abs(J1))
    d2, nu2, p2 = sparse_mpc.decision(sol.x, po.data, ctx.gains, True)
    np.testing.assert_allclose(d2, d1, atol=1e-5)
    np.testing.assert_allclose(p2, p1, atol=1e-5)
    assert abs(nu2 - nu1) <= 1e-2  # nu in samples; the interior point stops ~1e-8 in cost


def test_bordered_factor_inverts_the_cholesky_factor():
    rng = np.random.default_rng(3)
    n, k = 9, 6
    A = rng.normal(size=(n, n))
    P = A @ A.T + n * np.eye(n)
    fac = quadprog_backend.BorderedFactor(P[:k, :k], n)
    Rinv = fac.rinv(P)
    np.testing.assert_allclose(Rinv.T @ P @ Rinv, np.eye(n), atol=1e-12)   # P = R'R, R upper triangular
    assert np.allclose(np.tril(Rinv, -1), 0.0)
    pr = Problem(P=P, q=rng.normal(size=n), G=rng.normal(size=(4, n)), h=np.full(4, 0.1), lb=np.full(n, -0.2))
    a = check(pr, quadprog_backend.solve_factorized(pr, fac), "f")
    b = solve_problem(pr, "quadprog")
    assert a.found and b.found
    np.testing.assert_allclose(a.x, b.x, atol=1e-10)
    with pytest.raises(ValueError, match="differs from the factored block"):
        P2 = P.copy()
        P2[0, 0] += 1.0
        quadprog_backend.solve_factorized(Problem(P=P2, q=pr.q), fac)


def test_constant_factor_solves_the_full_f4():
    ctx, f, w, po = _full()
    k = 2 * 60
    fac = quadprog_backend.BorderedFactor(po.problem.P[:k, :k], po.problem.n)
    a = check(po.problem, quadprog_backend.solve_factorized(po.problem, fac), "f")
    b = solve_problem(po.problem, "quadprog")
    assert a.found and b.found
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
