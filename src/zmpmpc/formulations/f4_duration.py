"""f4: f3 plus the extension of the current step's duration (nu samples).

The duration enters the designed reference nonlinearly: extending step n by tau = nu T moves the
ZMP transition of Eqs. (13)-(14) from t_{n+1} to t_{n+1} + tau (t_{n+2} kept, as Eq. (21)
assumes). Three treatments:

(a) linearised, inside the QP (``build_problem``): p_ref(i; nu) ~ p_ref(i; 0) + nu g(i) with
    g(i) = p_ref(i; nu=1) - p_ref(i; 0), the exact one-sample shift. Through the preview law this
    moves p_gen(k_s+1) by nu beta(m, 1) Delta x_f^{n+1} (Eq. 25 with nu = 1: exact at nu = 1, the
    tangent-like chord of beta(m, .) otherwise), i.e. the linearisation consistent with beta.
    Variables: w_x, w_y, d (2), nu in [0, nu_max]; cost f3's + 1/2 w_nu nu^2. ZMP constraints are
    placed only where the support foot does not depend on nu (samples of step n before its
    nominal end, samples of step n+1 later than nu_max samples after the transition), so they are
    exact for every nu in [0, nu_max].
(b) exact discrete answer (``solve_enumerated``): for every integer nu in [0, nu_max] the
    reference of the extended plan is computed exactly and f3 is solved with it (same matrices
    P, G; only q and h change), in one batch through one persistent OSQP workspace (or any
    solver, warm-started from the previous nu); the nu with the least total cost
    (QP objective + its constant + 1/2 w_nu nu^2) wins.
(c) reference answer (``formulations.f4_duration.solve_nlp`` at the repository's top level, beside
    the Opti form of (a), ``solve_opti``): a CasADi NLP (ipopt) with continuous tau, the ramp of Eq.
    (13) written with the clipped ratio r of Eq. (14) as a function of tau (needs T_dl > 0;
    the reference is piecewise linear in tau, which ipopt handles away from the kinks).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

import math
from dataclasses import dataclass

import numpy as np

from zmpmpc.formulations import _reference
from zmpmpc.formulations import mpc
from zmpmpc.formulations.common import MPCInput
from zmpmpc.landing import StepOffsetBox
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.qp.problem import Problem

FLAGS = mpc.Flags(footstep=True, duration=True)


def enumeration_candidates(nu: float, nu_max: int) -> list[int]:
    """The small batch of integer extensions (b) tries around the linearised answer ``nu`` of (a):
    0, ceil(nu), 1.5, 2 and 3 times it (the chord of beta underestimates large extensions, beta(m, .)
    being concave), inside [0, nu_max]."""
    c = math.ceil(nu - 1e-6)
    return sorted({min(int(nu_max), max(0, round(f * c))) for f in (0.0, 1.0, 1.5, 2.0, 3.0)})


def F4Formulation(weights: MPCWeights, landing_area, timing: str = "linear", **settings) -> mpc.MPCFormulation:
    """f4 as an adjuster formulation: :class:`zmpmpc.formulations.mpc.MPCFormulation` with the
    duration variable; ``timing`` "linear" (a) or "enumerated" ((a) proposes nu, (b) decides);
    ``settings``: horizon, n_blocks, stride, nu_max, margin, delay_following."""
    return mpc.MPCFormulation(duration=True, weights=weights, landing_area=landing_area, timing=timing, **settings)


def build_problem(inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None,
                  landing: StepOffsetBox = StepOffsetBox()) -> Problem:
    """(a): the linearised QP (dense condensed)."""
    return mpc.build_problem(inp, gains, weights=weights, blocks=blocks, landing=landing, **FLAGS)




def unpack(x, inp: MPCInput, gains, weights: MPCWeights = MPCWeights(), blocks=None) -> dict:
    return mpc.unpack(x, inp, gains, weights=weights, blocks=blocks, **FLAGS)


def timing_table(plan, t: float, gains, H: int, nu_max: int, shift_following: bool = False,
                 candidates=None) -> np.ndarray:
    """(nu_max + 1, H + 1, 2): the exact designed reference p_ref(k_s + i) for each extension nu
    (``FootstepPlan.extend_step(n, nu T, shift_following)``; False keeps t_{n+2} as Eq. 21
    assumes, True delays every later step). ``candidates`` (integers): one row per candidate nu
    instead of every nu in [0, nu_max]."""
    n = plan.step_index(t)
    times = t + gains.T * np.arange(H + 1)
    cand = range(nu_max + 1) if candidates is None else [int(c) for c in candidates]
    out = np.empty((len(cand), H + 1, 2))
    for j, nu in enumerate(cand):
        p = plan.copy()
        if nu:
            p.extend_step(n, nu * gains.T, shift_following=bool(shift_following))
        out[j] = p.reference_zmp(times)
    return out


def shifted_table(p_ref: np.ndarray, candidates) -> np.ndarray:
    """(len(candidates), H + 1, 2): :func:`timing_table` with ``shift_following=True`` for a cycle in
    the single support of step n before its transition ramp (p_ref(k_s) = the anchor of step n):
    extending step n by nu T and delaying every later step is the reference delayed by nu samples,
    p_ref(i; nu) = p_ref(max(i - nu, 0)) (the samples before the delayed ramp hold step n's anchor).
    Equal to the plan-copy table up to rounding (a test compares them)."""
    H1 = p_ref.shape[0]
    i = np.arange(H1)
    return np.stack([p_ref[np.maximum(i - int(nu), 0)] for nu in candidates])


@dataclass
class EnumeratedResult:
    nu: int
    d: np.ndarray
    total_costs: np.ndarray   # (nu_max + 1,), inf where the QP failed
    solutions: list           # Solution per nu
    x: np.ndarray
    solve_time_s: float       # sum of the backend times of the batch


@dataclass(frozen=True)
class EnumerationSettings:
    """How (b) builds the f3 QP of each candidate (one parameter object for :func:`solve_enumerated`).

    Attributes:
        weights: the cost weights (:class:`zmpmpc.formulations.mpc.MPCWeights`; ``w_nu`` also prices each
            candidate's extension, 1/2 w_nu nu^2).
        blocks: the move blocking of v (block lengths summing to H), None for none.
        landing: the offset box of footstep n+1 (:class:`zmpmpc.landing.StepOffsetBox`).
        build: the f3 builder, called as ``build(inp, gains, footstep=True, duration=False, weights=, blocks=,
            landing=)`` (default :func:`zmpmpc.formulations.mpc.build_problem`; the QP adjuster passes its cached
            one)."""

    weights: MPCWeights = MPCWeights()
    blocks: tuple[int, ...] | None = None
    landing: StepOffsetBox = StepOffsetBox()
    build: Callable[..., Problem] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.weights, MPCWeights):
            raise ValueError(f"EnumerationSettings.weights must be an MPCWeights, got {self.weights!r}")
        if self.blocks is not None:
            object.__setattr__(self, "blocks", tuple(int(b) for b in self.blocks))
            if any(b < 1 for b in self.blocks):
                raise ValueError(f"EnumerationSettings.blocks must be positive block lengths, got {self.blocks!r}")
        if not isinstance(self.landing, StepOffsetBox):
            raise ValueError(f"EnumerationSettings.landing must be a StepOffsetBox, got {self.landing!r}")
        if self.build is not None and not callable(self.build):
            raise ValueError(f"EnumerationSettings.build must be callable or None, got {self.build!r}")


def solve_enumerated(inp: MPCInput, gains, table: np.ndarray, solver: str = "osqp", *legacy: Any,
                     settings: EnumerationSettings | None = None, candidates=None,
                     **legacy_kw: Any) -> EnumeratedResult:
    """(b): solve f3 with the exact reference for each integer nu (warm-started batch), each QP built as
    ``settings`` says (:class:`EnumerationSettings`, default its defaults).
    ``candidates``: the nu of each row of ``table`` (default 0, 1, ..., len(table) - 1).

    The 0.1 form, ``weights``, ``blocks``, ``landing`` and ``build`` as keywords or by position after ``solver``,
    still works and warns (deprecated in 0.2)."""
    if legacy or legacy_kw:
        from zmpmpc._deprecated import legacy_arguments

        old = legacy_arguments("solve_enumerated", ("weights", "blocks", "landing", "candidates", "build"), legacy,
                               legacy_kw, "solve_enumerated(..., settings=EnumerationSettings(...))")
        candidates = old.pop("candidates", candidates)
        if old:
            if settings is not None:
                raise ValueError(f"solve_enumerated: give settings= or the deprecated {', '.join(old)}, not both")
            settings = EnumerationSettings(**old)
    cfg = EnumerationSettings() if settings is None else settings
    weights, blocks, landing = cfg.weights, cfg.blocks, cfg.landing
    build = cfg.build or mpc.build_problem
    from zmpmpc.qp import SolveError, solve_problem
    from zmpmpc.qp.backends.osqp_backend import OSQPWorkspace
    from zmpmpc.qp.solve import check

    cand = list(range(table.shape[0])) if candidates is None else [int(c) for c in candidates]
    if len(cand) != table.shape[0]:
        raise ValueError(f"{len(cand)} candidates for {table.shape[0]} table rows")
    sols, cost_list, total_t = [], [], 0.0
    ws = None
    prev = None
    for j, nu in enumerate(cand):
        pr = build(inp.with_reference(table[j]), gains, footstep=True, duration=False, weights=weights, blocks=blocks,
                   landing=landing)
        if solver == "osqp":
            if ws is None:
                ws = OSQPWorkspace(pr)
            else:
                ws.update(pr)
            sol = check(pr, ws.solve(), "osqp")
        else:
            sol = solve_problem(pr, solver, warm_start=prev)
        total_t += sol.solve_time_s
        sols.append(sol)
        cost_list.append(sol.obj + pr.meta["const"] + 0.5 * weights.w_nu * nu ** 2 if sol.found else np.inf)
        prev = sol if sol.found else None
    costs = np.array(cost_list)
    best = int(np.argmin(costs))
    if not np.isfinite(costs[best]):
        raise SolveError(sols[0])  # every candidate failed; the first one's summary for diagnosis
    x = sols[best].x
    assert x is not None  # a finite cost is a found solution's, which has x
    nb = (len(x) - 2 - (weights.w_slack is not None)) // 2
    d = x[2 * nb:2 * nb + 2].copy()
    return EnumeratedResult(nu=cand[best], d=d, total_costs=costs, solutions=sols, x=x, solve_time_s=total_t)


if not TYPE_CHECKING:  # the 0.1 name of the Opti reference (moved to the top-level formulations/; warns)
    def __getattr__(name: str):
        return _reference.moved(__name__, name, ('solve_opti', 'solve_nlp'))
