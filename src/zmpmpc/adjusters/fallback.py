"""Why a QP adjuster handed a cycle to the analytic flow: one typed reason per fallback.

The values are the short labels the push tables count (``strategies_at_max`` keys
``fallback:<value>``); the detail text (solver summary, exception) goes to
``Adjustment.info["fallback_detail"]``.
"""

from __future__ import annotations

from enum import Enum


class FallbackReason(str, Enum):
    """The reason carried by ``Adjustment.fallback`` (None: the QP decided)."""

    #: the formulation could not be built from the context (a ValueError of the plan or sizes)
    BUILD_ERROR = "build error"
    #: the solver reported the QP infeasible (hard f5 beyond the landing and timing ranges)
    INFEASIBLE = "QP infeasible"
    #: the solver failed or raised
    FAILED = "QP failed"
    #: the solver claimed success but the residual check of ``solve_problem`` failed
    INACCURATE = "QP inaccurate"
    #: iteration limit
    MAX_ITER = "QP max_iter"
    #: the solver's own time limit
    TIME_LIMIT = "QP time_limit"
    #: the solve took longer than the adjuster's wall-time budget
    TIME_BUDGET = "time budget"
    #: f4 with enumerated timing: every candidate extension failed
    ENUMERATION_FAILED = "enumerated timing failed"

    @classmethod
    def of_status(cls, status: str) -> "FallbackReason":
        """The reason of a :class:`zmpmpc.qp.Solution` status that is not "solved"."""
        return {"infeasible": cls.INFEASIBLE, "inaccurate": cls.INACCURATE, "max_iter": cls.MAX_ITER,
                "time_limit": cls.TIME_LIMIT}.get(status, cls.FAILED)


__all__ = ["FallbackReason"]
