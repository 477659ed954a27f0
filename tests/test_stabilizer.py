"""Tests of zmpmpc.plants.hrp2.stabilizer: configuration errors, the pole placement in DCM form, the
distribution and the update rules (unit), and the sign conventions and the sway damping against
the physics of the MuJoCo HRP-2-class model (zmpmpc.plants.hrp2.standing harness)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from zmpmpc.plants.hrp2.stabilizer import Stabilizer, StabilizerConfig, StabilizerInput

OMEGA = math.sqrt(9.81 / 0.81)
M = 58.0
MG = M * 9.81


def _foot(x: float, y: float, yaw: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    c, s = math.cos(yaw), math.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = (x, y)
    return T


TL, TR = _foot(0.0, 0.095), _foot(0.0, -0.095)
W_HALF = (np.array([0.0, 0.0, MG / 2]), np.zeros(3))


def _update(st: Stabilizer, **kw):
    args = dict(c_ref=np.zeros(2), v_ref=np.zeros(2), p_ref=np.zeros(2), c=np.zeros(3), v=np.zeros(3), p_meas=None,
                support="both", T_world_left=TL, T_world_right=TR, wrench_left=W_HALF, wrench_right=W_HALF)
    args.update(kw)
    return st.update(StabilizerInput(**args))


# --------------------------------------------------------------------------------------- config
@pytest.mark.parametrize("field, value", [
    ("zmp_lag", 0.0), ("zmp_lag", 0.6), ("poles", (-13.0, -4.0)), ("poles", (-13.0, 4.0, None)),
    ("gains", (1.0, 2.0)), ("ankle_damping", (0.0, 100.0)), ("ankle_damping", (100.0,)),
    ("ankle_time_constant", 0.0), ("ankle_limit", 1.0), ("force_difference_damping", 1.0),
    ("force_difference_time_constant", -1.0), ("force_difference_limit", 0.2), ("contact_threshold", -1.0),
    ("zmp_margin", 0.08), ("sole_length", 0.0), ("enable_ankle_damping", 1),
])
def test_bad_config_is_a_clear_error_naming_the_field(field, value):
    kw = {"zmp_lag": 0.04, field: value}
    with pytest.raises(ValueError, match=field):
        StabilizerConfig(**kw)


@pytest.mark.parametrize("arg, value", [("omega", -1.0), ("mass", 0.0), ("dt", 0.5)])
def test_bad_constructor_argument_names_it(arg, value):
    kw = {"omega": OMEGA, "mass": M, "dt": 0.001, arg: value}
    with pytest.raises(ValueError, match=arg):
        Stabilizer(StabilizerConfig(zmp_lag=0.04), **kw)


def test_bad_support_names_it():
    st = Stabilizer(StabilizerConfig(zmp_lag=0.04), OMEGA, M)
    with pytest.raises(ValueError, match="support"):
        _update(st, support="none")


# --------------------------------------------------------------------------------------- gains
def test_kajita_poles_reproduce_the_published_hrp2_gains():
    """hrpsys-base's eefm_k1..3 = (-1.41429, -0.404082, -0.18) are the placement of (-13, -4, -omega)
    for h = 0.8 m, g = 9.8, T_p = 0.04 s; the published numbers have 6 significant digits."""
    w = math.sqrt(9.8 / 0.8)
    st = Stabilizer(StabilizerConfig(zmp_lag=0.04), w, M)
    np.testing.assert_allclose(st.gains, (-1.41429, -0.404082, -0.18), rtol=5e-6, atol=5e-7)


@pytest.mark.parametrize("lag", [0.01, 0.037, 0.04, 0.1])
def test_gains_are_in_dcm_form_with_K_above_one(lag):
    """A pole at -omega leaves the convergent LIPM mode alone, so the feedback acts on the DCM only:
    k1 = omega k2 (exactly), k1, k2 < 0; the settled ZMP's DCM gain -k1 / (1 + k3) is
    1 + a0 / (omega^2 a2) > 1 for any lag; -k1 itself exceeds 1 above T_p = 0.028 s (this model's
    0.037 s, Kajita's 0.04 s); and the closed loop has the asked poles."""
    st = Stabilizer(StabilizerConfig(zmp_lag=lag), OMEGA, M)
    k1, k2, k3 = st.gains
    assert k1 < 0 and k2 < 0
    assert k1 == pytest.approx(OMEGA * k2, rel=1e-12)
    a2, a0 = 13 + 4 + OMEGA, 13 * 4 * OMEGA
    assert st.effective_dcm_gain == pytest.approx(1 + a0 / (OMEGA**2 * a2), rel=1e-12)
    assert st.effective_dcm_gain > 1.0
    assert (st.dcm_gain > 1.0) == (lag > 0.028)
    w2, tau = OMEGA**2, lag
    a = (1 + k3) / tau
    poly = [1.0, a, -w2 * (k2 / tau + 1), -w2 * (a + k1 / tau)]
    np.testing.assert_allclose(np.sort(np.roots(poly).real), np.sort([-13.0, -4.0, -OMEGA]), rtol=1e-9)


def test_demanded_zmp_goes_beyond_the_dcm_error_towards_the_fall():
    """CoM 1 cm ahead of the reference at rest (falling forward): p_d = p_ref + K e with K > 1, so
    the demanded ZMP is *ahead of the CoM* (this is what pushes it back); moving forward at
    5 cm/s adds K / omega * 0.05."""
    st = Stabilizer(StabilizerConfig(zmp_lag=0.037, zmp_margin=0.0), OMEGA, M)
    out = _update(st, c=np.array([0.01, 0.0, 0.81]), p_meas=np.zeros(2))
    assert out.p_demanded[0] == pytest.approx(st.dcm_gain * 0.01, rel=1e-12)
    assert out.p_demanded[0] > 0.01
    out = _update(st, c=np.array([0.01, 0.0]), v=np.array([0.05, 0.0]), p_meas=np.zeros(2))
    assert out.p_demanded[0] == pytest.approx(st.dcm_gain * (0.01 + 0.05 / OMEGA), rel=1e-12)
    out = _update(st, c=np.array([0.0, -0.01]), p_meas=np.zeros(2))  # falling right
    assert out.p_demanded[1] == pytest.approx(-st.dcm_gain * 0.01, rel=1e-12)


def test_disabled_zmp_feedback_demands_the_reference():
    st = Stabilizer(StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False), OMEGA, M)
    out = _update(st, c=np.array([0.02, 0.01]), p_ref=np.array([0.01, 0.0]))
    np.testing.assert_allclose(out.p_demanded, [0.01, 0.0])


