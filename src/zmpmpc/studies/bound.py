"""The recovery bound: the largest push any controller of this loop could survive, per push-table cell.

For a push-table cell (direction, phase, duration; :mod:`zmpmpc.studies.push_table`) the bound is
the largest push magnitude s [body weight] for which *some* actual-ZMP trajectory, next
footstep(s) and step timing exist that keep the LIPM plant of :mod:`zmpmpc.plants.lipm.plant` from
falling, under the limits the adjusters have in :func:`zmpmpc.plants.lipm.adapter.run`. The push is
known in full at its start (a non-causal decision): that is why the value bounds every causal
controller, and why an adjuster can only approach it.

Model (the plant's, Eq. (1) solved for the acceleration, exact at 1 ms). Per horizontal axis the
CoM c with the actual ZMP p and the push force F obeys c'' = omega^2 (c - p) + F / M,
omega = sqrt(g / h). In the divergent / convergent components (capture point, Pratt et al. 2006;
Englsberger et al. 2011)

    xi = c + c' / omega,   zeta = c - c' / omega,
    xi'   =  omega (xi - q),   zeta' = -omega (zeta - q),   q = p - F / (M omega^2) = p - s h u,

(u the push direction component, F = s M g u), and with p and F constant over one plant step
delta = 1 ms the exact update is xi+ = a xi + (1 - a) q, zeta+ = b zeta + (1 - b) q with
a = exp(omega delta), b = 1 / a (the plant integrates the same equations with cosh / sinh).
Over J plant steps from the push start t_p,

    xi_J = a^J xi_0 + sum_j (1 - a) a^(J-1-j) q_j        (and zeta alike with b),

which is *affine* in the ZMP samples p_j and in s: with the timing fixed, everything below is
linear in (ZMP blocks, footstep positions, s).

Decision variables, for a fixed timing (extensions e_3, e_4, e_5 of the pushed step and the two
after it, on the preview grid T = 10 ms):

* the actual ZMP, piecewise constant on 10 ms blocks from t_p (the 1 ms layer could do more; the
  blocks make the LP small, so the bound is the best 10 ms-blocked ZMP - see docs/bound.md),
* the positions of the next three footholds x_f^{n+1..n+3} (``bound``), or only x_f^{n+1} with the
  later ones shifted with it as ``FootstepPlan.move_step(shift_following=True)`` does
  (``bound-1step``, whose only extension is the pushed step's own),
* the magnitude s, maximised. Because s enters linearly there is no bisection on the magnitude:
  one LP per timing gives its largest survivable push exactly.

Constraints (what the loop allows):

* ZMP inside the actual support polygon (Eqs. 12-14 define the phases: single support = stance
  sole, dual support = hull of both soles, the T_dl = 0.1 s around each t_n). A sole is the
  rectangle K = [-l/2, l/2] x [-w/2, w/2] (straight walking, theta = 0). In single support on a
  moved foot x_f, p - x_f in K is linear. In a dual support between x_a and x_b the hull is
  K + [x_a, x_b] (the hull of two translates of a convex K), which is not jointly convex in
  (p, x_b); the LP uses the inner approximation p - (1 - r_k) x_a - r_k x_b in K with r_k fixed (the
  designed ramp of Eq. 14), and the final support (both feet side by side) the box both soles cover
  at a common x (exact when the final feet are aligned). A polish step then fixes the footholds
  and solves with the exact hulls, and frees the footholds again with the ramp r_k read off that
  solution (each LP contains the previous optimum, so s never decreases).
* Footholds inside the landing area relative to the (moved) stance foot
  (:class:`zmpmpc.landing.LandingArea`), and reachable under the swing limits: the next foot from
  its state on the nominal swing at the first generation cycle at or after t_p, the later ones from
  rest at lift-off (:func:`zmpmpc.swing.reachable_interval`, the loop's redesign).
* Durations T_n + e_n <= ``max_step_duration`` (extensions only lengthen steps; later steps are
  delayed, ``extend_step(shift_following=True)``).
* Survival, the push table's test: the run ends standing at the loop's fixed end time
  t_stop = t_end(nominal plan) + settle_time, i.e. the capture point inside the final support
  polygon and |c'| <= 0.05 m/s. Once the final support polygon P (the hull of the last two feet,
  from the start t_s of the last dual support on) is reached, the plant can stop iff xi(t_s) is in
  P: holding p = xi(t_s) keeps xi constant and c -> xi, c'(t) = omega/2 (xi - zeta(t_s))
  exp(-omega (t - t_s)); if xi(t_s) is outside P no p in P brings it back (xi' = omega (xi - p)
  points away from P). So the LP constrains xi(t_s) in P and
  |omega/2 (xi - zeta)(t_s)| exp(-omega (t_stop - t_s)) <= 0.05 / sqrt 2 per axis, and the ZMP
  after t_s is xi(t_s).
* The plant's fall criterion during the run (capture point within 0.25 m of the hull of the
  support and the next landing sole, every 5 ms) is not in the LP: every optimum is replayed open
  loop on :class:`~zmpmpc.plants.lipm.plant.LIPMPlant` with the loop's support polygons, fall checks and
  end check (:func:`replay`), and a timing whose optimum does not survive the replay is discarded.

Two values per cell (:func:`cell_bound`). The **upper bound** (``BoundResult.upper_bound``):
branch and bound over a relaxation that contains every allowed trajectory (the ZMP at 1 ms,
extensions anywhere on the loop's 10 ms grid up to ``max_step_duration``, the dual-support hulls
by McCormick envelopes, the swing reach of any sequence of redesigns within the swing limits),
:mod:`zmpmpc.studies.bound_bb`. The **attained** value (``max_push_bw``): the LP above at the
branch and bound's best timing and footholds (exact hulls, fall cuts, end speed), polished and
replayed open loop on the plant: *certified* (a trajectory exists and was replayed). The
footholds of both sets are limited by the kinematic swing reach (|v| <= v_max, |a| <= a_max, at
rest at touchdown) - what the loop's own quintic redesigns reach is smaller and reported beside
(``info['attained_loop_swing_bw']``); docs/bound.md.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Callable, Sequence

import numpy as np
import scipy.sparse as sp

from zmpmpc._validate import positive
from zmpmpc.footsteps import FootstepPlan, Sole
from zmpmpc.landing import LandingArea
from zmpmpc.plants.lipm.plant import Force, LIPMPlant, PlantConfig
from zmpmpc.studies.scenarios import DIRECTIONS, PushSpec, direction_vector, push_plan
from zmpmpc.control.support import ConvexPolygon, double_support_polygon, sole_corners
from zmpmpc.swing import SwingLimits, SwingTrajectory, reachable_interval

#: the two push-table rows this module produces
ROWS: tuple[str, ...] = ("bound", "bound-1step")
#: the three extensions (e_0, e_1, e_2) [s] of a timing candidate (steps n, n+1, n+2)
_Ext = tuple[float, float, float]

#: LP solver (through :func:`zmpmpc.qp.solve_problem`)
SOLVER = "qpsolvers:highs"
#: ZMP block length [plant steps of 1 ms] (the preview sample T = 10 ms)
BLOCK_MS = 10
#: per-axis end-speed limit used in the LP: the loop's |v| <= 0.05 m/s as a square inside the disk
END_SPEED = 0.05 / math.sqrt(2.0) * 0.99


@dataclass(frozen=True)
class Limits:
    """The loop's limits the bound respects (read from a default ``LoopConfig``, see :func:`loop_limits`)."""

    sole: Sole
    landing_area: LandingArea
    swing_limits: SwingLimits
    max_step_duration: float
    settle_time: float
    stand_tol: float
    gen_period: float
    T: float


