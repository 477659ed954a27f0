"""The online walking controller of Section IV on the LIPM plant.

Two loops (Fig. 3):

* **Walking pattern generation**, every ``gen_period`` (20 ms): the CoM state is *estimated*
  from the plant's sensors (not taken from the previous generation), an
  :class:`~zmpmpc.adjusters.base.AdjustmentContext` is built, the adjuster decides a change of the
  next footstep and / or the current step duration, the swing foot is redesigned under its
  velocity / acceleration limits (which may reduce the footstep change, Sec. VI), the plan is
  edited and the preview generator (Eq. 8) produces the CoM trajectory and the *generated
  reference ZMP* for the next cycle, from the estimated state.
* **Reactive feedback**, every 1 ms: the stored trajectory is interpolated (constant jerk within
  a 10 ms sample, exact) and tracked with the ZMP / CoM feedback of Kajita et al. (IROS 2010)

      p_d = p_gen + k1 (c_gen - c) + k2 (v_gen - v) + k3 (p_gen - p),

  whose gains place the closed-loop poles of the LIPM (+ ZMP lag) error dynamics; with the
  HRP-2 numbers (h = 0.8 m, lag 0.04 s, poles -13, -3.5, -4 1/s) this reproduces the published
  k1 = -1.414, k2 = -0.404, k3 = -0.18 (:func:`feedback_gains`). Without ZMP lag, the two slow
  poles (-3.5, -4) are placed and k3 = 0.

The three ZMP signals of the paper are kept apart and logged at 1 ms: *designed* (the plan's
reference, Eqs. 12-14), *generated* (C q of the generated trajectory) and *measured* (the plant's
ZMP with sensor noise); the demanded ZMP p_d and the saturation flag are logged too.

``offline`` mode (``LoopConfig(regenerate=False)``): the pattern is generated once from the
initial state and tracked by the same 1 ms feedback, as a robot without online regeneration.

Adjusters are isolated: an exception or a nonsensical :class:`Adjustment` (wrong type, NaN,
negative or huge extension, huge step change) is logged as a fault and replaced by "no
adjustment" for that cycle. Runs are deterministic for a seed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from zmpmpc._validate import finite_array, positive
from zmpmpc.landing import LandingArea
from zmpmpc.adjusters.base import Adjuster, Adjustment, AdjustmentContext, NoAdjustment
from zmpmpc.footsteps import FootstepPlan, Sole
from zmpmpc.generator import CoMState, PreviewGenerator, Trajectory
from zmpmpc.online.feedback import feedback_gains
from zmpmpc.online.plant import Disturbance, LIPMPlant, PlantConfig
from zmpmpc.online.support import ConvexPolygon, sole_corners
from zmpmpc.online.swing import SwingLimits, SwingTrajectory
from zmpmpc.preview import PreviewGains, preview_gains

#: Largest footstep change per cycle an adjuster may return before it is called nonsense [m].
MAX_DELTA_PER_CYCLE = 0.5


@dataclass(frozen=True)
class LoopConfig:
    """Settings of the online loop.

    Attributes:
        T: preview sample time [s] (paper 0.01).
        R1, R2, N: preview weights and horizon of Eqs. (7)-(8) (paper 1e6, 1, 160).
        gen_period: generation cycle [s] (paper 0.02), a multiple of T.
        regenerate: True = online generation from the estimated state every cycle; False =
            ``offline`` (one generation from the initial state).
        feedback: enable the 1 ms ZMP / CoM feedback.
        feedback_poles: closed-loop poles of the feedback (None = Kajita 2010, see
            :func:`feedback_gains`).
        swing_limits: swing foot velocity / acceleration limits for the redesign.
        landing_area: landing area every change (and the input plan) must respect.
        sole: sole rectangle of both feet.
        settle_time: the run continues this long after the plan's end [s]; the robot must end
            standing (capture point inside the final support polygon, within ``stand_tol``).
        stand_tol: tolerance of the final standing check [m].
        estimator_tau: time constant of the complementary state estimator [s], used when the
            plant has sensor noise (without noise the estimate is the measurement).
        min_single_support, max_step_duration: allowed range of swing steps [s].
        log_cycles: keep a per-cycle log (strategy, p_gen(k_s+1), ...).
        acceleration_estimate: the CoM acceleration of the estimated state: 'zmp' = from the
            measured ZMP by Eq. (1), qdd = (g/h)(q - p) (default, what the plant really does), or
            'generated' = the acceleration the previous generation planned for this instant.
        lag_feedforward: with a ZMP lag tau, demand p_gen + tau dp_gen/dt so that the lagged ZMP
            follows the generated one (the feedback gains only place the error poles).
    """

    T: float = 0.01
    R1: float = 1e6
    R2: float = 1.0
    N: int = 160
    gen_period: float = 0.02
    regenerate: bool = True
    feedback: bool = True
    feedback_poles: tuple[float, ...] | None = None
    swing_limits: SwingLimits = field(default_factory=SwingLimits)
    landing_area: LandingArea = field(default_factory=LandingArea)
    sole: Sole = field(default_factory=Sole)
    settle_time: float = 1.5
    stand_tol: float = 0.005
    estimator_tau: float = 0.03
    min_single_support: float = 0.3
    max_step_duration: float = 2.5
    log_cycles: bool = True
    acceleration_estimate: str = "zmp"
    lag_feedforward: bool = True

    def __post_init__(self) -> None:
        if self.acceleration_estimate not in ("zmp", "generated"):
            raise ValueError(
                f"acceleration_estimate must be 'zmp' or 'generated', got {self.acceleration_estimate!r}"
            )
        positive("T", self.T)
        positive("gen_period", self.gen_period)
        r = self.gen_period / self.T
        if abs(r - round(r)) > 1e-9 or round(r) < 1:
            raise ValueError(f"gen_period must be a positive multiple of T = {self.T}, got {self.gen_period}")
        positive("settle_time", self.settle_time)
        positive("stand_tol", self.stand_tol)
        positive("estimator_tau", self.estimator_tau)
        positive("min_single_support", self.min_single_support)
        positive("max_step_duration", self.max_step_duration)


@dataclass
class CycleRecord:
    """One generation cycle: what the adjuster saw and did."""

    t: float
    step: int
    m: int
    phase: float | None
    p_gen_next: np.ndarray
    strategy: str
    requested_delta: np.ndarray
    applied_delta: np.ndarray
    reduction: float
    extension_samples: int
    fault: str | None = None


@dataclass
class RunResult:
    """Outcome and logs of one closed-loop run.

    Attributes:
        status: 'ok' (walked the plan and ended standing), 'fallen', or 'error'.
        reason: human-readable reason for a non-'ok' status.
        t_end: time the run stopped [s].
        t: (K,) plant times [s] (1 ms).
        com, vel: (K, 2) CoM position / velocity of the plant.
        zmp_designed, zmp_generated, zmp_measured, zmp_demanded: (K, 2) the paper's three ZMP
            signals plus the 1 ms layer's demand.
        capture_point: (K, 2).
        saturated: (K,) bool, demanded ZMP outside the support polygon.
        cycles: per-generation records (if logged).
        faults: (t, message) of every adjuster fault.
        plan_initial, plan_final: the designed plan and the plan after all changes.
        swing_reductions: (t, step, requested |delta|, achieved |delta|) of every redesign that
            the limits clipped.
        adjuster: name of the adjuster ('offline' in offline mode).
        wall_time: wall-clock duration of the run [s].
        cycle_times: (n_cycles,) wall time of each generation cycle (adjuster + generation) [s].
    """

    status: str
    reason: str
    t_end: float
    t: np.ndarray
    com: np.ndarray
    vel: np.ndarray
    zmp_designed: np.ndarray
    zmp_generated: np.ndarray
    zmp_measured: np.ndarray
    zmp_demanded: np.ndarray
    capture_point: np.ndarray
    saturated: np.ndarray
    cycles: list[CycleRecord]
    faults: list[tuple[float, str]]
    plan_initial: FootstepPlan
    plan_final: FootstepPlan
    swing_reductions: list[tuple[float, int, float, float]]
    adjuster: str
    wall_time: float
    cycle_times: np.ndarray

    @property
    def survived(self) -> bool:
        return self.status == "ok"

    def strategies_used(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self.cycles:
            out[c.strategy] = out.get(c.strategy, 0) + 1
        return out

    def summary(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "reason": self.reason,
            "t_end": self.t_end,
            "adjuster": self.adjuster,
            "strategies": self.strategies_used(),
            "faults": len(self.faults),
            "total_extension_s": float(
                np.sum(self.plan_final.durations) - np.sum(self.plan_initial.durations)
            ),
            "footstep_changes": int(sum(1 for c in self.cycles if np.any(c.applied_delta != 0))),
            "swing_reduction_m": float(sum(r[2] - r[3] for r in self.swing_reductions)),
        }


def validate_plan(plan: FootstepPlan, cfg: LoopConfig) -> None:
    """Check a plan at the API boundary: timing on the sample grid, durations in range, every
    swing landing inside the landing area and reachable under the swing limits."""
    if not isinstance(plan, FootstepPlan):
        raise ValueError(f"plan must be a FootstepPlan, got {type(plan).__name__}")
    T = cfg.T
    for name, v in (("t0", plan.t0), ("T_dl", plan.T_dl)):
        if abs(v / T - round(v / T)) > 1e-6:
            raise ValueError(f"plan.{name} must be a multiple of T = {T} s, got {v}")
    for n in range(plan.n_steps):
        d = float(plan.durations[n])
        if abs(d / T - round(d / T)) > 1e-6:
            raise ValueError(f"plan.durations[{n}] must be a multiple of T = {T} s, got {d}")
        if plan.is_double_support_step(n):
            continue
        ss = d - plan.T_dl
        if ss < cfg.min_single_support - 1e-9 or d > cfg.max_step_duration + 1e-9:
            raise ValueError(
                f"plan.durations[{n}] = {d} s is out of range: a swing step needs a single support of "
                f">= {cfg.min_single_support} s (duration >= {cfg.min_single_support + plan.T_dl:.3f} s) "
                f"and a duration <= {cfg.max_step_duration} s"
            )
        start, end = plan.swing_foot(n)
        if not cfg.landing_area.contains(plan.footsteps[n], end[:2], plan.sides[n + 1] if n + 1 < plan.n_steps else plan.sides[n]):
            x, lat = cfg.landing_area.local(plan.footsteps[n], end[:2], plan.sides[n + 1])
            la = cfg.landing_area
            raise ValueError(
                f"footstep {n + 1} violates the landing area relative to stance footstep {n}: local "
                f"x = {x:.3f} m (allowed [{la.x_min}, {la.x_max}]), lateral = {lat:.3f} m "
                f"(allowed [{la.lateral_min}, {la.lateral_max}])"
            )
        sw = SwingTrajectory(start[:2], end[:2], *plan.single_support_interval(n), limits=cfg.swing_limits)
        v, a = sw.nominal_peaks()
        if v > cfg.swing_limits.v_max * (1 + 1e-9) or a > cfg.swing_limits.a_max * (1 + 1e-9):
            raise ValueError(
                f"step {n}: the swing of {np.max(np.abs(end[:2] - start[:2])):.3f} m in {ss:.3f} s needs "
                f"{v:.2f} m/s and {a:.2f} m/s^2, beyond the swing limits v_max = {cfg.swing_limits.v_max}, "
                f"a_max = {cfg.swing_limits.a_max}"
            )


class _Support:
    """Which feet carry the robot at time t, with cached polygons."""

    def __init__(self, sole: Sole) -> None:
        self.sole = sole
        self._cache: dict[tuple, ConvexPolygon] = {}

    def _poly(self, *poses: np.ndarray) -> ConvexPolygon:
        key = tuple(round(float(v), 12) for p in poses for v in p)
        poly = self._cache.get(key)
        if poly is None:
            pts = np.vstack([sole_corners(p, self.sole.length, self.sole.width) for p in poses])
            poly = ConvexPolygon(pts)
            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = poly
        return poly

    def at(self, plan: FootstepPlan, ts: np.ndarray, t: float, n: int) -> tuple[ConvexPolygon, ConvexPolygon, str]:
        """(support polygon, fall region, phase) at time t in step n."""
        half = plan.T_dl / 2.0
        F = plan.footsteps
        last = plan.n_steps - 1
        eps = 1e-9
        if n >= 1 and t < ts[n] + half - eps:
            support, phase = self._poly(F[n - 1], F[n]), "dual"
        elif n < last and t >= ts[n + 1] - half - eps:
            support, phase = self._poly(F[n], F[n + 1]), "dual"
        elif plan.is_double_support_step(n):
            start, _ = plan.swing_foot(n)
            support, phase = self._poly(start, F[n]), "standing"
        else:
            support, phase = self._poly(F[n]), "single"
        if n < last:
            # where the ZMP can be now or right after the next planned touchdown
            pts = [F[n], F[n + 1]] + ([F[n - 1]] if phase == "dual" and n >= 1 and t < ts[n] + half else [])
            if phase == "standing":
                pts.append(plan.swing_foot(n)[0])
            region = self._poly(*pts)
        else:
            region = support
        return support, region, phase


def interpolate_sample(q0: np.ndarray, u: np.ndarray, tau: float, h_g: float) -> tuple[float, float, float, float, float, float]:
    """(c_x, c_y, v_x, v_y, p_x, p_y): CoM position, velocity and generated ZMP tau seconds into a
    sample of constant jerk u from the state q0 (3, 2) (Eq. 4 in continuous time, p = c - (h/g) c'')."""
    out = []
    for i in range(2):
        x, v, a = q0[0, i], q0[1, i], q0[2, i]
        j = u[i]
        xi = x + tau * (v + tau * (a / 2.0 + tau * j / 6.0))
        vi = v + tau * (a + tau * j / 2.0)
        ai = a + tau * j
        out.append((xi, vi, xi - h_g * ai))
    return out[0][0], out[1][0], out[0][1], out[1][1], out[0][2], out[1][2]


def _check_adjustment(adj: Any, N: int) -> str | None:
    if not isinstance(adj, Adjustment):
        return f"returned {type(adj).__name__}, not an Adjustment"
    d = np.asarray(adj.delta_next_step, dtype=float) if adj.delta_next_step is not None else None
    if d is None or d.shape != (2,):
        return f"delta_next_step has shape {None if d is None else d.shape}, expected (2,)"
    if not np.all(np.isfinite(d)):
        return "delta_next_step is not finite"
    if float(np.linalg.norm(d)) > MAX_DELTA_PER_CYCLE:
        return f"|delta_next_step| = {np.linalg.norm(d):.3f} m > {MAX_DELTA_PER_CYCLE} m per cycle"
    e = adj.extension_samples
    try:
        ef = float(e)
    except (TypeError, ValueError):
        return f"extension_samples {e!r} is not a number"
    if not math.isfinite(ef) or ef != round(ef) or ef < 0 or ef > N:
        return f"extension_samples must be an integer in [0, N = {N}], got {e!r}"
    return None


def run(
    plan: FootstepPlan,
    adjuster: Adjuster | str | None = None,
    *,
    plant_config: PlantConfig | None = None,
    disturbances: Sequence[Disturbance] = (),
    loop: LoopConfig | None = None,
    seed: int = 0,
    initial_com: np.ndarray | None = None,
) -> RunResult:
    """Walk ``plan`` on the LIPM plant with the online controller (module docstring).

    Args:
        plan: the designed footstep plan (copied; never modified).
        adjuster: an :class:`~zmpmpc.adjusters.base.Adjuster`, a name for
            :func:`zmpmpc.adjusters.get_adjuster`, or None (= "none"). Ignored in offline mode.
        plant_config: plant settings (h must equal the preview's h).
        disturbances: CoM shifts, velocity changes, forces.
        loop: loop settings.
        seed: seed of the sensor noise.
        initial_com: initial CoM (2,); default: above the designed ZMP at t0, at rest.
    """
    wall0 = time.perf_counter()
    cfg = loop if loop is not None else LoopConfig()
    pc = plant_config if plant_config is not None else PlantConfig()
    if not isinstance(cfg, LoopConfig):
        raise ValueError(f"loop must be a LoopConfig, got {type(cfg).__name__}")
    if not isinstance(pc, PlantConfig):
        raise ValueError(f"plant_config must be a PlantConfig, got {type(pc).__name__}")
    validate_plan(plan, cfg)
    if isinstance(adjuster, str) or adjuster is None:
        from zmpmpc.adjusters import get_adjuster

        adjuster = get_adjuster(adjuster or "none")
    if not callable(getattr(adjuster, "adjust", None)):
        raise ValueError(f"adjuster must have an adjust(context) method, got {adjuster!r}")
    dt = pc.dt
    ms_per_T = cfg.T / dt
    if abs(ms_per_T - round(ms_per_T)) > 1e-9:
        raise ValueError(f"plant dt = {dt} must divide the preview sample T = {cfg.T}")
    ms_per_T = int(round(ms_per_T))
    gen_every = int(round(cfg.gen_period / dt))
    n_gen = int(round(cfg.gen_period / cfg.T))

    plan0 = plan.copy()
    plan = plan.copy()
    gains: PreviewGains = preview_gains(T=cfg.T, h=pc.h, R1=cfg.R1, R2=cfg.R2, N=cfg.N, g=pc.g)
    gen = PreviewGenerator(gains)
    N = gains.N
    h_g = pc.h / pc.g
    w = pc.omega
    k1, k2, k3 = feedback_gains(w, pc.zmp_lag, cfg.feedback_poles) if cfg.feedback else (0.0, 0.0, 0.0)
    lag_ff = pc.zmp_lag if cfg.lag_feedforward else 0.0

    p0 = plan.reference_zmp(np.array([plan.t0]))[0]
    c0 = p0.copy() if initial_com is None else finite_array("initial_com", initial_com, (2,))
    plant = LIPMPlant(pc, com=c0, vel=np.zeros(2), zmp=p0, disturbances=disturbances, seed=seed, t=plan.t0)
    support = _Support(cfg.sole)
    noisy = pc.noise_com > 0 or pc.noise_vel > 0 or pc.noise_zmp > 0
    kf = min(1.0, dt / cfg.estimator_tau)
    est_c = c0.astype(float).copy()
    est_v = np.zeros(2)
    est_p = p0.copy()
    u_prev = np.zeros(2)

    t_stop = plan.t_end + cfg.settle_time
    K = int(math.floor((t_stop - plan.t0) / dt + 1e-9)) + 1
    log_t = np.empty(K)
    log = {k: np.full((K, 2), np.nan) for k in ("com", "vel", "des", "gen", "meas", "dem", "xi")}
    log_sat = np.zeros(K, dtype=bool)
    cycles: list[CycleRecord] = []
    faults: list[tuple[float, str]] = []
    reductions: list[tuple[float, int, float, float]] = []
    cycle_times: list[float] = []
    swings: dict[int, SwingTrajectory] = {}
    fallback = NoAdjustment()
    status, reason = "ok", ""

    ts = plan.step_start_times()
    traj: Trajectory | None = None
    traj_t0 = plan.t0
    if not cfg.regenerate:
        n_total = int(math.ceil((t_stop - plan.t0) / cfg.T)) + 2
        state0 = CoMState(q=np.array([c0, [0.0, 0.0], [0.0, 0.0]]), u_prev=np.zeros(2))
        state0.q[2] = (c0 - p0) / h_g
        full_ref = plan.sample(plan.t0, n_total + N, cfg.T)
        traj = gen.generate(state0, full_ref, n_total)
        des_block = full_ref[: n_total + 1]
    for k in range(K):
        t = plan.t0 + k * dt
        n = plan.step_index(t)
        # -- generation cycle -------------------------------------------------------------------
        if cfg.regenerate and k % gen_every == 0:
            c_start = time.perf_counter()
            if cfg.acceleration_estimate == "zmp" or traj is None:
                acc = (est_c - est_p) / h_g
            else:  # the acceleration the previous generation planned for this instant
                acc = traj.q[-1, 2] if traj_t0 + n_gen * cfg.T <= t + 1e-9 else traj.q[0, 2]
            q = np.array([est_c, est_v, acc])
            state = CoMState(q=q, u_prev=u_prev.copy())
            rec, traj, p_ref = generation_cycle(
                plan, t, n, state, gains, gen, adjuster, fallback, cfg, swings, faults, reductions, n_gen
            )
            ts = plan.step_start_times()
            n = plan.step_index(t)
            traj_t0 = t
            des_block = p_ref[: n_gen + 1]
            if cfg.log_cycles:
                cycles.append(rec)
            cycle_times.append(time.perf_counter() - c_start)
        # -- 1 ms reactive layer ---------------------------------------------------------------
        tau_all = t - traj_t0
        i = int(math.floor(tau_all / cfg.T + 1e-9))
        i = min(i, traj.u.shape[0] - 1)
        tau = tau_all - i * cfg.T
        cx, cy, vx, vy, pgx, pgy = interpolate_sample(traj.q[i], traj.u[i], tau, h_g)
        if lag_ff:
            # feedforward tau dp_gen/dt (p' = q' - (h/g) q''') so that the lagged ZMP follows p_gen
            qi, ui = traj.q[i], traj.u[i]
            fx = lag_ff * (qi[1, 0] + tau * (qi[2, 0] + tau * ui[0] / 2.0) - h_g * ui[0])
            fy = lag_ff * (qi[1, 1] + tau * (qi[2, 1] + tau * ui[1] / 2.0) - h_g * ui[1])
        else:
            fx = fy = 0.0
        # designed reference at t (linear between samples; exact on the 10 ms grid)
        f = tau / cfg.T
        pdes = (1 - f) * des_block[i] + f * des_block[i + 1]
        mx, my = est_c
        pdx = pgx + fx + k1 * (cx - mx) + k2 * (vx - est_v[0]) + k3 * (pgx - est_p[0])
        pdy = pgy + fy + k1 * (cy - my) + k2 * (vy - est_v[1]) + k3 * (pgy - est_p[1])
        sup, region, _phase = support.at(plan, ts, t, n)
        log_t[k] = t
        xs, vs = plant._xs, plant._vs
        log["com"][k] = xs
        log["vel"][k] = vs
        log["des"][k] = pdes
        log["gen"][k] = (pgx, pgy)
        plant.step((pdx, pdy), sup)
        log["dem"][k] = (pdx, pdy)
        log_sat[k] = plant.saturated
        meas = plant.measure()
        log["meas"][k] = meas.zmp
        log["xi"][k] = (plant._xs[0] + plant._vs[0] / w, plant._xs[1] + plant._vs[1] / w)
        # -- state estimation ------------------------------------------------------------------
        if noisy:
            # predict with the LIPM and the measured ZMP, blend with the measurements
            for ax in range(2):
                acc = w * w * (est_c[ax] - est_p[ax])
                est_c[ax] += dt * est_v[ax] + 0.5 * dt * dt * acc
                est_v[ax] += dt * acc
            est_c += kf * (meas.com - est_c)
            est_v += kf * (meas.vel - est_v)
            est_p += kf * (meas.zmp - est_p)
        else:
            est_c = meas.com
            est_v = meas.vel
            est_p = meas.zmp
        if cfg.regenerate and (k + 1) % gen_every == 0:
            u_prev = traj.u[-1].copy()
        # -- fall detection --------------------------------------------------------------------
        if k % 5 == 0 or k == K - 1:
            stance = plan.footsteps[n]
            why = plant.fallen(region, (float(stance[0]), float(stance[1])))
            if why is not None:
                status, reason = "fallen", f"t = {plant.t:.3f} s: {why}"
                K = k + 1
                break
    if status == "ok":
        # final standing check: capture point inside the final support polygon
        n = plan.n_steps - 1
        sup, _, _ = support.at(plan, ts, plant.t, n)
        xi = plant.capture_point
        d = sup.distance(float(xi[0]), float(xi[1]))
        if d > cfg.stand_tol or float(np.hypot(*plant._vs)) > 0.05:
            status = "fallen"
            reason = (
                f"did not end standing: capture point {d:.3f} m outside the final support polygon, "
                f"|v| = {float(np.hypot(*plant._vs)):.3f} m/s after {cfg.settle_time} s of settling"
            )
    plant.sync_arrays()
    sl = slice(0, K)
    return RunResult(
        status=status,
        reason=reason,
        t_end=float(plant.t),
        t=log_t[sl].copy(),
        com=log["com"][sl],
        vel=log["vel"][sl],
        zmp_designed=log["des"][sl],
        zmp_generated=log["gen"][sl],
        zmp_measured=log["meas"][sl],
        zmp_demanded=log["dem"][sl],
        capture_point=log["xi"][sl],
        saturated=log_sat[sl],
        cycles=cycles,
        faults=faults,
        plan_initial=plan0,
        plan_final=plan,
        swing_reductions=reductions,
        adjuster="offline" if not cfg.regenerate else str(getattr(adjuster, "name", type(adjuster).__name__)),
        wall_time=time.perf_counter() - wall0,
        cycle_times=np.array(cycle_times),
    )


def single_support_phase(plan: FootstepPlan, n: int, t: float) -> float | None:
    """Fraction of step n's single-support phase elapsed at t, or None outside it / standing."""
    if plan.is_double_support_step(n):
        return None
    a, b = plan.single_support_interval(n)
    if t < a - 1e-9 or t > b + 1e-9:
        return None
    return float(min(max((t - a) / (b - a), 0.0), 1.0))


def swing_for_step(plan: FootstepPlan, n: int, swings: dict[int, SwingTrajectory], limits: SwingLimits) -> SwingTrajectory | None:
    """The swing trajectory of step n (created on first use and kept in ``swings``), None for a
    standing step or the last one."""
    if plan.is_double_support_step(n) or n + 1 >= plan.n_steps:
        return None
    sw = swings.get(n)
    if sw is None:
        start, end = plan.swing_foot(n)
        sw = SwingTrajectory(start[:2], end[:2], *plan.single_support_interval(n), limits=limits)
        swings[n] = sw
    return sw


def generation_cycle(
    plan: FootstepPlan,
    t: float,
    n: int,
    state: CoMState,
    gains: PreviewGains,
    gen: PreviewGenerator,
    adjuster: Adjuster,
    fallback: NoAdjustment,
    cfg: LoopConfig,
    swings: dict[int, SwingTrajectory],
    faults: list[tuple[float, str]],
    reductions: list[tuple[float, int, float, float]],
    n_gen: int,
) -> tuple[CycleRecord, Trajectory, np.ndarray]:
    """One 20 ms generation cycle (Sec. IV): sample the designed reference once, generate
    ``n_gen`` samples from ``state``, let the adjuster decide on p_gen(k_s + 1) (faults replaced by
    ``fallback``), apply its change to ``plan`` (with the swing redesign), and regenerate only if
    the plan changed.

    Returns (record, trajectory, p_ref) with p_ref the designed reference the trajectory used
    (``n_gen + N`` rows from t).
    """
    T = cfg.T
    ts = plan.step_start_times()
    m = int(round((ts[n + 1] - t) / T))
    phase = single_support_phase(plan, n, t)
    p_ref = plan.sample(t, n_gen + gains.N, T)
    traj = gen.generate(state, p_ref, n_gen)
    p_next = traj.p_gen[1]
    ctx = AdjustmentContext(
        t=t, state=state, plan=plan, gains=gains, generator=gen, step=n, m=m,
        single_support_phase=phase, p_gen_next=p_next, sole=cfg.sole,
    )
    fault = None
    try:
        adj = adjuster.adjust(ctx)
        fault = _check_adjustment(adj, gains.N)
    except Exception as exc:  # noqa: BLE001 - fault isolation is the point
        fault = f"{type(exc).__name__}: {exc}"
    if fault is not None:
        faults.append((t, f"adjuster {getattr(adjuster, 'name', '?')!r} at t = {t:.3f} s: {fault}"))
        adj = fallback.adjust(ctx)
    requested = np.asarray(adj.delta_next_step, dtype=float).copy()
    applied = np.zeros(2)
    reduction = 0.0
    nu = int(round(float(adj.extension_samples)))
    sw = swing_for_step(plan, n, swings, cfg.swing_limits)
    if nu > 0:
        if not plan.is_double_support_step(n):
            nu = int(min(nu, max(0, round((cfg.max_step_duration - plan.durations[n]) / T))))
        if nu > 0:
            plan.extend_step(n, nu * T)
            if sw is not None:
                sw.redesign(t, sw.target, plan.single_support_interval(n)[1])
    if np.any(requested != 0.0) and sw is not None and n + 1 < plan.n_steps:
        old = plan.footsteps[n + 1, :2].copy()
        target = cfg.landing_area.clip(plan.footsteps[n], old + requested, plan.sides[n + 1])
        res = sw.redesign(t, target, plan.single_support_interval(n)[1])
        applied = res.achieved - old
        if res.limited:
            reduction = float(np.linalg.norm(requested) - np.linalg.norm(applied))
            reductions.append((t, n, float(np.linalg.norm(requested)), float(np.linalg.norm(applied))))
        if np.any(applied != 0.0):
            plan.move_step(n + 1, applied)
    if nu > 0 or np.any(applied != 0.0):
        p_ref = plan.sample(t, n_gen + gains.N, T)
        traj = gen.generate(state, p_ref, n_gen)
    record = CycleRecord(
        t=t, step=n, m=m, phase=phase, p_gen_next=np.asarray(p_next, float).copy(),
        strategy=("fault" if fault else adj.strategy), requested_delta=requested, applied_delta=applied,
        reduction=reduction, extension_samples=nu, fault=fault,
    )
    return record, traj, p_ref
