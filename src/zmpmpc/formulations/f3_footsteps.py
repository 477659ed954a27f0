"""f3: f2 plus the next footstep offset (x, y) as decision variables (Herdt et al. 2010 style).

A. Herdt, H. Diedam, P.-B. Wieber, D. Dimitrov, K. Mombaur, M. Diehl, "Online walking motion
generation with automatic foot step placement", Advanced Robotics 24(5-6), 2010: the foot
positions enter the ZMP MPC as variables, the ZMP constraints of the later steps move with them.

Variables: w_x, w_y (blocked du), d = delta x_f^{n+1} (2,) in the world frame.
Reference: p_ref(i; d) = p_ref(i) + s(i) d with s(i) = d p_ref(i)/d x_f^{n+1}: 0 before the
transition, the ramp r of Eqs. (13)-(14), then 1 (footsteps n+2, ... move with n+1, as Eq. 15
assumes). Cost: f2's + 1/2 w_step ||d||^2.
Constraints: f2's, with the support rectangles of footsteps n+1, ... moved by d; and the
landing area (Fig. 10 right) as 4 hard linear inequalities on R_n^T d (StepOffsetBox: local x in
[-back, forward], local y in [-inward, outward] away from the stance foot, inward = 0: no
stepping inside the neutral position). Soft/hard: the landing area is always hard (a kinematic
limit); the ZMP constraints are hard unless MPCWeights.w_slack is set (see f2). The QP adjuster
uses the soft version so that a push never makes it infeasible.

Relation to alpha: the first generated ZMP p(k_s+1) = C A q(k_s) + C B u(k_s) (Eq. 9) depends on
d through the preview law by alpha(m) (Eq. 18/19) only when u follows Eq. (8); here u(k_s) is
optimised over the horizon, so the MPC's d is not dp/alpha in general. With v fixed at 0
(du = Eq. 8) the map is p(k_s+1; d) = p0 + (Pr[0] s) d, and Pr[0] s is alpha(m) computed by f3's own
model; ``zmpmpc.validation.sensitivities.alpha_mpc_decision`` poses the analytic decision in it
(docs/qp.md, Validation). The readable Opti reference: ``formulations.f3_footsteps.solve_opti`` at the
repository's top level.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from zmpmpc.formulations import _reference
from zmpmpc.formulations import mpc
from zmpmpc.formulations.common import MPCInput
from zmpmpc.landing import StepOffsetBox
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.qp.problem import Problem

FLAGS = mpc.Flags(footstep=True, duration=False)


def build_problem(inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None,
                  landing: StepOffsetBox = StepOffsetBox(), p_ref_override=None) -> Problem:
    """Dense condensed QP of f3."""
    return mpc.build_problem(inp, gains, weights=weights, blocks=blocks, landing=landing,
                              p_ref_override=p_ref_override, **FLAGS)




def unpack(x, inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None) -> dict:
    return mpc.unpack(x, inp, gains, weights=weights, blocks=blocks, **FLAGS)


def F3Formulation(weights: MPCWeights, landing_area, **settings) -> mpc.MPCFormulation:
    """f3 as an adjuster formulation: :class:`zmpmpc.formulations.mpc.MPCFormulation` without the
    duration variable (``settings``: horizon, n_blocks, stride, nu_max, margin)."""
    return mpc.MPCFormulation(duration=False, weights=weights, landing_area=landing_area, **settings)


if not TYPE_CHECKING:  # the 0.1 name of the Opti reference (moved to the top-level formulations/; warns)
    def __getattr__(name: str):
        return _reference.moved(__name__, name, ('solve_opti',))
