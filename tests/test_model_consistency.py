"""The MJCF and the URDF describe the same HRP-2-class robot (issue 5)."""

from __future__ import annotations

import json
import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
mujoco = pytest.importorskip("mujoco")
pin = pytest.importorskip("pinocchio")

import zmpmpc.plants.hrp2.model as robot  # noqa: E402
from zmpmpc.plants.hrp2.model import build  # noqa: E402
from zmpmpc.plants.hrp2.model import hrp2_params as hp  # noqa: E402

REPO_MODELS = Path(__file__).resolve().parents[1] / "models" / "hrp2"
FRAMES = ("trunk", "right_foot", "left_foot", "CHEST_LINK1", "HEAD_LINK1", "RARM_LINK6", "LARM_LINK6")


@pytest.fixture(scope="module")
def mj():
    m = mujoco.MjModel.from_xml_path(str(robot.model_path("mjcf")))
    return m, mujoco.MjData(m)


@pytest.fixture(scope="module")
def pn():
    m = pin.buildModelFromUrdf(str(robot.model_path("urdf")), pin.JointModelFreeFlyer())
    return m, m.createData()


def _mj_joint_names(m) -> list[str]:
    return [m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] != mujoco.mjtJoint.mjJNT_FREE]


def _random_config(rng: np.random.Generator, m) -> tuple[np.ndarray, np.ndarray]:
    """(MuJoCo qpos, joint angles in JOINT_NAMES order)."""
    q = np.array([rng.uniform(*m.jnt_range[m.joint(n).id]) for n in hp.JOINT_NAMES])
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    pos = rng.uniform(-1, 1, 3)
    return np.concatenate([pos, quat, q]), q


def _pin_q(pm, qpos: np.ndarray) -> np.ndarray:
    q = pin.neutral(pm)
    q[0:3] = qpos[0:3]
    w, x, y, z = qpos[3:7]
    q[3:7] = (x, y, z, w)  # pinocchio free-flyer quaternion is (x, y, z, w)
    for name, angle in zip(hp.JOINT_NAMES, qpos[7:]):
        q[pm.joints[pm.getJointId(name)].idx_q] = angle
    return q


def test_joint_names_and_order(mj, pn):
    m, _ = mj
    assert _mj_joint_names(m) == list(hp.JOINT_NAMES)
    assert len(hp.JOINT_NAMES) == 30
    assert [m.actuator(i).name for i in range(m.nu)] == list(hp.JOINT_NAMES)
    # the URDF declares the revolute joints in the same order
    tree = ET.parse(robot.model_path("urdf"))
    urdf = [j.get("name") for j in tree.getroot().iter("joint") if j.get("type") == "revolute"]
    assert urdf == list(hp.JOINT_NAMES)
    # pinocchio has the same joints (it orders sibling subtrees itself: map by name)
    pm, _ = pn
    assert sorted(pm.names[2:]) == sorted(hp.JOINT_NAMES)
    assert pm.nq == 7 + 30 and m.nq == 7 + 30


def test_joint_limits_match(mj, pn):
    m, _ = mj
    pm, _ = pn
    for n in hp.JOINT_NAMES:
        iq = pm.joints[pm.getJointId(n)].idx_q
        lo, hi = m.jnt_range[m.joint(n).id]
        assert pm.lowerPositionLimit[iq] == pytest.approx(lo, abs=1e-12)
        assert pm.upperPositionLimit[iq] == pytest.approx(hi, abs=1e-12)
    # published hip yaw ranges, mirrored
    assert np.rad2deg(m.jnt_range[m.joint("RLEG_HIP_Y").id]) == pytest.approx([-45, 30])
    assert np.rad2deg(m.jnt_range[m.joint("LLEG_HIP_Y").id]) == pytest.approx([-30, 45])


def test_total_mass(mj, pn):
    m, _ = mj
    pm, _ = pn
    assert m.body_subtreemass[0] == pytest.approx(58.0, abs=1e-9)
    assert pin.computeTotalMass(pm) == pytest.approx(58.0, abs=1e-9)
    assert hp.default_params().mass.total() == pytest.approx(58.0, abs=1e-12)