def loop_limits(loop: Any = None) -> Limits:
    """:class:`Limits` of a ``LoopConfig`` (default: ``LoopConfig()``), flat or with ``.limits`` /
    ``.pattern`` sub-configurations."""
    if loop is None:
        from zmpmpc.plants.lipm.adapter import LoopConfig

        loop = LoopConfig()
    lim = getattr(loop, "limits", loop)
    pat = getattr(loop, "pattern", loop)
    return Limits(sole=lim.sole, landing_area=lim.landing_area, swing_limits=lim.swing_limits,
                  max_step_duration=float(lim.max_step_duration), settle_time=float(loop.settle_time),
                  stand_tol=float(loop.stand_tol), gen_period=float(pat.gen_period), T=float(pat.T))


@dataclass(frozen=True)
class Nominal:
    """The undisturbed walk of the push table (adjuster 'none'), logged at 1 ms."""

    plan: FootstepPlan
    com: np.ndarray
    vel: np.ndarray
    zmp: np.ndarray


@lru_cache(maxsize=1)
def nominal() -> Nominal:
    """The push-table gait (:func:`~zmpmpc.studies.scenarios.push_plan`) walked without a push."""
    from zmpmpc.plants.lipm.adapter import run

    plan = push_plan()
    res = run(plan, "none")
    if not res.survived:  # pragma: no cover - the nominal walk is a regression-tested scenario
        raise RuntimeError(f"the undisturbed push-table walk fell: {res.reason}")
    return Nominal(plan, np.asarray(res.com), np.asarray(res.vel), np.asarray(res.zmp_measured))


@dataclass
class BoundResult:
    """The bound of one cell.

    Attributes:
        direction, phase, row: the cell ('bound' or 'bound-1step').
        max_push_bw: largest certified push [body weight] (``upper`` if the cap was reached): the
            attained value; ``upper_bound`` (property, from ``info``) the proven ceiling.
        extensions: (e_n, e_n+1, e_n+2) [s] of the best timing.
        footholds: (3, 2) positions of x_f^{n+1..n+3} of the best solution.
        lp_solves: LPs solved; replays: open-loop replays run; wall_time [s].
        replay_status, replay_reason: the replay of the best solution ('ok' or 'fallen').
        max_saturation: largest distance [m] the replayed demand was outside the support.
        zmp_blocks: (n_blocks, 2) the optimal actual ZMP on 10 ms blocks from the push start.
        xi_final: (2,) capture point at the start of the final support (the ZMP afterwards).
        info: diagnostics (``unpolished_bw``: the value before the polish).
    """

    direction: str
    phase: float
    row: str
    max_push_bw: float
    extensions: tuple[float, float, float]
    footholds: np.ndarray
    lp_solves: int
    replays: int
    wall_time: float
    replay_status: str = ""
    replay_reason: str = ""
    max_saturation: float = 0.0
    zmp_blocks: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    xi_final: np.ndarray = field(default_factory=lambda: np.zeros(2))
    upper: float = 1.5
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def upper_bound(self) -> float:
        """The proven upper bound [bw] (:mod:`zmpmpc.studies.bound_bb`): no allowed trajectory survives more."""
        return float(self.info.get("upper_bound", math.nan))


