"""Tests of zmpmpc.plants.hrp2.estimator: configuration errors, quaternion order, contact hysteresis,
the anchor logic, the LIPM Kalman filter on a synthetic pendulum, and the error against MuJoCo's
ground truth standing and after a push (the HRP-2-class model, servos holding half-sitting)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from zmpmpc.plants.hrp2.estimator import (EstimatorConfig, StateEstimator, lipm_kalman,  # noqa: E402
                                        quat_wxyz_to_rot)

MG = 58.0 * 9.81


@pytest.mark.parametrize("field, value", [
    ("com_height", 0.1), ("dt", 0.0), ("contact_on", 0.0), ("contact_off", 60.0), ("sigma_meas", 0.0),
    ("sigma_acc", -1.0), ("sigma_bias", float("nan")), ("vz_tau", 0.0), ("sole_plate_mass", -0.1),
    ("anchor_confirm_fraction", 1.0),
])
def test_bad_config_is_a_clear_error_naming_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        EstimatorConfig(**{field: value})


def test_quaternion_order_is_w_x_y_z():
    """(cos 45, 0, 0, sin 45) is +90 deg about z in MuJoCo's (w, x, y, z) order: x -> y. Read as
    PlaCo/Pinocchio's (x, y, z, w) it would be a 180 deg turn about an axis in the x-z plane."""
    h = math.sqrt(0.5)
    R = quat_wxyz_to_rot([h, 0.0, 0.0, h])
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="imu_quat"):
        quat_wxyz_to_rot([0.0, 0.0, 0.0, 0.0])


def _wrench(fz: float, tx: float = 0.0, ty: float = 0.0):
    return np.array([0.0, 0.0, fz]), np.array([tx, ty, 0.0])


def test_update_before_reset_and_bad_q_are_errors(half_sitting):
    q, feet = half_sitting
    est = StateEstimator()
    with pytest.raises(ValueError, match="reset"):
        est.update(q_meas=q, imu_quat=[1, 0, 0, 0], gyro=np.zeros(3), wrench_left=_wrench(MG / 2),
                   wrench_right=_wrench(MG / 2))
    est.reset(q, feet["left"], feet["right"])
    with pytest.raises(ValueError, match="q_meas"):
        est.update(q_meas=q[:10], imu_quat=[1, 0, 0, 0], gyro=np.zeros(3), wrench_left=_wrench(MG / 2),
                   wrench_right=_wrench(MG / 2))


def test_contact_hysteresis_and_anchor(half_sitting):
    """Contact leaves below contact_off (30 N) and returns only above contact_on (50 N). With the
    joints unchanged, the base follows the remaining anchor (the CoM estimate does not move), and
    the foot that touches down again is anchored where the kinematics put it."""
    q, feet = half_sitting
    est = StateEstimator()
    est.reset(q, feet["left"], feet["right"], imu_quat=[1.0, 0.0, 0.0, 0.0])

    def up(fl, fr):
        return est.update(q_meas=q, imu_quat=[1.0, 0.0, 0.0, 0.0], gyro=np.zeros(3), wrench_left=_wrench(fl),
                          wrench_right=_wrench(fr))

    c0 = up(MG / 2, MG / 2).com_kinematic
    seq = [(40.0, "both"), (20.0, "right"), (40.0, "right"), (60.0, "both")]
    for fl, want in seq:
        e = up(fl, MG - fl)
        assert e.contact == want, (fl, e.contact)
        np.testing.assert_allclose(e.com_kinematic, c0, atol=1e-12)
    np.testing.assert_allclose(e.sole_pose("left")[:3, 3], feet["left"][:3, 3], atol=1e-12)
    e = up(0.0, 0.0)
    assert e.contact == "none" and e.zmp is None