def test_demanded_zmp_is_clipped_to_the_support_polygon():
    cfg = StabilizerConfig(zmp_lag=0.04, zmp_margin=0.005)
    st = Stabilizer(cfg, OMEGA, M)
    out = _update(st, p_ref=np.array([0.5, 0.0]), c=np.zeros(2))
    assert out.p_demanded[0] == pytest.approx(cfg.sole_length / 2 - 0.005, abs=1e-12)
    out = _update(st, p_ref=np.array([0.0, 0.5]), support="right")  # right sole only
    assert out.p_demanded[1] == pytest.approx(-0.095 + cfg.sole_width / 2 - 0.005, abs=1e-12)
    tri = np.array([[-0.01, -0.01], [0.01, -0.01], [0.0, 0.01]])
    out = _update(st, p_ref=np.array([0.0, -0.05]), support_polygon=tri)
    assert out.p_demanded[1] == pytest.approx(-0.01, abs=1e-12)


# --------------------------------------------------------------------------------------- distribution
def test_distribution_on_the_foot_line_splits_forces_by_distance_and_needs_no_torque():
    st = Stabilizer(StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False), OMEGA, M)
    y = -0.095 + 0.3 * 0.19  # 30 % of the way from the right sole to the left one
    out = _update(st, p_ref=np.array([0.0, y]))
    assert out.alpha == pytest.approx(0.3, abs=1e-12)
    assert out.f_desired_left == pytest.approx(0.3 * MG)
    assert out.f_desired_right == pytest.approx(0.7 * MG)
    np.testing.assert_allclose(out.tau_desired_left, 0.0, atol=1e-9)
    np.testing.assert_allclose(out.tau_desired_right, 0.0, atol=1e-9)


