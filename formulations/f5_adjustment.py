"""f5: the small adjustment QP, the decision flow of Fig. 9 as one optimisation (the readable reference).

Only the adjustment variables, with their linear effect on the next generated ZMP p_gen(k_s+1)
through the sensitivities of Section V (alpha(m), Eq. 19; beta(m, nu), Eq. 25; ``zmpmpc.sensitivity``):

    variables  d = Delta x_f^{n+1} (2,) [m, world],  nu in [0, nu_max] [samples, continuous],
               b = the beta realised by nu (scalar) [+ s >= 0, the slack of a soft area, m]
    predicted  p' = p0 + alpha(m) d + b Delta x_f^{n+1}                          Eqs. (18)/(19), (25)
    timing     b <= beta_k + (beta_{k+1} - beta_k)(nu - k), k = 0 .. nu_max - 1, b >= 0
               (``timing="pwl"``: the hypograph of the piecewise-linear interpolation of beta(m, k),
               exact at integer nu, convex where beta(m, .) is concave) or b = nu beta(m, 1) ("linear")
    cost       1/2 w_step ||d||^2 + 1/2 w_nu nu^2 + 1/2 eps_beta b^2  [+ w_area s + 1/2 eps_area s^2]
    s.t.       -half - s <= R_n' (p' - x_f^n) <= half + s     (the permissible area of Sec. VI: the sole
                                                              shrunk by 0.03 m; strategy (a) is the
                                                              freedom of p' inside it, at no cost)
               G_d d <= h_d                                   (landing area, Fig. 10 right)

p0 = p_gen(k_s+1) of the unchanged plan (Eq. 10). With nu fixed to 0 the minimiser is
d = (proj(p0) - p0) / alpha(m): Eq. (26) with the paper's "vector to the nearest point of the
permissible area" (alpha is a scalar times the identity). With d fixed to 0, b lands p' on the
boundary and ceil(nu) is the linear search of Sec. V-B. With ``F5Weights.w_area`` set, s is an
exact L1 penalty: the hard problem's solution whenever that is feasible and w_area exceeds its
largest multiplier, otherwise the change that brings p' closest to the area.

Fast form: :func:`zmpmpc.formulations.f5_adjustment.build_problem` (the same rows as a dense QP of
4 or 5 variables); the adjuster form :class:`zmpmpc.formulations.f5_adjustment.F5Formulation`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from zmpmpc.formulations.f5_adjustment import F5Formulation, F5Input, F5Weights, build_problem, f5_input, predicted
from zmpmpc.geometry import rotation as rot
from zmpmpc.landing import StepOffsetBox

if TYPE_CHECKING:  # pragma: no cover
    from numpy.typing import ArrayLike

#: the package's fast forms (re-exported for code written against the 0.1 layout) and the oracle
__all__ = ["F5Formulation", "F5Input", "F5Weights", "build_problem", "f5_input", "predicted", "solve_opti"]


def solve_opti(inp: F5Input, weights: F5Weights = F5Weights(), landing: StepOffsetBox = StepOffsetBox(),
               timing: str = "pwl") -> np.ndarray:
    """The problem of the module docstring in CasADi ``Opti`` (ipopt at tol 1e-12); returns
    x = [d_x, d_y, nu, b] (+ [s] with a soft area), the order of the fast form's variables."""
    import casadi as ca

    opti = ca.Opti()
    d = opti.variable(2)
    nu = opti.variable()
    bb = opti.variable()
    soft = weights.w_area is not None
    s = opti.variable() if soft else 0.0
    p_new = inp.p0 + inp.alpha * d + bb * inp.delta_x_next           # Eqs. (18), (25)
    R = rot(float(inp.stance[2]))
    loc = ca.mtimes(ca.DM(R.T), p_new - inp.stance[:2])
    opti.subject_to(opti.bounded(-inp.half - s, loc, inp.half + s))   # permissible area (soft: + s)
    if soft:
        opti.subject_to(s >= 0)
    Gd, hd = landing.rows(float(inp.stance[2]), inp.next_side)
    opti.subject_to(ca.mtimes(ca.DM(Gd), d) <= hd)                    # landing area
    opti.subject_to(opti.bounded(0, nu, inp.nu_max))
    opti.subject_to(bb >= 0)
    if timing == "pwl":
        for k in range(inp.nu_max):
            opti.subject_to(bb <= inp.betas[k] + (inp.betas[k + 1] - inp.betas[k]) * (nu - k))
        if inp.nu_max == 0:
            opti.subject_to(bb <= 0)
    else:
        opti.subject_to(bb == nu * (inp.betas[1] if inp.nu_max >= 1 else 0.0))
    cost = 0.5 * weights.w_step * ca.sumsqr(d) + 0.5 * weights.w_nu * nu ** 2 + 0.5 * weights.eps_beta * bb ** 2
    w_area = weights.w_area
    if w_area is not None:  # = soft
        cost += w_area * s + 0.5 * weights.eps_area * s ** 2
    opti.minimize(cost)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": 1e-12, "sb": "yes"})
    sol = opti.solve()
    x: list[ArrayLike] = [np.atleast_1d(sol.value(d)).ravel(), [sol.value(nu), sol.value(bb)]]
    if soft:
        x.append([sol.value(s)])
    return np.concatenate(x)
