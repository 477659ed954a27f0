"""The f3/f4 QP of one cycle from maps cached per support phase (the QP adjusters' fast path).

Inside the single support of step n, before its transition ramp (the QP adjuster's window; the same
precondition as :func:`zmpmpc.formulations.common.mpc_input_window`), everything of the QP of
:func:`zmpmpc.formulations.mpc.build_problem_cached` depends on the cycle only through

* the *phase*: the step start times relative to the cycle, t_k - t (which fixes m, the ramps of
  Eqs. (13)-(14) inside the horizon, the constrained samples, nu_max), T_dl, the sole's half extents,
  the orientations theta of the feet in the horizon and the side of foot n+1;
* the *vectors*: the ZMP anchors a_k = x_f^k + R_f^k p_l^k of those steps (Eq. 12), the centres
  x_f^k of the support rectangles, the state z_a = [q(k_s); u(k_s - 1)] per axis and the landing
  offsets of the planned footstep n+1.

The designed reference is linear in the anchors with weights of the phase only (Eqs. 12-14)::

    p_ref(i) = a_{n_i}                                      outside the transitions,
    p_ref(i) = (1 - r_i) a_{b-1} + r_i a_b,  r_i = clip((t_i - (t_b - T_dl/2)) / T_dl, 0, 1)  inside,

so p_ref = W A with W (H+1, J) of the phase and A (J, 2) the anchors of steps n .. n+J-1. Likewise
s_step (the ramp into step n+1, Eq. 13: d p_ref / d x_f^{n+1} with the later steps moved along,
Eq. 15) is of the phase alone, and g_time (one sample of extension with the later steps delayed:
the reference delayed by one sample, ``mpc_input_window``) is g = D p_ref = (D W) A, D the
one-sample backward difference. With the condensed maps of :class:`zmpmpc.formulations.mpc.CondensedMaps`
(residual r_a = Mw w_a + R (p_a + s d_a + g_a nu) + Z z_a, Q = R'R, K = Mw'R, Kz = Mw'Z, Qz = R'Z)
every product of ``build_problem_cached`` factors into a phase matrix times A or z::

    q_w = Kz z + (K W) A,  q_d = s'Qz z + (s'Q W) A,  P_wd = K s,  P_dd = s'Q s + w_step,
    P_wnu = (K D W) A,  P_dnu = (s'Q D W) A,  P_nunu = sum_a A_a'(W'D'Q D W) A_a + w_nu,
    q_nu = sum_a A_a'((W'D'Qz) z_a + (W'D'Q W) A_a),
    const = 1/2 sum_a (z_a'(Z'Z) z_a + 2 A_a'(W'Qz) z_a + A_a'(W'Q W) A_a),

and the ZMP rows -half <= R_f^T (p(i) - c_f - [moves] d) <= half + s at the constrained samples i::

    p0(i) = Pz[i] z + (Pr[i] W) A,  nu column (Pr[i] D W) A,  the w, d and s columns of the phase.

A :class:`PhaseMaps` holds these phase matrices (and the constant parts of P, G); a cycle whose phase
was seen before costs a few products with (J, 2) and (4, 2) arrays. The result is the same QP as
``build_problem_cached`` on ``mpc_input_window``'s input, up to rounding (tests/test_qp_phase.py).
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from zmpmpc._ckernel import address
from zmpmpc.formulations.common import MPCInput, SupportArrays
from zmpmpc.qp.backends import gi_backend
from zmpmpc.qp.problem import Problem
from zmpmpc.qp.solve import DUAL_TOL, PRIMAL_TOL

#: the sample-time tolerance of FootstepPlan.step_index / reference_zmp
_EPS = 1e-9
#: phase times are compared in units of this [s] (the plans are on a 5 ms grid; 1e-9 s is far below it)
_KEY_RES = 1e-9


def phase_key(plan, t: float, T: float, H: int, half: np.ndarray, nu_max: int, next_side: str):
    """(key, n, k_hi) of the cycle at ``t`` or None when the fast path does not apply (a time-varying
    local ZMP, T_dl = 0, or t not in the single support of step n before its transition ramp).

    The key holds the step start times t_{n+1} .. t_{k_hi} relative to t (k_hi: the first start later
    than the horizon plus T_dl, or the end of the plan), whether the plan ends there, the durations
    that bound nu_max, the feet orientations of steps n .. k_hi - 1, T_dl, the half extents of the
    support rectangle, nu_max and the side of foot n+1: all W, s_step, the constrained samples and the
    landing rows depend on."""
    if plan.zmp_local_fn is not None or not plan.T_dl > 0:
        return None
    ts = plan.step_start_times()
    n_steps = ts.shape[0] - 1
    n = min(max(int(ts.searchsorted(t + _EPS, "right")) - 1, 0), n_steps - 1)
    if n + 1 >= n_steps:
        return None
    half_dl = plan.T_dl / 2
    if not (ts[n] + half_dl - 1e-9 <= t and t + T < ts[n + 1] - half_dl):
        return None
    k_hi = int(ts.searchsorted(t + H * T + plan.T_dl + _EPS, "right"))
    k_hi = min(max(k_hi, n + 2), n_steps)
    # t_n does not matter here; round() is np.rint's round-half-to-even, on a handful of Python floats
    rel = tuple([round((tk - t) / _KEY_RES) for tk in ts[n + 1:k_hi + 1].tolist()])
    th = plan.footsteps[n:k_hi, 2]
    key = (rel, k_hi == n_steps, float(plan.T_dl), th.tobytes(), float(half[0]), float(half[1]),
           int(nu_max), next_side)
    return key, n, k_hi


_FACTORS: dict[int, tuple] = {}


def _block_factor(cm, P_vv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(L, L^-1) of the Cholesky factor of P's constant leading block P_vv = blockdiag(Pww, Pww) of the condensed
    maps ``cm`` (the same in every phase of them: computed once per ``cm`` and held)."""
    got = _FACTORS.get(id(cm))
    if got is None or got[0] is not cm:
        L = np.linalg.cholesky(P_vv)
        got = (cm, L, np.linalg.inv(L))
        for a in got[1:]:
            a.setflags(write=False)
        if len(_FACTORS) > 16:
            _FACTORS.clear()
        _FACTORS[id(cm)] = got
    return got[1], got[2]


