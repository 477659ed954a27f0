"""QPAdjuster: decisions through the adjuster interface and the analytic fallback."""

import numpy as np
import pytest

from zmpmpc.adjusters.base import AdjustmentContext
from zmpmpc.adjusters.fallback import FallbackReason
from zmpmpc.adjusters.qp import QPAdjuster
from zmpmpc.footsteps import Sole, walk_forward
from zmpmpc.generator import PreviewGenerator
from zmpmpc.preview import preview_gains
from zmpmpc.formulations.common import nominal_state


def _ctx(push=(0.0, 0.0), shift=(0.0, 0.0)):
    g = preview_gains()
    plan = walk_forward(4)
    ts = plan.step_start_times()
    t = ts[2] + 0.3
    st = nominal_state(plan, g, t, push)
    gen = PreviewGenerator(g)
    p1 = gen.next_zmp(st, plan.sample(t, g.N + 1, g.T)) + np.asarray(shift)
    lo, hi = plan.single_support_interval(2)
    return AdjustmentContext(t=t, state=st, plan=plan, gains=g, generator=gen, step=2,
                             m=int(round((ts[3] - t) / g.T)), single_support_phase=(t - lo) / (hi - lo),
                             p_gen_next=p1, sole=Sole())


def test_qp_adjuster_moves_the_step_like_eq26():
    ctx = _ctx(shift=(0.09, 0.0))  # p_gen pushed beyond the front of the permissible area
    adj = QPAdjuster("f5", nu_max=0, time_budget_s=np.inf).adjust(ctx)  # no wall-time fallback
    assert adj.fallback is None and adj.strategy == "qp"
    assert adj.delta_next_step[0] < 0 or adj.delta_next_step[0] > 0
    # the prediction lies on the permissible area
    assert abs(adj.predicted_p_gen_next[0] - ctx.plan.footsteps[2, 0]) <= Sole().half_extents(0.03)[0] + 1e-6


def test_fallback_on_infeasible():
    ctx = _ctx(shift=(0.0, -2.0))  # 2 m outside: nothing in the landing/timing ranges fixes it
    adj = QPAdjuster("f5", soft_area=False, time_budget_s=np.inf).adjust(ctx)
    assert adj.fallback in (FallbackReason.INFEASIBLE, FallbackReason.FAILED)
    assert adj.fallback is not None and adj.strategy != "qp" and adj.info["fallback_detail"].startswith("QP")
    # the soft area (default) answers with the closest correction instead: the longest extension
    soft = QPAdjuster("f5", time_budget_s=np.inf).adjust(ctx)
    assert soft.fallback is None and soft.extension_samples == 40


def test_fallback_on_overrun():
    ctx = _ctx(shift=(0.09, 0.0))
    adj = QPAdjuster("f5", time_budget_s=1e-9).adjust(ctx)
    assert adj.fallback is FallbackReason.TIME_BUDGET and "overran" in adj.info["fallback_detail"]


def test_fallback_on_failed_solver():
    ctx = _ctx(shift=(0.09, 0.0))
    adj = QPAdjuster("f5", solver="osqp", max_iter=1, polishing=False).adjust(ctx)
    assert adj.fallback in (FallbackReason.MAX_ITER, FallbackReason.INACCURATE)


@pytest.mark.parametrize("form", ["f3", "f4"])
def test_mpc_adjusters_correct_in_the_direction_of_the_push(form):
    """A forward (backward) velocity error of 0.5 m/s takes p_gen(k_s+1) 0.12 m past the toe (heel):
    the MPC answers with the next footstep moved forward (backward), in x only, by more than the
    excess over the permissible area (0.124 - 0.079 m)."""
    for v, sign in ((0.5, 1.0), (-0.5, -1.0)):
        adj = QPAdjuster(form, horizon=60, n_blocks=8, time_budget_s=1.0).adjust(_ctx(push=(v, 0.0)))
        assert adj.fallback is None and adj.strategy == "qp", adj.info
        d = adj.delta_next_step
        assert sign * d[0] > 0.124 - (Sole().length / 2 - 0.03), d
        assert abs(d[1]) < 0.25 * abs(d[0])
        assert adj.extension_samples >= 0


def test_bad_arguments():
    with pytest.raises(ValueError, match="formulation"):
        QPAdjuster("f9")
    with pytest.raises(ValueError, match="installed solvers"):
        QPAdjuster(solver="nope")


