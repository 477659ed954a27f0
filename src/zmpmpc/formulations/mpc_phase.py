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

The designed reference is linear in the anchors with weights of the phase only (Eqs. 12-14):
    p_ref(i) = a_{n_i}                                      outside the transitions,
    p_ref(i) = (1 - r_i) a_{b-1} + r_i a_b,  r_i = clip((t_i - (t_b - T_dl/2)) / T_dl, 0, 1)  inside,
so p_ref = W A with W (H+1, J) of the phase and A (J, 2) the anchors of steps n .. n+J-1. Likewise
s_step (the ramp into step n+1, Eq. 13: d p_ref / d x_f^{n+1} with the later steps moved along,
Eq. 15) is of the phase alone, and g_time (one sample of extension with the later steps delayed:
the reference delayed by one sample, ``mpc_input_window``) is g = D p_ref = (D W) A, D the
one-sample backward difference. With the condensed maps of :class:`zmpmpc.formulations.mpc.CondensedMaps`
(residual r_a = Mw w_a + R (p_a + s d_a + g_a nu) + Z z_a, Q = R'R, K = Mw'R, Kz = Mw'Z, Qz = R'Z)
every product of ``build_problem_cached`` factors into a phase matrix times A or z:
    q_w = Kz z + (K W) A,  q_d = s'Qz z + (s'Q W) A,  P_wd = K s,  P_dd = s'Q s + w_step,
    P_wnu = (K D W) A,  P_dnu = (s'Q D W) A,  P_nunu = sum_a A_a'(W'D'Q D W) A_a + w_nu,
    q_nu = sum_a A_a'((W'D'Qz) z_a + (W'D'Q W) A_a),
    const = 1/2 sum_a (z_a'(Z'Z) z_a + 2 A_a'(W'Qz) z_a + A_a'(W'Q W) A_a),
and the ZMP rows -half <= R_f^T (p(i) - c_f - [moves] d) <= half + s at the constrained samples i:
    p0(i) = Pz[i] z + (Pr[i] W) A,  nu column (Pr[i] D W) A,  the w, d and s columns of the phase.
