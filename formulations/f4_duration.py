"""f4: f3 plus the extension of the current step's duration (the readable references (a) and (c)).

Extending step n by tau = nu T moves the ZMP transition of Eqs. (13)-(14) from t_{n+1} to
t_{n+1} + tau (t_{n+2} kept, as Eq. (21) assumes, or every later step delayed): the reference depends
on the duration nonlinearly (piecewise linearly in tau, through the clipped ratio of Eq. 14).

(a) linearised (:func:`solve_opti`, fast form :func:`zmpmpc.formulations.f4_duration.build_problem`):

    variables    w_x, w_y, d (2), nu in [0, nu_max] [samples, continuous]
    reference    p_ref(i; d, nu) = p_ref(i) + s(i) d + nu g(i),  g(i) = p_ref(i; nu=1) - p_ref(i; 0)
                 (the exact one-sample shift: through the preview law it moves p_gen(k_s+1) by
                 nu beta(m, 1) Delta x_f^{n+1}, Eq. (25) with nu = 1, the chord of beta(m, .))
    cost         f3's + 1/2 w_nu nu^2
    constraints  f3's, placed only where the support foot does not depend on nu (samples of step n
                 before its nominal end, samples of step n+1 later than nu_max after the transition),
                 so that they hold for every nu in [0, nu_max]; 0 <= nu <= nu_max

(b) exact integer nu (:func:`zmpmpc.formulations.f4_duration.solve_enumerated`, numpy: f3 solved
    with the exact reference of each candidate extension; no Opti form needed).

(c) continuous timing (:func:`solve_nlp`): the reference of step n written as a function of tau,

        r(t; nu) = clip((t - (t_{n+1} + nu T - T_dl / 2)) / T_dl, 0, 1)                 Eq. (14)
        p_ref(t; d, nu) = (1 - r) p_l^n + r (p_l^{n+1} + d)   before step n+2's ramp      Eq. (13)

    and the rest of f3 unchanged; an NLP (ipopt) in (w, d, nu), which needs T_dl > 0 (the reference
    must be continuous in tau) and is smooth away from the kinks of the clip.
"""

from __future__ import annotations

import numpy as np

from formulations import mpc as _opti
from zmpmpc.formulations.common import MPCInput
from zmpmpc.formulations.f4_duration import (
    FLAGS, EnumeratedResult, EnumerationSettings, F4Formulation, build_problem, enumeration_candidates, shifted_table,
    solve_enumerated, timing_table, unpack,
)
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.landing import StepOffsetBox

#: the package's fast forms (re-exported for code written against the 0.1 layout) and the references
__all__ = ["FLAGS", "EnumeratedResult", "EnumerationSettings", "F4Formulation", "build_problem",
           "enumeration_candidates",
           "shifted_table", "solve_enumerated", "timing_table", "unpack", "solve_opti", "solve_nlp"]


def solve_opti(inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None,
               landing: StepOffsetBox = StepOffsetBox()) -> dict:
    """(a) in CasADi Opti (:func:`formulations.mpc.solve_opti` with d and nu)."""
    return _opti.solve_opti(inp, gains, weights=weights, blocks=blocks, landing=landing, **FLAGS)


def solve_nlp(inp: MPCInput, gains, plan, t: float, weights: MPCWeights = MPCWeights(), blocks=None,
              landing: StepOffsetBox = StepOffsetBox()) -> dict:
    """(c): the continuous-timing NLP (ipopt at tol 1e-9) of the module docstring for the cycle at ``t``
    of ``plan``. Returns :func:`formulations.mpc.solve_opti`'s dict with ``nu`` continuous."""
    import casadi as ca

    if plan.T_dl <= 0:
        raise ValueError(f"solve_nlp needs plan.T_dl > 0 (the reference must be continuous in tau), got {plan.T_dl}")
    n = plan.step_index(t)
    ts = plan.step_start_times()
    T, H, Tdl = gains.T, inp.H, plan.T_dl
    times = t + T * np.arange(H + 1)
    half = Tdl / 2
    a_anchor = plan.zmp_anchor(n, np.array([0.0]))[0]
    b_anchor = plan.zmp_anchor(n + 1, np.array([0.0]))[0]
    t_next_ramp = ts[n + 2] - half if n + 2 < len(ts) else np.inf
    affected = times < t_next_ramp - 1e-9

    def ref_builder(d, nu, axis):
        out = []
        for i in range(H + 1):
            if affected[i]:
                r = ca.fmin(ca.fmax((times[i] - (ts[n + 1] + nu * T - half)) / Tdl, 0.0), 1.0)  # Eq. (14)
                out.append((1 - r) * a_anchor[axis] + r * (b_anchor[axis] + d[axis]))        # Eq. (13)
            else:
                out.append(inp.p_ref[i, axis] + inp.s_step[i] * d[axis])
        return out

    return _opti.solve_opti(inp, gains, weights=weights, blocks=blocks, landing=landing,
                            settings=_opti.OptiSettings(tol=1e-9, ref_builder=ref_builder), **FLAGS)
