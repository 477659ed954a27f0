"""The MuJoCo environment of the HRP-2-class model (issue 5)."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco")

from zmpmpc.plants.hrp2.model import hrp2_params as hp  # noqa: E402
from zmpmpc.plants.hrp2.sim import (  # noqa: E402
    Hrp2Sim,
    Push,
    contact_zmp,
    displace,
    foot_zmp,
    inside_polygon,
    leg_ik,
    measured_zmp,
    preset,
    polygon_margin,
    step_edge,
    support_margin,
    support_polygon,
)
from zmpmpc.plants.hrp2.sim.zmp import convex_hull  # noqa: E402

L, W = 0.2172, 0.138


def sole_hull(sim: Hrp2Sim) -> np.ndarray:
    """The two sole rectangles' convex hull from the foot frames (flat feet)."""
    pts = []
    for foot in ("right", "left"):
        pos, rot = sim.foot_pose(foot)
        for sx in (-1, 1):
            for sy in (-1, 1):
                pts.append((pos + rot @ np.array([sx * L / 2, sy * W / 2, 0.0]))[:2])
    return convex_hull(np.array(pts))


@pytest.fixture(scope="module")
def sim() -> Hrp2Sim:
    return Hrp2Sim()


def test_stands_10s_in_half_sitting_with_zmp_inside_soles(sim):
    sim.reset()
    assert sim.dt == 0.001
    zmps = []

    def log(s: Hrp2Sim) -> None:
        z = measured_zmp(s).combined
        assert z is not None
        zmps.append(z)

    sim.run(10.0, log, every=10)
    assert sim.time == pytest.approx(10.0)
    assert not sim.fallen()
    hull = sole_hull(sim)
    z = np.array(zmps)
    assert all(inside_polygon(p, hull, margin=0.05) for p in z)  # 5 cm inside the soles
    # quiet stance: the ZMP sits near the sole centres and hardly moves
    assert np.abs(z[-100:, 0]).max() < 0.01 and np.abs(z[-100:, 1]).max() < 1e-3
    # the feet have not slipped or sunk
    for foot, y in (("right", -0.095), ("left", 0.095)):
        pos = sim.foot_pose(foot)[0]
        assert abs(pos[2]) < 1e-3 and abs(pos[1] - y) < 1e-3 and abs(pos[0]) < 1e-3
    # the servos hold the pose to within a degree; waist near the published 0.6487 m
    assert np.abs(sim.q - sim.targets).max() < math.radians(1.0)
    assert sim.base_pose()[0][2] == pytest.approx(0.6487, abs=0.003)
    # IMU at rest: gravity on the accelerometer, no rotation
    imu = sim.imu()
    assert np.linalg.norm(imu.acc) == pytest.approx(9.81, abs=0.02)
    assert imu.acc[2] > 9.81 * math.cos(math.radians(1.0))  # chest within 1 deg of upright
    assert np.abs(imu.gyro).max() < 1e-3


def test_falls_when_pushed_hard_and_survives_a_small_push(sim):
    sim.reset()
    sim.run(0.3)
    sim.add_push(Push(100.0, 0.0, 0.1, start=sim.time))  # 10 N s
    sim.run(2.5)
    assert not sim.fallen()
    sim.reset()
    sim.run(0.3)
    sim.add_push(Push(600.0, 0.0, 0.1, start=sim.time))  # 60 N s forward on the chest
    sim.run(2.5)
    assert sim.fallen()
    assert sim.base_pose()[0][0] > 0.3  # it fell forward


def test_ft_zmp_matches_contact_zmp(sim):
    sim.reset()
    sim.run(0.5)
    g = 9.81 * (58.0 - 2 * 0.2)  # weight above the two F/T sensors (sole plates below)
    m, c = measured_zmp(sim), contact_zmp(sim)
    assert m.fz_right + m.fz_left == pytest.approx(58.0 * 9.81, rel=2e-3)
    raw = measured_zmp(sim, compensate_sole=False)
    assert raw.fz_right + raw.fz_left == pytest.approx(g, rel=2e-3)
    assert np.allclose(m.combined, c.combined, atol=1e-4)
    assert np.allclose(m.right, c.right, atol=1e-4) and np.allclose(m.left, c.left, atol=1e-4)
    # dynamic: during and after a sideways push the two estimates still agree
    sim.add_push(Push(200.0, 90.0, 0.1, start=sim.time))
    diffs = []

    def cmp(s: Hrp2Sim) -> None:
        a, b = measured_zmp(s).combined, contact_zmp(s).combined
        if a is not None and b is not None:
            diffs.append(np.abs(a - b).max())

    sim.run(0.6, cmp, every=5)
    assert not sim.fallen()
    assert max(diffs) < 5e-3 and np.median(diffs) < 1e-3


def test_foot_zmp_formula():
    # a vertical force of 100 N at (0.03, -0.02) on the sole: tau = r x f
    f = np.array([0.0, 0.0, 100.0])
    tau = np.cross([0.03, -0.02, 0.0], f)
    assert foot_zmp(f, tau) == pytest.approx([0.03, -0.02])
    assert foot_zmp([0, 0, 1.0], [0, 0, 0]) is None  # unloaded foot