@dataclass(frozen=True)
class PhaseSettings:
    """The settings of a formulation's phase path (one per :class:`zmpmpc.formulations.mpc.MPCFormulation`): the
    horizon ``H`` [samples], the constrained-sample ``stride``, the sole ``margin`` of the ZMP rows [m], the largest
    extension ``nu_max`` [samples], the decision layout (``footstep``, ``duration``) and the cost ``weights``."""

    H: int
    stride: int
    margin: float
    nu_max: int
    footstep: bool
    duration: bool
    weights: Any


@dataclass(frozen=True)
class PhaseSpec:
    """What a phase's maps depend on besides the plan and the condensed maps: the horizon ``H`` [samples], the
    constrained-sample ``stride``, the sole's ``half`` extents shrunk by the margin (2,) [m], the largest
    extension ``nu_max`` [samples], the decision layout (``footstep``, ``duration``) and the cost ``weights``
    (:class:`zmpmpc.formulations.mpc.MPCWeights`)."""

    H: int
    stride: int
    half: np.ndarray
    nu_max: int
    footstep: bool
    duration: bool
    weights: Any


class PhaseMaps:
    """The phase matrices of one (phase key, condensed maps, layout): see the module docstring.

    Built from the plan at the first cycle of this phase: ``n`` the current step, ``k_hi`` the last
    start time in the key (steps n .. k_hi - 1 are the J columns of W); ``spec`` the settings
    (:class:`PhaseSpec`); ``landing_rows_G`` (4, 2) the landing rows' G_d of the stance orientation and side.
    The stages: the reference as W A (:meth:`_reference`), the constrained samples (:meth:`_samples`),
    the stacked products M (:meth:`_products`, :meth:`_products_h`), the constant parts of P, q, G and the
    bounds (:meth:`_constants`)."""

    def __init__(self, cm, plan, t: float, gains, n: int, k_hi: int, spec: PhaseSpec,
                 landing_rows_G: np.ndarray) -> None:
        grid = self._reference(plan, t, gains, spec, n, k_hi)
        theta = self._samples(plan, grid, n, k_hi, spec.stride, spec.H)
        work = self._products(cm, plan, n, theta, spec)
        self._constants(cm, spec, work, landing_rows_G)
        self.footstep, self.duration, self.H = spec.footstep, spec.duration, spec.H
        self.cm = cm  # P[:2nb, :2nb] = blockdiag(cm.Pww, cm.Pww) in every problem of this phase (P_vv_token)
        for arr in (self.W, self.s, self.DW, self.si, self.krel, self.moves):  # handed out through PhaseInput:
            arr.setflags(write=False)                                            # shared, read-only

    def _reference(self, plan, t: float, gains, spec: PhaseSpec, n: int, k_hi: int) -> tuple:
        """W (p_ref = W A over the horizon, Eqs. 12-14 as ``FootstepPlan.reference_zmp`` evaluates them), the
        ramp s into step n+1 (the window is before step n's own ramp), D W (the one-sample delay, f4) and the
        effective nu_max; returns (times, ts, n_steps, half_dl, T) for the later stages."""
        H = spec.H
        T = gains.T
        ts = plan.step_start_times()
        n_steps = ts.shape[0] - 1
        last = n_steps - 1
        J = k_hi - n
        self.n_steps_rel = J
        times = t + T * np.arange(H + 1)
        te = times + _EPS
        ni = np.clip(np.searchsorted(ts, te, side="right") - 1, 0, last)
        half_dl = plan.T_dl / 2.0
        into = (te - ts[ni] < half_dl) & (ni > 0)
        out_of = (ts[np.minimum(ni + 1, n_steps)] - te <= half_dl) & (ni < last) & ~into
        blend = into | out_of
        W = np.zeros((H + 1, J))
        rows = np.arange(H + 1)
        W[rows[~blend], ni[~blend] - n] = 1.0
        b = np.where(into, ni, ni + 1)[blend]
        r = np.clip((times[blend] - (ts[b] - half_dl)) / plan.T_dl, 0.0, 1.0)
        W[rows[blend], b - 1 - n] = 1.0 - r
        W[rows[blend], b - n] = r
        if W.shape[1] and (W[:, :].sum(axis=1).min() < 1 - 1e-12 or (ni - n).min() < 0):
            raise ValueError(f"phase maps: the horizon reaches before step {n} or past step {k_hi - 1}")
        s = np.minimum(np.maximum((times - (ts[n + 1] - half_dl)) / plan.T_dl, 0.0), 1.0)
        room = int(np.floor((plan.durations[n + 1] - plan.T_dl) / T + 1e-9))
        self.nu_max = nu_max_eff = max(0, min(int(spec.nu_max), room, gains.N))
        DW = np.zeros_like(W)
        if nu_max_eff >= 1:
            DW[1:] = W[:-1] - W[1:]
        self.W, self.s, self.DW = W, s, DW
        return times, ts, n_steps, half_dl, T

    def _samples(self, plan, grid: tuple, n: int, k_hi: int, stride: int, H: int) -> np.ndarray:
        """The constrained samples (``mpc_input_window``'s rule): ``si``, their step relative to n (``krel``),
        whether their foot moves with d (``moves``), ``K``; returns the feet's orientations theta (K,)."""
        times, ts, n_steps, half_dl, T = grid
        i_all = np.arange(stride, H + 1, stride)
        ti = times[i_all]
        k = np.minimum(np.maximum(np.searchsorted(ts, ti + _EPS, side="right") - 1, 0), n_steps - 1)
        lo, hi = ts[k] + half_dl, ts[k + 1] - half_dl
        keep = (lo - 1e-9 <= ti) & (ti <= hi + 1e-9) & (k >= n)
        keep &= ~((k == n + 1) & (ti < ts[n + 1] + half_dl + self.nu_max * T + 1e-9))
        kk = k[keep]
        if kk.size and kk.max() >= k_hi:
            raise ValueError(f"phase maps: a constrained sample lies in step {kk.max()} >= {k_hi}")
        self.si = i_all[keep]
        self.krel = kk - n
        self.moves = kk >= n + 1
        theta = plan.footsteps[kk, 2].astype(float)
        self.K = kk.size
        return theta

    def _products(self, cm, plan, n: int, theta: np.ndarray, spec: PhaseSpec) -> dict[str, Any]:
        """The products of the module docstring, stacked into one matrix M so that a cycle computes out = M U
        once, U = [A; F; z] ((2J + 4) x 2: anchors, feet positions x_f^k, state, one column per axis); rows whose
        quantity mixes the axes (R_f^T (...), the landing frame) come twice, once with the x weights and once
        with the y weights, and the cycle adds column x of the one to column y of the other. Returns the
        intermediate products the constant parts use."""
        from zmpmpc.formulations.mpc import Layout

        footstep, duration = spec.footstep, spec.duration
        J, K = self.n_steps_rel, self.K
        nb = cm.nb
        soft = spec.weights.w_slack is not None
        L = Layout(nb, footstep, duration, soft)
        self.L, self.nb, self.J, self.K = L, nb, J, K
        nU = 2 * J + 4
        cA, cz = slice(0, J), slice(2 * J, nU)
        Q, Kq, Qz = cm.Q, cm.K, cm.Qz
        idx = self.si - 1
        # every product in five: X = [W, s, D W] ((H+1) x (2J+1)) against Q, K, the rows of Pr and Q X, Qz
        X = np.empty((spec.H + 1, 2 * J + 1))
        X[:, :J], X[:, J], X[:, J + 1:] = self.W, self.s, self.DW
        cW, cs, cD = slice(0, J), J, slice(J + 1, 2 * J + 1)
        QX = Q @ X
        KX = Kq @ X
        PrX = cm.Pr[np.concatenate(([0], idx))] @ X                          # row 0: p(1); then the samples
        XQX = X.T @ QX
        XQz = X.T @ Qz
        PrXi = PrX[1:]
        Es = np.empty((K, 2, 2, 2))                                          # (K, r, sign, xy): +-R_f[:, r]
        c, sn = np.cos(theta), np.sin(theta)
        for sgn_i, sgn in enumerate((1.0, -1.0)):
            Es[:, 0, sgn_i, 0], Es[:, 0, sgn_i, 1] = sgn * c, sgn * sn
            Es[:, 1, sgn_i, 0], Es[:, 1, sgn_i, 1] = -sgn * sn, sgn * c
        Es = Es.reshape(4 * K, 2)                                            # rows (k, r, sign)
        rep = np.repeat(np.arange(K), 4)                                     # row -> constrained sample
        blocks: dict[str, np.ndarray] = {}
        Mqw = np.zeros((nb, nU))
        Mqw[:, cA], Mqw[:, cz] = KX[:, cW], cm.Kz
        blocks["qw"] = Mqw                                                   # q_w = Kz z + (K W) A
        Mp1 = np.zeros((2, nU))
        Mp1[0, cA], Mp1[0, cz] = PrX[0, cW], cm.Pz[0]                        # p(1) of the preview law
        Mp1[1, cA] = PrX[0, cD]                                              # d p(1) / d nu
        blocks["p1"] = Mp1
        self.Pr0s = float(PrX[0, cs])
        self.PvE0 = cm.PvE[0]
        if footstep:
            Mqd = np.zeros((1, nU))
            Mqd[0, cA], Mqd[0, cz] = XQX[cs, cW], XQz[cs]                    # q_d = s'Qz z + (s'Q W) A
            blocks["qd"] = Mqd
        if duration:
            Mkg = np.zeros((nb + 1, nU))
            Mkg[:nb, cA] = KX[:, cD]                                         # P_wnu = (K D W) A
            Mkg[nb, cA] = XQX[cs, cD]                                        # P_dnu = (s'Q D W) A
            blocks["kg"] = Mkg
            PrDW = PrXi[:, cD][rep]
            for a in range(2):                                               # G_nu = Es . (Pr_i D W) A
                Mg = np.zeros((4 * K, nU))
                Mg[:, cA] = Es[:, a, None] * PrDW
                blocks[f"gnu{a}"] = Mg
        work = dict(KX=KX, XQX=XQX, XQz=XQz, PrXi=PrXi, Es=Es, rep=rep, idx=idx, cs=cs, cW=cW, cD=cD)
        self._products_h(cm, plan, n, spec, blocks, work)
        return work

    def _products_h(self, cm, plan, n: int, spec: PhaseSpec, blocks: dict[str, np.ndarray],
                    work: dict[str, Any]) -> None:
        """The rows of h (ZMP rows half - Es . (Pz_i z + (Pr_i W) A - F[k]); the landing rows of Fig. 10 right,
        const +- (x0, l0)) and the quadratic forms sum_a U_a' C U_a (the constant, P_nunu - w_nu, q_nu) appended
        to ``blocks``; then M, its row slices ``rows`` and ``h_half``."""
        J, K, nU = self.J, self.K, 2 * self.J + 4
        cA, cF, cz = slice(0, J), slice(J, 2 * J), slice(2 * J, nU)
        Es, rep, idx, XQX, XQz = work["Es"], work["rep"], work["idx"], work["XQX"], work["XQz"]
        cW, cD = work["cW"], work["cD"]
        PrW, Pz_i = work["PrXi"][:, cW][rep], cm.Pz[idx][rep]
        sel = np.zeros((4 * K, J))
        sel[np.arange(4 * K), self.krel[rep]] = 1.0
        n_land = 4 if spec.footstep else 0
        ct, st = math.cos(float(plan.footsteps[n, 2])), math.sin(float(plan.footsteps[n, 2]))
        side = 1.0 if plan.sides[n + 1] == "left" else -1.0
        # x0 = R_n^T (x_f^{n+1} - x_f^n) . e_x, l0 = side * (...) . e_y, per world axis a
        loc = np.array([[ct, st], [-side * st, side * ct]])                  # (local axis, world axis)
        for a in range(2):
            Mh = np.zeros((4 * K + n_land, nU))
            Mh[:4 * K, cA] = -Es[:, a, None] * PrW
            Mh[:4 * K, cz] = -Es[:, a, None] * Pz_i
            Mh[:4 * K, cF] = Es[:, a, None] * sel
            if spec.footstep:
                dF = np.zeros(J)
                dF[0], dF[1] = -1.0, 1.0                                     # x_f^{n+1} - x_f^n
                for j, (ax, sg) in enumerate(((0, -1.0), (0, 1.0), (1, -1.0), (1, 1.0))):
                    Mh[4 * K + j, cF] = sg * loc[ax, a] * dF
            blocks[f"h{a}"] = Mh
        half = np.asarray(spec.half, float)
        self.h_half = np.repeat(half, 2)[None, :].repeat(K, axis=0).reshape(4 * K)
        Cc = np.zeros((nU, nU))
        Cc[cA, cA], Cc[cA, cz], Cc[cz, cA], Cc[cz, cz] = XQX[cW, cW], XQz[cW], XQz[cW].T, cm.ZZ
        quads = [Cc]
        if spec.duration:
            Cn = np.zeros((nU, nU))
            Cn[cA, cA] = XQX[cD, cD]
            Cq = np.zeros((nU, nU))
            Cq[cA, cA], Cq[cA, cz] = XQX[cD, cW], XQz[cD]
            quads += [Cn, Cq]
        blocks["quad"] = np.vstack(quads)
        self.n_quad = len(quads)
        self.rows: dict[str, slice] = {}
        o = 0
        for k_, v in blocks.items():
            self.rows[k_] = slice(o, o + v.shape[0])
            o += v.shape[0]
        self.M = np.vstack(list(blocks.values()))
        self.nU = nU
        work["n_land"] = n_land

    def _constants(self, cm, spec: PhaseSpec, work: dict[str, Any], landing_rows_G: np.ndarray) -> None:
        """The constant parts of P, q and G and the bounds, in ``build_problem_cached``'s layout and row order,
        and the ZMP rows' structure for ActiveSetMPC's dual-space loop (row j's v part is Es[j] (x) PvE[idx[j]])."""
        L, nb, K, weights = self.L, self.nb, self.K, spec.weights
        KX, XQX, PrXi, Es, rep, idx, cs = (work[k] for k in ("KX", "XQX", "PrXi", "Es", "rep", "idx", "cs"))
        n_land, soft = work["n_land"], L.soft
        n_var = L.n
        P = np.zeros((n_var, n_var))
        q = np.zeros(n_var)
        P[:nb, :nb] = cm.Pww
        P[nb:2 * nb, nb:2 * nb] = cm.Pww
        if spec.footstep:
            i_d = L.i_d
            Ks = KX[:, cs]
            P[:nb, i_d] = P[i_d, :nb] = Ks
            P[nb:2 * nb, i_d + 1] = P[i_d + 1, nb:2 * nb] = Ks
            P[i_d, i_d] = P[i_d + 1, i_d + 1] = float(XQX[cs, cs]) + weights.w_step
        if soft:
            P[L.i_s, L.i_s] = weights.w_slack
            q[L.i_s] = weights.w_slack_l1
        self.P0, self.q0 = P, q
        G = np.zeros((4 * K + n_land, n_var))
        Pv_i = cm.PvE[idx][rep]
        np.multiply(Es[:, 0, None], Pv_i, out=G[:4 * K, :nb])                # no temporaries (full f4: 520 x 160)
        np.multiply(Es[:, 1, None], Pv_i, out=G[:4 * K, nb:2 * nb])
        if spec.footstep:
            Prs = (PrXi[:, cs] - self.moves)[rep]
            G[:4 * K, L.i_d:L.i_d + 2] = Es * Prs[:, None]
            G[4 * K:, L.i_d:L.i_d + 2] = landing_rows_G
        if soft:
            G[:4 * K, L.i_s] = -1.0
        self.G0 = G
        self.zmp_rows = (idx[rep].astype(np.intp), np.ascontiguousarray(Es))
        for arr in self.zmp_rows:
            arr.setflags(write=False)
        self.lb = self.ub = None
        if spec.duration or soft:
            lb = np.full(n_var, -np.inf)
            ub = np.full(n_var, np.inf)
            if spec.duration:
                lb[L.i_nu], ub[L.i_nu] = 0.0, float(self.nu_max)
            if soft:
                lb[L.i_s] = 0.0
            self.lb, self.ub = lb, ub

    def __deepcopy__(self, memo: dict) -> "PhaseMaps":
        # never changed after it is built (its kernel arguments hold the addresses of its own arrays: a copy
        # would point at the original's), so a copy of whatever holds it shares it
        return self

    def nbytes(self) -> int:
        """Bytes of the arrays held."""
        return int(sum(v.nbytes for v in vars(self).values() if isinstance(v, np.ndarray)))

    def kernel_args(self, weights):
        """(layout, scalars, phase addresses) of this phase for the compiled cycle
        (:mod:`zmpmpc.formulations._phase_kernel`), made at the first call and held (with the Cholesky factor
        of P's constant leading block blockdiag(Pww, Pww) and its inverse), or None without the kernel."""
        w_nu = float(weights.w_nu) if self.duration else 0.0  # the one weight the kernel reads (P0 holds the rest)
        held = self.__dict__.get("_kargs")
        if held is not None and held[0] == w_nu:
            return held[1]
        from zmpmpc.formulations import _phase_kernel as pk
        from zmpmpc.qp.backends.gi_backend import MAX_ITER, TOL

        if pk.load() is None:
            return None
        L, nb, R = self.L, self.nb, self.rows
        k = 2 * nb
        L11, Linv11 = _block_factor(self.cm, self.P0[:k, :k])
        off = {name: (R[name].start if name in R else 0) for name in ("qw", "p1", "qd", "kg", "gnu0", "gnu1", "h0",
                                                                    "h1", "quad")}
        vals = dict(n=L.n, m=self.G0.shape[0], nU=self.nU, rows=self.M.shape[0], nb=nb, K4=4 * self.K,
                    n_land=self.G0.shape[0] - 4 * self.K, footstep=int(self.footstep), duration=int(self.duration),
                    i_d=L.i_d if self.footstep else 0, i_nu=L.i_nu if self.duration else 0, n_quad=self.n_quad,
                    k=k, nz=4 * self.K, **off)
        lay = np.array([vals[name] for name in pk.LAYOUT], np.int64)
        sc = np.array([w_nu, self.Pr0s, TOL, float(MAX_ITER)])
        M, PvE0 = np.ascontiguousarray(self.M), np.ascontiguousarray(self.PvE0, dtype=float)
        zidx, zE = self.zmp_rows
        PvE = np.ascontiguousarray(self.cm.PvE, dtype=float)
        if zidx.dtype != np.int64 or not zE.flags.c_contiguous or PvE.shape[1] != nb:  # not the kernel's zrows_t
            return None
        arrs = dict(M=M, P0=self.P0, q0=self.q0, G0=self.G0, h_half=self.h_half, lb=self.lb, ub=self.ub, PvE0=PvE0,
                    L11=L11, Linv11=Linv11, zidx=zidx, zE=zE, PvE=PvE)
        n, m, K4, H = L.n, self.G0.shape[0], 4 * self.K, PvE.shape[0]
        shapes = dict(M=(self.M.shape[0], self.nU), P0=(n, n), q0=(n,), G0=(m, n), h_half=(K4,), lb=(n,), ub=(n,),
                      PvE0=(nb,), L11=(k, k), Linv11=(k, k), zidx=(K4,), zE=(K4, 2), PvE=(H, nb))
        pa = np.array([0 if arrs[name] is None else
                       address(name, arrs[name], np.int64 if name == "zidx" else np.float64, shapes[name])
                       for name in pk.PHASE_ARRAYS], np.int64)
        size = (L.n, self.G0.shape[0], self.nU, self.M.shape[0])                  # the key of cycle_buffers
        args = (address("layout", lay, np.int64, (len(pk.LAYOUT),)), address("scalars", sc, np.float64, (4,)),
                address("phase addresses", pa, np.int64, (len(pk.PHASE_ARRAYS),)), size,
                (lay, sc, pa, arrs))  # the last: kept alive
        self._kargs = (w_nu, args)
        return args

    def problem(self, U: np.ndarray, area, weights, name: str) -> tuple[Problem, np.ndarray]:
        """(the QP of the cycle, out = M U) for U = [A; F; z] (module docstring) and the landing area
        ``area`` (its bounds enter h as constants)."""
        L, nb, K, R = self.L, self.nb, self.K, self.rows
        out = self.M @ U
        P = self.P0.copy()
        q = self.q0.copy()
        qw = out[R["qw"]]
        q[:nb], q[nb:2 * nb] = qw[:, 0], qw[:, 1]
        quad = (out[R["quad"]].reshape(self.n_quad, self.nU, 2) * U).sum(axis=(1, 2))
        G = self.G0.copy()
        h = out[R["h0"], 0] + out[R["h1"], 1]
        h[:4 * K] += self.h_half
        if self.footstep:
            i_d = L.i_d
            q[i_d:i_d + 2] = out[R["qd"]][0]
            h[4 * K:] += (area.x_max, -area.x_min, area.lateral_max, -area.lateral_min)
            if h[4 * K] < -h[4 * K + 1] or h[4 * K + 2] < -h[4 * K + 3]:  # StepOffsetBox's check
                raise ValueError(f"StepOffsetBox must be non-empty (forward >= -back, outward >= -inward), got "
                                 f"forward = {h[4 * K]}, back = {h[4 * K + 1]}, outward = {h[4 * K + 2]}, "
                                 f"inward = {h[4 * K + 3]}")
        if self.duration:
            i_nu = L.i_nu
            kg = out[R["kg"]]
            P[:nb, i_nu] = P[i_nu, :nb] = kg[:nb, 0]
            P[nb:2 * nb, i_nu] = P[i_nu, nb:2 * nb] = kg[:nb, 1]
            if self.footstep:
                P[L.i_d:L.i_d + 2, i_nu] = P[i_nu, L.i_d:L.i_d + 2] = kg[nb]
            P[i_nu, i_nu] = quad[1] + weights.w_nu
            q[i_nu] = quad[2]
            if K:
                G[:4 * K, i_nu] = out[R["gnu0"], 0] + out[R["gnu1"], 1]
        m_rows = G.shape[0]
        lb = None if self.lb is None else self.lb.copy()
        ub = None if self.ub is None else self.ub.copy()
        pr = Problem.unchecked(P=P, q=q, G=G if m_rows else None, h=h if m_rows else None, lb=lb, ub=ub,
                               name=name, meta=dict(H=self.H, nb=nb, const=0.5 * float(quad[0]),
                                                    footstep=self.footstep, duration=self.duration, soft=L.soft,
                                                    P_vv_token=self.cm, zmp_rows=self.zmp_rows))
        return pr, out

    def first_zmp(self, x: np.ndarray, out: np.ndarray):
        """(d, nu, p(k_s+1)) of a solution x (:func:`zmpmpc.formulations.mpc.first_zmp`):
        p(1) = Pz[0] z + Pr[0] (W A + s d + D W A nu) + PvE[0] w (Eq. 9 with the optimised u(k_s))."""
        L, nb = self.L, self.nb
        d = x[L.i_d:L.i_d + 2].copy() if self.footstep else np.zeros(2)
        nu = float(x[L.i_nu]) if self.duration else 0.0
        p1o = out[self.rows["p1"]]
        p1 = p1o[0] + self.Pr0s * d + nu * p1o[1] + x[:2 * nb].reshape(2, nb) @ self.PvE0
        return d, nu, p1


