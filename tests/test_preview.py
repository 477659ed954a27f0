"""Preview gains (Eqs. 6-8): stability, tracking, convergence, an independent computation."""

import numpy as np
import pytest

from zmpmpc import CoMState, PreviewGenerator, preview_gains
from zmpmpc.preview import error_system


@pytest.fixture(scope="module")
def gains():
    return preview_gains(T=0.01, h=0.8, R1=1e6, R2=1.0, N=160)


def test_closed_loop_is_stable(gains):
    assert np.max(np.abs(np.linalg.eigvals(gains.Ac))) < 1.0


def test_gains_shapes_and_cache(gains):
    assert gains.Gx.shape == (4,) and gains.Gp.shape == (160,)
    assert preview_gains() is gains  # cached: the same object
    with pytest.raises(ValueError):
        gains.Gx[0] = 1.0  # read-only


def test_sign_convention_of_eq8(gains):
    # du(k) = -Gx q* - sum Gp dp_ref: a future rise of the reference must make the jerk rise now
    # (the CoM starts moving toward the coming ZMP), hence G_p(j) < 0 in Eq. (8)'s convention.
    assert np.all(gains.Gp < 0.0)
    # known identity of the error-system solution: G_p(1) = -G_x[0] (the e(k) gain)
    assert gains.Gp[0] == pytest.approx(-gains.Gx[0], rel=1e-9)


def test_gp_converges_to_zero():
    long = preview_gains(N=600)
    peak = np.max(np.abs(long.Gp))
    assert abs(long.Gp[159]) < 0.01 * peak  # N = 160 is "sufficient" (Sec. III)
    assert abs(long.Gp[-1]) < 1e-6 * peak
    j = np.arange(10, 600)  # monotone after the first few samples (Sec. V-B)
    assert np.all(np.diff(np.abs(long.Gp[j - 1])) < 0)


def test_against_riccati_iteration(gains):
    """An independent computation: iterate the Riccati difference equation to its fixed point."""
    At, Bt, It = error_system(gains.cart)
    Q = np.diag([gains.R1, 0, 0, 0])
    R = gains.R2
    P = Q.copy()
    for _ in range(20000):
        K = (Bt @ P @ At) / (R + Bt @ P @ Bt)
        P_new = Q + At.T @ P @ At - np.outer(At.T @ P @ Bt, K)
        if np.max(np.abs(P_new - P)) < 1e-10 * np.max(np.abs(P)):
            P = P_new
            break
        P = P_new
    Gx = (Bt @ P @ At) / (R + Bt @ P @ Bt)
    Ac = At - np.outer(Bt, Gx)
    Gp = []
    v = P @ It
    for _ in range(gains.N):
        Gp.append(-(Bt @ v) / (R + Bt @ P @ Bt))
        v = Ac.T @ v
    np.testing.assert_allclose(Gx, gains.Gx, rtol=1e-6)
    np.testing.assert_allclose(Gp, gains.Gp, rtol=1e-6, atol=1e-6 * np.abs(gains.Gp).max())


def test_first_input_matches_batch_least_squares(gains):
    """Minimise Eq. (7) over a long finite horizon by dense least squares; its first du must be the
    preview law's when the reference is constant beyond the preview window (then N samples of
    preview are the whole future)."""
    rng = np.random.default_rng(3)
    cart, H, N = gains.cart, 700, gains.N
    p_ref = np.zeros(H + 1)
    p_ref[1 : N + 1] = np.cumsum(rng.normal(scale=0.01, size=N))
    p_ref[N + 1 :] = p_ref[N]
    q0, u_prev = np.array([0.01, 0.05, -0.2]), 0.3
    # p(k+i) = C A^i q0 + sum_{l<i} C A^(i-1-l) B u(l), u(l) = u_prev + sum_{s<=l} du(s)
    A, B, C = cart.A, cart.B, cart.C
    Ap = [np.eye(3)]
    for _ in range(H):
        Ap.append(A @ Ap[-1])
    free = np.array([C @ Ap[i] @ q0 for i in range(1, H + 1)])
    h = np.array([C @ Ap[i] @ B for i in range(H)])  # impulse response of u on p
    Mu = np.zeros((H, H))
    for i in range(1, H + 1):
        Mu[i - 1, :i] = h[:i][::-1]
    S = np.tril(np.ones((H, H)))  # u = u_prev + S du
    free = free + Mu @ np.full(H, u_prev)
    Md = Mu @ S
    e0 = free - p_ref[1:]
    lhs = np.vstack([np.sqrt(gains.R1) * Md, np.sqrt(gains.R2) * np.eye(H)])
    rhs = np.concatenate([-np.sqrt(gains.R1) * e0, np.zeros(H)])
    du = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
    # the preview law from the same state
    q_prev = np.linalg.solve(A, q0 - B * u_prev)
    q_star = np.concatenate(([C @ q0 - p_ref[0]], q0 - q_prev))
    du_law = -gains.Gx @ q_star - gains.Gp @ np.diff(p_ref[: N + 1])
    assert du[0] == pytest.approx(du_law, rel=1e-6, abs=1e-8)


def test_zero_steady_state_error_to_a_step(gains):
    gen = PreviewGenerator(gains)
    n = 500
    p_ref = np.zeros((n + gains.N, 2))
    p_ref[100:, 0] = 0.1
    p_ref[100:, 1] = -0.07
    traj = gen.generate(CoMState.at_rest((0.0, 0.0)), p_ref, n)
    np.testing.assert_allclose(traj.p_gen[-1], [0.1, -0.07], atol=1e-6)
    np.testing.assert_allclose(traj.q[-1, 0], [0.1, -0.07], atol=1e-5)  # CoM settles over the ZMP
    # preview: the ZMP tracks the step closely, the error is largest at the step itself
    assert np.max(np.abs(traj.p_gen[:, 0] - p_ref[: n + 1, 0])) < 0.05


@pytest.mark.parametrize(
    "kwargs, field",
    [({"T": 0.0}, "T"), ({"h": -0.8}, "h"), ({"R1": 0.0}, "R1"), ({"R2": -1.0}, "R2"),
     ({"N": 0}, "N"), ({"N": 1.5}, "N"), ({"T": float("nan")}, "T"), ({"g": float("inf")}, "g")],
)
def test_bad_input_names_the_argument(kwargs, field):
    with pytest.raises(ValueError, match=rf"^{field} must"):
        preview_gains(**kwargs)


@pytest.mark.parametrize("T, h", [(0.005, 0.8), (0.02, 0.6), (0.01, 1.0)])
def test_other_sampling_and_heights(T, h):
    g = preview_gains(T=T, h=h, N=int(1.6 / T))
    assert np.max(np.abs(np.linalg.eigvals(g.Ac))) < 1.0
    assert g.CB == pytest.approx(T**3 / 6 - h * T / 9.81)
