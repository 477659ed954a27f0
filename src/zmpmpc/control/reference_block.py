"""The generated pattern between two generation cycles, queried by time: the constant-jerk
interpolation (written once, for floats and arrays) and :class:`ReferenceBlock`, the pattern over one
generation period that a plant advancing 20 ms at a time reads instead of the controller.

Within a preview sample of length T the pattern has the constant jerk u(i) (Eq. 4 in continuous time),
so tau seconds into sample i, from its state q(i) = (x, v, a),

    c(tau)  = x + tau (v + tau (a / 2 + (tau u) / 6)),
    c'(tau) = v + tau (a + (tau u) / 2),
    p(tau)  = c(tau) - (h/g) (a + tau u)          (Eq. 3: p = c - (h/g) c''),
    p'(tau) = c'(tau) - (h/g) u                   (dp/dt = c' - (h/g) c'''),

and the designed ZMP is linear between its samples d_i, d_{i+1}: p_d = (1 - f) d_i + f d_{i+1}, f = tau / T.
:func:`constant_jerk` and :func:`designed_between` evaluate these on Python floats or elementwise on numpy
arrays with the same operations in the same order, so a block computed on arrays equals the same ticks
computed one by one bit for bit (IEEE elementwise arithmetic). The compiled LIPM block
(``_kernels/lipm_block.c``) is their C mirror.
"""

from __future__ import annotations

import math
from typing import Callable, TypeVar

import numpy as np

from zmpmpc.control.support import ConvexPolygon

#: a float or an array of floats
F = TypeVar("F", float, np.ndarray)


def constant_jerk(x: F, v: F, a: F, u: F, tau: F, h_g: float) -> tuple[F, F, F, F]:
    """(c, c', p, p') of one axis ``tau`` [s] into a sample of constant jerk ``u`` from (x, v, a) (module
    docstring, Eqs. 3-4); floats or broadcasting arrays."""
    tu = tau * u
    c = x + tau * (v + tau * (a / 2.0 + tu / 6.0))
    cv = v + tau * (a + tu / 2.0)
    return c, cv, c - h_g * (a + tu), cv - h_g * u


def designed_between(d0: F, d1: F, f: F) -> F:
    """The designed ZMP (1 - f) d0 + f d1 a fraction f of a sample between its two samples d0, d1."""
    return (1 - f) * d0 + f * d1


def sample_index(tau_all: float, T: float, n_u: int) -> int:
    """The sample i = min(floor(tau_all / T + 1e-9), n_u - 1) holding the time ``tau_all`` after the pattern's
    start (past the last of the ``n_u`` samples, the last one, extrapolated)."""
    return min(int(math.floor(tau_all / T + 1e-9)), n_u - 1)


class ReferenceBlock:
    """The reference over one generation period (the ticks ``ts``), made by
    :meth:`PatternController.block <zmpmpc.control.controller.PatternController.block>` between two cycles
    (neither the pattern nor the plan changes inside it) and read by a plant that advances the block at once.
    Its attributes are read only.

    Attributes:
        ts: (n,) the loop times of the block's ticks [s].
        q: (n_u + 1, 3, 2) the generated pattern's states (x, v, a) per sample; u: (n_u, 2) its jerks.
        designed: (>= n_u + 1, 2) the designed ZMP at the pattern's samples.
        t_start: the time of q[0] [s]; T: the sample period [s]; h_g: h / g [s^2].
        footsteps: (n_steps, 3) the plan's footsteps (x, y, yaw) [m, rad].
        step_index: ``step_index(t)``, the plan's step at time t.
        support: ``support(t, n)``, (support polygon, fall region, phase) at t in step n, as in a
            :class:`~zmpmpc.control.controller.ReferenceSample`.

    :meth:`samples` gives the per-tick reference on arrays, equal bit for bit to the
    :class:`~zmpmpc.control.controller.ReferenceSample` of every tick.
    """

    __slots__ = ("ts", "q", "u", "designed", "t_start", "T", "h_g", "footsteps", "step_index", "support")

    def __init__(self, ts: np.ndarray, pattern: tuple[np.ndarray, np.ndarray, np.ndarray, float, float, float],
                 footsteps: np.ndarray, step_index: Callable[[float], int],
                 support: Callable[[float, int], tuple[ConvexPolygon, ConvexPolygon, str]]) -> None:
        self.ts = ts
        self.q, self.u, self.designed, self.t_start, self.T, self.h_g = pattern
        self.footsteps = footsteps
        self.step_index = step_index
        self.support = support

    def samples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(com, vel, zmp_generated, zmp_generated_rate, zmp_designed), each (n, 2), at every tick
        (:func:`constant_jerk`, :func:`designed_between` on arrays)."""
        T = self.T
        tau_all = self.ts - self.t_start
        i = np.floor(tau_all / T + 1e-9).astype(np.intp)
        np.minimum(i, self.u.shape[0] - 1, out=i)
        tau = (tau_all - i * T)[:, None]
        qi = self.q[i]
        com, vel, pg, dp = constant_jerk(qi[:, 0], qi[:, 1], qi[:, 2], self.u[i], tau, self.h_g)
        des = self.designed
        return com, vel, pg, dp, designed_between(des[i], des[i + 1], tau / T)
