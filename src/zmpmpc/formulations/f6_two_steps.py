"""f6: the next TWO footsteps and their timing planned jointly on the capture point (beyond the paper).

f3-f5 decide one step per cycle and judge it by the next generated ZMP p_gen(k_s+1) (Eq. 10);
f6 plans x_f^{n+1}, x_f^{n+2}, the remaining duration of step n and the duration of step n+1
together, judged by where the divergent component of motion (capture point, Pratt et al. 2006;
Englsberger et al. 2011) arrives at the second touchdown. Only the first part is applied (the
loop's plan edit changes x_f^{n+1} and extends step n; x_f^{n+2} and T_{n+1} are re-planned in
later cycles: a receding horizon of two steps).

Model (the cart-table of Eq. (1) with zero jerk of the ZMP, i.e. the LIPM): per axis, with
omega = sqrt(g / h) and the capture point xi = c + c' / omega,

    xi' = omega (xi - p)  =>  xi(t + T) = p + (xi(t) - p) e^{omega T}   (p constant over T).

The ZMP is constant per step and switches at the transition times t_{n+1}, t_{n+2} (the middle of
the dual support of Eqs. 12-14; any point of the dual-support hull is admissible there):
p_0 on the stance foot n for the remaining T_r + e_0 (T_r = t_{n+1} - t, e_0 >= 0 the extension),
p_1 on the moved foot n+1 for T_{n+1} + e_1. With sigma_0 = e^{omega (T_r + e_0)} and
sigma_1 = e^{omega (T_{n+1} + e_1)}:

    xi_1 = p_0 + (xi_0 - p_0) sigma_0 = xi_0 sigma_0 - z_0,        z_0 = (sigma_0 - 1) p_0,
    xi_2 = sigma_1 xi_1 - (sigma_1 - 1) (u_1 + r_1),                u_1 = x_f^{n+1} + d_1.

xi_1 is bilinear in (p_0, sigma_0); in the variables (z_0, sigma_0) it is linear, and the sole
constraint p_0 in x_f^n + R_n K (K = [-a, a] x [-b, b], the sole shrunk by ``margin``) becomes the
linear cone constraint |e_r^T (z_0 - (sigma_0 - 1) x_f^n)| <= (sigma_0 - 1) k_r, r = x, y
(sigma_0 > 1; e_r the columns of R_n): the perspective of the box. sigma_1 is fixed per candidate
e_1 (enumerated, ``E1_GRID``): then xi_2 is linear too. Variables, x in R^9:

    x = [z_0 (2), sigma_0, d_1 (2), r_1 (2), d_2 (2)],     u_2 = x_f^{n+2} + d_1 + d_2

(the loop's ``move_step`` shifts the later feet with d_1; d_2 is the own offset of foot n+2).

Cost (1/2 x'Px + q'x + const), with the nominal capture-point offsets b_k = xi_ref(t_{n+k}) - o_k from
the reference points o_k (the foot x_f^{n+k}; for the final stand, whose designed ZMP is midway between
its feet, that midpoint, which moves by d_1 + d_2 / 2) of the current plan's designed reference
(xi_ref(t) = omega int_t^inf e^{-omega (s - t)} p_ref(s) ds, Eqs. 12-14 sampled at T, integrated
backward with p_ref held over each sample)::

    1/2 w_xi2 |xi_2 - o_2(d) - b_2|^2 + 1/2 w_xi1 |xi_1 - o_1(d) - b_1|^2 + 1/2 w_step (|d_1|^2 + |d_2|^2)
    + 1/2 w_ext (e_a + (sigma_0 - sigma_a) / (omega sigma_a))^2 + 1/2 w_ext e_1^2
    + 1/2 eps_zmp (|z_0 - (sigma_0 - 1) a_0|^2 + |r_1 - (a_1 - x_f^{n+1})|^2),

sigma_0n = e^{omega T_r} (no extension), sigma_a = sigma_0n e^{omega e_a} at the lower edge e_a of the
candidate's interval of e_0 (the tangent e_a + (sigma_0 - sigma_a) / (omega sigma_a) is e_0 to first
order there, exact at e_a, convex in sigma_0; a tangent at 0 alone would charge a 1 s extension ~9x),
a_0, a_1 the designed ZMP anchors (Eq. 12's p_l^n; the regulariser makes the ZMP unique).
Constraints: the two sole cones/boxes above; d_1 in the landing area relative to the stance foot
n, d_2 in the landing area relative to the moved foot n+1 (Fig. 10 right, ``StepOffsetBox`` rows);
e_0 in one interval [e_a, e_b] of ``E0_EDGES`` per candidate (sigma_0 in [sigma_0n e^{omega e_a},
sigma_0n e^{omega e_b}], e_b <= e_max = max_step_duration - T_n); e_1 in {0, 0.2 s} within
[0, max_step_duration - T_{n+1}]; the swing reach: x_f^{n+1} + d_1 inside the interval the foot in
the air can still land in by the touchdown t_ss_end + e_a (``reachable_interval`` of
``swing.py`` per world axis from the foot's state now, given by :class:`SwingReplica`, the
controller's swing trajectory replayed; reach grows with time, so e_a's reach is inside e_0's).
Every candidate QP is feasible (x = the plan unchanged is), so f6 never needs the analytic fallback
for infeasibility. When foot n+2 does not exist (the last step), the terminal term is on xi_1
(weight w_xi2) and x = [z_0, sigma_0, d_1].

Decode: d = d_1, nu = ln(sigma_0 / sigma_0n) / (omega T) samples (``decision_to_adjustment`` rounds up).
``build`` poses the first candidate (e_0 interval x e_1, :func:`candidates`); ``decode`` solves the
others with the same solver and keeps the least total cost (the e_1 term added), as f4 (b) does
with nu, then mirrors the controller's plan edit on the replica.

Readable reference: ``formulations.f6_two_steps.solve_opti`` (the repository's top level) writes the
original (bilinear, exponential) problem in CasADi Opti with p_0, e_0, e_1 as they are; the QP is its
exact reformulation for each candidate (tests/test_f6_two_steps.py). :func:`rollout` integrates the
piecewise-constant-ZMP LIPM exactly (cosh / sinh) to check the predicted xi_1, xi_2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from zmpmpc.formulations import _reference
from zmpmpc.geometry import rotation as rot
from zmpmpc.formulations.base import Formulation, Posed, decision_to_adjustment, landing_area_of
from zmpmpc.landing import StepOffsetBox
from zmpmpc.qp.problem import Problem

#: candidate extensions of step n+1 [s] (enumerated; each one QP)
E1_GRID: tuple[float, ...] = (0.0, 0.2)
#: edges of the intervals of the extension e_0 of step n [s]: sigma_0 is continuous inside each
#: interval, whose swing reach is the one at its lower edge (one QP per interval and e_1)
E0_EDGES: tuple[float, ...] = (0.0, 0.04, 0.1, 0.2, 0.35, 0.6, 0.8, 1.0, 1.2, 1.45)
#: extra time integrated after the plan's end for the reference capture point [s]
TAIL_S = 3.0


@dataclass(frozen=True)
class F6Weights:
    """Cost weights of f6: w_xi2 / w_xi1 per m^2 of capture-point offset error at the second / first
    touchdown, w_step per m^2 of footstep offset, w_ext per s^2 of extension, eps_zmp per m^2
    (regularises the ZMP inside the soles). The defaults were chosen on the push table (docs/bound.md,
    "History")."""

    w_xi2: float = 100.0
    w_xi1: float = 0.01
    w_step: float = 0.1
    w_ext: float = 1.0
    eps_zmp: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("w_xi2", "w_xi1", "w_step", "w_ext", "eps_zmp"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"F6Weights.{name} must be a finite number > 0, got {v!r}")


@dataclass
class F6Input:
    """One decision of f6 (world frame, metres, seconds). ``x2`` / ``box2`` / ``b2`` are None when
    foot n+2 does not exist (one-step mode)."""

    omega: float
    xi0: np.ndarray          # capture point now (2,)
    T_r: float               # t_{n+1} - t
    e_max: float             # largest extension of step n [s]
    stance: np.ndarray       # x_f^n pose (3,)
    a0: np.ndarray           # designed ZMP anchor of step n (2,)
    x1: np.ndarray           # x_f^{n+1} pose (3,)
    a1: np.ndarray           # designed ZMP anchor of step n+1 (2,)
    half: np.ndarray         # sole half extents shrunk by the margin (2,)
    box1: StepOffsetBox      # landing area of d_1 (relative to the stance)
    b1: np.ndarray           # nominal capture-point offset at t_{n+1} from base1 (2,)
    T1: float | None = None  # nominal duration of step n+1
    e1_max: float = 0.0
    x2: np.ndarray | None = None
    box2: StepOffsetBox | None = None
    b2: np.ndarray | None = None
    #: reference points of the offsets: the foot (k = 1: base + d) or, for the final stand whose designed
    #: ZMP is midway between its feet, the midpoint (k = 1/2 of the own offset); None = x1 / x2 (filled in by
    #: ``__post_init__``)
    base1: np.ndarray | None = None
    k1: float = 1.0
    base2: np.ndarray | None = None
    k2: float = 1.0
    side1: str = "right"
    side2: str = "left"
    #: swing reach of foot n+1 per e_0 interval lower edge: {e_a: (lo (2,), hi (2,))} (world, m); empty = none
    reach: dict = field(default_factory=dict)
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        # base None means the foot itself (k = 1): fill it so that every solver sees an array
        if self.base1 is None:
            self.base1 = np.asarray(self.x1, float)[:2].copy()
        if self.base2 is None and self.x2 is not None:
            self.base2 = np.asarray(self.x2, float)[:2].copy()

    @property
    def two_steps(self) -> bool:
        return self.x2 is not None


def reference_capture_point(plan, times: np.ndarray, T: float, omega: float) -> np.ndarray:
    """xi_ref at ``times`` (sorted, >= 0): omega int_t^inf e^{-omega (s - t)} p_ref(s) ds with p_ref the
    plan's designed reference (Eqs. 12-14) held over samples of T, integrated backward from
    TAIL_S after the plan's end (where p_ref is the final stance's constant ZMP, so xi_ref = p_ref)."""
    times = np.asarray(times, float)
    t0 = float(times[0])
    n = int(math.ceil((plan.t_end - t0 + TAIL_S) / T)) + 1
    grid = t0 + T * np.arange(n + 1)
    p = plan.reference_zmp(grid)
    a = math.exp(-omega * T)
    xi = np.empty_like(p)
    xi[-1] = p[-1]
    for k in range(n - 1, -1, -1):  # xi(t_k) = p_k + e^{-omega T} (xi(t_{k+1}) - p_k)
        xi[k] = p[k] + a * (xi[k + 1] - p[k])
    out = np.empty((times.size, 2))
    for j, tj in enumerate(times):  # exact inside a sample
        k = min(int(math.floor((tj - t0) / T + 1e-9)), n - 1)
        out[j] = p[k] + math.exp(-omega * (grid[k + 1] - tj)) * (xi[k + 1] - p[k])
    return out


def f6_input(ctx, *, margin: float = 0.03, max_step_duration: float = 2.5, landing_area=None,
             two_steps: bool = True) -> F6Input:
    """The decision data of one cycle from an :class:`~zmpmpc.adjusters.base.AdjustmentContext`;
    ``two_steps=False`` poses the one-step problem (terminal on xi_1) even when foot n+2 exists (the
    ablation that measures what the second step's foresight is worth)."""
    plan, n, g = ctx.plan, int(ctx.step), ctx.gains
    if n + 1 >= plan.n_steps:
        raise ValueError(f"step must have a next step (n + 1 < n_steps = {plan.n_steps}), got n = {n}")
    omega = math.sqrt(g.g / g.h)
    q = np.asarray(ctx.state.q, float)
    xi0 = q[0] + q[1] / omega
    ts = plan.step_start_times()
    T_r = float(ts[n + 1] - ctx.t)
    if not T_r > 0:
        raise ValueError(f"t must be before the end of step n (t_(n+1) - t > 0), got {T_r}")
    area = landing_area_of(ctx, landing_area)
    fs = plan.footsteps
    anchors = plan.anchors()
    two = bool(two_steps) and n + 2 < plan.n_steps
    tk = [ts[n + 1]] + ([ts[n + 2]] if two else [])
    xr = reference_capture_point(plan, np.array([ctx.t] + tk), g.T, omega)
    inp = F6Input(omega=omega, xi0=xi0, T_r=T_r, e_max=max(0.0, max_step_duration - float(plan.durations[n])),
                  stance=fs[n].copy(), a0=anchors[n].copy(), x1=fs[n + 1].copy(), a1=anchors[n + 1].copy(),
                  half=ctx.sole.half_extents(margin), box1=area.offset_box(fs[n], fs[n + 1, :2], plan.sides[n + 1]),
                  b1=np.zeros(2), side1=plan.sides[n + 1], meta=dict(xi_ref_now=xr[0]))
    inp.base1, inp.k1 = _reference_point(plan, anchors, n + 1)
    inp.b1 = xr[1] - inp.base1
    if two:
        inp.T1 = float(plan.durations[n + 1])
        inp.e1_max = max(0.0, max_step_duration - inp.T1)
        inp.x2 = fs[n + 2].copy()
        inp.box2 = area.offset_box(fs[n + 1], fs[n + 2, :2], plan.sides[n + 2])
        inp.base2, inp.k2 = _reference_point(plan, anchors, n + 2)
        inp.b2 = xr[2] - inp.base2
        inp.side2 = plan.sides[n + 2]
    return inp


def _reference_point(plan, anchors: np.ndarray, i: int) -> tuple[np.ndarray, float]:
    """(base, k) of footstep i: its designed ZMP anchor moves by k times its own offset. A standing step
    whose designed ZMP is midway between footsteps i-1 and i (the final stand; ``FootstepPlan.move_step``
    keeps it midway) has base = that midpoint and k = 1/2; any other step its foot position, k = 1."""
    fs = plan.footsteps
    if plan.standing[i] and i >= 1 and np.allclose(anchors[i], 0.5 * (fs[i, :2] + fs[i - 1, :2]), atol=1e-9):
        return 0.5 * (fs[i, :2] + fs[i - 1, :2]), 0.5
    return fs[i, :2].copy(), 1.0


def e1_candidates(inp: F6Input) -> list[float]:
    """The enumerated extensions of step n+1 inside [0, e1_max] (only 0 in one-step mode)."""
    if not inp.two_steps:
        return [0.0]
    return [e for e in E1_GRID if e <= inp.e1_max + 1e-12]


def e0_intervals(inp: F6Input) -> list[tuple[float, float]]:
    """The intervals [e_a, e_b] of ``E0_EDGES`` inside [0, e_max] (the last one ends at e_max)."""
    edges = [e for e in E0_EDGES if e < inp.e_max - 1e-9] + [inp.e_max]
    if len(edges) == 1:
        return [(0.0, 0.0)]
    return list(zip(edges[:-1], edges[1:]))


def candidates(inp: F6Input) -> list[tuple[tuple[float, float], float]]:
    """Every (e_0 interval, e_1) pair posed as one QP."""
    return [(iv, e1) for iv in e0_intervals(inp) for e1 in e1_candidates(inp)]


def build_problem(inp: F6Input, e1: float = 0.0, weights: F6Weights = F6Weights(),
                  e0_range: tuple[float, float] | None = None) -> Problem:
    """The QP of one candidate (e_0 in ``e0_range``, default [0, e_max]; e_1 fixed) (module docstring);
    the swing reach of ``inp.reach`` at the range's lower edge bounds d_1; ``meta['const']`` holds
    the constant of the cost."""
    e0a, e0b = (0.0, inp.e_max) if e0_range is None else (float(e0_range[0]), float(e0_range[1]))
    if not 0.0 <= e0a <= e0b <= inp.e_max + 1e-9:
        raise ValueError(f"e0_range must satisfy 0 <= e_a <= e_b <= e_max = {inp.e_max}, got {e0_range!r}")
    w = weights
    two = inp.two_steps
    nx = 9 if two else 5
    om = inp.omega
    s0n = math.exp(om * inp.T_r)
    # linear maps y = J x + c of the residuals, then P = sum w J'J, q = sum w J'c
    J1 = np.zeros((2, nx))
    J1[:, 0:2] = -np.eye(2)
    J1[:, 2] = inp.xi0                                   # xi_1 = xi_0 sigma_0 - z_0
    Ed1 = np.zeros((2, nx))
    Ed1[:, 3:5] = np.eye(2)
    terms = []                                           # (weight, J, c)
    e1_res = (J1 - inp.k1 * Ed1, -(inp.base1 + inp.b1))  # xi_1 - (base_1 + k_1 d_1) - b_1
    if two:
        assert inp.T1 is not None and inp.base2 is not None and inp.b2 is not None  # f6_input sets the n+2 fields
        s1 = math.exp(om * (inp.T1 + e1))
        Er1 = np.zeros((2, nx))
        Er1[:, 5:7] = np.eye(2)
        Ed2 = np.zeros((2, nx))
        Ed2[:, 7:9] = np.eye(2)
        J2 = s1 * J1 - (s1 - 1.0) * (Ed1 + Er1)          # xi_2 = s1 xi_1 - (s1 - 1)(u_1 + r_1)
        c2 = -(s1 - 1.0) * inp.x1[:2]
        # xi_2 - (base_2 + d_1 + k_2 d_2) - b_2
        terms.append((w.w_xi2, J2 - Ed1 - inp.k2 * Ed2, c2 - inp.base2 - inp.b2))
        terms.append((w.w_xi1, *e1_res))
        terms.append((w.w_step, Ed2, np.zeros(2)))
        terms.append((w.eps_zmp, Er1, -(inp.a1 - inp.x1[:2])))      # r_1 - (a_1 - x_f^{n+1})
    else:
        terms.append((w.w_xi2, *e1_res))
    terms.append((w.w_step, Ed1, np.zeros(2)))
    sa = s0n * math.exp(om * e0a)                        # e_0 ~ e_a + (sigma_0 - sigma_a) / (omega sigma_a)
    Js = np.zeros((1, nx))
    Js[0, 2] = 1.0 / (om * sa)
    terms.append((w.w_ext, Js, np.array([e0a - 1.0 / om])))
    Jz = np.zeros((2, nx))
    Jz[:, 0:2] = np.eye(2)
    Jz[:, 2] = -inp.a0
    terms.append((w.eps_zmp, Jz, inp.a0.copy()))         # z_0 - (sigma_0 - 1) a_0
    P = np.zeros((nx, nx))
    q = np.zeros(nx)
    const = 0.5 * w.w_ext * e1 ** 2
    for wt, J, c in terms:
        P += wt * J.T @ J
        q += wt * J.T @ c
        const += 0.5 * wt * float(c @ c)
    rows, rhs = [], []
    R0 = rot(float(inp.stance[2]))
    for r in range(2):                                   # the perspective of the sole box of step n
        e = R0[:, r]
        ex = float(e @ inp.stance[:2])
        for sgn in (1.0, -1.0):
            g = np.zeros(nx)                             # sgn e'(z0 - (s0 - 1) x_n) <= (s0 - 1) k_r
            g[0:2] = sgn * e
            g[2] = -sgn * ex - inp.half[r]
            rows.append(g)
            rhs.append(-sgn * ex - inp.half[r])
    G1, h1 = inp.box1.rows(float(inp.stance[2]), inp.side1)
    for k in range(4):
        g = np.zeros(nx)
        g[3:5] = G1[k]
        rows.append(g)
        rhs.append(h1[k])
    if two:
        assert inp.box2 is not None  # f6_input sets the n+2 fields
        R1 = rot(float(inp.x1[2]))
        for r in range(2):
            for sgn in (1.0, -1.0):
                g = np.zeros(nx)
                g[5:7] = sgn * R1[:, r]
                rows.append(g)
                rhs.append(inp.half[r])
        G2, h2 = inp.box2.rows(float(inp.x1[2]), inp.side2)
        for k in range(4):
            g = np.zeros(nx)
            g[7:9] = G2[k]
            rows.append(g)
            rhs.append(h2[k])
    lb = np.full(nx, -np.inf)
    ub = np.full(nx, np.inf)
    lb[2], ub[2] = s0n * math.exp(om * e0a), s0n * math.exp(om * e0b)
    if e0a in inp.reach:                                 # the swing reach: lo - x_f^{n+1} <= d_1 <= hi - x_f^{n+1}
        lo, hi = inp.reach[e0a]
        lb[3:5] = lo - inp.x1[:2]
        ub[3:5] = hi - inp.x1[:2]
    return Problem(P=0.5 * (P + P.T), q=q, G=np.array(rows), h=np.array(rhs), lb=lb, ub=ub,
                   name=f"f6({'two' if two else 'one'} steps, e1={e1:g})",
                   meta=dict(const=const, e1=float(e1), e0_range=(e0a, e0b), sigma0n=s0n))


def unpack(inp: F6Input, x: np.ndarray, e1: float = 0.0) -> dict[str, Any]:
    """The physical decision of a QP solution: p_0, e_0, d_1, (r_1, d_2), xi_1, (xi_2)."""
    om = inp.omega
    s0 = float(x[2])
    s0n = math.exp(om * inp.T_r)
    p0 = np.asarray(x[0:2]) / (s0 - 1.0)
    xi1 = inp.xi0 * s0 - np.asarray(x[0:2])
    out = dict(p0=p0, e0=math.log(s0 / s0n) / om, d1=np.asarray(x[3:5]).copy(), xi1=xi1, e1=float(e1))
    if inp.two_steps:
        assert inp.T1 is not None  # f6_input sets the n+2 fields
        s1 = math.exp(om * (inp.T1 + e1))
        u1 = inp.x1[:2] + x[3:5]
        out.update(r1=np.asarray(x[5:7]).copy(), d2=np.asarray(x[7:9]).copy(),
                   xi2=s1 * xi1 - (s1 - 1.0) * (u1 + x[5:7]))
    return out


def cost(inp: F6Input, dec: dict[str, Any], weights: F6Weights = F6Weights(), e0a: float = 0.0) -> float:
    """The f6 cost (module docstring) of a physical decision (the dict of :func:`unpack`)."""
    w = weights
    om = inp.omega
    s0n = math.exp(om * inp.T_r)
    s0 = s0n * math.exp(om * dec["e0"])
    sa = s0n * math.exp(om * e0a)
    J = 0.5 * w.w_step * float(dec["d1"] @ dec["d1"]) + 0.5 * w.w_ext * (e0a + (s0 - sa) / (om * sa)) ** 2
    J += 0.5 * w.eps_zmp * (s0 - 1.0) ** 2 * float((dec["p0"] - inp.a0) @ (dec["p0"] - inp.a0))
    e1r = dec["xi1"] - (inp.base1 + inp.k1 * dec["d1"]) - inp.b1
    if inp.two_steps:
        e2r = dec["xi2"] - (inp.base2 + dec["d1"] + inp.k2 * dec["d2"]) - inp.b2
        J += 0.5 * w.w_xi2 * float(e2r @ e2r) + 0.5 * w.w_xi1 * float(e1r @ e1r)
        J += 0.5 * w.w_step * float(dec["d2"] @ dec["d2"]) + 0.5 * w.w_ext * dec["e1"] ** 2
        ra = dec["r1"] - (inp.a1 - inp.x1[:2])
        J += 0.5 * w.eps_zmp * float(ra @ ra)
    else:
        J += 0.5 * w.w_xi2 * float(e1r @ e1r)
    return J


def rollout(omega: float, c0: np.ndarray, v0: np.ndarray, zmps: list, durations: list) -> list[np.ndarray]:
    """Capture point after each piece of a piecewise-constant ZMP, integrating the LIPM
    c'' = omega^2 (c - p) exactly (c - p = A cosh + B sinh per piece); an independent check of
    the xi_1, xi_2 formulas."""
    c, v = np.asarray(c0, float).copy(), np.asarray(v0, float).copy()
    out = []
    for p, T in zip(zmps, durations):
        ch, sh = math.cosh(omega * T), math.sinh(omega * T)
        dc = c - p
        c, v = p + dc * ch + v / omega * sh, dc * omega * sh + v * ch
        out.append(c + v / omega)
    return out




class SwingReplica:
    """The adjuster's model of the swing foot n+1: the controller's swing trajectory
    (:class:`zmpmpc.swing.SwingTrajectory`, created from the plan at the first decision of
    step n as ``controller.swing_for_step`` creates it at the step's first cycle) with every plan
    edit of f6's decisions applied as the controller applies them (extension: redesign to the same
    target at the later touchdown; footstep: the target clipped to the landing area, redesigned).
    Before each decision it is synchronised with the plan (an edit it did not see, e.g. a fallback's,
    is applied as a redesign at that cycle). It gives the reach of the foot for a touchdown time."""

    def __init__(self, limits: Any = None) -> None:
        from zmpmpc.swing import SwingLimits

        self.limits = limits if limits is not None else SwingLimits()
        self.swings: dict[int, Any] = {}

    def get(self, plan, n: int, t: float):
        from zmpmpc.swing import SwingTrajectory

        t_ss0, t_ss1 = plan.single_support_interval(n)
        target = plan.footsteps[n + 1, :2]
        sw = self.swings.get(n)
        if sw is None:
            start, end = plan.swing_foot(n)
            sw = SwingTrajectory(start[:2], end[:2], t_ss0, t_ss1, limits=self.limits)
            if len(self.swings) > 8:
                self.swings.clear()
            self.swings[n] = sw
        elif abs(sw.t_touchdown - t_ss1) > 1e-9 or np.any(np.abs(sw.target - target) > 1e-12):
            sw.redesign(t, target, t_ss1)
        return sw

    def reach(self, plan, n: int, t: float, touchdowns: list[float]) -> list[tuple[np.ndarray, np.ndarray]]:
        """(lo, hi) per touchdown time: the landing points the foot reaches (``reachable_interval``
        per axis from its state at t, or from rest at lift-off); an axis that cannot meet the
        limits keeps its target (lo = hi = target), as ``SwingTrajectory.redesign`` does."""
        from zmpmpc.swing import reachable_interval

        sw = self.get(plan, n, t)
        if t <= sw.t_liftoff:
            x0, v0, a0, t0 = sw.start.copy(), np.zeros(2), np.zeros(2), sw.t_liftoff
        else:
            (x0, v0, a0), t0 = sw.state(t), t
        out = []
        for td in touchdowns:
            lo, hi = sw.target.copy(), sw.target.copy()
            if td > t0 + 1e-9 and t < sw.t_touchdown:
                for i in range(2):
                    a, b = reachable_interval(float(x0[i]), float(v0[i]), float(a0[i]), td - t0, self.limits)
                    if not math.isnan(a):
                        lo[i], hi[i] = a, b
            out.append((lo, hi))
        return out

    def apply(self, plan, n: int, t: float, d: np.ndarray, nu: int, T: float, landing_area) -> None:
        """Mirror the controller's plan edit of a decision (d, nu) on the replica."""
        sw = self.get(plan, n, t)
        end = sw.t_touchdown
        if nu > 0:
            end = end + nu * T
            sw.redesign(t, sw.target, end)
        if np.any(d != 0.0):
            target = landing_area.clip(plan.footsteps[n], plan.footsteps[n + 1, :2] + d, plan.sides[n + 1])
            sw.redesign(t, target, end)


@dataclass
class F6Formulation(Formulation):
    """f6 as an adjuster formulation (:class:`zmpmpc.formulations.base.Formulation`): ``build`` poses
    the first of :func:`candidates` (e_0 interval x e_1) of the cycle, with the swing reach of the
    :class:`SwingReplica` per interval; ``decode`` solves the other candidates with the same solver,
    keeps the least total cost and returns d_1 and nu = e_0 / T (and mirrors the edit on the replica).
    ``swing_limits``: the controller's (default ``SwingLimits()``, the loop's); ``reach=False`` drops
    the reach (d_1 bounded by the landing area only; the loop still reduces what the foot cannot reach).
    ``zmp_margin``: the sole margin of the ZMP the model assumes (None: ``margin``, the permissible area);
    larger values assume less of the sole is available to the loop's ZMP. ``two_steps=False``: the
    one-step ablation (x_f^{n+1} and e_0 only, terminal term on xi_1)."""

    weights: F6Weights = field(default_factory=F6Weights)
    landing_area: Any = None
    margin: float = 0.03
    max_step_duration: float = 2.5
    swing_limits: Any = None
    reach: bool = True
    zmp_margin: float | None = None
    two_steps: bool = True
    name: str = "f6"

    def __post_init__(self) -> None:
        self.replica = SwingReplica(self.swing_limits)

    def build(self, ctx) -> Posed:
        inp = f6_input(ctx, margin=self.margin if self.zmp_margin is None else self.zmp_margin,
                       max_step_duration=self.max_step_duration, landing_area=self.landing_area,
                       two_steps=self.two_steps)
        cands = candidates(inp)
        plan, n = ctx.plan, int(ctx.step)
        if self.reach and not plan.is_double_support_step(n):
            t_ss1 = plan.single_support_interval(n)[1]
            lows = sorted({iv[0] for iv, _ in cands})
            for ea, r in zip(lows, self.replica.reach(plan, n, ctx.t, [t_ss1 + ea for ea in lows])):
                inp.reach[ea] = r
        iv, e1 = cands[0]
        return Posed(build_problem(inp, e1, self.weights, iv), inp, info=dict(candidates=cands))

    def decode(self, ctx, posed: Posed, solution, solver: str):
        from zmpmpc.qp import SolveError, solve_problem

        inp = posed.data
        cands = posed.info["candidates"]
        best = (solution.obj + posed.problem.meta["const"], cands[0][1], solution) if solution.found else None
        for iv, e1 in cands[1:]:
            pr = build_problem(inp, e1, self.weights, iv)
            sol = solve_problem(pr, solver)
            if sol.found and (best is None or sol.obj + pr.meta["const"] < best[0]):
                best = (sol.obj + pr.meta["const"], e1, sol)
        if best is None:
            raise SolveError(solution)
        total, e1, sol = best
        posed.info["solution"] = sol
        dec = unpack(inp, sol.x, e1)
        adj = decision_to_adjustment(ctx, dec["d1"], dec["e0"] / ctx.gains.T, np.asarray(ctx.p_gen_next, float))
        adj.predicted_p_gen_next = None  # f6 predicts the capture point, not p_gen(k_s+1)
        plan, n = ctx.plan, int(ctx.step)
        nu = int(adj.extension_samples)
        if nu > 0 and not plan.is_double_support_step(n):  # the controller's cap (StepLimits.max_step_duration)
            nu = int(min(nu, max(0, round((self.max_step_duration - plan.durations[n]) / ctx.gains.T))))
        if self.reach and not plan.is_double_support_step(n):
            self.replica.apply(plan, n, ctx.t, np.asarray(adj.delta_next_step, float), nu, ctx.gains.T,
                               landing_area_of(ctx, self.landing_area))
        adj.info.update(nu_continuous=dec["e0"] / ctx.gains.T, f6_cost=total, f6_e1=e1,
                        f6_xi1=dec["xi1"].tolist(), f6_d2=(dec["d2"].tolist() if "d2" in dec else None),
                        f6_xi2=(dec["xi2"].tolist() if "xi2" in dec else None))
        return adj


if not TYPE_CHECKING:  # the 0.1 name of the Opti reference (moved to the top-level formulations/; warns)
    def __getattr__(name: str):
        return _reference.moved(__name__, name, ('solve_opti',))
