"""quadprog (Goldfarb-Idnani dual active set), native API, on the same arrays as qpsolvers' wrapper.

quadprog solves ``min 1/2 x'Gx - a'x  s.t.  C'x >= b`` (the first ``meq`` equalities). As
``qpsolvers``' ``quadprog`` wrapper does: the box becomes the rows -I x <= -lb, I x <= ub appended
to G x <= h (every entry, infinite ones included), equalities first, and the multipliers are
split back (z_box = z_ub - z_lb). Same data, same library: the same answer as
``"qpsolvers:quadprog"`` without building qpsolvers' Problem and Solution.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem


def solve(problem: Problem, warm_start: WarmStart | None = None, **settings: Any) -> BackendResult:
    """One solve (quadprog has no warm start). quadprog's "no solution" ValueError is reported as
    "failed" (as through qpsolvers); its text is in ``solver_status``."""
    from quadprog import solve_qp

    n = problem.n
    G = Problem.dense_of(problem.G)
    h = problem.h
    if problem.lb is not None or problem.ub is not None:
        blocks = [] if G is None else [G]
        rhs = [] if h is None else [h]
        if problem.lb is not None:
            blocks.append(-np.eye(n))
            rhs.append(-problem.lb)
        if problem.ub is not None:
            blocks.append(np.eye(n))
            rhs.append(problem.ub)
        G, h = np.vstack(blocks), np.concatenate(rhs)
    A = Problem.dense_of(problem.A)
    meq = 0 if A is None else A.shape[0]
    if A is not None and G is not None:
        C, b = -np.vstack([A, G]).T, -np.concatenate([problem.b, h])
    elif A is not None:
        C, b = -A.T, -problem.b
    elif G is not None:
        C, b = -G.T, -h
    else:
        C, b = None, None
    P = Problem.dense_of(problem.P)
    t0 = time.perf_counter()
    try:
        x, obj, xu, iters, y, iact = solve_qp(P, -problem.q, C, b, meq, **settings)
    except ValueError as exc:
        return BackendResult(None, None, None, None, "failed", f"ValueError: {exc}", time.perf_counter() - t0)
    dt = time.perf_counter() - t0
    y = np.asarray(y, float)
    z_all = y[meq:]
    z_box = None
    n_lb = n if problem.lb is not None else 0
    n_ub = n if problem.ub is not None else 0
    if n_lb and n_ub:
        z_box = z_all[-n_ub:] - z_all[-(n_lb + n_ub):-n_ub]
    elif n_ub:
        z_box = z_all[-n_ub:]
    elif n_lb:
        z_box = -z_all[-n_lb:]
    z = z_all[:z_all.shape[0] - n_lb - n_ub]
    return BackendResult(x=np.asarray(x, float), y=y[:meq] if meq else None, z=z if problem.m_in else None,
                         z_box=z_box, status="solved", solver_status="solved", solve_time_s=dt,
                         iterations=int(iters[0]) if np.ndim(iters) else int(iters))


def available() -> list[str]:
    try:
        import quadprog  # noqa: F401
    except ImportError:
        return []
    return ["quadprog"]
