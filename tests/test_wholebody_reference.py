"""Where the regenerating loop lost to the offline one on the robot (issue 23): every 20 ms the
regenerated pattern starts at the estimate, so the IK's CoM target follows the pushed body and the
position-controlled robot no longer pulls it back; ``WalkConfig.tracking_reference='com'`` (the
default, with a 20 mm ramped deadband) takes the CoM target from the un-reset reference pattern,
which keeps the push's error."""

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("placo")

from zmpmpc.plants.hrp2.adapter import WalkConfig, reference_com_target, walk  # noqa: E402
from zmpmpc.studies.robot_push import robot_push, robot_push_plan  # noqa: E402
from zmpmpc.studies.scenarios import PushSpec  # noqa: E402


def _pushed(tracking):
    plan = robot_push_plan()
    push = robot_push(PushSpec(step=3, phase=0.5, duration_fraction=0.1, fraction_bw=0.4, direction="backward"),
                      plan)
    res = walk(plan, "shift", config=WalkConfig.of(contact_log_every=0, tracking_reference=tracking,
                                                   reference_deadband=0.0), pushes=[push])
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


def _arrays(res):
    out = {"t": res.t, "zmp_measured": res.zmp_measured, "zmp_generated": res.zmp_generated}
    out.update({k: v for k, v in res.signals.items() if isinstance(v, np.ndarray) and v.dtype != object})
    return out


def test_default_is_the_ramped_deadband_on_the_com_reference_with_the_velocity_gate():
    cfg = WalkConfig()
    assert (cfg.tracking_reference, cfg.reference_deadband, cfg.reference_ramp,
            cfg.reference_velocity_gate) == ("com", 0.02, True, 0.08)


def test_the_deadband_leaves_the_unpushed_walk_to_the_regenerated_pattern_bit_for_bit():
    """``reference_deadband`` D: the IK's CoM target takes only the part of c_ref - c_regen beyond D
    (``reference_ramp``: e clip(|e| / D - 1, 0, 1), nothing below D). Unpushed, the un-reset reference
    leads the (servo-lagging) body by at most 12.5 mm along x and 6.1 mm along y on the push table's
    gait (measured, docs/wholebody.md), so with D = 20 mm every logged array of the walk equals the
    former loop's ('pattern') bit for bit in both forms (the ramp with the default velocity gate, which stays
    shut unpushed on this gait: |e_v| < V0 = 0.08 m/s), while without the deadband ('com') the target
    and the walk differ (that lead is what made `all` fall on fig13)."""
    plan = robot_push_plan()
    variants = {"pattern": {"tracking_reference": "pattern"},
                "com": {"tracking_reference": "com", "reference_deadband": 0.0},
                "deadband": {"tracking_reference": "com", "reference_deadband": 0.02, "reference_ramp": False,
                             "reference_velocity_gate": 0.0},
                "ramp": {"tracking_reference": "com", "reference_deadband": 0.02, "reference_ramp": True}}
    runs = {name: walk(plan, "shift", config=WalkConfig.of(contact_log_every=0, **over))
            for name, over in variants.items()}
    a = _arrays(runs["pattern"])
    for name in ("deadband", "ramp"):
        b = _arrays(runs[name])
        assert all(np.array_equal(a[k], b[k], equal_nan=True) for k in a), name
    assert not np.array_equal(a["com_target"], _arrays(runs["com"])["com_target"], equal_nan=True)
    assert all(r.status == "ok" for r in runs.values())


@pytest.mark.parametrize("field,value", [("reference_deadband", -0.01), ("reference_deadband", float("nan"))])
def test_bad_reference_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        WalkConfig.of(**{field: value})


