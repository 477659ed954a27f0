"""f1: the preview law of Eq. (8) as an unconstrained finite-horizon QP (the readable reference).

One axis, the cart-table model of Eqs. (1)-(5) discretised exactly (A, B, C: ``gains.cart``), the
state q(i) = [c, c', c''](k+i), the jerk u and its increments du (Eq. 6), over H samples from k:

    variables   du(k), ..., du(k+H-1)                     (jerk increments, Eq. 6)
                q(k), ..., q(k+H)                         (states, kept as variables here)
    dynamics    q(k) = q0,   u(k+i) = u(k+i-1) + du(k+i),   q(k+i+1) = A q(k+i) + B u(k+i)    Eqs. (4), (6)
    output      p(k+i) = C q(k+i)                                                           Eq. (5)
    cost        J_H / (2 R1) = 1/2 sum_{i=1}^{H} (p_ref(k+i) - p(k+i))^2 + 1/2 (R2/R1) sum_{i=0}^{H-1} du(k+i)^2

J_H is Eq. (7) truncated at H samples (its first term R1 e(k)^2 does not depend on du). The preview
controller of Eq. (8), du(k) = -G_x q*(k) - sum_{j=1}^{N} G_p(j) dp_ref(k+j) (Katayama et al. 1985),
is the optimum of the *infinite*-horizon problem when the reference is previewed N samples and held
after k + N; with p_ref held at p_ref(k+N) beyond k+N the first input du(k) of this QP tends to it
as H grows (tests/test_formulations_mpc.py, the error decreasing with H).

Fast form: :func:`zmpmpc.formulations.f1_preview_qp.build_problem`, the states eliminated
(p(k+1..k+H) = p_free + D du, so P = D'D + (R2/R1) I, q = D'(p_free - p_ref)). Reference:
T. Katayama, T. Ohki, T. Inoue, T. Kato, "Design of an optimal controller for a discrete-time system
subject to previewable demand", Int. J. Control 41(3), 1985; S. Kajita et al., "Biped walking pattern
generation by using preview control of zero-moment point", ICRA 2003.
"""

from __future__ import annotations

import numpy as np

from zmpmpc.formulations.f1_preview_qp import build_problem, first_input, reference_window

#: the package's fast forms (re-exported for code written against the 0.1 layout) and the oracle
__all__ = ["build_problem", "first_input", "reference_window", "solve_opti"]


def solve_opti(gains, q0: np.ndarray, u_prev: float, p_ref_k: np.ndarray, H: int) -> np.ndarray:
    """The QP of the module docstring in CasADi ``Opti`` (states as variables, ipopt at tol 1e-14);
    ``p_ref_k`` = p_ref(k .. k+N) (N + 1 samples, held after k + N). Returns du (H,)."""
    import casadi as ca

    cart = gains.cart
    A, B, C = ca.DM(cart.A), ca.DM(cart.B), ca.DM(cart.C).T
    ref = reference_window(p_ref_k, gains.N, H)
    opti = ca.Opti()
    du = opti.variable(H)
    q = opti.variable(3, H + 1)
    opti.subject_to(q[:, 0] == np.asarray(q0, float))
    J = 0
    u: float | ca.MX = float(u_prev)  # u(k+i) = u(k-1) + sum du: symbolic after the first step
    for i in range(H):
        u = u + du[i]                                                              # Eq. (6)
        opti.subject_to(q[:, i + 1] == ca.mtimes(A, q[:, i]) + B * u)              # Eq. (4)
        J += (ref[i] - ca.mtimes(C, q[:, i + 1])) ** 2 + (gains.R2 / gains.R1) * du[i] ** 2   # Eqs. (5), (7)
    opti.minimize(0.5 * J)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": 1e-14, "sb": "yes"})
    return np.asarray(opti.solve().value(du), float).reshape(-1)
