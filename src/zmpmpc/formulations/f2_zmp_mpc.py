"""f2: ZMP MPC with the generated ZMP constrained to the support polygon (Wieber 2006 style).

P.-B. Wieber, "Trajectory free linear model predictive control for stable walking in the
presence of strong perturbations", Humanoids 2006: the preview problem of Eqs. (4)-(7) with
the ZMP kept inside the support polygon over the horizon as linear inequalities.

Variables: w_x, w_y (n_b each): blocked jerk increments du = E w (E = I without blocking),
both axes in one QP (the constraints couple them for rotated feet).
Cost (Eq. 7 / (2 R1)): 1/2 sum_{i=1}^{H} ||p(k_s+i) - p_ref(k_s+i)||^2 + 1/2 (R2/R1) ||du||^2.
Constraints, for each constrained sample i (every ``stride``-th sample in a single-support
phase of step n or later): -half <= R_f^T (p(k_s+i) - x_f) <= half, with x_f, R_f the stance
foot of Eq. (12) at that time and half the sole half-extents shrunk by the 0.03 m margin of
Sec. VI. Dual-support samples are not constrained (the polygon there is the convex hull of
two soles; leaving them out is a relaxation that costs nothing in the cases we run, since the
reference ramps between the feet). Hard by default; ``MPCWeights(w_slack=...)`` makes them
soft with one slack s >= 0 (cost 1/2 w_slack s^2 + w_slack_l1 s, an exact penalty for large
w_slack_l1): a push can make the hard version infeasible, the soft one never is.

Fast form: dense condensed QP (zmpmpc.formulations.mpc.build_problem). The readable reference, CasADi
Opti with the states as variables and the dynamics as equality constraints, is
``formulations.f2_zmp_mpc.solve_opti`` at the repository's top level (``formulations.mpc``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from zmpmpc.formulations import _reference
from zmpmpc.formulations import mpc
from zmpmpc.formulations.common import MPCInput
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.qp.problem import Problem

FLAGS = mpc.Flags(footstep=False, duration=False)


def build_problem(inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None) -> Problem:
    """Dense condensed QP of f2."""
    return mpc.build_problem(inp, gains, weights=weights, blocks=blocks, **FLAGS)




def unpack(x, inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None) -> dict:
    return mpc.unpack(x, inp, gains, weights=weights, blocks=blocks, **FLAGS)


if not TYPE_CHECKING:  # the 0.1 name of the Opti reference (moved to the top-level formulations/; warns)
    def __getattr__(name: str):
        return _reference.moved(__name__, name, ('solve_opti',))
