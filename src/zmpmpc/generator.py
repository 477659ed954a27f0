"""The preview generator: CoM and generated reference ZMP from an initial state and the designed
reference ZMP, by the preview law of Eq. (8), both axes at once.

Per axis the law needs q*(k) = [p(k) - p_ref(k); q(k) - q(k-1)]. With the state
z(k) = [q(k); u(k-1)] the previous state is q(k-1) = A^-1 (q(k) - B u(k-1)), so z carries
everything and one generation sample is the affine recursion

    du(k)   = -G_x q*(k) - f(k),            f(k) = sum_{j=1..N} G_p(j) dp_ref(k+j),
    u(k)    = u(k-1) + du(k),
    q(k+1)  = A q(k) + B u(k),              p_gen(k+1) = C q(k+1)   (Eqs. 4, 5, 9).

The recursion is z(k+1) = F z(k) + g_r p_ref(k) - g_f f(k) with precomputed F, g_r, g_f. For the
short horizons of the online cycle it is unrolled once into [z(1..n)] = Phi z(0) + Psi p_ref, so a
20 ms cycle (n = 2) is two small matrix products; long horizons loop over samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import as_strided

from zmpmpc._validate import finite_array, integer_in
from zmpmpc.preview import PreviewGains


@dataclass
class CoMState:
    """Cart-table state of both axes at one sample.

    Attributes:
        q: (3, 2) rows position [m], velocity [m/s], acceleration [m/s^2]; columns x, y.
        u_prev: (2,) jerk u(k-1) [m/s^3] applied during the previous sample.
    """

    q: np.ndarray
    u_prev: np.ndarray

    def __post_init__(self) -> None:
        self.q = finite_array("state.q", self.q, (3, 2))
        self.u_prev = finite_array("state.u_prev", self.u_prev, (2,))

    @classmethod
    def at_rest(cls, p_xy: np.ndarray | tuple[float, float]) -> "CoMState":
        """CoM at rest above the ground point ``p_xy`` (ZMP = CoM projection)."""
        q = np.zeros((3, 2))
        q[0] = finite_array("p_xy", p_xy, (2,))
        return cls(q=q, u_prev=np.zeros(2))

    def copy(self) -> "CoMState":
        return CoMState(q=self.q.copy(), u_prev=self.u_prev.copy())

    @classmethod
    def checked_by_caller(cls, q: np.ndarray, u_prev: np.ndarray) -> "CoMState":
        """The state the constructor would build, without its checks, for a caller that has
        checked them itself (q a finite (3, 2) float array, u_prev a finite (2,) float array; the
        controller's 20 ms path). The arrays are taken as they are, not copied."""
        state = cls.__new__(cls)
        state.q, state.u_prev = q, u_prev
        return state


@dataclass
class Trajectory:
    """A generated pattern over ``n`` samples.

    Attributes:
        q: (n+1, 3, 2) CoM states, q[0] the initial state.
        u: (n, 2) jerk inputs u(k_s + i).
        p_gen: (n+1, 2) generated reference ZMP C q[i]; p_gen[1] is p_gen(k_s + 1) of Eq. (9).
    """

    q: np.ndarray
    u: np.ndarray
    p_gen: np.ndarray

    @property
    def n(self) -> int:
        """Number of generated samples."""
        return int(self.u.shape[0])

    def state(self, i: int) -> CoMState:
        """The CoM state after ``i`` samples (i in [1, n]), ready to start another generation.
        (At i = 0 it is the initial state, whose u(k_s - 1) the trajectory does not hold.)"""
        i = integer_in("i", i, 1, self.n)
        return CoMState(q=self.q[i].copy(), u_prev=self.u[i - 1].copy())

    def __repr__(self) -> str:
        n = self.n
        p0, p1 = self.p_gen[0], self.p_gen[-1]
        return (f"Trajectory(n={n}, q{self.q.shape}, u{self.u.shape}, p_gen{self.p_gen.shape}, "
                f"p_gen[0]=({p0[0]:.4f}, {p0[1]:.4f}), p_gen[{n}]=({p1[0]:.4f}, {p1[1]:.4f}), "
                f"com[{n}]=({self.q[-1, 0, 0]:.4f}, {self.q[-1, 0, 1]:.4f}))")


def error_state_map(cart) -> np.ndarray:
    """M (4, 4) with q*(k) = M z(k) - [p_ref(k), 0, 0, 0] for z(k) = [q(k); u(k-1)] (Eq. 6):
    e = C q - p_ref, dq = q - A^-1 (q - B u(k-1))."""
    A, B, C = cart.A, cart.B, cart.C
    Ainv = np.linalg.inv(A)
    M = np.zeros((4, 4))
    M[0, :3] = C
    M[1:, :3] = np.eye(3) - Ainv
    M[1:, 3] = Ainv @ B
    return M


class PreviewGenerator:
    """Generates CoM trajectories from a designed reference ZMP with the preview law of Eq. (8)."""

    def __init__(self, gains: PreviewGains) -> None:
        if not isinstance(gains, PreviewGains):
            raise ValueError(f"gains must be PreviewGains (zmpmpc.preview_gains(...)), got {type(gains).__name__}")
        self.gains = gains
        cart = gains.cart
        A, B, C = cart.A, cart.B, cart.C
        gx_e = gains.Gx[0]
        k_z = -(gains.Gx @ error_state_map(cart))  # du = k_z z + gx_e p_ref - f
        k_z[3] += 1.0  # u = u_prev + du
        F = np.zeros((4, 4))
        F[:3, :3] = A
        F[:3] += np.outer(B, k_z)
        F[3] = k_z
        self._F = F
        self._g_ref = np.concatenate((B * gx_e, [gx_e]))
        self._g_f = np.concatenate((B, [1.0]))
        self._Gp = np.ascontiguousarray(gains.Gp)
        self._C = C
        self._maps: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._fused: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}

    #: Horizons up to this many samples use one precomputed affine map (the 20 ms cycle: 2 samples).
    SHORT_HORIZON = 25

    def __getstate__(self) -> dict:
        """Copies and pickles leave out the fused maps (:meth:`_fused_map`): their work buffer is
        handed out as views, which a copy would no longer alias; the copy rebuilds them on use."""
        state = self.__dict__.copy()
        state["_fused"] = {}
        return state

    def preview_weights(self) -> np.ndarray:
        """w (N+1,) with f(k) = sum_{j=0..N} w(j) p_ref(k+j): summation by parts of the preview sum,
        w(0) = -G_p(1), w(j) = G_p(j) - G_p(j+1), w(N) = G_p(N)."""
        Gp = np.concatenate(([0.0], self._Gp, [0.0]))
        return Gp[:-1] - Gp[1:]

    def preview_term(self, p_ref: np.ndarray, n_samples: int) -> np.ndarray:
        """f(k_s + i) = sum_j G_p(j) dp_ref(k_s + i + j) for i < n_samples; shape (n_samples, 2)."""
        N = self.gains.N
        d = np.ascontiguousarray(p_ref[1 : n_samples + N] - p_ref[: n_samples + N - 1])
        s0, s1 = d.strides
        window = as_strided(d, shape=(n_samples, 2, N), strides=(s0, s1, s0), writeable=False)
        return window @ self._Gp

    def _short_horizon_map(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(Phi, Psi) with [z(1); ...; z(n)] = Phi z(0) + Psi p_ref[0 : n + N], for short n."""
        maps = self._maps.get(n)
        if maps is None:
            N = self.gains.N
            w = self.preview_weights()
            Phi = np.zeros((4 * n, 4))
            Psi = np.zeros((4 * n, n + N))
            Fi = np.eye(4)
            Gi = np.zeros((4, n + N))  # z(i) = Fi z0 + Gi p_ref
            for i in range(n):
                drive = np.zeros((4, n + N))
                drive[:, i] += self._g_ref
                drive[:, i : i + N + 1] -= np.outer(self._g_f, w)
                Gi = self._F @ Gi + drive
                Fi = self._F @ Fi
                Phi[4 * i : 4 * i + 4] = Fi
                Psi[4 * i : 4 * i + 4] = Gi
            maps = (Phi, Psi)
            self._maps[n] = maps
        return maps

    def generate(self, state: CoMState, p_ref: np.ndarray, n_samples: int) -> Trajectory:
        """Run the preview law for ``n_samples`` samples from ``state``.

        Args:
            state: CoM state at k_s (the *estimated actual* state in the online loop).
            p_ref: (n_samples + N, 2) designed reference ZMP; p_ref[i] is p_ref(k_s + i).
            n_samples: number of samples to generate, >= 1.
        """
        N = self.gains.N
        n = integer_in("n_samples", n_samples, 1)
        if not isinstance(state, CoMState):
            raise ValueError(f"state must be a CoMState (e.g. CoMState.at_rest((x, y))), got {type(state).__name__}")
        try:
            p_ref = np.asarray(p_ref, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"p_ref must be an array of real numbers of shape ({n + N}, 2), got {p_ref!r}") from None
        if p_ref.ndim != 2 or p_ref.shape[1] != 2 or p_ref.shape[0] < n + N:
            raise ValueError(
                f"p_ref must have shape (n_samples + N, 2) = ({n + N}, 2) or more rows, got {p_ref.shape}"
            )
        p_ref = p_ref[: n + N]
        if not np.isfinite(p_ref).all():
            raise ValueError("p_ref must be finite (no NaN or inf)")
        q0, u0 = state.q, state.u_prev
        if np.shape(q0) != (3, 2) or np.shape(u0) != (2,):  # a CoMState edited after construction
            raise ValueError(f"state.q must have shape (3, 2) and state.u_prev (2,), "
                             f"got {np.shape(q0)}, {np.shape(u0)}")
        if not (np.isfinite(q0).all() and np.isfinite(u0).all()):
            raise ValueError(f"state must be finite (no NaN or inf), got q = {np.asarray(q0).tolist()}, "
                             f"u_prev = {np.asarray(u0).tolist()}")
        if n <= self.SHORT_HORIZON:
            return self._short(q0, u0, p_ref, n)
        else:
            z = np.empty((n + 1, 4, 2))
            z[0, :3] = q0
            z[0, 3] = u0
            f = self.preview_term(p_ref, n)
            F, g_ref, g_f = self._F, self._g_ref, self._g_f
            # the outer products g_ref p_ref[i]^T and g_f f[i]^T of every sample at once (np.outer is this
            # elementwise product, a[:, None] * b[None, :]): the same numbers; the recursion stays serial
            Gr = g_ref.ravel()[None, :, None] * p_ref[:n, None, :]
            Gf = g_f.ravel()[None, :, None] * f[:n, None, :]
            for i in range(n):
                z[i + 1] = F @ z[i] + Gr[i] - Gf[i]
        q = z[:, :3]
        return Trajectory(q=q, u=z[1:, 3], p_gen=self._C @ q)

    def _fused_map(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(M, X) for the short horizon in one product: with X = [z(0); p_ref[0 : n + N]]
        ((4 + n + N) x 2, z(0) = [c, c', c'', u(k_s - 1)] per axis),

            [z(0); z(1); ...; z(n); p_gen(0); ...; p_gen(n)] = M X,
            M = [[I_4, 0], [Phi, Psi], [C_z Phi_0, C_z Psi_0], ..., [C_z Phi_(n-1), C_z Psi_(n-1)]]

        where [z(1); ...; z(n)] = Phi z(0) + Psi p_ref is Eq. (8) unrolled
        (:meth:`_short_horizon_map`), C_z = [C, 0] and p_gen(i) = C q(i) (Eq. 3), so the first row
        block of the p_gen part is [C_z, 0] and row i >= 1 is C_z times the 4 rows of z(i).
        X is the generator's buffer for horizon n, refilled by every call; returned as
        (M, X, X[:3], X[3], X[4:])."""
        fused = self._fused.get(n)
        if fused is None:
            N = self.gains.N
            Phi, Psi = self._short_horizon_map(n)
            Cz = np.concatenate((self._C, [0.0]))
            M = np.zeros((4 * (n + 1) + n + 1, 4 + n + N))
            M[:4, :4] = np.eye(4)
            M[4 : 4 * (n + 1), :4] = Phi
            M[4 : 4 * (n + 1), 4:] = Psi
            r = 4 * (n + 1)
            M[r, :4] = Cz
            for i in range(n):
                M[r + 1 + i, :4] = Cz @ Phi[4 * i : 4 * i + 4]
                M[r + 1 + i, 4:] = Cz @ Psi[4 * i : 4 * i + 4]
            X = np.empty((4 + n + N, 2))
            fused = (M, X, X[:3], X[3], X[4:])
            self._fused[n] = fused
        return fused

    def _short(self, q0: np.ndarray, u_prev: np.ndarray, p_ref: np.ndarray, n: int) -> Trajectory:
        """The short-horizon step of :meth:`generate` on checked inputs: q0 (3, 2), u_prev (2,),
        p_ref (n + N, 2) finite; one product with the fused map of :meth:`_fused_map` gives the
        states z(0..n) of Eq. (8) and p_gen(0..n) = C q (Eq. 3)."""
        M, X, X_q, X_u, X_p = self._fused_map(n)
        X_q[...] = q0
        X_u[...] = u_prev
        X_p[...] = p_ref
        R = np.dot(M, X)  # = M @ X (the same BLAS product, less call overhead)
        r = 4 * (n + 1)
        z = R[:r].reshape(n + 1, 4, 2)
        return Trajectory(q=z[:, :3], u=z[1:, 3], p_gen=R[r:])

    def generate_cycle(self, q0: np.ndarray, u_prev: np.ndarray, p_ref: np.ndarray, n: int) -> Trajectory:
        """:meth:`generate` for the controller's cycle, whose inputs are its own: q0 (3, 2) and
        u_prev (2,) finite, p_ref (>= n + N, 2) finite, 1 <= n <= SHORT_HORIZON. The arithmetic of
        :meth:`generate` (:meth:`_short`'s one product with the fused map), without its input checks
        and written out here (this is the controller's 20 ms hot path)."""
        fused = self._fused.get(n)
        M, X, X_q, X_u, X_p = fused if fused is not None else self._fused_map(n)
        X_q[...] = q0
        X_u[...] = u_prev
        X_p[...] = p_ref[: X_p.shape[0]]
        R = np.dot(M, X)  # = M @ X (the same BLAS product, less call overhead)
        r = 4 * n + 4
        z = R[:r].reshape(n + 1, 4, 2)
        return Trajectory(z[:, :3], z[1:, 3], R[r:])

    def next_zmp(self, state: CoMState, p_ref: np.ndarray) -> np.ndarray:
        """p_gen(k_s + 1), Eq. (10), without building a trajectory; p_ref needs N + 1 rows."""
        return self.generate(state, p_ref, 1).p_gen[1]
