"""What a solve returns: the primal/dual point, the status and how far it is from optimal.

A :class:`Solution` whose ``found`` is False is *not* a solution: ``x`` may hold the last
iterate (or None) for diagnosis only. Callers must test ``found`` (or call
:meth:`Solution.raise_if_failed`) before using ``x``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from zmpmpc.qp.exceptions import SolveError


@dataclass(repr=False)
class Solution:
    """Result of :func:`zmpmpc.qp.solve.solve_problem`.

    Attributes:
        solver: the solver name as requested (e.g. ``"osqp"``, ``"qpsolvers:daqp"``).
        status: ``"solved"``, ``"inaccurate"`` (the solver claimed success but the residual
            check failed), ``"infeasible"``, ``"max_iter"``, ``"time_limit"`` or ``"failed"``.
        found: True only when the solver reported success *and* the residuals are within
            tolerance.
        x: primal point (n,), or None. Only meaningful if ``found``.
        y: equality multipliers (m_eq,), z: inequality multipliers (m_in,), z_box: bound
            multipliers (n,), in qpsolvers' sign convention (P x + q + G'z + A'y + z_box = 0);
            None when the backend does not return them.
        obj: objective 1/2 x'Px + q'x at x (nan if no x).
        primal_residual: max constraint violation (inf norm) at x.
        dual_residual: ||P x + q + G'z + A'y + z_box||_inf, or nan without multipliers.
        duality_gap: qpsolvers' duality gap, or nan without multipliers.
        solve_time_s: wall-clock time of the backend call (setup + solve for a cold start,
            update + solve for a warm workspace), measured with ``time.perf_counter``.
        setup_time_s: the part of it spent building the solver workspace, if known.
        iterations: solver iterations if reported, else -1.
        solver_status: the backend's own status string.
        info: extra backend diagnostics.
    """

    solver: str
    status: str
    found: bool
    x: np.ndarray | None
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    z_box: np.ndarray | None = None
    obj: float = float("nan")
    primal_residual: float = float("nan")
    dual_residual: float = float("nan")
    solve_time_s: float = float("nan")
    setup_time_s: float = float("nan")
    iterations: int = -1
    solver_status: str = ""
    info: dict[str, Any] = field(default_factory=dict)
    #: the duality gap, or a function computing it on first access (check() defers it: it is a
    #: diagnostic, not part of the ``found`` test)
    _gap: Any = field(default=float("nan"), repr=False, compare=False)

    @property
    def duality_gap(self) -> float:
        if callable(self._gap):
            self._gap = float(self._gap())
        return self._gap

    @duality_gap.setter
    def duality_gap(self, value: float) -> None:
        self._gap = value

    def defer_duality_gap(self, compute: Callable[[], float]) -> None:
        """Compute the duality gap with ``compute()`` on the first read of :attr:`duality_gap` (a diagnostic, not part
        of the ``found`` test: :func:`zmpmpc.qp.solve.check` defers it)."""
        self._gap = compute

    def __getstate__(self) -> dict:
        _ = self.duality_gap  # a pickled Solution carries the number, not the deferred function
        return dict(self.__dict__)

    def __repr__(self) -> str:
        x = "None" if self.x is None else f"({np.shape(self.x)[0]},)"
        return (f"Solution({self.solver!r}, status={self.status!r}, found={self.found}, x={x}, "
                f"obj={self.obj:.6g}, primal_res={self.primal_residual:.2g}, dual_res={self.dual_residual:.2g}, "
                f"time={1e6 * self.solve_time_s:.1f} us, iterations={self.iterations})")

    def summary(self) -> str:
        """One line: solver, status and residuals."""
        return (f"{self.solver}: status={self.status} (solver says {self.solver_status!r}), "
                f"found={self.found}, primal_res={self.primal_residual:.3g}, "
                f"dual_res={self.dual_residual:.3g}, gap={self.duality_gap:.3g}, "
                f"time={1e6 * self.solve_time_s:.1f} us")

    def raise_if_failed(self) -> "Solution":
        """Return self if ``found``, else raise :class:`SolveError`."""
        if not self.found:
            raise SolveError(self)
        return self
