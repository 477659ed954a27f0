"""The 20 ms path's shortcuts on Python floats (issue 11, fourth pass) decide and compute as the general
code they stand in front of: each is compared with that code on inputs where a difference in the last
bit would show (points on the permissible region's edge, poses one ulp apart, estimates of other types)."""

import math

import numpy as np

from zmpmpc.adjusters import get_adjuster
from zmpmpc.adjusters.base import Adjustment, AdjustmentContext, Strategy
from zmpmpc.generator import CoMState, PreviewGenerator
from zmpmpc.geometry import Pose2, Sole
from zmpmpc.control.config import ControllerConfig
from zmpmpc.control.controller import PatternController, StateEstimate, SupportTracker, check_adjustment
from zmpmpc.studies.scenarios import push_plan
from zmpmpc.preview import preview_gains


def _context(plan, p_world, n=3, phase=0.5):
    gains = preview_gains()
    cfg = ControllerConfig()
    st = CoMState.at_rest(plan.footsteps[n, :2])
    return AdjustmentContext(t=0.0, state=st, plan=plan, gains=gains, generator=PreviewGenerator(gains), step=n,
                             m=20, single_support_phase=phase, p_gen_next=np.asarray(p_world, float),
                             sole=cfg.limits.sole,
                             landing_area=cfg.limits.landing_area, adjust_window=cfg.limits.adjust_window)


def test_analytic_adopts_p_gen_exactly_where_sole_contains_says_inside():
    """Test (1) of Sec. VI on floats adopts p_gen (strategy a, no reason given) for exactly the points
    that Pose2.to_local + Sole.contains(margin, tol=0) put inside: points on the shrunk sole's edges
    and corners, one ulp inside and outside, under rotated stance feet."""
    plan = push_plan()
    adj = get_adjuster("all")
    sole, margin = Sole(), adj.settings.margin
    a, b = sole.length / 2.0 - margin, sole.width / 2.0 - margin
    rng = np.random.default_rng(7)
    n_in = n_out = 0
    for yaw in (0.0, 0.3, -1.1, math.pi / 2):
        plan.footsteps = plan.footsteps.copy()
        plan.footsteps[3, 2] = yaw
        pose = Pose2.of(plan.footsteps[3])
        for lx, ly in [(a, 0.0), (-a, b), (0.0, -b), (a, b)] + [tuple(rng.uniform(-1.2, 1.2, 2) * (a, b))
                                                                for _ in range(40)]:
            for scale in (1.0, math.nextafter(1.0, 0.0), math.nextafter(1.0, 2.0)):
                p = pose.to_world(np.array([lx * scale, ly * scale]))
                inside = sole.contains(pose.to_local(p), margin, tol=0.0)
                out = adj.adjust(_context(plan, p))
                adopted = out.strategy == Strategy.SHIFT and "reason" not in out.info and out.extension_samples == 0
                assert adopted == inside, (yaw, lx, ly, scale)
                n_in += inside
                n_out += not inside
    assert n_in > 50 and n_out > 50  # both sides of the edge were exercised


def test_check_adjustment_shortcut_accepts_only_what_the_general_checks_accept():
    """The shortcut takes a zero float64 change with an int extension in [0, N] and a Strategy; every
    other answer goes through the general checks, which still name the problem."""
    N = 160
    assert check_adjustment(Adjustment(), N) is None
    assert check_adjustment(Adjustment(delta_next_step=np.array([-0.0, 0.0])), N) is None
    assert check_adjustment(Adjustment(extension_samples=N), N) is None
    assert "extension_samples" in check_adjustment(Adjustment(extension_samples=N + 1), N)
    assert "extension_samples" in check_adjustment(Adjustment(extension_samples=-1), N)
    assert "not finite" in check_adjustment(Adjustment(delta_next_step=np.array([np.nan, 0.0])), N)
    assert "per cycle" in check_adjustment(Adjustment(delta_next_step=np.array([0.6, 0.0])), N)
    assert check_adjustment(Adjustment(delta_next_step=np.array([0.1, 0.0])), N) is None
    bad = Adjustment()
    bad.strategy = "teleport"  # set after construction
    assert "Strategy" in check_adjustment(bad, N)


def test_initial_state_on_floats_equals_the_array_expression():
    """initial_state from float64 (2,) arrays (the shortcut) and from an ndarray subclass (which takes
    the array expression np.array([c, v, (c - p) / (h/g)])) give the same bits; a non-finite estimate
    still raises."""
    plan = push_plan()
    ctl = PatternController(plan, "none")
    rng = np.random.default_rng(3)

    class Sub(np.ndarray):
        pass

    for _ in range(50):
        c, v, p = rng.normal(size=(3, 2))
        fast = ctl.initial_state(0.0, StateEstimate(com=c, vel=v, zmp=p))
        slow = ctl.initial_state(0.0, StateEstimate(com=c.view(Sub), vel=v.view(Sub), zmp=p.view(Sub)))
        assert fast.q.shape == (3, 2) and np.array_equal(fast.q, slow.q) and np.array_equal(fast.u_prev, slow.u_prev)
    c[0] = np.inf
    try:
        ctl.initial_state(0.0, StateEstimate(com=c, vel=v, zmp=p))
    except ValueError as exc:
        assert "state.q" in str(exc)
    else:
        raise AssertionError("a non-finite estimate must raise")


def test_support_polygons_are_shared_only_for_identical_poses():
    """Two trackers of the same sole share the polygon of bit-identical poses; poses one ulp apart
    that the per-tracker cache (rounded to 12 digits) would merge get a polygon built from their own
    corners in a fresh tracker."""
    sole = Sole()
    pose = np.array([0.1, -0.105, 0.2])
    t1, t2 = SupportTracker(sole), SupportTracker(sole)
    assert t1._poly(pose) is t2._poly(pose.copy())
    near = pose.copy()
    near[0] = math.nextafter(near[0], 1.0)
    poly = SupportTracker(sole)._poly(near)
    assert poly is not t1._poly(pose)
    assert np.array_equal(poly.vertices, SupportTracker(sole)._poly(near).vertices)
    from zmpmpc.control.support import ConvexPolygon, sole_corners

    assert np.array_equal(poly.vertices, ConvexPolygon(sole_corners(near, sole.length, sole.width)).vertices)