class PhaseCache:
    """:class:`PhaseMaps` per phase key, bounded by ``max_bytes`` of held arrays (cleared when over).

    A cache of a pure function of the key, shared in the process (:func:`shared_cache`): a copy of an adjuster
    (``copy.deepcopy``, e.g. a paused run's snapshot) shares it instead of copying it (``__deepcopy__``)."""

    def __deepcopy__(self, memo: dict) -> "PhaseCache":
        return self

    def __init__(self, max_bytes: int = 128 * 2**20, cm: object = None) -> None:
        self.max_bytes = int(max_bytes)
        self.maps: dict = {}
        self.bytes = 0
        self.hits = self.misses = 0
        #: the plans prepared into this cache (MPCFormulation.prepare's marks: fingerprint, sole, cycles)
        self.prepared: set = set()
        #: the condensed maps these phases are products of (:func:`shared_cache`; None: not tied to any)
        self.cm: object = cm

    def get(self, key, build):
        pm = self.maps.get(key)
        if pm is None:
            self.misses += 1
            pm = build()
            size = pm.nbytes()
            if self.bytes + size > self.max_bytes:
                self.maps.clear()
                self.bytes = 0
            self.maps[key] = pm
            self.bytes += size
        else:
            self.hits += 1
        return pm


#: one PhaseCache per (condensed maps, formulation settings), shared by every formulation object with
#: those settings in the process (as ``mpc.condensed_maps`` is): a push table makes a new adjuster per
#: rollout, and the phases of one gait recur in every rollout
_SHARED: dict[tuple, PhaseCache] = {}


