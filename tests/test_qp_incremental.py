"""The QP adjusters decide as the rebuild-every-cycle code did, on recorded closed-loop cycles.

``tests/data/qp_cycles.npz`` was written by ``bench/record_qp_cycles.py`` from the code before
the cached/updated QP path (commit 1b80f34): pushed push-table walks, every cycle of the Sec. VI
window, with the context and the decision. Each test replays one configuration's contexts through
a fresh :class:`QPAdjuster` (default: the cached path) and requires the same decision: the same
integer extension and strategy, the same fallback reason, and the footstep change and predicted
p_gen(k_s+1) within 1e-7 m (the adjuster zeroes |d| < 1e-7 m; the solvers are active-set
methods, exact for a given active set, so a difference above that means another active set).
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "bench"))

DATA = pathlib.Path(__file__).parent / "data" / "qp_cycles.npz"
CONFIGS = {
    "f5": dict(formulation="f5"),
    "f5_hard": dict(formulation="f5", soft_area=False),
    "f3": dict(formulation="f3"),
    "f4": dict(formulation="f4"),
    "f4_enum": dict(formulation="f4", timing="enumerated"),
}
TOL_M = 1e-7


def _cycles(name: str):
    """(context, recorded decision) of every recorded cycle of ``name`` (bench/record_qp_cycles.load)."""
    from record_qp_cycles import load

    return load(DATA, name, solved_only=False, with_decisions=True)


def _recorded_class(reason: str) -> str:
    """The push-table label of a recorded reason text (what ``fallback_key`` parsed before the
    typed ``Adjustment.fallback``): "QP <status>", "time budget" or "build error"."""
    if not reason:
        return ""
    if reason.startswith("solve overran"):
        return "time budget"
    if reason.startswith("formulation could not be built"):
        return "build error"
    return reason.split(":")[0].strip()


@pytest.mark.parametrize("name,solver", [(n, None) for n in CONFIGS] +
                         [(n, "active_set") for n in ("f3", "f4", "f4_enum")])
def test_decisions_equal_the_recorded_ones(name, solver):
    """``solver``: None, the default of the configuration; "active_set", the project's own active-set
    solver of the condensed MPC (mpc_active_set, the active set carried between cycles): the same
    decisions as the recording (made with DAQP through qpsolvers)."""
    from zmpmpc.adjusters.qp import QPAdjuster

    adj = QPAdjuster(time_budget_s=np.inf, **CONFIGS[name], **({} if solver is None else {"solver": solver}))
    cycles = _cycles(name)
    n_solved = 0
    for ctx, want in cycles:
        got = adj.adjust(ctx)
        where = f"{name} t = {ctx.t:.3f} s"
        assert got.extension_samples == want["nu"], where
        # the recording labelled a fallback "qp-fallback:<analytic strategy>"; that is now the strategy
        # plus the typed ``fallback`` (checked below)
        assert got.strategy == want["strategy"].removeprefix("qp-fallback:"), where
        assert (got.fallback is not None) == want["strategy"].startswith("qp-fallback:"), where
        assert np.max(np.abs(got.delta_next_step - want["delta"])) <= TOL_M, where
        assert np.max(np.abs(got.predicted_p_gen_next - want["predicted"])) <= TOL_M, where
        got_class, want_class = ("" if got.fallback is None else got.fallback.value), _recorded_class(want["fallback"])
        if adj.solver == "gi" and want_class == "QP failed":
            # the recording's f5 solver (quadprog through qpsolvers) reports inconsistent rows as a failure; the
            # compiled Goldfarb-Idnani solver names them infeasible (the hard-area f5 cycles): the same fallback
            want_class = "QP infeasible"
        assert got_class == want_class, where
        n_solved += want["solved"]
    # the set exercises the solving path, not only the deadband
    assert n_solved >= 50, f"{name}: only {n_solved} recorded cycles solved a QP"


def _window_cycles(name: str, k: int = 25):
    return [c for c, w in _cycles(name) if w["solved"]][:k]


def test_window_input_equals_the_plan_copies():
    """mpc_input_window (one reference evaluation) against mpc_input_from_plan (plan copies):
    the same constrained samples, p_ref bitwise, s_step and g_time to 1e-13 m (rounding of
    coordinates ~1 m), and f4 (b)'s shifted table equal to the plan-copy timing_table."""
    from zmpmpc.formulations import f4_duration as f4
    from zmpmpc.formulations.common import InputSettings, mpc_input_from_plan, mpc_input_window

    cfg = InputSettings(stride=5, nu_max=40, delay_following=True)
    for ctx in _window_cycles("f4"):
        a = mpc_input_from_plan(ctx.plan, ctx.state, ctx.t, ctx.gains, 160, cfg)
        b = mpc_input_window(ctx.plan, ctx.state, ctx.t, ctx.gains, 160, cfg)
        assert b is not None
        assert [s.i for s in a.supports] == [s.i for s in b.supports]
        assert [s.moves_with_step for s in a.supports] == [s.moves_with_step for s in b.supports]
        assert (a.m, a.nu_max) == (b.m, b.nu_max)
        np.testing.assert_array_equal(a.p_ref, b.p_ref)
        np.testing.assert_allclose(b.s_step, a.s_step, rtol=0, atol=1e-13)
        np.testing.assert_allclose(b.g_time, a.g_time, rtol=0, atol=1e-13)
        cand = [0, 3, 7, 12]
        tab = f4.timing_table(ctx.plan, ctx.t, ctx.gains, 160, a.nu_max, shift_following=True, candidates=cand)
        np.testing.assert_allclose(f4.shifted_table(b.p_ref, cand), tab, rtol=0, atol=1e-13)


