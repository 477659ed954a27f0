"""A rollout resumed from a snapshot of the pre-push prefix equals the rollout run from t0, bit for bit.

The push tables run the part of a cell's rollouts before the push once and resume every bisection
rollout from a copy (``LoopRun.snapshot``) with the push added (``LIPMAdapter.add_disturbances``).
Before the push starts its force acted on no tick, so the resumed rollout must perform the same
floating-point operations as the full one: every log is compared with np.array_equal (no tolerance).
"""

from __future__ import annotations

import numpy as np
import pytest

from zmpmpc.plants.lipm.adapter import LoopConfig, run, start_run
from zmpmpc.plants.lipm.plant import CoMShift, Force, PlantConfig, VelocityChange
from zmpmpc.studies.push_table import Cell, _PREFIX, bisect_cell, lipm_rollout
from zmpmpc.studies.scenarios import PushSpec, push_plan

LOGS = ("t", "com", "vel", "zmp_designed", "zmp_generated", "zmp_measured", "zmp_demanded", "capture_point")


def _assert_same(a, b):
    assert (a.status, a.reason, a.t_end) == (b.status, b.reason, b.t_end)
    for key in LOGS:
        assert np.array_equal(getattr(a, key), getattr(b, key), equal_nan=True), key
    assert np.array_equal(a.signals["saturated"], b.signals["saturated"])
    assert [(c.t, c.strategy, c.applied_delta.tolist(), c.extension_samples) for c in a.cycles] == \
        [(c.t, c.strategy, c.applied_delta.tolist(), c.extension_samples) for c in b.cycles]
    assert np.array_equal(a.plan_final.footsteps, b.plan_final.footsteps)
    assert np.array_equal(a.plan_final.durations, b.plan_final.durations)


@pytest.mark.parametrize("cell,fraction", [
    (Cell("forward", 0.5, "all"), 0.6),          # survives with footstep changes
    (Cell("outward", 0.2, "shift+duration"), 0.55),  # step extension
    (Cell("inward", 0.8, "offline"), 0.3),       # no regeneration
    (Cell("backward", 0.5, "shift"), 1.2),       # falls (saturated blocks, per-tick fall path)
    (Cell("forward", 0.2, "all"), 0.0),          # the unpushed rollout from the prefix
])
def test_rollout_from_the_shared_prefix_equals_the_full_rollout(cell, fraction):
    full, _ = lipm_rollout(cell, fraction, share_prefix=False)
    resumed, _ = lipm_rollout(cell, fraction, share_prefix=True)
    _assert_same(resumed, full)
    again, _ = lipm_rollout(cell, fraction, share_prefix=True)  # the prefix itself is not consumed
    _assert_same(again, full)


def test_prefix_is_shared_by_directions_and_magnitudes_of_one_configuration_and_phase():
    _PREFIX.clear()
    lipm_rollout(Cell("forward", 0.5, "shift"), 0.3)
    lipm_rollout(Cell("inward", 0.5, "shift"), 0.9)
    lipm_rollout(Cell("inward", 0.2, "shift"), 0.9)
    assert sorted(k[2] for k in _PREFIX) == [0.2, 0.5]


def test_a_later_prefix_continued_from_an_earlier_one_gives_the_full_rollout():
    """The prefix of phase 0.8 is built by continuing a copy of the row's phase-0.2 prefix."""
    _PREFIX.clear()
    early, late = Cell("outward", 0.2, "all"), Cell("outward", 0.8, "all")
    lipm_rollout(early, 0.4)
    p02 = _PREFIX[("all", 3, 0.2, 0.1)]
    k02 = p02.k
    resumed, _ = lipm_rollout(late, 0.5)
    assert _PREFIX[("all", 3, 0.8, 0.1)].k > k02 == p02.k  # continued a copy, the earlier one kept
    _assert_same(resumed, lipm_rollout(late, 0.5, share_prefix=False)[0])
    _assert_same(lipm_rollout(early, 0.4)[0], lipm_rollout(early, 0.4, share_prefix=False)[0])


def test_snapshot_with_noise_lag_and_impulses_resumes_bit_for_bit():
    plan = push_plan()
    pc = PlantConfig(zmp_lag=0.04, noise_com=1e-3, noise_vel=1e-3, noise_zmp=2e-3)
    push = PushSpec(fraction_bw=0.5, phase=0.2).force(plan)
    late = [push, CoMShift(t=4.2, delta=(0.01, -0.02)), VelocityChange(t=4.5, delta=(0.05, 0.0))]
    full = run(plan, "all", plant_config=pc, disturbances=late, seed=7)
    r = start_run(plan, "all", plant_config=pc, seed=7)
    k = r.tick_of(push.t)
    assert k % r.gen_every == 0 and r.t0 + k * r.dt <= push.t < r.t0 + (k + r.gen_every) * r.dt
    assert not r.advance(k)
    snap = r.snapshot()
    snap.plant.add_disturbances(late)
    assert snap.advance()
    _assert_same(snap.result(), full)
    r.advance()  # the original continues without the disturbances, untouched by its copy
    _assert_same(r.result(), run(plan, "all", plant_config=pc, seed=7))


def test_per_tick_path_snapshot_resumes_bit_for_bit():
    plan = push_plan()
    cfg = LoopConfig.of(block_steps=False)
    push = PushSpec(fraction_bw=0.7, direction="inward").force(plan)
    full = run(plan, "all", loop=cfg, disturbances=[push])
    r = start_run(plan, "all", loop=cfg)
    r.advance(r.tick_of(push.t))
    s = r.snapshot()
    s.plant.add_disturbances([push])
    s.advance()
    _assert_same(s.result(), full)


def test_a_disturbance_before_the_ticks_already_run_is_refused():
    plan = push_plan()
    r = start_run(plan, "none")
    r.advance(r.tick_of(2.0))
    t_now = r.plant.time
    with pytest.raises(ValueError, match="disturbance time must be >"):
        r.plant.add_disturbances([Force(t=t_now - 0.002, duration=0.05, force=(10.0, 0.0))])
    with pytest.raises(ValueError, match="disturbances must be"):
        r.plant.add_disturbances([(1.0, 2.0)])
    with pytest.raises(ValueError, match="has not ended"):
        r.result()


def test_bisection_with_the_shared_prefix_matches_the_full_rollouts():
    """One whole cell: the bisection decides on the same survivals with either path."""
    cell = Cell("inward", 0.5, "shift+position", tol=0.05)
    got = bisect_cell(cell)
    lo, hi = 0.0, cell.upper
    ok_hi = lipm_rollout(cell, hi, share_prefix=False)[0].survived
    assert not ok_hi and lipm_rollout(cell, 0.0, share_prefix=False)[0].survived
    while hi - lo > cell.tol:
        mid = 0.5 * (lo + hi)
        if lipm_rollout(cell, mid, share_prefix=False)[0].survived:
            lo = mid
        else:
            hi = mid
    assert (got.max_push_bw, got.upper_failed_bw) == (lo, hi)
