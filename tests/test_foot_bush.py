"""The foot bush and the soft contact presets of the MuJoCo model (issue 22, section 1; docs/model.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from zmpmpc.plants.hrp2.model import JOINT_NAMES, build, hrp2_params as hp, model_path  # noqa: E402

W = hp.default_params().mass.total() * 9.81  # the check's standing load: the whole robot on one sole


def test_rigid_presets_are_the_committed_model():
    assert build.mjcf_string(foot="rigid", contact="rigid") == model_path("mjcf").read_text(encoding="utf-8")


@pytest.mark.parametrize("foot", ["stiff", "compliant"])
def test_bush_joints_carry_the_preset(foot):
    bush = hp.FOOT_PRESETS[foot]
    m = mujoco.MjModel.from_xml_string(build.mjcf_string(foot=foot))
    assert m.nq == 7 + len(JOINT_NAMES) + 6
    for side in ("R", "L"):
        for i, name in enumerate(build.bush_joint_names(side)):
            j = m.joint(name).id
            d = m.jnt_dofadr[j]
            assert m.jnt_stiffness[j] == bush.stiffness[i]
            assert m.dof_damping[d] == bush.damping[i]
            assert m.dof_armature[d] == bush.armature[i]
            assert m.qpos_spring[m.jnt_qposadr[j]] == 0.0
            assert m.jnt_type[j] == (mujoco.mjtJoint.mjJNT_SLIDE if i == 0 else mujoco.mjtJoint.mjJNT_HINGE)
        # the F/T site sits in the massless body above the bush, at the rigid model's sole frame
        ft = m.body(build.ft_body_name(side)).id
        assert m.body_mass[ft] == 0.0
        assert m.site_bodyid[m.site(f"{side.lower()}f_ft").id] == ft
        assert m.body_parentid[m.body(hp.RIGHT_FOOT if side == "R" else hp.LEFT_FOOT).id] == ft
    # the keyframe is half-sitting with the bushes at rest
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    q = [d.qpos[m.jnt_qposadr[m.joint(n).id]] for n in JOINT_NAMES]
    assert np.allclose(q, hp.half_sitting_q())


@pytest.mark.parametrize("foot", ["stiff", "compliant"])
def test_sole_mode_is_well_below_the_step_rate(foot):
    """omega dt of the sole's own bush modes (FootBush docstring): <= 0.3 at 1 ms."""
    p = hp.default_params()
    sole = hp.box_inertia(p.mass.sole_plate, p.leg.sole_length, p.leg.sole_width, 0.01)
    d2 = p.mass.sole_plate * 0.005**2  # the sole's CoM is 5 mm above the joint anchor
    wdt = hp.FOOT_PRESETS[foot].omega_dt(p.mass.sole_plate, (sole[0] + d2, sole[1] + d2), p.sim.timestep)
    assert max(wdt) <= 0.3


@pytest.mark.parametrize("foot,k", [("compliant", (4.0e4, 600.0, 600.0)), ("stiff", (1.0e6, 2.5e3, 2.5e3))])
def test_static_deflection_is_load_over_stiffness(foot, k):
    from zmpmpc.plants.hrp2.sim.bush import MOMENT_ARMS, static_deflection

    r = static_deflection(foot, standing=False)
    assert r["vertical"]["expected_m"] == pytest.approx(W / k[0], rel=1e-12)
    assert r["vertical"]["measured_m"] == pytest.approx(W / k[0], rel=0.05)
    assert r["pitch"]["measured_rad"] == pytest.approx(W * MOMENT_ARMS[0] / k[2], rel=0.05)
    assert r["roll"]["measured_rad"] == pytest.approx(W * MOMENT_ARMS[1] / k[1], rel=0.05)
    assert r["ok"]
    if foot == "compliant":  # the issue's numbers: about 14 mm under one foot, 3.8 deg under 39.8 N m
        assert 1e3 * r["vertical"]["measured_m"] == pytest.approx(14.2, abs=0.1)
        assert math.degrees(r["pitch"]["measured_rad"]) == pytest.approx(3.80, abs=0.02)


