"""OSQP 1.x, native API, with a persistent workspace (warm start + matrix updates).

OSQP solves ``min 1/2 x'Px + q'x  s.t.  l <= M x <= u``. We stack
``M = [A; G; I]`` (equalities with l = u = b, inequalities with l = -inf, the box as rows)
so one workspace serves every :class:`~zmpmpc.qp.problem.Problem`. OSQP's multiplier y of
the stacked rows is already in qpsolvers' sign convention (P x + q + M'y = 0).

OSQP 1.x API notes (changed from 0.6): ``solve(raise_error=False)`` to avoid the pending
deprecation warning; statuses are ``osqp.SolverStatus``; ``update(Px=..., Ax=...)`` keeps the
sparsity pattern and ``P`` must be passed upper triangular.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import scipy.sparse as sp

from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem

#: Defaults chosen so that OSQP's answer passes the residual check of solve_problem.
DEFAULT_SETTINGS: dict[str, Any] = dict(verbose=False, eps_abs=1e-7, eps_rel=1e-7, polishing=True,
                                        max_iter=20000)


def _stack(problem: Problem) -> tuple[sp.csc_matrix, sp.csc_matrix, np.ndarray, np.ndarray, tuple[int, int, int]]:
    """(P upper triangle, M, l, u, (m_eq, m_in, n_box)) in OSQP's form l <= M x <= u."""
    M, l, u = problem.two_sided(include_box=True)
    P = sp.triu(sp.csc_matrix(problem.P), format="csc")
    P.sort_indices()
    return P, M, l, u, (problem.m_eq, problem.m_in, problem.n if problem.has_box else 0)


def _same_pattern(a: sp.csc_matrix, b: sp.csc_matrix) -> bool:
    return a.shape == b.shape and np.array_equal(a.indptr, b.indptr) and np.array_equal(a.indices, b.indices)


class OSQPWorkspace:
    """A persistent OSQP solver for a sequence of problems with the same structure.

    ``update(problem)`` pushes new q, l, u and (if the sparsity pattern is unchanged) new
    matrix values with ``OSQP.update``; otherwise it re-runs ``setup`` (counted in
    ``self.resetups``). ``solve(warm_start)`` warm-starts from a given (x, y) or, by default,
    from OSQP's previous iterate (OSQP's own ``warm_starting`` setting).
    """

    def __init__(self, problem: Problem, **settings: Any) -> None:
        self.settings = {**DEFAULT_SETTINGS, **settings}
        self.resetups = 0
        self._setup(problem)

    def _setup(self, problem: Problem) -> None:
        import osqp

        t0 = time.perf_counter()
        self.P, self.M, self.l, self.u, self.dims = _stack(problem)
        self.problem = problem
        self.solver = osqp.OSQP()
        self.solver.setup(self.P, problem.q, self.M, self.l, self.u, **self.settings)
        self.last_setup_time_s = time.perf_counter() - t0

    def update(self, problem: Problem) -> None:
        """Load a new problem of the same structure (re-setup if the structure differs)."""
        t0 = time.perf_counter()
        P, M, l, u, dims = _stack(problem)
        if dims != self.dims or not (_same_pattern(P, self.P) and _same_pattern(M, self.M)):
            self.resetups += 1
            self._setup(problem)
            return
        kw: dict[str, Any] = dict(q=problem.q, l=l, u=u)
        if not np.array_equal(P.data, self.P.data):
            kw["Px"] = P.data
        if not np.array_equal(M.data, self.M.data):
            kw["Ax"] = M.data
        self.solver.update(**kw)
        self.P, self.M, self.l, self.u, self.problem = P, M, l, u, problem
        self.last_setup_time_s = time.perf_counter() - t0

    def solve(self, warm_start: WarmStart | None = None) -> BackendResult:
        import osqp

        t0 = time.perf_counter()
        if warm_start is not None and warm_start.x is not None:
            y0 = warm_start.stacked_duals(*self.dims)
            if y0 is None:
                self.solver.warm_start(x=warm_start.x)
            else:
                self.solver.warm_start(x=warm_start.x, y=y0)
        res = self.solver.solve(raise_error=False)
        dt = time.perf_counter() - t0
        st = res.info.status_val
        S = osqp.SolverStatus
        status = {
            S.OSQP_SOLVED: "solved",
            S.OSQP_SOLVED_INACCURATE: "inaccurate",
            S.OSQP_PRIMAL_INFEASIBLE: "infeasible",
            S.OSQP_PRIMAL_INFEASIBLE_INACCURATE: "infeasible",
            S.OSQP_DUAL_INFEASIBLE: "infeasible",
            S.OSQP_DUAL_INFEASIBLE_INACCURATE: "infeasible",
            S.OSQP_MAX_ITER_REACHED: "max_iter",
            S.OSQP_TIME_LIMIT_REACHED: "time_limit",
        }.get(st, "failed")
        m_eq, m_in, nb = self.dims
        yy = np.array(res.y, dtype=float) if res.y is not None else None
        ok = status in ("solved", "inaccurate") and res.x is not None and np.all(np.isfinite(res.x))
        x = np.array(res.x, dtype=float) if ok else None
        y = z = zb = None
        if ok and (m_eq or m_in or nb):
            assert yy is not None  # OSQP returns the multipliers y with every solved x
            y = yy[:m_eq] if m_eq else None
            z = yy[m_eq:m_eq + m_in] if m_in else None
            zb = yy[m_eq + m_in:] if nb else None
        return BackendResult(x=x, y=y, z=z, z_box=zb, status=status, solver_status=res.info.status,
                             solve_time_s=dt + self.last_setup_time_s, setup_time_s=self.last_setup_time_s,
                             iterations=int(res.info.iter),
                             info=dict(osqp_run_time_s=res.info.run_time, resetups=self.resetups))


def solve(problem: Problem, warm_start: WarmStart | None = None, **settings: Any) -> BackendResult:
    """One-shot OSQP solve (setup + optional warm start + solve)."""
    ws = OSQPWorkspace(problem, **settings)
    res = ws.solve(warm_start=warm_start)
    return res


def available() -> list[str]:
    try:
        import osqp  # noqa: F401
    except ImportError:
        return []
    return ["osqp"]
