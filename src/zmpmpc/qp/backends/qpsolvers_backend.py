"""Every solver qpsolvers finds installed, through ``qpsolvers.solve_problem``.

Names are ``"qpsolvers:<name>"`` for each entry of ``qpsolvers.available_solvers``. The
matrices are converted beforehand (outside the timed call) to the format the solver takes
natively (``qpsolvers.sparse_solvers`` -> CSC, otherwise dense), so the timing does not
include a conversion. Warm start: ``initvals`` (primal only; solvers that ignore it, e.g.
quadprog, daqp, clarabel, simply cold start, and qpsolvers says so in a warning we silence).
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem

#: Per-solver default accuracy settings (solvers' own keyword names), so that every solver
#: targets the residual check of solve_problem (primal 1e-6 / relative dual 1e-5).
DEFAULT_SETTINGS: dict[str, dict[str, Any]] = {
    "osqp": dict(eps_abs=1e-7, eps_rel=1e-7, polishing=True, max_iter=20000),
    "proxqp": dict(eps_abs=1e-8, eps_rel=0.0),
    "piqp": dict(eps_abs=1e-8, eps_rel=1e-9),
    "clarabel": dict(tol_gap_abs=1e-9, tol_gap_rel=1e-9, tol_feas=1e-9),
    "highs": dict(),
    "daqp": dict(),
    "quadprog": dict(),
}


def _prefer_sparse(name: str) -> bool:
    import qpsolvers

    return name in qpsolvers.sparse_solvers and name not in qpsolvers.dense_solvers


def convert(problem: Problem, name: str) -> Any:
    """The ``qpsolvers.Problem`` in the solver's native matrix format."""
    import qpsolvers

    conv = Problem.sparse_of if _prefer_sparse(name) else Problem.dense_of
    return qpsolvers.Problem(conv(problem.P), problem.q, conv(problem.G), problem.h,
                             conv(problem.A), problem.b, problem.lb, problem.ub)


def solve(problem: Problem, name: str, warm_start: WarmStart | None = None,
          converted: Any = None, **settings: Any) -> BackendResult:
    """Solve with qpsolvers' ``name`` solver. ``converted`` may carry a cached
    :func:`convert` of the same problem."""
    import qpsolvers

    qp = converted if converted is not None else convert(problem, name)
    kw = {**DEFAULT_SETTINGS.get(name, {}), **settings}
    x0 = None if warm_start is None else warm_start.x
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = qpsolvers.solve_problem(qp, solver=name, initvals=x0, **kw)
    except Exception as exc:  # solver raised: report, never return as a solution
        return BackendResult(None, None, None, None, "failed", f"{type(exc).__name__}: {exc}",
                             time.perf_counter() - t0)
    dt = time.perf_counter() - t0
    ok = bool(sol.found) and sol.x is not None and np.all(np.isfinite(sol.x))
    extras = getattr(sol, "extras", {}) or {}
    raw = extras.get("status", extras.get("info", ""))
    status = "solved" if ok else "failed"
    if not ok and raw is not None and "infeas" in str(raw).lower():
        status = "infeasible"
    vec = lambda v, m: (np.asarray(v, float) if (ok and v is not None and m and len(v) == m) else None)  # noqa: E731
    return BackendResult(x=np.asarray(sol.x, float) if ok else None, y=vec(sol.y, problem.m_eq),
                         z=vec(sol.z, problem.m_in), z_box=vec(sol.z_box, problem.n if problem.has_box else 0),
                         status=status, solver_status=str(raw) if raw != "" else ("found" if ok else "not found"),
                         solve_time_s=dt)


def available() -> list[str]:
    try:
        import qpsolvers
    except ImportError:
        return []
    return [f"qpsolvers:{s}" for s in sorted(qpsolvers.available_solvers)]
