"""f3/f4 in the sparse (non-condensed) form: the states as variables, the dynamics as equalities.

The same problem as :func:`zmpmpc.formulations.mpc.build_problem` without move blocking (v free
at every sample), for the sparse solvers (OSQP, PIQP, ProxQP sparse, Clarabel). Per axis a, with
z(i) = [q(i); u(i-1)] (Eqs. 4-6) and the reference ref_a = p_ref_a + s d_a + g_a nu (Eqs. 12-15,
21 linearised as in f4 (a)), the preview law of Eq. (8) plus the correction v:

    u(i) = e'z(i) + w_i'ref_a + v(i),   e = e_u + k_du,   w_i = G_x(1) e_i - F_i
    z(i+1) = [A q(i) + B u(i); u(i)]                                   (Eq. 4; equality rows)

(k_du = -G_x M the state part and w_i the reference part of Eq. 8, F_i the preview sum row of
:func:`zmpmpc.formulations.common.closed_loop`). Variables x = [z_x(1..H), v_x, z_y(1..H), v_y,
d (2), nu, s] (n = 10 H + 4; z(0) is the measured state). Cost, as least squares r = R x + r0
(P = R'R, q = R'r0, Eq. 7 / R1 with the DARE tail):

    (C q(i) - ref_a(i)), i = 1..H-1;   sqrt(w_du) du(i) = sqrt(w_du)(u(i) - u(i-1)), i = 0..H-1;
    L_t (M z(H) - [ref_a(H), 0, 0, 0])  (terminal, L_t'L_t = P_DARE / R1)

plus 1/2 w_step |d|^2 + 1/2 w_nu nu^2 + (1/2 w_slack s^2 + w_slack_l1 s). Inequalities: the ZMP
rows -half <= R_f'(C q(i) - c_f - [moves] d) <= half + s at the constrained samples, the landing
rows G_d d <= h_d; bounds 0 <= nu <= nu_max, s >= 0. The nonzeros grow as O(H) (banded dynamics
plus the d, nu columns), against O(H^2) for the condensed P.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from zmpmpc.formulations.common import MPCInput, SupportArrays
from zmpmpc.formulations.mpc import MPCWeights
from zmpmpc.landing import StepOffsetBox
from zmpmpc.qp.problem import Problem


@lru_cache(maxsize=8)
def _law(T: float, h: float, g: float, R1: float, R2: float, N: int, H: int):
    """(e (4,), W (H, H+1), Mz (4, 4), bb (4,), Cz (4,), Lt M (4, 4)) of the module docstring."""
    from zmpmpc.generator import error_state_map
    from zmpmpc.preview import preview_gains

    gains = preview_gains(T=T, h=h, R1=R1, R2=R2, N=N, g=g)
    cart = gains.cart
    A, B, C = cart.A, cart.B, np.asarray(cart.C).ravel()
    M = error_state_map(cart)
    kdu = -(gains.Gx @ M)
    e = kdu.copy()
    e[3] += 1.0                                       # u(i) = u(i-1) + du(i)
    W = np.zeros((H, H + 1))
    Gp = gains.Gp
    for i in range(H):
        W[i, i] += gains.Gx[0]
        J = min(N, H - i)
        j = np.arange(1, J + 1)
        W[i, i + j] -= Gp[j - 1]
        W[i, i + j - 1] += Gp[j - 1]
    Mz = np.zeros((4, 4))
    Mz[:3, :3] = A
    Mz[:3] += np.outer(B, e)
    Mz[3] = e
    bb = np.concatenate([B, [1.0]])
    Cz = np.concatenate([C, [0.0]])
    lam, V = np.linalg.eigh(0.5 * (gains.P + gains.P.T) / gains.R1)
    Lt = (V * np.sqrt(np.clip(lam, 0.0, None))).T
    return e, W, Mz, bb, Cz, Lt @ M, Lt


class _Triplets:
    """The (row, column, value) lists of one sparse matrix, appended in the builder's order."""

    def __init__(self) -> None:
        self.r: list[int] = []
        self.c: list[int] = []
        self.v: list[float] = []

    def add(self, r: int, c: int, v: float) -> None:
        self.r.append(r)
        self.c.append(c)
        self.v.append(v)

    def csc(self, shape: tuple[int, int]) -> sp.csc_matrix:
        return sp.csc_matrix((self.v, (self.r, self.c)), shape=shape)


