"""The robot soak (issue 23, sec. 3): the estimator's sanitising of sensor faults, one short rollout per
injected fault kind (no crash, no NaN, the fault caught or ridden out, the truth agreeing), and the resume."""

import dataclasses
import json
import math

import numpy as np
import pytest

from zmpmpc.plants.hrp2.estimator import EstimatorConfig, StateEstimator
from zmpmpc.studies.robot_soak import FAULTS, FIELDS, draw_robot_case, run_robot_case, soak_robot, summarize_robot

MG = 58.0 * 9.81


def _wrench(fz: float, tx: float = 0.0, ty: float = 0.0):
    return (0.0, 0.0, fz), (tx, ty, 0.0)


def _pair(half_sitting, **cfg):
    """Two estimators reset alike: one gets the faulty samples, the twin the last good values instead."""
    q, feet = half_sitting
    out = []
    for _ in range(2):
        e = StateEstimator(EstimatorConfig(**cfg))
        e.reset(q, feet["left"], feet["right"], imu_quat=[1.0, 0.0, 0.0, 0.0])
        out.append(e)
    return out


def _same(a, b):
    assert a._floats == b._floats and a.contact == b.contact and a.com_kinematic == b.com_kinematic


def test_a_nan_wrench_is_replaced_by_the_feet_last_good_one_and_counted(half_sitting):
    """A NaN F/T sample gives exactly the estimate of the last good wrench of that foot (the twin fed it),
    is counted per foot and returned as the wrench to use; the next good sample is taken as it is."""
    q, _ = half_sitting
    est, twin = _pair(half_sitting)
    good_l, good_r = _wrench(0.45 * MG, ty=-2.0), _wrench(0.55 * MG, tx=1.0)
    kw = dict(q_meas=q, imu_quat=[1.0, 0.0, 0.0, 0.0], gyro=np.zeros(3))
    _same(est.update(**kw, wrench_left=good_l, wrench_right=good_r),
          twin.update(**kw, wrench_left=good_l, wrench_right=good_r))
    nan = ((math.nan,) * 3, (math.nan,) * 3)
    new_r = _wrench(0.5 * MG)
    e = est.update(**kw, wrench_left=nan, wrench_right=new_r)
    _same(e, twin.update(**kw, wrench_left=good_l, wrench_right=new_r))
    assert e.sanitized == ("ft_left",) and est.sanitized == {"q": 0, "imu": 0, "ft_left": 1, "ft_right": 0}
    assert e.wrenches == (good_l, new_r)
    assert all(math.isfinite(v) for v in e._floats)
    e = est.update(**kw, wrench_left=good_l, wrench_right=good_r)
    assert e.sanitized == () and e.wrenches is None


def test_a_zero_wrench_is_a_dropout_only_when_configured(half_sitting):
    """All six axes exactly zero: an unloaded foot by default (contact lost), a held dropout with
    ft_zero_is_dropout (the robot's setting: its sensors always carry the sole plate)."""
    q, _ = half_sitting
    kw = dict(q_meas=q, imu_quat=[1.0, 0.0, 0.0, 0.0], gyro=np.zeros(3))
    zero = ((0.0,) * 3, (0.0,) * 3)
    for drop in (False, True):
        est, _ = _pair(half_sitting, ft_zero_is_dropout=drop)
        est.update(**kw, wrench_left=_wrench(MG / 2), wrench_right=_wrench(MG / 2))
        e = est.update(**kw, wrench_left=zero, wrench_right=zero)
        assert e.contact == ("both" if drop else "none")
        assert est.sanitized["ft_left"] == est.sanitized["ft_right"] == (1 if drop else 0)


def test_nan_encoders_and_imu_hold_the_last_good_kinematics_and_attitude(half_sitting):
    """A NaN joint angle: the estimate of the last good joint angles (the twin fed them); a NaN quaternion:
    the gyro propagation (zero gyro: the last attitude), the same estimate as the last good quaternion."""
    q, _ = half_sitting
    est, twin = _pair(half_sitting)
    w = dict(wrench_left=_wrench(MG / 2), wrench_right=_wrench(MG / 2), gyro=np.zeros(3))
    q1 = q.copy()
    q1[3] += 0.01
    _same(est.update(q_meas=q1, imu_quat=[1.0, 0.0, 0.0, 0.0], **w),
          twin.update(q_meas=q1, imu_quat=[1.0, 0.0, 0.0, 0.0], **w))
    qn = q1.copy()
    qn[5] = math.nan
    e = est.update(q_meas=qn, imu_quat=[math.nan, 0.0, 0.0, 0.0], **w)
    _same(e, twin.update(q_meas=q1, imu_quat=[1.0, 0.0, 0.0, 0.0], **w))
    assert set(e.sanitized) == {"q", "imu"} and est.sanitized["q"] == est.sanitized["imu"] == 1