def test_distribution_off_the_foot_line_puts_each_cop_at_the_same_offset():
    """p_d 2 cm in front of the feet's midpoint: each foot's CoP -tau_y / f_z is 2 cm forward;
    with the feet yawed by 90 deg the same world torque appears about the sole x axis (roll)."""
    st = Stabilizer(StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False), OMEGA, M)
    out = _update(st, p_ref=np.array([0.02, 0.0]))
    assert out.alpha == pytest.approx(0.5)
    for tau, f in ((out.tau_desired_left, out.f_desired_left), (out.tau_desired_right, out.f_desired_right)):
        assert -tau[1] / f == pytest.approx(0.02, rel=1e-12)
        assert tau[0] == pytest.approx(0.0, abs=1e-9)
    yawed = {k: _foot(T[0, 3], T[1, 3], math.pi / 2) for k, T in (("l", TL), ("r", TR))}
    out = _update(st, p_ref=np.array([0.02, 0.0]), T_world_left=yawed["l"], T_world_right=yawed["r"])
    # sole x = world y, sole y = -world x: a CoP 2 cm along world x is at sole y = -0.02, tau_x = p_y f
    assert out.tau_desired_left[0] / out.f_desired_left == pytest.approx(-0.02, rel=1e-12)


def test_single_support_gives_the_stance_foot_all_the_weight():
    st = Stabilizer(StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False, zmp_margin=0.0), OMEGA, M)
    out = _update(st, p_ref=np.array([0.01, 0.095 + 0.02]), support="left")
    assert out.alpha == 1.0 and out.f_desired_right == 0.0
    assert out.tau_desired_left[0] == pytest.approx(0.02 * MG)
    assert out.tau_desired_left[1] == pytest.approx(-0.01 * MG)
    assert out.controlled_left and not out.controlled_right


# --------------------------------------------------------------------------------------- update rules
def test_ankle_damping_integrates_the_torque_error_leaks_and_saturates():
    cfg = StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False, ankle_damping=(80.0, 120.0),
                           ankle_time_constant=0.5, ankle_limit=0.01, enable_force_difference=False)
    st = Stabilizer(cfg, OMEGA, M, dt=0.001)
    # measured torques (2, -3) N m on each foot, desired 0: d' = (0 - tau) / D
    w = (np.array([0.0, 0.0, MG / 2]), np.array([2.0, -3.0, 0.0]))
    out = _update(st, wrench_left=w, wrench_right=w)
    assert out.rotation_left == pytest.approx((-0.001 * 2.0 / 80.0, 0.001 * 3.0 / 120.0), rel=1e-12)
    d1 = out.rotation_left[1]
    for _ in range(99):  # zero error: d <- d (1 - dt / T)
        out = _update(st)
    assert out.rotation_left[1] == pytest.approx(d1 * (1 - 0.001 / 0.5) ** 99, rel=1e-9)
    big = (np.array([0.0, 0.0, MG / 2]), np.array([0.0, -1e4, 0.0]))
    for _ in range(50):
        out = _update(st, wrench_left=big, wrench_right=big)
    assert out.rotation_left[1] == pytest.approx(0.01)  # the limit


def test_unloaded_or_non_support_foot_only_relaxes():
    cfg = StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False, contact_threshold=25.0)
    st = Stabilizer(cfg, OMEGA, M)
    w = (np.array([0.0, 0.0, MG / 2]), np.array([0.0, 5.0, 0.0]))
    _update(st, wrench_left=w, wrench_right=w)
    d_before = st._d["right"][1]
    air = (np.array([0.0, 0.0, 10.0]), np.array([0.0, 5.0, 0.0]))  # below the threshold
    out = _update(st, wrench_left=w, wrench_right=air)
    assert not out.controlled_right
    assert out.rotation_right[1] == pytest.approx(d_before * (1 - 0.001 / cfg.ankle_time_constant), rel=1e-12)
    out = _update(st, wrench_left=w, wrench_right=w, support="left")
    assert not out.controlled_right


