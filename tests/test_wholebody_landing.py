"""The swing-sole landing correction's error signal (``WalkConfig.swing_feedback_error``): the sole
predicted from the commanded joints of its leg on the measured base
(:meth:`StateEstimator.sole_position_commanded`), and the robot run it was made for (our Fig. 15
course, where the former signal, the measured sole, made `all` fall at 5.6 s)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from zmpmpc.wholebody.estimator import StateEstimator  # noqa: E402

MG = 58.0 * 9.81


@pytest.fixture(scope="module")
def standing():
    from zmpmpc.robot import LEFT_FOOT, RIGHT_FOOT
    from zmpmpc.robot.hrp2_params import default_params, forward_kinematics, half_sitting_q

    q = half_sitting_q()
    poses = forward_kinematics(q, default_params())
    feet = {}
    for k, name in (("left", LEFT_FOOT), ("right", RIGHT_FOOT)):
        T = np.eye(4)
        T[:3, 3] = poses[name][0]
        feet[k] = T
    est = StateEstimator()
    est.reset(q, feet["left"], feet["right"], imu_quat=[1.0, 0.0, 0.0, 0.0])
    f = (np.array([0.0, 0.0, MG / 2]), np.zeros(3))
    est.update(q_meas=q, imu_quat=[1.0, 0.0, 0.0, 0.0], gyro=np.zeros(3), wrench_left=f, wrench_right=f)
    return est, q, feet


def test_commanded_sole_equals_the_anchor_when_command_and_measurement_agree(standing):
    """x_pred = p_W^B + R_W^B p_B^f(q_cmd): with q_cmd = q_meas and both anchors at the feet's own
    kinematics, p_W^B places each sole exactly on its anchor (the URDF and the builder's kinematics
    agree to the MJCF/URDF consistency tests' 1e-6 m)."""
    est, q, feet = standing
    for f in ("left", "right"):
        np.testing.assert_allclose(est.sole_position_commanded(f, q), feet[f][:3, 3], atol=1e-6)


def test_commanded_sole_moves_only_with_its_own_legs_joints(standing):
    """p_B^f depends on the joints of the leg of f only: bending the left knee in q_cmd by 0.1 rad
    moves the predicted left sole by the kinematic difference of the builder's FK (the base fixed,
    identity attitude) and leaves the right one where it was, to round-off."""
    from zmpmpc.robot import JOINT_NAMES, LEFT_FOOT
    from zmpmpc.robot.hrp2_params import default_params, forward_kinematics

    est, q, feet = standing
    q2 = q.copy()
    q2[JOINT_NAMES.index("LLEG_KNEE")] += 0.1
    q2[JOINT_NAMES.index("RARM_ELBOW")] += 0.3  # an arm joint does not move a sole
    fk = forward_kinematics
    d_fk = fk(q2, default_params())[LEFT_FOOT][0] - fk(q, default_params())[LEFT_FOOT][0]
    assert np.linalg.norm(d_fk) > 0.01  # the test would see a missing leg update
    d_est = np.subtract(est.sole_position_commanded("left", q2), est.sole_position_commanded("left", q))
    np.testing.assert_allclose(d_est, d_fk, atol=1e-6)
    np.testing.assert_allclose(est.sole_position_commanded("right", q2), est.sole_position_commanded("right", q),
                               atol=1e-12)


def test_commanded_sole_bad_input_is_a_clear_error(standing):
    est, q, _ = standing
    with pytest.raises(ValueError, match="foot must be"):
        est.sole_position_commanded("middle", q)
    with pytest.raises(ValueError, match="q_cmd must have shape"):
        est.sole_position_commanded("left", q[:6])
    with pytest.raises(ValueError, match="reset"):
        StateEstimator().sole_position_commanded("left", q)


@pytest.mark.parametrize("field, value", [("swing_feedback_error", "truth"), ("swing_feedback_axes", "z")])
def test_bad_landing_correction_settings_name_the_field(field, value):
    from zmpmpc.wholebody.walk import WalkConfig

    with pytest.raises(ValueError, match=f"{field} must be one of .*got '{value}'"):
        WalkConfig.of(**{field: value})


def test_all_walks_the_fig15_course_with_the_lag_free_landing_correction():
    """Our Fig. 15 course (8 forward steps of 0.2 m over three 10 mm tiles), `all`, regeneration
    from the estimated state. With the measured sole as the landing correction's error (the
    default) the forward swing's tracking lag enters the integral on every swing (c reaches the
    2 cm clip) and the robot falls at 5.6 s; with the lag along the motion removed
    (``swing_feedback_error='motion'``, not the default: the demo falls with it, docs/wholebody.md)
    it walks the whole course and the correction stays off the clip (11 mm measured)."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.online.push_table import make_adjuster
    from zmpmpc.sim import preset
    from zmpmpc.wholebody.experiments import forward_plan
    from zmpmpc.wholebody.walk import Hrp2Adapter, WalkConfig, walk

    seen = []
    orig = Hrp2Adapter._swing_feedback

    def record(self, feet, Tl, Tr, step):
        out = orig(self, feet, Tl, Tr, step)
        seen.append(max(abs(self.c_swing["left"][0]), abs(self.c_swing["right"][0])))
        return out

    Hrp2Adapter._swing_feedback = record
    try:
        cfg = WalkConfig.of(contact_log_every=0, swing_feedback_error="motion")
        r = walk(forward_plan(), make_adjuster("all"), config=cfg, terrain=preset("fig15"))
    finally:
        Hrp2Adapter._swing_feedback = orig
    assert r.status == "ok", r.reason
    assert max(seen) < 0.02 - 1e-3, max(seen)  # |c| <= 2 cm: the former signal saturated it
