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


def _sequence(n_cycles, H=160):
    from record_qp_cycles import load

    ctxs = load(DATA, "f4")[:n_cycles]
    w = MPCWeights(w_slack=1e4)
    f = MPCFormulation(duration=True, weights=w, landing_area=AnalyticSettings().landing_area, horizon=H,
                       n_blocks=H, stride=1)
    return ctxs, f, w, [f.build(c) for c in ctxs]


@pytest.mark.parametrize("dual_space,kernel", [(False, False), (True, False), (True, True)])
def test_active_set_solver_finds_the_quadprog_optimum_on_recorded_cycles(dual_space, kernel):
    """The structured solver (constant P_vv^-1, range-space KKT of the active rows, warm active set)
    returns the optimum of every recorded full-f4 cycle: it passes solve_problem's residual checks,
    and d, nu, p(k_s+1) agree with quadprog's to 1e-7 (both are active-set methods that end on the
    same KKT system: the differences are rounding in a ~1e4-conditioned system). ``dual_space``: the
    solver holds the condensed maps (block token), so the loop runs on K = G P^-1 G' from K_pp and the
    border, and the active set is carried by integer row codes (the fast path); else the row-by-row
    loop with tuple keys. ``kernel``: the dual-space loop compiled (skipped without a C compiler)."""
    from zmpmpc.formulations import _active_set_kernel
    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC, row_codes, row_keys

    if kernel and _active_set_kernel.load() is None:
        pytest.skip("no C compiler (or ZMPMPC_NO_KERNEL set): the compiled loop is not available")
    ctxs, f, w, posed = _sequence(12)
    maps = f._maps(ctxs[0].gains)
    k = 2 * maps.nb
    ws = ActiveSetMPC(posed[0].problem.P[:k, :k], posed[0].problem.n, block_token=maps if dual_space else None,
                      kernel=kernel)
    assert (ws._Kpp is not None) == dual_space
    assert (ws.kernel is not None) == kernel
    iters = []
    for po, c in zip(posed, ctxs):
        ref = solve_problem(po.problem, "quadprog")
        t_index = int(round(c.t / c.gains.T))
        kk = row_codes(po.data, t_index) if dual_space else row_keys(po.data, t_index)
        raw = ws.solve(po.problem, kk)
        sol = check(po.problem, raw, "active-set")
        assert sol.found, (c.t, raw.solver_status, sol.primal_residual, sol.dual_residual)
        iters.append(ws.last_iterations)
        a = first_zmp(sol.x, po.data, c.gains, footstep=True, duration=True, weights=w, blocks=f.blocks)
        b = first_zmp(ref.x, po.data, c.gains, footstep=True, duration=True, weights=w, blocks=f.blocks)
        np.testing.assert_allclose(a[0], b[0], atol=1e-7)
        assert abs(a[1] - b[1]) <= 1e-6
        np.testing.assert_allclose(a[2], b[2], atol=1e-7)
    # the warm start: after the first cycle of a run the previous active set is (nearly) right
    assert np.median(iters[1:]) <= 3, iters


def test_active_set_solver_checks_its_block_and_cold_starts_without_history():
    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC

    ctxs, f, w, posed = _sequence(2, H=60)
    pr = posed[0].problem
    k = 2 * f._maps(ctxs[0].gains).nb
    ws = ActiveSetMPC(pr.P[:k, :k], pr.n)
    sol = check(pr, ws.solve(pr), "active-set")
    ref = solve_problem(pr, "quadprog")
    assert sol.found and abs(sol.obj - ref.obj) <= 1e-9 * max(1.0, abs(ref.obj))
    bad = Problem(P=pr.P + np.eye(pr.n) * 1e-3, q=pr.q, G=pr.G, h=pr.h, lb=pr.lb, ub=pr.ub)
    with pytest.raises(ValueError, match="P_vv"):
        ws.solve(bad)


def test_active_set_solver_hands_a_cycling_solve_to_the_dual_method():
    """From an empty active set the add/drop loop can cycle (recorded cycle 1 does: ~22 rows active);
    with a cap of 5 changes the solve must still return the optimum, through quadprog's dual method
    on the constant-block factor, and count the fallback."""
    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC

    ctxs, f, w, posed = _sequence(2)
    pr = posed[1].problem
    k = 2 * f._maps(ctxs[0].gains).nb
    ws = ActiveSetMPC(pr.P[:k, :k], pr.n, max_iter=5)
    sol = check(pr, ws.solve(pr), "active-set")
    ref = solve_problem(pr, "quadprog")
    assert ws.fallbacks == 1
    assert sol.found and abs(sol.obj - ref.obj) <= 1e-9 * max(1.0, abs(ref.obj))


