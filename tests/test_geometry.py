"""zmpmpc.geometry: the one SE(2) convention and the one sign convention of the package."""

import math

import numpy as np
import pytest

from zmpmpc.geometry import (
    ConvexPolygon, Pose2, Sole, convex_hull, rotation, sole_corners, to_local, to_world, vector_to_local,
    vector_to_world,
)
from zmpmpc.landing import LandingArea

RNG = np.random.default_rng(7)
POSES = [(0.0, 0.0, 0.0), (1.0, -2.0, math.pi / 2), (0.3, 0.1, -2.5), (-0.7, 0.4, 0.3)]


@pytest.mark.parametrize("pose", POSES)
def test_to_local_is_the_transpose_rotation_of_the_offset(pose):
    """p_l = R^T (p_w - x_f) with R = [[c, -s], [s, c]] (R orthonormal, det +1)."""
    R = rotation(pose[2])
    np.testing.assert_allclose(R.T @ R, np.eye(2), atol=1e-15)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)
    for p in RNG.normal(size=(20, 2)):
        np.testing.assert_allclose(to_local(pose, p), R.T @ (p - np.array(pose[:2])), atol=1e-14)
        np.testing.assert_allclose(to_world(pose, to_local(pose, p)), p, atol=1e-14)
        np.testing.assert_allclose(vector_to_world(pose[2], vector_to_local(pose[2], p)), p, atol=1e-14)


def test_a_quarter_turn_maps_forward_to_left():
    """theta = +pi/2 (counter-clockwise about z up): the foot's x axis points along world +y."""
    np.testing.assert_allclose(to_world((0.0, 0.0, math.pi / 2), [1.0, 0.0]), [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose(to_local((1.0, 0.0, math.pi / 2), [1.0, 1.0]), [1.0, 0.0], atol=1e-15)


def test_batched_forms_equal_the_pointwise_ones():
    pts = RNG.normal(size=(6, 2))
    pose = POSES[2]
    np.testing.assert_array_equal(to_local(pose, pts), np.array([to_local(pose, p) for p in pts]))
    np.testing.assert_array_equal(to_world(pose, pts), np.array([to_world(pose, p) for p in pts]))
    poses = np.array(POSES, dtype=float)
    many = to_world(poses, pts[:4])
    np.testing.assert_allclose(many, np.array([to_world(q, p) for q, p in zip(POSES, pts[:4])]), atol=1e-15)
    np.testing.assert_allclose(to_local(poses, many), pts[:4], atol=1e-14)  # one pose per row, both ways


def test_pose2_is_the_same_transform():
    q = Pose2.of(POSES[1])
    p = np.array([0.2, -0.3])
    np.testing.assert_array_equal(q.to_local(p), to_local(POSES[1], p))
    np.testing.assert_array_equal(q.to_world(p), to_world(POSES[1], p))
    np.testing.assert_array_equal(q.as_array(), np.array(POSES[1]))
    np.testing.assert_array_equal(q.R, rotation(POSES[1][2]))
    assert Pose2.of(q) is q
    with pytest.raises(ValueError, match="pose"):
        Pose2.of([0.0, math.nan, 0.0])


def test_sole_contains_clamp_and_corners_agree_with_its_polygon():
    sole = Sole()
    a, b = sole.half_extents(0.03)
    assert (a, b) == pytest.approx((0.2172 / 2 - 0.03, 0.138 / 2 - 0.03))
    pose = POSES[3]
    poly = sole.polygon(pose, 0.03)
    for p_local in RNG.uniform(-0.15, 0.15, size=(200, 2)):
        p_world = to_world(pose, p_local)
        inside = sole.contains(p_local, 0.03)
        assert inside == sole.contains_world(pose, p_world, 0.03)
        assert inside == poly.contains(*p_world, tol=1e-12)
        c = sole.clamp(p_local, 0.03)
        assert sole.contains(c, 0.03)
        if inside:
            np.testing.assert_array_equal(c, p_local)
        else:  # the clamp is the nearest point of the rectangle: its distance is the polygon's
            assert np.hypot(*(c - p_local)) == pytest.approx(poly.distance(*p_world), abs=1e-12)
    np.testing.assert_allclose(sole.corners_world(pose), sole_corners(pose, sole.length, sole.width), atol=0)
    with pytest.raises(ValueError, match="margin"):
        sole.half_extents(0.08)
    small = sole.shrunk(0.03)  # the permissible region as a sole: the same region as the margin argument
    np.testing.assert_allclose(small.half_extents(), sole.half_extents(0.03), atol=1e-15)
    with pytest.raises(ValueError, match="margin"):
        sole.shrunk(0.069)


def test_signed_distance_is_positive_outside_and_margin_its_negation():
    sq = ConvexPolygon(np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]))
    assert sq.signed_distance(0.0, 0.0) == pytest.approx(-1.0)  # depth 1 at the centre
    assert sq.signed_distance(0.5, 0.0) == pytest.approx(-0.5)
    assert sq.signed_distance(2.0, 0.0) == pytest.approx(1.0)
    assert sq.signed_distance(2.0, 2.0) == pytest.approx(math.sqrt(2.0))  # Euclidean past a corner
    assert sq.signed_distance(1.0, 0.3) == pytest.approx(0.0, abs=1e-15)
    for x, y in RNG.uniform(-3, 3, size=(50, 2)):
        assert sq.margin(x, y) == -sq.signed_distance(x, y)
        assert (sq.signed_distance(x, y) <= 0) == sq.contains(x, y)