class _SparseBuilder:
    """The rows of :func:`build_sparse_problem` (module docstring): per axis the dynamics equalities and the
    least-squares rows of the cost, then the inequalities; columns x = [z_x(1..H), v_x, z_y(1..H), v_y, d, nu, s]."""

    def __init__(self, inp: MPCInput, gains, duration: bool, weights: MPCWeights) -> None:
        H = self.H = inp.H
        self.law = _law(float(gains.T), float(gains.h), float(gains.g), float(gains.R1), float(gains.R2),
                        int(gains.N), int(H))
        self.inp, self.duration, self.weights = inp, duration, weights
        self.soft = weights.w_slack is not None
        self.na = na = 5 * H                          # per axis: z(1..H) (4H), v(0..H-1) (H)
        self.i_d, self.i_nu = 2 * na, 2 * na + 2
        self.i_s = self.i_nu + (1 if duration else 0)
        self.n = self.i_s + (1 if self.soft else 0)
        self.eq, self.res = _Triplets(), _Triplets()
        self.beq: list[float] = []
        self.r0: list[float] = []
        self.row_eq = self.row_res = 0

    def zc(self, a: int, i: int, k: int) -> int:      # column of z_a(i)[k], i = 1..H
        return a * self.na + 4 * (i - 1) + k

    def vc(self, a: int, i: int) -> int:              # column of v_a(i), i = 0..H-1
        return a * self.na + 4 * self.H + i

    def axis(self, a: int) -> None:
        """The dynamics rows and the cost rows of axis a."""
        inp, H = self.inp, self.H
        e, W, Mz, bb, Cz, LtM, Lt = self.law
        z0 = np.concatenate([inp.q0[:, a], [inp.u_prev[a]]])
        c0, cd, cn = W @ inp.p_ref[:, a], W @ inp.s_step, W @ inp.g_time[:, a]
        self._dynamics(a, z0, c0, cd, cn)
        self._tracking(a)
        # sqrt(w_du) du(i), du(i) = u(i) - u(i-1) = (e - e_u)'z(i) + w_i'ref + v(i)
        res, sq, i_d, i_nu = self.res, np.sqrt(self.weights.w_du), self.i_d, self.i_nu
        de = e.copy()
        de[3] -= 1.0
        for i in range(H):
            row = self.row_res
            if i > 0:
                for kk in range(4):
                    if de[kk] != 0.0:
                        res.add(row, self.zc(a, i, kk), sq * de[kk])
            res.add(row, self.vc(a, i), sq)
            res.add(row, i_d + a, sq * cd[i])
            if self.duration:
                res.add(row, i_nu, sq * cn[i])
            self.r0.append(sq * (c0[i] + (de @ z0 if i == 0 else 0.0)))
            self.row_res += 1
        # terminal: Lt (M z(H) - [ref(H), 0, 0, 0])
        g_a = inp.g_time[:, a]
        for k in range(4):
            row = self.row_res
            for kk in range(4):
                res.add(row, self.zc(a, H, kk), LtM[k, kk])
            res.add(row, i_d + a, -Lt[k, 0] * inp.s_step[H])
            if self.duration:
                res.add(row, i_nu, -Lt[k, 0] * g_a[H])
            self.r0.append(-Lt[k, 0] * inp.p_ref[H, a])
            self.row_res += 1

    def _dynamics(self, a: int, z0: np.ndarray, c0: np.ndarray, cd: np.ndarray, cn: np.ndarray) -> None:
        """z(i+1) - Mz z(i) - bb (cd_i d_a + cn_i nu + v(i)) = bb c0_i (+ Mz z(0) at i = 0)."""
        Mz, bb = self.law[2], self.law[3]
        eq = self.eq
        for i in range(self.H):
            for k in range(4):
                r = self.row_eq + k
                eq.add(r, self.zc(a, i + 1, k), 1.0)
                if i > 0:
                    for kk in range(4):
                        if Mz[k, kk] != 0.0:
                            eq.add(r, self.zc(a, i, kk), -Mz[k, kk])
                eq.add(r, self.vc(a, i), -bb[k])
                eq.add(r, self.i_d + a, -bb[k] * cd[i])
                if self.duration:
                    eq.add(r, self.i_nu, -bb[k] * cn[i])
                self.beq.append(bb[k] * c0[i] + (Mz[k] @ z0 if i == 0 else 0.0))
            self.row_eq += 4

    def _tracking(self, a: int) -> None:
        """C q(i) - ref(i), i = 1..H-1."""
        inp, Cz, res = self.inp, self.law[4], self.res
        g_a = inp.g_time[:, a]
        for i in range(1, self.H):
            row = self.row_res
            for kk in range(3):
                res.add(row, self.zc(a, i, kk), Cz[kk])
            res.add(row, self.i_d + a, -inp.s_step[i])
            if self.duration:
                res.add(row, self.i_nu, -g_a[i])
            self.r0.append(-inp.p_ref[i, a])
            self.row_res += 1

    def inequalities(self, landing: StepOffsetBox) -> tuple[sp.csc_matrix, np.ndarray]:
        """G, h: the ZMP rows (support k, axis r, sign), then the landing rows."""
        inp, Cz, i_d = self.inp, self.law[4], self.i_d
        sa = SupportArrays.of(inp.supports)
        g = _Triplets()
        hh = []
        row = 0
        for k in range(len(sa)):
            i = int(sa.i[k])
            c, sn = np.cos(sa.theta[k]), np.sin(sa.theta[k])
            for ev, hr in (((c, sn), sa.half[k, 0]), ((-sn, c), sa.half[k, 1])):
                for sg in (1.0, -1.0):
                    for a in range(2):
                        for kk in range(3):
                            g.add(row, self.zc(a, i, kk), sg * ev[a] * Cz[kk])
                        if sa.moves[k]:
                            g.add(row, i_d + a, -sg * ev[a])
                    if self.soft:
                        g.add(row, self.i_s, -1.0)
                    hh.append(hr + sg * (ev[0] * sa.center[k, 0] + ev[1] * sa.center[k, 1]))
                    row += 1
        Gd, hd = landing.rows(float(inp.stance[2]), inp.next_side)
        for k in range(4):
            g.add(row, i_d, Gd[k, 0])
            g.add(row, i_d + 1, Gd[k, 1])
            hh.append(hd[k])
            row += 1
        return g.csc((row, self.n)), np.asarray(hh)


