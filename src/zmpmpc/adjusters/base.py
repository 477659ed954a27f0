"""The one adjuster interface shared by the analytic, QP and "shift" (keep the plan) adjusters.

Every 20 ms the online loop (Section IV) builds an :class:`AdjustmentContext` from the
*estimated actual* state and the current plan (which already contains the changes made by
earlier generations), asks the adjuster for an :class:`Adjustment`, applies it to the plan
and regenerates. An adjuster never mutates the plan itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Protocol, runtime_checkable

import numpy as np

from zmpmpc.adjusters.fallback import FallbackReason
from zmpmpc.footsteps import FootstepPlan, Sole
from zmpmpc.generator import CoMState, PreviewGenerator
from zmpmpc.landing import LandingArea
from zmpmpc.preview import PreviewGains


class Strategy(str, Enum):
    """What decided one generation cycle: the paper's strategies (Sec. III, VI), the QP, or a fault.

    A ``str`` enum: ``Strategy.SHIFT == "shift"``, ``str(Strategy.SHIFT) == "shift"``; logs,
    CSV files and JSON carry the value. Which adjuster (configuration) made the decision is a
    separate name (:data:`zmpmpc.adjusters.ADJUSTER_NAMES`).
    """

    SHIFT = "shift"
    """(a) keep the plan: preview control from the actual state shifts p_gen inside the sole."""
    POSITION = "position"
    """(b) move the next footstep x_f^{n+1} (alpha, Eq. 19 / Eq. 26)."""
    DURATION = "duration"
    """(c) extend the current step T_n by nu samples (beta, Eq. 25)."""
    QP = "qp"
    """a QP adjuster changed the footstep and/or the timing jointly."""
    FAULT = "fault"
    """the adjuster raised or returned a change the controller rejected; the plan was kept."""

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)


@dataclass
class AdjustmentContext:
    """What an adjuster may look at in one generation cycle.

    Attributes:
        t: time of the generation start k_s T [s].
        state: estimated actual CoM state at k_s.
        plan: the current footstep plan (read only for the adjuster).
        gains: preview gains in use.
        generator: the preview generator (adjusters may regenerate to evaluate a change).
        step: index n of the current step in ``plan``.
        m: samples from k_s to the end of step n (the paper's m: the step ends m T after k_s).
        single_support_phase: fraction in [0, 1] of the current single-support phase elapsed,
            or None in a double-support step / dual-support phase.
        p_gen_next: generated reference ZMP at k_s + 1 with the unchanged plan, world frame (2,).
        sole: sole rectangle of the stance foot.
        landing_area: where the next footstep may land (Fig. 10, right), from the controller's
            step limits; None = the adjuster's own default.
        adjust_window: (start, end) fractions of the single support within which the step may be
            changed (Sec. VI: 0 and 0.8), from the controller's step limits; None = the adjuster's own.
    """

    t: float
    state: CoMState
    plan: FootstepPlan
    gains: PreviewGains
    generator: PreviewGenerator
    step: int
    m: int
    single_support_phase: float | None
    p_gen_next: np.ndarray
    sole: Sole
    landing_area: LandingArea | None = None
    adjust_window: tuple[float, float] | None = None


@dataclass
class Adjustment:
    """An adjuster's decision for one cycle.

    Attributes:
        delta_next_step: change of the next footstep x_f^{n+1}, world frame [m], shape (2,).
        extension_samples: nu >= 0, samples added to the current step duration T_n.
        strategy: which strategy decided (:class:`Strategy`; a string value is converted).
        predicted_p_gen_next: the adjuster's prediction of p_gen(k_s+1) after the change, or None.
        info: free-form diagnostics for logs (solver status, timings, ...).
        fallback: why a QP adjuster handed this cycle to the analytic flow
            (:class:`zmpmpc.adjusters.fallback.FallbackReason`), None when it decided itself.
    """

    delta_next_step: np.ndarray = field(default_factory=lambda: np.zeros(2))
    extension_samples: int = 0
    strategy: Strategy = Strategy.SHIFT
    predicted_p_gen_next: np.ndarray | None = None
    info: dict[str, Any] = field(default_factory=dict)
    fallback: FallbackReason | None = None

    def __post_init__(self) -> None:
        if type(self.strategy) is Strategy:  # already a member (Strategy(m) is m)
            return
        try:
            self.strategy = Strategy(self.strategy)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in Strategy)
            raise ValueError(f"Adjustment.strategy must be one of {allowed}, got {self.strategy!r}") from None

    @property
    def is_change(self) -> bool:
        return bool(self.extension_samples != 0 or np.any(self.delta_next_step != 0.0))


@runtime_checkable
class Adjuster(Protocol):
    """Anything with a ``name`` and ``adjust(context) -> Adjustment``."""

    name: str

    def adjust(self, context: AdjustmentContext) -> Adjustment: ...


@runtime_checkable
class PreparingAdjuster(Protocol):
    """The optional method of an :class:`Adjuster`, ``prepare`` (declared alone, so that ``isinstance`` asks
    for it only; :class:`zmpmpc.adjusters.qp.QPAdjuster` has it): before an online
    walk the pattern controller hands it the plan, the gains, the sole, the generation cycles' times [s] and
    the step limits' adjustment window, so that it can make what its deciding cycles will look up; it returns
    how many items it made. Its decisions must not depend on whether it was called
    (:meth:`zmpmpc.control.controller.PatternController.start` calls it when ``isinstance`` holds)."""

    def prepare(self, plan: FootstepPlan, gains: PreviewGains, sole: Sole, times: Any,
                adjust_window: tuple[float, float] | None = None) -> int: ...


class NoAdjustment:
    """Keep the plan: only strategy (a), the ZMP shift inside the sole that preview control does."""

    name = "shift"

    def adjust(self, context: AdjustmentContext) -> Adjustment:
        return Adjustment(strategy=Strategy.SHIFT, predicted_p_gen_next=context.p_gen_next.copy())
