"""The paper's loop on the MuJoCo HRP-2: regeneration from the estimated actual state (Sec. IV)
with the stabiliser, pushes the strategies save, faults that never stop the loop."""

import numpy as np
import pytest

pytest.importorskip("placo")
pytest.importorskip("mujoco")

from zmpmpc.adjusters.base import NoAdjustment  # noqa: E402
from zmpmpc.studies.push_table import Cell, make_adjuster  # noqa: E402
from zmpmpc.control.closed_loop import Status  # noqa: E402
from zmpmpc.studies.robot_push import survives_on_robot  # noqa: E402
from zmpmpc.plants.hrp2.adapter import WalkConfig, walk, walk_plan  # noqa: E402


@pytest.fixture(scope="module")
def undisturbed():
    return walk(walk_plan(n_steps=4), "all")


def test_measured_state_regeneration_is_the_default_and_walks(undisturbed):
    cfg = WalkConfig()
    assert cfg.estimator == "measured" and cfg.stabilizer is not None and cfg.pattern.regenerate
    r = undisturbed
    assert r.status == "ok", r.reason
    # the estimate the pattern is regenerated from is the robot's actual CoM to ~1 mm
    est, true = r.signals["com_estimated"], r.com
    m = np.isfinite(est[:, 0])
    assert np.sqrt(np.mean(np.sum((est[m] - true[m]) ** 2, axis=1))) < 2e-3
    # the stabilised robot follows the generated ZMP: median < 2.5 cm (the sole is 13.8 cm wide)
    assert r.zmp_error()["median"] < 0.025, r.zmp_error()


def test_no_footstep_change_without_a_push(undisturbed):
    """The robot's 20-80 % adjustment window: the lift-off ZMP-transfer transient must not move
    steps (with the paper's 0-80 % it moved the next footstep up to the landing-area bound)."""
    r = undisturbed
    assert not any(c.strategy in ("position", "duration") for c in r.cycles), r.strategies_used()
    np.testing.assert_array_equal(r.plan_final.footsteps, r.plan_initial.footsteps)


def test_the_strategies_save_a_push_that_shift_alone_does_not():
    """Forward push of 0.5 bw for 0.07 s at mid single support of step 3: 'shift' (strategy a
    alone) falls, 'all' (a + b + c, Sec. VI) survives by moving the next footstep forward
    (bisection to 1/32 bw with the default loop: shift 0.438, all 0.500; docs/wholebody.md)."""
    cell = Cell("forward", 0.5, "shift", plant="mujoco")
    r_shift = survives_on_robot(cell, 0.5, make_adjuster("shift"))
    r_all = survives_on_robot(Cell("forward", 0.5, "all", plant="mujoco"), 0.5, make_adjuster("all"))
    assert r_shift.status == "fallen", r_shift.reason
    assert r_all.status == "ok", r_all.reason
    moved = r_all.plan_final.footsteps[4, 0] - r_all.plan_initial.footsteps[4, 0]
    assert moved > 0.02  # the next footstep went forward, the direction of the push


class _Raises(NoAdjustment):
    name = "raises"

    def adjust(self, context):
        raise RuntimeError("boom")


class _FailingIK:
    """A WholeBodyIK whose solve raises on every 50th call."""

    def __init__(self):
        from zmpmpc.plants.hrp2.ik import WholeBodyIK

        self._ik = WholeBodyIK()
        self.calls = 0

    def __getattr__(self, name):
        return getattr(self._ik, name)

    def solve(self, *a, **k):
        self.calls += 1
        if self.calls % 50 == 0 and self.calls > 10:
            raise RuntimeError("IK failed")
        return self._ik.solve(*a, **k)


def test_adjuster_and_ik_failures_never_stop_the_loop():
    r = walk(walk_plan(n_steps=1), _Raises(), ik=_FailingIK())
    assert r.status == "ok", r.reason
    assert len(r.faults) == len(r.cycles) > 100  # every cycle's fault logged, each replaced by 'none'
    assert r.signals["ik_failed"].sum() > 50  # the previous joint targets were kept


