"""Preview-control gains for the cart-table model, Eqs. (6)-(8) (Katayama et al. 1985; Kajita et al. 2003).

Error system of Eq. (6), per axis, with the tracking error e(k) = p(k) - p_ref(k):

    q*(k) = [e(k); dq(k)],   dq(k) = q(k) - q(k-1),   du(k) = u(k) - u(k-1),

    q*(k+1) = A~ q*(k) + B~ du(k) - I~ dp_ref(k+1),
    A~ = [[1, C A], [0, A]],   B~ = [C B; B],   I~ = [1, 0, 0, 0]^T.

The cost of Eq. (7), J = sum_i R1 e(i)^2 + R2 du(i)^2, is minimised with the reference previewed
N samples ahead by (Eq. 8)

    du(k) = -G_x q*(k) - sum_{j=1..N} G_p(j) dp_ref(k+j),

    G_x    = (R2 + B~' P B~)^-1 B~' P A~,
    G_p(j) = -(R2 + B~' P B~)^-1 B~' (A_c')^(j-1) P I~,     A_c = A~ - B~ G_x,

where P solves the discrete algebraic Riccati equation with Q = diag(R1, 0, 0, 0).

Convention (see docs/conventions.md). The paper writes q*(k) = [p(k); dq(k)]; taken literally the law
has no p_ref(k) term and would regulate the ZMP to 0 instead of p_ref. The error system it names
("in order to solve the problem in the error system") has e(k) in place of p(k), which is what we
implement. With Eq. (8)'s minus sign the computed G_p(j) are *negative* (Fig. 2 of the paper plots
them positive, i.e. it plots -G_p); this is settled by finite differences in the tests.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
import scipy.linalg

from zmpmpc._validate import in_range, integer_in, positive
from zmpmpc.cart_table import CartTable


@dataclass(frozen=True)
class PreviewGains:
    """Optimal preview gains G_x (4,) and G_p (N,) of Eq. (8); ``Gp[j - 1]`` is G_p(j).

    Build with :func:`preview_gains` (cached). ``P`` is the DARE solution, ``Ac`` the closed loop
    A~ - B~ G_x of the error system; both are kept for validation and the QP formulations.
    """

    T: float
    h: float
    g: float
    R1: float
    R2: float
    N: int
    cart: CartTable = field(repr=False)
    Gx: np.ndarray = field(repr=False)
    Gp: np.ndarray = field(repr=False)
    P: np.ndarray = field(repr=False)
    Ac: np.ndarray = field(repr=False)

    @property
    def CB(self) -> float:
        """C B of Eqs. (9)-(11), the ZMP response at k+1 to u(k) (negative for h/g > T^2/6)."""
        return self.cart.CB

    def Gp_at(self, j: int | np.ndarray) -> np.ndarray | float:
        """G_p(j) with the paper's 1-based j; 0 outside [1, N] (the law does not see those samples)."""
        j = np.asarray(j)
        inside = (j >= 1) & (j <= self.N)
        out = np.where(inside, self.Gp[np.clip(j, 1, self.N) - 1], 0.0)
        return float(out) if out.ndim == 0 else out


def error_system(cart: CartTable) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A~, B~, I~) of the error system of Eq. (6) for one axis; shapes (4,4), (4,), (4,)."""
    A, B, C = cart.A, cart.B, cart.C
    At = np.zeros((4, 4))
    At[0, 0] = 1.0
    At[0, 1:] = C @ A
    At[1:, 1:] = A
    Bt = np.concatenate(([C @ B], B))
    It = np.array([1.0, 0.0, 0.0, 0.0])
    return At, Bt, It


def _solve_gains(T: float, h: float, g: float, R1: float, R2: float, N: int) -> PreviewGains:
    cart = CartTable(T=T, h=h, g=g)
    At, Bt, It = error_system(cart)
    # Only R1/R2 matters for the gains; solve with Q = diag(1, 0, 0, 0), R = R2/R1 for conditioning.
    rho = R2 / R1
    Q = np.diag([1.0, 0.0, 0.0, 0.0])
    P = scipy.linalg.solve_discrete_are(At, Bt[:, None], Q, np.array([[rho]]))
    denom = rho + Bt @ P @ Bt
    Gx = (Bt @ P @ At) / denom
    Ac = At - np.outer(Bt, Gx)
    Gp = np.empty(N)
    v = P @ It  # (A_c')^(j-1) P I~, iterated
    for j in range(N):
        Gp[j] = -(Bt @ v) / denom
        v = Ac.T @ v
    for a in (Gx, Gp, Ac):
        a.setflags(write=False)
    P = P * R1
    P.setflags(write=False)
    return PreviewGains(T=T, h=h, g=g, R1=R1, R2=R2, N=N, cart=cart, Gx=Gx, Gp=Gp, P=P, Ac=Ac)


_cached = lru_cache(maxsize=64)(_solve_gains)


#: Allowed ranges of :func:`preview_gains` (checked; a ValueError names the argument otherwise).
T_MAX = 0.1  #: [s] longest sampling time: the law is a sampled-data controller of a ~1 Hz pendulum
N_MAX = 5000  #: longest preview [samples] (the gains cost O(N), a generation O(N) per sample)


def preview_gains(
    T: float = 0.01, h: float = 0.8, R1: float = 1e6, R2: float = 1.0, N: int = 160, g: float = 9.81
) -> PreviewGains:
    """Preview gains of Eq. (8) for sampling time T [s], CoM height h [m], weights R1, R2 of Eq. (7),
    preview length N samples and gravity g [m/s^2]. Defaults are the paper's (Sec. III, Fig. 2).

    Allowed (ValueError naming the argument otherwise; numbers only, ``N="160"`` is refused):

    - 0 < T <= T_MAX = 0.1 s, and T^2 / 6 < h / g so that C B = T^3/6 - h T / g < 0 (Eq. 9): the
      sign convention of the sensitivities (Sec. V, docs/conventions.md) and a ZMP that responds
      against the jerk, as a cart-table does. T = 1.0 s is refused (with h = 0.8 m, C B > 0).
    - h > 0, g > 0, R1 > 0, R2 > 0, all finite.
    - N an integer in [1, N_MAX = 5000].

    Results are cached: calling again with the same numbers is a dictionary look-up.
    """
    T = in_range("T", T, 0.0, T_MAX, unit=" s")
    h, g = positive("h", h), positive("g", g)
    R1, R2 = positive("R1", R1), positive("R2", R2)
    N = integer_in("N", N, 1, N_MAX)
    if not T * T / 6.0 < h / g:
        raise ValueError(
            f"T must satisfy T^2/6 < h/g (C B < 0, Eq. 9), i.e. T < {(6.0 * h / g) ** 0.5:.4g} s for "
            f"h = {h:g} m, g = {g:g} m/s^2, got T = {T:g}"
        )
    try:
        gains = _cached(T, h, g, R1, R2, N)
    except (np.linalg.LinAlgError, ValueError) as exc:  # the DARE has no stabilising solution
        raise ValueError(f"R1/R2 must give a solvable Riccati equation (Eq. 7), got R1 = {R1:g}, R2 = {R2:g}: "
                         f"{exc}") from None
    if not (np.all(np.isfinite(gains.Gx)) and np.all(np.isfinite(gains.Gp))):
        raise ValueError(f"R1/R2 must give finite gains, got R1 = {R1:g}, R2 = {R2:g}")
    return gains
