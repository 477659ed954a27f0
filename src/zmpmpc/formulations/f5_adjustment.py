"""f5: the small adjustment QP: the decision flow of Fig. 9 as one optimisation.

Only the adjustment variables, with their linear effect on the next generated ZMP
p_gen(k_s+1) through the sensitivities of Section V (``zmpmpc.sensitivity``)::

    variables  d = delta x_f^{n+1} (2,) [m, world],  nu in [0, nu_max] [samples, continuous],
               b = beta realised by nu (scalar)
    predicted  p' = p0 + alpha(m) d + b Delta x_f^{n+1}                            (Eqs. 18/19, 25)
    timing     b <= beta_k + (beta_{k+1} - beta_k)(nu - k), k = 0..nu_max-1, b >= 0
               (``timing="pwl"``: the hypograph of the piecewise-linear interpolation of the exact
               beta(m, k), Eq. (25); beta(m, .) is concave where G_p decays monotonically, so this is
               exact at integer nu and convex) or b = nu beta(m, 1) (``timing="linear"``).
    cost       1/2 w_step ||d||^2 + 1/2 w_nu nu^2 + 1/2 eps b^2  [+ w_area s + 1/2 eps s^2]
    s.t.       -half - s <= R_n^T (p' - x_f^n) <= half + s   (the permissible area of Sec. VI: the
                                                       sole shrunk by 0.03 m; strategy (a) is the
                                                       freedom of p' inside it, at no cost)
               G_d d <= h_d                           (landing area, Fig. 10 right)

Hard or soft permissible area: with ``F5Weights.w_area = None`` (default) s = 0 and the QP is
infeasible when no footstep in the landing area and no extension can bring p' inside (a large
push late in the step). With ``w_area`` set, one slack s >= 0 [m] enlarges the area at the
linear cost w_area s: an exact penalty, so whenever the hard problem is feasible and w_area
exceeds its largest multiplier the two have the same solution; otherwise the QP returns the
change that brings p' *closest* to the area, as the analytic flow's clipping does. The QP adjuster
uses the soft form (w_area = 100 per m, above the multipliers seen, which are below 1).

p0 = p_gen(k_s+1) with the unchanged plan (Eq. 10). With nu fixed to 0 (nu_max = 0) the
minimiser is d = (proj(p0) - p0) / alpha(m), which is Eq. (26) with the paper's "vector to the
nearest point of the permissible area" (alpha is a scalar times the identity, so the least-norm
d moves p' to the nearest point): the QP and the analytic rule coincide to solver accuracy. With
d fixed to 0, b lands p' on the boundary, and ceil(nu) is the linear search of Sec. V-B.
The readable reference, ``formulations.f5_adjustment.solve_opti`` at the repository's top level, writes
the same problem in CasADi Opti.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from zmpmpc.formulations import _reference
from zmpmpc.geometry import rotation as rot
from zmpmpc.formulations.base import Formulation, Posed, decision_to_adjustment, landing_area_of, landing_offsets
from zmpmpc.formulations.common import InputSettings, input_settings
from zmpmpc.landing import StepOffsetBox
from zmpmpc.qp.problem import Problem


@dataclass(frozen=True)
class F5Weights:
    """Named cost weights of f5: w_step per m^2 of footstep offset, w_nu per sample^2, eps_beta
    (regularises b), w_area per m of slack (None: hard permissible area), eps_area (regularises the
    slack; its value: docs/qp.md, "History")."""

    w_step: float = 1.0
    w_nu: float = 1e-4
    eps_beta: float = 1e-9
    w_area: float | None = None
    eps_area: float = 1e-6

    def __post_init__(self) -> None:
        for name in ("w_step", "w_nu", "eps_beta", "eps_area"):
            if not getattr(self, name) > 0:
                raise ValueError(f"F5Weights.{name} must be > 0, got {getattr(self, name)!r}")
        if self.w_area is not None and not self.w_area > 0:
            raise ValueError(f"F5Weights.w_area must be > 0 or None (hard area), got {self.w_area!r}")


@dataclass
class F5Input:
    """One decision: p0 (2,) = p_gen(k_s+1), stance pose (3,), half extents (2,), alpha(m),
    beta table beta(m, 0..nu_max), Delta x_f^{n+1} (2,), next side, m."""

    p0: np.ndarray
    stance: np.ndarray
    half: np.ndarray
    alpha: float
    betas: np.ndarray
    delta_x_next: np.ndarray
    next_side: str
    m: int
    meta: dict = field(default_factory=dict)

    @property
    def nu_max(self) -> int:
        return int(len(self.betas) - 1)


def f5_input(gains, p0, stance, next_pose, next_side: str, m: int, *, settings: InputSettings | None = None,
             **legacy: Any) -> F5Input:
    """Build an F5Input with the core's alpha(m) (Eq. 19) and beta(m, nu) (Eq. 25); from ``settings``
    (:class:`zmpmpc.formulations.common.InputSettings`, default its defaults) the support rectangle (the sole
    shrunk by ``margin``) and the largest extension ``nu_max`` (bounded by N - m).

    The 0.1 form, ``margin``, ``sole`` and ``nu_max`` as keywords (``f5_input(..., m, nu_max=0)``), still works
    and warns (deprecated in 0.2)."""
    from zmpmpc.sensitivity import alpha, beta

    cfg = input_settings("f5_input", settings, legacy, ("margin", "sole", "nu_max"), __name__)
    if not 1 <= int(m) <= gains.N:
        raise ValueError(f"m must be in [1, N = {gains.N}] for alpha(m), got {m}")
    nu_max = int(max(0, min(cfg.nu_max, gains.N - m)))
    betas = np.atleast_1d(beta(gains, int(m), np.arange(nu_max + 1)))
    return F5Input(p0=np.asarray(p0, float), stance=np.asarray(stance, float), half=cfg.half_extents(),
                   alpha=alpha(gains, int(m)), betas=np.asarray(betas, float),
                   delta_x_next=np.asarray(next_pose, float)[:2] - np.asarray(stance, float)[:2],
                   next_side=next_side, m=int(m))


def build_problem(inp: F5Input, weights: F5Weights = F5Weights(), landing: StepOffsetBox = StepOffsetBox(),
                  timing: str = "pwl") -> Problem:
    """x = [d_x, d_y, nu, b] (+ [s] with a soft area); see the module docstring."""
    if timing not in ("pwl", "linear"):
        raise ValueError(f"timing must be 'pwl' or 'linear', got {timing!r}")
    soft = weights.w_area is not None
    nx = 5 if soft else 4
    R = rot(float(inp.stance[2]))
    J = np.zeros((2, nx))  # p' = p0 + J x
    J[:, 0:2] = inp.alpha * np.eye(2)
    J[:, 3] = inp.delta_x_next
    rows, rhs = [], []
    for r in range(2):
        e = R[:, r]
        for sgn in (1.0, -1.0):
            row = sgn * e @ J
            if soft:
                row[4] = -1.0
            rows.append(row)
            rhs.append(inp.half[r] - sgn * e @ (inp.p0 - inp.stance[:2]))
    Gd, hd = landing.rows(float(inp.stance[2]), inp.next_side)
    for k in range(4):
        g = np.zeros(nx)
        g[:2] = Gd[k]
        rows.append(g)
        rhs.append(hd[k])
    A = b = None
    K = inp.nu_max
    if timing == "pwl":
        for k in range(K):  # b - slope_k nu <= beta_k - slope_k k
            sl = inp.betas[k + 1] - inp.betas[k]
            row = np.zeros(nx)
            row[2], row[3] = -sl, 1.0
            rows.append(row)
            rhs.append(inp.betas[k] - sl * k)
        if K == 0:
            row = np.zeros(nx)
            row[3] = 1.0
            rows.append(row)
            rhs.append(0.0)
    else:
        b1 = inp.betas[1] if K >= 1 else 0.0
        A = np.zeros((1, nx))
        A[0, 2], A[0, 3] = -b1, 1.0
        b = np.array([0.0])
    diag = [weights.w_step, weights.w_step, weights.w_nu, weights.eps_beta] + ([weights.eps_area] if soft else [])
    q = np.zeros(nx)
    lb = np.array([-np.inf, -np.inf, 0.0, 0.0] + ([0.0] if soft else []))
    ub = np.array([np.inf, np.inf, float(K), np.inf] + ([np.inf] if soft else []))
    if soft:
        q[4] = weights.w_area
    return Problem(P=np.diag(diag), q=q, G=np.array(rows), h=np.array(rhs), A=A, b=b, lb=lb, ub=ub,
                   name=f"f5({timing}{', soft' if soft else ''})", meta=dict(m=inp.m, nu_max=K))


def predicted(inp: F5Input, x: np.ndarray) -> np.ndarray:
    """p' = p0 + alpha d + b Delta x_f^{n+1}."""
    return inp.p0 + inp.alpha * x[:2] + x[3] * inp.delta_x_next




