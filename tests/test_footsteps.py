"""Footstep plans and the designed reference ZMP, Eqs. (12)-(14)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from zmpmpc import FootstepPlan, GaitTiming, Sole, step_in_place, walk_forward, walk_sideways, walk_turning
from zmpmpc.footsteps import rotation, to_local, to_world


def test_forward_plan_layout():
    plan = walk_forward(n_walking_steps=4, step_length=0.25, step_width=0.21)
    x = plan.footsteps[:, 0]
    np.testing.assert_allclose(x, [0, 0, 0.25, 0.5, 0.75, 1.0, 1.0])
    assert plan.sides == ("right", "left", "right", "left", "right", "left", "right")
    assert plan.is_double_support_step(0) and plan.is_double_support_step(plan.n_steps - 1)
    assert not plan.is_double_support_step(2)
    a, b = plan.swing_foot(2)
    np.testing.assert_allclose(a[:2], [0.0, 0.105])
    np.testing.assert_allclose(b[:2], [0.5, 0.105])


def test_reference_is_eq12_in_single_support_and_eq13_in_dual_support():
    plan = walk_forward(n_walking_steps=4, timing=GaitTiming(step_duration=0.8, T_dl=0.2))
    ts = plan.step_start_times()
    n = 2
    lo, hi = plan.single_support_interval(n)
    t = np.linspace(lo, hi, 7)
    np.testing.assert_allclose(plan.reference_zmp(t), np.tile(plan.footsteps[n, :2], (7, 1)), atol=1e-12)
    # dual support: constant velocity, midpoint at t_{n+1}
    mid = plan.reference_zmp(np.array([ts[n + 1]]))[0]
    np.testing.assert_allclose(mid, 0.5 * (plan.footsteps[n, :2] + plan.footsteps[n + 1, :2]), atol=1e-9)
    tt = np.linspace(ts[n + 1] - 0.1, ts[n + 1] + 0.1, 21)
    v = np.diff(plan.reference_zmp(tt), axis=0)
    np.testing.assert_allclose(v, np.tile(v[0], (20, 1)), atol=1e-9)
    np.testing.assert_allclose(v[0] / (tt[1] - tt[0]), (plan.footsteps[n + 1, :2] - plan.footsteps[n, :2]) / 0.2,
                               rtol=1e-6)


def test_foot_rotation_applies_to_local_zmp():
    feet = np.array([[0.0, 0.0, np.pi / 2], [0.1, 0.2, 0.0]])
    plan = FootstepPlan(feet, ("left", "right"), [1.0, 1.0], T_dl=0.0, zmp_local=[[0.02, 0.01], [0, 0]])
    p = plan.reference_zmp(np.array([0.5]))[0]
    np.testing.assert_allclose(p, [-0.01, 0.02], atol=1e-12)  # R(90 deg) [0.02, 0.01]
    np.testing.assert_allclose(to_local(feet[0], p), [0.02, 0.01], atol=1e-12)
    np.testing.assert_allclose(to_world(feet[0], [0.02, 0.01]), p, atol=1e-12)
    np.testing.assert_allclose(rotation(0.3) @ rotation(-0.3), np.eye(2), atol=1e-15)


def test_time_varying_local_zmp():
    def heel_to_toe(n, tau):
        return np.column_stack([-0.03 + 0.06 * np.clip(tau / 0.8, 0, 1), np.zeros_like(tau)])

    plan = walk_forward(n_walking_steps=3, timing=GaitTiming(T_dl=0.0))
    plan.zmp_local_fn = heel_to_toe
    t0 = plan.step_start_times()[2]
    p = plan.reference_zmp(np.array([t0 + 0.2, t0 + 0.6]))
    np.testing.assert_allclose(p[:, 0], plan.footsteps[2, 0] + np.array([-0.015, 0.015]), atol=1e-12)


def test_reference_is_held_beyond_the_plan():
    plan = walk_forward(n_walking_steps=2)
    p = plan.reference_zmp(np.array([-5.0, plan.t_end + 10.0]))
    np.testing.assert_allclose(p[0], [0.0, 0.0], atol=1e-12)  # between the feet
    np.testing.assert_allclose(p[1], [0.5, 0.0], atol=1e-12)


def test_online_edits():
    plan = walk_forward(n_walking_steps=4)
    before = plan.copy()
    plan.move_step(3, [0.05, -0.02])
    np.testing.assert_allclose(plan.footsteps[3:, :2] - before.footsteps[3:, :2], np.tile([0.05, -0.02], (4, 1)))
    np.testing.assert_allclose(plan.footsteps[:3], before.footsteps[:3])
    plan2 = before.copy()
    plan2.move_step(3, [0.05, 0.0], shift_following=False)
    np.testing.assert_allclose(plan2.footsteps[4:], before.footsteps[4:])
    plan3 = before.copy()
    plan3.extend_step(2, 0.1)
    np.testing.assert_allclose(plan3.step_start_times()[3:] - before.step_start_times()[3:], 0.1)
    plan4 = before.copy()
    plan4.extend_step(2, 0.1, shift_following=False)
    np.testing.assert_allclose(plan4.step_start_times()[4:], before.step_start_times()[4:])
    with pytest.raises(ValueError, match="T_dl must be <= every step duration"):
        plan4.extend_step(2, 0.65, shift_following=False)
    np.testing.assert_allclose(plan4.durations[2:4], [0.9, 0.7])  # failed edit lost nothing


def test_other_gaits():
    side = walk_sideways(n_cycles=3, step_length=0.1)
    assert side.sides[0] == "left" and side.swing_foot(1)[0][1] > 0  # the leading foot swings first
    left = side.footsteps[np.array(side.sides) == "left", 1]
    right = side.footsteps[np.array(side.sides) == "right", 1]
    assert np.all(np.diff(left[1:-1]) == pytest.approx(0.1))
    widths = [abs(side.footsteps[n, 1] - side.footsteps[n + 1, 1]) for n in range(side.n_steps - 1)]
    assert min(widths) == pytest.approx(0.21) and max(widths) == pytest.approx(0.31)  # open/close
    assert right[-1] == pytest.approx(0.3 - 0.105)
    inplace = step_in_place(n_walking_steps=4)
    assert np.allclose(np.unique(inplace.footsteps[:, 1]), [-0.105, 0.105])
    # in-place steps swing (the foot lifts and lands where it was); only the ends stand
    assert ([inplace.is_double_support_step(n) for n in range(inplace.n_steps)]
            == [True] + [False] * (inplace.n_steps - 2) + [True])
    turn = walk_turning(n_walking_steps=6, turn_per_step=np.deg2rad(10))
    assert turn.footsteps[-1, 2] == pytest.approx(np.deg2rad(60))


def test_bad_input():
    feet = np.zeros((3, 3))
    sides = ("left", "right", "left")
    with pytest.raises(ValueError, match="durations\\[1\\] must be > 0"):
        FootstepPlan(feet, sides, [1.0, 0.0, 1.0], T_dl=0.1)
    with pytest.raises(ValueError, match="start_times must increase strictly"):
        FootstepPlan.from_start_times(feet, sides, [0.0, 1.0, 0.9, 2.0], T_dl=0.1)
    with pytest.raises(ValueError, match="T_dl must be <= every step duration"):
        FootstepPlan(feet, sides, [1.0, 0.1, 1.0], T_dl=0.2)
    with pytest.raises(ValueError, match="T_dl must be a finite number >= 0"):
        FootstepPlan(feet, sides, [1.0, 1.0, 1.0], T_dl=-0.1)
    with pytest.raises(ValueError, match="footsteps must be finite"):
        FootstepPlan(np.full((3, 3), np.nan), sides, [1.0, 1.0, 1.0], T_dl=0.1)
    with pytest.raises(ValueError, match="sides must be"):
        FootstepPlan(feet, ("left", "up", "left"), [1.0, 1.0, 1.0], T_dl=0.1)
    with pytest.raises(ValueError, match="margin must be in"):
        Sole().half_extents(0.1)


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 6),
    T_dl=st.sampled_from([0.0, 0.04, 0.1, 0.2]),
    seed=st.integers(0, 10_000),
)
def test_reference_is_continuous_and_inside_the_hull_of_anchors(n, T_dl, seed):
    rng = np.random.default_rng(seed)
    feet = np.column_stack([rng.uniform(-1, 1, size=(n, 2)), rng.uniform(-np.pi, np.pi, n)])
    durations = rng.uniform(max(T_dl, 0.05) + 0.01, 1.0, n)
    plan = FootstepPlan(feet, ["left", "right"] * (n // 2) + ["left"] * (n % 2), durations, T_dl)
    dt = 1e-3
    t = np.arange(-0.1, plan.t_end + 0.1, dt)
    p = plan.reference_zmp(t)
    jumps = np.linalg.norm(np.diff(p, axis=0), axis=1)
    span = np.max(np.linalg.norm(np.diff(feet[:, :2], axis=0), axis=1))
    if T_dl > 0:  # constant-velocity transfer over T_dl: no step larger than span * dt / T_dl
        assert np.max(jumps) <= span * dt / T_dl * (1 + 1e-6) + 1e-9
    lo, hi = feet[:, :2].min(axis=0), feet[:, :2].max(axis=0)
    assert np.all(p >= lo - 1e-9) and np.all(p <= hi + 1e-9)


def test_final_stand_zmp_stays_between_the_feet_when_the_closing_step_moves():
    """Moving only the closing footstep keeps the final standing ZMP midway between the two feet."""
    from zmpmpc.footsteps import walk_forward

    p = walk_forward(4)
    last = p.n_steps - 1
    p.move_step(last, np.array([-0.2, 0.03]))
    mid = 0.5 * (p.footsteps[last, :2] + p.footsteps[last - 1, :2])
    np.testing.assert_allclose(p.reference_zmp(np.array([p.t_end]))[0], mid, atol=1e-12)
    # a custom (not midway) standing ZMP is left as it was
    q = walk_forward(4)
    zl = q.zmp_local.copy()
    zl[last] = (0.01, 0.02)
    from zmpmpc.footsteps import FootstepPlan

    q = FootstepPlan(q.footsteps, q.sides, q.durations, q.T_dl, zmp_local=zl, initial_swing=q.initial_swing)
    q.move_step(last, np.array([-0.2, 0.0]))
    np.testing.assert_allclose(q.zmp_local[last], (0.01, 0.02))
