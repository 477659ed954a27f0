"""f1: the preview law of Eq. (8) as an unconstrained finite-horizon QP over the input sequence.

Per axis, with the cart-table model of Eqs. (4)-(5) and the increments of Eq. (6), over a
horizon of H samples from k (i = 0 .. H-1)::

    variables   du(k), ..., du(k+H-1)                       (jerk increments, Eq. 6)
    dynamics    u(i) = u(i-1) + du(i),  q(i+1) = A q(i) + B u(i),  p(i) = C q(i)   (Eqs. 4-6)
    cost        J_H = sum_{i=k+1}^{k+H} R1 (p_ref(i) - p(i))^2 + sum_{i=k}^{k+H-1} R2 du(i)^2

J_H is the truncation of Eq. (7) (its first term R1 e(k)^2 is a constant). The preview
controller of Eq. (8) (Katayama et al. 1985) is the optimal solution of the *infinite*-horizon
problem when the reference is previewed N samples, i.e. treated as constant after k + N
(dp_ref(k+j) = 0 for j > N). Hence, with p_ref held at p_ref(k+N) beyond k+N, the first input
du(k) of this QP tends to Eq. (8)'s du(k) = -G_x q*(k) - sum_{j=1}^N G_p(j) dp_ref(k+j) as
H -> infinity (tests/test_formulations_mpc.py shows the error decreasing with H).

Condensed form (zmpmpc.formulations.common): p(1..H) = p_free + D du, so, divided by 2 R1::

    P = D'D + (R2/R1) I,   q = D'(p_free - p_ref).

Both axes are independent; one QP per axis (the problem here is one axis). The readable Opti form
(states as variables): ``formulations.f1_preview_qp.solve_opti`` at the repository's top level.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from zmpmpc.formulations import _reference
from zmpmpc.formulations.common import condensed
from zmpmpc.qp.problem import Problem


def reference_window(p_ref_k: np.ndarray, N: int, H: int) -> np.ndarray:
    """p_ref(k+1 .. k+H) from p_ref(k .. k+N) (N + 1 samples), held constant after k + N."""
    p = np.asarray(p_ref_k, float)
    if p.ndim != 1 or p.size < N + 1:
        raise ValueError(f"p_ref_k must hold p_ref(k .. k+N), N + 1 = {N + 1} samples, got shape {p.shape}")
    out = np.full(H, p[N])
    k = min(H, N)
    out[:k] = p[1:k + 1]
    return out


def build_problem(gains, q0: np.ndarray, u_prev: float, p_ref_k: np.ndarray, H: int) -> Problem:
    """Condensed numpy QP over du (H,) for one axis (see module docstring)."""
    Pq, pu1, D = condensed(gains.cart, H)
    p_free = Pq @ np.asarray(q0, float) + pu1 * float(u_prev)
    r0 = p_free - reference_window(p_ref_k, gains.N, H)
    rho = gains.R2 / gains.R1
    P = D.T @ D + rho * np.eye(H)
    return Problem(P=0.5 * (P + P.T), q=D.T @ r0, name=f"f1(H={H})", meta=dict(H=H, const=0.5 * float(r0 @ r0)))




def first_input(gains, q0: np.ndarray, u_prev: float, p_ref_k: np.ndarray, H: int) -> float:
    """du(k) of the unconstrained QP by a direct linear solve (P du = -q)."""
    pr = build_problem(gains, q0, u_prev, p_ref_k, H)
    return float(np.linalg.solve(pr.P, -pr.q)[0])


if not TYPE_CHECKING:  # the 0.1 name of the Opti reference (moved to the top-level formulations/; warns)
    def __getattr__(name: str):
        return _reference.moved(__name__, name, ('solve_opti',))
