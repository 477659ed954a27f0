"""Landings on unknown terrain: the sole predicted from the commanded joints of its leg on the
measured base (:meth:`StateEstimator.sole_position_commanded`, the landing correction's
``swing_feedback_error`` options), the swing landing at its lift-off height
(``WalkConfig.swing_landing_height``), and the robot runs it was made for (our Fig. 15 course, the
Fig. 13 platform at the paper's 28 mm)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from zmpmpc.plants.hrp2.estimator import StateEstimator  # noqa: E402

MG = 58.0 * 9.81


@pytest.fixture(scope="module")
def standing(half_sitting):
    q, feet = half_sitting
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
    from zmpmpc.plants.hrp2.model import JOINT_NAMES, LEFT_FOOT
    from zmpmpc.plants.hrp2.model.hrp2_params import default_params, forward_kinematics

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
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    with pytest.raises(ValueError, match=f"{field} must be one of .*got '{value}'"):
        WalkConfig.of(**{field: value})


def test_fig11_at_the_papers_14_mm_all_walks_where_shift_falls():
    """The Fig. 11 plan (3 open/close sideways cycles) over the paper's 14 mm edges (`fig11_14mm`,
    the same layout as `fig11`), the defaults: `all` walks the whole plan and uses strategy (b),
    `shift` (strategy a alone) falls (7.26 s measured), the experiment's claim. Before the
    early-touchdown hold of the sole target (9b65f1a) `all` fell at 3.93 s: the first left sole,
    chattering on the tile's edge, was driven back into the tile at every contact loss. (Our former
    fig15 course at 10 mm, which this test walked before 9b65f1a, has `shift` walking and `all`
    falling on 9b65f1a; the fig15 course is now the 14 mm layout of the next test.)"""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.studies.push_table import make_adjuster
    from zmpmpc.plants.hrp2.sim import preset
    from zmpmpc.studies.experiments import sideways_plan
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk

    cfg = WalkConfig(contact_log_every=0)
    r_all = walk(sideways_plan(), make_adjuster("all"), config=cfg, terrain=preset("fig11_14mm"))
    assert r_all.status == "ok", r_all.reason
    assert any(np.any(np.asarray(c.applied_delta) != 0) for c in r_all.cycles)  # it used strategy (b)
    # the former loop's `shift` (with the default un-reset CoM reference `shift` walks here: docs/wholebody.md)
    former = WalkConfig.of(contact_log_every=0, tracking_reference="pattern")
    r_shift = walk(sideways_plan(), make_adjuster("shift"), config=former, terrain=preset("fig11_14mm"))
    assert r_shift.status == "fallen", r_shift.reason


def test_fig15_course_at_the_papers_14_mm_all_walks_where_shift_falls_off_the_first_tile():
    """The Fig. 15 plan (8 forward steps of 0.2 m) over our `fig15` course (three 14 mm tiles, the
    layout chosen by the search of docs/experiments.md): `shift` (strategy a alone) falls during the
    step after the left sole stood on the first tile's edge (measured 4.57 s), i.e. before the right
    sole reaches the second tile (its planned landing at 5.0 s); `all` walks the whole plan and moves
    footsteps (strategy b). On the 10 mm course of 9b65f1a the reverse held (`shift` walked, `all`
    fell at 6.11 s), so this test fails on that layout."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.studies.push_table import make_adjuster
    from zmpmpc.plants.hrp2.sim import preset
    from zmpmpc.studies.experiments import forward_plan
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk

    cfg = WalkConfig(contact_log_every=0)
    plan = forward_plan()
    # the former loop's `shift` (with the default un-reset CoM reference `shift` walks here: docs/wholebody.md)
    former = WalkConfig.of(contact_log_every=0, tracking_reference="pattern")
    r_shift = walk(plan, make_adjuster("shift"), config=former, terrain=preset("fig15"))
    assert r_shift.status == "fallen", r_shift.reason
    assert r_shift.t_end < plan.step_start_times()[6]  # before the right landing on the second tile
    r_all = walk(plan, make_adjuster("all"), config=cfg, terrain=preset("fig15"))
    assert r_all.status == "ok", r_all.reason
    assert any(np.any(np.asarray(c.applied_delta) != 0) for c in r_all.cycles)  # it used strategy (b)