def test_the_reference_com_target_is_continuous_and_takes_the_push_beyond_two_deadbands():
    """reference_com_target: per axis, nothing of e = c_ref - c_gen up to D, all of it from 2 D (ramp), e - D
    beyond D (no ramp); continuous in e (checked on a fine grid: a jump would show as a step larger than the
    grid's slope bound 2 de)."""
    from zmpmpc.plants.hrp2.adapter import reference_com_target

    D, g = 0.02, (0.3, -0.1)
    for e, want_ramp, want_plain in ((0.01, 0.0, 0.0), (-0.02, 0.0, 0.0), (0.03, 0.015, 0.01), (0.05, 0.05, 0.03),
                                     (-0.05, -0.05, -0.03)):
        t = reference_com_target(g, (g[0] + e, g[1] - e), D, True)
        assert t[0] - g[0] == pytest.approx(want_ramp, abs=1e-15)
        assert t[1] - g[1] == pytest.approx(-want_ramp, abs=1e-15)
        t = reference_com_target(g, (g[0] + e, g[1] - e), D, False)
        assert t[0] - g[0] == pytest.approx(want_plain, abs=1e-15)
    es = np.linspace(-0.08, 0.08, 16001)
    for ramp in (True, False):
        out = np.array([reference_com_target((0.0, 0.0), (e, 0.0), D, ramp)[0] for e in es])
        assert np.max(np.abs(np.diff(out))) <= 2.0 * (es[1] - es[0]) * (1.0 + 1e-9) * (3.0 if ramp else 1.0)
    assert reference_com_target(g, (0.5, 0.5), 0.0) == (0.5, 0.5)


def test_the_velocity_gate_takes_a_fast_deviation_whole_and_leaves_a_slow_one_to_the_deadband():
    """reference_com_target with velocity = (v_gen, v_ref, V0): weight max(s(|e|), clip(|e_v|/V0 - 1, 0, 1)).
    A 5 mm deviation (inside D = 20 mm: weight 0 by position) growing at 0.3 m/s (>= 2 V0 = 0.16) is taken
    whole; the same 5 mm at 0.05 m/s (below V0 = 0.08, the unpushed lag's rate) is not; at 0.12 m/s the
    weight is 0.12 / 0.08 - 1 = 0.5; beyond 2 D the position alone takes it whole (the gate never lowers it)."""
    from zmpmpc.plants.hrp2.adapter import reference_com_target

    D, V0, g = 0.02, 0.08, (0.3, -0.1)
    ref = (g[0] + 0.005, g[1] - 0.005)
    fast = reference_com_target(g, ref, D, True, velocity=((0.0, 0.0), (0.3, -0.3), V0))
    assert fast == pytest.approx(ref, abs=1e-15)
    slow = reference_com_target(g, ref, D, True, velocity=((0.0, 0.0), (0.05, -0.05), V0))
    assert slow == pytest.approx(g, abs=1e-15)
    half = reference_com_target(g, ref, D, True, velocity=((0.0, 0.0), (0.12, 0.0), V0))
    assert half[0] - g[0] == pytest.approx(0.0025, abs=1e-12) and half[1] == pytest.approx(g[1], abs=1e-15)
    far = (g[0] + 0.05, g[1])
    assert reference_com_target(g, far, D, True, velocity=((0.0, 0.0), (0.0, 0.0), V0)) == pytest.approx(far)


@pytest.mark.parametrize("over", [{"reference_velocity_gate": -0.1}, {"reference_velocity_gate": float("nan")},
                                  {"reference_velocity_gate": 0.08, "reference_ramp": False}])
def test_bad_velocity_gates_name_the_field(over):
    with pytest.raises(ValueError, match="reference_velocity_gate"):
        WalkConfig.of(**over)


def test_the_gate_has_no_effect_without_a_deadband_and_is_off_for_the_unramped_form():
    """With D = 0 the whole e is taken whatever the gate says (the default gate is kept); the unramped
    deadband needs the gate off, and takes it."""
    assert WalkConfig.of(reference_deadband=0.0).reference_velocity_gate == 0.08
    assert reference_com_target((0.0, 0.0), (0.01, -0.02), 0.0, True,
                                velocity=((0.0, 0.0), (0.0, 0.0), 0.08)) == (0.01, -0.02)
    assert WalkConfig.of(reference_ramp=False, reference_velocity_gate=0.0).reference_velocity_gate == 0.0
