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

Rows of the condensed maps (the dual-space loop, used when the solver holds the condensed maps as its
``block_token`` and the problem carries them with ``meta["zmp_rows"]``, as both builders of
:mod:`zmpmpc.formulations.mpc` / :mod:`zmpmpc.formulations.mpc_phase` set it). The ZMP row j of G is
+-R_f[:, r] . p(i_j) (the support constraint of ``mpc.build_problem``), and p(i) depends on v only through the
constant map PvE (the pre-stabilised closed loop of Eq. 8, ``common.closed_loop``): its v part is
e_j (x) PvE[i_j], e_j = +-R_f[:, r] (2,). With P_vv = blockdiag(B, B) the KKT matrix of any two rows is

    K_jl = g_j P^-1 g_l' = (e_j . e_l) K_pp[i_j, i_l] + U_j S_b^-1 U_l',   K_pp = PvE B^-1 PvE' (once),
    U = G_v Z - G_b   (block inversion of P above; the landing rows and bounds have no v part),

and x = x_u - P^-1 G_A' lambda has the residual r = (G x_u - h) - K[:, A] lambda. So the loop never forms
a row's P^-1 g_j: a row entering costs one column K[:, j] (O(m)), an iteration a |A| x |A| solve and an
O(m |A|) product, and x is formed once at the end, y_v = PvE' (lambda e), P_vv^-1 y_v = (PvE B^-1)' (lambda e).
Same iterates as the row-by-row loop in exact arithmetic; the answers agree to rounding (tests/test_qp_full_f4.py).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any, Hashable, Sequence

import numpy as np
from scipy.linalg.lapack import dgesv as _dgesv

from zmpmpc._ckernel import address
from zmpmpc.qp.backends import BackendResult
from zmpmpc.qp.problem import Problem

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.qp.backends.quadprog_backend import BorderedFactor


def _solve_small(S: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, int]:
    """(x, info) of S x = b by LAPACK's dgesv (LU with partial pivoting, as np.linalg.solve, without its
    per-call wrapping, which dominates at the working-set sizes here); info != 0: S is singular."""
    _, _, x, info = _dgesv(S, b, overwrite_a=1, overwrite_b=0)
    return x, int(info)


def _rows_of_codes(keys: np.ndarray, codes: list) -> list[int]:
    """The rows whose integer code (``keys``, one per row of G) is in ``codes``, in the order of ``codes``: the
    carried active rows that exist in this problem (one sorted search instead of a dict)."""
    act = np.array(codes, dtype=keys.dtype)
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    at = np.minimum(np.searchsorted(sk, act), keys.shape[0] - 1)
    return order[at[sk[at] == act]].tolist()


