"""Whole-body IK in PlaCo on the HRP-2-class URDF: the torso shift of Fig. 8 mapped to a CoM shift."""

import numpy as np
import pytest

pytest.importorskip("placo")

from zmpmpc.plants.hrp2.model import JOINT_NAMES  # noqa: E402
from zmpmpc.plants.hrp2.model.hrp2_params import com, forward_kinematics, half_sitting_q  # noqa: E402
from zmpmpc.plants.hrp2.torso_shift import com_shift_for_torso_shift, torso_shift_ik  # noqa: E402


def com_relative_to_left_foot(q):
    _, c = com(q)
    return c - forward_kinematics(q)["left_foot"][0]


def test_torso_shift_moves_the_com_less_than_the_torso():
    res = torso_shift_ik(np.array([0.05, 0.0, 0.0]))
    dx = res.p_world_com_shift[0]
    # with the feet fixed the legs fold: the upper body (~66 % of the mass) moves fully, the legs partly
    assert 0.6 * 0.05 < dx < 0.95 * 0.05
    assert abs(res.p_world_com_shift[1]) < 1e-6
    # an independent kinematics (the numpy FK of the parameter source) agrees on the IK's joint angles
    q1 = np.array([res.joint_angles[n] for n in JOINT_NAMES])
    q0 = half_sitting_q()
    expected = com_relative_to_left_foot(q1) - com_relative_to_left_foot(q0)
    np.testing.assert_allclose(res.p_world_com_shift, expected, atol=1e-6)


def test_lateral_shift_is_symmetric_and_out_of_reach_is_an_error():
    left = com_shift_for_torso_shift(np.array([0.0, 0.03, 0.0]))
    right = com_shift_for_torso_shift(np.array([0.0, -0.03, 0.0]))
    np.testing.assert_allclose(left[1], -right[1], rtol=1e-3)
    with pytest.raises(ValueError, match="out of reach"):
        com_shift_for_torso_shift(np.array([0.5, 0.0, 0.0]))
    with pytest.raises(ValueError, match="delta_xyz must be finite"):
        com_shift_for_torso_shift(np.array([np.nan, 0.0, 0.0]))
