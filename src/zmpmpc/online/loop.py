"""The LIPM plant as a plant adapter of the pattern controller, and :func:`run`.

The controller (:class:`~zmpmpc.online.controller.PatternController`) generates every 20 ms from
the *estimated* state; this module's :class:`LIPMAdapter` is the robot below it (Fig. 3):

* **Reactive feedback**, every 1 ms: the reference sample is tracked with the ZMP / CoM feedback of
  Kajita et al. (IROS 2010)

      p_d = p_gen + k1 (c_gen - c) + k2 (v_gen - v) + k3 (p_gen - p),

  whose gains place the closed-loop poles of the LIPM (+ ZMP lag) error dynamics
  (:func:`~zmpmpc.online.feedback.feedback_gains`; with h = 0.8 m, lag 0.04 s, poles -13, -3.5,
  -4 1/s this reproduces the published k1 = -1.414, k2 = -0.404, k3 = -0.18). With a ZMP lag tau the
  demand also carries the feedforward tau dp_gen/dt so that the lagged ZMP follows p_gen.
* **The plant**: :class:`~zmpmpc.online.plant.LIPMPlant` (ZMP saturated on the plan's support
  polygon, lag, noise, disturbances), and its **estimator**: the measurement itself without noise,
  else a complementary filter (LIPM prediction with the measured ZMP, blended with the
  measurements at rate dt / ``estimator_tau``).
* **Falls**: the capture point far outside the reachable support (checked every 5 ms), and at the
  end the capture point inside the final support polygon with |v| < 0.05 m/s after ``settle_time``.

The three ZMP signals of the paper are kept apart and logged at 1 ms: *designed*, *generated*,
*measured*; the demanded ZMP p_d and the saturation flag are logged too. Runs are deterministic for
a seed.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from zmpmpc._validate import finite_array, positive
from zmpmpc.adjusters.base import Adjuster
from zmpmpc.footsteps import FootstepPlan
from zmpmpc.generator import CoMState
from zmpmpc.online.closed_loop import RunResult, Status, closed_loop
from zmpmpc.online.config import ControllerConfig, RunConfig
from zmpmpc.online.controller import (
    MAX_DELTA_PER_CYCLE,
    CycleRecord,
    PatternController,
    ReferenceSample,
    StateEstimate,
    interpolate_sample,
    single_support_phase,
    swing_for_step,
    validate_plan,
)
from zmpmpc.online.feedback import feedback_gains
from zmpmpc.online.plant import Disturbance, LIPMPlant, PlantConfig

__all__ = [
    "LIPMAdapter", "LoopConfig", "RunResult", "Status", "CycleRecord", "run", "feedback_gains",
    "interpolate_sample", "single_support_phase", "swing_for_step", "validate_plan", "MAX_DELTA_PER_CYCLE",
]


@dataclass(frozen=True)
class LoopConfig(RunConfig):
    """Settings of a run on the LIPM plant: the controller's tree plus the LIPM 1 ms layer.

    Attributes:
        controller: pattern (T, h, g, R1, R2, N, gen_period, regenerate, acceleration_estimate),
            step limits (sole, landing area, swing limits, duration range) and cycle logging.
        feedback: enable the 1 ms ZMP / CoM feedback.
        feedback_poles: closed-loop poles of the feedback (None = Kajita 2010, see
            :func:`~zmpmpc.online.feedback.feedback_gains`).
        lag_feedforward: with a ZMP lag tau, demand p_gen + tau dp_gen/dt.
        estimator_tau: time constant of the complementary state estimator [s], used when the
            plant has sensor noise (without noise the estimate is the measurement).
        settle_time: the run continues this long after the plan's end [s]; the robot must end
            standing (capture point inside the final support polygon, within ``stand_tol``).
        stand_tol: tolerance of the final standing check [m].

    ``LoopConfig.of(regenerate=False, N=320, ...)`` builds one with any field of the tree set by name.
    """

    controller: ControllerConfig = field(default_factory=ControllerConfig)
    feedback: bool = True
    feedback_poles: tuple[float, ...] | None = None
    lag_feedforward: bool = True
    estimator_tau: float = 0.03
    settle_time: float = 1.5
    stand_tol: float = 0.005

    def __post_init__(self) -> None:
        if not isinstance(self.controller, ControllerConfig):
            raise ValueError(f"LoopConfig.controller must be a ControllerConfig, got {self.controller!r}")
        positive("settle_time", self.settle_time)
        positive("stand_tol", self.stand_tol)
        positive("estimator_tau", self.estimator_tau)



class LIPMAdapter:
    """The LIPM plant, its estimator and its 1 ms feedback behind the :class:`~zmpmpc.online.
    closed_loop.Plant` interface (module docstring)."""

    fall_every = 5

    def __init__(self, loop: LoopConfig, plant_config: PlantConfig, disturbances: Sequence[Disturbance] = (),
                 seed: int = 0, initial_com: np.ndarray | None = None) -> None:
        self.loop = loop
        self.pc = plant_config
        self.dt = plant_config.dt
        self.disturbances = tuple(disturbances)
        self.seed = seed
        self.initial_com = None if initial_com is None else finite_array("initial_com", initial_com, (2,))

    @property
    def time(self) -> float:
        return float(self.plant.t)

    def start(self, controller: PatternController, n_ticks: int) -> CoMState:
        pc, cfg = self.pc, self.loop
        plan = controller.plan
        self.controller = controller
        self.h_g = pc.h / pc.g
        self.omega = pc.omega
        p0 = plan.reference_zmp(np.array([plan.t0]))[0]
        c0 = p0.copy() if self.initial_com is None else self.initial_com.copy()
        self.plant = LIPMPlant(pc, com=c0, vel=np.zeros(2), zmp=p0, disturbances=self.disturbances,
                               seed=self.seed, t=plan.t0)
        self.k1, self.k2, self.k3 = (feedback_gains(pc.omega, pc.zmp_lag, cfg.feedback_poles)
                                     if cfg.feedback else (0.0, 0.0, 0.0))
        self.lag_ff = pc.zmp_lag if cfg.lag_feedforward else 0.0
        self.noisy = pc.noise_com > 0 or pc.noise_vel > 0 or pc.noise_zmp > 0
        self.kf = min(1.0, pc.dt / cfg.estimator_tau)
        self.est_c = c0.astype(float).copy()
        self.est_v = np.zeros(2)
        self.est_p = p0.copy()
        K = n_ticks
        self.log = {k: np.full((K, 2), np.nan) for k in ("com", "vel", "meas", "dem", "xi")}
        self.log_sat = np.zeros(K, dtype=bool)
        self._region = None
        state0 = CoMState(q=np.array([c0, [0.0, 0.0], [0.0, 0.0]]), u_prev=np.zeros(2))
        state0.q[2] = (c0 - p0) / self.h_g
        return state0

    def estimate(self) -> StateEstimate:
        return StateEstimate(com=self.est_c, vel=self.est_v, zmp=self.est_p)

    def apply(self, k: int, ref: ReferenceSample) -> None:
        """p_d = p_gen + tau dp_gen/dt + k1 (c_gen - c) + k2 (v_gen - v) + k3 (p_gen - p) from the estimate."""
        cx, cy = ref.com
        vx, vy = ref.vel
        pgx, pgy = ref.zmp_generated
        lag_ff = self.lag_ff
        if lag_ff:
            fx = lag_ff * ref.zmp_generated_rate[0]
            fy = lag_ff * ref.zmp_generated_rate[1]
        else:
            fx = fy = 0.0
        est_c, est_v, est_p = self.est_c, self.est_v, self.est_p
        k1, k2, k3 = self.k1, self.k2, self.k3
        mx, my = est_c
        self._pd = (pgx + fx + k1 * (cx - mx) + k2 * (vx - est_v[0]) + k3 * (pgx - est_p[0]),
                    pgy + fy + k1 * (cy - my) + k2 * (vy - est_v[1]) + k3 * (pgy - est_p[1]))
        sup, region, _phase = self.controller.support(ref.t, ref.step)
        self._support, self._region = sup, region
        self.log["com"][k] = self.plant._xs
        self.log["vel"][k] = self.plant._vs

    def step(self, k: int) -> None:
        plant, dt, w = self.plant, self.dt, self.omega
        plant.step(self._pd, self._support)
        self.log["dem"][k] = self._pd
        self.log_sat[k] = plant.saturated
        meas = plant.measure()
        self.log["meas"][k] = meas.zmp
        self.log["xi"][k] = (plant._xs[0] + plant._vs[0] / w, plant._xs[1] + plant._vs[1] / w)
        if self.noisy:
            # predict with the LIPM and the measured ZMP, blend with the measurements
            est_c, est_v, est_p = self.est_c, self.est_v, self.est_p
            for ax in range(2):
                acc = w * w * (est_c[ax] - est_p[ax])
                est_c[ax] += dt * est_v[ax] + 0.5 * dt * dt * acc
                est_v[ax] += dt * acc
            kf = self.kf
            est_c += kf * (meas.com - est_c)
            est_v += kf * (meas.vel - est_v)
            est_p += kf * (meas.zmp - est_p)
        else:
            self.est_c = meas.com
            self.est_v = meas.vel
            self.est_p = meas.zmp

    def fall_reason(self, k: int, ref: ReferenceSample) -> str | None:
        stance = self.controller.plan.footsteps[ref.step]
        why = self.plant.fallen(self._region, (float(stance[0]), float(stance[1])))
        return None if why is None else f"t = {self.plant.t:.3f} s: {why}"

    def end_reason(self) -> str | None:
        """The capture point inside the final support polygon and |v| <= 0.05 m/s."""
        plan = self.controller.plan
        sup, _, _ = self.controller.support(self.plant.t, plan.n_steps - 1)
        xi = self.plant.capture_point
        d = sup.distance(float(xi[0]), float(xi[1]))
        v = float(np.hypot(*self.plant._vs))
        if d > self.loop.stand_tol or v > 0.05:
            return (f"did not end standing: capture point {d:.3f} m outside the final support polygon, "
                    f"|v| = {v:.3f} m/s after {self.loop.settle_time} s of settling")
        return None

    def signals(self, n: int) -> dict[str, np.ndarray]:
        self.plant.sync_arrays()
        sl = slice(0, n)
        return {"com": self.log["com"][sl], "vel": self.log["vel"][sl], "zmp_measured": self.log["meas"][sl],
                "zmp_demanded": self.log["dem"][sl], "capture_point": self.log["xi"][sl],
                "saturated": self.log_sat[sl]}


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
    """Walk ``plan`` on the LIPM plant with the pattern controller (module docstring).

    Args:
        plan: the designed footstep plan (copied; never modified).
        adjuster: an :class:`~zmpmpc.adjusters.base.Adjuster`, a name for
            :func:`zmpmpc.adjusters.get_adjuster`, or None (= "none"). Ignored in offline mode.
        plant_config: plant settings (its h and g must equal the pattern's).
        disturbances: CoM shifts, velocity changes, forces.
        loop: loop settings (``LoopConfig.of(regenerate=False)`` = offline).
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
    pat = cfg.pattern
    if pc.h != pat.h or pc.g != pat.g:
        raise ValueError(f"plant_config h = {pc.h}, g = {pc.g} must equal the pattern's h = {pat.h}, g = {pat.g} "
                         "(set both, e.g. LoopConfig.of(h=...))")
    controller = PatternController(plan, adjuster, cfg.controller)
    adapter = LIPMAdapter(cfg, pc, disturbances, seed, initial_com)
    return closed_loop(controller, adapter, plan.t_end + cfg.settle_time, "lipm", wall0=wall0)
