"""The 1 ms ZMP / CoM feedback of Kajita et al. (IROS 2010) as a pole placement.

    p_d = p_ref + k1 (x_ref - x) + k2 (v_ref - v) + k3 (p_ref - p)

Used by the LIPM plant's reactive layer (:mod:`zmpmpc.plants.lipm.adapter`) and by the MuJoCo HRP-2's
stabiliser (:mod:`zmpmpc.plants.hrp2.stabilizer`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from zmpmpc._validate import positive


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
