"""alpha and beta (Sec. V) against finite differences through the preview law."""

import numpy as np
import pytest

from zmpmpc import alpha, beta, extension_for, footstep_change, preview_gains
from zmpmpc.finite_differences import alpha_fd, beta_fd

ROUNDOFF = 1e-10  # the problem is linear: the differences are exact up to round-off


@pytest.fixture(scope="module")
def gains():
    return preview_gains()


def test_alpha_eq19_is_the_exact_derivative_for_zero_dual_support(gains):
    ms = np.arange(1, gains.N + 1)
    err = max(abs(alpha(gains, int(m)) - alpha_fd(gains, int(m))) for m in ms[::3])
    assert err < ROUNDOFF


def test_alpha_sign_is_physical(gains):
    # stepping further forward pulls the next generated ZMP backward (the CoM must accelerate forward)
    assert all(alpha(gains, m) < 0 for m in range(1, gains.N + 1))
    assert alpha_fd(gains, 30) < 0


@pytest.mark.parametrize("T_dl", [0.1, 0.2])
def test_alpha_eq18_is_exact_with_dual_support(gains, T_dl):
    h = int(round(T_dl / gains.T / 2))
    for m in range(h + 1, gains.N - h, 7):
        assert alpha(gains, m, T_dl) == pytest.approx(alpha_fd(gains, m, T_dl), abs=ROUNDOFF)


@pytest.mark.parametrize("T_dl", [0.1, 0.2])
def test_alpha_and_beta_are_exact_inside_the_dual_support_ramp(gains, T_dl):
    """m < T_dl / (2T): the generation starts after the ramp of Eq. (13) began. Eq. (18') (the
    sum clipped at j = 1 plus the G_x(1) term of the reference already moved) equals the finite
    differences; the plain Eq. (18) misses that term (the issue's -0.393 for -0.556 at m = 1)."""
    h = int(round(T_dl / gains.T / 2))
    for m in range(1, h + 1):
        assert alpha(gains, m, T_dl) == pytest.approx(alpha_fd(gains, m, T_dl), abs=ROUNDOFF)
        for nu in (0, 1, h - m, h, 2 * h + 3):
            assert beta(gains, m, nu, T_dl) == pytest.approx(beta_fd(gains, m, nu, T_dl), abs=ROUNDOFF)


def test_alpha_in_the_ramp_matches_the_measured_values(gains):
    # the numbers measured by finite differences in issue 12 (T_dl = 0.1 s), to their 3 printed digits
    for m, expected in ((1, -0.556), (2, -0.585), (4, -0.635)):
        assert alpha(gains, m, 0.1) == pytest.approx(expected, abs=5e-4)
    # and the old sum without the G_x(1) term (Eq. 18 clipped at j = 1) is measurably different
    clipped = -gains.CB * gains.Gp[:6].sum() / 10  # m = 1: j = 1..6
    assert abs(clipped - alpha(gains, 1, 0.1)) > 0.1


def test_inverses_with_dual_support_are_consistent_with_alpha_and_beta(gains):
    T_dl = 0.1
    for m in (2, 30):
        dp = np.array([0.02, -0.01])
        np.testing.assert_allclose(alpha(gains, m, T_dl) * footstep_change(gains, m, dp, T_dl=T_dl), dp, rtol=1e-12)
    m, target = 30, 0.2
    nu = extension_for(gains, m, target, T_dl=T_dl)
    assert beta(gains, m, nu, T_dl) >= target > beta(gains, m, nu - 1, T_dl)
    # near the ramp the T_dl = 0 search (Eq. 25) answers differently, so the argument is not ignored
    m = 5
    nu0, nu1 = extension_for(gains, m, 0.3), extension_for(gains, m, 0.3, T_dl=T_dl)
    assert nu0 != nu1
    assert beta(gains, m, nu1, T_dl) >= 0.3 > beta(gains, m, nu1 - 1, T_dl)


