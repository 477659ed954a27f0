"""The ZMP MPC family f2/f3/f4 (one builder with switches; each fN module documents its case).

Decision vector (in this order, absent parts dropped)::

    x = [w_x (n_b), w_y (n_b), d (2) if footstep, nu (1) if duration, s (1) if soft]

with du_axis = E w_axis (move blocking, E = I without it), d the offset of footstep n+1 [m]
(world frame), nu the extension of step n [samples, continuous], s >= 0 the slack of the
soft ZMP constraints.

Cost (Eq. 7 divided by 2 R1, constants dropped):
    1/2 ||p_free + D E w - p_ref - s_step d - g_time nu||^2 + 1/2 (R2/R1) ||E w||^2
        + 1/2 w_step ||d||^2 + 1/2 w_nu nu^2 + 1/2 w_slack s^2 + w_slack_l1 s
Constraints:
    support: -half <= R_f^T (p(i) - c_f - [f moves with d] d) <= half + s   (constrained i)
    landing: G_d d <= h_d                                                   (StepOffsetBox)
    0 <= nu <= nu_max,  s >= 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np

from zmpmpc.formulations import _reference
from zmpmpc.formulations.base import ZERO_NU, Formulation, Posed, decision_to_adjustment, landing_area_of
from zmpmpc.formulations import mpc_phase
from zmpmpc.formulations.common import MPCInput, SupportArrays, blocking_matrix, closed_loop
from zmpmpc.footsteps import rotation as rot
from zmpmpc.landing import StepOffsetBox
from zmpmpc.qp.problem import Problem



class Flags(TypedDict):
    """Which decision variables a formulation adds: the next-step offset d (``footstep``) and the
    extension nu (``duration``); f2, f3, f4 pass theirs as ``**FLAGS``."""

    footstep: bool
    duration: bool


@dataclass(frozen=True)
class MPCWeights:
    """Named cost weights (Eq. 7 divided by R1; so the ZMP tracking weight is 1).

    w_du: R2 / R1 of Eq. (7) (paper: 1e-6). w_step: per m^2 of footstep offset. w_nu: per
    sample^2 of extension. w_slack / w_slack_l1: soft-constraint penalty (None -> hard).
    """

    w_du: float = 1e-6
    w_step: float = 1.0
    w_nu: float = 1e-4
    w_slack: float | None = None
    w_slack_l1: float = 1e3

    def __post_init__(self) -> None:
        for k in ("w_du", "w_step", "w_nu"):
            if not getattr(self, k) > 0:
                raise ValueError(f"{k} must be > 0, got {getattr(self, k)}")
        if self.w_slack is not None and not self.w_slack > 0:
            raise ValueError(f"w_slack must be > 0 or None (hard constraints), got {self.w_slack}")


@dataclass
class Layout:
    nb: int
    footstep: bool
    duration: bool
    soft: bool

    @property
    def n(self) -> int:
        return 2 * self.nb + 2 * self.footstep + self.duration + self.soft

    @property
    def i_d(self) -> int:
        return 2 * self.nb

    @property
    def i_nu(self) -> int:
        return 2 * self.nb + 2 * self.footstep

    @property
    def i_s(self) -> int:
        return self.i_nu + self.duration


def _maps(gains, H: int, blocks):
    Pz, Pr, Pv, Uz, Ur, Uv, Tz, Tr, Tv = closed_loop(gains, H)
    E = blocking_matrix(H, None if blocks is None else tuple(blocks))
    return Pz, Pr, Pv @ E, Uz, Ur, Uv @ E, E, Tz, Tr, Tv @ E


def _z0(inp: MPCInput) -> np.ndarray:
    """(4, 2): z = [q; u_prev] per axis."""
    return np.vstack([inp.q0, inp.u_prev[None, :]])


def build_problem(inp: MPCInput, gains, *, footstep: bool, duration: bool, weights: MPCWeights = MPCWeights(),
                  blocks: tuple[int, ...] | None = None, landing: StepOffsetBox = StepOffsetBox(),
                  p_ref_override: np.ndarray | None = None) -> Problem:
    """Dense condensed QP of the MPC, pre-stabilised around the preview law (module docstring).
    ``p_ref_override`` (H+1, 2) replaces ``inp.p_ref`` (exact-timing enumeration of f4 (b))."""
    H = inp.H
    Pz, Pr, PvE, Uz, Ur, UvE, E, Tz, Tr, TvE = _maps(gains, H, blocks)
    nb = PvE.shape[1]
    soft = weights.w_slack is not None
    L = Layout(nb, footstep, duration, soft)
    n = L.n
    p_ref = inp.p_ref if p_ref_override is None else np.asarray(p_ref_override, float)
    z0 = _z0(inp)
    p0 = Pz @ z0 + Pr @ p_ref                         # (H, 2) preview-law ZMP p(1..H)
    du0 = Uz @ z0 + Ur @ p_ref                        # (H, 2) preview-law du(0..H-1)
    sq = np.sqrt(weights.w_du)
    # residual r = M x + r0, per axis a: [p(1..H-1) - p_ref_mod; sqrt(w_du) du(0..H-1); terminal (4)]
    Prm = Pr.copy()
    Prm[:, 1:] -= np.eye(H)                            # p - p_ref(1..H) as a map of p_ref(0..H)
    Prm, PvT = Prm[:H - 1], PvE[:H - 1]
    nr = (H - 1) + H + 4
    M = np.zeros((2 * nr, n))
    r0 = np.zeros(2 * nr)
    t0 = Tz @ _z0(inp) + Tr @ p_ref                    # (4, 2)
    for a in range(2):
        o = a * nr
        cols = slice(a * nb, (a + 1) * nb)
        M[o:o + H - 1, cols] = PvT
        M[o + H - 1:o + 2 * H - 1, cols] = sq * UvE
        M[o + 2 * H - 1:o + nr, cols] = TvE
        r0[o:o + H - 1] = p0[:H - 1, a] - p_ref[1:H, a]
        r0[o + H - 1:o + 2 * H - 1] = sq * du0[:, a]
        r0[o + 2 * H - 1:o + nr] = t0[:, a]
        for flag, col, vec in ((footstep, L.i_d + a, inp.s_step), (duration, L.i_nu, None)):
            if not flag:
                continue
            vv = vec if vec is not None else inp.g_time[:, a]
            M[o:o + H - 1, col] = Prm @ vv
            M[o + H - 1:o + 2 * H - 1, col] = sq * (Ur @ vv)
            M[o + 2 * H - 1:o + nr, col] = Tr @ vv
    P = M.T @ M
    if footstep:
        P[L.i_d:L.i_d + 2, L.i_d:L.i_d + 2] += weights.w_step * np.eye(2)
    if duration:
        P[L.i_nu, L.i_nu] += weights.w_nu
    q = M.T @ r0
    if soft:
        P[L.i_s, L.i_s] += weights.w_slack
        q[L.i_s] += weights.w_slack_l1
    P = 0.5 * (P + P.T)
    # ZMP rows: p(i) = p0[i] + PvE[i] w + (Pr s)[i] d + (Pr g)[i] nu
    ps = Pr @ inp.s_step if footstep else np.zeros(0)  # read only with footstep
    pg = Pr @ inp.g_time if duration else np.zeros(0)  # read only with duration
    rows, rhs = [], []
    for sr in inp.supports:
        R = rot(sr.theta)
        i = sr.i - 1
        for r in range(2):
            e = R[:, r]
            for sgn in (1.0, -1.0):
                g = np.zeros(n)
                g[:nb] = sgn * e[0] * PvE[i]
                g[nb:2 * nb] = sgn * e[1] * PvE[i]
                if footstep:
                    g[L.i_d:L.i_d + 2] = sgn * e * (ps[i] - (1.0 if sr.moves_with_step else 0.0))
                if duration:
                    g[L.i_nu] = sgn * e @ pg[i]
                if soft:
                    g[L.i_s] = -1.0
                rows.append(g)
                rhs.append(sr.half[r] - sgn * e @ (p0[i] - sr.center))
    if footstep:
        Gd, hd = landing.rows(float(inp.stance[2]), inp.next_side)
        for k in range(4):
            g = np.zeros(n)
            g[L.i_d:L.i_d + 2] = Gd[k]
            rows.append(g)
            rhs.append(hd[k])
    G = np.array(rows) if rows else None
    h = np.array(rhs) if rows else None
    lb = np.full(n, -np.inf)
    ub = np.full(n, np.inf)
    if duration:
        lb[L.i_nu], ub[L.i_nu] = 0.0, float(inp.nu_max)
    if soft:
        lb[L.i_s] = 0.0
    has_box = duration or soft
    return Problem(P=P, q=q, G=G, h=h, lb=lb if has_box else None, ub=ub if has_box else None,
                   name=f"mpc(footstep={footstep}, duration={duration})",
                   meta=dict(H=H, nb=nb, const=0.5 * float(r0 @ r0), footstep=footstep, duration=duration,
                             soft=soft))


def unpack(x: np.ndarray, inp: MPCInput, gains, *, footstep: bool, duration: bool, weights: MPCWeights,
           blocks: tuple[int, ...] | None = None, p_ref_override: np.ndarray | None = None) -> dict:
    """Split x into d (2,), nu, s, the correction v (H, 2) and the predicted p(1..H), du (H, 2)."""
    H = inp.H
    Pz, Pr, PvE, Uz, Ur, UvE, E, Tz, Tr, TvE = _maps(gains, H, blocks)
    nb = PvE.shape[1]
    L = Layout(nb, footstep, duration, weights.w_slack is not None)
    d = x[L.i_d:L.i_d + 2].copy() if footstep else np.zeros(2)
    nu = float(x[L.i_nu]) if duration else 0.0
    p_ref = inp.p_ref if p_ref_override is None else np.asarray(p_ref_override, float)
    ref = p_ref + np.outer(inp.s_step, d) + nu * inp.g_time
    z0 = _z0(inp)
    W = np.stack([x[:nb], x[nb:2 * nb]], axis=1)
    p = Pz @ z0 + Pr @ ref + PvE @ W
    du = Uz @ z0 + Ur @ ref + UvE @ W
    return dict(p=p, du=du, v=E @ W, d=d, nu=nu, s=float(x[L.i_s]) if L.soft else 0.0, p_ref=ref)


#: the most phase maps one :meth:`MPCFormulation.prepare` builds (their cost: docs/qp.md, "History")
PREPARE_MAX_PHASES = 1024


@dataclass
class MPCFormulation(Formulation):
    """f3 (``duration=False``) or f4 (``duration=True``) as an adjuster formulation
    (:class:`zmpmpc.formulations.base.Formulation`).

    ``build``: the MPC input of the cycle (:func:`zmpmpc.formulations.common.mpc_input_from_plan`
    over ``horizon`` samples, every ``stride``-th single-support sample constrained by the sole
    shrunk by ``margin``, extensions up to ``nu_max``, ``delay_following`` as the loop's plan edit)
    and the dense condensed QP (:func:`build_problem`, ``n_blocks`` geometric blocks of v, the
    landing area of ``landing_area`` as the offset box of footstep n+1). ``decode``: d, nu and
    the predicted p(k_s+1) from :func:`unpack`; with ``timing="enumerated"`` (f4 only) and nu > 0,
    f4 (b) re-solves f3 with the exact extended reference for the candidates
    ``f4_duration.enumeration_candidates(nu)`` and the least total cost wins.

    ``cached`` (default True): update instead of rebuild. The input comes from one evaluation of
    the reference (:func:`zmpmpc.formulations.common.mpc_input_window`), the QP from the maps cached
    per (gains, H, blocks, w_du) (:func:`build_problem_cached`), the decision from p(k_s+1) alone
    (:func:`first_zmp`); False: the plan copies and the full rebuild (the reference path, same QP
    up to rounding).

    ``phase_cache`` (default True, with ``cached`` and ``delay_following``): inside the window the QP
    comes from the maps of the support phase (:mod:`zmpmpc.formulations.mpc_phase`: the reference as
    W times the anchors, every product of the condensed maps with the phase's vectors computed once
    per phase and held in ``phases``, one cache per settings shared in the process); False:
    ``mpc_input_window`` and ``build_problem_cached`` each
    cycle (the path without phase maps; the same QP up to rounding, tests/test_qp_phase.py).
    """

    duration: bool
    weights: MPCWeights
    landing_area: Any
    horizon: int = 160
    n_blocks: int = 16
    stride: int = 5
    nu_max: int = 40
    margin: float = 0.03
    delay_following: bool = True
    timing: str = "linear"
    cached: bool = True
    phase_cache: bool = True

    def __post_init__(self) -> None:
        from zmpmpc.formulations.common import geometric_blocks

        if self.timing not in ("linear", "enumerated"):
            raise ValueError(f"timing must be 'linear' or 'enumerated', got {self.timing!r}")
        if self.timing == "enumerated" and not self.duration:
            raise ValueError("timing='enumerated' needs the duration variable (f4), got duration=False")
        self.blocks = geometric_blocks(self.horizon, min(self.n_blocks, self.horizon))
        self.phases: mpc_phase.PhaseCache | None = None  # the process-wide cache of these settings (first build)
        self._qp_name = f"mpc(footstep=True, duration={self.duration})"

    @property
    def name(self) -> str:
        return "f4" if self.duration else "f3"

    def _input(self, ctx) -> MPCInput:
        from zmpmpc.formulations.common import InputSettings, mpc_input_from_plan, mpc_input_window

        cfg: InputSettings | None = self.__dict__.get("_input_settings")
        if cfg is None or cfg.sole is not ctx.sole:  # held while the cycle's sole stays the same object
            cfg = self._input_settings = InputSettings(stride=self.stride, margin=self.margin, sole=ctx.sole,
                                                       nu_max=self.nu_max, delay_following=self.delay_following)
        if self.cached and self.delay_following:
            inp = mpc_input_window(ctx.plan, ctx.state, ctx.t, ctx.gains, self.horizon, cfg)
            if inp is not None:
                return inp
        return mpc_input_from_plan(ctx.plan, ctx.state, ctx.t, ctx.gains, self.horizon, cfg)

    def _landing(self, ctx) -> StepOffsetBox:
        plan, n = ctx.plan, ctx.step
        area = landing_area_of(ctx, self.landing_area)
        return area.offset_box(plan.footsteps[n], plan.footsteps[n + 1, :2], plan.sides[n + 1])

    def _phase_cache(self, gains) -> tuple["CondensedMaps", mpc_phase.PhaseCache]:
        """The condensed maps and the process-wide phase cache of these settings (``mpc_phase.shared_cache``)."""
        cm = self._maps(gains)
        if self.phases is None or self.phases.cm is not cm:
            self.phases = mpc_phase.shared_cache(cm, (self.horizon, self.stride, float(self.margin), int(self.nu_max),
                                            self.weights, self.duration))
            self._phase_settings = mpc_phase.PhaseSettings(H=self.horizon, stride=self.stride, margin=self.margin,
                                                           nu_max=self.nu_max, footstep=True, duration=self.duration,
                                                           weights=self.weights)
        return cm, self.phases

    def prepare(self, plan, gains, sole, cycles) -> int:
        """Build, before a walk, the phase maps of the cycles ``cycles`` ((t, n) pairs: the window cycles of ``plan``,
        :meth:`zmpmpc.adjusters.qp.QPAdjuster.prepare`), so that the walk's deciding cycles find them
        (:mod:`zmpmpc.formulations.mpc_phase`: a phase seen before is the cheap cycle). The maps
        depend on the phase key only, so they are the ones the walk would build (equal to rounding); a plan already
        prepared in this process (the same fingerprint) is skipped. Returns the number of phases built."""
        if not (self.cached and self.phase_cache and self.delay_following):
            return 0
        mp = mpc_phase
        cm, cache = self._phase_cache(gains)
        prepared = cache.prepared
        cycles = list(cycles)
        mark = (mp.plan_fingerprint(plan), float(sole.length), float(sole.width), tuple(cycles))
        if mark in prepared:
            return 0
        m0 = cache.misses
        for t, n in cycles:
            if cache.misses - m0 >= PREPARE_MAX_PHASES or cache.bytes > cache.max_bytes // 2:
                break  # a long plan of many different steps: the rest is built by the walk (the cache stays warm)
            got = mp.maps_of(cache, cm, plan, t, gains, sole, n, self._phase_settings)
            if got is not None:
                args = got[0].kernel_args(self.weights)
                if args is not None:
                    mp.cycle_buffers(args[3])  # this thread's buffers of the phase's size, made now
        if len(prepared) > 256:
            prepared.clear()
        prepared.add(mark)
        return cache.misses - m0

    def build_and_solve(self, ctx, solver: str):
        """(Posed, Solution) of the cycle in one compiled call where it applies: ``solver == "gi"``, the phase path
        (``phase_cache``, ``cached``, ``delay_following``) and the kernel available
        (:func:`zmpmpc.formulations.mpc_phase.solve_phase`: the same QP as ``build``, solved and checked by the
        Goldfarb-Idnani kernel, the decision computed with it); else None (the caller builds and solves). Where the
        kernel reaches no answer (its iteration cap) and DAQP is installed, DAQP solves the same QP (``solve``) and
        its Solution is returned (``info["gi_status"]`` says why)."""
        if solver != "gi" or not (self.cached and self.phase_cache and self.delay_following):
            return None
        cm, cache = self._phase_cache(ctx.gains)
        got = mpc_phase.solve_phase(cache, cm, ctx, self._phase_settings, landing_area_of(ctx, self.landing_area),
                                    self._qp_name)
        if got is None:
            return None
        pr, inp, sol = got
        if sol.status in ("max_iter", "failed"):
            # the kernel reached no answer (iteration cap, P not positive definite; an infeasible QP is an answer):
            # DAQP, where installed, solves the same QP, and decode reads the decision from the phase maps on its x
            from zmpmpc.qp.exceptions import SolverNotFound

            t_gi, why = sol.solve_time_s, sol.solver_status
            try:
                other = self.solve(Posed(pr, inp), "daqp")
            except SolverNotFound:
                return Posed(pr, inp), sol
            inp.meta.pop("first_zmp", None)
            other.info["gi_status"] = why
            other.solve_time_s += t_gi
            sol = other
        return Posed(pr, inp), sol

    def build(self, ctx) -> Posed:
        if self.cached and self.phase_cache and self.delay_following:
            cm, cache = self._phase_cache(ctx.gains)
            got = mpc_phase.build_phase(cache, cm, ctx, self._phase_settings, landing_area_of(ctx, self.landing_area),
                                        self._qp_name)
            if got is not None:
                return Posed(*got)
        inp = self._input(ctx)
        if not self.cached:
            pr = build_problem(inp, ctx.gains, footstep=True, duration=self.duration, weights=self.weights,
                               blocks=self.blocks, landing=self._landing(ctx))
            return Posed(pr, inp)
        pr = build_problem_cached(inp, ctx.gains, footstep=True, duration=self.duration, weights=self.weights,
                                  blocks=self.blocks, landing=self._landing(ctx), maps=self._maps(ctx.gains))
        pr.meta["t_index"] = int(round(ctx.t / ctx.gains.T))  # the cycle's sample index (mpc_active_set.codes_of)
        return Posed(pr, inp)

    def solve(self, posed: Posed, solver: str, **settings: Any):
        """``solve_problem(posed.problem, solver)`` through an exact change of variables for f4: with
        c = P_dd^-1 P_d,nu (P_dd = (s'Q s + w_step) I, the two footstep axes are uncoupled), d = d' - c nu
        removes the d-nu coupling of P (P' = T'P T, q' = T'q, G' = G T; the bounds are on nu and s only, so
        they and every multiplier are unchanged: T'z_box = z_box); DAQP's setup is cheaper on the
        decoupled P (docs/qp.md, "History"). x = T x' is checked against the
        original problem (:func:`zmpmpc.qp.solve.check`), so ``found`` and the residuals are the original's.
        f3, ``cached=False`` (the reference path), or a P_dd that is not a multiple of I: ``solve_problem``."""
        from zmpmpc.qp.backends import family_of
        from zmpmpc.qp.solve import check, resolve_solver, solve_problem

        pr = posed.problem
        if solver == "active_set":
            return self._solve_active_set(pr, **settings)
        if solver == "gi":  # an exact dense method: no preconditioning needed (solve_problem: solve and check in C)
            return solve_problem(pr, solver, **settings)
        nb = pr.meta.get("nb") if (self.duration and self.cached) else None
        if nb is None or pr.G is None:
            return solve_problem(pr, solver, **settings)
        i_d, i_nu = 2 * nb, 2 * nb + 2
        P = pr.P
        pdd = float(P[i_d, i_d])
        if not (pdd > 0 and P[i_d + 1, i_d + 1] == pdd and P[i_d, i_d + 1] == 0.0):
            return solve_problem(pr, solver, **settings)
        c = P[i_d:i_d + 2, i_nu] / pdd
        v = P[:, i_nu] - P[:, i_d:i_d + 2] @ c                 # (P T) e_nu; v[d] = 0 up to rounding
        v[i_d:i_d + 2] = 0.0
        P2 = P.copy()
        P2[:, i_nu] = v
        P2[i_nu, :] = v
        q2 = pr.q.copy()
        q2[i_nu] -= float(c @ pr.q[i_d:i_d + 2])
        G2 = pr.G.copy()
        G2[:, i_nu] -= pr.G[:, i_d:i_d + 2] @ c
        pr2 = Problem.unchecked(P=P2, q=q2, G=G2, h=pr.h, lb=pr.lb, ub=pr.ub, name=pr.name, meta=pr.meta)
        name = resolve_solver(solver)
        family = family_of(name)
        assert family is not None  # resolve_solver returned a name some family owns
        raw = family.solve(pr2, name, None, **settings)
        if raw.x is not None:
            x = np.array(raw.x, float)
            x[i_d:i_d + 2] -= c * x[i_nu]
            raw.x = x
        return check(pr, raw, name)

    def _solve_active_set(self, pr: Problem, **settings: Any):
        """The project's active-set solver (:mod:`zmpmpc.qp.backends.active_set_backend`) with this
        formulation's own workspace (the active set carried from this formulation's previous solve only);
        a problem without the structure, or an answer that fails the checks, is solved by DAQP as ``solve``
        does for the default."""
        from zmpmpc.qp.backends import active_set_backend as asb
        from zmpmpc.qp.solve import check

        if settings:
            raise ValueError(f"solver 'active_set' takes no settings, got {sorted(settings)}")
        if asb.applies(pr):
            cm = pr.meta["P_vv_token"]
            held: dict = self.__dict__.setdefault("_aset_ws", {})
            ws = held.get(pr.n)
            if ws is None or ws.block_token is not cm:
                ws = held[pr.n] = asb.workspace(cm, pr.n)
            sol = check(pr, asb.solve_with(ws, pr), "active_set")
            if sol.found:
                return sol
        return self.solve(Posed(pr, None), "daqp")

    def _maps(self, gains) -> "CondensedMaps":
        """The condensed maps of this formulation's (gains, H, blocks, w_du), held between cycles."""
        held: tuple[Any, CondensedMaps] | None = getattr(self, "_held", None)
        if held is None or held[0] is not gains:
            held = self._held = (gains, condensed_maps(gains, self.horizon, self.blocks, self.weights.w_du))
        return held[1]

    def decode(self, ctx, posed: Posed, solution, solver: str):
        inp = posed.data
        pm = inp.meta.get("phase_maps")
        fz = inp.meta.get("first_zmp")
        if fz is not None:  # computed by the compiled cycle (mpc_phase.solve_phase) with the solution (floats)
            d, nu, p1 = np.array(fz[0]), fz[1], np.array(fz[2])
        elif pm is not None:
            d, nu, p1 = pm.first_zmp(solution.x, inp.meta["phase_out"])
        elif self.cached:
            d, nu, p1 = first_zmp(solution.x, inp, ctx.gains, footstep=True, duration=self.duration,
                                  weights=self.weights, blocks=self.blocks, maps=self._maps(ctx.gains))
        else:
            u = unpack(solution.x, inp, ctx.gains, footstep=True, duration=self.duration, weights=self.weights,
                       blocks=self.blocks)
            d, nu, p1 = u["d"], u["nu"], u["p"][0]
        extra: dict[str, Any] = {}
        if self.timing == "enumerated" and nu > ZERO_NU:
            d, nu_e, p1, sol_e, t_e, cand = self._enumerate(ctx, inp, nu, solver)
            extra = dict(nu_linear=nu, nu_candidates=cand, enumeration_solve_time_s=t_e)
            posed.info["solution"] = sol_e
            nu = float(nu_e)
        adj = decision_to_adjustment(ctx, d, nu, p1)
        adj.info.update(nu_continuous=nu, **extra)
        return adj

    def _enumerate(self, ctx, inp: MPCInput, nu: float, solver: str):
        """f4 (b) over the candidates: (d, nu, predicted p_gen, solution, solve time, candidates)."""
        from zmpmpc.formulations import f4_duration as f4

        cand = f4.enumeration_candidates(nu, inp.nu_max)
        fast = self.cached and self.delay_following and isinstance(inp.supports, SupportArrays)
        if fast:  # the input came from mpc_input_window: the cycle is before step n's transition ramp
            table = f4.shifted_table(inp.p_ref, cand)
        else:
            table = f4.timing_table(ctx.plan, ctx.t, ctx.gains, inp.H, inp.nu_max,
                                    shift_following=self.delay_following, candidates=cand)
        landing = self._landing(ctx)
        build = None
        if self.cached:
            maps = self._maps(ctx.gains)

            def build(*a, **kw):
                return build_problem_cached(*a, maps=maps, **kw)
        er = f4.solve_enumerated(inp, ctx.gains, table, solver, candidates=cand,
                                 settings=f4.EnumerationSettings(self.weights, self.blocks, landing, build))
        j = cand.index(er.nu)
        if self.cached:
            d, _, p1 = first_zmp(er.x, inp.with_reference(table[j]), ctx.gains, footstep=True, duration=False,
                                 weights=self.weights, blocks=self.blocks, maps=self._maps(ctx.gains))
            return d, er.nu, p1, er.solutions[j], er.solve_time_s, cand
        u = unpack(er.x, inp, ctx.gains, footstep=True, duration=False, weights=self.weights, blocks=self.blocks,
                   p_ref_override=table[j])
        return u["d"], er.nu, u["p"][0], er.solutions[j], er.solve_time_s, cand


class CondensedMaps:
    """The parts of :func:`build_problem` that depend only on (gains, H, blocks, w_du), computed once.

    Per axis a the residual of the cost (Eq. 7 / R1 with the DARE tail, module docstring) is::

        r_a = Mw w_a + R (p_ref_a + s d_a + g_a nu) + Z z_a,
        Mw = [PvE(1..H-1); sqrt(w_du) UvE; TvE],  R = [Pr(1..H-1) - [0 I]; sqrt(w_du) Ur; Tr],
        Z = [Pz(1..H-1); sqrt(w_du) Uz; Tz]

    (the rows of ``build_problem``'s M and r0, :func:`zmpmpc.formulations.common.closed_loop`), so::

        P_ww = Mw'Mw,  P_wd = (Mw'R) s,  P_dd = s'(R'R) s,  P_wnu = (Mw'R) g_a,  P_dnu = s'(R'R) g_a,
        q_w = (Mw'Z) z_a + (Mw'R) p_a,  q_d = s'((R'Z) z_a + (R'R) p_a),  q_nu = sum_a g_a'(...),
        const = 1/2 sum_a ||R p_a + Z z_a||^2.

    Mw'Mw, Mw'R, Mw'Z, R'R and R'Z are stored; a cycle then costs a few (H+1)-vector products.
    """

    def __deepcopy__(self, memo: dict) -> "CondensedMaps":
        return self  # never changed after it is built, shared in the process (condensed_maps): a copy shares it

    def __init__(self, gains, H: int, blocks: tuple[int, ...] | None, w_du: float) -> None:
        Pz, Pr, PvE, Uz, Ur, UvE, E, Tz, Tr, TvE = _maps(gains, H, blocks)
        sq = np.sqrt(w_du)
        Prm = Pr.copy()
        Prm[:, 1:] -= np.eye(H)
        R = np.vstack([Prm[:H - 1], sq * Ur, Tr])
        Z = np.vstack([Pz[:H - 1], sq * Uz, Tz])
        Mw = np.vstack([PvE[:H - 1], sq * UvE, TvE])
        self.H, self.nb = H, PvE.shape[1]
        self.Pz, self.Pr, self.PvE, self.Uz, self.Ur, self.UvE, self.E = Pz, Pr, PvE, Uz, Ur, UvE, E
        self.Pww = Mw.T @ Mw
        self.K = Mw.T @ R
        self.Kz = Mw.T @ Z
        self.Q = R.T @ R
        self.Qz = R.T @ Z
        self.ZZ = Z.T @ Z


_MAPS_CACHE: dict[tuple, CondensedMaps] = {}


def condensed_maps(gains, H: int, blocks: tuple[int, ...] | None, w_du: float) -> CondensedMaps:
    """:class:`CondensedMaps` for (gains, H, blocks, w_du), built on first use and cached."""
    key = (float(gains.T), float(gains.h), float(gains.g), float(gains.R1), float(gains.R2), int(gains.N), int(H),
           None if blocks is None else tuple(int(b) for b in blocks), float(w_du))
    cm = _MAPS_CACHE.get(key)
    if cm is None:
        if len(_MAPS_CACHE) > 32:
            _MAPS_CACHE.clear()
        cm = _MAPS_CACHE[key] = CondensedMaps(gains, H, blocks, w_du)
    return cm


def build_problem_cached(inp: MPCInput, gains, *, footstep: bool, duration: bool, weights: MPCWeights = MPCWeights(),
                         blocks: tuple[int, ...] | None = None, landing: StepOffsetBox = StepOffsetBox(),
                         maps: CondensedMaps | None = None) -> Problem:
    """The QP of :func:`build_problem` (same variables, rows and order; equal up to rounding) from
    the cached :class:`CondensedMaps`: the cost by (H+1)-vector products, the ZMP rows
    -half <= R_f^T (p(i) - c_f - [moves] d) <= half + s vectorised over the constrained samples.
    The result is an unchecked :class:`Problem` (its parts were validated when the maps were built).
    ``maps``: the :func:`condensed_maps` of (gains, H, blocks, w_du) if the caller holds them. Another
    reference than ``inp.p_ref`` (``build_problem``'s ``p_ref_override``): ``inp.with_reference(p_ref)``."""
    H = inp.H
    cm = maps if maps is not None else condensed_maps(gains, H, blocks, weights.w_du)
    nb = cm.nb
    soft = weights.w_slack is not None
    L = Layout(nb, footstep, duration, soft)
    n = L.n
    p_ref = inp.p_ref
    z = _z0(inp)
    s_step, g_time = inp.s_step, inp.g_time
    P = np.zeros((n, n))
    q = np.zeros(n)
    P[:nb, :nb] = cm.Pww
    P[nb:2 * nb, nb:2 * nb] = cm.Pww
    # one pass over the stored matrices for every vector of the cycle: V = [p_ref_x, p_ref_y, s, g_x, g_y]
    V = np.empty((H + 1, 5))
    V[:, :2] = p_ref
    V[:, 2] = s_step
    V[:, 3:] = g_time
    QV = cm.Q @ V
    KV = cm.K @ V
    Qzz = cm.Qz @ z
    Y = Qzz + QV[:, :2]                               # (H+1, 2): R'(Z z_a + R p_a)
    QW = cm.Kz @ z + KV[:, :2]                        # (nb, 2): Mw'(Z z_a + R p_a)
    q[:nb], q[nb:2 * nb] = QW[:, 0], QW[:, 1]
    const = 0.5 * float(np.sum(z * (cm.ZZ @ z)) + np.sum(p_ref * (Y + Qzz)))
    i_d, i_nu = L.i_d, L.i_nu
    if footstep:
        Ks = KV[:, 2]
        P[:nb, i_d] = P[i_d, :nb] = Ks
        P[nb:2 * nb, i_d + 1] = P[i_d + 1, nb:2 * nb] = Ks
        P[i_d, i_d] = P[i_d + 1, i_d + 1] = float(s_step @ QV[:, 2]) + weights.w_step
        q[i_d:i_d + 2] = s_step @ Y
    if duration:
        Kg, Qg = KV[:, 3:], QV[:, 3:]
        P[:nb, i_nu] = P[i_nu, :nb] = Kg[:, 0]
        P[nb:2 * nb, i_nu] = P[i_nu, nb:2 * nb] = Kg[:, 1]
        if footstep:
            P[i_d:i_d + 2, i_nu] = P[i_nu, i_d:i_d + 2] = s_step @ Qg
        P[i_nu, i_nu] = float(np.sum(g_time * Qg)) + weights.w_nu
        q[i_nu] = float(np.sum(g_time * Y))
    if soft:
        P[L.i_s, L.i_s] = weights.w_slack
        q[L.i_s] = weights.w_slack_l1
    # ZMP rows, in build_problem's order (support k, local axis r, sign +/-)
    sa = SupportArrays.of(inp.supports)
    K = len(sa)
    n_land = 4 if footstep else 0
    m_rows = 4 * K + n_land
    G, h = np.zeros((m_rows, n)), np.zeros(m_rows)  # no rows (m_rows = 0): None in the Problem
    zmp_rows = (np.zeros(0, np.intp), np.zeros((0, 2)))
    if K:
        idx = sa.i - 1
        cen, half, mv = sa.center, sa.half, sa.moves.astype(float)
        c, sn = np.cos(sa.theta), np.sin(sa.theta)
        Ev = np.empty((K, 2, 2))                                             # (K, r, xy): columns of R_f
        Ev[:, 0, 0], Ev[:, 0, 1], Ev[:, 1, 0], Ev[:, 1, 1] = c, sn, -sn, c
        sg = np.array([1.0, -1.0])
        Es = Ev[:, :, None, :] * sg[None, None, :, None]                     # (K, r, sign, xy)
        PrV = cm.Pr[idx] @ V
        p0 = cm.Pz[idx] @ z + PrV[:, :2]                                     # (K, 2) preview-law ZMP
        Pv_i = cm.PvE[idx]
        G[:4 * K, :nb] = (Es[..., 0, None] * Pv_i[:, None, None, :]).reshape(4 * K, nb)
        G[:4 * K, nb:2 * nb] = (Es[..., 1, None] * Pv_i[:, None, None, :]).reshape(4 * K, nb)
        # the ZMP rows' structure (row j's v part is Es[j] (x) PvE[idx[j]]) for ActiveSetMPC's dual-space loop
        zmp_rows = (np.repeat(idx, 4).astype(np.intp), Es.reshape(4 * K, 2))
        if footstep:
            G[:4 * K, i_d:i_d + 2] = (Es * (PrV[:, 2] - mv)[:, None, None, None]).reshape(4 * K, 2)
        if duration:
            G[:4 * K, i_nu] = (Es * PrV[:, None, None, 3:]).sum(-1).reshape(4 * K)
        if soft:
            G[:4 * K, L.i_s] = -1.0
        h[:4 * K] = (half[:, :, None] - (Es * (p0 - cen)[:, None, None, :]).sum(-1)).reshape(4 * K)
    if footstep:
        Gd, hd = landing.rows(float(inp.stance[2]), inp.next_side)
        G[4 * K:, i_d:i_d + 2] = Gd
        h[4 * K:] = hd
    lb = ub = None
    if duration or soft:
        lb = np.full(n, -np.inf)
        ub = np.full(n, np.inf)
        if duration:
            lb[i_nu], ub[i_nu] = 0.0, float(inp.nu_max)
        if soft:
            lb[L.i_s] = 0.0
    return Problem.unchecked(P=P, q=q, G=G if m_rows else None, h=h if m_rows else None, lb=lb, ub=ub,
                             name=f"mpc(footstep={footstep}, duration={duration})",
                             meta=dict(H=H, nb=nb, const=const, footstep=footstep, duration=duration, soft=soft,
                                       P_vv_token=cm, zmp_rows=zmp_rows))


def first_zmp(x: np.ndarray, inp: MPCInput, gains, *, footstep: bool, duration: bool, weights: MPCWeights,
              blocks: tuple[int, ...] | None = None, maps: CondensedMaps | None = None):
    """(d, nu, p(k_s+1)) of a solution x: :func:`unpack` restricted to what a decision needs,
    p(1) = Pz[0] z0 + Pr[0] (p_ref + s d + g nu) + PvE[0] W (Eq. 9 with the optimised u(k_s)). Another
    reference than ``inp.p_ref`` (``unpack``'s ``p_ref_override``): ``inp.with_reference(p_ref)``."""
    cm = maps if maps is not None else condensed_maps(gains, inp.H, blocks, weights.w_du)
    nb = cm.nb
    L = Layout(nb, footstep, duration, weights.w_slack is not None)
    d = x[L.i_d:L.i_d + 2].copy() if footstep else np.zeros(2)
    nu = float(x[L.i_nu]) if duration else 0.0
    ref = inp.p_ref + np.outer(inp.s_step, d) + nu * inp.g_time
    p1 = cm.Pz[0] @ _z0(inp) + cm.Pr[0] @ ref + cm.PvE[0] @ x[:2 * nb].reshape(2, nb).T
    return d, nu, p1


if not TYPE_CHECKING:  # the 0.1 name of the Opti reference (moved to the top-level formulations/; warns)
    def __getattr__(name: str):
        return _reference.moved(__name__, name, ('solve_opti',))
