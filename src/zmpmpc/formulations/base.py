"""The one interface of the QP formulations used as adjusters: build from the cycle's context,
decode the solution into an :class:`~zmpmpc.adjusters.base.Adjustment`.

A :class:`Formulation` is configured once (weights, horizon, landing area, ...) and then, every
20 ms generation cycle that needs a decision (Sec. IV):

    posed = formulation.build(ctx)                  # the QP of this cycle + what decode needs
    sol = solve_problem(posed.problem, solver)      # any backend of zmpmpc.qp
    adj = formulation.decode(ctx, posed, sol, solver)

``build`` may cache whatever does not change between cycles (the formulation object owns its
caches); ``decode`` maps the decision variables (footstep offset d, continuous extension nu) to
the plan edit with :func:`decision_to_adjustment`. A formulation whose decision needs further
solves (f4 with enumerated timing) does them in ``decode`` with the same solver and raises
:class:`zmpmpc.qp.exceptions.SolveError` when they all fail.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from zmpmpc.adjusters.base import Adjustment, Strategy

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.adjusters.base import AdjustmentContext
    from zmpmpc.qp.problem import Problem
    from zmpmpc.qp.solution import Solution

#: |d| components below this [m] are solver noise and are zeroed (no footstep change).
ZERO_STEP_M = 1e-7
#: continuous extensions below this [samples] are zero (no extension).
ZERO_NU = 1e-6


@dataclass
class Posed:
    """One cycle's QP (``problem``) and the formulation's own data that ``decode`` needs."""

    problem: "Problem"
    data: Any = None
    info: dict[str, Any] = field(default_factory=dict)


@runtime_checkable
class Formulation(Protocol):
    """A QP formulation usable as an adjuster (f3, f4, f5, f6 implement it by subclassing it).

    Required: ``name``, :meth:`build`, :meth:`decode`. Optional, declared here with their defaults
    (a subclass inherits them and overrides what it has): :meth:`prepare` (nothing to make),
    :meth:`solve` (``solve_problem`` on the posed QP) and :meth:`build_and_solve` (None: build, then
    solve). :class:`zmpmpc.adjusters.qp.QPAdjuster` calls all six.
    """

    @property
    def name(self) -> str: ...  # read-only: a plain attribute or a property satisfies it

    def build(self, ctx: "AdjustmentContext") -> Posed: ...

    def decode(self, ctx: "AdjustmentContext", posed: Posed, solution: "Solution", solver: str) -> "Adjustment": ...

    def prepare(self, plan: Any, gains: Any, sole: Any, cycles: list[tuple[float, int]]) -> int:
        """Before a walk: make what the deciding cycles ``cycles`` ((t, n) pairs of ``plan``) will look up;
        returns how many items were made. Default: nothing (0)."""
        return 0

    def solve(self, posed: Posed, solver: str, **settings: Any) -> "Solution":
        """The solution of the posed QP with ``solver`` (a formulation may precondition its QP here).
        Default: :func:`zmpmpc.qp.solve.solve_problem` on ``posed.problem``."""
        from zmpmpc.qp.solve import solve_problem

        return solve_problem(posed.problem, solver, **settings)

    def build_and_solve(self, ctx: "AdjustmentContext", solver: str) -> "tuple[Posed, Solution] | None":
        """(Posed, Solution) of the cycle in one call where the formulation has a fused path for ``solver``;
        None: the caller calls :meth:`build`, then :meth:`solve`. Default: None."""
        return None


def overrides(obj: Any, method: str, base: type = Formulation) -> bool:
    """Whether ``obj``'s class replaces ``base``'s default ``method`` (a formulation with its own ``prepare``)."""
    return getattr(type(obj), method, None) is not getattr(base, method)


def decision_to_adjustment(ctx: "AdjustmentContext", d: np.ndarray, nu: float, p_pred: np.ndarray) -> "Adjustment":
    """The plan edit of a QP decision (d [m, world], nu [samples, continuous]).

    nu is rounded up to whole samples, ceil(nu), as the linear search of Sec. V-B does (the
    smallest extension that is at least the continuous one), and capped at N - m (an extension
    beyond the preview horizon N T is not seen by Eq. 8). |d| components below ``ZERO_STEP_M``
    are zeroed. Strategy "qp" if the plan changes, else "shift" (strategy (a) alone).
    """
    dx, dy = float(d[0]), float(d[1])
    dx, dy = (0.0 if abs(dx) < ZERO_STEP_M else dx), (0.0 if abs(dy) < ZERO_STEP_M else dy)
    nu_i = int(math.ceil(nu - ZERO_NU)) if nu > ZERO_NU else 0
    nu_i = min(nu_i, max(0, ctx.gains.N - ctx.m))
    return Adjustment(delta_next_step=np.array([dx, dy]), extension_samples=nu_i,
                      strategy=Strategy.QP if (nu_i or dx != 0.0 or dy != 0.0) else Strategy.SHIFT,
                      predicted_p_gen_next=np.asarray(p_pred, float))


def landing_area_of(ctx: "AdjustmentContext", default: Any) -> Any:
    """The landing area of the cycle: the context's (the controller's step limits) if it has one,
    else the formulation's ``default`` (a :class:`zmpmpc.landing.LandingArea`)."""
    area = getattr(ctx, "landing_area", None)
    return default if area is None else area


def landing_offsets(area: Any, stance: np.ndarray, next_xy: np.ndarray, side: str) -> np.ndarray:
    """h_d = (forward, back, outward, inward) of ``area.offset_box(stance, next_xy, side).rows``
    without building the box: (x_max - x0, x0 - x_min, lateral_max - l0, l0 - lateral_min), (x0, l0)
    the planned landing point of foot n+1 in the stance frame, l0 positive away from the stance
    foot (Fig. 10, right). ValueError as ``StepOffsetBox`` when the box is empty or not finite."""
    c, s = math.cos(float(stance[2])), math.sin(float(stance[2]))
    dx, dy = float(next_xy[0]) - float(stance[0]), float(next_xy[1]) - float(stance[1])
    sign = 1.0 if side == "left" else -1.0
    if side not in ("left", "right"):
        raise ValueError(f"swing_side must be 'left' or 'right', got {side!r}")
    x0, l0 = c * dx + s * dy, sign * (-s * dx + c * dy)
    h = (area.x_max - x0, x0 - area.x_min, area.lateral_max - l0, l0 - area.lateral_min)
    if not all(math.isfinite(v) for v in h):
        raise ValueError(f"StepOffsetBox must be finite, got {h}")
    if h[0] < -h[1] or h[2] < -h[3]:
        raise ValueError(f"StepOffsetBox must be non-empty (forward >= -back, outward >= -inward), got forward = "
                         f"{h[0]}, back = {h[1]}, outward = {h[2]}, inward = {h[3]}")
    return np.array(h)