def shared_cache(cm, settings: tuple) -> PhaseCache:
    """The process-wide :class:`PhaseCache` of these condensed maps and ``settings`` (hashable: H,
    stride, margin, nu_max, weights, flags)."""
    key = (id(cm), settings)
    c = _SHARED.get(key)
    if c is None or c.cm is not cm:
        if len(_SHARED) > 16:
            _SHARED.clear()
        c = _SHARED[key] = PhaseCache(cm=cm)
    return c


class PhaseInput(MPCInput):
    """The :class:`MPCInput` of a cycle built from phase maps, with p_ref = W A, g_time = (D W) A, the
    constrained samples and the poses of feet n and n+1 computed on first access (the fast decode needs none
    of them)."""

    def __init__(self, pm: PhaseMaps, A: np.ndarray, feet: np.ndarray, n: int, state, t: float, T: float,
                 ts: np.ndarray, **fields) -> None:
        self.__dict__.update(fields)
        self._pm, self._A, self._feet, self._n, self._state, self._t, self._T, self._ts = pm, A, feet, n, state, t, \
            T, ts

    def __getattr__(self, name: str):
        pm = self.__dict__.get("_pm")
        if pm is None:
            raise AttributeError(name)
        n = self._n
        if name == "stance":
            v = self._feet[n].copy()
        elif name == "next_pose":
            v = self._feet[n + 1].copy()
        elif name == "delta_x_next":
            v = self._feet[n + 1, :2] - self._feet[n, :2]
        elif name == "m":
            v = int(round((float(self._ts[n + 1]) - self._t) / self._T))
        elif name == "p_ref":
            v = pm.W @ self._A
        elif name == "g_time":
            v = pm.DW @ self._A
        elif name == "s_step":
            v = pm.s
        elif name == "supports":
            kk = self._n + pm.krel
            halves = np.empty((pm.K, 2))
            halves[:] = pm.half
            v = SupportArrays(i=pm.si, center=self._feet[kk, :2], theta=self._feet[kk, 2].astype(float), half=halves,
                              moves=pm.moves)
        elif name == "q0":
            v = np.array(self._state.q, float)
        elif name == "u_prev":
            v = np.array(self._state.u_prev, float)
        else:
            raise AttributeError(name)
        self.__dict__[name] = v
        return v


