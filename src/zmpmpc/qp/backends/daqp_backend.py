"""DAQP, native API (``daqp.solve``), on the same arrays as qpsolvers' wrapper.

DAQP solves ``min 1/2 x'Hx + f'x  s.t.  blower <= [x; A x] <= bupper`` with the first ``ms``
rows simple bounds on x (``sense`` 0: inequality, 5: equality). As ``qpsolvers``' ``daqp``
wrapper does: the box (if any) is the ``ms = n`` simple bounds (missing sides +-1e30), then G x
<= h (lower -1e30), then A x = b; the multipliers are ``info["lam"]`` split in the same order
(qpsolvers' sign convention). Same data, same library: the same answer as ``"qpsolvers:daqp"``
without building qpsolvers' Problem and Solution (the QP adjusters' per-cycle path).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem

#: DAQP exit flags > 0 are solutions; the others (DAQP's ``exitflag``) per the DAQP docs.
EXITFLAGS = {1: "optimal", 2: "soft optimal", -1: "infeasible", -2: "cycling", -3: "unbounded",
             -4: "iteration limit", -5: "nonconvex", -6: "overdetermined initial active set"}


_FILLED: dict[tuple[int, float], np.ndarray] = {}


def _filled(m: int, value: float) -> np.ndarray:
    """A read-only array of ``m`` times ``value`` (held: the same sizes recur every cycle)."""
    a = _FILLED.get((m, value))
    if a is None:
        a = np.full(m, value)
        a.setflags(write=False)
        if len(_FILLED) > 256:
            _FILLED.clear()
        _FILLED[(m, value)] = a
    return a


def solve(problem: Problem, warm_start: WarmStart | None = None, **settings: Any) -> BackendResult:
    """One solve. The status of a failure is "failed" (as through qpsolvers, which reports any
    exitflag <= 0 as not found); DAQP's own flag is in ``solver_status``."""
    import daqp

    n, mi, me = problem.n, problem.m_in, problem.m_eq
    ms = n if problem.has_box else 0
    mtot = ms + mi + me
    P = Problem.dense_of(problem.P)
    up, low = [], []                      # [box; G x <= h; A x = b], as qpsolvers' wrapper stacks them
    if ms:
        up.append(problem.ub if problem.ub is not None else _filled(n, 1e30))
        low.append(problem.lb if problem.lb is not None else _filled(n, -1e30))
    if mi:
        assert problem.h is not None  # m_in > 0: G and h are set (Problem)
        up.append(problem.h)
        low.append(_filled(mi, -1e30))
    if me:
        assert problem.b is not None  # m_eq > 0: A and b are set (Problem)
        up.append(problem.b)
        low.append(_filled(me, -1e30))
    bupper = np.concatenate(up) if up else np.empty(0)
    blower = np.concatenate(low) if low else np.empty(0)
    A: np.ndarray | None
    if mi and me:
        G, Aeq = Problem.dense_of(problem.G), Problem.dense_of(problem.A)
        assert G is not None and Aeq is not None  # m_in, m_eq > 0: G and A are set
        A = np.vstack([G, Aeq])
    elif mi:
        A = Problem.dense_of(problem.G)
    elif me:
        A = Problem.dense_of(problem.A)
    else:
        A = np.zeros((0, n))
    sense = np.zeros(mtot, dtype=np.intc)  # C int, as qpsolvers' ctypes.c_int
    if me:
        sense[ms + mi:] = 5
    x0 = None if warm_start is None else warm_start.x
    t0 = time.perf_counter()
    try:
        x, obj, flag, info = daqp.solve(P, problem.q, A, bupper, blower, sense, primal_start=x0, **settings)
    except Exception as exc:  # solver raised: report, never return as a solution
        return BackendResult(None, None, None, None, "failed", f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)
    dt = time.perf_counter() - t0
    ok = flag > 0 and bool(np.isfinite(x).all())
    lam = np.asarray(info["lam"], float) if ok else None
    return BackendResult(x=np.asarray(x, float) if ok else None,
                         y=lam[ms + mi:] if (lam is not None and me) else None,  # lam is set iff ok
                         z=lam[ms:ms + mi] if (lam is not None and mi) else None,
                         z_box=lam[:ms] if (lam is not None and ms) else None, status="solved" if ok else "failed",
                         solver_status=f"{flag} ({EXITFLAGS.get(int(flag), 'unknown')})", solve_time_s=dt,
                         iterations=int(info.get("iterations", -1)) if isinstance(info, dict) else -1)


def available() -> list[str]:
    try:
        import daqp  # noqa: F401
    except ImportError:
        return []
    return ["daqp"]