def test_eq19_error_with_dual_support_is_small_inside_the_adjustment_window(gains):
    """The paper uses Eq. (19) for any T_dl. Inside the Sec. VI window (mT >= 0.19 s for 0.8 s steps)
    the relative error for T_dl = 0.1 s is about 1 %; closer to the step end (0.06 s <= mT < 0.19 s) it
    reaches 0.055, 7 % of the peak of |alpha|."""
    window = range(19, 76)
    rel = max(abs(alpha(gains, m) - alpha_fd(gains, m, 0.1)) / abs(alpha_fd(gains, m, 0.1)) for m in window)
    assert rel < 0.02
    near_end = max(abs(alpha(gains, m) - alpha_fd(gains, m, 0.1)) for m in range(6, 19))
    assert 0.03 < near_end < 0.1  # the claim "T_dl does not affect alpha" does not hold there


def test_beta_eq25_is_the_exact_derivative(gains):
    for m in (1, 10, 30, 60, 120):
        for nu in range(0, gains.N - m + 1, 9):
            assert beta(gains, m, nu) == pytest.approx(beta_fd(gains, m, nu), abs=ROUNDOFF)


def test_beta_eq24_is_exact_with_dual_support(gains):
    for nu in range(0, 120, 11):
        assert beta(gains, 30, nu, 0.1) == pytest.approx(beta_fd(gains, 30, nu, 0.1), abs=ROUNDOFF)


def test_beta_sign_is_physical(gains):
    # a longer step delays the ZMP transfer: the next generated ZMP moves toward the next step
    b = beta(gains, 30, np.arange(1, 131))
    assert np.all(b > 0) and np.all(np.diff(b) > 0)
    assert beta_fd(gains, 30, 20) > 0


def test_neglected_later_transitions_are_quantified(gains):
    """Eq. (15) assumes the footsteps after x_f^{n+1} move with it and Eq. (21) that t_{n+2} stays.
    With 0.8 s steps and only x_f^{n+1} moving, or with every later step delayed, the preview also
    sees the transition into step n+2: alpha changes by up to 0.06 and beta by up to ~0.015."""
    da = max(abs(alpha(gains, m) - alpha_fd(gains, m, shift_following=False, step_duration=0.8))
             for m in range(1, 81, 4))
    db = max(abs(beta(gains, 30, nu) - beta_fd(gains, 30, nu, shift_following=True, step_duration=0.8))
             for nu in range(0, 41, 4))
    assert 0.01 < da < 0.1
    assert 0.001 < db < 0.05


def test_inverses(gains):
    m = 30
    dp = np.array([0.02, -0.01])
    np.testing.assert_allclose(alpha(gains, m) * footstep_change(gains, m, dp), dp)
    target = 0.2
    nu = extension_for(gains, m, target)
    assert beta(gains, m, nu) >= target > beta(gains, m, nu - 1)
    assert extension_for(gains, m, 10.0) == gains.N - m  # unreachable: clamped at nu = N - m
    assert extension_for(gains, m, -0.1) == 0


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda g: alpha(g, 0), "m must be an integer in \\[1, 160\\]"),
        (lambda g: alpha(g, 161), "m must be an integer in \\[1, 160\\]"),
        (lambda g: alpha(g, 30, 0.05), "T_dl must be 0 or an integer multiple of 2T"),
        (lambda g: beta(g, 30, 131), "nu must be integers in \\[0, N - m\\]"),
        (lambda g: beta(g, 30, -1), "nu must be integers"),
        (lambda g: footstep_change(g, 30, np.nan), "dp_desired must be finite"),
        (lambda g: extension_for(g, 30, np.inf), "beta_desired must be finite"),
        (lambda g: footstep_change(g, 30, [0.01, 0, 0]), "dp_desired must be .* shape \\(2,\\), got shape \\(3,\\)"),
        (lambda g: footstep_change(g, 30, 0.01, T_dl=0.05), "T_dl must be 0 or an integer multiple of 2T"),
        (lambda g: extension_for(g, 30, 0.1, T_dl=np.nan), "T_dl must be a finite number"),
        (lambda g: beta(g, 30, np.nan), "nu must be integers"),
    ],
)
def test_bad_input(gains, call, match):
    with pytest.raises(ValueError, match=match):
        call(gains)