def plan_fingerprint(plan) -> tuple:
    """What the phase keys of ``plan``'s cycles depend on (step times and orientations, sides, T_dl, t0): equal
    fingerprints, equal keys at equal cycle times."""
    return (plan.footsteps[:, 2].tobytes(), plan.durations.tobytes(), tuple(plan.sides), float(plan.T_dl),
            float(plan.t0), plan.zmp_local_fn is None)


def maps_of(cache: PhaseCache, cm, plan, t: float, gains, sole, n: int, settings: PhaseSettings):
    """(PhaseMaps, n, k_hi, side) of the cycle at ``t`` in step ``n`` of ``plan`` (the maps built and cached at the
    phase's first cycle), or None outside the fast path's phase."""
    H, nu_max = settings.H, settings.nu_max
    half = sole.half_extents(settings.margin)
    if n + 1 >= plan.n_steps:
        return None
    side = plan.sides[n + 1]
    got = phase_key(plan, t, gains.T, H, half, nu_max, side)
    if got is None or got[1] != n:
        return None
    key, n, k_hi = got
    feet = plan.footsteps

    def make():
        c, sn = math.cos(float(feet[n, 2])), math.sin(float(feet[n, 2]))
        sign = 1.0 if side == "left" else -1.0
        Gd = np.array([[c, sn], [-c, -sn], [-sn * sign, c * sign], [sn * sign, -c * sign]])
        spec = PhaseSpec(H=H, stride=settings.stride, half=half, nu_max=nu_max, footstep=settings.footstep,
                         duration=settings.duration, weights=settings.weights)
        pm = PhaseMaps(cm, plan, t, gains, n, k_hi, spec, landing_rows_G=Gd)
        pm.half = np.array(half, float)
        return pm

    return cache.get(key, make), n, k_hi, side