def test_rigid_foot_does_not_deflect():
    from zmpmpc.plants.hrp2.sim.bush import static_deflection

    r = static_deflection("rigid", standing=False)
    assert abs(r["vertical"]["measured_m"]) < 1e-9 and r["vertical"]["expected_m"] == 0.0
    assert abs(r["pitch"]["measured_rad"]) < 1e-9 and abs(r["roll"]["measured_rad"]) < 1e-9
    assert r["ok"]


def test_standing_compliant_is_quiet_and_matches_ft():
    """Standing on both feet, each bush carries half the weight less the sole: F_z / k_z = 7.06 mm; the
    armature keeps the 1 ms simulation free of the sole's numerical rocking (FootBush docstring)."""
    from zmpmpc.plants.hrp2.sim import Hrp2Sim, measured_zmp

    sim = Hrp2Sim(foot="compliant")
    zs, qs = [], []
    for _ in range(1000):
        sim.step()
        zs.append(measured_zmp(sim).combined[0])
        qs.append(sim.bush_deflection("right")[0])
    fz = sim.ft("right")[0][2]
    assert qs[-1] == pytest.approx(fz / 4.0e4, rel=0.01)
    assert 1e3 * qs[-1] == pytest.approx(1e3 * (W / 2 - 0.2 * 9.81) / 4.0e4, abs=0.1)
    # no 25 Hz rocking: the ZMP's deviation from its 50 ms running mean stays below 1 mm
    z = np.array(zs)
    hf = z[25:-25] - np.convolve(z, np.ones(50) / 50, mode="same")[25:-25]
    assert np.max(np.abs(hf)) < 1e-3
    assert not sim.fallen()


def test_ft_frame_is_above_the_bush():
    """The F/T wrench is expressed in the ankle-fixed frame (ft_pose), the sole (foot_pose) is below it by
    the bush's deflection; without a bush the two are the same."""
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    sim = Hrp2Sim(foot="compliant")
    p_ft, R_ft = sim.ft_pose("right")
    p_s, R_s = sim.foot_pose("right")
    qz, qr, qp = sim.bush_deflection("right")
    assert R_ft.T @ (p_s - p_ft) == pytest.approx([0.0, 0.0, qz], abs=1e-12)
    R = R_ft.T @ R_s  # Rx(qr) Ry(qp)
    assert R[2, 1] == pytest.approx(math.sin(qr) * math.cos(qp), abs=1e-12)
    assert R[0, 2] == pytest.approx(math.sin(qp), abs=1e-12)
    rigid = Hrp2Sim()
    for a, b in zip(rigid.ft_pose("left"), rigid.foot_pose("left")):
        assert np.array_equal(a, b)


@pytest.mark.parametrize("contact,mm", [("rigid", 0.02), ("rubber", 0.53), ("carpet", 1.98)])
def test_contact_compression_under_the_standing_load(contact, mm):
    """The sole's sinking below the floor standing on both feet (docs/model.md, the contact presets)."""
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    sim = Hrp2Sim(contact=contact)
    sim.step(1000)
    z = -0.5 * (sim.foot_pose("right")[0][2] + sim.foot_pose("left")[0][2])
    assert 1e3 * z == pytest.approx(mm, abs=max(0.01, 0.05 * mm))
    assert not sim.fallen()


def _penetration(sim, foot):
    """The mean penetration [m] of the foot's sole contacts (MuJoCo's contact distance, negative inside)."""
    d = sim.data
    gs = sim._sole_geoms[foot]
    return float(np.mean([-d.contact.dist[i] for i in range(d.ncon)
                          if d.contact.geom1[i] in gs or d.contact.geom2[i] in gs]))