@pytest.mark.parametrize("duration", [False, True])
def test_cached_problem_equals_the_rebuilt_one(duration):
    """build_problem_cached against build_problem on the same input: P, q, G, h to 1e-12 relative
    (the same rows in the same order; products associated differently), the constant too."""
    from zmpmpc.formulations import mpc
    from zmpmpc.formulations.common import InputSettings, geometric_blocks, mpc_input_from_plan
    from zmpmpc.landing import StepOffsetBox

    w, bl = mpc.MPCWeights(w_slack=1e4), geometric_blocks(160, 16)
    for ctx in _window_cycles("f4", 10):
        inp = mpc_input_from_plan(ctx.plan, ctx.state, ctx.t, ctx.gains, 160, InputSettings(stride=5, nu_max=40))
        kw = dict(footstep=True, duration=duration, weights=w, blocks=bl, landing=StepOffsetBox(0.1, 0.05, 0.08, 0.0))
        A, B = mpc.build_problem(inp, ctx.gains, **kw), mpc.build_problem_cached(inp, ctx.gains, **kw)
        for x, y in ((A.P, B.P), (A.q, B.q), (A.G, B.G), (A.h, B.h), (A.lb, B.lb), (A.ub, B.ub)):
            if x is None:  # no box without the duration variable (soft constraints: lb on s only)
                assert y is None
                continue
            assert x.shape == y.shape
            fin = np.isfinite(x)
            np.testing.assert_array_equal(fin, np.isfinite(y))
            assert np.max(np.abs(x[fin] - y[fin]), initial=0.0) <= 1e-12 * max(1.0, np.max(np.abs(x[fin]), initial=0.0))
        assert abs(A.meta["const"] - B.meta["const"]) <= 1e-12 * max(1.0, A.meta["const"])


def test_cached_f5_problem_equals_the_rebuilt_one():
    from zmpmpc.adjusters.qp import QPAdjuster

    for soft in (True, False):
        new, old = (QPAdjuster("f5", soft_area=soft, cached=c).formulation_impl for c in (True, False))
        for ctx in _window_cycles("f5", 15):
            A, B = old.build(ctx).problem, new.build(ctx).problem
            for x, y in ((A.P, B.P), (A.q, B.q), (A.G, B.G), (A.h, B.h), (A.lb, B.lb), (A.ub, B.ub)):
                np.testing.assert_array_equal(np.isfinite(x), np.isfinite(y))
                fin = np.isfinite(x)
                assert np.max(np.abs(x[fin] - y[fin]), initial=0.0) <= 1e-14