def test_fk_and_com_match_at_random_configs(mj, pn):
    m, d = mj
    pm, pd = pn
    rng = np.random.default_rng(5)
    fids = {f: pm.getFrameId(f) for f in FRAMES + ("imu",)}
    for _ in range(20):
        qpos, _ = _random_config(rng, m)
        d.qpos[:] = qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        q = _pin_q(pm, qpos)
        pin.framesForwardKinematics(pm, pd, q)
        for f in FRAMES:
            b = m.body(f).id
            assert np.allclose(d.xpos[b], pd.oMf[fids[f]].translation, atol=1e-6), f
            assert np.allclose(d.xmat[b].reshape(3, 3), pd.oMf[fids[f]].rotation, atol=1e-6), f
        assert np.allclose(d.site_xpos[m.site("imu").id], pd.oMf[fids["imu"]].translation, atol=1e-6)
        c = pin.centerOfMass(pm, pd, q)
        assert np.allclose(d.subtree_com[0], c, atol=1e-6)


def test_numpy_fk_matches_mujoco(mj):
    m, d = mj
    rng = np.random.default_rng(1)
    qpos, q = _random_config(rng, m)
    qpos[0:7] = (0, 0, 0, 1, 0, 0, 0)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    poses = hp.forward_kinematics(q)
    for f in FRAMES:
        assert np.allclose(d.xpos[m.body(f).id], poses[f][0], atol=1e-9)


def test_half_sitting_waist_height_and_com(mj, pn):
    m, d = mj
    key = m.key("half_sitting").id
    mujoco.mj_resetDataKeyframe(m, d, key)
    mujoco.mj_forward(m, d)
    expected = 0.105 + 0.3 * math.cos(math.radians(26)) + 0.3 * math.cos(math.radians(24))
    assert expected == pytest.approx(0.6487, abs=5e-5)
    for f in ("right_foot", "left_foot"):
        assert d.xpos[m.body(f).id][2] == pytest.approx(0.0, abs=1e-12)
        assert np.allclose(d.xmat[m.body(f).id].reshape(3, 3), np.eye(3), atol=1e-12)
    waist = d.xpos[m.body("trunk").id][2]
    assert waist == pytest.approx(0.6487, abs=1e-4)
    assert waist == pytest.approx(expected, abs=1e-12)
    # published joint angles
    q = d.qpos[7:]
    assert np.rad2deg(q[:6]) == pytest.approx([0, 0, -26, 50, -24, 0])
    # CoM: published 0.807-0.814 m in half-sitting, over the sole centres
    com = d.subtree_com[0]
    assert 0.807 <= com[2] <= 0.814
    assert abs(com[0]) < 1e-3 and abs(com[1]) < 1e-9
    # the same from pinocchio
    pm, pd = pn
    qp = _pin_q(pm, d.qpos.copy())
    assert np.allclose(pin.centerOfMass(pm, pd, qp), com, atol=1e-9)
    pin.framesForwardKinematics(pm, pd, qp)
    assert pd.oMf[pm.getFrameId("right_foot")].translation[2] == pytest.approx(0.0, abs=1e-12)
    # straight legs: the published 0.705 m
    assert m.body("trunk").pos[2] == pytest.approx(0.705, abs=1e-12)


