"""Pattern -> PlaCo whole-body IK -> MuJoCo: IK accuracy, offline and online 4-step walks."""

import numpy as np
import pytest

pytest.importorskip("placo")
pytest.importorskip("mujoco")

from zmpmpc.plants.hrp2.ik import WholeBodyIK, foot_transform  # noqa: E402
from zmpmpc.plants.hrp2.adapter import WalkConfig, walk, walk_plan  # noqa: E402


def test_ik_reaches_com_and_feet_targets():
    ik = WholeBodyIK(iterations=5)
    c = np.array([0.03, 0.06, 0.80])
    Tl = foot_transform(np.array([0.15, 0.095, 0.04]), 0.1)
    Tr = foot_transform(np.array([0.0, -0.095, 0.0]))
    q = ik.solve(c, Tl, Tr)
    err = ik.errors(c, Tl, Tr)
    assert q.shape == (30,)
    assert err["com"] < 1e-3 and err["left"] < 1e-3 and err["right"] < 1e-3
    # heading of the left sole reached, trunk upright
    R = ik.T_world_frame("left_foot")[:3, :3]
    assert abs(np.arctan2(R[1, 0], R[0, 0]) - 0.1) < 1e-3
    assert abs(ik.T_world_frame("trunk")[2, 2] - 1.0) < 1e-4
    with pytest.raises(ValueError, match="p_world_com"):
        ik.solve(np.array([np.nan, 0, 0.8]), Tl, Tr)


@pytest.fixture(scope="module")
def offline():
    return walk(walk_plan(n_steps=4, step_length=0.2), config=WalkConfig.of(regenerate=False))


def test_offline_walk_four_steps(offline):
    r = offline
    assert r.status == "ok", r.reason
    # the robot got there: the final soles within 3 cm of the plan's last footsteps
    assert np.max(np.abs(r.signals['feet_actual'][-1, :, :2] - r.signals['feet_target'][-1, :, :2])) < 0.03
    assert r.signals['com_true'][-1, 0] > 0.7
    # measured ZMP inside the contact support polygon by >= 10 mm in >= 95 % of walking samples
    assert r.inside_fraction(0.01) > 0.95
    # measured vs generated ZMP: median < 4 cm, p95 < 10 cm (the sole is 0.2172 x 0.138 m; see
    # docs/wholebody.md: without the ZMP feedback the median is 0.11 m)
    e = r.zmp_error()
    assert e["median"] < 0.04 and e["p95"] < 0.10, e


def test_online_regenerates_every_20ms():
    r = walk(walk_plan(n_steps=4, step_length=0.2), "all")
    assert r.status == "ok", r.reason
    n_expected = int(round((r.plan_initial.t_end + 1.0) / 0.02))
    assert abs(len(r.cycles) - n_expected) <= 1
    assert np.all(np.diff([c.t for c in r.cycles]) > 0.0199)
    e = r.zmp_error()
    assert e["median"] < 0.05 and e["p95"] < 0.12, e


def test_bad_config_is_a_clear_error():
    with pytest.raises(ValueError, match="estimator"):
        WalkConfig(estimator="kalman")
    with pytest.raises(ValueError, match="estimator_gain"):
        WalkConfig(estimator_gain=2.0)
