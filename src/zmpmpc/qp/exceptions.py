"""Typed errors of the QP layer (after ``qpsolvers/exceptions.py``).

``QPError`` is the base. The input errors are also ``ValueError`` (bad argument), the solve
errors also ``RuntimeError``, so code written against the built-in types keeps working.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.qp.solution import Solution


class QPError(Exception):
    """Base class of every error raised by :mod:`zmpmpc.qp`."""


class ParamError(QPError, ValueError):
    """A solve parameter is out of range (tolerances, warm start of the wrong size, ...)."""


class ProblemError(QPError, ValueError):
    """The problem is malformed (not a :class:`~zmpmpc.qp.Problem`, wrong shapes, NaN, P not symmetric)."""


class SolverNotFound(QPError, ValueError):
    """The requested solver is unknown or not installed; ``installed`` lists what its family has."""

    def __init__(self, solver: object, installed: list[str]) -> None:
        self.solver = solver
        self.installed = list(installed)
        super().__init__(f"solver {solver!r} is not installed or unknown; installed solvers: "
                         f"{', '.join(installed) or 'none'} (of its family; zmpmpc.qp.available_solvers() lists all)")


class SolveError(QPError, RuntimeError):
    """A QP solve failed or was inaccurate; carries the :class:`Solution` for diagnosis."""

    def __init__(self, solution: "Solution") -> None:
        self.solution = solution
        super().__init__(solution.summary())


__all__ = ["ParamError", "ProblemError", "QPError", "SolveError", "SolverNotFound"]
