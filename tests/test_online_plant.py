"""Plant, support polygons and swing redesign of zmpmpc.control."""

import math

import numpy as np
import pytest

from zmpmpc.plants.lipm.plant import CoMShift, Force, LIPMPlant, PlantConfig, VelocityChange, push
from zmpmpc.control.support import (
    ConvexPolygon, convex_hull, double_support_polygon, project_to_polygon, sole_corners, stance_polygon,
)
from zmpmpc.swing import SwingLimits, SwingTrajectory, reachable_interval


def test_sole_rotated_and_hull():
    c = sole_corners((1.0, 2.0, math.pi / 2), 0.2, 0.1)
    # rotated by 90 deg: the length lies along y
    assert np.ptp(c[:, 1]) == pytest.approx(0.2) and np.ptp(c[:, 0]) == pytest.approx(0.1)
    poly = double_support_polygon((0, 0.1, 0), (0.25, -0.1, 0), 0.2, 0.1)
    assert len(poly.vertices) == 6  # two rectangles offset diagonally: hexagon
    assert poly.contains(0.125, 0.0)  # between the feet
    assert not stance_polygon((0, 0.1, 0), 0.2, 0.1).contains(0.125, 0.0)


def test_projection_is_nearest_point():
    poly = ConvexPolygon(sole_corners((0, 0, 0), 0.2, 0.1))
    assert project_to_polygon((0.3, 0.0), poly) == pytest.approx([0.1, 0.0])
    assert project_to_polygon((0.3, 0.3), poly) == pytest.approx([0.1, 0.05])
    assert project_to_polygon((0.01, 0.02), poly) == pytest.approx([0.01, 0.02])
    rng = np.random.default_rng(1)
    for _ in range(50):
        p = rng.uniform(-0.5, 0.5, 2)
        q = project_to_polygon(p, poly)
        # no vertex-grid point of the polygon is nearer than the projection
        grid = np.stack(np.meshgrid(np.linspace(-0.1, 0.1, 21), np.linspace(-0.05, 0.05, 11)), -1).reshape(-1, 2)
        assert np.linalg.norm(p - q) <= np.min(np.linalg.norm(grid - p, axis=1)) + 1e-12
    assert convex_hull([[0, 0], [1, 0], [0, 1], [0.2, 0.2]]).shape == (3, 2)


def test_zmp_saturates_at_support_boundary():
    poly = stance_polygon((0, 0, 0), 0.2172, 0.138)
    pl = LIPMPlant(PlantConfig(), com=np.zeros(2), vel=np.zeros(2))
    pl.step((0.5, 0.0), poly)
    assert pl.saturated
    assert pl._ps == pytest.approx([0.1086, 0.0])
    # ZMP at the front edge accelerates the CoM backwards: c'' = w^2 (c - p) < 0
    assert pl._vs[0] < 0


def test_exact_lipm_integration_and_force():
    cfg = PlantConfig()
    w = cfg.omega
    big = ConvexPolygon(np.array([[-5, -5], [5, -5], [5, 5], [-5, 5]], float))
    pl = LIPMPlant(cfg, com=np.array([0.01, 0.0]), vel=np.zeros(2), zmp=np.zeros(2))
    for _ in range(300):
        pl.step((0.0, 0.0), big)
    assert pl._xs[0] == pytest.approx(0.01 * math.cosh(w * 0.3), rel=1e-9)
    f = push(0.0, 0.1, 0.2, (1.0, 0.0), mass=cfg.mass, g=cfg.g)
    pl = LIPMPlant(cfg, com=np.zeros(2), vel=np.zeros(2), disturbances=[f])
    for _ in range(100):  # ZMP held under the CoM? no: at 0, the force alone acts at first
        pl.step((pl._xs[0], 0.0), big)
    # with the ZMP under the CoM, only the force accelerates: dv = 0.2 g * 0.1
    assert pl._vs[0] == pytest.approx(0.2 * cfg.g * 0.1, rel=1e-3)


def test_impulses_and_lag():
    big = ConvexPolygon(np.array([[-5, -5], [5, -5], [5, 5], [-5, 5]], float))
    pl = LIPMPlant(PlantConfig(zmp_lag=0.04), com=np.zeros(2), vel=np.zeros(2),
                   disturbances=[CoMShift(0.0, (0.05, 0.0)), VelocityChange(0.0, (0.0, 0.1))])
    pl.step((0.0, 0.0), big)
    assert pl._xs[0] > 0.049 and pl._vs[1] > 0.099
    pl = LIPMPlant(PlantConfig(zmp_lag=0.04), com=np.zeros(2), vel=np.zeros(2))
    for _ in range(40):
        pl.step((0.1, 0.0), big)
    assert pl._ps[0] == pytest.approx(0.1 * (1 - math.exp(-1.0)), rel=1e-6)  # one time constant


def test_fall_detection_by_capture_point():
    poly = stance_polygon((0, 0, 0), 0.2172, 0.138)
    cfg = PlantConfig()
    pl = LIPMPlant(cfg, com=np.zeros(2), vel=np.array([0.2, 0.0]))
    assert pl.fallen(poly, (0, 0)) is None  # xi = 0.057 m: inside the sole
    pl = LIPMPlant(cfg, com=np.zeros(2), vel=np.array([1.5, 0.0]))
    assert "capture point" in pl.fallen(poly, (0, 0))  # xi = 0.43 m > 0.1086 + 0.25


def test_bad_plant_input():
    with pytest.raises(ValueError, match="com"):
        LIPMPlant(PlantConfig(), com=np.array([np.nan, 0.0]), vel=np.zeros(2))
    with pytest.raises(ValueError, match="zmp_lag"):
        PlantConfig(zmp_lag=-1)
    with pytest.raises(ValueError, match="duration"):
        Force(0.0, 0.0, (1.0, 0.0))


def test_swing_redesign_limits_late_changes():
    lim = SwingLimits(v_max=2.0, a_max=15.0)
    sw = SwingTrajectory(np.array([0.0, -0.1]), np.array([0.5, -0.1]), 1.05, 1.75, limits=lim)
    # early: a 5 cm change is reachable
    r = sw.redesign(1.1, np.array([0.55, -0.1]))
    assert not r.limited and r.achieved == pytest.approx([0.55, -0.1])
    # late (0.1 s before touchdown): a 10 cm change is cut to what a_max allows
    r = sw.redesign(1.65, np.array([0.65, -0.1]))
    assert r.limited and 0.0 < r.reduction < 0.1
    assert r.achieved[0] < 0.65
    # the redesigned motion respects the limits and lands at the achieved point
    ts = np.linspace(1.65, 1.75, 101)
    st = [sw.state(t) for t in ts]
    assert max(abs(s[1][0]) for s in st) <= lim.v_max * 1.001
    assert max(abs(s[2][0]) for s in st) <= lim.a_max * 1.001
    assert sw.state(1.75)[0] == pytest.approx(r.achieved)
    lo, hi = reachable_interval(0.0, 0.0, 0.0, 0.1, lim)
    assert hi == pytest.approx(15.0 * 0.01 / 5.7735, rel=0.02)  # quintic peak acceleration 5.77 D / tau^2