def test_rotation_offset_tilts_the_target_as_documented():
    """d_pitch > 0 -> the target is rotated by -d_pitch about the sole y axis: toes up (the sole x
    axis points upwards); d_roll > 0 -> rotation by -d_roll about x: the left edge goes down."""
    cfg = StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False, enable_force_difference=False)
    st = Stabilizer(cfg, OMEGA, M)
    st._d["left"] = [0.0, 0.05]
    st._d["right"] = [0.05, 0.0]
    zero = (np.array([0.0, 0.0, MG / 2]), np.zeros(3))
    out = _update(st, wrench_left=zero, wrench_right=zero)
    assert out.T_world_left[2, 0] > 0.0  # sole x axis up: toes up
    assert out.T_world_right[2, 1] < 0.0  # sole y axis down: left edge down
    np.testing.assert_allclose(out.T_world_left[:3, 3], TL[:3, 3])  # about the sole centre
    R = out.T_world_left[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)


def test_force_difference_lowers_the_foot_that_should_push_harder():
    cfg = StabilizerConfig(zmp_lag=0.04, enable_zmp_feedback=False, force_difference_damping=1000.0,
                           force_difference_time_constant=1.0)
    st = Stabilizer(cfg, OMEGA, M)
    # p_d at the left sole: f_L,d - f_R,d = m g, measured difference 0
    out = _update(st, p_ref=np.array([0.0, 0.095]))
    dz = 0.001 * MG / 1000.0
    assert out.z_offset_left == pytest.approx(-dz / 2, rel=1e-12)
    assert out.z_offset_right == pytest.approx(dz / 2, rel=1e-12)
    assert out.T_world_left[2, 3] == pytest.approx(-dz / 2, rel=1e-12)
    out = _update(st, p_ref=np.array([0.0, 0.095]), support="left")  # single support: relaxes
    assert out.z_offset_left == pytest.approx(-dz / 2 * (1 - 0.001), rel=1e-12)


# --------------------------------------------------------------------------------------- MuJoCo physics
@pytest.fixture(scope="module")
def rig():
    pytest.importorskip("mujoco")
    pytest.importorskip("placo")
    from zmpmpc.plants.hrp2.sim import Hrp2Sim
    from zmpmpc.plants.hrp2.ik import WholeBodyIK

    return Hrp2Sim(), WholeBodyIK()


@pytest.mark.parametrize("step", [0.02, -0.02])
def test_pitch_sign_moves_the_measured_zmp_towards_the_demand_in_mujoco(rig, step):
    """A demanded-ZMP step forward (gains 0, ankle damping only): d_pitch < 0 (toes down) on both
    feet and the F/T ZMP moves forward; backward the opposite. The measured lag is ~0.04 s (a first
    order lag reaches 78 % at 60 ms); we ask for half of the step at 70 ms after it."""
    from zmpmpc.plants.hrp2.standing import StandingSetup, run_standing, zmp_step

    sim, ik = rig
    cfg = StabilizerConfig(zmp_lag=0.04, gains=(0.0, 0.0, 0.0), enable_force_difference=False)
    log = run_standing(0.12, cfg, StandingSetup(reference=zmp_step(0, step, 0.05), warmup=0.2), sim=sim, ik=ik)
    before = log.t < 0.05
    moved = log.zmp_true[-1, 0] - log.zmp_true[before, 0].mean()
    assert moved / step > 0.5
    assert np.sign(log.rotation_left[-1, 1]) == -np.sign(step)
    assert np.sign(log.rotation_right[-1, 1]) == -np.sign(step)


@pytest.mark.parametrize("step", [0.01, -0.01])
def test_roll_sign_moves_the_foot_cop_towards_the_demand_in_mujoco(rig, step):
    """Left foot alone controlled (support='left'), p_ref at its centre then 1 cm to the side:
    the demanded torque is m g * 1 cm on a foot carrying m g / 2, i.e. 2 cm of its CoP; d_roll
    takes the sign of the step and the left foot's own F/T CoP moves that way by > 1 cm."""
    from zmpmpc.plants.hrp2.standing import StandingSetup, run_standing, sole_pose

    sim, ik = rig
    sim.reset()
    pl = sole_pose(sim, "left")[:2, 3]

    def factory(c0):
        def ref(t):
            p = pl.copy()
            if t >= 0.05:
                p[1] += step
            return c0, np.zeros(2), p
        return ref

    cfg = StabilizerConfig(zmp_lag=0.04, gains=(0.0, 0.0, 0.0), enable_force_difference=False)
    log = run_standing(0.12, cfg, StandingSetup(reference=factory, warmup=0.3, support="left"), sim=sim, ik=ik)
    before = log.t < 0.05
    y = log.zmp_feet_true[:, 0, 1]
    assert (y[-1] - y[before].mean()) / step > 1.0
    assert np.sign(log.rotation_left[-1, 0] - log.rotation_left[0, 0]) == np.sign(step)


