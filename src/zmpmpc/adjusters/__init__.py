"""Adjusters of the future designed reference ZMP, swapped by name (Section IV's one interface).

Names (one per configuration; the push tables' rows use them):

- ``"shift"``: keep the plan (strategy (a) only, the shift of the generated ZMP inside the sole
  that preview control from the actual state makes by itself).
- ``"all"``: the Section VI decision flow with strategies (a), (b) and (c) (Figs. 9, 10).
- ``"shift+duration"``: the flow with strategy (c) only (step extension beyond l_o).
- ``"shift+position"``: the flow with strategy (b) only (moving the next footstep).
- ``"qp"``: :class:`zmpmpc.adjusters.qp.QPAdjuster`, imported only when asked for.
- ``"qp-2step"``: the QPAdjuster with f6 (two footsteps and their timing, ``qp.TWO_STEP_SETTINGS``).

Aliases (:data:`ALIASES`, resolved by :func:`canonical_name`; the adjuster then carries the
canonical name): ``"none"`` = ``"shift"`` (no adjustment: the paper's baseline, where only the
regeneration from the actual state acts) and ``"analytic"`` = ``"all"`` (the analytic rule as
opposed to the QP adjusters). What decided a single cycle is a :class:`Strategy`, not a name.

``get_adjuster(name, **settings)`` passes ``settings`` to the adjuster (for the analytic ones,
fields of :class:`zmpmpc.adjusters.analytic.AnalyticSettings`).
"""

from __future__ import annotations

from typing import Any

from zmpmpc.adjusters.base import Adjuster, Adjustment, AdjustmentContext, NoAdjustment, PreparingAdjuster, Strategy

_ANALYTIC = {
    "all": {},
    "shift+duration": {"enable_position": False},
    "shift+position": {"enable_duration": False},
}

#: The other words accepted for a configuration, documented once (module docstring).
ALIASES: dict[str, str] = {"none": "shift", "analytic": "all"}

#: Every canonical name :func:`get_adjuster` accepts (aliases in :data:`ALIASES`).
ADJUSTER_NAMES: tuple[str, ...] = ("shift", *_ANALYTIC, "qp", "qp-2step")


def canonical_name(name: str) -> str:
    """The canonical configuration name of ``name`` (an alias resolved; unknown names unchanged)."""
    return ALIASES.get(name, name)


def get_adjuster(name: str, **settings: Any) -> Adjuster:
    """The adjuster called ``name`` (a name of :data:`ADJUSTER_NAMES` or an alias), with ``settings``."""
    accepted = ", ".join((*ADJUSTER_NAMES, *ALIASES))
    if not isinstance(name, str):
        raise ValueError(f"adjuster name must be a string, one of {accepted}; got {name!r}")
    name = canonical_name(name)
    if name == "shift":
        if settings:
            raise ValueError(f"adjuster 'shift' takes no settings, got {sorted(settings)}")
        return NoAdjustment()
    if name in _ANALYTIC:
        from zmpmpc.adjusters.analytic import AnalyticAdjuster

        merged = {**_ANALYTIC[name], **settings}
        return AnalyticAdjuster(name=name, **merged)
    if name in ("qp", "qp-2step"):  # "qp-2step": QPAdjuster(**TWO_STEP_SETTINGS), f6
        try:
            from zmpmpc.adjusters.qp import TWO_STEP_SETTINGS, QPAdjuster
        except ImportError as exc:
            others = ", ".join(n for n in ADJUSTER_NAMES if n != "qp")
            raise ValueError(
                f"adjuster 'qp' is not available ({exc}); install the 'qp' extra "
                f"(pip install zmpmpc[qp]) or use one of: {others}"
            ) from None
        return QPAdjuster(**{**(TWO_STEP_SETTINGS if name == "qp-2step" else {}), **settings})
    raise ValueError(f"unknown adjuster {name!r}; available: {accepted}")


__all__ = [
    "ADJUSTER_NAMES",
    "ALIASES",
    "Adjuster",
    "Adjustment",
    "AdjustmentContext",
    "NoAdjustment",
    "PreparingAdjuster",
    "Strategy",
    "canonical_name",
    "get_adjuster",
]