def _timing_rows(betas: np.ndarray, nx: int, timing: str):
    """(G_t, h_t, A, b): the timing rows of :func:`build_problem` (PWL hypograph of beta(m, .) or
    the chord equality), which depend on m only through beta(m, 0..nu_max)."""
    K = len(betas) - 1
    A = b = None
    if timing == "pwl":
        if K == 0:
            Gt = np.zeros((1, nx))
            Gt[0, 3] = 1.0
            return Gt, np.zeros(1), None, None
        sl = np.diff(betas)
        Gt = np.zeros((K, nx))
        Gt[:, 2], Gt[:, 3] = -sl, 1.0
        return Gt, betas[:-1] - sl * np.arange(K), None, None
    b1 = betas[1] if K >= 1 else 0.0
    A = np.zeros((1, nx))
    A[0, 2], A[0, 3] = -b1, 1.0
    b = np.array([0.0])
    return np.zeros((0, nx)), np.zeros(0), A, b


class _SharedTable(dict):
    """A dict shared in the process: a copy of the formulation holding it (``copy.deepcopy``) shares it."""

    def __deepcopy__(self, memo: dict) -> "_SharedTable":
        return self


_TABLES: dict[tuple, tuple[dict, dict]] = {}


def _shared_tables(weights: F5Weights, timing: str) -> tuple[dict, dict]:
    """The process-wide (templates, sensitivities) tables of :class:`F5Formulation` for these weights and timing
    (their keys hold the gains, m, nu_max, the stance orientation, the side and the half extents)."""
    key = (weights, timing)
    got = _TABLES.get(key)
    if got is None:
        if len(_TABLES) > 16:
            _TABLES.clear()
        got = _TABLES[key] = (_SharedTable(), _SharedTable())
    return got