def test_all_walks_fig13_at_the_papers_28_mm_landing_at_the_liftoff_height():
    """The Fig. 13 plan (2 forward steps, 4 in place) from a 28 mm platform whose edge runs under the
    steps in place (`fig13_28mm`, the paper's height), `all`. With the swings aimed at the plan's
    ground (z = 0, 28 mm below the platform's top) every swing on the platform touched down early,
    the stance sole rolled onto its heel edge and `all` fell at 3.9 s; landing at the lift-off height
    (the default) it walks the whole plan, and the swing targets end at the platform's height."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.studies.push_table import make_adjuster
    from zmpmpc.plants.hrp2.sim import preset
    from zmpmpc.studies.experiments import forward_then_in_place_plan
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk

    assert WalkConfig().swing_landing_height == "liftoff"
    r = walk(forward_then_in_place_plan(), make_adjuster("all"), config=WalkConfig(contact_log_every=0),
             terrain=preset("fig13_28mm"))
    assert r.status == "ok", r.reason
    # the first right swing (onto x = 0.2 m, wholly on the platform) at s = 0.8 of its single support:
    # z = z_bump(s) + z_liftoff with z_bump = 0.04 (1 - cos 2 pi s) / 2 = 13.8 mm and z_liftoff the
    # platform's 28 mm (+- 2 mm of measured settling); aimed at z = 0 it would be 13.8 + 0.2 x 28 = 19.4 mm
    a, b = r.plan_final.single_support_interval(1)
    s = 0.8
    k = int(np.searchsorted(r.t, a + s * (b - a)))
    bump = 0.04 * 0.5 * (1.0 - np.cos(2.0 * np.pi * s))
    assert r.signals["feet_target"][k, 0, 2] == pytest.approx(bump + 0.028, abs=0.002)


def test_diagnose_logs_agree_with_the_physics_of_a_short_run():
    """`diagnose` (the logs of docs/experiments.md's diagnosis) on the short sideways plan over flat
    ground, `offline`: every 10 ms a record; standing at the start both soles are flat on the floor,
    so the real contact polygon is the two soles' hull (0.2172 m long, 0.19 + 0.138 m wide, to the
    1 mm of MuJoCo's contact points) and the measured ZMP lies inside it; the capture point is
    c + c'/omega of the same truth; the estimate is within 5 mm of the truth (the estimator's
    0.6 mm rms while walking, docs/wholebody.md)."""
    pytest.importorskip("placo")
    pytest.importorskip("mujoco")
    from zmpmpc.studies.diagnose import diagnose
    from zmpmpc.plants.hrp2.adapter import MODEL_COM_HEIGHT

    res, rows = diagnose("fig11", "offline", terrain="flat", short=True)
    assert res.status == "ok", res.reason
    t = np.array([r["t"] for r in rows])
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-9)
    r0 = rows[5]  # t = 0.05 s, standing on both feet
    h = r0["hull"]
    assert np.ptp(h[:, 0]) == pytest.approx(0.2172, abs=0.002)
    assert np.ptp(h[:, 1]) == pytest.approx(0.19 + 0.138, abs=0.002)
    assert r0["margin_measured"] > 0.05
    omega = np.sqrt(9.81 / MODEL_COM_HEIGHT)
    for r in rows[::50]:
        np.testing.assert_allclose(r["xi_true"], r["c_true"] + r["v_true"] / omega, atol=1e-12)
    # a record every 10 ticks holds that tick's logged demanded ZMP and CoM target, exactly
    for i in (0, 5, len(rows) // 2, len(rows) - 1):
        np.testing.assert_array_equal(rows[i]["p_demanded"], res.zmp_demanded[10 * i])
        np.testing.assert_array_equal(rows[i]["com_target"], res.signals["com_target"][10 * i])
    err = max(float(np.max(np.abs(r["c_est"] - r["c_true"]))) for r in rows)
    assert err < 0.005, err


def test_diagnose_bad_input_is_a_clear_error():
    from zmpmpc.studies.diagnose import diagnose

    with pytest.raises(ValueError, match="configuration must be one of"):
        diagnose("fig11", "none")
    with pytest.raises(ValueError, match="every"):
        diagnose("fig11", "all", every=0)
    with pytest.raises(ValueError, match="walk_config must not set 'regenerate'"):
        diagnose("fig11", "all", walk_config={"regenerate": False})
    with pytest.raises(ValueError, match="estimator='measured'"):
        diagnose("fig11", "all", walk_config={"estimator": "truth"})
