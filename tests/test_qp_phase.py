"""The QP adjusters' phase-cached path (formulations/mpc_phase.py) poses the QP of the previous
cached path, and its pieces equal the readable ones they replace.

On the recorded closed-loop cycles (``tests/data/qp_cycles.npz``, see test_qp_incremental.py):
* the phase QP (P, q, G, h, bounds, constant) equals ``build_problem_cached`` on ``mpc_input_window``'s
  input (``phase_cache=False``) to 1e-12 relative, on a cache miss and on a hit (the second build of
  the same cycle reuses the maps), for f3, f4 and the full f4 (no blocking, every sample);
* W A equals ``FootstepPlan.reference_zmp`` (Eqs. 12-14) and (D W) A the one-sample-delay g_time to
  1e-13 m (coordinates ~1 m: a few ulps), s_step to 1e-12 (a ramp ratio from times ~10 s over
  T_dl = 0.1 s, computed at the phase's first cycle), the constrained samples exactly;
* the fast decode p(k_s+1) equals ``first_zmp`` on the same x to 1e-12 m;
* the f5 template path equals ``f5.build_problem`` (the rebuild path) to 1e-14;
* ``landing_offsets`` equals ``LandingArea.offset_box(...).rows`` to 1e-15 m and refuses the same
  empty boxes;
* the residual check's deferred duality gap equals ``Problem.duality_gap``.
Tolerances: the fast paths associate the same products differently, so they differ by rounding
(relative 1e-16 per operation over sums of ~160 terms); 1e-12 leaves room and is far below the
1e-7 m at which a decision could change.
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "bench"))

DATA = pathlib.Path(__file__).parent / "data" / "qp_cycles.npz"


def _cycles(name: str, solved_only: bool = True):
    """The recorded contexts of ``name`` (bench/record_qp_cycles.load)."""
    from record_qp_cycles import load

    return load(DATA, name, solved_only)


def _assert_same_problem(A, B, rel=1e-12):
    for x, y in ((A.P, B.P), (A.q, B.q), (A.G, B.G), (A.h, B.h), (A.lb, B.lb), (A.ub, B.ub)):
        if y is None:
            assert x is None
            continue
        assert x.shape == y.shape
        fin = np.isfinite(y)
        np.testing.assert_array_equal(np.isfinite(x), fin)
        np.testing.assert_array_equal(x[~fin], y[~fin])
        scale = max(1.0, float(np.max(np.abs(y[fin]), initial=0.0)))
        assert float(np.max(np.abs(x[fin] - y[fin]), initial=0.0)) <= rel * scale
    assert abs(A.meta["const"] - B.meta["const"]) <= rel * max(1.0, abs(B.meta["const"]))


def _formulations(duration: bool, full: bool = False):
    from zmpmpc.adjusters.analytic import AnalyticSettings
    from zmpmpc.formulations.mpc import MPCFormulation, MPCWeights

    size = dict(n_blocks=160, stride=1) if full else {}
    w = MPCWeights(w_slack=1e4)
    area = AnalyticSettings().landing_area
    return (MPCFormulation(duration=duration, weights=w, landing_area=area, phase_cache=True, **size),
            MPCFormulation(duration=duration, weights=w, landing_area=area, phase_cache=False, **size))


@pytest.mark.parametrize("name, duration, full", [("f3", False, False), ("f4", True, False), ("f4", True, True)])
def test_phase_problem_equals_the_cached_one(name, duration, full):
    new, old = _formulations(duration, full)
    ctxs = _cycles(name)[:12 if full else None]
    for ctx in ctxs:
        ref = old.build(ctx)
        for _ in range(2):  # a miss (or an earlier phase's hit), then surely a hit
            got = new.build(ctx)
            assert "phase_maps" in got.data.meta, f"t = {ctx.t}: the fast path did not apply"
            _assert_same_problem(got.problem, ref.problem)
    assert new.phases.hits >= len(ctxs)


def test_phase_input_equals_the_window_input():
    from zmpmpc.formulations.mpc_phase import PhaseInput

    new, old = _formulations(True)
    for ctx in _cycles("f4")[:30]:
        a, b = new.build(ctx).data, old.build(ctx).data
        assert isinstance(a, PhaseInput)
        times = ctx.t + ctx.gains.T * np.arange(161)
        np.testing.assert_allclose(a.p_ref, ctx.plan.reference_zmp(times), rtol=0, atol=1e-13)
        np.testing.assert_allclose(a.p_ref, b.p_ref, rtol=0, atol=1e-13)
        np.testing.assert_allclose(a.g_time, b.g_time, rtol=0, atol=1e-13)
        # a hit reuses the ramp of the phase's first cycle: times ~10 s (ulp 2e-15 s) over T_dl = 0.1 s
        np.testing.assert_allclose(a.s_step, b.s_step, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(a.supports.i, b.supports.i)
        np.testing.assert_array_equal(a.supports.moves, b.supports.moves)
        np.testing.assert_array_equal(a.supports.center, b.supports.center)
        assert (a.m, a.nu_max, a.H, a.next_side) == (b.m, b.nu_max, b.H, b.next_side)
        np.testing.assert_array_equal(a.q0, b.q0)


@pytest.mark.parametrize("duration", [False, True])
def test_phase_decode_equals_first_zmp(duration):
    from zmpmpc.formulations.mpc import first_zmp
    from zmpmpc.qp import solve_problem

    new, _ = _formulations(duration)
    for ctx in _cycles("f4" if duration else "f3")[:25]:
        po = new.build(ctx)
        sol = solve_problem(po.problem, "daqp")
        assert sol.found
        pm = po.data.meta["phase_maps"]
        d1, nu1, p1 = pm.first_zmp(sol.x, po.data.meta["phase_out"])
        d2, nu2, p2 = first_zmp(sol.x, po.data, ctx.gains, footstep=True, duration=duration, weights=new.weights,
                                blocks=new.blocks)
        np.testing.assert_array_equal(d1, d2)
        assert nu1 == nu2
        np.testing.assert_allclose(p1, p2, rtol=0, atol=1e-12)


def test_f5_template_problem_equals_the_rebuilt_one():
    from zmpmpc.adjusters.qp import QPAdjuster

    for soft in (True, False):
        new, old = (QPAdjuster("f5", soft_area=soft, cached=c).formulation_impl for c in (True, False))
        for ctx in _cycles("f5")[:30]:
            for _ in range(2):  # the template's miss, then its hit
                _assert_same_problem_f5(new.build(ctx).problem, old.build(ctx).problem)


def _assert_same_problem_f5(A, B):
    for x, y in ((A.P, B.P), (A.q, B.q), (A.G, B.G), (A.h, B.h), (A.lb, B.lb), (A.ub, B.ub), (A.A, B.A), (A.b, B.b)):
        if y is None:
            assert x is None
            continue
        np.testing.assert_array_equal(np.isfinite(x), np.isfinite(y))
        fin = np.isfinite(y)
        assert float(np.max(np.abs(x[fin] - y[fin]), initial=0.0)) <= 1e-14


def test_landing_offsets_equal_the_offset_box():
    from zmpmpc.formulations.base import landing_offsets
    from zmpmpc.landing import LandingArea

    rng = np.random.default_rng(3)
    area = LandingArea()
    for _ in range(200):
        stance = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-np.pi, np.pi)])
        side = "left" if rng.random() < 0.5 else "right"
        nxt = stance[:2] + rng.uniform(-0.3, 0.3, 2)
        try:
            box = area.offset_box(stance, nxt, side)
        except ValueError:
            with pytest.raises(ValueError, match="non-empty"):
                landing_offsets(area, stance, nxt, side)
            continue
        want = box.rows(float(stance[2]), side)[1]
        np.testing.assert_allclose(landing_offsets(area, stance, nxt, side), want, rtol=0, atol=1e-15)


def test_deferred_gap_equals_the_problem_formula():
    from zmpmpc.formulations.mpc import MPCWeights
    from zmpmpc.qp import solve_problem

    new, _ = _formulations(True)
    assert isinstance(new.weights, MPCWeights)
    for ctx in _cycles("f4")[:10]:
        pr = new.build(ctx).problem
        sol = solve_problem(pr, "quadprog")
        want = pr.duality_gap(sol.x, sol.y, sol.z, sol.z_box)
        assert abs(sol.duality_gap - want) <= 1e-12 * max(1.0, abs(want))


def test_decoupled_f4_solve_equals_the_plain_solve():
    """MPCFormulation.solve (d = d' - c nu removes the d-nu coupling, an exact change of variables) gives the
    optimum of the plain solve: same found/status, d and nu within 1e-7 (the decision tolerance of
    test_qp_incremental; both are exact active-set solutions of a QP with cond(P) ~ 3e9, so they agree to
    ~1e-9 here), the same active rows, and residuals checked on the original problem."""
    from zmpmpc.qp import solve_problem

    new, _ = _formulations(True)
    n_active = 0
    for ctx in _cycles("f4")[:40]:
        po = new.build(ctx)
        a, b = new.solve(po, "daqp"), solve_problem(po.problem, "daqp")
        assert a.found and b.found and a.status == b.status
        i_d = 2 * po.problem.meta["nb"]
        np.testing.assert_allclose(a.x[i_d:i_d + 3], b.x[i_d:i_d + 3], rtol=0, atol=1e-7)
        act_a, act_b = a.z > 1e-9, b.z > 1e-9
        np.testing.assert_array_equal(act_a, act_b)
        n_active += int(act_a.sum())
        assert a.primal_residual <= 1e-6
    assert n_active > 0  # the set exercises active constraints


@pytest.mark.parametrize("name, duration", [("f3", False), ("f4", True)])
def test_compiled_cycle_equals_the_phase_path(name, duration):
    """mpc_phase.solve_phase (formulations/_phase_kernel: the phase QP written in C, solved by the Goldfarb-Idnani
    kernel, checked and decided in one call) against the Python phase path on the recorded cycles: the same QP to
    1e-12 relative; d and nu equal to DAQP's on that QP to 1e-7 (two exact solvers, cond(P) ~ 3e9: see the
    decoupled test above); the residuals equal to zmpmpc.qp.solve.check's on the kernel's answer; the decision
    (d, nu, p(k_s+1)) equal to PhaseMaps.first_zmp on the kernel's x to 1e-12 m."""
    from zmpmpc.formulations import _phase_kernel
    from zmpmpc.qp import solve_problem
    from zmpmpc.qp.backends import BackendResult
    from zmpmpc.qp.solve import check

    if _phase_kernel.load() is None:
        pytest.skip("no C compiler: the compiled cycle is not built")
    new, _ = _formulations(duration)
    ctxs = _cycles(name)[:40]
    for ctx in ctxs:
        ref = new.build(ctx)                     # the Python phase path (the phase's maps are built here on a miss)
        assert new.build_and_solve(ctx, "daqp") is None   # only the compiled solver has a fused cycle
        posed, sol = new.build_and_solve(ctx, "gi")
        _assert_same_problem(posed.problem, ref.problem)
        assert sol.found and sol.solver == "gi"
        other = solve_problem(ref.problem, "daqp")
        i_d = 2 * posed.problem.meta["nb"]
        k = 3 if duration else 2
        np.testing.assert_allclose(sol.x[i_d:i_d + k], other.x[i_d:i_d + k], rtol=0, atol=1e-7)
        py = check(posed.problem, BackendResult(x=sol.x, y=None, z=sol.z, z_box=sol.z_box, status="solved",
                                                solver_status="", solve_time_s=0.0), "gi")
        assert py.found == sol.found
        for a in ("obj", "primal_residual", "dual_residual", "duality_gap"):
            assert abs(getattr(py, a) - getattr(sol, a)) <= 1e-12 * max(1.0, abs(getattr(py, a))), a
        pm = posed.data.meta["phase_maps"]
        d1, nu1, p1 = pm.first_zmp(sol.x, posed.data.meta["phase_out"])
        d2, nu2, p2 = (np.array(v) for v in posed.data.meta["first_zmp"])
        np.testing.assert_array_equal(d1, d2)
        assert nu1 == nu2
        np.testing.assert_allclose(p2, p1, rtol=0, atol=1e-12)
        # the lazily computed fields of the PhaseInput are the window input's
        assert posed.data.m == ctx.m and posed.data.stance.tolist() == ctx.plan.footsteps[ctx.step].tolist()