def _phase_of(cache: PhaseCache, cm, ctx, settings: PhaseSettings):
    """(PhaseMaps, U, A, n, side) of the cycle ``ctx`` (:func:`maps_of` and U = [A; F; z]), or None outside the
    fast path's phase."""
    plan = ctx.plan
    got = maps_of(cache, cm, plan, ctx.t, ctx.gains, ctx.sole, ctx.step, settings)
    if got is None:
        return None
    pm, n, k_hi, side = got
    feet = plan.footsteps
    J = k_hi - n
    U = np.empty((2 * J + 4, 2))
    A = plan.anchors()[n:k_hi]
    U[:J] = A
    U[J:2 * J] = feet[n:k_hi, :2]
    U[2 * J:2 * J + 3] = ctx.state.q
    U[2 * J + 3] = ctx.state.u_prev
    return pm, U, A, n, side


def _phase_input(pm: PhaseMaps, ctx, A: np.ndarray, n: int, side: str, H: int, stride: int, out: np.ndarray,
                 **meta) -> "PhaseInput":
    plan, t = ctx.plan, ctx.t
    return PhaseInput(pm, A, plan.footsteps, n, ctx.state, t, ctx.gains.T, plan.step_start_times(), next_side=side,
                      nu_max=pm.nu_max,
                      meta=dict(t=t, step=n, H=H, stride=stride, phase_maps=pm, phase_out=out, **meta))


