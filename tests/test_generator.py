"""The preview generator against a literal transcription of Eq. (8)."""

import numpy as np
import pytest

from zmpmpc import CartTable, CoMState, PreviewGenerator, preview_gains


def literal_eq8(gains, q, u_prev, p_ref, n):
    """Eq. (8) sample by sample, with q*(k) = [p(k) - p_ref(k); q(k) - q(k-1)]."""
    A, B, C = gains.cart.A, gains.cart.B, gains.cart.C
    q_prev = np.linalg.solve(A, q - np.outer(B, u_prev))
    out = []
    for k in range(n):
        e = C @ q - p_ref[k]
        du = -(gains.Gx[0] * e + gains.Gx[1:] @ (q - q_prev)) - gains.Gp @ np.diff(p_ref[k : k + gains.N + 1], axis=0)
        u = u_prev + du
        q_prev, q, u_prev = q, A @ q + np.outer(B, u), u
        out.append(C @ q)
    return np.array(out)


@pytest.mark.parametrize("n", [1, 2, 25, 26, 300])  # both the unrolled and the looping paths
def test_matches_literal_eq8(n):
    gains = preview_gains()
    rng = np.random.default_rng(n)
    p_ref = np.cumsum(rng.normal(scale=0.01, size=(n + gains.N, 2)), axis=0)
    state = CoMState(q=rng.normal(scale=0.1, size=(3, 2)), u_prev=rng.normal(size=2))
    traj = PreviewGenerator(gains).generate(state, p_ref, n)
    np.testing.assert_allclose(traj.p_gen[1:], literal_eq8(gains, state.q, state.u_prev, p_ref, n), atol=1e-12)
    assert traj.q.shape == (n + 1, 3, 2) and traj.u.shape == (n, 2)
    np.testing.assert_allclose(traj.p_gen, gains.cart.zmp(np.moveaxis(traj.q, 1, 0)), atol=1e-14)


def test_trajectory_is_consistent_with_cart_table():
    gains = preview_gains()
    p_ref = np.ones((gains.N + 50, 2)) * [0.1, 0.0]
    traj = PreviewGenerator(gains).generate(CoMState.at_rest((0, 0)), p_ref, 50)
    cart = gains.cart
    for i in range(50):
        np.testing.assert_allclose(traj.q[i + 1], cart.step(traj.q[i], traj.u[i]), atol=1e-14)


def test_restarting_from_an_intermediate_state_is_seamless():
    gains = preview_gains()
    gen = PreviewGenerator(gains)
    p_ref = np.zeros((gains.N + 100, 2))
    p_ref[40:, 0] = 0.2
    full = gen.generate(CoMState.at_rest((0, 0)), p_ref, 100)
    part = gen.generate(full.state(30), p_ref[30:], 70)
    np.testing.assert_allclose(part.p_gen, full.p_gen[30:], atol=1e-12)


def test_cart_table_discretisation_is_exact():
    cart = CartTable(T=0.01, h=0.8)
    q, u = np.array([0.1, 0.2, 0.3]), 1.5
    T = 0.01  # constant jerk: q(T) from the Taylor series is exact
    expected = [0.1 + 0.2 * T + 0.3 * T**2 / 2 + u * T**3 / 6, 0.2 + 0.3 * T + u * T**2 / 2, 0.3 + u * T]
    np.testing.assert_allclose(cart.step(q, u), expected, rtol=1e-15)
    assert cart.zmp(q) == pytest.approx(0.1 - 0.8 / 9.81 * 0.3)


def test_bad_input():
    gains = preview_gains()
    gen = PreviewGenerator(gains)
    with pytest.raises(ValueError, match="p_ref must have shape"):
        gen.generate(CoMState.at_rest((0, 0)), np.zeros((gains.N, 2)), 2)
    p = np.zeros((gains.N + 2, 2))
    p[5, 1] = np.nan
    with pytest.raises(ValueError, match="p_ref must be finite"):
        gen.generate(CoMState.at_rest((0, 0)), p, 2)
    with pytest.raises(ValueError, match="n_samples must be an integer in"):
        gen.generate(CoMState.at_rest((0, 0)), p, 0)
    with pytest.raises(ValueError, match="state.q must be finite"):
        CoMState(q=np.full((3, 2), np.nan), u_prev=np.zeros(2))
    with pytest.raises(ValueError, match="state.q must have shape"):
        CoMState(q=np.zeros(3), u_prev=np.zeros(2))


def test_a_copied_generator_gives_the_same_cycles():
    """copy.deepcopy / pickle of a generator that has run a cycle: the copy's fused-map buffer must
    be its own (a copied view would not alias the copied buffer and the copy would compute from
    stale inputs), so the copy's cycles equal the original's bit for bit on new inputs."""
    import copy
    import pickle

    from zmpmpc import CoMState, PreviewGenerator, preview_gains, walk_forward

    gains = preview_gains()
    gen = PreviewGenerator(gains)
    plan = walk_forward(n_walking_steps=4)
    q0 = np.array([[0.01, 0.02], [0.1, -0.05], [0.0, 0.3]])
    gen.generate_cycle(q0, np.zeros(2), plan.sample(1.0, gains.N + 2, gains.T), 2)
    for other in (copy.deepcopy(gen), pickle.loads(pickle.dumps(gen))):
        for t in (1.5, 2.0, 2.5):
            p_ref = plan.sample(t, gains.N + 2, gains.T)
            q = q0 + t
            a = gen.generate_cycle(q, np.ones(2), p_ref, 2)
            b = other.generate_cycle(q, np.ones(2), p_ref, 2)
            c = other.generate(CoMState(q=q, u_prev=np.ones(2)), p_ref, 2)
            for x, y in ((a.q, b.q), (a.u, b.u), (a.p_gen, b.p_gen), (a.p_gen, c.p_gen)):
                assert np.array_equal(x, y)
