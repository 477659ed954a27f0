"""The cart-table model (Kajita et al. 2003), Eqs. (1)-(5) of Nishiwaki & Kagami 2010.

State per axis q = [q_x, qd_x, qdd_x] (CoM position, velocity, acceleration), input
u_x = dddot q_x (jerk). Continuous time, Eq. (2): qdot = A_c q + B_c u with A_c the triple
integrator. Output, Eqs. (1) and (3): the ZMP p_x = q_x - (h / g) qdd_x.

The jerk is held constant over a sample, so the discretisation of Eq. (4) is exact:

    A = [[1, T, T^2/2], [0, 1, T], [0, 0, 1]],   B = [T^3/6, T^2/2, T],   C = [1, 0, -h/g].

The y axis is identical; arrays with a trailing axis of size 2 hold (x, y) columns.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from zmpmpc._validate import positive


@dataclass(frozen=True)
class CartTable:
    """Exact zero-order-hold discretisation of the cart-table model, Eqs. (4)-(5).

    Args:
        T: sampling time [s], > 0.
        h: CoM height above the ZMP plane, h = q_z - p_z [m], > 0.
        g: gravitational acceleration [m/s^2], > 0.
    """

    T: float
    h: float
    g: float = 9.81
    A: np.ndarray = field(init=False, repr=False, compare=False)
    B: np.ndarray = field(init=False, repr=False, compare=False)
    C: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        T = positive("T", self.T)
        h = positive("h", self.h)
        g = positive("g", self.g)
        A = np.array([[1.0, T, T * T / 2.0], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
        B = np.array([T**3 / 6.0, T * T / 2.0, T])
        C = np.array([1.0, 0.0, -h / g])
        for name, value in (("A", A), ("B", B), ("C", C)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def omega(self) -> float:
        """Natural frequency of the linear inverted pendulum, sqrt(g / h) [1/s]."""
        return float(np.sqrt(self.g / self.h))

    @property
    def CB(self) -> float:
        """C B = T^3/6 - h T / g: the ZMP response p(k+1) to the jerk u(k), Eq. (9)."""
        return float(self.C @ self.B)

    def zmp(self, q: np.ndarray) -> np.ndarray:
        """ZMP p = C q, Eq. (5); ``q`` has the state on its first axis: (3,) or (3, ...)."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 0 or q.shape[0] != 3:
            raise ValueError(f"q must have the state (position, velocity, acceleration) on its first axis, "
                             f"shape (3,) or (3, ...), got {q.shape}")
        return np.tensordot(self.C, q, axes=(0, 0))

    def step(self, q: np.ndarray, u: np.ndarray | float) -> np.ndarray:
        """q(k+1) = A q(k) + B u(k), Eq. (4); ``q`` is (3,) or (3, n_axes), ``u`` scalar or (n_axes,)."""
        q = np.asarray(q, dtype=float)
        u = np.asarray(u, dtype=float)
        if q.ndim not in (1, 2) or q.shape[0] != 3 or u.shape != q.shape[1:]:
            raise ValueError(f"q must have shape (3,) or (3, n_axes) and u shape () or (n_axes,), "
                             f"got q {q.shape}, u {u.shape}")
        return self.A @ q + np.multiply.outer(self.B, u) if q.ndim > 1 else self.A @ q + self.B * u