class _Problem:
    """The geometry of one cell and timing (module docstring)."""

    def __init__(self, direction: str, phase: float, duration_fraction: float, step: int,
                 ext: tuple[float, float, float], lim: Limits, pc: PlantConfig) -> None:
        nom = nominal()
        plan0 = nom.plan
        if step < 1 or step + 3 >= plan0.n_steps:
            raise ValueError(f"step must be in [1, {plan0.n_steps - 4}] (three steps must follow it), got {step}")
        if np.any(plan0.footsteps[:, 2] != 0.0):
            raise ValueError("the bound is implemented for straight walking (every foot heading 0)")
        self.step, self.lim, self.pc = step, lim, pc
        self.ext = tuple(float(e) for e in ext)
        plan = plan0.copy()
        for i, e in enumerate(self.ext):
            n = step + i
            if e < -1e-12 or plan.durations[n] + e > lim.max_step_duration + 1e-9:
                room = lim.max_step_duration - plan.durations[n]
                raise ValueError(f"extension of step {n} must be in [0, {room:.3f}] s "
                                 f"(max_step_duration {lim.max_step_duration} s), got {e}")
            if e > 0:
                plan.extend_step(n, round(e / lim.T) * lim.T)
        self.plan0, self.plan = plan0, plan
        spec = PushSpec(step=step, phase=phase, duration_fraction=duration_fraction, fraction_bw=1.0,
                        direction=direction)
        self.force = spec.force(plan0, pc.mass, pc.g)  # 1 bw in the push direction
        self.u = direction_vector(plan0, step, direction)
        dt = pc.dt
        self.dt = dt
        ms = lambda t: int(round(t / dt))  # noqa: E731
        self.Kp = ms(self.force.t)
        self.Kc = int(math.ceil((self.force.t - 1e-9) / lim.gen_period)) * ms(lim.gen_period)
        self.Tn = [ms(t) for t in plan.step_start_times()]
        half = ms(plan.T_dl / 2.0)
        self.half = half
        self.Ks = self.Tn[step + 3] - half  # start of the last dual support (final polygon from here)
        # plant.t of the end check (the loop runs t_end + settle_time of the *initial* plan)
        self.Kend = int(math.floor((plan0.t_end + lim.settle_time - plan0.t0) / dt + 1e-9)) + 1
        if self.Ks >= self.Kend:
            raise ValueError(f"extensions {self.ext} leave no settling time before the end check")
        # the loop's plant times: t accumulates dt from t0, the force is active where external_force says
        K = self.Ks - self.Kp
        probe = LIPMPlant(pc, com=np.zeros(2), vel=np.zeros(2), disturbances=[self.force])
        t_acc = plan0.t0
        active = np.zeros(K, dtype=bool)
        for k in range(self.Ks):
            if k >= self.Kp:
                active[k - self.Kp] = any(f != 0.0 for f in probe.external_force(t_acc))
            t_acc += dt
        self.active = active
        # blocks
        edges = [self.Kp] + list(range((self.Kp // BLOCK_MS + 1) * BLOCK_MS, self.Ks, BLOCK_MS)) + [self.Ks]
        self.edges = np.array(edges)
        self.nb = len(edges) - 1
        w = pc.omega
        self.omega = w
        a = math.exp(w * dt)
        j = np.arange(K)
        cxi = (1.0 - a) * a ** (K - 1 - j)  # coefficient of q_j in xi_K
        cze = (1.0 - 1.0 / a) * (1.0 / a) ** (K - 1 - j)
        blk = np.searchsorted(self.edges, j + self.Kp, side="right") - 1
        self.bxi = np.bincount(blk, cxi, self.nb)
        self.bze = np.bincount(blk, cze, self.nb)
        self.sxi = -pc.h * float(cxi[active].sum())  # times u_i: coefficient of s
        self.sze = -pc.h * float(cze[active].sum())
        c0, v0 = nom.com[self.Kp], nom.vel[self.Kp]
        self.xi0, self.ze0 = c0 + v0 / w, c0 - v0 / w
        self.axi, self.aze = a ** K, a ** (-K)
        self.vgain = 0.5 * w * math.exp(-w * (self.Kend - self.Ks) * dt)
        # block transitions xi(e_{j+1}) = A_j xi(e_j) + B_j p_j + S_j s u (for the fall-check rows)
        lens = np.diff(self.edges)
        self.blk_A = a ** lens
        self.blk_B = 1.0 - self.blk_A
        end_of = self.edges[blk + 1] - self.Kp  # ms offset of each ms' block end
        self.blk_S = np.bincount(blk, np.where(active, -pc.h * (1.0 - a) * a ** (end_of - 1 - j), 0.0), self.nb)
        self.cum = np.concatenate(([0], np.cumsum(lens)))  # ms from t_p to each edge
        self.a = a
        # phases of the blocks: list of (foot indices, weights at the block middle) per block
        self.phases = [self._phase(int(e0), int(e1)) for e0, e1 in zip(edges[:-1], edges[1:])]
        # swing reach of each free foothold
        self.reach = self._reach()

    def xi_edges(self, p: np.ndarray, s: float) -> np.ndarray:
        """(nb + 1, 2) exact capture point at the block edges for ZMP blocks ``p`` and magnitude s."""
        out = np.empty((self.nb + 1, 2))
        out[0] = self.xi0
        for j in range(self.nb):
            out[j + 1] = self.blk_A[j] * out[j] + self.blk_B[j] * p[j] + self.blk_S[j] * s * self.u
        return out

    def xi_row(self, m: int, ax: int) -> tuple[np.ndarray, float, float]:
        """xi(e_m)[ax] = coef @ p[:, ax] + const + scoef * s (coef over all nb blocks)."""
        coef = np.zeros(self.nb)
        pw = self.a ** (self.cum[m] - self.cum[1:m + 1])  # a^(e_m - e_{j+1})
        coef[:m] = self.blk_B[:m] * pw
        return coef, float(self.a ** self.cum[m] * self.xi0[ax]), float(np.dot(self.blk_S[:m], pw) * self.u[ax])

    def region_feet(self, k: int) -> tuple[int, ...]:
        """Footholds whose soles span the plant's fall region during block k (the loop's definition)."""
        Tn, half = self.Tn, self.half
        k0 = int(self.edges[k])
        n = max(i for i in range(len(Tn) - 1) if Tn[i] <= k0)
        last = len(Tn) - 2
        if n >= last:
            return (n - 1, n)
        if n >= 1 and k0 < Tn[n] + half:
            return (n - 1, n, n + 1)
        return (n, n + 1)

    def _phase(self, k0: int, k1: int) -> tuple[tuple[int, ...], float, str]:
        """(feet, ramp r at the block middle, kind) with kind 'single' / 'dual'."""
        Tn, half = self.Tn, self.half
        n = max(i for i in range(len(Tn) - 1) if Tn[i] <= k0)
        mid = 0.5 * (k0 + k1)
        if n >= 1 and k0 < Tn[n] + half:
            return (n - 1, n), (mid - (Tn[n] - half)) / (2 * half), "dual"
        if k0 >= Tn[n + 1] - half:
            return (n, n + 1), (mid - (Tn[n + 1] - half)) / (2 * half), "dual"
        return (n,), 1.0, "single"

    def _reach(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per free foothold (n+1, n+2, n+3): (lo, hi) (2,) of what the swing redesign reaches, as
        the interval of the landing point relative to the swing start (lo/hi absolute for n+1)."""
        plan0, plan, n, lim = self.plan0, self.plan, self.step, self.lim
        out = []
        # next foot: from its state on the nominal swing at the first cycle at or after t_p
        start, end = plan0.swing_foot(n)
        sw = SwingTrajectory(start[:2], end[:2], *plan0.single_support_interval(n), limits=lim.swing_limits)
        t_c = plan0.t0 + self.Kc * self.dt
        td = plan.single_support_interval(n)[1]
        if t_c <= sw.t_liftoff:
            x0, v0, a0 = start[:2], np.zeros(2), np.zeros(2)
            tau = td - sw.t_liftoff
        else:
            x0, v0, a0 = sw.state(t_c)
            tau = td - t_c
        lo, hi = np.empty(2), np.empty(2)
        for i in range(2):
            lo[i], hi[i] = reachable_interval(x0[i], v0[i], a0[i], tau, lim.swing_limits)
        if np.any(np.isnan(lo)):
            lo, hi = end[:2].copy(), end[:2].copy()  # the loop keeps the target when nothing is reachable
        out.append((lo, hi))
        for m in (n + 1, n + 2):  # later feet: a full swing from rest, relative to the lift-off foot
            a_, b_ = plan.single_support_interval(m)
            lo, hi = np.empty(2), np.empty(2)
            for i in range(2):
                lo[i], hi[i] = reachable_interval(0.0, 0.0, 0.0, b_ - a_, lim.swing_limits)
            out.append((lo, hi))
        return out


class _Rows:
    """Sparse inequality rows G x <= h built one at a time."""

    def __init__(self) -> None:
        self.i: list[int] = []
        self.j: list[int] = []
        self.v: list[float] = []
        self.h: list[float] = []
        self.eq_i: list[int] = []
        self.eq_j: list[int] = []
        self.eq_v: list[float] = []
        self.b: list[float] = []

    def le(self, coefs: dict[int, float], rhs: float) -> None:
        r = len(self.h)
        for j, v in coefs.items():
            if v != 0.0:
                self.i.append(r)
                self.j.append(j)
                self.v.append(float(v))
        self.h.append(float(rhs))

    def between(self, coefs: dict[int, float], lo: float, hi: float) -> None:
        if hi < math.inf:
            self.le(coefs, hi)
        if lo > -math.inf:
            self.le({j: -v for j, v in coefs.items()}, -lo)

    def eq(self, coefs: dict[int, float], rhs: float) -> None:
        r = len(self.b)
        for j, v in coefs.items():
            self.eq_i.append(r)
            self.eq_j.append(j)
            self.eq_v.append(float(v))
        self.b.append(float(rhs))


@dataclass
class _LPSolution:
    s: float
    p: np.ndarray  # (nb, 2)
    feet: np.ndarray  # (3, 2) x_f^{n+1..n+3}
    xi_s: np.ndarray  # (2,)


def _solve_lp(pr: _Problem, one_step: bool, upper: float, *, fixed_feet: np.ndarray | None = None,
              ramps: dict[int, float] | None = None, terminal_r: float | None = None,
              cuts: Sequence[tuple[int, int, int, float]] = ()) -> _LPSolution | None:
    """Largest s for the timing of ``pr`` (module docstring). ``fixed_feet``: footholds fixed, exact
    hulls; ``ramps``: block -> r of the dual supports (default the designed ramp); ``terminal_r``:
    xi(t_s) in K + (1 - r) x_f^{n+2} + r x_f^{n+3} instead of the overlap box; ``cuts``: fall-check
    rows (edge m, foot a, foot b, rho): xi(e_m) - (1 - rho) x_a - rho x_b in K + O, O the 16-gon
    inscribed in the disk of radius ``fall_margin`` - 1 mm (the plant's criterion, inner approximation)."""
    lp = _LP(pr, fixed_feet)
    lp.support(ramps)
    lp.terminal(terminal_r)
    lp.end_speed()
    lp.fall_cuts(cuts)
    lp.footholds(one_step)
    return lp.solve(upper)


class _LP:
    """The LP of :func:`_solve_lp`, built section by section. Variables: the ZMP blocks p_k (x then y,
    ``nb`` each), the footholds x_f^{n+1..n+3} (x, y each; fixed by bounds when ``fixed_feet``), s.
    Each ``xi_exp[ax]`` / ``ze_exp[ax]`` is xi(t_s) / zeta(t_s) on axis ax as (coefs, const), affine in
    the variables (module docstring)."""

    def __init__(self, pr: _Problem, fixed_feet: np.ndarray | None) -> None:
        self.pr, self.fixed_feet = pr, fixed_feet
        self.nb, self.n = pr.nb, pr.step
        self.hx, self.hy = pr.lim.sole.half_extents()
        self.i_s = 2 * self.nb + 6
        self.nv = self.i_s + 1
        self.rows = _Rows()
        self.lb = np.full(self.nv, -np.inf)
        self.ub = np.full(self.nv, np.inf)
        u = pr.u
        self.xi_exp: list[tuple[dict[int, float], float]] = []
        self.ze_exp: list[tuple[dict[int, float], float]] = []
        for ax in range(2):
            xe = {self.ipx(k, ax): float(pr.bxi[k]) for k in range(self.nb)}
            xe[self.i_s] = pr.sxi * float(u[ax])
            ze = {self.ipx(k, ax): float(pr.bze[k]) for k in range(self.nb)}
            ze[self.i_s] = pr.sze * float(u[ax])
            self.xi_exp.append((xe, pr.axi * float(pr.xi0[ax])))
            self.ze_exp.append((ze, pr.aze * float(pr.ze0[ax])))

    def ipx(self, k: int, ax: int) -> int:
        """Index of the ZMP block k on axis ax."""
        return k + ax * self.nb

    def ifoot(self, f: int, ax: int) -> int:
        """Index of foothold f in n+1..n+3 on axis ax."""
        return 2 * self.nb + 2 * (f - self.n - 1) + ax

    def foot(self, f: int, ax: int) -> tuple[dict[int, float], float]:
        """x_f^f[ax] as (coefs, const): a constant for the past feet and with ``fixed_feet``."""
        if f <= self.n:
            return {}, float(self.pr.plan.footsteps[f, ax])
        if self.fixed_feet is not None:
            return {}, float(self.fixed_feet[f - self.n - 1, ax])
        return {self.ifoot(f, ax): 1.0}, 0.0

    def in_sole_combo(self, point: dict[int, float], const: float, ax: int, weights: dict[int, float],
                      lo_off: float, hi_off: float) -> None:
        """lo_off <= point + const - sum w_f x_f[ax] <= hi_off."""
        co = dict(point)
        c = const
        for f, wgt in weights.items():
            fc, fk = self.foot(f, ax)
            for j, v in fc.items():
                co[j] = co.get(j, 0.0) - wgt * v
            c -= wgt * fk
        self.rows.between(co, lo_off - c, hi_off - c)

    def _hull_of_fixed(self, a: Sequence[float], b: Sequence[float]) -> ConvexPolygon:
        """Convex hull of the two soles at the fixed footholds a, b (x, y)."""
        return double_support_polygon((a[0], a[1], 0.0), (b[0], b[1], 0.0), 2 * self.hx, 2 * self.hy)

    def support(self, ramps: dict[int, float] | None) -> None:
        """The ZMP of each block in its support: the sole in single support; in double support the
        exact hull with fixed feet, else the sole moved along the ramp r_k between the two feet."""
        half = (self.hx, self.hy)
        for k, (feet_k, r, kind) in enumerate(self.pr.phases):
            if kind == "single":
                for ax in range(2):
                    self.in_sole_combo({self.ipx(k, ax): 1.0}, 0.0, ax, {feet_k[0]: 1.0}, -half[ax], half[ax])
                continue
            fa, fb = feet_k
            if self.fixed_feet is not None:
                poly = self._hull_of_fixed((self.foot(fa, 0)[1], self.foot(fa, 1)[1]),
                                           (self.foot(fb, 0)[1], self.foot(fb, 1)[1]))
                for nx, ny, d in poly.halfplanes:
                    self.rows.le({self.ipx(k, 0): nx, self.ipx(k, 1): ny}, d)
            else:
                rk = r if ramps is None or k not in ramps else ramps[k]
                for ax in range(2):
                    self.in_sole_combo({self.ipx(k, ax): 1.0}, 0.0, ax, {fa: 1.0 - rk, fb: rk}, -half[ax], half[ax])

    def terminal(self, terminal_r: float | None) -> None:
        """xi(t_s) in the final polygon of feet n+2, n+3: their exact hull (fixed feet), the sole at
        (1 - r) x_f^{n+2} + r x_f^{n+3} (``terminal_r``), or the box both soles cover at a common x."""
        n, hx, hy, xi_exp = self.n, self.hx, self.hy, self.xi_exp
        fa, fb = n + 2, n + 3
        if self.fixed_feet is not None:
            poly = self._hull_of_fixed(self.fixed_feet[1], self.fixed_feet[2])
            for nx, ny, d in poly.halfplanes:
                co: dict[int, float] = {}
                for ax, nn in ((0, nx), (1, ny)):
                    for j, v in xi_exp[ax][0].items():
                        co[j] = co.get(j, 0.0) + nn * v
                self.rows.le(co, d - nx * xi_exp[0][1] - ny * xi_exp[1][1])
        elif terminal_r is not None:
            half = (hx, hy)
            for ax in range(2):
                self.in_sole_combo(xi_exp[ax][0], xi_exp[ax][1], ax, {fa: 1.0 - terminal_r, fb: terminal_r},
                                   -half[ax], half[ax])
        else:
            # x within both soles' x ranges, y between the outer edges
            for f in (fa, fb):
                self.in_sole_combo(xi_exp[0][0], xi_exp[0][1], 0, {f: 1.0}, -hx, hx)
            left, right = (fa, fb) if self.pr.plan.sides[fa] == "left" else (fb, fa)
            self.in_sole_combo(xi_exp[1][0], xi_exp[1][1], 1, {left: 1.0}, -math.inf, hy)
            self.in_sole_combo(xi_exp[1][0], xi_exp[1][1], 1, {right: 1.0}, -hy, math.inf)

    def end_speed(self) -> None:
        """|vgain (xi - zeta)| <= END_SPEED at t_s on each axis (the CoM speed at the end)."""
        vgain = self.pr.vgain
        for ax in range(2):
            co = {j: vgain * v for j, v in self.xi_exp[ax][0].items()}
            for j, v in self.ze_exp[ax][0].items():
                co[j] = co.get(j, 0.0) - vgain * v
            c = vgain * (self.xi_exp[ax][1] - self.ze_exp[ax][1])
            self.rows.between(co, -END_SPEED - c, END_SPEED - c)

    def fall_cuts(self, cuts: Sequence[tuple[int, int, int, float]]) -> None:
        """The fall-check rows (see :func:`_solve_lp`): the 16 half-planes of K + O per cut."""
        pr, hx, hy = self.pr, self.hx, self.hy
        R = (pr.pc.fall_margin - 1e-3) * math.cos(math.pi / 16)
        for m, fa_, fb_, rho in cuts:
            xr = [pr.xi_row(m, ax) for ax in range(2)]
            for i in range(16):
                nx, ny = math.cos(i * math.pi / 8), math.sin(i * math.pi / 8)
                co: dict[int, float] = {}
                const = 0.0
                for ax, nn in ((0, nx), (1, ny)):
                    if abs(nn) < 1e-15:
                        continue
                    coef, c0, sc = xr[ax]
                    for k in np.nonzero(coef)[0]:
                        co[self.ipx(int(k), ax)] = co.get(self.ipx(int(k), ax), 0.0) + nn * float(coef[k])
                    co[self.i_s] = co.get(self.i_s, 0.0) + nn * sc
                    const += nn * c0
                    for f, wgt in ((fa_, 1.0 - rho), (fb_, rho)):
                        fc, fk = self.foot(f, ax)
                        for j, v in fc.items():
                            co[j] = co.get(j, 0.0) - nn * wgt * v
                        const -= nn * wgt * fk
                self.rows.le(co, hx * abs(nx) + hy * abs(ny) + R - const)

    def footholds(self, one_step: bool) -> None:
        """Footholds: the landing area relative to the (moved) stance, the swing reach (foot n+1 in
        world bounds, the later ones relative to their lift-off foot), ``one_step``: n+2, n+3 shifted
        with n+1; with ``fixed_feet`` all three fixed by their bounds."""
        n, lb, ub, rows = self.n, self.lb, self.ub, self.rows
        ifoot, foot = self.ifoot, self.foot
        if self.fixed_feet is not None:
            for f in range(3):
                for ax in range(2):
                    lb[ifoot(n + 1 + f, ax)] = ub[ifoot(n + 1 + f, ax)] = float(self.fixed_feet[f, ax])
            return
        la = self.pr.lim.landing_area
        for f in (n + 1, n + 2, n + 3):
            sgn = 1.0 if self.pr.plan.sides[f] == "left" else -1.0  # lateral = sgn * (y_f - y_stance)
            sx, sxk = foot(f - 1, 0)
            sy, syk = foot(f - 1, 1)
            co = {ifoot(f, 0): 1.0}
            for j, v in sx.items():
                co[j] = co.get(j, 0.0) - v
            rows.between(co, la.x_min + sxk, la.x_max + sxk)
            co = {ifoot(f, 1): sgn}
            for j, v in sy.items():
                co[j] = co.get(j, 0.0) - sgn * v
            rows.between(co, la.lateral_min + sgn * syk, la.lateral_max + sgn * syk)
            lo, hi = self.pr.reach[f - n - 1]
            for ax in range(2):
                if f == n + 1:
                    lb[ifoot(f, ax)] = max(lb[ifoot(f, ax)], lo[ax])
                    ub[ifoot(f, ax)] = min(ub[ifoot(f, ax)], hi[ax])
                else:  # relative to the lift-off foot x_f^{f-2}
                    lc, sk = foot(f - 2, ax)  # the lift-off foot's coefficients and constant
                    co = {ifoot(f, ax): 1.0}
                    for j, v in lc.items():
                        co[j] = co.get(j, 0.0) - v
                    rows.between(co, lo[ax] + sk, hi[ax] + sk)
        if one_step:
            F = self.pr.plan.footsteps
            for f in (n + 2, n + 3):
                for ax in range(2):
                    rows.eq({ifoot(f, ax): 1.0, ifoot(n + 1, ax): -1.0}, float(F[f, ax] - F[n + 1, ax]))

    def solve(self, upper: float) -> _LPSolution | None:
        """max s, 0 <= s <= ``upper``, subject to the rows; None when the LP has no solution."""
        from zmpmpc.qp import Problem, solve_problem

        nb, nv, i_s, rows, pr = self.nb, self.nv, self.i_s, self.rows, self.pr
        self.lb[i_s], self.ub[i_s] = 0.0, float(upper)
        q = np.zeros(nv)
        q[i_s] = -1.0
        G = sp.csc_matrix((rows.v, (rows.i, rows.j)), shape=(len(rows.h), nv))
        A = b = None
        if rows.b:
            A = sp.csc_matrix((rows.eq_v, (rows.eq_i, rows.eq_j)), shape=(len(rows.b), nv))
            b = np.array(rows.b)
        prob = Problem(P=sp.csc_matrix((nv, nv)), q=q, G=G, h=np.array(rows.h), A=A, b=b, lb=self.lb, ub=self.ub,
                       name="recovery bound")
        sol = solve_problem(prob, SOLVER, primal_tol=1e-7, dual_tol=1e-3)
        if not sol.found or sol.x is None:
            return None
        x = sol.x
        p = np.column_stack([x[:nb], x[nb:2 * nb]])
        feet = x[2 * nb:2 * nb + 6].reshape(3, 2).copy()
        u = pr.u
        xi_s = np.array([pr.axi * pr.xi0[ax] + float(pr.bxi @ p[:, ax]) + pr.sxi * u[ax] * x[i_s]
                         for ax in range(2)])
        return _LPSolution(float(x[i_s]), p, feet, xi_s)


def _fall_cuts(pr: _Problem, sol: _LPSolution) -> list[tuple[int, int, int, float]]:
    """Fall-check rows violated by ``sol``: the capture point at a block edge farther than
    ``fall_margin`` - 1 mm from the fall region of the block (both edges of every block: inside a
    block the ZMP and the force are constant, so xi moves on a straight segment and its distance to
    the block's convex region is largest at an end)."""
    hx, hy = pr.lim.sole.half_extents()
    xi = pr.xi_edges(sol.p, sol.s)
    F = pr.plan.footsteps
    n = pr.step
    lim_d = pr.pc.fall_margin - 1e-3 - 1e-4

    def pos(f: int) -> np.ndarray:
        return sol.feet[f - n - 1] if f > n else F[f, :2]

    polys: dict[tuple[int, ...], ConvexPolygon] = {}

    def hull(feet: tuple[int, ...]) -> ConvexPolygon:
        if feet not in polys:
            polys[feet] = ConvexPolygon(np.vstack([sole_corners(np.array([*pos(f), 0.0]), 2 * hx, 2 * hy)
                                                   for f in feet]))
        return polys[feet]

    worst: dict[int, tuple[float, int, int, float]] = {}
    for k in range(pr.nb):
        feet = pr.region_feet(k)
        for m in (k, k + 1):
            x, y = float(xi[m, 0]), float(xi[m, 1])
            if hull(feet).distance(x, y) <= lim_d:
                continue
            pairs = [(a, b) for i, a in enumerate(feet) for b in feet[i + 1:]]
            d, fa, fb = min((hull((a, b)).distance(x, y), a, b) for a, b in pairs)
            cx, cy = hull((fa, fb)).project(x, y)
            rho = _ramp_of(np.array([cx, cy]), pos(fa), pos(fb), (hx, hy), 0.5)
            if m not in worst or d > worst[m][0]:
                worst[m] = (d, fa, fb, rho)
    return [(m, fa, fb, rho) for m, (d, fa, fb, rho) in sorted(worst.items())]


def _solve_checked(pr: _Problem, one_step: bool, upper: float, cuts: Sequence[tuple] = (), rounds: int = 12,
                   **kw: Any) -> tuple[_LPSolution | None, int, list[tuple]]:
    """:func:`_solve_lp` with the plant's fall criterion added as cuts until no block edge violates
    it (None if it still does after ``rounds`` LPs). Returns (solution, LPs solved, cuts)."""
    cuts = list(cuts)
    for i in range(rounds):
        sol = _solve_lp(pr, one_step, upper, cuts=cuts, **kw)
        if sol is None:
            return None, i + 1, cuts
        new = [c for c in _fall_cuts(pr, sol) if c not in cuts]
        if not new:
            return sol, i + 1, cuts
        cuts += new
    return None, rounds, cuts


def final_plan(pr: _Problem, feet: np.ndarray) -> FootstepPlan:
    """The plan after the bound's edits: the extensions of ``pr`` and footholds ``feet`` (3, 2)."""
    plan = pr.plan.copy()
    n = pr.step
    for i in range(3):
        f = n + 1 + i
        plan.move_step(f, np.asarray(feet[i]) - plan.footsteps[f, :2], shift_following=(i == 2))
    return plan


def replay(pr: _Problem, sol: _LPSolution) -> tuple[str, str, float]:
    """Replay ``sol`` open loop on :class:`LIPMPlant` from t0: the nominal walk's actual ZMP before
    the push, the LP's blocks after it, p = xi(t_s) from the final support on; support polygons,
    fall checks (every 5 ms) and the end check as in the loop. Returns (status, reason, largest
    distance the demand was outside the support)."""
    nom = nominal()
    pc, lim = pr.pc, pr.lim
    plan0 = pr.plan0
    plan1 = final_plan(pr, sol.feet)
    ts0, ts1 = plan0.step_start_times(), plan1.step_start_times()
    K = pr.Kend
    dem = np.empty((K, 2))
    dem[:pr.Kp] = nom.zmp[:pr.Kp]
    for k in range(pr.nb):
        dem[pr.edges[k]:pr.edges[k + 1]] = sol.p[k]
    dem[pr.Ks:] = sol.xi_s
    p0 = plan0.reference_zmp(np.array([plan0.t0]))[0]
    f = pr.force
    push = Force(t=f.t, duration=f.duration, force=(f.force[0] * sol.s, f.force[1] * sol.s))
    plant = LIPMPlant(pc, com=p0.copy(), vel=np.zeros(2), zmp=p0, disturbances=[push], t=plan0.t0)
    from zmpmpc.control.controller import SupportTracker

    support = SupportTracker(lim.sole)  # the loop's support polygons and fall regions
    sat = 0.0
    for k in range(K):
        t = plan0.t0 + k * pr.dt
        plan, ts = (plan0, ts0) if k < pr.Kc else (plan1, ts1)
        n = plan.step_index(t)
        sup, region, _ = support.at(plan, ts, t, n)
        if k >= pr.Kp:
            sx, sy = sup.project(float(dem[k, 0]), float(dem[k, 1]))
            sat = max(sat, math.hypot(sx - dem[k, 0], sy - dem[k, 1]))
        plant.step((float(dem[k, 0]), float(dem[k, 1])), sup)
        if k % 5 == 0 or k == K - 1:
            st = plan.footsteps[n]
            why = plant.fallen(region, (float(st[0]), float(st[1])))
            if why is not None:
                return "fallen", f"t = {plant.t:.3f} s: {why}", sat
    sup, _, _ = support.at(plan1, ts1, plant.t, plan1.n_steps - 1)
    xi = plant.capture_point
    d = sup.distance(float(xi[0]), float(xi[1]))
    plant.sync_arrays()  # plant.vel: the integrated velocity (the same floats)
    v = float(np.hypot(plant.vel[0], plant.vel[1]))
    if d > lim.stand_tol or v > 0.05:
        return "fallen", f"did not end standing: capture point {d:.4f} m outside, |v| = {v:.4f} m/s", sat
    return "ok", "", sat


def _polish(pr: _Problem, one_step: bool, upper: float, sol: _LPSolution, cuts: list[tuple],
            rounds: int = 6) -> tuple[_LPSolution, int]:
    """Alternate: exact hulls with the footholds fixed, then footholds free with the ramps r_k (and
    the terminal r) read off that solution. Each LP contains the previous optimum."""
    n_lp = 0
    hx, hy = pr.lim.sole.half_extents()
    best = sol
    for _ in range(rounds):
        fixed, k, cuts = _solve_checked(pr, one_step, upper, cuts, fixed_feet=best.feet)
        n_lp += k
        if fixed is None or fixed.s < best.s - 1e-9:
            break
        feet_all = {pr.step + 1 + i: fixed.feet[i] for i in range(3)}
        F = pr.plan.footsteps

        def pos(f: int) -> np.ndarray:
            return feet_all.get(f, F[f, :2])

        ramps: dict[int, float] = {}
        for k, (feet_k, r, kind) in enumerate(pr.phases):
            if kind != "dual":
                continue
            ramps[k] = _ramp_of(fixed.p[k], pos(feet_k[0]), pos(feet_k[1]), (hx, hy), r)
        tr = _ramp_of(fixed.xi_s, pos(pr.step + 2), pos(pr.step + 3), (hx, hy), 0.5)
        free, k, cuts = _solve_checked(pr, one_step, upper, cuts, ramps=ramps, terminal_r=tr)
        n_lp += k
        cand = max([c for c in (fixed, free) if c is not None], key=lambda c: c.s)
        if cand.s <= best.s + 1e-6:
            best = cand if cand.s > best.s else best
            break
        best = cand
    return best, n_lp


def _ramp_of(p: np.ndarray, xa: np.ndarray, xb: np.ndarray, half: tuple[float, float], default: float) -> float:
    """An r in [0, 1] with p - (1 - r) x_a - r x_b in K (the middle of the interval of such r)."""
    lo, hi = 0.0, 1.0
    d = xb - xa
    for ax in range(2):
        e = p[ax] - xa[ax]
        if abs(d[ax]) < 1e-12:
            continue
        r1, r2 = (e - half[ax]) / d[ax], (e + half[ax]) / d[ax]
        lo, hi = max(lo, min(r1, r2)), min(hi, max(r1, r2))
    if lo > hi + 1e-9:
        return default
    return float(0.5 * (lo + hi))


@dataclass(frozen=True)
class BoundSettings:
    """How :func:`cell_bound` bounds a cell: the push, the cap, the branch and bound's budget, the
    certification.

    Attributes:
        duration_fraction: push duration as a fraction of the single support (push table: 0.1), > 0.
        step: the pushed step of :func:`~zmpmpc.studies.scenarios.push_plan`.
        upper: cap of the magnitude [bw] (the push table's bisection interval), > 0.
        gap: the branch and bound stops when (upper bound - candidate) <= gap x upper bound, in (0, 1)
            (0.7 %: the certified value may lose a little to the end-speed and fall tests the
            candidates' values leave out, the table's goal is 1 %); max_nodes, max_time [s]: its
            budget (the cell then states its gap).
        polish: polish the best candidates with free footholds (:func:`_polish`) before the replay.
        in_loop: also bisect :func:`plan_in_loop` (the attained plan handed to the loop), in ``info``.
        loop: the ``LoopConfig`` whose limits apply (default ``LoopConfig()``).
        plant_config: the LIPM plant (default ``PlantConfig()``; only the fall criterion may differ:
            the state at the push comes from the default walk).
    """

    duration_fraction: float = 0.1
    step: int = 3
    upper: float = 1.5
    gap: float = 0.007
    max_nodes: int = 5000
    max_time: float = 20.0
    polish: bool = True
    in_loop: bool = False
    loop: Any = None
    plant_config: PlantConfig | None = None

    def __post_init__(self) -> None:
        positive("upper", self.upper)
        positive("duration_fraction", self.duration_fraction)
        if not 0.0 < self.gap < 1.0:
            raise ValueError(f"gap must be in (0, 1), got {self.gap!r}")
        pc = self.plant()
        if pc != PlantConfig(fall_margin=pc.fall_margin, max_com_error=pc.max_com_error):
            raise ValueError(f"plant_config must be the push table's LIPM (default PlantConfig, only fall_margin "
                             f"and max_com_error may differ: the state at the push comes from the default walk), "
                             f"got {pc!r}")

    def plant(self) -> PlantConfig:
        """The LIPM plant's configuration (:attr:`plant_config`, default ``PlantConfig()``)."""
        return self.plant_config if self.plant_config is not None else PlantConfig()


def cell_bound(direction: str, phase: float, row: str = "bound", settings: BoundSettings | None = None,
               **legacy: Any) -> BoundResult:
    """The bound of one push-table cell: the upper bound by branch and bound over the relaxation of
    :mod:`zmpmpc.studies.bound_bb` (``upper_bound``, >= every allowed trajectory's push) and the best
    certified trajectory (``max_push_bw``: its exact LP at a fixed timing and footholds, polished,
    replayed on :class:`LIPMPlant`).

    Args:
        direction: one of :data:`~zmpmpc.studies.scenarios.DIRECTIONS`.
        phase: push start as a fraction of the single support, in [0, 1).
        row: 'bound' (three footholds, three extensions) or 'bound-1step' (the next foothold, the
            pushed step's extension).
        settings: the push, the cap, the budget, the certification (:class:`BoundSettings`).

    Deprecated form (0.1, goes in 0.3; it warns): the fields of :class:`BoundSettings` as keywords,
    ``cell_bound(direction, phase, row, polish=False, ...)``.
    """
    from zmpmpc.studies import bound_bb as BB

    s = _bound_settings("cell_bound", settings, legacy)
    if row not in ROWS:
        raise ValueError(f"row must be one of {', '.join(ROWS)}, got {row!r}")
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    if not 0.0 <= phase < 1.0:
        raise ValueError(f"phase must be in [0, 1), got {phase!r}")
    wall0 = time.perf_counter()
    one = row == "bound-1step"
    cell = BB.BoundCell(direction, phase, one, s.duration_fraction, s.step, loop_limits(s.loop), s.plant())
    problem = _TimingProblems(cell, direction, phase, s)
    bb = BB.branch_and_bound(cell, upper=s.upper, gap=s.gap, max_nodes=s.max_nodes, max_time=s.max_time)
    best, n_lp, n_rep = _certify(_candidate_timings(bb), problem, one, s)
    n_lp += bb.lps
    info = _bb_info(bb)
    if best is None:
        return BoundResult(direction, float(phase), row, 0.0, (0.0, 0.0, 0.0), np.full((3, 2), np.nan), n_lp,
                           n_rep, time.perf_counter() - wall0, "none", "no candidate survived the replay",
                           upper=s.upper, info=info)
    e, pr, sol, status, reason, sat = best
    ub = info["upper_bound"]
    info["gap"] = (ub - sol.s) / ub if ub > 0 else 0.0
    info["fall_cuts"] = 0
    ext = tuple(x * BB.E_STEP_MS / 1000.0 for x in e)
    out = BoundResult(direction, float(phase), row, float(sol.s), (float(ext[0]), float(ext[1]), float(ext[2])),
                      np.asarray(sol.feet, float), n_lp, n_rep, time.perf_counter() - wall0, status, reason,
                      float(sat), sol.p, sol.xi_s, s.upper, info)
    if s.in_loop and row == "bound":
        out.info["plan_in_loop_bw"] = plan_in_loop(out, tol=0.01, lo_fraction=0.3)
    out.wall_time = time.perf_counter() - wall0
    return out


def _bound_settings(func: str, settings: BoundSettings | None, legacy: dict[str, Any]) -> BoundSettings:
    """The given settings, the default, or (deprecated, it warns) the settings of the keywords."""
    from zmpmpc.studies._deprecated import no_mixing, spec_from_keywords

    no_mixing(func, settings, legacy, BoundSettings)
    if legacy:
        return spec_from_keywords(BoundSettings, func, legacy)
    return settings if settings is not None else BoundSettings()


class _TimingProblems:
    """The LP geometry (:class:`_Problem`) of a cell per timing candidate e (extensions in units of
    :data:`~zmpmpc.studies.bound_bb.E_STEP_MS`), made once each; None for a timing that has no plan.
    The footholds' limits are the bound cell's kinematic swing reach."""

    def __init__(self, cell: Any, direction: str, phase: float, settings: BoundSettings) -> None:
        self.cell, self.direction, self.phase, self.settings = cell, direction, phase, settings
        self.lim, self.pc = loop_limits(settings.loop), settings.plant()
        self.made: dict[tuple[int, int, int], _Problem | None] = {}

    def __call__(self, e: tuple[int, int, int]) -> _Problem | None:
        from zmpmpc.studies.bound_bb import E_STEP_MS

        if e not in self.made:
            s, cell = self.settings, self.cell
            try:
                pr = _Problem(self.direction, self.phase, s.duration_fraction, s.step,
                              tuple(x * E_STEP_MS / 1000.0 for x in e), self.lim, self.pc)  # type: ignore[arg-type]
            except ValueError:
                pr = None
            if pr is not None:  # the footholds' limits of the bound: the kinematic swing reach
                pr.reach = [(cell.r1[e[0], 0].copy(), cell.r1[e[0], 1].copy()),
                            (np.full(2, cell.rl[e[1], 0]), np.full(2, cell.rl[e[1], 1])),
                            (np.full(2, cell.rl[e[2], 0]), np.full(2, cell.rl[e[2], 1]))]
            self.made[e] = pr
        return self.made[e]


def _candidate_timings(bb: Any) -> list[tuple[tuple[int, int, int], np.ndarray]]:
    """The (timing, footholds) to certify: the branch and bound's best four candidates, each also with
    the later extensions dropped (what the value does not need only costs the loop its settling time),
    without repeats."""
    tries: list[tuple[tuple[int, int, int], np.ndarray]] = []
    for val, e, feet in bb.candidates[:4]:
        if not math.isfinite(val):
            continue
        for e_try in ((e[0], 0, 0), (e[0], e[1], 0), e):
            if all(e_try != t[0] or not np.allclose(feet, t[1]) for t in tries):
                tries.append((e_try, feet))
    return tries


def _certify(tries: Sequence[tuple[tuple[int, int, int], np.ndarray]], problem: Callable[..., _Problem | None],
             one: bool, s: BoundSettings) -> tuple[tuple | None, int, int]:
    """Certify the candidates: per (timing, footholds) the exact LP with the footholds fixed and the fall
    cuts (:func:`_solve_checked`), optionally polished (:func:`_polish`), replayed (:func:`replay`); the
    largest value that replays standing wins, within 1e-4 bw the earlier (shorter) plan. Returns
    ((timing, problem, solution, status, reason, saturation) or None, LPs solved, replays run)."""
    n_lp, n_rep = 0, 0
    result: tuple | None = None
    for e, feet in tries:
        pr = problem(e)
        if pr is None:
            continue
        sol, k, cuts = _solve_checked(pr, one, s.upper, fixed_feet=np.asarray(feet, float))
        n_lp += k
        if sol is None:
            continue
        sol.feet = np.asarray(feet, float).copy()
        cands = [sol]
        if s.polish:
            pol, k = _polish(pr, one, s.upper, sol, cuts)
            n_lp += k
            if pol.s > sol.s + 1e-9:
                cands.insert(0, pol)
        for c in cands:
            if result is not None and c.s <= result[2].s + 1e-4:
                continue
            status, reason, sat = replay(pr, c)
            n_rep += 1
            if status == "ok":
                result = (e, pr, c, status, reason, sat)
                break
    return result, n_lp, n_rep


def _bb_info(bb: Any) -> dict[str, Any]:
    """The branch and bound's diagnostics for ``BoundResult.info``: the proven upper bound (>= 0), the
    nodes, whether it closed, its wall time and the best loop-swing candidate (value, extensions [s])."""
    from zmpmpc.studies.bound_bb import E_STEP_MS

    info: dict[str, Any] = {"upper_bound": max(bb.upper, 0.0), "nodes": bb.nodes, "bb_closed": bb.closed,
                            "bb_wall_s": round(bb.wall_time, 2)}
    if bb.loop_swing and bb.loop_swing[1] is not None:
        info["attained_loop_swing_bw"] = float(bb.loop_swing[0])
        info["loop_swing_extensions_s"] = [x * E_STEP_MS / 1000.0 for x in bb.loop_swing[1]]
    return info


def _cell_task(args: tuple) -> BoundResult:
    direction, phase, row, settings = args
    return cell_bound(direction, phase, row, settings)


def bound_table(directions: Sequence[str] = DIRECTIONS, phases: Sequence[float] = (0.2, 0.5, 0.8),
                rows: Sequence[str] = ROWS, workers: int | None = None,
                progress: Callable[[BoundResult], None] | None = None, settings: BoundSettings | None = None,
                **legacy: Any) -> list[BoundResult]:
    """:func:`cell_bound` with ``settings`` for every (direction, phase, row), in a process pool of
    ``workers`` (default: CPU count; 1 = in this process). Results in the order of the arguments.
    Deprecated form (0.1, goes in 0.3; it warns): the fields of :class:`BoundSettings` as keywords."""
    settings = _bound_settings("bound_table", settings, legacy)
    tasks = [(d, float(p), r, settings) for d in directions for p in phases for r in rows]
    for r in rows:
        if r not in ROWS:
            raise ValueError(f"rows must be among {', '.join(ROWS)}, got {r!r}")
    nw = workers if workers is not None else (os.cpu_count() or 1)
    if nw < 1:
        raise ValueError(f"workers must be >= 1, got {nw}")
    out: list[BoundResult] = []
    if nw == 1:
        for t in tasks:
            out.append(_cell_task(t))
            if progress:
                progress(out[-1])
    else:
        with ProcessPoolExecutor(max_workers=nw) as ex:
            futs = [ex.submit(_cell_task, t) for t in tasks]
            for f in as_completed(futs):
                out.append(f.result())
                if progress:
                    progress(out[-1])
    order = {(d, p, r): i for i, (d, p, r, _) in enumerate(tasks)}
    out.sort(key=lambda b: order[(b.direction, b.phase, b.row)])
    return out


class BoundPlanAdjuster:
    """A non-causal diagnostic adjuster: the bound's optimal step plan (footholds x_f^{n+1..n+3} and
    extensions of a :class:`BoundResult`) issued to the loop at the earliest cycles it allows: from
    the first generation cycle at or after the push start t_p, in each step k = n, n+1, n+2 the next
    foothold (the rest of the change each cycle, as ``move_step`` and the swing redesign let it
    through) and the rest of step k's extension (at most N - m samples per cycle, the loop's cap).

    It knows the push from its start, like the bound; what it lacks is the LP's free actual ZMP:
    the loop's ZMP is preview control's from the state plus the 1 ms feedback. Its largest push
    (:func:`plan_in_loop`) therefore separates what a step decision can still gain (the gap between
    an adjuster and this value) from what the loop's ZMP generation costs (this value vs the bound)."""

    name = "bound-plan"

    def __init__(self, result: "BoundResult", t_push: float, step: int = 3) -> None:
        self.feet = np.asarray(result.footholds, float)
        self.ext = [float(e) for e in result.extensions]
        self.t_push, self.step = float(t_push), int(step)
        self.given = [0.0] * len(self.ext)

    def adjust(self, ctx: Any) -> Any:
        from zmpmpc.adjusters.base import Adjustment, Strategy

        keep = Adjustment(strategy=Strategy.SHIFT, predicted_p_gen_next=np.asarray(ctx.p_gen_next, float).copy())
        k = ctx.step - self.step
        if ctx.t < self.t_push - 1e-9 or not 0 <= k < len(self.feet) or ctx.single_support_phase is None:
            return keep
        d = self.feet[k] - ctx.plan.footsteps[ctx.step + 1, :2]
        d = np.where(np.abs(d) < 1e-6, 0.0, d)
        rem = self.ext[k] - self.given[k] if k < len(self.ext) else 0.0
        nu = int(min(max(0, round(rem / ctx.gains.T)), max(0, ctx.gains.N - ctx.m)))
        if k < len(self.ext):
            self.given[k] += nu * ctx.gains.T
        if not nu and not np.any(d):
            return keep
        return Adjustment(delta_next_step=d, extension_samples=nu, strategy=Strategy.QP)


def plan_in_loop(result: "BoundResult", tol: float = 0.005, lo_fraction: float = 0.6) -> float:
    """The largest push [bw] the loop (``online.loop.run``, the push table's protocol) survives with
    :class:`BoundPlanAdjuster` of ``result``, by bisection on [lo_fraction, 1] x the bound to ``tol``
    (the bound itself if it survives that; 0 if it falls at the lower end). ``result``: a
    :class:`BoundResult` or any object with its direction, phase, max_push_bw, extensions, footholds
    (an entry of docs/bound/bound.json)."""
    from zmpmpc.plants.lipm.adapter import LoopConfig, run

    positive("tol", tol)

    def survives(f: float) -> bool:
        plan = push_plan()
        spec = PushSpec(step=3, phase=result.phase, duration_fraction=0.1, fraction_bw=f,
                        direction=result.direction)
        t0, t1 = plan.single_support_interval(3)
        adj = BoundPlanAdjuster(result, t0 + result.phase * (t1 - t0))
        return run(plan, adj, disturbances=[spec.force(plan)], loop=LoopConfig.of(log_cycles=False)).survived

    hi = float(result.max_push_bw)
    if survives(hi):
        return hi
    lo = lo_fraction * hi
    if not survives(lo):
        return 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if survives(mid) else (lo, mid)
    return lo
