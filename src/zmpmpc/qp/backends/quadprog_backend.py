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
        assert problem.b is not None and h is not None  # A comes with b, G with h (Problem, or stacked above)
        C, b = -np.vstack([A, G]).T, -np.concatenate([problem.b, h])
    elif A is not None:
        assert problem.b is not None  # A and b come together (Problem)
        C, b = -A.T, -problem.b
    elif G is not None:
        assert h is not None  # G and h come together (Problem, or stacked above)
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


class BorderedFactor:
    """R^-1 of P = R'R (R upper triangular) for Hessians whose leading block P11 (k x k) is the same
    every solve: R11^-1 is computed once; per solve only the border is (block Cholesky)

        R = [[R11, R12], [0, R22]],  R12 = R11^-T P12,  R22 = chol(P22 - R12'R12),
        R^-1 = [[R11^-1, -R11^-1 R12 R22^-1], [0, R22^-1]],

    O(k^2 (n - k)) instead of O(n^3). quadprog takes R^-1 with ``factorized=True`` and skips its own
    Cholesky (the f4 MPC without blocking: P11 = the v block, constant per (gains, H), 4 border rows)."""

    def __init__(self, P11: np.ndarray, n: int) -> None:
        k = P11.shape[0]
        R11 = np.linalg.cholesky(P11).T
        self.k, self.n = k, n
        self.R11inv = np.triu(np.linalg.inv(R11))
        self.P11 = np.array(P11, float)
        self.buf = np.zeros((n, n))
        self.buf[:k, :k] = self.R11inv

    def rinv(self, P: np.ndarray) -> np.ndarray:
        k = self.k
        R12 = self.R11inv.T @ P[:k, k:]
        R22inv = np.linalg.inv(np.linalg.cholesky(P[k:, k:] - R12.T @ R12).T)
        self.buf[:k, k:] = -self.R11inv @ (R12 @ R22inv)
        self.buf[k:, k:] = R22inv
        return self.buf


def solve_factorized(problem: Problem, factor: BorderedFactor) -> BackendResult:
    """:func:`solve` with quadprog's Cholesky replaced by ``factor`` (whose P11 must equal
    ``problem.P[:k, :k]``; checked). Only the finite bounds become rows (the others are void)."""
    from quadprog import solve_qp

    t0 = time.perf_counter()
    P = Problem.dense_of(problem.P)
    assert P is not None  # P is never None (Problem)
    k = factor.k
    if P.shape[0] != factor.n or not np.array_equal(P[:k, :k], factor.P11):
        raise ValueError("solve_factorized: problem.P[:k, :k] differs from the factored block")
    n = problem.n
    G, h = Problem.dense_of(problem.G), problem.h
    rows, rhs = ([G] if G is not None else []), ([h] if h is not None else [])
    for bound, sign in ((problem.lb, -1.0), (problem.ub, 1.0)):
        if bound is not None:
            fin = np.flatnonzero(np.isfinite(bound))
            if fin.size:
                B = np.zeros((fin.size, n))
                B[np.arange(fin.size), fin] = sign
                rows.append(B)
                rhs.append(sign * bound[fin])
    A = Problem.dense_of(problem.A)
    meq = 0 if A is None else A.shape[0]
    if A is not None:
        assert problem.b is not None  # A and b come together (Problem)
        rows.insert(0, A)
        rhs.insert(0, problem.b)
    C = -np.vstack(rows).T if rows else None
    b = -np.concatenate(rhs) if rhs else None
    Rinv = factor.rinv(P)
    try:
        x, obj, xu, iters, y, iact = solve_qp(Rinv, -problem.q, C, b, meq, factorized=True)
    except ValueError as exc:
        return BackendResult(None, None, None, None, "failed", f"ValueError: {exc}", time.perf_counter() - t0)
    return BackendResult(x=np.asarray(x, float), y=None, z=None, z_box=None, status="solved",
                         solver_status="solved (factorized)", solve_time_s=time.perf_counter() - t0,
                         iterations=int(iters[0]) if np.ndim(iters) else int(iters))
