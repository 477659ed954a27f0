"""A proven upper bound on the recovery bound: an LP relaxation refined by branch and bound.

:mod:`zmpmpc.studies.bound` finds *attained* values (a trajectory exists and is replayed on the
plant). This module bounds the same quantity from above: the largest push magnitude s [body
weight] for which *any* allowed trajectory survives, over every timing and footstep edit the loop
allows. It solves a relaxation (a superset of the allowed trajectories) of each box of a partition
of the decision space and refines the partition (spatial branch and bound) until the best box's
relaxation is within the requested gap of the best attained value.

Dynamics (the plant's, :mod:`zmpmpc.plants.lipm.plant`, exact ZOH at delta = 1 ms). Per axis,
xi = c + c'/omega obeys xi' = omega (xi - p + s h u) during the push (u: unit push direction,
F = s M g u) and xi' = omega (xi - p) otherwise; per plant step
xi_{j+1} = a xi_j + (1 - a) (p_j - s h u act_j), a = exp(omega delta). Over a block of L plant
steps [k0, k1) (10 ms, on an absolute grid from the push start t_p):

    xi(k1) = a^L xi(k0) + (1 - a^L) pbar_k + S_k s u,
    pbar_k = sum_j w_j p_j,  w_j = (1 - a) a^(k1 - 1 - j) / (1 - a^L)  (w_j > 0, sum w_j = 1),

S_k = -h (1 - a) sum_{j active} a^(k1 - 1 - j). So xi at every block edge is affine in the block
averages pbar_k and in s, *exactly* for every 1 ms ZMP sequence. pbar_k is a convex combination
of the block's 1 ms ZMPs; if every p_j lies in a set C_k, so does pbar_k (C_k convex). The
relaxation constrains pbar_k in C_k = the convex hull of every support polygon the block can meet:
no 1 ms ZMP sequence (any controller's actual ZMP) is excluded. Not modelled (dropped constraints,
which only enlarge the set): the end speed |c'| <= 0.05 m/s, the fall test during the run, the
CoM-distance safety net.

Supports (the loop's :class:`~zmpmpc.control.controller.SupportTracker`, straight walking, every
sole the rectangle K = [-l/2, l/2] x [-w/2, w/2]): step n runs over [t_n, t_{n+1}); the dual
support around t_n is [t_n - T_dl/2, t_n + T_dl/2) with the hull of soles n-1 and n, single support
the sole n, the final standing step the hull of the last two soles. For consecutive feet
f_a..f_b (a <= b) the hull of their soles is K + conv(f_a..f_b) (translates of one convex K), and
with d_i = f_{i+1} - f_i

    K + conv(f_a..f_b) = { f_a + sum_{i=a}^{b-1} lambda_i d_i + k : k in K, 1 >= lambda_a >= ... >= lambda_{b-1} >= 0 }.

The products z_i = lambda_i d_i are the only non-linearity. Over a box d_i in [l, u] (per axis) and
lambda in [0, 1] they are relaxed by McCormick's envelopes (McCormick 1976; exact at the box's
corners and when l = u):

    z >= l lambda,  z >= d + u lambda - u,  z <= d + l lambda - l,  z <= u lambda.

Timing. Extensions e_0, e_1, e_2 of the pushed step n and the two after it (the loop's
``extend_step``, multiples of T = 10 ms, T_m + e <= ``max_step_duration``) delay
t_{n+1} by e_0, t_{n+2} by e_0 + e_1, t_{n+3} by e_0 + e_1 + e_2. Over a timing box
[e_lo, e_hi] the support is monotone: the feet in use at a time t form a range [a(t, e), b(t, e)]
that moves to later feet as t grows and to earlier feet as e grows, so a block [k0, k1) meets
exactly the feet a(k0, e_hi) .. b(k1 - 1, e_lo) over the whole box (the relaxation's C_k).
The swing reach (``reachable_interval``, the loop's redesign) of each moved foot is the union
(interval hull) over the box's extensions.

End (the loop's test, :meth:`~zmpmpc.plants.lipm.adapter.LIPMAdapter.end_reason`): at the fixed
time t_stop = t_end + settle_time, dist(xi, P) <= stand_tol with P = K + conv(f_{n+2}, f_{n+3}) the
final support. From the latest start t_f of the final support over the box on, the support is P
and dist(xi, P) never decreases (d/dt dist = omega n.(xi - p) >= omega dist for p in P), so
surviving needs xi(t_f) in P + [-tol, tol]^2 (an outer box of the tol-disk); if t_f >= t_stop,
xi(t_stop) in it.

Footholds (the loop's plan edits, :meth:`PatternController` cycle): the next foot f_{n+1} from the
first generation cycle at or after t_p, the later ones while they are next; each d_i in the
landing area relative to the moved stance, f_{n+1} in the kinematic reach (:func:`kinematic_reach`:
any sequence of swing redesigns within the swing limits) from its nominal swing state at that cycle
to the touchdown (which e_0 delays), f_{n+2} - f_n and f_{n+3} - f_{n+1} in the kinematic reach
from rest over their single supports. ``bound-1step``: d_2, d_3 nominal, e_1 = e_2 = 0.

Branch and bound: best-first on the relaxation value. A box is split on a timing coordinate (at
its 10 ms grid midpoint) or on one of the two offset coordinates d_i[ax] with the largest McCormick
error |z - lambda d| of its relaxed solution (at the relaxed value, clipped to the middle half of
the box). Strong branching: every such split is tried, both children solved, and the split with
the largest product of the two children's improvements over the parent wins (:func:`strong_split`). A
child's value is capped by its parent's (the parent's relaxation contains the child's box). Every
solved box gives candidates: its timing at the box's low corner and midpoint, its footholds
projected onto that timing's limits (:func:`project_feet`), valued on the point box (where
McCormick is exact): an attained value. Boxes whose relaxation is <= incumbent / (1 - gap) are
closed; the bound returned is the largest relaxation of any box not split (open or closed), so it
is >= the push of every allowed trajectory. :func:`zmpmpc.studies.bound.cell_bound` certifies the
best candidates (exact LP with the end speed and fall cuts, polish, replay on the plant).
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from zmpmpc.plants.lipm.plant import LIPMPlant, PlantConfig
from zmpmpc.studies.scenarios import PushSpec, direction_vector
from zmpmpc.swing import SwingTrajectory, reachable_interval

#: block length of the relaxation [plant steps of 1 ms]
BLOCK_MS = 10
#: the gait's walking speed [m/s] (0.25 m per 0.8 s), the branching rule's timing weight
V_WALK = 0.3125
#: the branching score, "product" or "max" (see :func:`strong_split`)
RULE = "product"
#: extension grid [ms] (the loop's T = 10 ms)
E_STEP_MS = 10
#: the swing limits inflated by this factor in the outer reach (the loop checks its quintics on a
#: 101-point grid: peaks between grid points exceed the limit by < 0.05 %, swing.py)
REACH_SLACK = 1.001


def kinematic_reach(x0: float, v0: float, tau: float, v_max: float, a_max: float) -> tuple[float, float]:
    """[lo, hi] of the positions x(tau) a point starting at (x0, v0) can reach at rest
    (v(tau) = 0) with |x''| <= a_max and |x'| <= v_max on the way: an outer set of every sequence
    of swing redesigns that respects the limits (the loop's quintics do).

    The largest x(tau) has the velocity v(t) = min(v_max, v0 + a_max t, a_max (tau - t)), the
    pointwise largest velocity with slope in [-a_max, a_max], v(0) = v0 and v(tau) = 0 (a minimum
    of functions of slope in that range has slope in it); hi = x0 + int_0^tau v dt, and lo the
    mirror image. (nan, nan) when the foot cannot stop in time (|v0| > a_max tau)."""
    if tau <= 0.0 or abs(v0) > a_max * tau + 1e-12 or abs(v0) > v_max * (1 + 1e-9):
        return (x0, x0) if tau <= 0.0 and abs(v0) < 1e-12 else (math.nan, math.nan)
    t = np.linspace(0.0, tau, 4001)
    out = []
    for sgn in (1.0, -1.0):
        v = np.minimum(np.minimum(v_max, sgn * v0 + a_max * t), a_max * (tau - t))
        out.append(sgn * float(np.sum(0.5 * (v[1:] + v[:-1])) * (t[1] - t[0])))
    # trapezoid error of a piecewise-linear v with <= 4 kinks: <= 4 a_max dt^2 / 4; widen by it
    err = a_max * (tau / 4000.0) ** 2
    return x0 + out[1] - err, x0 + out[0] + err


def loop_reach(sw: SwingTrajectory, t_c: float, td: float, period: float) -> np.ndarray:
    """(lo/hi, ax) the landing point of a copy of ``sw`` reaches when the loop redesigns it at
    t_c, t_c + period, ... (< td) toward a far target on one side per axis, landing at td (the
    extension applied at t_c, as :class:`~zmpmpc.control.controller.PatternController` does)."""
    import copy

    out = np.empty((2, 2))
    for j, far in enumerate((-10.0, 10.0)):
        s = copy.deepcopy(sw)
        s.redesign(t_c, s.target, td)
        t = t_c
        ach = s.target.copy()
        while t < td - 1e-9:
            ach = s.redesign(t, np.array([far, far]), td).achieved
            t += period
        out[j] = ach
    return out


def loop_lands(sw: SwingTrajectory, t_c: float, td: float, period: float, target: np.ndarray) -> np.ndarray:
    """Where a copy of ``sw`` lands when the loop redesigns it toward ``target`` at every cycle
    t_c, t_c + period, ... < td (landing at td): the certificate that a foothold is reachable."""
    import copy

    s = copy.deepcopy(sw)
    s.redesign(t_c, s.target, td)
    t = t_c
    ach = s.target.copy()
    while t < td - 1e-9:
        ach = s.redesign(t, np.asarray(target, float), td).achieved
        if np.all(np.abs(ach - target) < 1e-12):
            break
        t += period
    return ach


@dataclass
class _Node:
    ub: float
    e_lo: tuple[int, int, int]  # extensions in grid units (10 ms)
    e_hi: tuple[int, int, int]
    d_lo: np.ndarray  # (3, 2)
    d_hi: np.ndarray
    x: np.ndarray | None = None  # relaxed solution pieces
    info: dict[str, Any] = field(default_factory=dict)

    def __lt__(self, other: "_Node") -> bool:  # heapq: largest ub first
        return self.ub > other.ub


class BoundCell:
    """Cell data shared by all boxes: dynamics on the absolute block grid, limits, reach tables."""

    def __init__(self, direction: str, phase: float, one_step: bool, duration_fraction: float = 0.1,
                 step: int = 3, lim: Any = None, pc: PlantConfig | None = None) -> None:
        from zmpmpc.studies.bound import loop_limits, nominal

        nom = nominal()
        plan0 = nom.plan
        self.lim = lim if lim is not None else loop_limits()
        self.pc = pc if pc is not None else PlantConfig()
        self.step, self.one_step = step, one_step
        self.direction, self.phase = direction, float(phase)
        if step + 3 != plan0.n_steps - 1:
            raise ValueError(f"step must be {plan0.n_steps - 4} (the last three feet are the free ones), got {step}")
        dt = self.pc.dt
        ms = lambda t: int(round(t / dt))  # noqa: E731
        spec = PushSpec(step=step, phase=phase, duration_fraction=duration_fraction, fraction_bw=1.0,
                        direction=direction)
        force = spec.force(plan0, self.pc.mass, self.pc.g)
        self.u = direction_vector(plan0, step, direction)
        self.Kp = ms(force.t)
        self.Kc = int(math.ceil((force.t - 1e-9) / self.lim.gen_period)) * ms(self.lim.gen_period)
        self.Kend = int(math.floor((plan0.t_end + self.lim.settle_time - plan0.t0) / dt + 1e-9)) + 1
        self.Tn0 = np.array([ms(t) for t in plan0.step_start_times()])
        self.half = ms(plan0.T_dl / 2.0)
        self.last = plan0.n_steps - 1
        self.F = plan0.footsteps[:, :2].copy()
        self.sides = plan0.sides
        self.max_e = [int(round((self.lim.max_step_duration - plan0.durations[step + i]) / self.lim.T + 1e-9))
                      for i in range(3)]
        if self.Kc >= self.Tn0[step + 1] - self.half:
            raise ValueError("the push must start in the single support, before the last cycle of step "
                             f"{step}")
        # force activity per ms (the plant's own test on the loop's accumulated time)
        probe = LIPMPlant(self.pc, com=np.zeros(2), vel=np.zeros(2), disturbances=[force])
        K = self.Kend - self.Kp
        active = np.zeros(K, dtype=bool)
        t_acc = plan0.t0
        for k in range(self.Kp + 400):
            if k >= self.Kp and k - self.Kp < K:
                active[k - self.Kp] = any(f != 0.0 for f in probe.external_force(t_acc))
            t_acc += dt
        edges = [self.Kp] + list(range((self.Kp // BLOCK_MS + 1) * BLOCK_MS, self.Kend, BLOCK_MS)) + [self.Kend]
        self.edges = np.array(edges)
        self.nb = len(edges) - 1
        w = self.pc.omega
        a = math.exp(w * dt)
        self.a = a
        lens = np.diff(self.edges)
        self.cum = np.concatenate(([0], np.cumsum(lens)))  # ms from t_p to each edge
        self.blkB = 1.0 - a ** lens
        j = np.arange(K)
        blk = np.searchsorted(self.edges, j + self.Kp, side="right") - 1
        end_of = self.edges[blk + 1] - self.Kp
        self.blkS = np.bincount(blk, np.where(active, -self.pc.h * (1.0 - a) * a ** (end_of - 1 - j), 0.0), self.nb)
        c0, v0 = nom.com[self.Kp], nom.vel[self.Kp]
        self.xi0 = c0 + v0 / w
        self.hx, self.hy = self.lim.sole.half_extents()
        self._reach_tables(plan0)
        # landing area boxes of d_1..d_3 (relative to the moved stance; lateral = sgn (y_f - y_stance))
        la = self.lim.landing_area
        self.land_lo = np.empty((3, 2))
        self.land_hi = np.empty((3, 2))
        for i in range(3):
            f = step + 1 + i
            sgn = 1.0 if self.sides[f] == "left" else -1.0
            ylo, yhi = sorted((sgn * la.lateral_min, sgn * la.lateral_max))
            self.land_lo[i] = (la.x_min, ylo)
            self.land_hi[i] = (la.x_max, yhi)
        self.d_nom = np.diff(self.F[step:step + 4], axis=0)  # (3, 2) nominal offsets

    def _reach_tables(self, plan0: Any) -> None:
        """Outer reach (:func:`kinematic_reach`, any sequence of swing redesigns) of f_{n+1}
        (absolute) and of f_{n+2} - f_n, f_{n+3} - f_{n+1} (from rest), per extension (grid units)."""
        n, lim = self.step, self.lim
        start, end = plan0.swing_foot(n)
        t0s, t1s = plan0.single_support_interval(n)
        sw = SwingTrajectory(start[:2], end[:2], t0s, t1s, limits=lim.swing_limits)
        t_c = plan0.t0 + self.Kc * self.pc.dt
        if t_c <= sw.t_liftoff:
            x0, v0 = start[:2], np.zeros(2)
            t_from = sw.t_liftoff
        else:
            x0, v0, _ = sw.state(t_c)
            t_from = t_c
        self.swing_state = (sw, t_c, t1s)
        E = np.arange(max(self.max_e) + 1) * lim.T
        V, A = lim.swing_limits.v_max * REACH_SLACK, lim.swing_limits.a_max * REACH_SLACK
        self.r1 = np.empty((len(E), 2, 2))  # [e, lo/hi, ax]
        self.rl = np.empty((len(E), 2))  # later feet from rest: [e, lo/hi] (same both axes)
        for i, e in enumerate(E):
            for ax in range(2):
                self.r1[i, :, ax] = kinematic_reach(float(x0[ax]), float(v0[ax]), t1s + e - t_from, V, A)
            self.rl[i] = kinematic_reach(0.0, 0.0, (plan0.durations[n + 1] - plan0.T_dl) + e, V, A)
        self._r1_loop: dict[int, np.ndarray] = {}
        # later feet, inner: one quintic from rest at lift-off (reachable_interval, the loop's redesign)
        self.rl_loop = np.array([reachable_interval(0.0, 0.0, 0.0, (plan0.durations[n + 1] - plan0.T_dl) + e,
                                                    lim.swing_limits) for e in E])

    def r1_loop(self, e0: int) -> np.ndarray:
        """(2 lo/hi, 2 ax) landing interval of f_{n+1} the loop reaches at extension e0 (grid units) by
        redesigning the swing every generation cycle from the first one at or after t_p toward the far
        end (:func:`loop_reach`): an inner set of what the loop can do, used by the attained value."""
        if e0 not in self._r1_loop:
            sw, t_c, t1s = self.swing_state
            self._r1_loop[e0] = loop_reach(sw, t_c, t1s + e0 * E_STEP_MS / 1000.0, self.lim.gen_period)
        return self._r1_loop[e0]

    # -- supports -----------------------------------------------------------------------------
    def feet_at(self, k: int, Tn: np.ndarray) -> tuple[int, int]:
        """(a, b): the range of feet carrying the robot at plant step k (SupportTracker.at)."""
        n = int(np.searchsorted(Tn, k, side="right") - 1)
        n = min(max(n, 0), self.last)
        if n >= 1 and k < Tn[n] + self.half:
            return n - 1, n
        if n < self.last and k >= Tn[n + 1] - self.half:
            return n, n + 1
        if n == self.last:
            return n - 1, n
        return n, n


def _tn(cell: BoundCell, e: tuple[int, int, int]) -> np.ndarray:
    T = cell.Tn0.copy()
    n = cell.step
    ext = np.cumsum(np.array(e) * E_STEP_MS)
    for i in range(3):
        T[n + 1 + i] += ext[i]
    T[n + 4:] += ext[2]
    return T


class _Builder:
    """COO builder of A_ub x <= b_ub."""

    def __init__(self) -> None:
        self.r: list[int] = []
        self.c: list[int] = []
        self.v: list[float] = []
        self.b: list[float] = []

    def le(self, coefs: dict[int, float], rhs: float) -> None:
        r = len(self.b)
        for j, val in coefs.items():
            if val != 0.0:
                self.r.append(r)
                self.c.append(j)
                self.v.append(val)
        self.b.append(rhs)

    def between(self, coefs: dict[int, float], lo: float, hi: float) -> None:
        self.le(coefs, hi)
        self.le({j: -v for j, v in coefs.items()}, -lo)


def end_groups(cell: BoundCell, node: _Node) -> tuple[int, np.ndarray, dict[tuple[int, int], float]]:
    """The blocks before the final support in ``node``'s box, aggregated: xi(t_f) = a^cum xi0 + sum_k
    w_k pbar_k + sigma s u; blocks with the same feet range [a, b] are one point q_g with weight
    W_g = sum w_k (the only constraint on the pbar_k is this sum and their common convex set, so the
    aggregation loses nothing). Returns (m_f, the blocks' decay factors a^(cum_m_f - cum_k), the
    groups (a, b) -> W_g)."""
    T_lo, T_hi = _tn(cell, node.e_lo), _tn(cell, node.e_hi)
    ts_hi = T_hi[cell.last] - cell.half  # latest start of the final support
    edges = cell.edges
    m_f = min(int(np.searchsorted(edges, ts_hi, side="left")), cell.nb)
    pw = cell.a ** (cell.cum[m_f] - cell.cum[1:m_f + 1])
    wk = cell.blkB[:m_f] * pw
    groups: dict[tuple[int, int], float] = {}
    for k in range(m_f):
        key = (cell.feet_at(int(edges[k]), T_hi)[0], cell.feet_at(int(edges[k + 1]) - 1, T_lo)[1])
        groups[key] = groups.get(key, 0.0) + float(wk[k])
    return m_f, pw, groups


class _RelaxLP:
    """The LP of :func:`relax` as it is built: the variables (the groups' points q_g per axis, the
    offsets d_i per axis, s, then the lambdas and McCormick z's as they come) with their bounds, the rows
    (:class:`_Builder`) and the McCormick pairs (lambda, z, segment i, axis)."""

    def __init__(self, cell: BoundCell, node: _Node, ng: int, upper: float) -> None:
        self.cell, self.node, self.ng = cell, node, ng
        self.i_s = 2 * ng + 6
        nv = self.i_s + 1
        self.lb: list[float] = [-np.inf] * nv
        self.ub: list[float] = [np.inf] * nv
        for i in range(3):
            for ax in range(2):
                self.lb[self.iD(i, ax)], self.ub[self.iD(i, ax)] = float(node.d_lo[i, ax]), float(node.d_hi[i, ax])
        self.lb[self.i_s], self.ub[self.i_s] = 0.0, float(upper)
        self.G = _Builder()
        self.mc: list[tuple[int, int, int, int]] = []  # (lambda index, z index, segment i, ax)

    def iP(self, g: int, ax: int) -> int:
        return ax * self.ng + g

    def iD(self, i: int, ax: int) -> int:
        return 2 * self.ng + 2 * i + ax

    def new_var(self, lo: float, hi: float) -> int:
        self.lb.append(lo)
        self.ub.append(hi)
        return len(self.lb) - 1

    def foot(self, m: int, ax: int) -> tuple[dict[int, float], float]:
        """Foot m on axis ax: constant + sum of offsets."""
        n = self.cell.step
        if m <= n:
            return {}, float(self.cell.F[m, ax])
        return {self.iD(i, ax): 1.0 for i in range(m - n)}, float(self.cell.F[n, ax])

    def in_hull(self, point: list[tuple[dict[int, float], float]], a: int, b: int, grow: float) -> None:
        """point (per axis: coefs, const) in K + conv(f_a..f_b) (+ [-grow, grow]^2): the lambda
        chain (one lambda per segment, shared by both axes) and McCormick's z = lambda d."""
        n, half = self.cell.step, (self.cell.hx, self.cell.hy)
        if a < n:
            raise ValueError("a support before the pushed step's stance in the relaxation")
        lam = [self.new_var(0.0, 1.0) for _ in range(a, b)]
        for l0, l1 in zip(lam[:-1], lam[1:]):
            self.G.le({l1: 1.0, l0: -1.0}, 0.0)
        for ax in range(2):
            co, c = dict(point[ax][0]), point[ax][1]
            fc, fk = self.foot(a, ax)
            for j, v in fc.items():
                co[j] = co.get(j, 0.0) - v
            c -= fk
            for li, m in zip(lam, range(a, b)):
                z = self.new_var(-np.inf, np.inf)
                co[z] = co.get(z, 0.0) - 1.0
                self.mc.append((li, z, m - n, ax))
            self.G.between(co, -half[ax] - grow - c, half[ax] + grow - c)

    def mccormick(self) -> None:
        """McCormick's envelope of each z = lambda d on lambda in [0, 1], d in [d_lo, d_hi]."""
        for li, z, i, ax in self.mc:
            dj = self.iD(i, ax)
            lo, hi = float(self.node.d_lo[i, ax]), float(self.node.d_hi[i, ax])
            self.G.le({z: -1.0, li: lo}, 0.0)
            self.G.le({z: -1.0, dj: 1.0, li: hi}, hi)
            self.G.le({z: 1.0, dj: -1.0, li: -lo}, -lo)
            self.G.le({z: 1.0, li: -hi}, 0.0)

    def swing_reach(self) -> None:
        """The swing reach of the later feet: f_{n+2} - f_n = d1 + d2, f_{n+3} - f_{n+1} = d2 + d3, within
        the reach over the node's extensions."""
        cell, node = self.cell, self.node
        r2 = cell.rl[node.e_lo[1]:node.e_hi[1] + 1]
        r3 = cell.rl[node.e_lo[2]:node.e_hi[2] + 1]
        for (i0, i1), rr in (((0, 1), r2), ((1, 2), r3)):
            for ax in range(2):
                self.G.between({self.iD(i0, ax): 1.0, self.iD(i1, ax): 1.0}, float(rr[:, 0].min()),
                               float(rr[:, 1].max()))

    def solve(self) -> tuple[float, dict[str, Any] | None]:
        """max s (HiGHS): (s, the offsets d, the McCormick violations |z - lambda d| per (i, ax), the
        groups, the McCormick pairs) or (-inf, None) if infeasible."""
        G, nv, i_s = self.G, len(self.lb), self.i_s
        A = sp.csr_matrix((G.v, (G.r, G.c)), shape=(len(G.b), nv))
        c = np.zeros(nv)
        c[i_s] = -1.0
        res = linprog(c, A_ub=A, b_ub=np.array(G.b), bounds=list(zip(self.lb, self.ub)), method="highs")
        if res.status != 0 or res.x is None:
            return -math.inf, None
        x = res.x
        d = x[2 * self.ng:2 * self.ng + 6].reshape(3, 2)
        viol = np.zeros((3, 2))
        for li, z, i, ax in self.mc:
            viol[i, ax] = max(viol[i, ax], abs(x[z] - x[li] * d[i, ax]))
        return float(x[i_s]), {"d": d.copy(), "viol": viol, "groups": self.ng, "n_mc": len(self.mc)}


def relax(cell: BoundCell, node: _Node, upper: float) -> tuple[float, dict[str, Any] | None]:
    """The relaxation of ``node`` (module docstring): (its largest s, the solution) or (-inf, None)
    if the box holds no trajectory. The aggregated blocks (:func:`end_groups`) each in their feet's
    hull, the end point xi(t_f) in P + tol box (P = K + conv(f_{last-1}, f_last)), McCormick's rows and
    the swing reach (:class:`_RelaxLP`)."""
    m_f, pw, groups = end_groups(cell, node)
    keys = sorted(groups)
    lp = _RelaxLP(cell, node, len(keys), upper)
    for g, (a, b) in enumerate(keys):
        lp.in_hull([({lp.iP(g, 0): 1.0}, 0.0), ({lp.iP(g, 1): 1.0}, 0.0)], a, b, 0.0)
    # end: xi(t_f) in P + tol box
    sig = float(np.dot(cell.blkS[:m_f], pw))
    xi_rows = []
    for ax in range(2):
        co = {lp.iP(g, ax): groups[key] for g, key in enumerate(keys)}
        co[lp.i_s] = sig * float(cell.u[ax])
        xi_rows.append((co, float(cell.a ** cell.cum[m_f] * cell.xi0[ax])))
    lp.in_hull(xi_rows, cell.last - 1, cell.last, cell.lim.stand_tol)
    lp.mccormick()
    lp.swing_reach()
    return lp.solve()


def initial_node(cell: BoundCell) -> _Node:
    """The whole allowed box: every extension in [0, max], offsets in the landing areas and reach."""
    d_lo, d_hi = cell.land_lo.copy(), cell.land_hi.copy()
    e_hi = tuple(cell.max_e) if not cell.one_step else (cell.max_e[0], 0, 0)
    r1lo = cell.r1[:e_hi[0] + 1, 0].min(axis=0) - cell.F[cell.step]
    r1hi = cell.r1[:e_hi[0] + 1, 1].max(axis=0) - cell.F[cell.step]
    d_lo[0] = np.maximum(d_lo[0], r1lo)
    d_hi[0] = np.minimum(d_hi[0], r1hi)
    if cell.one_step:
        d_lo[1:] = d_hi[1:] = cell.d_nom[1:]
    return _Node(math.inf, (0, 0, 0), e_hi, d_lo, d_hi)  # type: ignore[arg-type]


def _restrict_d1(cell: BoundCell, node: _Node) -> bool:
    """Tighten d_1's box to the reach over the node's e_0 range; False if empty."""
    e0, e1 = node.e_lo[0], node.e_hi[0]
    r1lo = cell.r1[e0:e1 + 1, 0].min(axis=0) - cell.F[cell.step]
    r1hi = cell.r1[e0:e1 + 1, 1].max(axis=0) - cell.F[cell.step]
    node.d_lo[0] = np.maximum(node.d_lo[0], r1lo)
    node.d_hi[0] = np.minimum(node.d_hi[0], r1hi)
    return bool(np.all(node.d_lo[0] <= node.d_hi[0] + 1e-12))


def project_feet(cell: BoundCell, e: tuple[int, int, int], d: np.ndarray, loop_swing: bool = False) -> np.ndarray:
    """Offsets d (3, 2) moved into the footholds' limits at the point timing e, by interval clipping
    in order: the landing areas and the swing reach, either the kinematic one of the upper bound
    (``BoundCell.r1``, ``BoundCell.rl``) or, with ``loop_swing``, what the loop's own redesigns reach
    (:meth:`BoundCell.r1_loop` for f_{n+1}, one quintic from rest for the later feet)."""
    d = np.array(d, float)
    r1 = cell.r1_loop(e[0]) if loop_swing else cell.r1[e[0]]
    rl = cell.rl_loop if loop_swing else cell.rl
    lo1 = np.maximum(cell.land_lo[0], r1[0] - cell.F[cell.step])
    hi1 = np.minimum(cell.land_hi[0], r1[1] - cell.F[cell.step])
    d[0] = np.clip(d[0], lo1, np.maximum(lo1, hi1))
    if cell.one_step:
        d[1:] = cell.d_nom[1:]
        return d
    for i, rr in ((1, rl[e[1]]), (2, rl[e[2]])):
        lo = np.maximum(cell.land_lo[i], rr[0] - d[i - 1])
        hi = np.minimum(cell.land_hi[i], rr[1] - d[i - 1])
        d[i] = np.clip(d[i], lo, np.maximum(lo, hi))
    return d


@dataclass
class BBResult:
    """Branch and bound of one cell: ``upper`` >= every allowed trajectory's push; ``attained`` the
    best exact (fixed-timing, fixed-footholds) LP value found, with its timing and footholds."""

    upper: float
    attained: float
    extensions: tuple[float, float, float]
    footholds: np.ndarray
    nodes: int
    lps: int
    wall_time: float
    closed: bool
    candidates: list[tuple[float, tuple[int, int, int], np.ndarray]]
    loop_swing: tuple[Any, ...] = ()  # (value, timing, footholds) within the loop's own swing redesign


def branch_and_bound(cell: BoundCell, upper: float = 1.5, gap: float = 0.01, max_nodes: int = 600,
                     max_time: float = 60.0, incumbent: float = 0.0,
                     lb_fn: Any = None) -> BBResult:
    """Best-first spatial branch and bound (module docstring) until the largest open relaxation is
    within ``gap`` (relative to itself) of the best attained value, or ``max_nodes`` / ``max_time``.
    ``lb_fn(e, feet) -> value``: the value of a candidate (default :func:`point_value`, the
    relaxation of the point box, exact up to the dropped end-speed and fall tests)."""
    t0 = time.perf_counter()
    lb_fn = lb_fn or (lambda e, feet: point_value(cell, e, feet, upper))
    root = initial_node(cell)
    best_lb = incumbent
    kin_best: list[Any] = [-math.inf, None, None]  # value, timing, footholds (kinematic reach)
    loop_best: list[Any] = [-math.inf, None, None]  # the same within the loop's own swing redesign
    cands: dict[tuple, tuple[float, tuple[int, int, int], np.ndarray]] = {}
    n_lp = 0
    closed_max = -math.inf  # largest relaxation among pruned boxes
    heap: list[_Node] = []

    def candidate(e: tuple[int, int, int], d: np.ndarray, loop_swing: bool) -> float:
        nonlocal n_lp
        dp = project_feet(cell, e, d, loop_swing)
        key = (e, tuple(np.round(dp, 5).ravel()))
        if key not in cands:
            feet = cell.F[cell.step] + np.cumsum(dp, axis=0)
            cands[key] = (lb_fn(e, feet), e, feet)
            n_lp += 1
        val, _, feet = cands[key]
        store = loop_best if loop_swing else kin_best
        # the larger value; within 1e-5 bw the shorter plan (sum of extensions): later extensions
        # the value does not need only cost the loop its settling time
        if val > store[0] + 1e-5 or (val > store[0] - 1e-5 and store[1] is not None and sum(e) < sum(store[1])):
            store[:] = [val, e, feet]
        return val

    def evaluate(node: _Node, solved: bool = False) -> None:
        nonlocal n_lp, best_lb
        if not solved:
            v, sol = relax(cell, node, upper)
            n_lp += 1
            node.ub = v
            if sol is None:
                return
            node.info = sol
        sol = node.info
        e_mid = tuple(int(round(0.5 * (lo + hi))) for lo, hi in zip(node.e_lo, node.e_hi))
        for e in {tuple(node.e_lo), e_mid}:
            candidate(e, sol["d"], False)  # type: ignore[arg-type]
        candidate(tuple(node.e_lo), sol["d"], True)  # type: ignore[arg-type]
        best_lb = max(best_lb, kin_best[0])

    evaluate(root)
    nodes = 1
    if math.isfinite(root.ub):
        heapq.heappush(heap, root)
    while heap:
        top = heap[0]
        if top.ub <= best_lb / (1.0 - gap) + 1e-12 or best_lb >= upper - 1e-9:
            break
        if nodes >= max_nodes or time.perf_counter() - t0 > max_time:
            break
        node = heapq.heappop(heap)
        kids, k_lp = strong_split(cell, node, upper)
        n_lp += k_lp
        for kid in kids:
            nodes += 1
            if not math.isfinite(kid.ub):
                continue
            evaluate(kid, solved=True)
            if kid.ub <= best_lb / (1.0 - gap):
                closed_max = max(closed_max, kid.ub)
                continue
            heapq.heappush(heap, kid)
    open_max = heap[0].ub if heap else -math.inf
    ub_val = max(open_max, closed_max, best_lb)
    closed = bool(ub_val <= best_lb / (1.0 - gap) + 1e-12 or best_lb >= upper - 1e-9)
    ranked = sorted(cands.values(), key=lambda c: (-round(c[0], 5), sum(c[1])))
    e_best, feet_best = (kin_best[1], kin_best[2]) if kin_best[1] is not None else ((0, 0, 0), np.full((3, 2), np.nan))
    ext = (e_best[0] * E_STEP_MS / 1000.0, e_best[1] * E_STEP_MS / 1000.0, e_best[2] * E_STEP_MS / 1000.0)
    return BBResult(min(ub_val, upper), best_lb, ext,
                    feet_best, nodes, n_lp, time.perf_counter() - t0, closed, ranked[:8],
                    tuple(loop_best))


def strong_split(cell: BoundCell, node: _Node, upper: float) -> tuple[list[_Node], int]:
    """The branching rule: every split :func:`split_options` offers is tried (both children's
    relaxations solved) and the split with the largest product of the children's improvements
    (parent - child + eps each, eps = 1e-3 x parent; the "product rule" of strong branching,
    Achterberg et al. 2005) wins, ties to the widest timing split. ``RULE = "max"``: the smallest
    larger child instead (to 0.1 %), which stalls where one child of every split keeps the
    parent's value (forward @0.8: 18 % gap after 30 s, the product rule closes it in 21 nodes).
    Returns the chosen children, solved (ub, info; -inf if empty), and the LPs spent."""
    best: tuple[tuple[float, float, float], list[_Node]] | None = None
    n_lp = 0
    for kids, width in split_options(cell, node):
        for kid in kids:
            if not _restrict_d1(cell, kid):
                kid.ub = -math.inf
                continue
            v, sol = relax(cell, kid, upper)
            kid.ub = min(v, node.ub)  # the parent's relaxation holds for the child's box too
            n_lp += 1
            kid.info = sol or {}
        top = max(k.ub for k in kids)
        # the larger child to 0.1 %, then the wider timing split, then the smaller sum
        if RULE == "product":
            eps = 1e-3 * max(node.ub, 1e-9)
            dl = [max(node.ub - max(k.ub, 0.0), 0.0) + eps for k in kids]
            score = (-dl[0] * dl[1], -width, 0.0)
        else:
            score = (round(top / max(node.ub, 1e-9), 3), -width, sum(max(k.ub, 0.0) for k in kids))
        if best is None or score < best[0]:
            best = (score, kids)
    return ([] if best is None else best[1]), n_lp


def split_options(cell: BoundCell, node: _Node) -> list[tuple[list[_Node], float]]:
    """Candidate splits of ``node``: each timing coordinate with more than one grid value (at its
    midpoint), and the two offset coordinates with the largest McCormick error (at the relaxed
    value, clipped to the middle half of the box)."""
    out = []
    for i in range(3):
        if node.e_hi[i] > node.e_lo[i]:
            mid = (node.e_lo[i] + node.e_hi[i]) // 2
            a_hi = tuple(mid if j == i else node.e_hi[j] for j in range(3))
            b_lo = tuple(mid + 1 if j == i else node.e_lo[j] for j in range(3))
            out.append(([_Node(node.ub, node.e_lo, a_hi, node.d_lo.copy(), node.d_hi.copy()),  # type: ignore[arg-type]
                         _Node(node.ub, b_lo, node.e_hi, node.d_lo.copy(), node.d_hi.copy())],  # type: ignore[arg-type]
                        float(node.e_hi[i] - node.e_lo[i])))
    viol = node.info.get("viol", np.zeros((3, 2)))
    order = sorted(((float(viol[i, ax]), i, ax) for i in range(3) for ax in range(2)), reverse=True)
    for v, i, ax in order[:2]:
        lo, hi = node.d_lo[i, ax], node.d_hi[i, ax]
        if v < 1e-6 or hi - lo < 1e-6 or (cell.one_step and i > 0):
            continue
        x = float(node.info["d"][i, ax])
        cut = min(max(x, lo + 0.25 * (hi - lo)), hi - 0.25 * (hi - lo))
        a_hi_d = node.d_hi.copy()
        a_hi_d[i, ax] = cut
        b_lo_d = node.d_lo.copy()
        b_lo_d[i, ax] = cut
        out.append(([_Node(node.ub, node.e_lo, node.e_hi, node.d_lo.copy(), a_hi_d),
                     _Node(node.ub, node.e_lo, node.e_hi, b_lo_d, node.d_hi.copy())], 0.0))
    return out


@lru_cache(maxsize=4096)
def _problem(direction: str, phase: float, e: tuple[int, int, int], fall_margin: float) -> Any:
    from zmpmpc.studies.bound import _Problem, loop_limits

    ext = (e[0] * E_STEP_MS / 1000.0, e[1] * E_STEP_MS / 1000.0, e[2] * E_STEP_MS / 1000.0)
    try:
        return _Problem(direction, phase, 0.1, 3, ext, loop_limits(), PlantConfig(fall_margin=fall_margin))
    except ValueError:
        return None


def exact_value(cell: BoundCell, e: tuple[int, int, int], feet: np.ndarray, upper: float) -> float:
    """The exact LP (:func:`zmpmpc.studies.bound._solve_checked`) at timing e with footholds fixed."""
    from zmpmpc.studies.bound import _solve_checked

    pr = _problem(cell.direction, cell.phase, tuple(int(x) for x in e), cell.pc.fall_margin)
    if pr is None:
        return -math.inf
    sol, _, _ = _solve_checked(pr, cell.one_step, upper, fixed_feet=np.asarray(feet, float))
    return -math.inf if sol is None else float(sol.s)


def point_value(cell: BoundCell, e: tuple[int, int, int], feet: np.ndarray, upper: float) -> float:
    """The relaxation at the point timing e and footholds ``feet`` (McCormick is exact on a point
    box): the largest push of the trajectories with these edits, without the end-speed and fall
    tests (the certified value, :func:`exact_value`, adds them)."""
    d = np.diff(np.vstack([cell.F[cell.step], np.asarray(feet, float)]), axis=0)
    return relax(cell, _Node(0.0, e, e, d.copy(), d.copy()), upper)[0]