def test_a_fall_is_detected_and_reported():
    cell = Cell("outward", 0.5, "all", plant="mujoco")
    r = survives_on_robot(cell, 1.5, make_adjuster("all"))
    assert r.status == Status.FALLEN and "t = " in r.reason
    assert np.all(np.isfinite(r.zmp_generated)) and r.t_end < r.plan_final.t_end + 1.0


def test_eight_step_forward_gait_walks_with_all_and_changes_nothing():
    """The 8-step 0.2 m/step gait with `all`, regenerating from the measured state: in the leg-odometry
    world frame the real feet landed up to 4 cm ahead of the plan's footsteps (the ankle damping
    integrated the frame mismatch into a 4 deg backward lean, which moved the landings further), p_gen
    reached the heel edge and the closing step was extended: a fall at 9.9 s. In the support-anchored
    frame (`estimate_frame='support'`) the walk is periodic and no step is changed."""
    from zmpmpc.studies.gaits import gait

    plan = gait("forward_0.2")
    r = walk(plan, "all")
    assert r.status == "ok", r.reason
    assert not any(c.strategy in ("position", "duration") for c in r.cycles), r.strategies_used()
    np.testing.assert_array_equal(r.plan_final.footsteps, r.plan_initial.footsteps)
    np.testing.assert_array_equal(r.plan_final.durations, r.plan_initial.durations)
    # the robot ends on its final footsteps; the shift plan <- world is what the real feet are off
    final = {plan.sides[-1]: plan.footsteps[-1, :2], plan.sides[-2]: plan.footsteps[-2, :2]}
    actual = r.signals["feet_actual"][-1]  # (right, left) x (x, y, z), world
    shift = r.signals["estimate_shift"][-1]
    for i, side in ((0, "right"), (1, "left")):  # 8 mm: the 0.35 deg static lean x the 0.8 m leg is 5 mm
        np.testing.assert_allclose(actual[i, :2] + shift, final[side], atol=0.008)
    # |measured - generated| ZMP: median 4.6 mm measured (world frame: 23 mm)
    assert r.zmp_error()["median"] < 0.010, r.zmp_error()


def test_estimate_frame_and_state_blend_are_validated():
    with pytest.raises(ValueError, match="estimate_frame"):
        WalkConfig(estimate_frame="plan")
    with pytest.raises(ValueError, match="state_blend"):
        WalkConfig(state_blend=1.5)
    with pytest.raises(ValueError, match="swing_feedback_tau"):
        WalkConfig(swing_feedback_tau=0.0)


def test_all_walks_sideways_over_the_14_mm_edge():
    """Sideways open/close over `edge14` (60 % of the left sole on a 14 mm tile at the start, soles
    landing partly on it later), regenerating from the measured state with `all`. Without the
    ground adaptation the IK pressed the sole resting on the tile 14 mm into it and, after early
    touchdowns, kept pressing the landing sole down: the robot fell at 4.6 s (7.3 s in the world
    frame)."""
    from zmpmpc.plants.hrp2.sim import preset
    from zmpmpc.studies.gaits import gait

    r = walk(gait("sideways"), "all", terrain=preset("edge14"))
    assert r.status == "ok", r.reason
    # the standing sole on the tile is commanded at the tile's height (14 mm), not into it
    z_left = r.signals["feet_target"][:500, 1, 2]
    np.testing.assert_allclose(z_left, 0.014, atol=0.002)


def test_all_steps_in_place_on_the_28_mm_edge():
    """Stepping in place (8 steps) on `edge28`, only the heel 65 % of both soles supported: the
    servos' static sag landed each swing ~5 mm ahead of the stance foot, so the robot walked its
    heels off the edge and fell at 6.7 s; the swing-sole landing feedback keeps the soles on their
    footsteps (the world drift stays below 1 cm)."""
    from zmpmpc.plants.hrp2.sim import preset
    from zmpmpc.studies.gaits import gait

    r = walk(gait("in_place"), "all", terrain=preset("edge28"))
    assert r.status == "ok", r.reason
    drift = r.signals["feet_actual"][-1, :, 0]  # world x of both soles, planned at x = 0
    assert np.max(np.abs(drift)) < 0.01, drift
