"""Fixtures shared by the test modules."""

import numpy as np
import pytest


@pytest.fixture(scope="module")
def half_sitting():
    """The model's half-sitting joint angles q and the world poses of its soles (4x4, flat, from the
    builder's forward kinematics): (q, {"left": T, "right": T})."""
    from zmpmpc.plants.hrp2.model.hrp2_params import default_params, forward_kinematics, half_sitting_q
    from zmpmpc.plants.hrp2.model import LEFT_FOOT, RIGHT_FOOT

    q = half_sitting_q()
    poses = forward_kinematics(q, default_params())
    feet = {}
    for k, name in (("left", LEFT_FOOT), ("right", RIGHT_FOOT)):
        T = np.eye(4)
        T[:3, 3] = poses[name][0]
        feet[k] = T
    return q, feet
