"""Where the regenerating loop lost to the offline one on the robot (issue 23): every 20 ms the
regenerated pattern starts at the estimate, so the IK's CoM target follows the pushed body and the
position-controlled robot no longer pulls it back; ``WalkConfig.tracking_reference='com'`` (the
default) takes the CoM target from the un-reset reference pattern, which keeps the push's error."""

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

from zmpmpc.plants.hrp2.adapter import WalkConfig, walk  # noqa: E402
from zmpmpc.studies.robot_push import robot_push, robot_push_plan  # noqa: E402
from zmpmpc.studies.scenarios import PushSpec  # noqa: E402


def _pushed(tracking):
    plan = robot_push_plan()
    push = robot_push(PushSpec(step=3, phase=0.5, duration_fraction=0.1, fraction_bw=0.4, direction="backward"),
                      plan)
    res = walk(plan, "shift", config=WalkConfig.of(contact_log_every=0, tracking_reference=tracking),
               pushes=[push])
    s = res.signals
    u = np.array(push.direction[:2])
    k = (res.t >= push.start + 0.1) & (res.t <= push.start + 0.3)  # the push over, the step not yet taken
    lead = (s["com_target"][k, :2] - (s["com_estimated"][k] + s["estimate_shift"][k])) @ u
    return res, lead


def test_the_un_reset_com_target_keeps_the_pushs_error_and_the_regenerated_one_drops_it():
    """A 0.4 bw backward push at mid single support. The regenerated pattern's CoM target stays
    within the CoM admittance's few millimetres of the estimate (measured 1-5 mm); the un-reset
    reference's stays where the unpushed walk would be, 16-64 mm ahead of the pushed body (against
    the push: negative along it), which the position servos pull towards; that run keeps walking."""
    res_p, lead_p = _pushed("pattern")
    res_c, lead_c = _pushed("com")
    assert np.max(np.abs(lead_p)) < 0.010
    assert np.min(lead_c) < -0.040 and np.max(lead_c) < 0.0
    assert res_c.status == "ok", res_c.reason
