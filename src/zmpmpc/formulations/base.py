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

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.adjusters.base import Adjustment, AdjustmentContext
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
    """A QP formulation usable as an adjuster (f3, f4, f5 implement it)."""

    name: str

    def build(self, ctx: "AdjustmentContext") -> Posed: ...

    def decode(self, ctx: "AdjustmentContext", posed: Posed, solution: "Solution", solver: str) -> "Adjustment": ...


def decision_to_adjustment(ctx: "AdjustmentContext", d: np.ndarray, nu: float, p_pred: np.ndarray) -> "Adjustment":
    """The plan edit of a QP decision (d [m, world], nu [samples, continuous]).

    nu is rounded up to whole samples, ceil(nu), as the linear search of Sec. V-B does (the
    smallest extension that is at least the continuous one), and capped at N - m (an extension
    beyond the preview horizon N T is not seen by Eq. 8). |d| components below ``ZERO_STEP_M``
    are zeroed. Strategy "qp" if the plan changes, else "shift" (strategy (a) alone).
    """
    from zmpmpc.adjusters.base import Adjustment

    d = np.where(np.abs(np.asarray(d, float)) < ZERO_STEP_M, 0.0, d)
    nu_i = int(math.ceil(nu - ZERO_NU)) if nu > ZERO_NU else 0
    nu_i = min(nu_i, max(0, ctx.gains.N - ctx.m))
    return Adjustment(delta_next_step=d, extension_samples=nu_i,
                      strategy="qp" if (nu_i or np.any(d != 0)) else "shift",
                      predicted_p_gen_next=np.asarray(p_pred, float))


def landing_area_of(ctx: "AdjustmentContext", default: Any) -> Any:
    """The landing area of the cycle: the context's (the controller's step limits) if it has one,
    else the formulation's ``default`` (a :class:`zmpmpc.landing.LandingArea`)."""
    area = getattr(ctx, "landing_area", None)
    return default if area is None else area