@dataclass
class F5Formulation(Formulation):
    """f5 as an adjuster formulation (:class:`zmpmpc.formulations.base.Formulation`).

    ``build``: p0 = p_gen(k_s+1) of the context, the stance foot n and the planned x_f^{n+1},
    alpha(m) and beta(m, 0..nu_max) of the core (Eqs. 19, 25), the landing area of
    ``landing_area`` (a :class:`zmpmpc.landing.LandingArea`) as the offset box of footstep n+1,
    the permissible area = the sole shrunk by ``margin``. ``decode``: d = x[0:2], nu = x[2],
    p' = p0 + alpha d + b Delta x_f^{n+1} (:func:`predicted`).

    ``cached`` (default True): alpha(m), beta(m, 0..nu_max) and the timing rows are computed once
    per (m, nu_max) and kept; a cycle computes the 4 permissible-area rows (they hold p0, the
    stance pose and Delta x_f^{n+1}) and the 4 landing rows, and stacks them with the kept rows,
    in :func:`build_problem`'s order (the same QP; a test compares them). False: :func:`f5_input`
    and :func:`build_problem` every cycle.
    """

    weights: F5Weights
    landing_area: Any
    margin: float = 0.03
    nu_max: int = 40
    timing: str = "pwl"
    name: str = "f5"
    cached: bool = True

    def __post_init__(self) -> None:
        if self.timing not in ("pwl", "linear"):
            raise ValueError(f"timing must be 'pwl' or 'linear', got {self.timing!r}")
        # the tables are shared by every F5Formulation of the same weights and timing in the process (as the f3/f4
        # phase maps are, mpc_phase.shared_cache): a push table makes a new adjuster per rollout, and the (m,
        # orientation, side) of a gait recur in every rollout
        self._per_m, self._per_m_sens = _shared_tables(self.weights, self.timing)

    def _landing(self, ctx) -> StepOffsetBox:
        plan, n = ctx.plan, ctx.step
        return landing_area_of(ctx, self.landing_area).offset_box(plan.footsteps[n], plan.footsteps[n + 1, :2],
                                                                  plan.sides[n + 1])

    def build(self, ctx) -> Posed:
        plan, n = ctx.plan, ctx.step
        stance, nxt = plan.footsteps[n], plan.footsteps[n + 1]
        if not self.cached:
            landing = self._landing(ctx)
            inp = f5_input(ctx.gains, ctx.p_gen_next, stance, nxt, plan.sides[n + 1], ctx.m,
                           settings=InputSettings(margin=self.margin, sole=ctx.sole, nu_max=self.nu_max))
            return Posed(build_problem(inp, self.weights, landing, self.timing), inp)
        g = ctx.gains
        m = int(ctx.m)
        if not 1 <= m <= g.N:
            raise ValueError(f"m must be in [1, N = {g.N}] for alpha(m), got {m}")
        side = plan.sides[n + 1]
        half = ctx.sole.half_extents(self.margin)
        th = float(stance[2])
        a, betas, P, q, G0, h0, A, b, lb, ub, Es4, K = self._template_of(g, m, th, side, half)
        p0 = np.asarray(ctx.p_gen_next, float)
        dxn = nxt[:2] - stance[:2]
        inp = F5Input(p0=p0, stance=stance, half=half, alpha=a, betas=betas, delta_x_next=dxn, next_side=side, m=m)
        G = G0.copy()
        h = h0.copy()
        G[:4, 3] = Es4 @ dxn                                   # permissible area: sgn R_n[:, r] . Delta x_f^{n+1}
        h[:4] -= Es4 @ (p0 - stance[:2])                       # half_r - sgn R_n[:, r] . (p0 - x_f^n)
        h[4:8] = landing_offsets(landing_area_of(ctx, self.landing_area), stance, nxt, side)  # StepOffsetBox.rows' h_d
        # fresh P, q, bounds per cycle (solvers take writable buffers; a caller may edit its Problem)
        pr = Problem.unchecked(P=P.copy(), q=q.copy(), G=G, h=h, A=A, b=b, lb=lb.copy(), ub=ub.copy(),
                               name=f"f5({self.timing}{', soft' if self.weights.w_area is not None else ''})",
                               meta=dict(m=m, nu_max=K))
        return Posed(pr, inp)

    def _template_of(self, g, m: int, th: float, side: str, half: np.ndarray) -> tuple:
        """The held :meth:`_template` of (gains, m, nu_max, stance orientation, side, half extents), made if missing."""
        key = (g.T, g.h, g.g, g.R1, g.R2, g.N, m, self.nu_max, th, side, float(half[0]), float(half[1]))
        hit = self._per_m.get(key)
        if hit is None:
            hit = self._template(g, m, th, side, half)
            if len(self._per_m) > 8 * g.N:
                self._per_m.clear()
            self._per_m[key] = hit
        return hit

    def prepare(self, plan, gains, sole, cycles) -> int:
        """Make, before a walk, the templates its deciding cycles will look up: for the (stance orientation, side of
        foot n+1) of the steps of ``cycles`` ((t, n) pairs of ``plan``, :meth:`zmpmpc.adjusters.qp.QPAdjuster.prepare`),
        alpha(m), beta(m, .) and the rows for every m in 1..N (an extension moves m beyond the designed plan's
        values). Returns the number made."""
        if not self.cached:
            return 0
        half = sole.half_extents(self.margin)
        poses = {(float(plan.footsteps[n, 2]), plan.sides[n + 1]) for _, n in cycles if n + 1 < plan.n_steps}
        k0 = len(self._per_m)
        for th, side in sorted(poses):
            for m in range(1, gains.N + 1):
                self._template_of(gains, m, th, side, half)
        return len(self._per_m) - k0

    def _template(self, g, m: int, theta: float, side: str, half: np.ndarray) -> tuple:
        """What the QP of :func:`build_problem` holds for (gains, m, nu_max, stance orientation, side of
        foot n+1, half extents): alpha(m), beta(m, 0..nu_max), P, q, the bounds, the timing rows, the
        landing rows' G_d, and the constant parts of the permissible-area rows (everything but the
        terms in p0, x_f^n and Delta x_f^{n+1}, which the cycle fills in)."""
        from zmpmpc.sensitivity import alpha, beta

        w = self.weights
        soft = w.w_area is not None
        nx = 5 if soft else 4
        key_m = (g.T, g.h, g.g, g.R1, g.R2, g.N, m, self.nu_max, nx)
        sens = self._per_m_sens.get(key_m)  # alpha(m), beta(m, .) and the timing rows: per m only
        if sens is None:
            nu_max = int(max(0, min(self.nu_max, g.N - m)))
            betas = np.asarray(np.atleast_1d(beta(g, m, np.arange(nu_max + 1))), float)
            sens = (alpha(g, m), betas, *_timing_rows(betas, nx, self.timing))
            if len(self._per_m_sens) > 4 * g.N:
                self._per_m_sens.clear()
            self._per_m_sens[key_m] = sens
        a, betas, Gt, ht, A, b = sens
        e = np.ascontiguousarray(rot(theta).T)                 # rows: R_n[:, r]
        Es4 = np.array([e[0], -e[0], e[1], -e[1]])              # rows (r, +), (r, -)
        G = np.zeros((8 + Gt.shape[0], nx))
        h = np.empty(G.shape[0])
        G[:4, 0:2] = a * Es4
        if soft:
            G[:4, 4] = -1.0
        h[:4] = np.repeat(np.asarray(half, float), 2)
        Gd, _ = StepOffsetBox().rows(theta, side)              # G_d depends on the orientation and side only
        G[4:8, :2] = Gd
        G[8:] = Gt
        h[8:] = ht
        K = len(betas) - 1
        P = np.diag([w.w_step, w.w_step, w.w_nu, w.eps_beta] + ([w.eps_area] if soft else []))
        q = np.zeros(nx)
        lb = np.array([-np.inf, -np.inf, 0.0, 0.0] + ([0.0] if soft else []))
        ub = np.array([np.inf, np.inf, float(K), np.inf] + ([np.inf] if soft else []))
        if soft:
            q[4] = w.w_area
        return a, betas, P, q, G, h, A, b, lb, ub, Es4, K

    def decode(self, ctx, posed: Posed, solution, solver: str):
        x = solution.x
        adj = decision_to_adjustment(ctx, x[:2].copy(), float(x[2]), predicted(posed.data, x))
        adj.info["nu_continuous"] = float(x[2])
        return adj


if not TYPE_CHECKING:  # the 0.1 name of the Opti reference (moved to the top-level formulations/; warns)
    def __getattr__(name: str):
        return _reference.moved(__name__, name, ('solve_opti',))
