"""Sole targets on unknown ground (zmpmpc.plants.hrp2.sole_targets): the heights of a swing that lifts
off a tile, an early touchdown on an edge, and the swing sole's landing correction, on plain values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from zmpmpc.control.controller import FeetSample
from zmpmpc.plants.hrp2.estimator import RobotStateEstimate
from zmpmpc.plants.hrp2.ik import foot_transform
from zmpmpc.plants.hrp2.reactive import ReactiveLayer
from zmpmpc.plants.hrp2.sole_targets import GroundHeights, SwingFeedback
from zmpmpc.swing import SwingTrajectory

DT = 0.001
R = np.eye(3).tolist()


def _estimate(contact: str, left: list, right: list, fz: tuple = (300.0, 270.0)) -> RobotStateEstimate:
    z = np.zeros(3)
    return RobotStateEstimate(com=z, com_velocity=z, dcm=z[:2], zmp=None, contact=contact, com_kinematic=[0.0] * 3,
                              zmp_bias=[0.0, 0.0], fz_left=fz[0], fz_right=fz[1],
                              _soles={"left": (R, left), "right": (R, right)})


def _feet(stance: str | None, z_right: float = 0.0, x_right: float = 0.2, yaw: float = 0.0) -> FeetSample:
    return FeetSample(position={"left": np.array([0.0, 0.095, 0.0]), "right": np.array([x_right, -0.095, z_right])},
                      yaw={"left": 0.0, "right": yaw}, stance=stance)


SWING = SwingTrajectory(start=np.array([0.0, -0.095]), target=np.array([0.2, -0.095]), t_liftoff=0.0,
                        t_touchdown=1.0)


@pytest.mark.parametrize("liftoff, expected", [(True, 0.02 + 0.014), (False, 0.02 + 0.5 * 0.014)])
def test_a_swing_off_a_tile_blends_from_its_liftoff_height(liftoff, expected):
    """z = z_plan + (1 - s) z_lift + s z_land at s = 0.5 with z_lift = 14 mm: z_land = z_lift ('liftoff')
    keeps the tile's height, z_land = 0 ('plan') is half way down to the plan's ground."""
    g = GroundHeights({"left": 0.014, "right": 0.014}, DT, 0.02, land_at_liftoff=liftoff)
    feet = _feet("left", z_right=0.02)
    g.update(_estimate("left", [0.0, 0.095, 0.014], [0.1, -0.095, 0.05]), feet, 0.5, SWING)
    assert feet.position["right"][2] == pytest.approx(expected, abs=1e-15)


def test_an_early_touchdown_holds_the_highest_surface_touched():
    """Touching down at z_a = 30 mm past mid-swing lifts the target to z_a at once; when the contact
    chatters off again late in the swing (the blended target 0 mm), the target stays at 30 mm."""
    g = GroundHeights({"left": 0.0, "right": 0.0}, DT, 0.02)
    feet = _feet("left", z_right=0.01)
    g.update(_estimate("both", [0.0, 0.095, 0.0], [0.2, -0.095, 0.03]), feet, 0.7, SWING)
    assert feet.position["right"][2] == 0.03 and g.early["right"] and g.z_touch["right"] == 0.03
    feet = _feet("left", z_right=0.0)
    g.update(_estimate("left", [0.0, 0.095, 0.0], [0.2, -0.095, 0.031]), feet, 0.9, SWING)
    assert feet.position["right"][2] == 0.03


def test_standing_soles_follow_the_measured_ground_first_order():
    """Both feet standing, the right sole measured 10 mm up: one tick moves its target by dt / tau of
    the way (0.05 x 10 mm), and the CoM's ground by dt / 0.1 s of the f_z-weighted mean's change."""
    g = GroundHeights({"left": 0.0, "right": 0.0}, DT, 0.02)
    feet = _feet(None)
    g.update(_estimate("both", [0.0, 0.095, 0.0], [0.2, -0.095, 0.01], fz=(300.0, 300.0)), feet, 0.0, None)
    assert feet.position["right"][2] == pytest.approx(0.05 * 0.01) and g.z_lift["right"] == feet.position["right"][2]
    assert g.z_ground == pytest.approx(0.01 * 0.5 * 0.05 * 0.01)


def _feedback(est: RobotStateEstimate, axes: str = "heading") -> SwingFeedback:
    layer = ReactiveLayer(sim=None, ik=None)
    layer.estimate = est
    return SwingFeedback(layer, DT, 0.05, "measured", axes)


def test_swing_feedback_integrates_the_landing_error_along_the_heading_and_clips():
    """The swinging right sole measured 5 mm behind the plan: c' = 5 mm / 0.05 s, one tick -> 0.1 mm
    added to its x target; held below 2 cm; with the heading turned 90 deg the x error does not enter."""
    fb = _feedback(_estimate("left", [0.0, 0.095, 0.0], [0.195, -0.095, 0.02]))
    Tl, Tr = foot_transform(np.array([0.0, 0.095, 0.0])), foot_transform(np.array([0.2, -0.095, 0.03]))
    _, Tr2 = fb.correct(_feet("left"), SWING, np.zeros(2), Tl, Tr)
    assert Tr2[0, 3] - 0.2 == pytest.approx(DT / 0.05 * 0.005, rel=1e-9) and Tr[0, 3] == 0.2
    for _ in range(20000):
        fb.correct(_feet("left"), SWING, np.zeros(2), Tl, Tr)
    assert fb.c["right"] == (0.02, 0.0)
    turned = _feedback(_estimate("left", [0.0, 0.095, 0.0], [0.195, -0.095, 0.02]))
    _, Tr3 = turned.correct(_feet("left", yaw=math.pi / 2), SWING, np.zeros(2), Tl, Tr)
    assert turned.c["right"][0] == pytest.approx(0.0, abs=1e-18) and Tr3[0, 3] == pytest.approx(0.2, abs=1e-18)


def test_swing_feedback_returns_to_the_plan_in_dual_support():
    """Both soles loaded and the plan in dual support: c <- c (1 - dt / 0.1 s)."""
    fb = _feedback(_estimate("both", [0.0, 0.095, 0.0], [0.2, -0.095, 0.0]), axes="both")
    fb.c["right"] = (0.01, -0.004)
    Tl, Tr = foot_transform(np.array([0.0, 0.095, 0.0])), foot_transform(np.array([0.2, -0.095, 0.0]))
    _, Tr2 = fb.correct(_feet(None), None, np.zeros(2), Tl, Tr)
    assert fb.c["right"] == pytest.approx((0.01 * 0.99, -0.004 * 0.99))
    assert (Tr2[0, 3], Tr2[1, 3]) == pytest.approx((0.2 + 0.0099, -0.095 - 0.00396))