class ActiveSetMPC:
    """Workspace of the solver (module docstring) for problems whose P[:k, :k] equals ``P_vv``.

    Args:
        P_vv: the constant leading block (k x k, symmetric positive definite).
        n: number of variables of the problems (k + border).
        tol: primal feasibility tolerance of the stopping test [same units as h].
        max_iter: cap on the active-set changes per solve (then quadprog's dual method answers). The
            Lawson-Hanson loop does not cycle; 200 is above what the recorded full-f4 cycles need from an
            empty active set (docs/qp.md, "History").
        block_token: see the attribute of that name; the condensed maps also enable the dual-space loop.
        kernel: use the compiled dual-space loop when it is available (:mod:`._active_set_kernel`).
    """

    def __init__(self, P_vv: np.ndarray, n: int, tol: float = 1e-9, max_iter: int = 200,
                 block_token: object = None, kernel: bool = True) -> None:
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
        #: k x k block is skipped for it; any other problem is compared entry by entry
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
        # the dual-space form (module docstring, "Rows of the condensed maps"): with the condensed maps as the
        # token (their PvE: the ZMP of sample i as a map of one axis' v, a constant of the gains and H) and
        # P_vv = blockdiag(B, B) with B the maps' Pww, the v part of every ZMP row's P^-1 product is a row of
        # K_pp = PvE B^-1 PvE', computed here once
        self._Kpp = self._BM = None
        #: the compiled dual-space loop (ctypes function) or None (the Python loop); set with ``kernel=True``
        self.kernel: Any = None
        self._kernel_ws: dict = {}
        PvE = getattr(block_token, "PvE", None)
        if self._half_inv is not None and isinstance(PvE, np.ndarray) and PvE.ndim == 2 and PvE.shape[1] == hk:
            self._PvE = PvE
            Mv = PvE @ self._half_inv                                      # PvE B^-1 (B^-1 symmetric)
            self._Kpp = Mv @ PvE.T
            self._BM = np.vstack([self._half_inv, Mv])
            self._Mv = np.ascontiguousarray(self._BM[hk:])
            self._BMT = np.ascontiguousarray(self._BM.T)                   # (hk, hk + H), for the kernel
            if kernel:
                from zmpmpc.formulations import _active_set_kernel

                self.kernel = _active_set_kernel.load()
        self._active: list[Hashable] = []
        self._factor: BorderedFactor | None = None  # quadprog's bordered factor, built on the first fallback
        self.last_iterations = 0
        self.fallbacks = 0  # solves handed to quadprog (the loop reached max_iter)

    def dual_blocks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(PvE (H, hk), K_pp = PvE B^-1 PvE' (H, H), [B^-1; PvE B^-1] (hk + H, hk)): the condensed-map blocks of
        the dual-space loop (module docstring, "Rows of the condensed maps"), computed once at construction.
        RuntimeError if this workspace has none (its P_vv is not blockdiag(B, B) over the token's PvE)."""
        if self._Kpp is None or self._BM is None:
            raise RuntimeError("this ActiveSetMPC has no dual-space blocks (P_vv is not blockdiag(B, B) over the "
                               "block token's PvE)")
        return self._PvE, self._Kpp, self._BM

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

    def _solve_fast(self, problem: Problem, keys: np.ndarray | None, t0: float) -> BackendResult | None:
        """:meth:`solve` for a trusted problem with the ZMP rows' structure through the compiled loop, with the
        least Python around it (the same rows, bounds, carry-over and multipliers as the general path); None
        when the problem is not of that kind or the loop does not reach the optimum (the general path then
        runs, with its quadprog fallback)."""
        meta = problem.meta
        zr = meta.get("zmp_rows")
        P, G, h = problem.P, problem.G, problem.h
        if (zr is None or self._Kpp is None or meta.get("P_vv_token") is not self.block_token
                or not isinstance(P, np.ndarray) or not isinstance(G, np.ndarray) or h is None):
            return None
        n, k = self.n, self.k
        m = G.shape[0]
        if P.shape != (n, n) or G.shape[1] != n or m < zr[0].shape[0] or not 1 <= n - k <= 8:
            return None
        if keys is not None and len(keys) != m:
            raise ValueError(f"keys must hold one entry per row of G ({m}), got {len(keys)}")
        lb, ub = problem.lb, problem.ub
        b_lb = np.flatnonzero(lb > -np.inf) if lb is not None else np.zeros(0, np.intp)
        b_ub = np.flatnonzero(ub < np.inf) if ub is not None else np.zeros(0, np.intp)
        nlb = b_lb.shape[0]
        b_idx = np.concatenate([b_lb, b_ub])
        if b_idx.size and int(b_idx.min()) < k:
            return None
        b_sgn = np.concatenate([np.full(nlb, -1.0), np.ones(b_ub.shape[0])])
        nbnd = b_idx.shape[0]
        hall = np.concatenate([h, -lb[b_lb] if lb is not None else np.zeros(0),
                               ub[b_ub] if ub is not None else np.zeros(0)])
        A: list[int] = []
        if self._active:
            codes = [a for a in self._active if not isinstance(a, tuple)]
            if codes and m:
                if keys is None:
                    A = [int(c) for c in codes if isinstance(c, (int, np.integer)) and 0 <= c < m]
                else:
                    A = _rows_of_codes(keys, codes)
            for key in self._active:
                if isinstance(key, tuple) and key and key[0] == "bound":
                    for i in range(nbnd):
                        if int(b_idx[i]) == key[1] and float(b_sgn[i]) == key[2]:
                            if m + i not in A:
                                A.append(m + i)
                            break
        got = self._dual_loop_compiled(P, problem.q, G, hall, b_idx, b_sgn, zr, A)
        if got is None or got[3] != "solved":
            return None
        x, lam, it, status = got
        mall = m + nbnd
        z_all = np.zeros(mall)
        if A:
            z_all[A] = lam
        act_rows = [j for j in A if j < m]
        act_codes = (keys[act_rows].tolist() if keys is not None else act_rows) if act_rows else []
        self._active = act_codes + [("bound", int(b_idx[j - m]), float(b_sgn[j - m])) for j in A if j >= m]
        self.last_iterations = it
        z_box = None
        if lb is not None or ub is not None:
            z_box = np.zeros(n)
            if nlb:
                z_box[b_lb] -= z_all[m:m + nlb]
            if b_ub.size:
                z_box[b_ub] += z_all[m + nlb:]
        return BackendResult(x=x, y=None, z=z_all[:m] if m else None, z_box=z_box, status=status,
                             solver_status=f"{status} ({it} iterations, {len(A)} active)",
                             solve_time_s=time.perf_counter() - t0, iterations=it)

    def _kernel_buffers(self, n: int, H: int, m: int, nz: int, nbnd: int):
        """The kernel's work and argument buffers for these sizes (held) and their addresses."""
        from zmpmpc.formulations import _active_set_kernel as ker

        key = (n, H, m, nz, nbnd)
        ws = self._kernel_ws.get(key)
        if ws is None:
            k = self.k
            nbd, mall = n - k, m + nbnd
            nd, nl = ker.work_sizes(n, H, k // 2, mall)
            # the arguments packed: doubles [P[:, k:] (n x nbd), q (n), G[:, k:] (m x nbd), hall, b_sgn, Es (nz x 2)],
            # longs [b_idx, idx]
            sizes = (n * nbd, n, m * nbd, mall, nbnd, 2 * nz)
            offs = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
            D = np.empty(int(offs[-1]))
            Lg = np.empty(nbnd + nz, np.int64)
            arrs = (np.empty(nd), np.empty(nl, np.int64), np.empty(mall, np.int64), np.empty(mall), np.empty(n),
                    np.zeros(2, np.int64))
            views = (D[offs[0]:offs[1]].reshape(n, nbd), D[offs[1]:offs[2]], D[offs[2]:offs[3]].reshape(m, nbd),
                     D[offs[3]:offs[4]], D[offs[4]:offs[5]], D[offs[5]:offs[6]].reshape(nz, 2), Lg[:nbnd], Lg[nbnd:])
            assert self._Kpp is not None
            f, i8, hk = np.float64, np.int64, k // 2
            d0, lg = address("packed doubles", D, f, (int(offs[-1]),)), address("packed longs", Lg, i8, (nbnd + nz,))
            Kpp = address("Kpp", self._Kpp, f, (H, H))
            BMT, Mv = address("BMT", self._BMT, f, (hk, hk + H)), address("Mv", self._Mv, f, (H, hk))
            work, iwork = address("work", arrs[0], f, (nd,)), address("iwork", arrs[1], i8, (nl,))
            Ab, lam = address("A", arrs[2], i8, (mall,)), address("lam", arrs[3], f, (mall,))
            xa, io = address("x", arrs[4], f, (n,)), address("io", arrs[5], i8, (2,))
            ptrs = (d0 + 8 * int(offs[0]), d0 + 8 * int(offs[1]), d0 + 8 * int(offs[2]), d0 + 8 * int(offs[3]),
                    lg, d0 + 8 * int(offs[4]), lg + 8 * nbnd, d0 + 8 * int(offs[5]), Kpp, BMT, Mv, Ab, io)
            outp = (xa, lam, io + 8, work, iwork)
            if len(self._kernel_ws) > 64:
                self._kernel_ws.clear()
            ws = self._kernel_ws[key] = (arrs, views, ptrs, outp, D, Lg)
        return ws

    def _dual_loop_compiled(self, P: np.ndarray, q: np.ndarray, G: np.ndarray, hall: np.ndarray, b_idx: np.ndarray,
                            b_sgn: np.ndarray, zr, A_out: list[int]):
        """:meth:`_dual_loop` through the compiled kernel (:mod:`zmpmpc.formulations._active_set_kernel`); None
        when the sizes are outside the kernel's (the Python loop then runs)."""
        k, n = self.k, self.n
        H = self._PvE.shape[0]
        idx, Es = zr
        nz, m, nbnd = int(idx.shape[0]), int(G.shape[0]), int(b_idx.shape[0])
        mall = m + nbnd
        if not 1 <= n - k <= 8 or mall == 0:
            return None
        (work, iwork, Abuf, lam, x, io), views, ptrs, outp, _, _ = self._kernel_buffers(n, H, m, nz, nbnd)
        vP, vq, vG, vh, vs, vE, vbi, vidx = views
        vP[:] = P[:, k:]
        vq[:] = q
        vG[:] = G[:, k:]
        vh[:] = hall
        vs[:] = b_sgn
        vE[:] = Es
        vbi[:] = b_idx
        vidx[:] = idx
        na = len(A_out)
        Abuf[:na] = A_out
        io[0] = na
        rc = self.kernel(k, n, H, nz, m, nbnd, *ptrs, self.max_iter, self.tol, *outp)
        if rc == 3:
            return None
        na = int(io[0])
        A_out[:] = Abuf[:na].tolist()
        status = {0: "solved", 1: "max_iter", 2: "infeasible"}[rc]
        return x.copy(), lam[:na].copy(), int(io[1]), status

    def _dual_loop(self, P: np.ndarray, q: np.ndarray, G: np.ndarray, hall: np.ndarray, b_idx: np.ndarray,
                   b_sgn: np.ndarray, zr, A_out: list[int]):
        """The active-set loop of :meth:`solve` in the space of the rows (module docstring, "Rows of the
        condensed maps"): the KKT matrix of any rows, K = G P^-1 G' = K0 + U S_b^-1 U', is read from the
        constant K_pp and the border, and the residual of x = x_u - P^-1 G_A' lambda is
        r = (G x_u - h) - K[:, A] lambda, so an iteration costs O(m |A|) and x is formed once at the end.
        ``A`` (the carried rows) is updated in place; returns (x, lambda_A, iterations, status)."""
        if self.kernel is not None:
            got = self._dual_loop_compiled(P, q, G, hall, b_idx, b_sgn, zr, A_out)
            if got is not None:
                return got
        A = list(A_out)
        dual = _DualSystem(self, P, q, G, hall, b_idx, b_sgn, zr)
        dual.start(A)
        A, lam, it, status = self._lawson_hanson(dual, A)
        A_out[:] = A
        if not (A and lam.shape == (len(A),)):
            return dual.xu, lam, it, status
        return dual.x_of(A, lam), lam, it, status

    def _lawson_hanson(self, dual: "_DualSystem", A: list[int]) -> tuple[list[int], np.ndarray, int, str]:
        """Lawson and Hanson's active-set method on the dual min_{lambda >= 0} 1/2 lambda'K lambda - r0'lambda
        (x = x_u - P^-1 G'lambda; its gradient is -r): lambda stays feasible, a row enters with r_j > tol, and
        when the solve on the working set has a negative entry the step towards it stops where the first
        multiplier reaches 0 and that row leaves (the dual objective decreases: the loop does not cycle).
        The carried rows ``A`` (their columns in ``dual.Kc``) start at lambda = 0, so a wrong one leaves at the
        first solve. Returns (A, lambda_A, iterations, status)."""
        r0, nz = dual.r0, dual.nz
        lam = np.zeros(len(A))
        it, status = 0, "max_iter"
        while it < self.max_iter:
            it += 1
            na = len(A)
            if na:
                KA = dual.Kc[:, :na]
                z, info = _solve_small(KA[A], r0[A])
                if info != 0:
                    A.pop()  # a dependent row entered (singular K_AA): drop it and continue
                    lam = lam[:-1]
                    continue
                neg = z < 0.0
                if neg.any():
                    ratio = lam[neg] / (lam[neg] - z[neg])
                    alpha = float(ratio.min())
                    lam = lam + alpha * (z - lam)
                    out = np.flatnonzero(neg)[ratio <= alpha]                  # the rows whose multiplier reached 0
                    keep = np.ones(na, bool)
                    keep[out] = False
                    A = [a_ for a_, kp in zip(A, keep) if kp]
                    lam = lam[keep]
                    dual.Kc[:, :len(A)] = dual.Kc[:, :na][:, keep]
                    continue
                lam = z
                r = r0 - KA @ lam
            else:
                r = r0
            j = int(np.argmax(r))
            if r[j] > self.tol and j not in A:
                dual.cols_of([j], na)
                # exact dependence needs a row without v part (a bound, a landing row) or both sides of one ZMP
                # edge (rows 2q, 2q + 1 of the builders' order (sample, edge, sign)); only those are tested
                if na and (j >= nz or (j ^ 1) in A):
                    got = self._swap_dependent(dual, A, lam, j, na)
                    if got is not None:
                        if got == "infeasible":
                            status = "infeasible"  # no multiplier can absorb the row: the rows are inconsistent
                            break
                        A, lam = got
                        continue
                A.append(j)
                lam = np.append(lam, 0.0)
                continue
            status = "solved"
            break
        return A, lam, it, status

    @staticmethod
    def _swap_dependent(dual: "_DualSystem", A: list[int], lam: np.ndarray, j: int, na: int):
        """A row j (nearly) dependent on the working set (g_j = c'G_A: e.g. both sides of a ZMP pair and the slack
        bound while s < 0) makes K_AA + j singular; then, as in Goldfarb and Idnani's dual method, move along the
        null direction (lambda_A - t c, lambda_j = t), which raises the dual objective by t r_j, until the first
        multiplier with c_i > 0 reaches 0, and swap that row out: (A, lambda), "infeasible" when no multiplier
        can absorb the row, None when j is not dependent (it enters as usual)."""
        Kc = dual.Kc
        kAj = Kc[A, na]
        cdir, info = _solve_small(Kc[:, :na][A], kAj)
        Kjj = float(Kc[j, na])
        if not (info == 0 and Kjj - float(kAj @ cdir) <= 1e-10 * max(Kjj, 1e-300)):
            return None
        pos = cdir > 1e-12 * max(1.0, float(np.abs(cdir).max()))
        if not pos.any():
            return "infeasible"
        ratio = lam[pos] / cdir[pos]
        t = float(ratio.min())
        i_out = int(np.flatnonzero(pos)[int(np.argmin(ratio))])
        lam = lam - t * cdir
        keep = np.ones(na + 1, bool)
        keep[i_out] = False
        A.append(j)
        lam = np.append(lam, t)[keep]
        A = [a_ for a_, kp in zip(A, keep) if kp]
        Kc[:, :na] = Kc[:, :na + 1][:, keep]
        return A, lam

    def solve(self, problem: Problem, keys: Sequence[Hashable] | np.ndarray | None = None) -> BackendResult:
        """Solve ``problem`` (no equality rows; P[:k, :k] must equal ``P_vv``, checked). ``keys``:
        one hashable per row of G (e.g. (sample time, edge, sign)) to carry the active set from the
        previous solve; without them the row indices are carried. The multipliers are returned in
        qpsolvers' convention (z >= 0 for G x <= h; z_box = z_ub - z_lb)."""
        t0 = time.perf_counter()
        if problem.A is not None:
            raise ValueError("ActiveSetMPC handles inequality-constrained problems only (problem.A must be None)")
        if self.kernel is not None and (keys is None or isinstance(keys, np.ndarray)):
            fast = self._solve_fast(problem, keys, t0)
            if fast is not None:
                return fast
        P = Problem.dense_of(problem.P)
        assert P is not None  # P is never None (Problem)
        n, k = self.n, self.k
        trusted = self.block_token is not None and problem.meta.get("P_vv_token") is self.block_token
        if P.shape != (n, n) or not (trusted or np.array_equal(P[:k, :k], self.P_vv)):
            raise ValueError("ActiveSetMPC: problem.P[:k, :k] differs from the factored block P_vv")
        rows = _RowSet(problem, n, keys)
        m, nb = rows.m, rows.nb
        zr = problem.meta.get("zmp_rows") if trusted else None
        structured = (self._Kpp is not None and zr is not None and m >= len(zr[0]) and k < n
                      and (nb == 0 or int(rows.b_idx_a.min()) >= k))
        A = self._carried(rows, keys)
        if structured:
            x, lam, it, status = self._dual_loop(P, problem.q, rows.G, rows.hall, rows.b_idx_a, rows.b_sgn_a, zr, A)
        else:
            self._border(P)
            x, lam, it, status = self._primal_loop(rows, -self._apply(problem.q), A)
        if status != "solved":
            return self._quadprog(problem, rows, it, t0)
        self._active = [rows.key_of(j) for j in A]
        self.last_iterations = it
        z_all = np.zeros(m + nb)
        if A and lam.shape == (len(A),):
            z_all[A] = lam
        z_box = None
        if problem.lb is not None or problem.ub is not None:
            z_box = np.zeros(n)
            if nb:
                np.add.at(z_box, rows.b_idx, np.asarray(rows.b_sgn) * z_all[m:])
        return BackendResult(x=np.array(x), y=None, z=z_all[:m] if m else None, z_box=z_box, status=status,
                             solver_status=f"{status} ({it} iterations, {len(A)} active)",
                             solve_time_s=time.perf_counter() - t0, iterations=it)

    def _carried(self, rows: "_RowSet", keys: Sequence[Hashable] | np.ndarray | None) -> list[int]:
        """The rows of this problem that the previous solve left active (by key, code or index; bounds by
        (index, sign)), in the order they were active."""
        m, nb = rows.m, rows.nb
        A: list[int] = []
        coded = isinstance(keys, np.ndarray)
        if isinstance(keys, np.ndarray) and self._active:  # integer row codes (row_codes): one vectorised match
            codes = [a for a in self._active if not isinstance(a, tuple)]
            if codes and m:
                A = _rows_of_codes(keys, codes)
        where = dict(zip(keys, range(m))) if (keys is not None and self._active and not coded) else {}
        for key in self._active:  # the previous active rows that exist in this problem
            if isinstance(key, tuple) and key and key[0] == "bound":
                j = next((m + i for i in range(nb) if (rows.b_idx[i], rows.b_sgn[i]) == key[1:]), None)
            elif coded:
                continue
            elif keys is None:
                j = key if isinstance(key, int) and key < m else None
            else:
                j = where.get(key)
            if j is not None and j not in A:
                A.append(j)
        return A

    def _primal_loop(self, rows: "_RowSet", xu: np.ndarray, A: list[int]) -> tuple:
        """The row-by-row active-set loop (module docstring, "Iteration") from the unconstrained optimum ``xu``
        and the carried rows ``A`` (updated in place), for a problem without the ZMP rows' structure; the
        working set's rows GA and W = GA P^-1 (P^-1 symmetric: the rows P^-1 g_j). Returns (x, lambda_A,
        iterations, status)."""
        x, lam, it, status = xu, np.zeros(0), 0, "max_iter"
        hall = rows.hall
        GA = [rows.row(j) for j in A]
        W = list(self._apply(np.array(GA).T).T) if A else []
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
            r = rows.residual(x)
            j = int(np.argmax(r))
            if r[j] > self.tol and j not in A:
                g = rows.row(j)
                A.append(j)
                GA.append(g)
                W.append(self._apply(g))
                continue
            status = "solved"
            break
        return x, lam, it, status

    def _quadprog(self, problem: Problem, rows: "_RowSet", it: int, t0: float) -> BackendResult:
        """When the loop did not reach the optimum (it can cycle from a poor start; the carried active set is
        rarely poor): the dual method of Goldfarb and Idnani (quadprog), which terminates, on the same P with
        the constant-block factor; its active rows (|G x - h| <= 1e-9) start the next cycle."""
        from zmpmpc.qp.backends import quadprog_backend

        if self._factor is None:
            self._factor = quadprog_backend.BorderedFactor(self.P_vv, self.n)
        raw = quadprog_backend.solve_factorized(problem, self._factor)
        if raw.x is not None:
            r = rows.residual(raw.x)
            self._active = [rows.key_of(j) for j in np.flatnonzero(np.abs(r) <= 1e-9).tolist()]
        else:
            self._active = []
        self.last_iterations = it
        self.fallbacks += 1
        raw.solve_time_s = time.perf_counter() - t0
        raw.solver_status = f"{raw.solver_status} after {it} active-set iterations"
        return raw



class _DualSystem:
    """The rows' space of :meth:`ActiveSetMPC._dual_loop` for one problem: the border products, x_u, the rows'
    border columns U = G_v Z - G_b, r0 = G x_u - h, and the columns K[:, A] of the working set (``Kc``)."""

    def __init__(self, ws: ActiveSetMPC, P: np.ndarray, q: np.ndarray, G: np.ndarray, hall: np.ndarray,
                 b_idx: np.ndarray, b_sgn: np.ndarray, zr) -> None:
        k, n = ws.k, ws.n
        hk = k // 2
        nbd = n - k
        PvE, Kpp, BM = ws.dual_blocks()
        self.H = PvE.shape[0]
        idx, Es = zr
        nz = idx.shape[0]
        m = G.shape[0]
        mall = hall.shape[0]
        c1 = nbd + 1
        # one product [B^-1; PvE B^-1] [P_vb,x q_x | P_vb,y q_y]: Z = P_vv^-1 P_vb, P_vv^-1 q_v, and PvE times both
        R = np.empty((hk, 2 * c1))
        R[:, :nbd], R[:, nbd] = P[:hk, k:], q[:hk]
        R[:, c1:c1 + nbd], R[:, -1] = P[hk:k, k:], q[hk:k]
        nzc = np.flatnonzero(R.any(axis=0))                                # the d, nu, q columns (s has none)
        if nzc.size == R.shape[1]:
            BR = BM @ R                                                    # (hk + H, 2 (nbd + 1))
        else:
            BR = np.zeros((BM.shape[0], R.shape[1]))
            BR[:, nzc] = BM @ R[:, nzc]
        Zx, Zy = BR[:hk, :nbd], BR[:hk, c1:c1 + nbd]
        Sb_inv = np.linalg.inv(P[k:, k:] - P[k:, :hk] @ Zx - P[k:, hk:k] @ Zy)
        # x_u = -P^-1 q (block inversion, class docstring): w = S_b^-1 (q_b - Z'q_v), x_u = -[P_vv^-1 q_v - Z w; w]
        w = Sb_inv @ (q[k:] - Zx.T @ q[:hk] - Zy.T @ q[hk:k])
        xu = np.empty(n)
        xu[:hk] = Zx @ w - BR[:hk, nbd]
        xu[hk:k] = Zy @ w - BR[:hk, -1]
        xu[k:] = -w
        # the rows' border columns (G rows, then the bounds as rows sgn x_i <= sgn bound_i) and, per ZMP row, the
        # v part through PvE: U = G_v Z - G_b, r0 = G x_u - h
        Gb = np.zeros((mall, nbd))
        Gb[:m] = G[:, k:]
        if b_idx.size:
            Gb[m + np.arange(b_idx.size), b_idx - k] = b_sgn
        PB = BR[hk:][idx]                                                  # (nz, 2 (nbd + 1)): rows of PvE [Z q]
        ex, ey = Es[:, 0, None], Es[:, 1, None]
        U = -Gb
        PZz = ex * PB[:, :nbd] + ey * PB[:, c1:c1 + nbd]                   # (G_v Z) of the ZMP rows
        U[:nz] += PZz
        r0 = Gb @ xu[k:] - hall
        r0[:nz] += PZz @ w - ex[:, 0] * PB[:, nbd] - ey[:, 0] * PB[:, -1]
        self.k, self.hk, self.nbd, self.c1, self.nz, self.mall = k, hk, nbd, c1, nz, mall
        self.idx, self.Es, self.Kpp, self.BM, self.BR = idx, Es, Kpp, BM, BR
        self.Zx, self.Zy, self.Sb_inv, self.xu, self.Gb, self.U, self.r0 = Zx, Zy, Sb_inv, xu, Gb, U, r0
        self.US = U @ Sb_inv

    def start(self, A: list[int]) -> None:
        """The columns K[:, A] of the carried rows ``A`` (``Kc``, in A's order, with room for more)."""
        self.cap = max(2 * len(A) + 8, 32)
        self.Kc = np.empty((self.mall, self.cap))
        if A:
            self.cols_of(A, 0)

    def cols_of(self, J: list[int], at: int) -> None:
        """K[:, J] into Kc[:, at:at + len(J)]: U S_b^-1 U_J' plus (Es Es_J') * K_pp[i, i_J] on the ZMP rows."""
        if at + len(J) > self.cap:
            self.cap = 2 * (at + len(J))
            grown = np.empty((self.mall, self.cap))
            grown[:, :at] = self.Kc[:, :at]
            self.Kc = grown
        Kc, US, U, Es, Kpp, idx, nz = self.Kc, self.US, self.U, self.Es, self.Kpp, self.idx, self.nz
        if len(J) == 1:
            j = J[0]
            c = Kc[:, at]
            np.matmul(US, U[j], out=c)
            if j < nz:
                c[:nz] += (Es @ Es[j]) * Kpp[idx[j]][idx]
            return
        Ja = np.asarray(J, dtype=np.intp)
        blk = Kc[:, at:at + len(J)]
        np.matmul(US, U[Ja].T, out=blk)
        zj = Ja < nz
        if zj.any():
            Jz = Ja[zj]
            blk[:nz, zj] += (Es @ Es[Jz].T) * Kpp[idx[Jz]][:, idx].T   # K_pp symmetric

    def x_of(self, A: list[int], lam: np.ndarray) -> np.ndarray:
        """x = x_u - P^-1 y, y = G_A' lambda: y_v = (Es (x) PvE)' lambda = PvE' wv per axis, so P_vv^-1 y_v =
        (PvE B^-1)' wv and Z'y_v = (PvE Z)' wv (both from the products of the setup)."""
        hk, k, nbd, c1, nz, idx, Es = self.hk, self.k, self.nbd, self.c1, self.nz, self.idx, self.Es
        Aa = np.asarray(A, dtype=np.intp)
        yb = self.Gb[Aa].T @ lam
        wv = np.zeros((2, self.H))
        za = Aa < nz
        if za.any():
            ia, la = idx[Aa[za]], lam[za]
            np.add.at(wv[0], ia, la * Es[Aa[za], 0])
            np.add.at(wv[1], ia, la * Es[Aa[za], 1])
        PvZ = self.BR[hk:]                                                 # PvE [Z_x, ., Z_y, .] (H rows)
        w2 = self.Sb_inv @ (yb - PvZ[:, :nbd].T @ wv[0] - PvZ[:, c1:c1 + nbd].T @ wv[1])
        By = wv @ self.BM[hk:]                                             # (2, hk): B^-1 PvE' wv per axis
        x = self.xu.copy()
        x[:hk] -= By[0] - self.Zx @ w2
        x[hk:k] -= By[1] - self.Zy @ w2
        x[k:] -= w2
        return x

class _RowSet:
    """The rows of one problem for :meth:`ActiveSetMPC.solve`: G x <= h, then the finite bounds as rows
    -x_i <= -lb_i, x_i <= ub_i (``hall`` their right-hand sides); ``row(j)``, the residuals G x - h of every
    row and the carry-over key of row j."""

    def __init__(self, problem: Problem, n: int, keys: Sequence[Hashable] | np.ndarray | None) -> None:
        G_or_none, h_or_none = Problem.dense_of(problem.G), problem.h
        # no rows: G (0, n), h (0,) (G and h come together; neither is read then: m = 0)
        self.G = G = np.zeros((0, n)) if G_or_none is None else G_or_none
        self.h = h = np.zeros(0) if h_or_none is None else h_or_none
        m = G.shape[0]
        self.n, self.m, self.keys = n, m, keys
        if keys is not None and len(keys) != m:
            raise ValueError(f"keys must hold one entry per row of G ({m}), got {len(keys)}")
        b_parts = [(np.flatnonzero(np.isfinite(bound)), sgn, bound) for bound, sgn in
                   ((problem.lb, -1.0), (problem.ub, 1.0)) if bound is not None]
        self.b_idx = [int(i) for ii, _, _ in b_parts for i in ii]
        self.b_sgn = [sgn for ii, sgn, _ in b_parts for _ in ii]
        b_rhs = [sgn * float(bound[i]) for ii, sgn, bound in b_parts for i in ii]
        self.nb = len(self.b_idx)
        self.b_idx_a = np.asarray(self.b_idx, int)
        self.b_sgn_a = np.asarray(self.b_sgn)
        self.b_rhs_a = np.asarray(b_rhs, float)
        self.hall = np.concatenate([h if m else np.zeros(0), self.b_rhs_a])

    def row(self, j: int) -> np.ndarray:
        if j < self.m:
            return self.G[j]
        g = np.zeros(self.n)
        g[self.b_idx[j - self.m]] = self.b_sgn[j - self.m]
        return g

    def residual(self, x: np.ndarray) -> np.ndarray:
        m, nb = self.m, self.nb
        r = np.empty(m + nb)
        if m:
            np.subtract(self.G @ x, self.h, out=r[:m])
        if nb:
            r[m:] = self.b_sgn_a * x[self.b_idx_a] - self.b_rhs_a
        return r

    def key_of(self, j: int) -> Hashable:
        m, keys = self.m, self.keys
        if j >= m:
            return ("bound", self.b_idx[j - m], self.b_sgn[j - m])
        if keys is None:
            return j
        if isinstance(keys, np.ndarray):
            return int(keys[j])
        return keys[j]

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


def row_codes(inp, t_index: int, footstep: bool = True) -> np.ndarray:
    """:func:`row_keys` as integers (one per row of G, same order), for :meth:`ActiveSetMPC.solve`'s vectorised
    carry-over: 4 (t_index + i) + 2 r + [sign < 0] for the ZMP rows, -1 - j for the landing rows."""
    from zmpmpc.formulations.common import SupportArrays

    i = SupportArrays.of(inp.supports).i.astype(np.int64)
    codes = (4 * (t_index + i))[:, None] + np.arange(4, dtype=np.int64)[None, :]   # (r, sign): (0,+) (0,-) (1,+) (1,-)
    out = codes.reshape(-1)
    if footstep:
        out = np.concatenate([out, -1 - np.arange(4, dtype=np.int64)])
    return out


def codes_of(problem: Problem) -> np.ndarray | None:
    """:func:`row_codes` of a problem from its builder's meta (``zmp_rows``: the ZMP rows' samples in the
    order (sample, edge r, sign); ``t_index``: the cycle's sample index), or None without them. The landing
    rows (the rows of G after the ZMP rows, f3/f4's four) get -1 - j."""
    zr, t_index, G = problem.meta.get("zmp_rows"), problem.meta.get("t_index"), problem.G
    if zr is None or t_index is None or G is None:
        return None
    nz = zr[0].shape[0]
    zc = 4 * (int(t_index) + 1 + zr[0].astype(np.int64)) + (np.arange(nz, dtype=np.int64) & 3)
    return np.concatenate([zc, -1 - np.arange(G.shape[0] - nz, dtype=np.int64)])