def test_push_table_qp_rows_count_fallbacks():
    from zmpmpc.studies.push_table import CountingAdjuster, PushTableSpec, fallback_key, make_adjuster

    cells = PushTableSpec(directions=("forward",), phases=(0.5,), adjusters=("none", "all", "qp", "qp-f3")).cells()
    assert [c.adjuster for c in cells] == ["none", "all", "qp", "qp-f3"]
    with pytest.raises(ValueError, match="QP row"):
        PushTableSpec(adjusters=("qp-f9",))
    ad = make_adjuster("qp-f5-hard")
    assert isinstance(ad, CountingAdjuster) and make_adjuster("all") == "all"
    ad.adjust(_ctx(shift=(0.0, -2.0)))          # infeasible: falls back, counted by reason
    assert sum(ad.fallbacks.values()) == 1 and list(ad.fallbacks)[0] in ("QP failed", "QP infeasible")
    assert fallback_key(FallbackReason.TIME_BUDGET) == "time budget"
    with pytest.raises(ValueError):
        fallback_key("solve overran the budget (3000 us > 2000 us)")  # free text is no longer parsed


@pytest.mark.parametrize("form", ["f3", "f4", "f5"])
def test_deadband_keeps_the_plan_inside_the_permissible_area(form):
    ctx = _ctx()  # undisturbed: p_gen(k_s+1) inside the permissible area
    adj = QPAdjuster(form, horizon=60, n_blocks=8, time_budget_s=1.0).adjust(ctx)
    assert adj.strategy == "shift" and "deadband" in adj.info["reason"]
    assert adj.extension_samples == 0 and not np.any(adj.delta_next_step)
    np.testing.assert_allclose(adj.predicted_p_gen_next, ctx.p_gen_next)
    # outside the area the QP decides as before
    out = QPAdjuster(form, horizon=60, n_blocks=8, time_budget_s=1.0).adjust(_ctx(shift=(0.09, 0.0)))
    assert "reason" not in out.info and out.fallback is None


def test_without_deadband_the_mpc_decides_on_an_undisturbed_walk():
    ctx = _ctx()
    adj = QPAdjuster("f4", horizon=60, n_blocks=8, time_budget_s=1.0, deadband=False).adjust(ctx)
    assert "reason" not in adj.info and adj.fallback is None and "status" in adj.info


def test_enumeration_candidates():
    from zmpmpc.adjusters.qp import enumeration_candidates

    assert enumeration_candidates(3.2, 40) == [0, 4, 6, 8, 12]
    assert enumeration_candidates(20.0, 40) == [0, 20, 30, 40]
    with pytest.raises(ValueError, match="timing"):
        QPAdjuster("f4", timing="exact")


def test_f4_enumerated_timing_picks_a_candidate():
    ctx = _ctx(push=(0.0, -0.25), shift=(0.0, -0.06))  # beyond l_o: the extension is the remedy
    lin = QPAdjuster("f4", horizon=60, n_blocks=8, time_budget_s=1.0).adjust(ctx)
    enum = QPAdjuster("f4", horizon=60, n_blocks=8, time_budget_s=1.0, timing="enumerated").adjust(ctx)
    assert enum.fallback is None, enum.info
    assert lin.extension_samples > 0
    assert enum.info["nu_linear"] == pytest.approx(lin.info["nu_continuous"])
    assert enum.extension_samples in enum.info["nu_candidates"] and enum.extension_samples > 0


def test_window_option_lets_the_qp_act_after_80_percent():
    """A forward push at 80 % of single support: with the paper's 0-80 % window f4 can no longer move
    the pushed step's next foot and falls at 0.78 bw (its table value is 0.732); with window=(0, 1)
    it moves it (limited by the swing redesign) and survives (table value 0.829)."""
    import math

    from zmpmpc.plants.lipm.adapter import LoopConfig, run
    from zmpmpc.studies.scenarios import PushSpec, push_plan

    def go(**kw):
        plan = push_plan()
        spec = PushSpec(step=3, phase=0.8, duration_fraction=0.1, fraction_bw=0.78, direction="forward")
        return run(plan, QPAdjuster("f4", time_budget_s=math.inf, **kw), disturbances=[spec.force(plan)],
                   loop=LoopConfig.of(log_cycles=True))

    assert not go().survived
    assert go(window=(0.0, 1.0)).survived
    with pytest.raises(ValueError, match="window must be"):
        QPAdjuster("f4", window=(0.5, 0.2))