def test_contact_compression_grows_with_the_load():
    """MuJoCo's soft contact at rest is a linear spring per contact point (CONTACT_PRESETS): leaning the
    robot onto the left foot sinks that sole in proportion to its load (docs/model.md)."""
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    sim = Hrp2Sim(contact="carpet")
    sim.step(500)
    both, f0 = _penetration(sim, "left"), sim.ft("left")[0][2]
    sim.data.xfrc_applied[sim.body_id("trunk"), 1] = 30.0  # a constant lateral force on the waist
    sim.step(1500)
    f1 = sim.ft("left")[0][2]
    assert f1 > 1.2 * f0 and not sim.fallen()
    assert _penetration(sim, "left") / both == pytest.approx(f1 / f0, rel=0.1)


def test_bad_presets_name_the_field():
    from zmpmpc.plants.hrp2.adapter import WalkConfig
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    with pytest.raises(ValueError, match="foot"):
        WalkConfig.of(foot="soft")
    with pytest.raises(ValueError, match="contact"):
        WalkConfig.of(contact="grass")
    with pytest.raises(ValueError, match="foot='soft'"):
        Hrp2Sim(foot="soft")
    with pytest.raises(ValueError, match="contact='grass'"):
        build.mjcf_string(contact="grass")
    assert WalkConfig.of(foot="compliant", contact="carpet").foot == "compliant"


def test_adapter_refuses_a_sim_of_another_foot():
    from zmpmpc.plants.hrp2.adapter import Hrp2Adapter, WalkConfig
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    with pytest.raises(ValueError, match="foot='rigid'"):
        Hrp2Adapter(WalkConfig.of(foot="compliant"), sim=Hrp2Sim(), ik=object())