def build_sparse_problem(inp: MPCInput, gains, *, duration: bool, weights: MPCWeights = MPCWeights(),
                         landing: StepOffsetBox = StepOffsetBox()) -> Problem:
    """The sparse f3 (``duration=False``) / f4 (a) QP of the module docstring (CSC matrices)."""
    b = _SparseBuilder(inp, gains, duration, weights)
    for a in range(2):
        b.axis(a)
    n, i_d, i_nu, i_s = b.n, b.i_d, b.i_nu, b.i_s
    Rm = b.res.csc((b.row_res, n))
    r0 = np.asarray(b.r0)
    P = (Rm.T @ Rm).tolil()
    q = Rm.T @ r0
    P[i_d, i_d] += weights.w_step
    P[i_d + 1, i_d + 1] += weights.w_step
    if duration:
        P[i_nu, i_nu] += weights.w_nu
    if b.soft:
        P[i_s, i_s] += weights.w_slack
        q[i_s] += weights.w_slack_l1
    Aeq = b.eq.csc((b.row_eq, n))
    G, h = b.inequalities(landing)
    lb = np.full(n, -np.inf)
    ub = np.full(n, np.inf)
    if duration:
        lb[i_nu], ub[i_nu] = 0.0, float(inp.nu_max)
    if b.soft:
        lb[i_s] = 0.0
    P = sp.csc_matrix(P)
    P = 0.5 * (P + P.T)
    return Problem(P=P, q=q, G=G, h=h, A=Aeq, b=np.asarray(b.beq), lb=lb, ub=ub,
                   name=f"sparse mpc(duration={duration})",
                   meta=dict(H=inp.H, const=0.5 * float(r0 @ r0), i_d=i_d, i_nu=i_nu, n_axis=b.na))


def decision(x: np.ndarray, inp: MPCInput, gains, duration: bool) -> tuple[np.ndarray, float, np.ndarray]:
    """(d, nu, p(k_s+1)) of a solution: p(1) = C q(1) per axis (Eq. 5)."""
    H = inp.H
    Cz = _law(float(gains.T), float(gains.h), float(gains.g), float(gains.R1), float(gains.R2), int(gains.N),
              int(H))[4]
    na = 5 * H
    d = x[2 * na:2 * na + 2].copy()
    nu = float(x[2 * na + 2]) if duration else 0.0
    return d, nu, np.array([Cz @ x[0:4], Cz @ x[na:na + 4]])