def test_cases_are_reproducible_and_cover_every_fault():
    assert draw_robot_case(5, seed=2) == draw_robot_case(5, seed=2) != draw_robot_case(6, seed=2)
    cases = [draw_robot_case(i) for i in range(120)]
    assert {c.fault for c in cases} == set(FAULTS)
    assert all(c.adjuster == "qp" for c in cases if c.fault == "qp_fail")
    assert all(c.adjuster != "offline" for c in cases if c.fault == "adjuster_raise")
    assert {c.terrain for c in cases} >= {"flat", "edge", "edge14", "edge28", "complex"}


#: (fault, its length, its size): each short enough to be ridden out on flat ground
SHORT = {"ft_nan": (0.03, 0.0), "ft_zero": (0.03, 0.0), "imu_bias": (0.0, 1.0), "encoder_noise": (0.1, 1e-3),
         "ik_raise": (10.0, 0.0), "adjuster_raise": (0.0, 0.5), "qp_fail": (0.0, 0.5)}


@pytest.mark.parametrize("fault", sorted(SHORT))
def test_one_short_rollout_per_fault_kind(fault):
    """Two steps in place on flat ground (a 0.3 bw forward push early in the single support for the QP fault, so that
    the QP is posed): the loop rides the fault out, walks (status ok, truth standing), no NaN in its logs,
    and every injected sample / call that it could see was caught: F/T and IK one for one, adjuster and
    QP raises each a controller fault."""
    n, size = SHORT[fault]
    c = dataclasses.replace(draw_robot_case(0), gait="in_place", n_steps=2, terrain="flat", edge=(),
                            push_bw=0.3 if fault == "qp_fail" else 0.0, push_deg=0.0, push_step=1,
                            push_phase=0.3, push_s=0.1, fault=fault, fault_t=0.3, fault_len=n, fault_size=size,
                            fault_side="both", adjuster="qp" if fault == "qp_fail" else "all")
    r = run_robot_case(c)
    assert r["crash"] == "", r["reason"]
    assert (r["status"], r["truth"], r["nan"]) == ("ok", "standing", False), r
    assert r["injected"] > 0
    if fault in ("ft_nan", "ft_zero"):
        assert r["sanitized"] == 2 * r["injected"] and abs(r["injected"] - n * 1000) <= 1  # both feet, every ms
    elif fault == "ik_raise":
        assert r["ik_failed"] == r["injected"] == n
    elif fault in ("adjuster_raise", "qp_fail"):
        assert r["faults"] == r["injected"]
    else:  # bias and noise are finite: ridden out, nothing to replace
        assert r["sanitized"] == 0 and r["faults"] == 0


def test_soak_resumes_and_counts(tmp_path):
    """--n 1 then --n 2: the second call runs only rollout 1; soak.json has the LIPM soak's keys."""
    s1 = soak_robot(tmp_path, n=1, workers=1)
    s2 = soak_robot(tmp_path, n=2, workers=1)
    assert (s1["runs"], s2["runs"], s2["resumed"]) == (1, 2, 1)
    lines = (tmp_path / "soak.csv").read_text().splitlines()
    assert lines[0].split(",") == list(FIELDS) and len(lines) == 3
    s = json.loads((tmp_path / "soak.json").read_text())
    for k in ("runs", "crashes", "nans", "undetected_falls", "false_falls", "faults_caught"):
        assert k in s
    assert s["crashes"] == 0, s["crash_examples"]


def test_summary_counts_disagreements_and_errors():
    base = dict(crash="", nan="False", faults="1", ik_failed="0", sanitized="0", injected="1", fault="ft_nan",
                wall_s="1.0", reason="")
    rows = [dict(base, status="ok", truth="fallen"), dict(base, status="fallen", truth="standing"),
            dict(base, status="error", truth="fallen", reason="t = 1 s: the plant failed"),
            dict(base, crash="ValueError: x", status="", truth="")]
    s = summarize_robot(rows)
    assert (s["undetected_falls"], s["false_falls"], s["errors"], s["crashes"], s["runs"]) == (1, 1, 1, 1, 4)
    assert s["faults_caught"] == 3 and s["by_fault"]["ft_nan"]["runs"] == 3


def test_attribution_reruns_only_the_fallen_faulty_rollouts(tmp_path):
    """Of three rows (a fallen one with a fault, a fallen one without, a standing one with a fault) only the
    first is run again, without its fault; its fall is either the fault's or happens without it too."""
    from zmpmpc.studies.robot_soak import attribute_falls

    rows = [dict(run="2", truth="fallen", fault="ft_zero", crash=""),
            dict(run="5", truth="fallen", fault="none", crash=""),
            dict(run="7", truth="standing", fault="ik_raise", crash="")]
    with (tmp_path / "soak.csv").open("w") as fh:
        fh.write("run,truth,fault,crash\n" + "".join(f"{r['run']},{r['truth']},{r['fault']},\n" for r in rows))
    a = attribute_falls(tmp_path, workers=1)
    assert a["rollouts_rerun"] == 1 and list(a["by_fault"]) == ["ft_zero"]
    d = a["by_fault"]["ft_zero"]
    assert d["falls"] == 1 and d["crashed"] == 0 and d["also_without_fault"] + len(d["caused_by_fault"]) == 1
    assert json.loads((tmp_path / "attribution.json").read_text()) == a