def test_edge_across_shrinks_support(sim):
    s = Hrp2Sim(terrain=preset("edge28"))  # 28 mm edge across x at x = 0.03, heel side raised
    s.run(2.0)
    assert not s.fallen()
    for foot in ("right", "left"):
        assert s.foot_pose(foot)[0][2] == pytest.approx(0.028, abs=1e-3)
    hull = support_polygon(s)
    assert hull[:, 0].max() == pytest.approx(0.03, abs=2e-3)  # toes overhang the edge
    assert hull[:, 0].min() == pytest.approx(-L / 2, abs=2e-3)
    z = measured_zmp(s).combined
    assert inside_polygon(z, hull, margin=0.01)
    # on flat ground the full sole reaches x = +0.1086
    sim.reset()
    assert support_polygon(sim)[:, 0].max() == pytest.approx(L / 2, abs=1e-3)


def test_support_margin_is_the_margin_in_the_support_polygon():
    # the walk's log: polygon_margin(p, support_polygon(sim)), bit for bit, on a partly supported sole
    s = Hrp2Sim(terrain=preset("edge28"))
    s.run(0.5)
    hull = support_polygon(s)
    assert len(hull) >= 3
    for x, y in ((0.0, 0.0), (0.02, 0.05), (0.05, 0.0), (-0.2, 0.3)):  # inside and outside
        assert support_margin(s, (x, y)) == polygon_margin((x, y), hull)


def test_sole_contact_points_are_the_loaded_sole_contacts():
    # the array readout selects the same contacts (world f_z >= min_force) as sole_contacts(), same points
    s = Hrp2Sim(terrain=preset("edge14"))
    for _ in range(40):
        s.step(13)
        for min_force in (1.0, 60.0):
            want = [pos[:2] for _, pos, f in s.sole_contacts() if f[2] >= min_force]
            got = s.sole_contact_points(min_force)
            assert len(got) == len(want) and all(np.array_equal(a, b) for a, b in zip(got, want))
    assert len(s.sole_contact_points(1.0)) >= 3


def test_edge_along_shrinks_one_foot(sim):
    s = Hrp2Sim(terrain=preset("edge14"))  # 14 mm edge along x under the left sole
    s.run(2.0)
    assert not s.fallen()
    assert s.foot_pose("left")[0][2] == pytest.approx(0.014, abs=1e-3)
    assert s.foot_pose("right")[0][2] == pytest.approx(0.0, abs=1e-3)
    left = [p for f, p, _ in s.sole_contacts() if f == "left"]
    ys = np.array(left)[:, 1]
    assert ys.min() == pytest.approx(0.095 - 0.0138, abs=2e-3)  # only the raised outer part
    assert ys.max() == pytest.approx(0.095 + W / 2, abs=2e-3)
    m, c = measured_zmp(s), contact_zmp(s)
    assert np.allclose(m.left, c.left, atol=1e-3)


def test_terrain_builders_and_complex_layout():
    t = step_edge(0.028, "across", edge=0.5)
    assert len(t.tiles) == 2 and t.height_under(0.6, 0.0) == pytest.approx(0.028)
    assert t.height_under(0.4, 0.0) == 0.0
    s = Hrp2Sim(terrain=preset("complex"))
    assert s.model.ngeom > Hrp2Sim().model.ngeom
    s.run(0.5)
    assert not s.fallen()
    with pytest.raises(ValueError, match="orientation"):
        step_edge(0.014, "diagonal")
    with pytest.raises(ValueError, match="terrain"):
        preset("moon")


def test_displacement_and_errors(sim, tmp_path):
    sim.reset()
    x0 = sim.base_pose()[0]
    displace(sim, (0.0, 0.0, 0.01))
    assert sim.base_pose()[0][2] == pytest.approx(x0[2] + 0.01)
    sim.run(1.0)  # dropped 1 cm: lands and stands
    assert not sim.fallen()
    with pytest.raises(ValueError, match="duration"):
        Push(100.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="magnitude"):
        Push(-1.0)
    with pytest.raises(ValueError, match="dx"):
        displace(sim, (2.0, 0.0, 0.0))
    with pytest.raises(FileNotFoundError, match="missing.xml"):
        Hrp2Sim(tmp_path / "missing.xml")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(ValueError, match="bad.xml"):
        Hrp2Sim(bad)
    with pytest.raises(ValueError, match="foot"):
        sim.ft("middle")
    with pytest.raises(ValueError, match="targets"):
        sim.set_targets(np.zeros(3))


def test_leg_ik_reproduces_half_sitting():
    d = math.radians
    dx = 0.3 * math.sin(d(26)) - 0.3 * math.sin(d(24))
    dz = 0.3 * math.cos(d(26)) + 0.3 * math.cos(d(24))
    hip, knee, ankle = leg_ik(dx, dz)
    assert (hip, knee, ankle) == pytest.approx((d(-26), d(50), d(-24)), abs=1e-12)
    assert hp.JOINT_NAMES[3] == "RLEG_KNEE"


def test_render_png(sim, tmp_path):
    from zmpmpc.plants.hrp2.sim import render

    if not render.gl_works():
        pytest.skip("no OpenGL backend (set MUJOCO_GL=egl or osmesa)")
    sim.reset()
    p = render.render_png(sim, tmp_path / "hs.png", width=96, height=96)
    import imageio.v3 as iio

    img = iio.imread(p)
    assert img.shape == (96, 96, 3) and img.std() > 5