def test_model_check_command(capsys, monkeypatch):
    import json

    from zmpmpc.cli import main

    assert main(["model", "--foot", "compliant", "--check", "--no-standing"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"vertical", "pitch", "roll"}
    assert out["vertical"]["expected_m"] == pytest.approx(W / 4.0e4, rel=1e-5)
    # a model whose bush is twice as stiff as the preset says: half the deflection, the check fails
    real = build.mjcf_string

    def wrong(*a, **k):
        return real(*a, **k).replace('stiffness="40000"', 'stiffness="80000"')

    monkeypatch.setattr(build, "mjcf_string", wrong)
    assert main(["model", "--foot", "compliant", "--check", "--no-standing"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["vertical"]["measured_m"] == pytest.approx(0.5 * out["vertical"]["expected_m"], rel=0.01)


def test_estimator_models_the_bush_from_the_wrench():
    """StateEstimator step 7: the deflection from the F/T wrench tracks MuJoCo's bush joints, and the CoM
    height is right (the rigid estimator puts it 7 mm too high: the bushes' compression it cannot see)."""
    from zmpmpc.plants.hrp2.adapter import sim_foot_T
    from zmpmpc.plants.hrp2.estimator import EstimatorConfig, StateEstimator
    from zmpmpc.plants.hrp2.sim import Hrp2Sim, Push

    sim = Hrp2Sim(foot="compliant")
    b = hp.FOOT_PRESETS["compliant"]
    aware = StateEstimator(EstimatorConfig(foot_stiffness=b.stiffness, foot_damping=b.damping))
    rigid = StateEstimator(EstimatorConfig())
    Tl, Tr = sim_foot_T(sim, "left"), sim_foot_T(sim, "right")
    aware.reset(sim.q, Tl, Tr, sim.imu().quat, wrench_left=sim.ft("left"), wrench_right=sim.ft("right"))
    rigid.reset(sim.q, Tl, Tr, sim.imu().quat)
    sim.add_push(Push(60.0, direction=0.0, duration=0.2, start=0.3))
    worst = np.zeros(3)
    for _ in range(1500):
        sim.step()
        imu = sim.imu()
        kw = dict(q_meas=sim.q, imu_quat=imu.quat, gyro=imu.gyro, wrench_left=sim.ft("left"),
                  wrench_right=sim.ft("right"))
        ea, er = aware.update(**kw), rigid.update(**kw)
        worst = np.maximum(worst, np.abs(np.array(aware.deflection["right"]) - sim.bush_deflection("right")))
    assert worst[0] < 2e-4 and worst[1] < 2e-3 and worst[2] < 2e-3  # the push tilts the bush by 50 mrad
    c = sim.com()
    assert abs(ea.com[2] - c[2]) < 5e-4
    assert er.com[2] - c[2] > 5e-3
    assert np.linalg.norm(ea.com[:2] - c[:2]) < 2e-3


def test_estimator_bush_without_damping_is_hooke():
    from zmpmpc.plants.hrp2.estimator import EstimatorConfig, StateEstimator

    est = StateEstimator(EstimatorConfig(foot_stiffness=(4.0e4, 600.0, 500.0)))
    d = est._bush_step([0.0, 0.0, 0.0], (3.0, -2.0, 400.0), (12.0, -30.0, 0.0))
    dz = 400.0 / 4.0e4
    assert d == pytest.approx([dz, (12.0 + dz * -2.0) / 600.0, (-30.0 - dz * 3.0) / 500.0], rel=1e-12)
    with pytest.raises(ValueError, match="foot_stiffness"):
        EstimatorConfig(foot_stiffness=(4.0e4, 0.0, 600.0))
    with pytest.raises(ValueError, match="foot_damping"):
        EstimatorConfig(foot_damping=(1.0, 1.0, 1.0))


def test_stabilizer_follows_the_foot_when_the_loop_knows_the_bush():
    from zmpmpc.plants.hrp2.adapter import FOOT_STABILIZERS, MODEL_ZMP_LAG, WalkConfig, stabilizer_config
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig

    assert stabilizer_config(WalkConfig()).zmp_lag == MODEL_ZMP_LAG
    for foot in ("stiff", "compliant"):
        st = stabilizer_config(WalkConfig.of(foot=foot))
        for k, v in FOOT_STABILIZERS[foot].items():
            assert getattr(st, k) == v
        assert stabilizer_config(WalkConfig.of(foot=foot, bush_aware=False)).zmp_lag == MODEL_ZMP_LAG
        mine = StabilizerConfig(zmp_lag=0.05)
        assert stabilizer_config(WalkConfig.of(foot=foot, stabilizer=mine)) is mine
    assert stabilizer_config(WalkConfig.of(foot="compliant", stabilizer=None)) is None


def test_foot_options_on_the_commands(capsys):
    from zmpmpc.cli import build_parser, main

    p = build_parser()
    for cmd in (["walk"], ["demo"], ["reproduce", "fig11"], ["push-table", "--plant", "mujoco"], ["model"]):
        a = p.parse_args(cmd + ["--foot", "compliant", "--contact", "carpet"])
        assert (a.foot, a.contact) == ("compliant", "carpet")
        # not given: None, i.e. the --config file's preset, else WalkConfig's default (rigid)
        assert (p.parse_args(cmd).foot, p.parse_args(cmd).contact) == (None, None)
    assert main(["push-table", "--plant", "lipm", "--foot", "stiff", "--out", "unused_dir"]) == 2
    assert "only with --plant mujoco" in capsys.readouterr().err


def test_push_cells_keep_their_checkpoint_keys_when_rigid():
    from zmpmpc.studies.push_table import Cell, PushTableSpec, _cell_key

    assert "foot" not in _cell_key(Cell("forward", 0.5, "all", plant="mujoco"))
    k = _cell_key(Cell("forward", 0.5, "all", plant="mujoco", foot="compliant"))
    assert "foot='compliant'" in k and "contact" not in k
    assert {c.foot for c in PushTableSpec(adjusters=("all",), plant="mujoco", foot="stiff").cells()} == {"stiff"}
    with pytest.raises(ValueError, match="plant 'mujoco'"):
        PushTableSpec(adjusters=("all",), plant="lipm", foot="stiff")