def test_a_touching_down_foot_is_anchored_for_good_only_once_it_carries_half_the_load(half_sitting):
    """A sole that touches down with little load is re-anchored where the kinematics from the other
    (confirmed) foot put it, and gives the base no weight: a left leg that moves while lightly loaded
    (a sole still rolling or sliding) moves that anchor, not the CoM estimate. Above half the load
    (anchor_confirm_fraction 0.5) the anchor is fixed; with 0 it is fixed at the first contact."""
    from zmpmpc.plants.hrp2.model import JOINT_NAMES

    q0, feet = half_sitting
    q1 = q0.copy()
    q1[list(JOINT_NAMES).index("LLEG_HIP_P")] += 0.02  # left hip pitch: the left sole moves
    for frac in (0.5, 0.0):
        est = StateEstimator(EstimatorConfig(anchor_confirm_fraction=frac))
        est.reset(q0, feet["left"], feet["right"], imu_quat=[1.0, 0.0, 0.0, 0.0])

        def up(q, fl, fr):
            return est.update(q_meas=q, imu_quat=[1.0, 0.0, 0.0, 0.0], gyro=np.zeros(3),
                              wrench_left=_wrench(fl), wrench_right=_wrench(fr))

        c0 = up(q0, 0.0, MG).com_kinematic  # the left foot lifts off
        up(q0, 100.0, MG - 100.0)  # touches down lightly at its old place
        e = up(q1, 100.0, MG - 100.0)  # the lightly loaded left leg moves
        moved = e.sole_position("left")[0] - feet["left"][0, 3]
        if frac > 0.0:
            assert abs(moved) > 0.005  # re-anchored with the kinematics, the base stays on the right foot
            cx_right_only = e.com_kinematic[0]
            e = up(q1, 0.6 * MG, 0.4 * MG)  # now it carries 60 %: confirmed, the base uses both
            np.testing.assert_allclose(e.com_kinematic[0], cx_right_only, atol=1e-9)
            e2 = up(q0, 0.6 * MG, 0.4 * MG)  # the leg moves back: the confirmed anchor stays
            np.testing.assert_allclose(e2.sole_position("left"), e.sole_position("left"), atol=1e-12)
        else:
            np.testing.assert_allclose(moved, 0.0, atol=1e-12)  # anchored at the first contact
            assert abs(e.com_kinematic[0] - c0[0]) > 1e-4  # the loaded anchor pulls the base


def test_zmp_from_the_wrenches_at_the_anchored_soles(half_sitting):
    """Left foot 300 N with its CoP 2 cm forward (tau_y = -6 N m), right 200 N at its centre: the
    combined ZMP is the f_z-weighted mean (soles level), after the 0.2 kg sole plates are added."""
    q, feet = half_sitting
    est = StateEstimator(EstimatorConfig(sole_plate_mass=0.0))
    est.reset(q, feet["left"], feet["right"], imu_quat=[1.0, 0.0, 0.0, 0.0])
    e = est.update(q_meas=q, imu_quat=[1.0, 0.0, 0.0, 0.0], gyro=np.zeros(3), wrench_left=_wrench(300.0, ty=-6.0),
                   wrench_right=_wrench(200.0))
    pl, pr = feet["left"][:2, 3] + [0.02, 0.0], feet["right"][:2, 3]
    np.testing.assert_allclose(e.zmp, (300 * pl + 200 * pr) / 500, atol=1e-12)


def test_lipm_kalman_filter_recovers_velocity_and_bias_of_a_pendulum():
    """Synthetic LIPM: the CoM sways c(t) = 2 cm sin(2 pi 0.8 t), the ZMP that makes it is
    p = c - c'' / omega^2 - b (Eq. (1) with a constant bias b = 3 mm); measured c only, 0.1 mm
    white noise every ms (what ~1e-4 rad of encoder noise on the leg joints gives at a 0.8 m
    lever). Over the last 2 s of 6 s the velocity error is < 10 % of the 0.1 m/s sway velocity (a
    raw difference quotient would have 0.14 m/s of noise) and the bias error has decayed as the
    filter's slowest error mode (eigenvalue of (I - L H) A_d) predicts, 3 mm exp(lambda 4 s),
    plus 0.3 mm for the noise (the bias is observable only through c'')."""
    omega, dt = math.sqrt(9.81 / 0.81), 0.001
    cfg = EstimatorConfig()
    Ad, Bd, L = lipm_kalman(omega, dt, cfg.sigma_meas, cfg.sigma_acc, cfg.sigma_bias)
    rng = np.random.default_rng(1)
    W, A, b = 2 * math.pi * 0.8, 0.02, 0.003
    xe = np.zeros(3)
    errs = []
    for k in range(6000):
        t = (k + 1) * dt
        c, v = A * math.sin(W * t), A * W * math.cos(W * t)
        p_prev = A * math.sin(W * (t - dt)) * (1 + W * W / omega**2) - b  # the input held over the step
        xe = Ad @ xe + Bd * p_prev
        xe = xe + L * (c + rng.normal(0, 1e-4) - xe[0])
        if k >= 4000:
            errs.append(xe - (c, v, b))
    e = np.array(errs)
    assert np.sqrt(np.mean(e[:, 1] ** 2)) < 0.1 * A * W
    F = (np.eye(3) - np.outer(L, [1.0, 0.0, 0.0])) @ Ad
    lam = float(np.max(np.log(np.abs(np.linalg.eigvals(F))))) / dt
    assert lam < 0
    assert abs(np.mean(e[:, 2])) < b * math.exp(lam * 4.0) + 3e-4


@pytest.fixture(scope="module")
def sim():
    pytest.importorskip("mujoco")
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    return Hrp2Sim()


