"""The perfect estimate (``WalkConfig(estimator='truth')``): MuJoCo's state handed to the controller
in the controller's frame (the plan's frame anchored at the supporting feet), so that it walks the
push table's gait unpushed (before, it handed MuJoCo's world-frame CoM, or with estimator_gain 0 the
commanded CoM, to a controller working in the plan's frame and fell at 3.1 s)."""

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

from zmpmpc.plants.hrp2.adapter import WalkConfig, walk  # noqa: E402
from zmpmpc.studies.robot_push import robot_push_plan  # noqa: E402


@pytest.mark.parametrize("regenerate, adjuster", [(True, "shift"), (False, "none")], ids=["shift", "offline"])
def test_truth_walks_the_push_table_gait_and_is_mujoco_in_the_controllers_frame(regenerate, adjuster):
    res = walk(robot_push_plan(), adjuster,
               config=WalkConfig.of(contact_log_every=0, estimator="truth", regenerate=regenerate))
    assert res.status == "ok", res.reason
    s = res.signals
    ok = ~np.isnan(s["com_estimated"][:, 0])
    # the estimate (logged in its world frame) is MuJoCo's CoM of the same instant, to the last bit
    # of the copy (both read subtree_com after the same mj_step)
    assert np.array_equal(s["com_estimated"][ok], s["com_true"][ok, :2])
    # the controller's frame: c + delta, with delta the plan's minus MuJoCo's stance sole while one
    # foot carries the robot (the other one lifted > 1 cm: mid single support, one foot in contact)
    ft, fa = s["feet_target"], s["feet_actual"]  # (K, 2, 3): right, left
    lifted = fa[:, :, 2] > 0.01
    single = ok & (lifted.sum(axis=1) == 1)
    single[1:] &= single[:-1]  # delta of tick k uses the plan's sole of tick k - 1 (constant while it stands)
    assert single.sum() > 1500  # 4 swings of 0.7 s, most of each with the swing sole above 1 cm
    stance = np.where(lifted[:, 0], 1, 0)  # index of the sole on the ground
    k = np.nonzero(single)[0]
    expected = ft[k - 1, stance[k], :2] - fa[k, stance[k], :2]
    np.testing.assert_allclose(s["estimate_shift"][k], expected, atol=1e-12)
    # what the controller was given: MuJoCo's CoM relative to the real stance sole, put at the plan's
    c_ctrl = s["com_estimated"][k] + s["estimate_shift"][k]
    rel_true = s["com_true"][k, :2] - fa[k, stance[k], :2]
    rel_ctrl = c_ctrl - ft[k - 1, stance[k], :2]
    np.testing.assert_allclose(rel_ctrl, rel_true, atol=1e-12)
