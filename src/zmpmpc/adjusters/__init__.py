"""Adjusters of the future designed reference ZMP, swapped by name (Section IV's one interface).

Names:

- ``"none"`` / ``"shift"``: keep the plan (strategy (a) only, the shift of the generated ZMP
  inside the sole that preview control from the actual state makes by itself).
- ``"analytic"`` / ``"all"``: the Section VI decision flow with strategies (b) and (c).
- ``"shift+duration"``: the flow with strategy (c) only (step extension beyond l_o).
- ``"shift+position"``: the flow with strategy (b) only (moving the next footstep).
- ``"qp"``: :class:`zmpmpc.adjusters.qp.QPAdjuster`, imported only when asked for.

``get_adjuster(name, **settings)`` passes ``settings`` to the adjuster (for the analytic ones,
fields of :class:`zmpmpc.adjusters.analytic.AnalyticSettings`).
"""

from __future__ import annotations

from typing import Any

from zmpmpc.adjusters.base import Adjuster, Adjustment, AdjustmentContext, NoAdjustment

_ANALYTIC = {
    "analytic": {},
    "all": {},
    "shift+duration": {"enable_position": False},
    "shift+position": {"enable_duration": False},
}

#: Every name :func:`get_adjuster` accepts.
ADJUSTER_NAMES: tuple[str, ...] = ("none", "shift", *_ANALYTIC, "qp")


def get_adjuster(name: str, **settings: Any) -> Adjuster:
    """The adjuster called ``name`` (see module docstring), configured with ``settings``."""
    if not isinstance(name, str):
        raise ValueError(f"adjuster name must be a string, one of {', '.join(ADJUSTER_NAMES)}; got {name!r}")
    if name in ("none", "shift"):
        if settings:
            raise ValueError(f"adjuster {name!r} takes no settings, got {sorted(settings)}")
        adj = NoAdjustment()
        adj.name = name  # instance attribute: the configuration name shows in logs
        return adj
    if name in _ANALYTIC:
        from zmpmpc.adjusters.analytic import AnalyticAdjuster

        merged = {**_ANALYTIC[name], **settings}
        return AnalyticAdjuster(name=name, **merged)
    if name == "qp":
        try:
            from zmpmpc.adjusters.qp import QPAdjuster
        except ImportError as exc:
            others = ", ".join(n for n in ADJUSTER_NAMES if n != "qp")
            raise ValueError(
                f"adjuster 'qp' is not available ({exc}); install the 'qp' extra "
                f"(pip install zmpmpc[qp]) or use one of: {others}"
            ) from None
        return QPAdjuster(**settings)
    raise ValueError(f"unknown adjuster {name!r}; available: {', '.join(ADJUSTER_NAMES)}")


__all__ = [
    "ADJUSTER_NAMES",
    "Adjuster",
    "Adjustment",
    "AdjustmentContext",
    "NoAdjustment",
    "get_adjuster",
]
