"""f2: ZMP MPC with the generated ZMP kept in the support polygon (Wieber 2006; the readable reference).

P.-B. Wieber, "Trajectory free linear model predictive control for stable walking in the presence of
strong perturbations", Humanoids 2006: the preview problem of Eqs. (4)-(7) with the ZMP of every
sample of the horizon kept inside the support polygon as linear inequalities, re-solved from the
measured state at every cycle.

The problem (both axes in one QP: the constraints couple them for rotated feet; the full statement
with the preview law as the pre-stabilisation is :mod:`formulations.mpc`):

    variables    w_x, w_y (n_b each): the blocked correction v = E w of the preview law (Eq. 8)
    dynamics     Eqs. (4)-(6) per axis, du(i) = Eq. (8) + v(i)
    cost         1/2 sum_{i=1}^{H-1} ||p(i) - p_ref(i)||^2 + 1/2 (R2/R1) ||du||^2 + DARE tail    (Eq. 7 / (2 R1))
    constraints  -half <= R_f' (p(i) - x_f) <= half        (every ``stride``-th single-support sample
                                                            of step n or later; x_f, R_f the stance foot
                                                            of Eq. (12) there, half the sole shrunk by
                                                            the 0.03 m margin of Sec. VI)

Dual-support samples are not constrained (a relaxation: the polygon there is the hull of two soles,
and the reference ramps between the feet). Hard by default; ``MPCWeights(w_slack=...)`` makes the
constraints soft with one slack s >= 0 (cost 1/2 w_slack s^2 + w_slack_l1 s, an exact penalty for a
large w_slack_l1): a push can make the hard problem infeasible, the soft one never is.

Fast form: :func:`zmpmpc.formulations.f2_zmp_mpc.build_problem` (dense condensed); :func:`solve_opti`
below is the Opti form with the states as variables and the dynamics as equalities.
"""

from __future__ import annotations

from formulations import mpc as _opti
from zmpmpc.formulations.common import MPCInput
from zmpmpc.formulations.f2_zmp_mpc import FLAGS, build_problem, unpack
from zmpmpc.formulations.mpc import MPCWeights

#: the package's fast forms (re-exported for code written against the 0.1 layout) and the oracle
__all__ = ["FLAGS", "build_problem", "unpack", "solve_opti"]


def solve_opti(inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None) -> dict:
    """f2 in CasADi Opti (:func:`formulations.mpc.solve_opti` without d and nu)."""
    return _opti.solve_opti(inp, gains, weights=weights, blocks=blocks, **FLAGS)
