"""The 1 ms ZMP / CoM feedback of Kajita et al. (IROS 2010, Eq. (26)): the law and its gains by pole placement.

    p_d = p_ref + tau dp_ref/dt + k1 (x_ref - x) + k2 (v_ref - v) + k3 (p_ref - p)

(the feedforward tau dp_ref/dt of a ZMP lag tau is optional). The one statement of the law in the package:
:func:`zmp_demand` is called by the LIPM plant's reactive layer (:mod:`zmpmpc.plants.lipm.adapter`, per tick
and per 20 ms block, on floats or arrays) and by the MuJoCo HRP-2's stabiliser
(:mod:`zmpmpc.plants.hrp2.stabilizer`); the compiled LIPM block (``_kernels/lipm_block.c``) is its C mirror,
held to it bit for bit by ``tests/test_lipm_kernel.py``.

Sign convention: errors are reference minus estimate; with the default poles k1, k2 < 0, so a CoM ahead of
its reference (x > x_ref) moves the demanded ZMP forward, which decelerates it (Eq. (3): x'' = omega^2 (x - p)).
"""

from __future__ import annotations

from typing import Sequence, TypeVar

import numpy as np

from zmpmpc._validate import positive

#: a float or an array of floats (the law is elementwise; numpy's elementwise operations are IEEE's, so a block
#: computed on arrays equals the same ticks computed on floats bit for bit)
F = TypeVar("F", float, np.ndarray)


def zmp_demand(p_ref: F, x_ref: F, v_ref: F, x: F, v: F, gains: tuple[float, float, float],
               p: F | None = None, feedforward: F | None = None) -> F:
    """One axis of Kajita 2010 Eq. (26): the demanded ZMP p_d [m].

        p_d = p_ref [+ feedforward] + k1 (x_ref - x) + k2 (v_ref - v) [+ k3 (p_ref - p)]

    Args:
        p_ref, x_ref, v_ref: the reference ZMP, CoM and CoM velocity (the pattern's p_gen, c, c').
        x, v: the estimated CoM and its velocity.
        gains: (k1, k2, k3) (:func:`feedback_gains`).
        p: the measured ZMP, or None: the k3 term is left out (no ZMP measurement).
        feedforward: tau dp_ref/dt of a ZMP lag tau, or None: none.

    The sums run left to right in the order written (the float results of the plants' logs depend on it).
    """
    k1, k2, k3 = gains
    d = p_ref if feedforward is None else p_ref + feedforward
    d = d + k1 * (x_ref - x) + k2 * (v_ref - v)
    if p is not None:
        d = d + k3 * (p_ref - p)
    return d


def feedback_gains(omega: float, zmp_lag: float, poles: Sequence[float] | None = None) -> tuple[float, float, float]:
    """Gains (k1, k2, k3) of p_d = p_ref + k1 (x_ref - x) + k2 (v_ref - v) + k3 (p_ref - p).

    Error dynamics with e = state - reference: e_x'' = omega^2 (e_x - e_p) and, with a ZMP lag
    tau, tau e_p' = -k1 e_x - k2 e_v - (1 + k3) e_p. The characteristic polynomial
    s^3 + a s^2 - omega^2 (k2 / tau + 1) s - omega^2 (a + k1 / tau), a = (1 + k3) / tau, is
    matched to prod (s - pole). Without lag (tau = 0): s^2 - omega^2 k2 s - omega^2 (1 + k1).

    Args:
        omega: LIPM natural frequency sqrt(g/h) [1/s].
        zmp_lag: ZMP lag time constant [s], >= 0.
        poles: closed-loop poles (3 with lag, 2 without); default Kajita et al. 2010:
            (-13, -3.5, -4) with lag, (-3.5, -4) without.
    """
    w2 = positive("omega", omega) ** 2
    if zmp_lag > 0.0:
        P = np.poly(poles if poles is not None else (-13.0, -3.5, -4.0)).real
        if len(P) != 4:
            raise ValueError("poles must hold 3 values when zmp_lag > 0")
        a2, a1, a0 = P[1], P[2], P[3]
        k3 = a2 * zmp_lag - 1.0
        k2 = (-a1 / w2 - 1.0) * zmp_lag
        k1 = (-a0 / w2 - a2) * zmp_lag
        return float(k1), float(k2), float(k3)
    P = np.poly(poles if poles is not None else (-3.5, -4.0)).real
    if len(P) != 3:
        raise ValueError("poles must hold 2 values when zmp_lag == 0")
    k2 = -P[1] / w2
    k1 = -P[2] / w2 - 1.0
    return float(k1), float(k2), 0.0