def test_sim_polygon_margin_is_the_geometry_margin():
    from zmpmpc.plants.hrp2.sim.zmp import convex_hull as sim_hull, polygon_margin

    pts = np.array([[0.1, 0.05], [-0.1, 0.05], [-0.1, -0.05], [0.1, -0.05]])
    jitter = pts + 1e-12 * RNG.normal(size=pts.shape)
    hull = sim_hull(np.vstack([pts, jitter]))
    assert len(hull) == 4  # the 1e-9 rounding merges simulator jitter
    poly = ConvexPolygon(pts)
    for x, y in RNG.uniform(-0.2, 0.2, size=(50, 2)):
        assert polygon_margin((x, y), hull) == pytest.approx(poly.margin(x, y), abs=1e-9)
    assert polygon_margin((0.0, 0.0), hull[:2]) == -math.inf


def test_list_hull_and_polygon_equal_the_array_ones_bit_for_bit():
    # the walk's contact-margin log uses the list forms: same vertices, half-planes and margins
    # (duplicates, collinear and rounded point sets included; a differing order or arithmetic fails)
    from zmpmpc.geometry import convex_hull_list

    for i in range(300):
        pts = RNG.normal(size=(int(RNG.integers(1, 12)), 2)) * 0.1
        if i % 3 == 0:
            pts = np.round(pts, 2)
        if i % 5 == 0:
            pts[:, 1] = 0.5 * pts[:, 0]
        h = convex_hull(pts)
        hl = convex_hull_list(pts.tolist())
        assert np.array_equal(h, np.array(hl, dtype=float).reshape(-1, 2))
        if len(h) >= 3:
            a, b = ConvexPolygon(h), ConvexPolygon.from_points_list(hl)
            assert a._halfplanes == b._halfplanes and np.array_equal(a.vertices, b.vertices)
            for x, y in RNG.normal(size=(5, 2)) * 0.1:
                assert a.margin(x, y) == b.margin(x, y)


def test_convex_hull_drops_inner_and_collinear_points():
    h = convex_hull([[0, 0], [1, 0], [0.5, 0], [1, 1], [0, 1], [0.5, 0.5]])
    assert len(h) == 4
    area = 0.5 * sum(h[i, 0] * h[(i + 1) % 4, 1] - h[(i + 1) % 4, 0] * h[i, 1] for i in range(4))
    assert area == pytest.approx(1.0)  # CCW: positive area


def test_landing_area_uses_the_stance_frame():
    area = LandingArea()
    stance = np.array([0.5, 0.2, math.pi / 2])  # stance frame x along world +y
    p = to_world(stance, [0.1, 0.25])  # 0.1 m forward of the stance foot, 0.25 m to its left
    assert area.local(stance, p, "left") == pytest.approx((0.1, 0.25))
    assert area.local(stance, p, "right") == pytest.approx((0.1, -0.25))
    far = to_world(stance, [1.0, 0.25])
    np.testing.assert_allclose(area.clip(stance, far, "left"), to_world(stance, [area.x_max, 0.25]), atol=1e-15)


def test_polygon_vertices_are_a_read_only_copy():
    """Polygons are shared between support trackers (online.controller): neither the caller's array
    nor an in-place write may change one after construction."""
    import numpy as np
    import pytest

    from zmpmpc.geometry import ConvexPolygon

    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    poly = ConvexPolygon(pts)
    pts[0] = (5.0, 5.0)  # the caller's array stays the caller's
    assert poly.contains(0.5, 0.5) and not poly.contains(3.0, 3.0)
    with pytest.raises(ValueError):
        poly.vertices[0, 0] = 9.0
    listed = ConvexPolygon.from_points_list([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)])
    with pytest.raises(ValueError):
        listed.vertices[0, 0] = 9.0


def test_contains_world_equals_contains_of_to_local_at_the_edges():
    """Sole.contains_world (floats, every 20 ms cycle) decides exactly as contains(to_local(...)): points on
    the shrunk sole's edges and corners, one ulp inside and outside, under rotated poses, for arrays,
    tuples and Pose2."""
    import math

    import numpy as np

    from zmpmpc.geometry import Pose2, Sole, to_local, to_world

    sole, margin = Sole(), 0.03
    a, b = sole.length / 2 - margin, sole.width / 2 - margin
    rng = np.random.default_rng(3)
    n_in = n_out = 0
    for pose in ([0.1, -0.2, 0.0], [0.4, 0.1, 0.3], [-1.0, 2.0, -1.1], [0.0, 0.0, math.pi / 2]):
        for lx, ly in [(a, 0.0), (-a, b), (0.0, -b), (a, b)] + [tuple(rng.uniform(-1.2, 1.2, 2) * (a, b))
                                                                for _ in range(30)]:
            for scale in (1.0, math.nextafter(1.0, 0.0), math.nextafter(1.0, 2.0)):
                p = to_world(pose, np.array([lx * scale, ly * scale]))
                want = sole.contains(to_local(pose, p), margin, tol=0.0)
                for pz in (np.array(pose), tuple(pose), Pose2.of(pose)):
                    assert sole.contains_world(pz, p, margin, tol=0.0) == want
                assert sole.contains_world(pose, tuple(p.tolist()), margin, tol=0.0) == want
                n_in += want
                n_out += not want
    assert n_in > 40 and n_out > 40