def _run(sim, seconds, push=None, gyro_only=False):
    from zmpmpc.plants.hrp2.sim import measured_zmp
    from zmpmpc.plants.hrp2.standing import sole_pose

    sim.reset()
    if push is not None:
        sim.add_push(push)
    est = StateEstimator()
    est.reset(sim.q, sole_pose(sim, "left"), sole_pose(sim, "right"), sim.imu().quat)
    rows = []
    for k in range(int(round(seconds / sim.dt))):
        sim.step()
        imu = sim.imu()
        e = est.update(q_meas=sim.q, imu_quat=None if gyro_only else imu.quat, gyro=imu.gyro,
                       wrench_left=sim.ft("left"), wrench_right=sim.ft("right"))
        c, v = sim.com(), sim.com_velocity()
        rows.append(np.r_[e.com - c, e.com_velocity[:2] - v[:2], e.dcm - (c[:2] + v[:2] / est.omega),
                          e.zmp - measured_zmp(sim).combined, v[:2]])
    return np.array(rows)


def test_standing_error_against_mujoco_is_below_1mm(sim):
    """Standing 0.5 s on the servos: CoM, DCM and ZMP errors rms < 1 mm (measured 0.001 mm: the
    model is the simulated one, the remaining error is the contacts' 0.02 mm sinking and servo
    compliance the rigid kinematics do see through the measured angles)."""
    r = _run(sim, 0.5)
    rms = np.sqrt(np.mean(r ** 2, axis=0))
    assert np.all(rms[0:3] < 1e-3)
    assert np.all(rms[5:7] < 1e-3)
    assert np.all(rms[7:9] < 1e-3)


def test_push_error_against_mujoco_separates_the_sway(sim):
    """50 N x 0.1 s forward on the chest (the ~1.85 Hz sway, peak CoM velocity several cm/s): the
    CoM stays within 0.5 mm rms, the velocity error below 5 % of the peak sway velocity and the DCM
    within 1 mm rms (bench: docs/stabilizer.md)."""
    from zmpmpc.plants.hrp2.sim import Push

    r = _run(sim, 1.5, push=Push(50.0, 0.0, 0.1, 0.1))
    rms = np.sqrt(np.mean(r ** 2, axis=0))
    vpeak = np.max(np.abs(r[:, 9]))
    assert vpeak > 0.02
    assert rms[0] < 5e-4
    assert rms[3] < 0.05 * vpeak
    assert rms[5] < 1e-3


def test_gyro_propagation_keeps_the_estimate_without_the_quaternion(sim):
    """Without the IMU quaternion the attitude is integrated from the gyro: standing, 0.3 s, the
    CoM estimate stays within 1 mm of the truth."""
    r = _run(sim, 0.3, gyro_only=True)
    assert np.all(np.sqrt(np.mean(r[:, 0:3] ** 2, axis=0)) < 1e-3)


def test_sway_in_closed_loop_error_is_far_below_the_sway(sim):
    """In-place lateral CoM sway +-3 cm at 0.5 Hz (amplitude ramped in over 0.5 s) with the
    stabiliser fed by this estimator (the standing harness): CoM and DCM errors rms < 0.5 mm and
    1 mm against a true sway of > 10 mm std; the commanded-joint CoM (the old estimator's basis)
    is off by more than the estimate (bench: 1.4 mm against 0.1 mm)."""
    pytest.importorskip("placo")
    from zmpmpc.plants.hrp2.ik import WholeBodyIK
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig
    from zmpmpc.plants.hrp2.standing import StandingSetup, run_standing, sway

    log = run_standing(1.5, StabilizerConfig(zmp_lag=0.037),
                       StandingSetup(reference=lambda c0: sway(c0, 0.03, 0.5, ramp=0.5), warmup=0.1),
                       sim=sim, ik=WholeBodyIK())
    assert not log.fallen
    e = log.estimation_error()
    assert e["sway_std"] > 0.01
    assert e["com"] < 5e-4
    assert e["dcm"] < 1e-3
    assert e["commanded"] > e["com"]


def test_lift_off_keeps_the_stance_anchor(sim):
    """CoM moved onto the left sole (1 s), right sole lifted 3 cm at 1.1 s (stabiliser on): the
    F/T contact becomes 'left', the right foot's anchor is dropped and the base keeps following the
    left one; the CoM error stays < 0.5 mm rms through the lift-off (bench: ~0.1 mm)."""
    pytest.importorskip("placo")
    from zmpmpc.plants.hrp2.ik import WholeBodyIK
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig
    from zmpmpc.plants.hrp2.standing import StandingSetup, lift_right_foot, run_standing, shift_to_left_foot

    log = run_standing(1.8, StabilizerConfig(zmp_lag=0.037),
                       StandingSetup(reference=shift_to_left_foot(1.0), feet=lift_right_foot(1.1), warmup=0.1),
                       sim=sim, ik=WholeBodyIK())
    assert not log.fallen
    assert log.contact[0] == "both" and log.contact[-1] == "left"
    assert log.fz_true[-1, 1] < 1.0  # the right foot is really in the air
    e = log.estimation_error()
    assert e["com"] < 5e-4
    assert e["dcm"] < 1e-3