def test_block_token_skips_only_the_comparison():
    """A problem carrying the condensed maps as ``meta["P_vv_token"]`` (its P[:k, :k] is their constant block by
    construction) is solved without the k x k comparison and to the same x as without the token; a problem whose
    block differs and carries no token is refused (ValueError), so the token is the only trust path."""
    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC, row_keys
    from zmpmpc.qp.problem import Problem

    ctxs, f, w, posed = _sequence(6)
    maps = f._maps(ctxs[0].gains)
    k = 2 * maps.nb
    assert all(po.problem.meta["P_vv_token"] is maps for po in posed)
    a = ActiveSetMPC(posed[0].problem.P[:k, :k], posed[0].problem.n, block_token=maps)
    b = ActiveSetMPC(posed[0].problem.P[:k, :k], posed[0].problem.n)
    for po, c in zip(posed, ctxs):
        kk = row_keys(po.data, int(round(c.t / c.gains.T)))
        xa, xb = a.solve(po.problem, kk).x, b.solve(po.problem, kk).x
        # with the token the loop also runs in the rows' space (K from K_pp): the same optimum up to rounding
        np.testing.assert_allclose(xa, xb, rtol=0, atol=1e-9 * max(1.0, float(np.abs(xb).max())))
    pr = posed[0].problem
    P = pr.P.copy()
    P[0, 0] *= 1.0 + 1e-12
    bad = Problem.unchecked(P=P, q=pr.q, G=pr.G, h=pr.h, lb=pr.lb, ub=pr.ub, meta={})
    with pytest.raises(ValueError, match="differs from the factored block"):
        a.solve(bad)


def test_row_codes_match_row_keys_one_to_one():
    """row_codes is row_keys as integers: equal keys <-> equal codes over consecutive cycles (so the carried
    active set is the same rows), one per row of G; codes_of (from the builder's meta) gives the same codes."""
    from zmpmpc.formulations.mpc_active_set import codes_of, row_codes, row_keys

    ctxs, f, w, posed = _sequence(4)
    pairs = {}
    for po, c in zip(posed, ctxs):
        t_index = int(round(c.t / c.gains.T))
        kk, cc = row_keys(po.data, t_index), row_codes(po.data, t_index)
        assert len(kk) == len(cc) == po.problem.G.shape[0]
        np.testing.assert_array_equal(codes_of(po.problem), cc)
        for a, b in zip(kk, cc.tolist()):
            assert pairs.setdefault(a, b) == b
    assert len(set(pairs.values())) == len(pairs)


def test_compiled_dual_loop_equals_the_python_loop_on_recorded_cycles():
    """The compiled dual-space loop runs the Python loop's algorithm (same steps, tests, tolerances) with the
    arithmetic in another order: on 20 recorded cycles in order it ends on the same working set, with the
    same iteration count, and x agrees to rounding (1e-9 of |x|)."""
    from zmpmpc.formulations import _active_set_kernel
    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC, row_codes

    if _active_set_kernel.load() is None:
        pytest.skip("no C compiler (or ZMPMPC_NO_KERNEL set)")
    ctxs, f, w, posed = _sequence(20)
    maps = f._maps(ctxs[0].gains)
    k = 2 * maps.nb
    pr0 = posed[0].problem
    a = ActiveSetMPC(pr0.P[:k, :k], pr0.n, block_token=maps, kernel=True)
    b = ActiveSetMPC(pr0.P[:k, :k], pr0.n, block_token=maps, kernel=False)
    for po, c in zip(posed, ctxs):
        kk = row_codes(po.data, int(round(c.t / c.gains.T)))
        ra, rb = a.solve(po.problem, kk), b.solve(po.problem, kk)
        assert ra.status == rb.status == "solved"
        assert sorted(a._active, key=str) == sorted(b._active, key=str)
        assert a.last_iterations == b.last_iterations
        np.testing.assert_allclose(ra.x, rb.x, rtol=0, atol=1e-9 * max(1.0, float(np.abs(rb.x).max())))


def test_bench_solvers_times_the_structured_active_set_on_the_full_f4_only():
    """``zmpmpc bench solvers`` (commands.bench.bench): ``active_set`` gets the full-f4 rows, whose problems carry
    its structure, and no row of problems without it (where it would be quadprog under another name); its
    answers pass the registry's check on every problem, warm (active set carried) and cold."""
    from zmpmpc.commands.bench import bench
    from zmpmpc.qp.backends.active_set_backend import applies

    full = [_full(H=60, k=k)[3].problem for k in range(4)]
    assert all(applies(pr) for pr in full)
    recorded = pathlib.Path(__file__).parents[1] / "docs" / "qp_bench" / "problems" / "f3_H80"
    blocked = [Problem.from_npz(p) for p in sorted(recorded.glob("*.npz"))[:4]]
    assert blocked and not any(applies(pr) for pr in blocked)
    rows = bench({"f4_H60_full": full, "f3_H80": blocked}, ["active_set", "quadprog"], 4)
    got = sorted((r["formulation"], r["solver"], r["warm_start"]) for r in rows)
    assert got == sorted([("f4_full", "active_set", False), ("f4_full", "active_set", True),
                          ("f4_full", "quadprog", False), ("f4_full", "quadprog", True),
                          ("f3", "quadprog", False), ("f3", "quadprog", True)])
    for r in rows:
        assert r["success_rate"] == 1.0 and r["problems"] == len(full if r["formulation"] == "f4_full" else blocked), r