def test_feet_frames_and_sole(mj):
    m, d = mj
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    for f, y in (("right_foot", -0.095), ("left_foot", 0.095)):
        b = m.body(f).id
        # foot frame 0.105 m below the ankle, at the sole centre
        ankle = d.xpos[m.body(f"{f[0].upper()}LEG_LINK5").id]
        assert np.allclose(ankle - d.xpos[b], (0, 0, 0.105), atol=1e-12)
        assert d.xpos[b][1] == pytest.approx(y)
        sole = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b and m.geom_contype[g]]
        assert len(sole) == 1
        g = sole[0]
        assert m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH
        mid = m.geom_dataid[g]
        v = m.mesh_vert[m.mesh_vertadr[mid]:m.mesh_vertadr[mid] + m.mesh_vertnum[mid]].astype(float)
        # at q = 0 the foot frame is parallel to the world: the sole's extents and bottom face
        world = d.geom_xpos[g] + v @ d.geom_xmat[g].reshape(3, 3).T
        assert np.ptp(world, axis=0) == pytest.approx([0.2172, 0.138, 0.02], abs=1e-6)
        assert world[:, 2].min() == pytest.approx(d.xpos[b][2], abs=1e-6)
        assert world[:, :2].mean(axis=0) == pytest.approx(d.xpos[b][:2], abs=1e-6)
        assert m.site(f"{f[0]}f_ft").bodyid == b
        assert np.allclose(m.site(f"{f[0]}f_ft").pos, 0)
    assert np.allclose(m.site("imu").pos, (-0.13, 0, 0.118))
    assert m.opt.timestep == 0.001
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    names = {m.sensor(i).name for i in range(m.nsensor)}
    assert {"rf_force", "rf_torque", "lf_force", "lf_torque", "imu_quat", "imu_gyro", "imu_acc"} <= names
    assert all(f"q_{j}" in names and f"dq_{j}" in names for j in hp.JOINT_NAMES)


def test_committed_files_are_fresh(tmp_path):
    mjf, urf = build.write_model(tmp_path)
    assert mjf.read_bytes() == (REPO_MODELS / "hrp2.xml").read_bytes()
    assert urf.read_bytes() == (REPO_MODELS / "hrp2.urdf").read_bytes()
    assert build.main(["--out", str(REPO_MODELS), "--check"]) == 0
    assert "NOT the maker's HRP-2 model" in mjf.read_text()


def test_placo_frames():
    placo = pytest.importorskip("placo")
    r = placo.HumanoidRobot(str(robot.model_path("urdf")))
    r.update_kinematics()
    for f in ("trunk", "left_foot", "right_foot"):
        r.get_T_world_frame(f)


def test_model_path_and_errors(tmp_path, monkeypatch):
    assert robot.model_path("mjcf").name == "hrp2.xml"
    assert robot.model_path("urdf").name == "hrp2.urdf"
    with pytest.raises(ValueError, match="kind"):
        robot.model_path("sdf")
    missing = tmp_path / "nope.xml"
    with pytest.raises(FileNotFoundError, match="nope.xml"):
        robot.resolve_model(missing)
    # installed without the repository: generated into the cache
    monkeypatch.setattr(robot, "_repo_dir", lambda: tmp_path / "absent")
    monkeypatch.setenv("ZMPMPC_CACHE", str(tmp_path / "cache"))
    p = robot.model_path("mjcf")
    assert p.parent == tmp_path / "cache" / "models" / "hrp2"
    assert p.read_bytes() == (REPO_MODELS / "hrp2.xml").read_bytes()


def test_parameter_file_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.json"):
        hp.load_params(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        hp.load_params(bad)
    bad.write_text(json.dumps({"mass": {"waist": -1.0}}))
    with pytest.raises(ValueError, match=r"mass\.waist"):
        hp.load_params(bad)
    bad.write_text(json.dumps({"mass": {"wiast": 9.0}}))
    with pytest.raises(ValueError, match="wiast"):
        hp.load_params(bad)
    bad.write_text(json.dumps({"contact": {"solref": [0.001, 1.0]}}))
    with pytest.raises(ValueError, match=r"contact\.solref"):
        hp.load_params(bad)
    ok = tmp_path / "ok.json"
    ok.write_text(json.dumps({"servos": {"leg": {"kp": 4000}}}))
    p = hp.load_params(ok)
    assert p.servos.leg.kp == 4000.0
    assert 'kp="4000"' in build.mjcf_string(p)
    assert build.main(["--params", str(tmp_path / "missing.json"), "--out", str(tmp_path)]) == 2


def test_import_zmpmpc_stays_light():
    import subprocess
    import sys

    code = ("import sys, zmpmpc, zmpmpc.plants.hrp2.model, zmpmpc.plants.hrp2.model.hrp2_params; "
            "print('mujoco' in sys.modules, 'pinocchio' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
