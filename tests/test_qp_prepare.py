"""QPAdjuster.prepare (the pattern controller's call before a walk): what it makes covers the walk's deciding
cycles, and it changes nothing the walk decides.

On a pushed LIPM walk of the push-table gait (0.85 BW backward at 20 % of step 3: extensions and footstep changes):
* with the process-wide caches empty, a walk's run calls prepare once (PatternController.start), and the
  walk's deciding cycles then find every f3/f4 phase map prepared (no cache miss during the walk: a miss is a
  phase whose first cycle would cost ~0.6 ms instead of ~0.15 ms) and every f5 template;
* the same walk with prepare disabled (the caches built by the walk itself, as before prepare existed) gives the
  same plan edits, strategies and fallbacks, and the same logs to 1e-9 m (the maps of a phase are a function of
  its key; prepared at other cycle times they can differ from the walk's own in the last bits only).
"""

from __future__ import annotations

import numpy as np
import pytest

PUSH = ("backward", 0.2, 0.85)  # (direction, phase, fraction of body weight) at step 3: all three recover (push table)


def _fresh_caches():
    from zmpmpc.formulations import f5_adjustment, mpc_phase

    mpc_phase._SHARED.clear()
    f5_adjustment._TABLES.clear()


def _walk(formulation: str, prepare: bool):
    from zmpmpc.adjusters.qp import QPAdjuster
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.scenarios import PushSpec, push_plan

    class Adjuster(QPAdjuster):
        made = -1

        def prepare(self, *args, **kw):  # type: ignore[override]
            self.made = super().prepare(*args, **kw) if prepare else 0
            return self.made

    _fresh_caches()
    adj = Adjuster(formulation=formulation, time_budget_s=np.inf)
    plan = push_plan()
    d, ph, bw = PUSH
    res = run(plan, adj, disturbances=[PushSpec(step=3, phase=ph, fraction_bw=bw, direction=d).force(plan)])
    return res, adj


@pytest.mark.parametrize("formulation", ["f3", "f4", "f5"])
def test_prepare_covers_the_walks_deciding_cycles(formulation):
    res, adj = _walk(formulation, prepare=True)
    assert res.status == "ok"
    assert adj.made > 0 and adj.stats["solves"] >= 10
    impl = adj.formulation_impl
    if formulation == "f5":
        n0 = len(impl._per_m)
        assert n0 == adj.made                                  # nothing made during the walk
    else:
        assert impl.phases.misses == adj.made                  # every phase map the walk asked for was prepared
        assert impl.phases.hits >= adj.stats["solves"]


def test_prepare_is_memoised_per_plan_and_makes_what_build_would():
    """A second preparation of the same plan (another adjuster, a copy of the plan) makes nothing; the maps it
    made are the ones a build at those cycles finds (hits, no miss)."""
    from zmpmpc.adjusters.base import AdjustmentContext
    from zmpmpc.adjusters.qp import QPAdjuster
    from zmpmpc.footsteps import Sole
    from zmpmpc.generator import CoMState
    from zmpmpc.studies.scenarios import push_plan
    from zmpmpc.preview import preview_gains

    _fresh_caches()
    plan, gains, sole = push_plan(), preview_gains(), Sole()
    times = [plan.t0 + 0.02 * j for j in range(int(plan.t_end / 0.02))]
    a = QPAdjuster(formulation="f3")
    made = a.prepare(plan, gains, sole, times, (0.0, 0.8))
    assert made > 20
    assert QPAdjuster(formulation="f3").prepare(plan.copy(), gains, sole, times, (0.0, 0.8)) == 0
    cache = a.formulation_impl.phases
    m0 = cache.misses
    ts = plan.step_start_times()
    built = 0
    for t in times:
        n = plan.step_index(t)
        if n + 1 >= plan.n_steps or plan.standing[n]:
            continue
        a_, b_ = ts[n] + plan.T_dl / 2, ts[n + 1] - plan.T_dl / 2
        if not (a_ <= t <= b_):
            continue
        ctx = AdjustmentContext(t=t, state=CoMState(q=np.zeros((3, 2)), u_prev=np.zeros(2)), plan=plan, gains=gains,
                                generator=None, step=n, m=int(round((ts[n + 1] - t) / gains.T)),
                                single_support_phase=float((t - a_) / (b_ - a_)), p_gen_next=np.zeros(2), sole=sole)
        built += a.formulation_impl.build(ctx).data.meta.get("phase_maps") is not None
    assert built > 20 and cache.misses == m0


@pytest.mark.parametrize("formulation", ["f4", "f5"])
def test_prepare_changes_nothing_the_walk_decides(formulation):
    a, adj_a = _walk(formulation, prepare=True)
    b, adj_b = _walk(formulation, prepare=False)
    assert adj_a.made > 0 and adj_b.made == 0
    assert a.status == b.status == "ok"
    assert adj_a.stats == adj_b.stats
    fa, fb = a.plan_final, b.plan_final
    np.testing.assert_allclose(fa.footsteps, fb.footsteps, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(fa.durations, fb.durations)
    assert [c.strategy for c in a.cycles] == [c.strategy for c in b.cycles]
    for name in ("com", "zmp_generated", "zmp_measured"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=0, atol=1e-9, err_msg=name)


def test_prepare_can_be_switched_off():
    from zmpmpc.adjusters.qp import QPAdjuster
    from zmpmpc.footsteps import Sole
    from zmpmpc.studies.scenarios import push_plan
    from zmpmpc.preview import preview_gains

    _fresh_caches()
    plan = push_plan()
    times = [plan.t0 + 0.02 * j for j in range(200)]
    assert QPAdjuster(formulation="f4", prepare_plan=False).prepare(plan, preview_gains(), Sole(), times) == 0
    assert QPAdjuster(formulation="f4").prepare(plan, preview_gains(), Sole(), times) > 0