def test_force_difference_sign_loads_the_lowered_foot_in_mujoco(rig):
    """Ankle damping off, a demanded-ZMP step of 2 cm to the left: dz > 0 (left target lowered),
    the left foot's force grows and the F/T ZMP moves left by more than half the step."""
    from zmpmpc.plants.hrp2.standing import StandingSetup, run_standing, zmp_step

    sim, ik = rig
    cfg = StabilizerConfig(zmp_lag=0.04, gains=(0.0, 0.0, 0.0), enable_ankle_damping=False)
    log = run_standing(0.12, cfg, StandingSetup(reference=zmp_step(1, 0.02, 0.05), warmup=0.2), sim=sim, ik=ik)
    before = log.t < 0.05
    assert log.dz[-1] > 0.0  # right - left offset: left lowered
    df = log.fz_true[:, 0] - log.fz_true[:, 1]
    assert df[-1] - df[before].mean() > 0.25 * MG * (0.02 / 0.095)  # half of the asked f_L - f_R change
    assert (log.zmp_true[-1, 1] - log.zmp_true[before, 1].mean()) / 0.02 > 0.5


def test_stabiliser_damps_the_sway_after_a_push(rig):
    """5 N s forward on the chest (50 N x 0.1 s). Off: the lightly damped ~1.85 Hz sway
    (the issue's probe: zeta 0.14); on (measured T_p, Kajita poles, estimator feedback): the
    dominant mode's damping ratio >= 0.3 and larger than off by > 0.2 (Prony on the true CoM)."""
    from zmpmpc.plants.hrp2.sim import Push
    from zmpmpc.plants.hrp2.standing import StandingSetup, damping_ratio, run_standing

    sim, ik = rig
    push = (Push(50.0, 0.0, 0.1, 0.1),)
    z = {}
    for name, cfg in (("off", None), ("on", StabilizerConfig(zmp_lag=0.037))):
        log = run_standing(1.5, cfg, StandingSetup(pushes=push, warmup=0.1), sim=sim, ik=ik)
        assert not log.fallen
        m = log.t >= 0.2
        z[name] = damping_ratio(log.com_true[m, 0], 0.001)
    assert 1.5 < z["off"]["frequency"] < 2.2
    assert 0.05 < z["off"]["zeta"] < 0.25
    assert z["on"]["zeta"] >= 0.3
    assert z["on"]["zeta_least"] >= 0.3
    assert z["on"]["zeta"] > z["off"]["zeta"] + 0.2


def test_keyword_update_is_deprecated_and_equal_to_the_input_object():
    """The 0.2 keyword form builds the same StabilizerInput: the same output bits, with a warning."""
    kw = dict(c_ref=np.zeros(2), v_ref=np.zeros(2), p_ref=np.array([0.01, 0.02]), c=np.array([0.005, -0.003]),
              v=np.array([0.02, 0.01]), p_meas=np.array([0.002, 0.001]), support="both", T_world_left=TL,
              T_world_right=TR, wrench_left=W_HALF, wrench_right=(np.array([1.0, 0.0, MG / 3]), np.zeros(3)))
    a, b = Stabilizer(StabilizerConfig(zmp_lag=0.037), OMEGA, M), Stabilizer(StabilizerConfig(zmp_lag=0.037), OMEGA, M)
    with pytest.warns(DeprecationWarning, match="StabilizerInput"):
        old = a.update(**kw)
    new = b.update(StabilizerInput(**kw))
    assert np.array_equal(old.p_demanded, new.p_demanded)
    assert np.array_equal(old.T_world_left, new.T_world_left) and np.array_equal(old.T_world_right, new.T_world_right)
    assert old.rotation_left == new.rotation_left and old.z_offset_right == new.z_offset_right
    with pytest.raises(ValueError, match="not both"):
        b.update(StabilizerInput(**kw), support="left")
