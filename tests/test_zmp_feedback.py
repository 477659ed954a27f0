"""Kajita 2010 Eq. (26), the one ZMP law (zmpmpc.zmp_feedback): the closed loop it makes has the placed poles, it
reads the same on floats and arrays, and its signs push a CoM error back."""

import numpy as np
import pytest

from zmpmpc.zmp_feedback import feedback_gains, zmp_demand


def test_the_law_on_the_lagged_lipm_has_the_placed_poles():
    # error dynamics with e = state - reference: e_x' = e_v, e_v' = w^2 (e_x - e_p), tau e_p' = e_pd - e_p where the
    # demanded ZMP's error is e_pd = zmp_demand(0, 0, 0, e_x, e_v, gains, e_p): the law's Jacobian, read numerically
    w, tau, poles = np.sqrt(9.81 / 0.8), 0.04, (-13.0, -3.5, -4.0)
    gains = feedback_gains(w, tau, poles)
    row = np.array([zmp_demand(0.0, 0.0, 0.0, *np.eye(3)[i][:2], gains, np.eye(3)[i][2]) for i in range(3)])
    A = np.array([[0.0, 1.0, 0.0], [w * w, 0.0, -w * w], (row - np.array([0.0, 0.0, 1.0])) / tau])
    assert sorted(np.linalg.eigvals(A).real) == pytest.approx(sorted(poles), rel=1e-9)
    assert np.abs(np.linalg.eigvals(A).imag).max() < 1e-9


def test_without_a_zmp_measurement_the_k3_term_is_left_out():
    gains = (-1.4, -0.4, -0.18)
    assert zmp_demand(0.1, 0.2, 0.3, 0.25, 0.1, gains) == 0.1 - 1.4 * (0.2 - 0.25) - 0.4 * (0.3 - 0.1)
    assert zmp_demand(0.1, 0.2, 0.3, 0.25, 0.1, gains, 0.1) == zmp_demand(0.1, 0.2, 0.3, 0.25, 0.1, gains)


def test_a_cop_ahead_of_its_reference_moves_the_demanded_zmp_ahead_of_it():
    # x > x_ref: with k1 < 0 the demanded ZMP lies ahead of p_ref, so x'' = w^2 (x - p_d) decelerates the error
    gains = feedback_gains(np.sqrt(9.81 / 0.8), 0.04)
    assert gains[0] < 0 and gains[1] < 0
    assert zmp_demand(0.0, 0.0, 0.0, 0.01, 0.0, gains) > 0.01


def test_arrays_and_floats_give_the_same_bits():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(7, 50))
    gains = (-1.41, -0.404, -0.18)
    block = zmp_demand(*a[:5], gains, a[5], a[6])
    ticks = [zmp_demand(*(float(r[j]) for r in a[:5]), gains, float(a[5, j]), float(a[6, j])) for j in range(50)]
    assert block.tobytes() == np.array(ticks).tobytes()
