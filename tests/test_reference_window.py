"""The controller's designed-reference window (ReferenceWindow) against sampling the plan anew.

Every generation cycle of closed-loop runs (pushes that edit the plan's footsteps and durations, a
sideways walk, stepping in place, a plan without dual support) must see exactly the window
``plan.sample_grid(k_s, n_gen + N, T)`` would give, bit for bit; and most cycles must take the shifted
path evaluating only the new samples (else the test would compare sample_grid with itself).
"""

from __future__ import annotations

import numpy as np
import pytest

from zmpmpc.footsteps import FootstepPlan
from zmpmpc.control.closed_loop import closed_loop
from zmpmpc.control.controller import PatternController
from zmpmpc.control.reference_window import ReferenceWindow
from zmpmpc.plants.lipm.adapter import LIPMAdapter, LoopConfig
from zmpmpc.plants.lipm.plant import PlantConfig
from zmpmpc.studies.scenarios import PushSpec, push_plan, sideways_walk, stepping_in_place


class _Checked(ReferenceWindow):
    def __init__(self, n, T):
        super().__init__(n, T)
        self.cycles = 0
        self.mismatch: list[float] = []

    def at(self, plan, t):
        got = super().at(plan, t)
        want = plan.sample_grid(round(t / self.T), self.n, self.T)
        self.cycles += 1
        if not np.array_equal(got, want):
            self.mismatch.append(t)
        return got


def _run(plan, adjuster, disturbances=()):
    cfg = LoopConfig()
    ctl = PatternController(plan, adjuster, cfg.controller)
    win = _Checked(ctl.window.n, ctl.window.T)
    ctl.window = win
    res = closed_loop(ctl, LIPMAdapter(cfg, PlantConfig(), disturbances), plan.t_end + cfg.settle_time, "lipm")
    return res, win


def _no_dual_support(plan: FootstepPlan) -> FootstepPlan:
    return FootstepPlan(plan.footsteps, plan.sides, plan.durations, T_dl=0.0, t0=plan.t0,
                        zmp_local=plan.zmp_local)


CASES = [
    ("push-outward-all", push_plan, "all", lambda p: [PushSpec(direction="outward", fraction_bw=0.6).force(p)]),
    ("push-forward-duration", push_plan, "shift+duration", lambda p: [PushSpec(fraction_bw=0.6).force(p)]),
    ("sideways", sideways_walk, "all", lambda p: []),
    ("in-place", stepping_in_place, "none", lambda p: []),
    ("no-dual-support", lambda: _no_dual_support(push_plan()), "none", lambda p: []),
]


@pytest.mark.parametrize("name,make,adj,dist", CASES, ids=[c[0] for c in CASES])
def test_window_equals_plan_sample_every_cycle(name, make, adj, dist):
    plan = make()
    res, win = _run(plan, adj, dist(plan))
    assert win.mismatch == []
    assert win.cycles == len(res.cycles)
    edits = sum(1 for c in res.cycles if np.any(c.applied_delta != 0) or c.extension_samples > 0)
    # only the first cycle and cycles after an edit resample (an edit sets the window after the change)
    assert win.resampled <= 1 + edits
    # a shifted cycle evaluates only its new samples: two per 20 ms cycle (T = 10 ms), more only
    # where the loop skipped cycles; never the 162 of a resample
    shifted = win.cycles - win.resampled
    assert shifted > 0.9 * win.cycles
    assert 2 * shifted <= win.evaluated <= 3 * shifted


def test_window_resamples_after_an_edit_and_a_time_jump():
    plan = push_plan()
    w = ReferenceWindow(162, 0.01)
    k = round(plan.t0 / 0.01) + 100
    t = k * 0.01
    assert np.array_equal(w.at(plan, t), plan.sample_grid(k, 162, 0.01)) and w.resampled == 1
    assert np.array_equal(w.at(plan, t + 0.02), plan.sample_grid(k + 2, 162, 0.01)) and w.resampled == 1
    plan.move_step(3, np.array([0.05, -0.02]))
    assert np.array_equal(w.at(plan, t + 0.04), plan.sample_grid(k + 4, 162, 0.01)) and w.resampled == 2
    assert np.array_equal(w.at(plan, t + 0.5), plan.sample_grid(k + 50, 162, 0.01))
    assert w.resampled == 2  # 46 samples ahead: still a shift
    assert np.array_equal(w.at(plan, t + 3.0), plan.sample_grid(k + 300, 162, 0.01)) and w.resampled == 3


def test_window_survives_the_ring_wrap():
    """Hundreds of 2-sample shifts run through the 4 n ring several times; every window equals
    the grid samples (the copy back to the ring's front keeps the rows)."""
    plan = push_plan()
    w = ReferenceWindow(162, 0.01)
    k0 = round(plan.t0 / 0.01)
    for j in range(0, 1200, 2):
        assert np.array_equal(w.at(plan, (k0 + j) * 0.01), plan.sample_grid(k0 + j, 162, 0.01)), j
    assert w.resampled == 1


def test_grid_samples_equal_plan_sample_up_to_the_time_rounding():
    """sample_grid(k, n, T) is the designed reference of sample(k T, n, T) at times that differ
    only in their rounding (|k T + i T - (k + i) T| <= a few ulp of t): equal to 1e-12 m, exactly
    equal away from the dual-support transitions; an off-grid cycle time is sampled as sample()."""
    plan = push_plan()
    k = round(plan.t0 / 0.01) + 37
    a, b = plan.sample_grid(k, 400, 0.01), plan.sample(k * 0.01, 400, 0.01)
    assert np.max(np.abs(a - b)) < 1e-12
    w = ReferenceWindow(162, 0.01)
    t = k * 0.01 + 0.003
    assert np.array_equal(w.at(plan, t), plan.sample(t, 162, 0.01)) and w.k is None


def test_a_copied_window_keeps_shifting_exactly():
    """copy.deepcopy (the push tables' snapshots) and pickle of a window in use, copied with its plan
    as a controller copy does: the copy's element writes must land in its own ring, so its later
    windows equal the grid samples without a resample; the original is untouched by the copy's shifts."""
    import copy
    import pickle

    plan = push_plan()
    k0 = round(plan.t0 / 0.01) + 20
    w = ReferenceWindow(162, 0.01)
    for j in range(0, 40, 2):
        w.at(plan, (k0 + j) * 0.01)
    before = w.values.copy()
    for plan_c, c in (copy.deepcopy((plan, w)), pickle.loads(pickle.dumps((plan, w)))):
        for j in range(40, 400, 2):
            assert np.array_equal(c.at(plan_c, (k0 + j) * 0.01), plan.sample_grid(k0 + j, 162, 0.01)), j
        assert c.resampled == w.resampled
    assert np.array_equal(w.values, before)