A :class:`PhaseMaps` holds these phase matrices (and the constant parts of P, G); a cycle whose phase
was seen before costs a few products with (J, 2) and (4, 2) arrays. The result is the same QP as
``build_problem_cached`` on ``mpc_input_window``'s input, up to rounding (tests/test_qp_phase.py).
"""

from __future__ import annotations

import math

import numpy as np

from zmpmpc.formulations.common import MPCInput, SupportArrays
from zmpmpc.qp.problem import Problem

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
    n = min(max(int(np.searchsorted(ts, t + _EPS, side="right")) - 1, 0), n_steps - 1)
    if n + 1 >= n_steps:
        return None
    half_dl = plan.T_dl / 2
    if not (ts[n] + half_dl - 1e-9 <= t and t + T < ts[n + 1] - half_dl):
        return None
    k_hi = int(np.searchsorted(ts, t + H * T + plan.T_dl + _EPS, side="right"))
    k_hi = min(max(k_hi, n + 2), n_steps)
    rel = np.rint((ts[n + 1:k_hi + 1] - t) / _KEY_RES).astype(np.int64)  # t_n does not matter here
    th = plan.footsteps[n:k_hi, 2]
    key = (rel.tobytes(), k_hi == n_steps, float(plan.T_dl), th.tobytes(), float(half[0]), float(half[1]),
           int(nu_max), next_side)
    return key, n, k_hi


class PhaseMaps:
    """The phase matrices of one (phase key, condensed maps, layout): see the module docstring.

    Built from the plan at the first cycle of this phase: ``n`` the current step, ``k_hi`` the last
    start time in the key (steps n .. k_hi - 1 are the J columns of W)."""

    def __init__(self, cm, plan, t: float, gains, H: int, n: int, k_hi: int, *, stride: int, half: np.ndarray,
                 nu_max: int, footstep: bool, duration: bool, weights, landing_rows_G: np.ndarray) -> None:
        from zmpmpc.formulations.mpc import Layout

        T = gains.T
        ts = plan.step_start_times()
        n_steps = ts.shape[0] - 1
        last = n_steps - 1
        J = k_hi - n
        self.n_steps_rel = J
        times = t + T * np.arange(H + 1)
        # W: p_ref = W A, Eqs. (12)-(14) as FootstepPlan.reference_zmp evaluates them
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
        # s_step: the ramp into step n+1 (the window is before step n's own ramp)
        s = np.minimum(np.maximum((times - (ts[n + 1] - half_dl)) / plan.T_dl, 0.0), 1.0)
        room = int(np.floor((plan.durations[n + 1] - plan.T_dl) / T + 1e-9))
        self.nu_max = nu_max_eff = max(0, min(int(nu_max), room, gains.N))
        DW = np.zeros_like(W)
        if nu_max_eff >= 1:
            DW[1:] = W[:-1] - W[1:]
        self.W, self.s, self.DW = W, s, DW
        # constrained samples (mpc_input_window's rule)
        i_all = np.arange(stride, H + 1, stride)
        ti = times[i_all]
        k = np.minimum(np.maximum(np.searchsorted(ts, ti + _EPS, side="right") - 1, 0), n_steps - 1)
        lo, hi = ts[k] + half_dl, ts[k + 1] - half_dl
        keep = (lo - 1e-9 <= ti) & (ti <= hi + 1e-9) & (k >= n)
        keep &= ~((k == n + 1) & (ti < ts[n + 1] + half_dl + nu_max_eff * T + 1e-9))
        kk = k[keep]
        if kk.size and kk.max() >= k_hi:
            raise ValueError(f"phase maps: a constrained sample lies in step {kk.max()} >= {k_hi}")
        self.si = i_all[keep]
        self.krel = kk - n
        self.moves = kk >= n + 1
        theta = plan.footsteps[kk, 2].astype(float)
        K = kk.size
        self.K = K
        # the products (module docstring)
        Q, Kq = cm.Q, cm.K
        QW = Q @ W
        self.KW = Kq @ W
        self.Ks = Kq @ s
        Qs = Q @ s
        self.sQs = float(s @ Qs)
        self.sQz = s @ cm.Qz
        self.sQW = Qs @ W
        self.WQz = W.T @ cm.Qz
        self.WQW = W.T @ QW
        self.duration = duration
        if duration:
            QDW = Q @ DW
            self.KDW = Kq @ DW
            self.sQDW = Qs @ DW
            self.DQD = DW.T @ QDW
            self.DWQz = DW.T @ cm.Qz
            self.DWQW = DW.T @ QW
        idx = self.si - 1
        self.Pz_i = cm.Pz[idx]
        self.PrW_i = cm.Pr[idx] @ W
        self.PrDW_i = cm.Pr[idx] @ DW
        self.Pz0, self.Pr0, self.PvE0 = cm.Pz[0], cm.Pr[0], cm.PvE[0]
        # the constant parts of P and G, in build_problem_cached's layout and row order
        nb = cm.nb
        soft = weights.w_slack is not None
        L = Layout(nb, footstep, duration, soft)
        self.L, self.nb = L, nb
        n_var = L.n
        P = np.zeros((n_var, n_var))
        q = np.zeros(n_var)
        P[:nb, :nb] = cm.Pww
        P[nb:2 * nb, nb:2 * nb] = cm.Pww
        if footstep:
            i_d = L.i_d
            P[:nb, i_d] = P[i_d, :nb] = self.Ks
            P[nb:2 * nb, i_d + 1] = P[i_d + 1, nb:2 * nb] = self.Ks
            P[i_d, i_d] = P[i_d + 1, i_d + 1] = self.sQs + weights.w_step
        if soft:
            P[L.i_s, L.i_s] = weights.w_slack
            q[L.i_s] = weights.w_slack_l1
        self.P0, self.q0 = P, q
        c, sn = np.cos(theta), np.sin(theta)
        Ev = np.empty((K, 2, 2))                                             # (K, r, xy): columns of R_f
        Ev[:, 0, 0], Ev[:, 0, 1], Ev[:, 1, 0], Ev[:, 1, 1] = c, sn, -sn, c
        sg = np.array([1.0, -1.0])
        self.Es = Ev[:, :, None, :] * sg[None, None, :, None]                # (K, r, sign, xy)
        n_land = 4 if footstep else 0
        G = np.zeros((4 * K + n_land, n_var))
        Pv_i = cm.PvE[idx]
        G[:4 * K, :nb] = (self.Es[..., 0, None] * Pv_i[:, None, None, :]).reshape(4 * K, nb)
        G[:4 * K, nb:2 * nb] = (self.Es[..., 1, None] * Pv_i[:, None, None, :]).reshape(4 * K, nb)
        if footstep:
            Prs = cm.Pr[idx] @ s
            G[:4 * K, L.i_d:L.i_d + 2] = (self.Es * (Prs - self.moves)[:, None, None, None]).reshape(4 * K, 2)
            G[4 * K:, L.i_d:L.i_d + 2] = landing_rows_G
        if soft:
            G[:4 * K, L.i_s] = -1.0
        self.G0 = G
        self.half_flat = np.repeat(np.asarray(half, float)[None, :, None], 2, axis=2).repeat(K, axis=0).reshape(4 * K)
        self.Es_flat = self.Es.reshape(4 * K, 2)
        self.lb = self.ub = None
        if duration or soft:
            lb = np.full(n_var, -np.inf)
            ub = np.full(n_var, np.inf)
            if duration:
                lb[L.i_nu], ub[L.i_nu] = 0.0, float(nu_max_eff)
            if soft:
                lb[L.i_s] = 0.0
            self.lb, self.ub = lb, ub
        for a in (self.lb, self.ub):
            if a is not None:
                a.setflags(write=False)
        self.footstep = footstep
        self.ZZ = cm.ZZ
        self.Kz = cm.Kz
        self.Qz = cm.Qz
        self.H = H

    def problem(self, A: np.ndarray, z: np.ndarray, centers: np.ndarray, landing_h: np.ndarray | None,
                weights, name: str) -> Problem:
        """The QP of the cycle with anchors ``A`` (J, 2), state ``z`` (4, 2), rectangle centres
        ``centers`` (K, 2) of the constrained samples and the landing offsets ``landing_h`` (4,)."""
        L, nb, K = self.L, self.nb, self.K
        P = self.P0.copy()
        q = self.q0.copy()
        QW = self.Kz @ z + self.KW @ A                    # (nb, 2): Mw'(Z z_a + R p_a)
        q[:nb], q[nb:2 * nb] = QW[:, 0], QW[:, 1]
        zA = z.T                                          # (2, 4)
        const = 0.5 * float(np.sum(z * (self.ZZ @ z)) + 2.0 * np.sum(A * (self.WQz @ z)) + np.sum(A * (self.WQW @ A)))
        if self.footstep:
            q[L.i_d:L.i_d + 2] = zA @ self.sQz + A.T @ self.sQW
        G = self.G0.copy()
        h = np.empty(G.shape[0])
        if self.duration:
            i_nu = L.i_nu
            Kg = self.KDW @ A
            P[:nb, i_nu] = P[i_nu, :nb] = Kg[:, 0]
            P[nb:2 * nb, i_nu] = P[i_nu, nb:2 * nb] = Kg[:, 1]
            if self.footstep:
                P[L.i_d:L.i_d + 2, i_nu] = P[i_nu, L.i_d:L.i_d + 2] = self.sQDW @ A
            P[i_nu, i_nu] = float(np.sum(A * (self.DQD @ A))) + weights.w_nu
            q[i_nu] = float(np.sum(A * (self.DWQz @ z + self.DWQW @ A)))
            if K:
                G[:4 * K, i_nu] = (self.Es_flat.reshape(K, 4, 2) * (self.PrDW_i @ A)[:, None, :]).sum(-1).reshape(4 * K)
        if K:
            p0 = self.Pz_i @ z + self.PrW_i @ A                             # (K, 2) preview-law ZMP
            h[:4 * K] = self.half_flat - (self.Es_flat.reshape(K, 4, 2) * (p0 - centers)[:, None, :]).sum(-1).reshape(4 * K)
        if self.footstep:
            h[4 * K:] = landing_h
        return Problem.unchecked(P=P, q=q, G=G if G.shape[0] else None, h=h if G.shape[0] else None,
                                 lb=self.lb, ub=self.ub, name=name,
                                 meta=dict(H=self.H, nb=nb, const=const, footstep=self.footstep,
                                           duration=self.duration, soft=L.soft))


def landing_offsets(area, stance: np.ndarray, next_xy: np.ndarray, sign: float) -> np.ndarray:
    """h_d of ``LandingArea.offset_box(stance, next_xy, side).rows``: (forward, back, outward, inward)
    = (x_max - x0, x0 - x_min, lateral_max - l0, l0 - lateral_min) with (x0, l0) the planned landing
    point in the stance frame (Fig. 10, right)."""
    c, s = math.cos(float(stance[2])), math.sin(float(stance[2]))
    dx, dy = float(next_xy[0]) - float(stance[0]), float(next_xy[1]) - float(stance[1])
    x0 = c * dx + s * dy
    l0 = sign * (-s * dx + c * dy)
    h = np.array([area.x_max - x0, x0 - area.x_min, area.lateral_max - l0, l0 - area.lateral_min])
    if h[0] < -h[1] or h[2] < -h[3]:  # StepOffsetBox's check (the QP adjuster falls back on it)
        raise ValueError(f"StepOffsetBox must be non-empty (forward >= -back, outward >= -inward), got forward = "
                         f"{h[0]}, back = {h[1]}, outward = {h[2]}, inward = {h[3]}")
    return h


class PhaseCache:
    """:class:`PhaseMaps` per phase key for one formulation (bounded; cleared when full)."""

    def __init__(self, max_size: int = 512) -> None:
        self.max_size = int(max_size)
        self.maps: dict = {}
        self.hits = self.misses = 0

    def get(self, key, build):
        pm = self.maps.get(key)
        if pm is None:
            self.misses += 1
            if len(self.maps) >= self.max_size:
                self.maps.clear()
            pm = self.maps[key] = build()
        else:
            self.hits += 1
        return pm


def build_phase(cache: PhaseCache, cm, ctx, H: int, *, stride: int, margin: float, nu_max: int, footstep: bool,
                duration: bool, weights, area, name: str):
    """(Problem, MPCInput) of the cycle ``ctx`` from the cached phase maps, or None outside the fast
    path's phase (then the caller builds through ``mpc_input_from_plan`` / ``mpc_input_window``).
    The MPCInput carries p_ref = W A, s_step, g_time = (D W) A and the constrained samples, as
    ``mpc_input_window`` gives them (up to rounding)."""
    plan, t, gains = ctx.plan, ctx.t, ctx.gains
    half = ctx.sole.half_extents(margin)
    n_guess = ctx.step
    side = plan.sides[n_guess + 1] if n_guess + 1 < plan.n_steps else ""
    got = phase_key(plan, t, gains.T, H, half, nu_max, side)
    if got is None:
        return None
    key, n, k_hi = got
    if n != n_guess:
        return None
    feet = plan.footsteps
    stance = feet[n]
    sign = 1.0 if side == "left" else -1.0
    c, sn = math.cos(float(stance[2])), math.sin(float(stance[2]))

    def make():
        Gd = np.array([[c, sn], [-c, -sn], [-sn * sign, c * sign], [sn * sign, -c * sign]])
        return PhaseMaps(cm, plan, t, gains, H, n, k_hi, stride=stride, half=half, nu_max=nu_max,
                         footstep=footstep, duration=duration, weights=weights, landing_rows_G=Gd)

    pm = cache.get(key, make)
    A = plan.anchors()[n:k_hi]
    z = np.empty((4, 2))
    z[:3] = ctx.state.q
    z[3] = ctx.state.u_prev
    centers = feet[n + pm.krel, :2]
    lh = landing_offsets(area, stance, feet[n + 1, :2], sign) if footstep else None
    pr = pm.problem(A, z, centers, lh, weights, name)
    p_ref = pm.W @ A
    g_time = pm.DW @ A
    K = pm.K
    halves = np.empty((K, 2))
    halves[:] = half
    sup = SupportArrays(i=pm.si, center=centers, theta=feet[n + pm.krel, 2].astype(float), half=halves,
                        moves=pm.moves)
    m = int(round((plan.step_start_times()[n + 1] - t) / gains.T))
    inp = MPCInput(q0=np.array(ctx.state.q, float), u_prev=np.array(ctx.state.u_prev, float), p_ref=p_ref,
                   s_step=pm.s, g_time=g_time, supports=sup, stance=stance.copy(), next_pose=feet[n + 1].copy(),
                   next_side=side, m=m, delta_x_next=feet[n + 1, :2] - stance[:2], nu_max=pm.nu_max,
                   meta=dict(t=t, step=n, H=H, stride=stride, phase_maps=pm))
    return pr, inp