def build_phase(cache: PhaseCache, cm, ctx, settings: PhaseSettings, area, name: str):
    """(Problem, PhaseInput) of the cycle ``ctx`` from the cached phase maps, or None outside the fast
    path's phase (then the caller builds through ``mpc_input_from_plan`` / ``mpc_input_window``).
    The PhaseInput is the cycle's :class:`MPCInput` (p_ref = W A, s_step, g_time = (D W) A and the
    constrained samples as ``mpc_input_window`` gives them, up to rounding)."""
    got = _phase_of(cache, cm, ctx, settings)
    if got is None:
        return None
    pm, U, A, n, side = got
    pr, out = pm.problem(U, area, settings.weights, name)
    pr.meta["t_index"] = int(round(ctx.t / ctx.gains.T))  # the cycle's sample index (mpc_active_set.codes_of)
    return pr, _phase_input(pm, ctx, A, n, side, settings.H, settings.stride, out)


class CycleBuffers:
    """The compiled cycle's buffers for one size (n, m, nU, rows of M), their addresses computed once
    (``ndarray.ctypes.data`` is a costly call; docs/qp.md, "History"). Held per thread and size
    (:func:`cycle_buffers`): every call overwrites them, and what a cycle returns is copied out."""

    def __init__(self, lib, n: int, m: int, nU: int, rows: int) -> None:
        from zmpmpc.formulations import _phase_kernel as pk

        sizes = np.zeros(2, np.int64)
        lib.zmpmpc_gi_work_sizes(n, m, 0, sizes.ctypes.data)
        self.U, self.area, self.out = np.empty((nU, 2)), np.empty(4), np.empty((rows, 2))
        self.P, self.q, self.G, self.h = np.empty((n, n)), np.empty(n), np.empty((m, n)), np.empty(m)
        self.work, self.iwork = np.empty(int(sizes[0])), np.empty(int(sizes[1]), np.intc)
        self.x, self.z, self.z_box = np.empty(n), np.empty(m), np.empty(n)
        self.res, self.io, self.dec = np.empty(5), np.zeros(2, np.int64), np.empty(6)
        shapes = dict(U=(nU, 2), area=(4,), out=(rows, 2), P=(n, n), q=(n,), G=(m, n), h=(m,),
                      work=(int(sizes[0]),), iwork=(int(sizes[1]),), x=(n,), z=(m,), z_box=(n,), res=(5,), io=(2,),
                      dec=(6,))
        self.wa = np.array([address(name, getattr(self, name), np.intc if name == "iwork" else
                                    np.int64 if name == "io" else np.float64, shapes[name])
                            for name in pk.CYCLE_ARRAYS], np.int64)
        self.wa_ptr = address("cycle addresses", self.wa, np.int64, (len(pk.CYCLE_ARRAYS),))
        self.fn = lib.zmpmpc_phase_cycle


