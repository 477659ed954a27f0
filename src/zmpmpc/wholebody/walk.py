"""Pattern -> whole-body IK -> MuJoCo: the HRP-2-class model walking from the project's plans.

Pipeline, every 1 ms of simulated time (``Hrp2Sim`` at dt = 1 ms):

1. **Pattern.** Footstep plan -> designed reference ZMP (Eqs. 12-14) -> preview generator
   (Eq. 8) -> CoM x, y and the *generated* reference ZMP. Offline (``regenerate=False``): one
   generation from the initial state over the whole plan. Online (Sec. IV): every
   ``gen_period`` = 20 ms a generation of 2 samples *from the estimated actual state* of the
   simulated robot, after the adjuster (``zmpmpc.adjusters.get_adjuster(name)``) has possibly
   changed the next footstep / the current step duration (the online loop's
   ``generation_cycle``: fault isolation, swing redesign under its limits, plan edits).
   Within a 10 ms sample the CoM is interpolated exactly (constant jerk).
2. **Feet.** Stance feet at the plan's x_f^n (flat, heading theta_n); the swing foot follows the
   online loop's :class:`~zmpmpc.online.swing.SwingTrajectory` (quintic in x, y, redesigned when
   the plan changes) and the vertical bump h_s (1 - cos 2 pi s)/2 of apex ``swing_height``.
3. **Whole-body IK** (:class:`~zmpmpc.wholebody.ik.WholeBodyIK`, PlaCo): CoM at (x, y, h),
   trunk upright, feet hard tasks, upper body at half-sitting -> 30 joint angles, one QP
   iteration per ms warm started from the previous one.
   A ZMP feedback moves the CoM target, dc' = K (p_meas - p_gen) - dc / T_leak (K = 4 1/s,
   T_leak = 0.1 s, |dc| <= 3 cm): a ZMP beyond the generated one (the body accelerating too much
   towards the centre) moves the CoM command outward, which damps the ~1.8 Hz sway of the
   stiff-servo body (without it the ZMP error was 0.11 m median).
4. **MuJoCo position servos** track those angles; the *measured* ZMP, the paper's third ZMP
   signal, is computed from the two ankle F/T sensors (``zmpmpc.sim.measured_zmp``).

State estimate of the online generation (Sec. IV: "the actual posture of the robot in the
absolute coordinate system is estimated using the attitude sensor ... and the commanded joint
angles"), ``estimator="kinematic"`` (default): the CoM of the IK model at the *commanded*
configuration, c_cmd, is corrected by how the robot actually stands:

    c_est = c_cmd + sum_f w_f (p_f^act - p_f^cmd) + (R_err - I)(c_cmd - p_a^cmd),
    R_err = R_imu^meas (R_imu^cmd)^T,   w_f = f_z,f / (f_z,r + f_z,l),  p_a^cmd = sum_f w_f p_f^cmd,

with p_f^act the sole positions in MuJoCo (the feet's odometry) and R_imu^meas the chest IMU's
orientation. ``estimator="truth"`` takes MuJoCo's whole-body CoM (``Hrp2Sim.com``, the
simulator's ground truth, servo sag included). Either estimate is calibrated once while the
robot stands before the plan starts (its mean offset from c_cmd is removed, like an IMU / F/T
offset calibration); without it a constant offset re-enters every regeneration and acts as a
constant push. Only the share ``estimator_gain`` (kappa) of the low-passed deviation c_est - c_cmd enters the
generation's state: c = c_cmd + kappa LPF(c_est - c_cmd), v = v_gen + kappa d/dt LPF(...). **The
default kappa = 0 regenerates from the commanded state**: with kappa = 0.3 or 1 the loop went
unstable (the deviation is dominated by the ~1.8 Hz servo-compliance sway that the regeneration
itself excites), see docs/wholebody.md. The
acceleration is Eq. (1) with the measured ZMP p_meas (low-passed with ``zmp_tau``, offset
calibrated the same way): qdd = (g / h)(c_est - p_meas) (``acceleration_estimate="zmp"``), or
the acceleration the previous generation planned (``"generated"``).

CoM height: the preview gains and the IK's CoM height target use the same h, by default the
model's half-sitting CoM height 0.81 m (MuJoCo settles at 0.8092 m), not the paper's 0.8 m.
Feet: the model stands with its soles at y = +-0.095 m (hip offsets 0.060 + 0.035), so the walk
plans use ``step_width`` = 0.19 m and the landing area's neutral lateral distance is 0.19 m.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from zmpmpc._validate import integer_in, nonnegative, positive
from zmpmpc.landing import LandingArea
from zmpmpc.footsteps import FootstepPlan, Sole, plan_from_body_path
from zmpmpc.generator import CoMState, PreviewGenerator, Trajectory
from zmpmpc.online.loop import CycleRecord, LoopConfig, generation_cycle, interpolate_sample, swing_for_step
from zmpmpc.online.swing import SwingLimits, SwingTrajectory
from zmpmpc.preview import preview_gains

#: Lateral distance of the soles of the half-sitting model (hip offset 0.060 + 0.035 m, each side).
MODEL_STEP_WIDTH = 0.19
#: Total mass of the model [kg] (docs/model.md).
MODEL_MASS = 58.0
G = 9.81


def walk_plan(n_steps: int = 4, step_length: float = 0.2, step_duration: float = 0.8, T_dl: float = 0.1,
              step_width: float = MODEL_STEP_WIDTH, t_start: float = 1.0, t_final: float = 1.0,
              first_swing: str = "right") -> FootstepPlan:
    """Forward walking for the MuJoCo model: ``n_steps`` moves of ``step_length`` [m] (plus the
    closing step), standing steps of ``t_start`` / ``t_final`` s at both ends."""
    n_steps = integer_in("n_steps", n_steps, 1)
    x = step_length * np.arange(n_steps + 1)
    body = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    return plan_from_body_path(body, first_swing, step_width, step_duration, T_dl, t_start, t_final)


@dataclass(frozen=True)
class WalkConfig:
    """Settings of :func:`walk`.

    Attributes:
        h: CoM height of the cart-table model [m], used in the preview gains *and* as the IK's
            CoM height target (default: the model's 0.81 m).
        T, R1, R2, N: preview sample time and Eq. (7)-(8) weights / horizon (paper values).
        gen_period: online generation cycle [s] (paper 0.02), a multiple of T.
        regenerate: online regeneration (True) or one offline generation (False).
        estimator: 'kinematic' (commanded joints + IMU attitude + foot odometry, Sec. IV) or
            'truth' (MuJoCo's CoM).
        estimator_gain: kappa in [0, 1], the share of the measured deviation (c_est - c_cmd,
            low-passed with ``vel_tau``) that enters the generation's initial state. Default 0:
            regeneration from the *commanded* state (see docs/wholebody.md: kappa = 0.3 and 1
            fell, the measured deviation is dominated by the servo-compliance sway).
        acceleration_estimate: 'zmp' (Eq. 1 with the measured ZMP; fell at t = 5.2 s in the
            4-step walk) or 'generated' (default).
        zmp_feedback, zmp_feedback_leak, zmp_feedback_max: ZMP feedback on the CoM target,
            d(dc)/dt = K (p_meas - p_gen) - dc / T_leak, |dc| <= max (K 1/s, T_leak s, max m).
        vel_tau, zmp_tau: low-pass time constants of the velocity correction and of the measured
            ZMP used by the estimate [s].
        calibration: standing time before the plan starts, used to calibrate the estimator [s].
        swing_height: apex of the swing foot [m].
        swing_limits: horizontal swing velocity / acceleration limits (redesign, Sec. VI).
        landing_area: landing area of the adjusted footsteps (neutral lateral = the model's 0.19 m).
        settle_time: simulated time after the plan's end [s].
        ik_iterations: PlaCo QP iterations per 1 ms.
        swing_hard: swing foot as a hard IK task.
        log_every: log every this many ms.
    """

    h: float = 0.81
    T: float = 0.01
    R1: float = 1e6
    R2: float = 1.0
    N: int = 160
    gen_period: float = 0.02
    regenerate: bool = True
    estimator: str = "kinematic"
    acceleration_estimate: str = "generated"
    vel_tau: float = 0.02
    zmp_tau: float = 0.01
    calibration: float = 0.2
    swing_height: float = 0.04
    swing_limits: SwingLimits | None = None
    landing_area: LandingArea = field(default_factory=lambda: LandingArea(lateral_min=MODEL_STEP_WIDTH))
    settle_time: float = 1.0
    ik_iterations: int = 1
    swing_hard: bool = True
    log_every: int = 1
    estimator_gain: float = 0.0
    zmp_feedback: float = 4.0
    zmp_feedback_leak: float = 0.1
    zmp_feedback_max: float = 0.03

    def __post_init__(self) -> None:
        positive("h", self.h)
        positive("T", self.T)
        positive("gen_period", self.gen_period)
        r = self.gen_period / self.T
        if abs(r - round(r)) > 1e-9:
            raise ValueError(f"gen_period must be a positive multiple of T = {self.T}, got {self.gen_period}")
        if self.estimator not in ("kinematic", "truth"):
            raise ValueError(f"estimator must be 'kinematic' or 'truth', got {self.estimator!r}")
        if self.acceleration_estimate not in ("zmp", "generated"):
            raise ValueError(f"acceleration_estimate must be 'zmp' or 'generated', got {self.acceleration_estimate!r}")
        positive("vel_tau", self.vel_tau)
        positive("zmp_tau", self.zmp_tau)
        nonnegative("calibration", self.calibration)
        positive("swing_height", self.swing_height)
        if self.swing_height > 0.2:
            raise ValueError(f"swing_height must be in (0, 0.2] m, got {self.swing_height}")
        nonnegative("settle_time", self.settle_time)
        integer_in("ik_iterations", self.ik_iterations, 1, 20)
        integer_in("log_every", self.log_every, 1, 1000)
        if not 0.0 <= self.estimator_gain <= 1.0:
            raise ValueError(f"estimator_gain must be in [0, 1], got {self.estimator_gain!r}")
        nonnegative("zmp_feedback", self.zmp_feedback)
        positive("zmp_feedback_leak", self.zmp_feedback_leak)
        positive("zmp_feedback_max", self.zmp_feedback_max)

    def loop_config(self) -> LoopConfig:
        """The online loop's settings that its generation cycle reads."""
        lim = self.swing_limits if self.swing_limits is not None else SwingLimits(height=self.swing_height)
        return LoopConfig(T=self.T, R1=self.R1, R2=self.R2, N=self.N, gen_period=self.gen_period,
                          regenerate=self.regenerate, swing_limits=lim, landing_area=self.landing_area,
                          sole=Sole())


@dataclass
class WalkResult:
    """Time series (every ``log_every`` ms, walking-loop time t = 0 at the plan's t0) and outcome.

    Attributes:
        status: 'ok' (walked the plan and stands at the end) or 'fallen'.
        reason: why not 'ok'.
        t: (K,) times [s].
        zmp_designed, zmp_generated, zmp_measured: (K, 2) the paper's three ZMP signals, world
            frame [m] (measured: F/T, NaN when both feet are unloaded).
        com_target: (K, 3) IK CoM target; com_estimated: (K, 2) the state estimate;
            com_true: (K, 3) MuJoCo's CoM.
        feet_target, feet_actual: (K, 2, 3) sole positions (right, left), IK target and MuJoCo.
        support_margin: (K,) signed distance of the measured ZMP to the contact support polygon
            [m] (positive inside; NaN without contacts).
        single_support: (K,) bool, the plan is in a single-support phase.
        cycles: the online generation records (adjuster decisions).
        faults: adjuster faults (t, message).
        plan_initial, plan_final: the plan before / after the adjustments.
        adjuster: adjuster name ('offline' without regeneration).
        wall_time: wall-clock time of the run [s]; cycle_times: per generation cycle [s];
        ik_time: total wall time in the IK [s]; sim_time: simulated time of the loop [s].
    """

    status: str
    reason: str
    t: np.ndarray
    zmp_designed: np.ndarray
    zmp_generated: np.ndarray
    zmp_measured: np.ndarray
    com_target: np.ndarray
    com_estimated: np.ndarray
    com_true: np.ndarray
    feet_target: np.ndarray
    feet_actual: np.ndarray
    support_margin: np.ndarray
    single_support: np.ndarray
    cycles: list[CycleRecord]
    faults: list[tuple[float, str]]
    plan_initial: FootstepPlan
    plan_final: FootstepPlan
    adjuster: str
    wall_time: float
    cycle_times: np.ndarray
    ik_time: float
    sim_time: float

    @property
    def fallen(self) -> bool:
        return self.status != "ok"

    def walking_mask(self) -> np.ndarray:
        """Samples from the first lift-off to the last touchdown of the *initial* plan."""
        p = self.plan_initial
        swings = [n for n in range(p.n_steps) if not p.is_double_support_step(n)]
        if not swings:
            return np.zeros_like(self.t, dtype=bool)
        a = p.single_support_interval(swings[0])[0]
        b = self.plan_final.single_support_interval(swings[-1])[1]
        return (self.t >= a) & (self.t <= b)

    def zmp_error(self, mask: np.ndarray | None = None) -> dict[str, float]:
        """|measured - generated| ZMP [m] (median, p95, max) over ``mask`` (default: walking)."""
        m = self.walking_mask() if mask is None else mask
        e = np.linalg.norm(self.zmp_measured - self.zmp_generated, axis=1)[m]
        e = e[np.isfinite(e)]
        if e.size == 0:
            return {"median": math.nan, "p95": math.nan, "max": math.nan, "n": 0}
        return {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)), "max": float(e.max()),
                "n": int(e.size)}

    def inside_fraction(self, margin: float = 0.0, mask: np.ndarray | None = None) -> float:
        """Fraction of samples (default: walking) with the measured ZMP inside the contact
        support polygon by at least ``margin`` [m]."""
        m = self.walking_mask() if mask is None else mask
        s = self.support_margin[m]
        s = s[np.isfinite(s)]
        return float(np.mean(s >= margin)) if s.size else math.nan

    def strategies_used(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self.cycles:
            out[c.strategy] = out.get(c.strategy, 0) + 1
        return out

    def summary(self) -> dict[str, Any]:
        err = self.zmp_error()
        fs = self.plan_final.footsteps[:, :2] - self.plan_initial.footsteps[:, :2] if (
            self.plan_final.n_steps == self.plan_initial.n_steps) else np.zeros((1, 2))
        return {
            "status": self.status,
            "reason": self.reason,
            "adjuster": self.adjuster,
            "sim_time_s": self.sim_time,
            "wall_time_s": self.wall_time,
            "real_time_factor": self.sim_time / self.wall_time if self.wall_time > 0 else math.nan,
            "zmp_error_measured_vs_generated_m": err,
            "zmp_inside_support_fraction": self.inside_fraction(),
            "zmp_inside_support_fraction_10mm": self.inside_fraction(0.01),
            "strategies": self.strategies_used(),
            "faults": len(self.faults),
            "total_extension_s": float(np.sum(self.plan_final.durations) - np.sum(self.plan_initial.durations)),
            "max_footstep_change_m": float(np.max(np.linalg.norm(fs, axis=1))),
            "cycle_time_median_ms": float(np.median(self.cycle_times) * 1e3) if self.cycle_times.size else math.nan,
            "ik_time_per_ms_step_ms": self.ik_time / max(1, round(self.sim_time / 0.001)) * 1e3,
        }


def _feet_at(plan: FootstepPlan, n: int, t: float, swings: dict[int, SwingTrajectory], limits: SwingLimits,
             swing_height: float) -> tuple[dict[str, np.ndarray], dict[str, float], str | None]:
    """Sole targets (x, y, z), headings by side, and the stance side (None in double support)."""
    stance_side = plan.sides[n]
    other = "left" if stance_side == "right" else "right"
    st = plan.footsteps[n]
    pos = {stance_side: np.array([st[0], st[1], 0.0])}
    yaw = {stance_side: float(st[2])}
    start, end = plan.swing_foot(n)
    sw = swing_for_step(plan, n, swings, limits)
    if sw is None:
        pos[other] = np.array([start[0], start[1], 0.0])
        yaw[other] = float(start[2])
        return pos, yaw, None
    xy, _, _ = sw.state(t)
    a, b = sw.t_liftoff, sw.t_touchdown
    s = 0.0 if t <= a else 1.0 if t >= b else (t - a) / (b - a)
    z = swing_height * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
    pos[other] = np.array([xy[0], xy[1], z])
    yaw[other] = float(start[2] + (end[2] - start[2]) * (0.5 - 0.5 * math.cos(math.pi * s)))
    return pos, yaw, (stance_side if 0.0 < s < 1.0 else None)


def walk(
    plan: FootstepPlan | None = None,
    adjuster: Any = "all",
    *,
    config: WalkConfig | None = None,
    pushes: tuple = (),
    terrain: Any = None,
    sim: Any = None,
    ik: Any = None,
) -> WalkResult:
    """Walk ``plan`` (default :func:`walk_plan`) with the MuJoCo HRP-2-class model (module docstring).

    Args:
        plan: footstep plan (copied); its times are on the 10 ms grid, t0 = 0 is the start.
        adjuster: name for :func:`zmpmpc.adjusters.get_adjuster` or an adjuster object (online only).
        config: settings (``WalkConfig(regenerate=False)`` = offline).
        pushes: :class:`zmpmpc.sim.Push` with ``start`` in walking-loop time (t = 0 at the plan's t0).
        terrain: a :class:`zmpmpc.sim.Terrain` (default flat).
        sim, ik: an existing ``Hrp2Sim`` / :class:`WholeBodyIK` to reuse (reset here).
    """
    from zmpmpc.sim import Hrp2Sim, Push, measured_zmp, polygon_margin, support_polygon
    from zmpmpc.wholebody.ik import WholeBodyIK, foot_transform

    wall0 = time.perf_counter()
    cfg = config if config is not None else WalkConfig()
    if not isinstance(cfg, WalkConfig):
        raise ValueError(f"config must be a WalkConfig, got {type(cfg).__name__}")
    plan = walk_plan() if plan is None else plan
    if not isinstance(plan, FootstepPlan):
        raise ValueError(f"plan must be a FootstepPlan, got {type(plan).__name__}")
    lcfg = cfg.loop_config()
    from zmpmpc.online.loop import validate_plan

    validate_plan(plan, lcfg)
    if cfg.regenerate:
        if isinstance(adjuster, str) or adjuster is None:
            from zmpmpc.adjusters import get_adjuster

            name = adjuster or "none"
            settings = {"landing_area": cfg.landing_area} if name in ("analytic", "all", "shift+duration", "shift+position") else {}
            adjuster = get_adjuster(name, **settings)
        if not callable(getattr(adjuster, "adjust", None)):
            raise ValueError(f"adjuster must have an adjust(context) method, got {adjuster!r}")
    from zmpmpc.adjusters.base import NoAdjustment

    plan0 = plan.copy()
    plan = plan.copy()
    gains = preview_gains(T=cfg.T, h=cfg.h, R1=cfg.R1, R2=cfg.R2, N=cfg.N, g=G)
    gen = PreviewGenerator(gains)
    N, h_g = gains.N, cfg.h / G

    if sim is None:
        sim = Hrp2Sim(terrain=terrain)
    else:
        sim.reset()
    for p in pushes:
        if not isinstance(p, Push):
            raise ValueError(f"pushes must be zmpmpc.sim.Push objects, got {type(p).__name__}")
    if ik is None:
        ik = WholeBodyIK(iterations=cfg.ik_iterations, swing_hard=cfg.swing_hard)
    dt = sim.dt
    if abs(dt - 0.001) > 1e-12:
        raise ValueError(f"the simulation must run at dt = 1 ms, got {dt}")
    gen_every = int(round(cfg.gen_period / dt))
    n_gen = int(round(cfg.gen_period / cfg.T))

    # IK model at half-sitting with its soles on the plan's initial feet (the sim's reset pose)
    T_waist = np.eye(4)
    T_waist[:3, :3] = sim.data.xmat[sim._trunk].reshape(3, 3)
    T_waist[:3, 3] = sim.data.xpos[sim._trunk]
    feet0, yaw0, _ = _feet_at(plan, 0, plan.t0, {}, lcfg.swing_limits, cfg.swing_height)
    ik.set_state(sim.targets, T_waist)
    c_h = np.array([*ik.p_world_com()[:2], cfg.h])
    Tl, Tr = foot_transform(feet0["left"], yaw0["left"]), foot_transform(feet0["right"], yaw0["right"])
    q_cmd = ik.solve(c_h, Tl, Tr, iterations=5)
    c0 = ik.p_world_com()[:2].copy()

    # -- estimator ------------------------------------------------------------------------------
    def raw_estimate() -> tuple[np.ndarray, np.ndarray | None]:
        """(CoM estimate before calibration, filtered-free measured ZMP)."""
        z = measured_zmp(sim)
        if cfg.estimator == "truth":
            c = sim.com()[:2]
        else:
            fzr, fzl = max(z.fz_right, 0.0), max(z.fz_left, 0.0)
            wr = 0.5 if fzr + fzl < 1.0 else fzr / (fzr + fzl)
            p_cmd = {"right": ik.robot.get_T_world_frame("right_foot")[:3, 3], "left": ik.robot.get_T_world_frame("left_foot")[:3, 3]}
            p_act = {f: sim.foot_pose(f)[0] for f in ("right", "left")}
            shift = wr * (p_act["right"] - p_cmd["right"]) + (1 - wr) * (p_act["left"] - p_cmd["left"])
            anchor = wr * p_cmd["right"] + (1 - wr) * p_cmd["left"]
            q = sim.imu().quat  # (w, x, y, z)
            R_meas = _quat_to_rot(q)
            R_cmd = ik.robot.get_T_world_frame("imu")[:3, :3]
            R_err = R_meas @ R_cmd.T
            c_cmd3 = ik.robot.com_world()
            c = (c_cmd3 + shift + (R_err - np.eye(3)) @ (c_cmd3 - anchor))[:2]
        return c, z.combined

    # calibration while standing at the commanded pose
    n_cal = int(round(cfg.calibration / dt))
    sim.set_targets(q_cmd)
    bias_c, bias_p = np.zeros(2), np.zeros(2)
    n_p = 0
    for _ in range(n_cal):
        sim.step()
        c, p = raw_estimate()
        bias_c += c - c0
        if p is not None:
            bias_p += p - c0
            n_p += 1
    if n_cal:
        bias_c /= n_cal
    if n_p:
        bias_p /= n_p
    t_cal = sim.time
    for p in pushes:
        sim.add_push(Push(p.magnitude, p.direction, p.duration, p.start + t_cal, p.body))

    est_c = c0.copy()
    est_dev_v = np.zeros(2)
    dev_prev = np.zeros(2)
    p_filt = c0.copy()
    kv = min(1.0, dt / cfg.vel_tau)
    kp = min(1.0, dt / cfg.zmp_tau)
    u_prev = np.zeros(2)
    d_com = np.zeros(2)
    dev_f = np.zeros(2)

    swings: dict[int, SwingTrajectory] = {}
    cycles: list[CycleRecord] = []
    faults: list[tuple[float, str]] = []
    reductions: list = []
    cycle_times: list[float] = []
    fallback = NoAdjustment()
    t_stop = plan.t_end + cfg.settle_time
    traj: Trajectory | None = None
    v_gen_now, a_gen_now = np.zeros(2), np.zeros(2)  # the pattern's velocity/acceleration now
    traj_t0 = plan.t0
    if not cfg.regenerate:
        n_total = int(math.ceil((t_stop - plan.t0) / cfg.T)) + 2
        st0 = CoMState.at_rest(c0)
        full_ref = plan.sample(plan.t0, n_total + N, cfg.T)
        traj = gen.generate(st0, full_ref, n_total)
        des_block = full_ref[: n_total + 1]

    K = int(math.floor((t_stop - plan.t0) / dt + 1e-9)) + 1
    L = (K + cfg.log_every - 1) // cfg.log_every
    logs = {k: np.full((L, 2), np.nan) for k in ("des", "gen", "meas", "est")}
    log_t = np.full(L, np.nan)
    log_ct = np.full((L, 3), np.nan)
    log_cr = np.full((L, 3), np.nan)
    log_ft = np.full((L, 2, 3), np.nan)
    log_fa = np.full((L, 2, 3), np.nan)
    log_m = np.full(L, np.nan)
    log_ss = np.zeros(L, dtype=bool)
    status, reason = "ok", ""
    ik_time = 0.0
    li = 0
    k_done = 0
    for k in range(K):
        t = plan.t0 + k * dt
        n = plan.step_index(t)
        # -- state estimate (every ms: filters) -------------------------------------------------
        c_raw, p_raw = raw_estimate()
        ik_com = ik.robot.com_world()[:2]
        dev = c_raw - bias_c - ik_com  # measured deviation of the robot from the commanded CoM
        dev_f += kv * (dev - dev_f)
        # the estimate in the pattern's coordinates (the stabiliser's offset d_com removed)
        c_now = ik_com - d_com + cfg.estimator_gain * dev_f
        if p_raw is not None:
            p_filt += kp * ((p_raw - bias_p) - p_filt)
        # -- generation cycle --------------------------------------------------------------------
        if cfg.regenerate and k % gen_every == 0:
            c_start = time.perf_counter()
            if traj is None:
                v_est, acc = np.zeros(2), np.zeros(2)
            else:
                v_est = v_gen_now + est_dev_v
                if cfg.acceleration_estimate == "zmp":
                    acc = (c_now - p_filt) / h_g
                else:
                    acc = a_gen_now
            state = CoMState(q=np.array([c_now, v_est, acc]), u_prev=u_prev.copy())
            rec, traj, p_ref = generation_cycle(plan, t, n, state, gains, gen, adjuster, fallback, lcfg, swings,
                                                faults, reductions, n_gen)
            n = plan.step_index(t)
            traj_t0 = t
            des_block = p_ref[: n_gen + 1]
            u_prev = traj.u[-1].copy()
            cycles.append(rec)
            cycle_times.append(time.perf_counter() - c_start)
        # -- pattern at t ------------------------------------------------------------------------
        tau_all = t - traj_t0
        i = min(int(math.floor(tau_all / cfg.T + 1e-9)), traj.u.shape[0] - 1)
        tau = tau_all - i * cfg.T
        cx, cy, vx, vy, pgx, pgy = interpolate_sample(traj.q[i], traj.u[i], tau, h_g)
        v_gen_now = np.array([vx, vy])
        a_gen_now = traj.q[i, 2] + tau * traj.u[i]
        f = tau / cfg.T
        pdes = (1 - f) * des_block[i] + f * des_block[i + 1]
        feet, yaw, stance = _feet_at(plan, n, t, swings, lcfg.swing_limits, cfg.swing_height)
        Tl, Tr = foot_transform(feet["left"], yaw["left"]), foot_transform(feet["right"], yaw["right"])
        # -- ZMP feedback on the CoM target (damps the servo-compliance sway) ---------------------
        if cfg.zmp_feedback > 0.0 and p_raw is not None:
            d_com += dt * (cfg.zmp_feedback * (p_raw - bias_p - np.array([pgx, pgy])) - d_com / cfg.zmp_feedback_leak)
            np.clip(d_com, -cfg.zmp_feedback_max, cfg.zmp_feedback_max, out=d_com)
        c_t = np.array([cx + d_com[0], cy + d_com[1], cfg.h])
        # -- velocity estimate: v_gen + d/dt (c_est - c_cmd), low-passed --------------------------
        if k > 0:
            est_dev_v += kv * (cfg.estimator_gain * (dev_f - dev_prev) / dt - est_dev_v)
        dev_prev = dev_f.copy()
        est_c = c_now
        # -- IK and servos -----------------------------------------------------------------------
        t_ik = time.perf_counter()
        ik.set_swing(stance)
        q_cmd = ik.solve(c_t, Tl, Tr)
        ik_time += time.perf_counter() - t_ik
        sim.set_targets(q_cmd)
        if k % cfg.log_every == 0:
            log_t[li] = t
            logs["des"][li] = pdes
            logs["gen"][li] = (pgx, pgy)
            logs["meas"][li] = p_raw if p_raw is not None else np.nan
            logs["est"][li] = est_c
            log_ct[li] = c_t
            log_cr[li] = sim.com()
            log_ft[li] = (feet["right"], feet["left"])
            log_fa[li] = (sim.foot_pose("right")[0], sim.foot_pose("left")[0])
            if p_raw is not None:
                hull = support_polygon(sim)
                log_m[li] = polygon_margin(p_raw, hull) if len(hull) >= 3 else np.nan
            a, b = plan.single_support_interval(n)
            log_ss[li] = (not plan.is_double_support_step(n)) and a <= t <= b
            li += 1
        sim.step()
        k_done = k + 1
        if k % 10 == 0 and sim.fallen():
            status, reason = "fallen", f"t = {t:.3f} s: waist below 0.45 m or tilted > 45 deg"
            break
    if status == "ok" and sim.fallen():
        status, reason = "fallen", "fallen at the end of the run"
    sl = slice(0, li)
    return WalkResult(
        status=status, reason=reason, t=log_t[sl], zmp_designed=logs["des"][sl], zmp_generated=logs["gen"][sl],
        zmp_measured=logs["meas"][sl], com_target=log_ct[sl], com_estimated=logs["est"][sl], com_true=log_cr[sl],
        feet_target=log_ft[sl], feet_actual=log_fa[sl], support_margin=log_m[sl], single_support=log_ss[sl],
        cycles=cycles, faults=faults, plan_initial=plan0, plan_final=plan,
        adjuster=("offline" if not cfg.regenerate else str(getattr(adjuster, "name", type(adjuster).__name__))),
        wall_time=time.perf_counter() - wall0, cycle_times=np.array(cycle_times), ik_time=ik_time,
        sim_time=k_done * dt,
    )


def _quat_to_rot(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z) (MuJoCo's order; PlaCo uses x, y, z, w)."""
    w, x, y, z = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
