"""f3: f2 plus the next footstep offset as decision variables (Herdt et al. 2010; the readable reference).

A. Herdt, H. Diedam, P.-B. Wieber, D. Dimitrov, K. Mombaur, M. Diehl, "Online walking motion
generation with automatic foot step placement", Advanced Robotics 24(5-6), 2010: the foot positions
enter the ZMP MPC as variables, the ZMP constraints of the later steps move with them.

    variables    w_x, w_y (blocked correction of Eq. 8),  d = Delta x_f^{n+1} (2,) [m, world]
    reference    p_ref(i; d) = p_ref(i) + s(i) d,  s(i) = d p_ref(i) / d x_f^{n+1}: 0 before the
                 transition, the ramp r of Eqs. (13)-(14), then 1 (footsteps n+2, ... move with n+1,
                 as Eq. (15) assumes)
    cost         f2's + 1/2 w_step ||d||^2
    constraints  f2's, the support rectangles of footsteps n+1, ... moved by d:
                     -half <= R_f' (p(i) - x_f - [f >= n+1] d) <= half
                 the landing area (Fig. 10 right) as 4 hard rows on R_n' d (``StepOffsetBox``: local x
                 in [-back, forward], local y in [-inward, outward] away from the stance foot)

The landing area is always hard (a kinematic limit); the ZMP rows are hard unless
``MPCWeights.w_slack`` is set (f2). Relation to alpha (Eqs. 18-19): with v fixed at 0 (du = Eq. 8)
p(k_s+1; d) = p0 + (Pr[0] s) d, and Pr[0] s is alpha(m) of f3's own model
(``zmpmpc.validation.sensitivities.alpha_mpc_decision``); with v free, u(k_s) is optimised over
the horizon and the MPC's d is not dp / alpha in general.

Fast form: :func:`zmpmpc.formulations.f3_footsteps.build_problem`; the adjuster form
:func:`zmpmpc.formulations.f3_footsteps.F3Formulation`; :func:`solve_opti` below is the Opti form.
"""

from __future__ import annotations

from formulations import mpc as _opti
from zmpmpc.formulations.common import MPCInput
from zmpmpc.formulations.f3_footsteps import FLAGS, F3Formulation, build_problem, unpack
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.landing import StepOffsetBox

#: the package's fast forms (re-exported for code written against the 0.1 layout) and the oracle
__all__ = ["FLAGS", "F3Formulation", "build_problem", "unpack", "solve_opti"]


def solve_opti(inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None,
               landing: StepOffsetBox = StepOffsetBox(), p_ref_override=None) -> dict:
    """f3 in CasADi Opti (:func:`formulations.mpc.solve_opti` with d, without nu)."""
    if p_ref_override is not None:
        inp = inp.with_reference(p_ref_override)
    return _opti.solve_opti(inp, gains, weights=weights, blocks=blocks, landing=landing, **FLAGS)
