"""f6: the next two footsteps and their timing on the capture point (beyond the paper; the readable reference).

The original problem, as the model states it (the LIPM, i.e. the cart-table of Eq. (1) with a ZMP
constant per step; omega = sqrt(g / h), the capture point xi = c + c' / omega of Pratt et al. 2006,
the divergent component of motion of Englsberger et al. 2011):

    xi' = omega (xi - p)   =>   xi(t + T) = p + (xi(t) - p) e^{omega T}   (p constant over T)

    variables    p_0 (2,): the ZMP on the stance foot n for the rest of step n, T_r + e_0
                 e_0 >= 0 [s]: the extension of step n (continuous, in one interval [e_a, e_b])
                 d_1 (2,): the offset of footstep n+1;  r_1 (2,): the ZMP on foot n+1 relative to it
                 d_2 (2,): the own offset of footstep n+2 (later feet move with d_1, ``move_step``)
                 e_1: the extension of step n+1 (fixed per candidate, ``E1_GRID``)
    prediction   xi_1 = p_0 + (xi_0 - p_0) e^{omega (T_r + e_0)}                  (bilinear, exponential)
                 xi_2 = u_1 + r_1 + (xi_1 - u_1 - r_1) e^{omega (T_{n+1} + e_1)},  u_1 = x_f^{n+1} + d_1
    cost         1/2 w_xi2 |xi_2 - o_2(d) - b_2|^2 + 1/2 w_xi1 |xi_1 - o_1(d) - b_1|^2
                 + 1/2 w_step (|d_1|^2 + |d_2|^2) + 1/2 w_ext (e_a + (sigma_0 - sigma_a) / (omega sigma_a))^2
                 + 1/2 w_ext e_1^2 + 1/2 eps_zmp ((sigma_0 - 1)^2 |p_0 - a_0|^2 + |r_1 - (a_1 - x_f^{n+1})|^2)
                 (sigma_0 = e^{omega (T_r + e_0)}, sigma_a its value at e_a; b_k the nominal capture-point
                 offsets of the designed reference, Eqs. 12-14, from the reference points o_k)
    constraints  R_n' (p_0 - x_f^n) in [-half, half],  R_{n+1}' r_1 in [-half, half]      (the soles)
                 G_d d_1 <= h_d (landing area from foot n),  G_d' d_2 <= h_d' (from foot n+1)  (Fig. 10 right)
                 e_a <= e_0 <= e_b;  x_f^{n+1} + d_1 inside the swing foot's reach by t_ss_end + e_a

One step left (no foot n+2): the terminal term is on xi_1 (weight w_xi2) and the variables are
p_0, e_0, d_1. The fast form, :func:`zmpmpc.formulations.f6_two_steps.build_problem`, is the exact
QP of this problem for each candidate (e_0 interval, e_1): in (z_0, sigma_0) = ((sigma_0 - 1) p_0,
e^{omega (T_r + e_0)}) xi_1 is linear and the sole box becomes the perspective cone
|e_r'(z_0 - (sigma_0 - 1) x_f^n)| <= (sigma_0 - 1) k_r (tests/test_f6_two_steps.py holds the two
equal). References: J. Pratt, J. Carff, S. Drakunov, A. Goswami, "Capture point: a step toward
humanoid push recovery", Humanoids 2006; J. Englsberger, C. Ott, M. Roa, A. Albu-Schaeffer,
G. Hirzinger, "Bipedal walking control based on capture point dynamics", IROS 2011.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from zmpmpc.formulations.f6_two_steps import (
    E0_EDGES, E1_GRID, TAIL_S, F6Formulation, F6Input, F6Weights, SwingReplica, build_problem, candidates, cost,
    e0_intervals, e1_candidates, f6_input, reference_capture_point, rollout, unpack,
)
from zmpmpc.geometry import rotation as rot

#: the package's fast forms (re-exported for code written against the 0.1 layout) and the oracle
__all__ = ["E0_EDGES", "E1_GRID", "TAIL_S", "F6Formulation", "F6Input", "F6Weights", "SwingReplica", "build_problem",
           "candidates", "cost", "e0_intervals", "e1_candidates", "f6_input", "reference_capture_point", "rollout",
           "unpack", "solve_opti"]


def solve_opti(inp: F6Input, e1: float = 0.0, weights: F6Weights = F6Weights(),
               e0_range: tuple[float, float] | None = None) -> dict[str, Any]:
    """The original problem of the module docstring in CasADi ``Opti`` (ipopt at tol 1e-12): p_0 and e_0
    as they are (bilinear and exponential), e_1 fixed, e_0 in ``e0_range`` (default [0, e_max]) with the
    swing reach of its lower edge (``inp.reach``). Returns the dict of
    :func:`zmpmpc.formulations.f6_two_steps.unpack` plus ``cost``."""
    import casadi as ca

    e0a, e0b = (0.0, inp.e_max) if e0_range is None else e0_range
    w = weights
    om = inp.omega
    opti = ca.Opti()
    p0, e0, d1 = opti.variable(2), opti.variable(), opti.variable(2)
    s0n = math.exp(om * inp.T_r)
    s0 = s0n * ca.exp(om * e0)
    xi1 = p0 + (inp.xi0 - p0) * s0
    u1 = inp.x1[:2] + d1
    R0 = rot(float(inp.stance[2]))
    opti.subject_to(opti.bounded(-inp.half, ca.mtimes(ca.DM(R0.T), p0 - inp.stance[:2]), inp.half))
    opti.subject_to(opti.bounded(e0a, e0, e0b))
    if e0a in inp.reach:
        lo, hi = inp.reach[e0a]
        opti.subject_to(opti.bounded(lo, u1, hi))
    G1, h1 = inp.box1.rows(float(inp.stance[2]), inp.side1)
    opti.subject_to(ca.mtimes(ca.DM(G1), d1) <= h1)
    sa = s0n * math.exp(om * e0a)
    J = 0.5 * w.w_step * ca.sumsqr(d1) + 0.5 * w.w_ext * (e0a + (s0 - sa) / (om * sa)) ** 2
    J += 0.5 * w.eps_zmp * (s0 - 1) ** 2 * ca.sumsqr(p0 - inp.a0)
    assert inp.base1 is not None  # f6_input sets it
    r1 = d2 = None
    if inp.two_steps:
        assert inp.T1 is not None and inp.box2 is not None and inp.base2 is not None  # f6_input sets the n+2 fields
        r1, d2 = opti.variable(2), opti.variable(2)
        s1 = math.exp(om * (inp.T1 + e1))
        p1 = u1 + r1
        xi2 = p1 + (xi1 - p1) * s1
        R1 = rot(float(inp.x1[2]))
        opti.subject_to(opti.bounded(-inp.half, ca.mtimes(ca.DM(R1.T), r1), inp.half))
        G2, h2 = inp.box2.rows(float(inp.x1[2]), inp.side2)
        opti.subject_to(ca.mtimes(ca.DM(G2), d2) <= h2)
        ref2 = inp.base2 + d1 + inp.k2 * d2
        J += 0.5 * w.w_xi2 * ca.sumsqr(xi2 - ref2 - inp.b2)
        J += 0.5 * w.w_xi1 * ca.sumsqr(xi1 - (inp.base1 + inp.k1 * d1) - inp.b1)
        J += 0.5 * w.w_step * ca.sumsqr(d2) + 0.5 * w.w_ext * e1 ** 2
        J += 0.5 * w.eps_zmp * ca.sumsqr(r1 - (inp.a1 - inp.x1[:2]))
        opti.set_initial(r1, inp.a1 - inp.x1[:2])
    else:
        J += 0.5 * w.w_xi2 * ca.sumsqr(xi1 - (inp.base1 + inp.k1 * d1) - inp.b1)
    opti.set_initial(p0, inp.a0)
    opti.set_initial(e0, e0a)
    opti.minimize(J)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "tol": 1e-12, "sb": "yes"})
    sol = opti.solve()
    out = dict(p0=np.atleast_1d(sol.value(p0)).ravel(), e0=float(sol.value(e0)),
               d1=np.atleast_1d(sol.value(d1)).ravel(),
               xi1=np.atleast_1d(sol.value(xi1)).ravel(), e1=float(e1), cost=float(sol.value(J)))
    if inp.two_steps:
        assert r1 is not None and d2 is not None  # the step n+2 variables exist with two steps
        out.update(r1=np.atleast_1d(sol.value(r1)).ravel(), d2=np.atleast_1d(sol.value(d2)).ravel(),
                   xi2=np.atleast_1d(sol.value(xi2)).ravel())
    return out