def test_compiled_cycle_refuses_an_empty_landing_box_as_the_python_path():
    from types import SimpleNamespace

    from zmpmpc.formulations import _phase_kernel
    from zmpmpc.formulations.mpc_phase import PhaseSettings, build_phase, solve_phase

    if _phase_kernel.load() is None:
        pytest.skip("no C compiler: the compiled cycle is not built")
    new, _ = _formulations(True)
    ctx = _cycles("f4")[0]
    new.build(ctx)
    empty = SimpleNamespace(x_max=0.0, x_min=0.1, lateral_max=0.3, lateral_min=0.0)   # x_max < x_min
    settings = PhaseSettings(H=new.horizon, stride=new.stride, margin=new.margin, nu_max=new.nu_max, footstep=True,
                             duration=True, weights=new.weights)
    cm, cache = new._phase_cache(ctx.gains)
    with pytest.raises(ValueError, match="StepOffsetBox must be non-empty") as e_py:
        build_phase(cache, cm, ctx, settings, empty, "x")
    with pytest.raises(ValueError, match="StepOffsetBox must be non-empty") as e_c:
        solve_phase(cache, cm, ctx, settings, empty, "x")
    assert str(e_py.value) == str(e_c.value)


def test_compiled_cycle_hands_a_capped_solve_to_daqp():
    """Where the kernel reaches its iteration cap, build_and_solve answers with DAQP on the same QP (the decision then
    from the phase maps on DAQP's x), so a solver limit never becomes a fallback of the adjuster."""
    from zmpmpc.formulations import _phase_kernel
    from zmpmpc.qp import solve_problem

    if _phase_kernel.load() is None:
        pytest.skip("no C compiler: the compiled cycle is not built")
    new, _ = _formulations(True)
    capped = 0
    for ctx in _cycles("f4")[:15]:
        ref = new.build(ctx)
        pm = ref.data.meta["phase_maps"]
        sc = pm.kernel_args(new.weights)[4][1]          # [w_nu, Pr0s, tol, max_iter], read by every call
        old = sc[3]
        sc[3] = 1.0
        try:
            posed, sol = new.build_and_solve(ctx, "gi")
        finally:
            sc[3] = old
        want = solve_problem(ref.problem, "daqp")
        if "gi_status" in sol.info:
            capped += 1
            assert sol.found and sol.solver == "daqp" and "first_zmp" not in posed.data.meta
            np.testing.assert_allclose(sol.x, want.x, rtol=0, atol=1e-7 * max(1.0, float(np.abs(want.x).max())))
            adj = new.decode(ctx, posed, sol, "daqp")
            d, nu, p1 = pm.first_zmp(sol.x, posed.data.meta["phase_out"])
            np.testing.assert_allclose(adj.predicted_p_gen_next, p1, rtol=0, atol=1e-12)
    assert capped >= 10  # one iteration does not solve these QPs (their optima have 2-10 active rows)