_TLS = threading.local()


def cycle_buffers(key: tuple[int, int, int, int]) -> CycleBuffers:
    """This thread's :class:`CycleBuffers` of size ``key`` = (n, m, nU, rows) (made at the first use)."""
    held: dict | None = getattr(_TLS, "buffers", None)
    if held is None:
        held = _TLS.buffers = {}
    buf = held.get(key)
    if buf is None:
        from zmpmpc.formulations import _phase_kernel as pk

        if len(held) > 64:
            held.clear()
        buf = held[key] = CycleBuffers(pk.load(), *key)
    return buf


def solve_phase(cache: PhaseCache, cm, ctx, settings: PhaseSettings, area, name: str):
    """(Problem, PhaseInput, Solution) of the cycle ``ctx``: :func:`build_phase`'s QP built, solved by the
    Goldfarb-Idnani method and checked (:mod:`zmpmpc.qp.backends.gi_backend`'s formulas) in one compiled call
    (:mod:`zmpmpc.formulations._phase_kernel`), the decision (d, nu, p(k_s+1)) in ``PhaseInput.meta["first_zmp"]``;
    None outside the fast path's phase or without the kernel. ValueError as :meth:`PhaseMaps.problem` for an
    empty landing box."""
    got = _phase_of(cache, cm, ctx, settings)
    if got is None:
        return None
    pm, U, A, n, side = got
    H, stride, footstep, duration = settings.H, settings.stride, settings.footstep, settings.duration
    args = pm.kernel_args(settings.weights)
    if args is None:
        return None
    buf = cycle_buffers(args[3])
    buf.U[:] = U
    if footstep:
        buf.area[:] = (area.x_max, -area.x_min, area.lateral_max, -area.lateral_min)
    t0 = time.perf_counter()
    rc = buf.fn(args[0], args[1], args[2], buf.wa_ptr)
    dt = time.perf_counter() - t0
    if rc == 4:
        h = buf.h[4 * pm.K:]
        raise ValueError(f"StepOffsetBox must be non-empty (forward >= -back, outward >= -inward), got "
                         f"forward = {h[0]}, back = {h[1]}, outward = {h[2]}, inward = {h[3]}")
    dec = buf.dec.tolist()  # [d_x, d_y, nu, p1_x, p1_y, const]
    pr = Problem.unchecked(P=buf.P.copy(), q=buf.q.copy(), G=buf.G.copy(), h=buf.h.copy(),
                           lb=None if pm.lb is None else pm.lb.copy(), ub=None if pm.ub is None else pm.ub.copy(),
                           name=name, meta=dict(H=H, nb=pm.nb, const=dec[5], footstep=footstep, duration=duration,
                                                soft=pm.L.soft, P_vv_token=pm.cm, zmp_rows=pm.zmp_rows,
                                                t_index=int(round(ctx.t / ctx.gains.T))))
    boxed = pm.lb is not None or pm.ub is not None
    run = gi_backend.KernelRun(rc, buf.x.copy(), buf.z.copy(), None, buf.z_box.copy() if boxed else None,
                               buf.res.tolist(), buf.io.tolist(), dt)
    sol = gi_backend.solution_of(run, PRIMAL_TOL, DUAL_TOL)
    if rc != 0:
        return pr, _phase_input(pm, ctx, A, n, side, H, stride, buf.out.copy()), sol
    inp = _phase_input(pm, ctx, A, n, side, H, stride, buf.out.copy(),
                       first_zmp=(dec[:2], dec[2], dec[3:5]))
    return pr, inp, sol
