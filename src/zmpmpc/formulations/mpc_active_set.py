"""A structure-exploiting solver for the full condensed f4 (no move blocking): constant Hessian block,
the preview law as the unconstrained optimum, and a primal-dual active set warm-started from the
previous cycle.

The condensed QP of :func:`zmpmpc.formulations.mpc.build_problem`,

    min 1/2 x'P x + q'x   s.t.  G x <= h,  lb <= x <= ub,     x = [v_x (k/2), v_y (k/2), b],

b = (d (2), nu, s) the border, has three properties this solver uses:

* P's leading block P_vv (k x k, the correction v of both axes) depends only on the preview gains
  and the horizon (Eq. 7 with the pre-stabilised closed loop of Eq. 8), not on the state or the
  plan: P_vv^-1 is computed once. Per cycle P^-1 follows from the 4 x 4 Schur complement of the
  border (block inversion):

      Z = P_vv^-1 P_vb,   S_b = P_bb - P_bv Z,
      P^-1 = [[P_vv^-1 + Z S_b^-1 Z',  -Z S_b^-1], [-S_b^-1 Z',  S_b^-1]]      (O(k^2) per cycle).

* The unconstrained optimum x_u = -P^-1 q is the preview law of Eq. (8) plus the best border: the
  constraints only add a correction on the few rows that are active, x = x_u - P^-1 G_A' lambda_A with
  (G_A P^-1 G_A') lambda_A = G_A x_u - h_A (the range-space KKT system of the active rows).

* From one 20 ms cycle to the next the active rows are mostly the same (the ZMP on the same sole
  edges at the same sample times): the previous active set, matched by row keys (sample time, edge,
  sign) when given, else by row index, starts the next solve.

Iteration (a primal-dual active-set method): solve the KKT system of the working set A; drop the row
with the most negative multiplier if any is < 0; else add the most violated row if any violates by
more than ``tol``; else x is the optimum (primal feasible, lambda >= 0, complementary: the KKT
conditions of the convex QP). This loop can cycle from a poor start; after ``max_iter`` changes the
solve goes to quadprog (Goldfarb-Idnani's dual method, which terminates) with the constant-block
factor (``quadprog_backend.BorderedFactor``), and its active rows start the next cycle. The caller
checks the answer with :func:`zmpmpc.qp.solve.check` like any backend's. The bounds are rows of G.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Hashable, Sequence

import numpy as np

from zmpmpc.qp.backends import BackendResult
from zmpmpc.qp.problem import Problem

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.qp.backends.quadprog_backend import BorderedFactor


class ActiveSetMPC:
    """Workspace of the solver (module docstring) for problems whose P[:k, :k] equals ``P_vv``.

    Args:
        P_vv: the constant leading block (k x k, symmetric positive definite).
        n: number of variables of the problems (k + border).
        tol: primal feasibility tolerance of the stopping test [same units as h].
        max_iter: cap on the active-set changes per solve.
    """

    def __init__(self, P_vv: np.ndarray, n: int, tol: float = 1e-9, max_iter: int = 60,
                 block_token: object = None) -> None:
        P_vv = np.asarray(P_vv, dtype=float)
        k = P_vv.shape[0]
        if P_vv.shape != (k, k) or not 0 < k <= n:
            raise ValueError(f"P_vv must be square with 0 < k <= n = {n}, got shape {P_vv.shape}")
        if not tol > 0:
            raise ValueError(f"tol must be > 0, got {tol}")
        if not (isinstance(max_iter, int) and max_iter >= 1):
            raise ValueError(f"max_iter must be an integer >= 1, got {max_iter!r}")
        L = np.linalg.cholesky(P_vv)
        Linv = np.linalg.inv(L)
        self.P_vv = P_vv.copy()
        #: a problem whose ``meta["P_vv_token"]`` is this object has P[:k, :k] = P_vv by construction (the
        #: condensed maps whose constant block the builders copy there), so the per-solve comparison of the
        #: k x k block (~0.2 ms at k = 320) is skipped for it; any other problem is compared entry by entry
        self.block_token = block_token
        self.P_vv_inv = Linv.T @ Linv
        # P_vv = blockdiag(B, B) (the two axes of the MPC share the v block, Eq. 7 per axis): P_vv^-1 y_v is
        # then B^-1 applied to the two halves, half the flops of the dense product
        hk = k // 2
        self._half_inv = None
        if k % 2 == 0 and hk and np.array_equal(P_vv[:hk, :hk], P_vv[hk:, hk:]) \
                and not np.any(P_vv[:hk, hk:]) and not np.any(P_vv[hk:, :hk]):
            Lb = np.linalg.inv(np.linalg.cholesky(P_vv[:hk, :hk]))
            self._half_inv = Lb.T @ Lb
        self.k, self.n, self.tol, self.max_iter = k, n, tol, max_iter
        self._active: list[Hashable] = []
        self._factor: BorderedFactor | None = None  # quadprog's bordered factor, built on the first fallback
        self.last_iterations = 0
        self.fallbacks = 0  # solves handed to quadprog (the loop reached max_iter)

    def reset(self) -> None:
        """Forget the previous active set (the next solve starts from the unconstrained optimum)."""
        self._active = []

    def _border(self, P: np.ndarray) -> None:
        """Z = P_vv^-1 P_vb and S_b^-1 = (P_bb - P_bv Z)^-1 of this P (module docstring)."""
        k = self.k
        self._Z: np.ndarray
        self._Sb_inv: np.ndarray
        if k == self.n:
            self._Z, self._Sb_inv = np.zeros((k, 0)), np.zeros((0, 0))
            return
        self._Z = self._vv_inv(P[:k, k:])
        self._Sb_inv = np.linalg.inv(P[k:, k:] - P[k:, :k] @ self._Z)

    def _vv_inv(self, yv: np.ndarray) -> np.ndarray:
        """P_vv^-1 yv, yv (k,) or (k, c): blockwise when P_vv = blockdiag(B, B)."""
        Bi = self._half_inv
        if Bi is None:
            return self.P_vv_inv @ yv
        hk = Bi.shape[0]
        return np.matmul(Bi, yv.reshape(2, hk, -1)).reshape(yv.shape)

    def _apply(self, y: np.ndarray) -> np.ndarray:
        """P^-1 y without forming P^-1: w = S_b^-1 (y_b - Z' y_v), P^-1 y = [P_vv^-1 y_v - Z w; w];
        y (n,) or (n, c) (c right-hand sides in one product)."""
        k = self.k
        yv, yb = y[:k], y[k:]
        w = self._Sb_inv @ (yb - self._Z.T @ yv)
        out = np.empty(y.shape)
        out[:k] = self._vv_inv(yv) - self._Z @ w
        out[k:] = w
        return out

    def solve(self, problem: Problem, keys: Sequence[Hashable] | None = None) -> BackendResult:
        """Solve ``problem`` (no equality rows; P[:k, :k] must equal ``P_vv``, checked). ``keys``:
        one hashable per row of G (e.g. (sample time, edge, sign)) to carry the active set from the
        previous solve; without them the row indices are carried. The multipliers are returned in
        qpsolvers' convention (z >= 0 for G x <= h; z_box = z_ub - z_lb)."""
        t0 = time.perf_counter()
        if problem.A is not None:
            raise ValueError("ActiveSetMPC handles inequality-constrained problems only (problem.A must be None)")
        P = Problem.dense_of(problem.P)
        assert P is not None  # P is never None (Problem)
        n, k = self.n, self.k
        trusted = self.block_token is not None and problem.meta.get("P_vv_token") is self.block_token
        if P.shape != (n, n) or not (trusted or np.array_equal(P[:k, :k], self.P_vv)):
            raise ValueError("ActiveSetMPC: problem.P[:k, :k] differs from the factored block P_vv")
        G_or_none, h_or_none = Problem.dense_of(problem.G), problem.h
        # no rows: G (0, n), h (0,) (G and h come together; neither is read then: m = 0)
        G = np.zeros((0, n)) if G_or_none is None else G_or_none
        h = np.zeros(0) if h_or_none is None else h_or_none
        m = G.shape[0]
        if keys is not None and len(keys) != m:
            raise ValueError(f"keys must hold one entry per row of G ({m}), got {len(keys)}")
        # bounds as rows: -x_i <= -lb_i, x_i <= ub_i
        b_idx, b_sgn, b_rhs = [], [], []
        for bound, sgn in ((problem.lb, -1.0), (problem.ub, 1.0)):
            if bound is not None:
                for i in np.flatnonzero(np.isfinite(bound)):
                    b_idx.append(int(i))
                    b_sgn.append(sgn)
                    b_rhs.append(sgn * float(bound[i]))
        nb = len(b_idx)
        b_idx_a, b_sgn_a, b_rhs_a = np.asarray(b_idx, int), np.asarray(b_sgn), np.asarray(b_rhs, float)
        hall = np.concatenate([h if m else np.zeros(0), b_rhs_a])
        self._border(P)
        xu = -self._apply(problem.q)

        def row(j: int) -> np.ndarray:
            if j < m:
                return G[j]
            g = np.zeros(n)
            g[b_idx[j - m]] = b_sgn[j - m]
            return g

        def residual(x: np.ndarray) -> np.ndarray:
            r = np.empty(m + nb)
            if m:
                np.subtract(G @ x, h, out=r[:m])
            if nb:
                r[m:] = b_sgn_a * x[b_idx_a] - b_rhs_a
            return r

        def key_of(j: int) -> Hashable:
            if j >= m:
                return ("bound", b_idx[j - m], b_sgn[j - m])
            return keys[j] if keys is not None else j

        A: list[int] = []
        where = dict(zip(keys, range(m))) if (keys is not None and self._active) else {}
        for key in self._active:  # the previous active rows that exist in this problem
            if isinstance(key, tuple) and key and key[0] == "bound":
                j = next((m + i for i in range(nb) if (b_idx[i], b_sgn[i]) == key[1:]), None)
            elif keys is None:
                j = key if isinstance(key, int) and key < m else None
            else:
                j = where.get(key)
            if j is not None and j not in A:
                A.append(j)
        # working set: rows GA and W = GA P^-1 (P^-1 symmetric: the rows P^-1 g_j)
        GA = [row(j) for j in A]
        W = list(self._apply(np.array(GA).T).T) if A else []
        x, lam, it, status = xu, np.zeros(0), 0, "max_iter"
        while it < self.max_iter:
            it += 1
            if A:
                Ga, Wa = np.array(GA), np.array(W)
                S = Wa @ Ga.T
                try:
                    lam = np.linalg.solve(S, Ga @ xu - hall[A])
                except np.linalg.LinAlgError:
                    A.pop(), GA.pop(), W.pop()  # a dependent row entered: drop it and continue
                    continue
                j = int(np.argmin(lam))
                if lam[j] < 0.0:
                    A.pop(j), GA.pop(j), W.pop(j)
                    continue
                x = xu - Wa.T @ lam
            else:
                x, lam = xu, np.zeros(0)
            r = residual(x)
            j = int(np.argmax(r))
            if r[j] > self.tol and j not in A:
                g = row(j)
                A.append(j)
                GA.append(g)
                W.append(self._apply(g))
                continue
            status = "solved"
            break
        if status != "solved":
            # the loop cycles (it can from a poor start; the carried active set is rarely poor): the
            # dual method of Goldfarb and Idnani (quadprog), which terminates, on the same P with the
            # constant-block factor; its active rows (|G x - h| <= 1e-9) start the next cycle
            from zmpmpc.qp.backends import quadprog_backend

            if self._factor is None:
                self._factor = quadprog_backend.BorderedFactor(self.P_vv, n)
            raw = quadprog_backend.solve_factorized(problem, self._factor)
            if raw.x is not None:
                r = residual(raw.x)
                self._active = [key_of(j) for j in np.flatnonzero(np.abs(r) <= 1e-9).tolist()]
            else:
                self._active = []
            self.last_iterations = it
            self.fallbacks += 1
            raw.solve_time_s = time.perf_counter() - t0
            raw.solver_status = f"{raw.solver_status} after {it} active-set iterations"
            return raw
        self._active = [key_of(j) for j in A]
        self.last_iterations = it
        z_all = np.zeros(m + nb)
        if A and lam.shape == (len(A),):
            z_all[A] = lam
        z_box = None
        if problem.lb is not None or problem.ub is not None:
            z_box = np.zeros(n)
            if nb:
                np.add.at(z_box, b_idx, np.asarray(b_sgn) * z_all[m:])
        return BackendResult(x=np.array(x), y=None, z=z_all[:m] if m else None, z_box=z_box, status=status,
                             solver_status=f"{status} ({it} iterations, {len(A)} active)",
                             solve_time_s=time.perf_counter() - t0, iterations=it)


def row_keys(inp, t_index: int, footstep: bool = True) -> list[tuple]:
    """Row keys of :func:`zmpmpc.formulations.mpc.build_problem`'s G for the active-set carry-over:
    per support sample (absolute sample index ``t_index + i``), edge axis r and sign, then the four
    landing rows when ``footstep``; the order of the builder's loops."""
    keys: list[tuple] = []
    for sr in inp.supports:
        for r in range(2):
            for sgn in (1, -1):
                keys.append((t_index + int(sr.i), r, sgn))
    if footstep:
        keys += [("landing", j) for j in range(4)]
    return keys
