"""The MuJoCo HRP-2-class model as a plant adapter of the pattern controller, and :func:`walk`.

Below the controller (:class:`~zmpmpc.control.controller.PatternController`, generation every
20 ms), :class:`Hrp2Adapter` is the robot at 1 ms (Fig. 3):

1. **Estimator** (``estimator=``): ``'measured'`` = :class:`~zmpmpc.plants.hrp2.estimator.
   StateEstimator` (measured joint angles, chest IMU attitude, F/T contacts, stance-foot anchor,
   LIPM Kalman filter: the actual CoM as the robot knows it, Sec. IV; handed on in the plan's
   frame anchored at the supporting feet, ``WalkConfig.estimate_frame``); ``'commanded'`` = the CoM
   of the IK model at the *commanded* joint angles, corrected by the feet's measured positions and
   the IMU's attitude error, of which only the share ``estimator_gain`` of the low-passed deviation
   enters (kappa = 0: regeneration from the commanded state); ``'truth'`` =
   :class:`~zmpmpc.plants.hrp2.truth.TruthEstimator`, MuJoCo's CoM, velocity, soles and ZMP, handed on
   like the measured estimate (in the plan's frame anchored at the supporting feet): the perfect
   estimate, to split the estimator's share of a result from the loop's.
2. **Stabiliser** (``stabilizer=``): a :class:`~zmpmpc.plants.hrp2.stabilizer.Stabilizer` (DCM / ZMP
   feedback p_d, its distribution onto the feet, ankle damping and foot force difference control
   that modify the sole targets), or ``None`` with the ZMP feedback on the CoM target
   d(dc)/dt = K (p_meas - p_gen) - dc / T_leak.
3. **Whole-body IK** in PlaCo (:class:`~zmpmpc.plants.hrp2.ik.WholeBodyIK`): CoM at (x, y, h), trunk
   upright, soles at the (stabilised) targets from :meth:`PatternController.feet` (at the measured
   ground height, ``ground_adaptation``; the swing sole with its landing correction,
   ``swing_feedback``) -> 30 joint angles -> MuJoCo position servos. An IK failure keeps the
   previous joint targets for that tick (counted in ``signals['ik_failed']``), never stops the loop.
4. **Falls**: waist below 0.45 m or tilted > 45 deg (every 10 ms); at the end also the capture
   point inside the final support polygon (within ``stand_tol``).

Walking-loop time is the plan's time (t0 = 0); the simulation first stands ``calibration`` s at
the initial pose (servo sag settles; the ``commanded`` estimator calibrates its offsets) and
pushes are scheduled in walking-loop time.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from zmpmpc._validate import integer_in, nonnegative, positive
from zmpmpc.footsteps import FootstepPlan, plan_from_body_path
from zmpmpc.generator import CoMState
from zmpmpc.control.closed_loop import PlantSetup, RunResult, SampleNeeds, closed_loop
from zmpmpc.control.config import ControllerConfig, PatternConfig, RunConfig
from zmpmpc.control.controller import PatternController, ReferenceSample, StateEstimate
from zmpmpc.plants.hrp2.limits import hrp2_limits, hrp2_mass, hrp2_stance_width
from zmpmpc.plants.hrp2.reactive import ComAdmittance, ReactiveLayer, Sensors
from zmpmpc.plants.hrp2.sole_targets import GroundHeights, SwingFeedback
from zmpmpc.plants.hrp2.stabilizer import StabilizerInput

#: Lateral distance of the soles of the half-sitting model [m] (hrp2_params: 2 (0.060 + 0.035)).
MODEL_STEP_WIDTH = round(hrp2_stance_width(), 12)
#: Total mass of the model [kg] (hrp2_params).
MODEL_MASS = hrp2_mass()
#: CoM height of the cart-table model on the robot: the model's half-sitting CoM height [m].
MODEL_COM_HEIGHT = 0.81
#: ZMP lag T_p of the model, demanded -> F/T ZMP with the torque loops closed, sagittal fit [s] (docs/stabilizer.md)
MODEL_ZMP_LAG = 0.037
#: the stabiliser per foot bush (docs/wholebody.md, the foot bush): with the rigid model's tuning
#: (ankle damping D = 100, force difference D_z = 3500) the demanded -> F/T ZMP lag of the bushed plant
#: is 0.166 s (x) / 0.128 s (y) for the compliant bush and 0.086 s (x) / 0.016 s (y) for the stiff one,
#: against the rigid model's 0.037 / 0.009 s. The poles (-13, -4, -omega) are placed for the lag
#: re-identified on that plant (sagittal fit, ``fit_first_order_lag``); for the compliant bush D is
#: halved first (the bush in series with the ankle servo slows the torque loop, time constant about
#: D / k), which brings its lag to 0.080 s (x). Chosen on the flat gaits (docs/wholebody.md).
FOOT_STABILIZERS: dict[str, dict[str, Any]] = {
    "stiff": {"zmp_lag": 0.086},
    "compliant": {"zmp_lag": 0.080, "ankle_damping": (50.0, 50.0)},
}
ESTIMATORS = ("measured", "commanded", "truth")
ESTIMATE_FRAMES = ("support", "world")
SWING_FEEDBACK_ERRORS = ("measured", "commanded_leg", "motion", "feedforward")
SWING_FEEDBACK_AXES = ("heading", "both")
SWING_LANDING_HEIGHTS = ("plan", "liftoff")
TRACKING_REFERENCES = ("pattern", "dcm", "all", "com", "com_dcm")


def walk_plan(n_steps: int = 4, step_length: float = 0.2, step_duration: float = 0.8, T_dl: float = 0.1,
              step_width: float = MODEL_STEP_WIDTH, t_start: float = 1.0, t_final: float = 1.0,
              first_swing: str = "right") -> FootstepPlan:
    """Forward walking for the MuJoCo model: ``n_steps`` moves of ``step_length`` [m] (plus the
    closing step), standing steps of ``t_start`` / ``t_final`` s at both ends."""
    n_steps = integer_in("n_steps", n_steps, 1)
    x = step_length * np.arange(n_steps + 1)
    body = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    return plan_from_body_path(body, first_swing, step_width, step_duration, T_dl, t_start, t_final)


def _default_stabilizer() -> Any:
    from zmpmpc.plants.hrp2.stabilizer import StabilizerConfig

    return StabilizerConfig(zmp_lag=MODEL_ZMP_LAG)


def _robot_controller_config() -> ControllerConfig:
    return ControllerConfig(pattern=PatternConfig(h=MODEL_COM_HEIGHT, acceleration_estimate="generated"),
                            limits=hrp2_limits())


@dataclass(frozen=True)
class WalkConfig(RunConfig):
    """Settings of a walk of the MuJoCo HRP-2: the controller's tree plus the robot's 1 ms layer.

    Attributes:
        controller: pattern (h = the model's 0.81 m), step limits (the model's sole, landing area
            with the model's 0.19 m neutral width, swing height 0.04 m).
        estimator: 'measured' (default: regeneration from the estimated actual state, Sec. IV),
            'commanded' or 'truth' (module docstring). 'truth' runs every part that 'measured'
            runs (support frame, ground adaptation, landing correction) on MuJoCo's state.
        estimator_gain: kappa in [0, 1] of the 'commanded' estimator.
        vel_tau, zmp_tau: low-pass time constants of the 'commanded' estimator [s].
        calibration: standing time before the plan starts [s].
        stabilizer: a :class:`~zmpmpc.plants.hrp2.stabilizer.StabilizerConfig` (default: Kajita's
            poles placed for :data:`MODEL_ZMP_LAG`), or None (p_d = p_gen). The demanded ZMP p_d is
            realised through the CoM target, d(dc)/dt = K (p_meas - p_d) - dc / T_leak, |dc| <= max
            (``zmp_feedback`` K [1/s], ``zmp_feedback_leak`` T_leak [s], ``zmp_feedback_max`` [m];
            K = 0 switches it off), and by the stabiliser's sole corrections.
        settle_time: simulated time after the plan's end [s]; stand_tol: final capture-point check [m].
        ik_iterations: PlaCo QP iterations per 1 ms; swing_hard: swing foot as a hard IK task.
        contact_log_every: log the measured ZMP's margin inside the contact polygon every this
            many ms (0 = never; the push tables do not need it).
        stabilizer_feet: apply the stabiliser's sole corrections (ankle damping, force difference).
        estimate_frame: frame of the 'measured' estimate handed to the pattern and the stabiliser.
            ``'support'`` (default): the plan's frame, anchored at the supporting feet: the estimated
            CoM and ZMP are shifted by delta = sum_f w_f (p_plan,f - p_est,f) over the feet in
            contact (w_f = f_z,f / sum f_z, horizontal), so that they keep their position *relative
            to the real support* while the references (footsteps, soles, support polygon) are the
            plan's; the velocity is not changed (the shift is a relabelling, not a motion).
            ``'world'``: the estimator's leg-odometry world frame (the real feet land off the plan,
            so it drifts away from the plan's frame step by step: 4 cm after 8 steps of 0.2 m).
        ground_adaptation: with the 'measured' estimator, the sole targets take the ground height the
            robot measured (the terrain is unknown to the plan, whose ground is z = 0): the standing
            soles start at their measured heights; a foot in contact (F/T) that the plan does not
            swing, or that touches down early while descending, has its target height moved to its
            anchor's height (first order, ``ground_tau``; an early touchdown first raises the target
            to the anchor at once, so the servo stops pressing the sole into the ground, and for the
            rest of that swing the target never goes below the highest surface it touched, even
            when the contact chatters on a tile's edge); a swing
            starts at the height it lifted off from and lands at the height of
            ``swing_landing_height``, z = z_bump(s) + (1 - s) z_liftoff + s z_land.
            The CoM target is h above the supporting ground (the f_z-weighted mean height of the
            feet in contact, low-passed with 0.1 s). Without it a sole resting on a 14 mm tile is
            commanded 14 mm into it.
        ground_tau: time constant of that height adaptation [s].
        swing_landing_height: z_land of a swing with ``ground_adaptation``: ``'liftoff'`` (default)
            z_land = z_liftoff, the ground is assumed to continue at the height the sole left (the
            robot has no terrain map; a sole that meets a higher tile touches down early, handled
            as above; a lower floor is not searched for: the target stays at z_liftoff until the
            sole touches); ``'plan'``: z_land = 0, the plan's ground. Why (docs/wholebody.md,
            "Why the walk's defaults").
        swing_feedback: with the 'measured' estimator, the swing sole's IK target is corrected
            along its heading u by the integral of its measured error, c' = u . (x_plan - x_meas) / tau,
            |c| <= 2 cm, x_meas its estimated position in the support-anchored frame; c is held in
            single support and returns to 0 in dual support (0.1 s): it takes out the servos'
            static sag (the body stands 0.35 deg backward of the IK model, about 5 mm of landing
            error per swing relative to the stance foot). Along u only: laterally the error is the
            swing's tracking lag (docs/wholebody.md, "Why the walk's defaults").
            ``swing_feedback_tau`` = tau [s].
        swing_feedback_error: what x_meas is in that integral (docs/wholebody.md, Landings: each
            variant on fig15, the demo, edge14/edge28 and the push cells). ``'measured'`` (default):
            x_kin, the sole from the measured joints; forward, it carries the swing's tracking lag
            (about v T along u), which the integral collects on every swing. ``'motion'``:
            x_kin + ((x_pred - x_kin) . m) m, the lag along the
            swing's direction of motion m (start -> target; none removed below 1 cm of travel)
            taken out, with x_pred the sole from the *commanded* joints of its leg on the measured
            base (:meth:`~zmpmpc.plants.hrp2.estimator.StateEstimator.sole_position_commanded`: the
            real base's lean and the stance leg's sag, not the swing leg's lag). ``'commanded_leg'``:
            x_pred in every direction. ``'feedforward'``: no integral of the sole error; c follows
            -u . b with first-order lag tau, b = (x_pred + delta) - x_ik the real base's offset at
            the sole (x_ik the IK model's sole at the same commanded joints: neither the swing's lag
            nor the IK's residual enters).
        swing_feedback_axes: ``'heading'`` (default, the correction along u) or ``'both'`` (x and y).
        state_blend: share b in [0, 1] of the measured error that enters the generation's initial
            state, q(k_s) = q_ref + b (q_est - q_ref) for the CoM position and velocity (q_ref the
            current pattern at k_s T): 1 = the paper's regeneration from the estimated actual state
            (default), 0 = from the reference (the stabiliser alone sees the error).
        foot: the foot preset of the simulated robot (``zmpmpc.plants.hrp2.model.hrp2_params.FOOT_PRESETS``):
            ``'rigid'`` (default, the committed model), ``'stiff'`` (JSK's bush), ``'compliant'`` (the
            HRP-2 bush of LAAS's estimator); docs/model.md.
        contact: the sole-ground contact preset (``CONTACT_PRESETS``): ``'rigid'`` (default),
            ``'rubber'`` (a rubber sole pad, about 1 mm of give), ``'carpet'`` (carpet tiles, about 3 mm).
        bush_aware: the loop knows the foot bush (``foot`` not rigid): the 'measured' estimator models
            its deflection from the F/T wrenches (``EstimatorConfig.foot_stiffness``) and the default
            stabiliser is replaced by the foot's re-tuned one (:data:`FOOT_STABILIZERS`; a stabiliser
            given explicitly is kept). False: the rigid loop on the bushed robot (the issue's probe).
        tracking_reference: what the 1 ms layer takes from the *un-reset reference pattern*
            (:meth:`~zmpmpc.control.controller.PatternController.keep_reference`: the preview law run
            every cycle from its own state on the same edited window, the offline pattern when the
            plan is not edited) instead of the pattern regenerated from the estimate (online only).
            ``'pattern'``: nothing (the loop regenerated every 20 ms is all the 1 ms layer sees).
            ``'com'`` (default, with the ramped ``reference_deadband``): the IK's CoM target (the
            position-controlled body is pulled towards the unpushed motion, as offline, while the
            stabiliser tracks the regenerated p_gen); ``'dcm'``: the stabiliser's c_ref, v_ref (its
            DCM error); ``'com_dcm'``: both; ``'all'``: c_ref, v_ref, p_ref and the CoM target
            (the push table's measurements of each: docs/wholebody.md, "Regeneration that adds to
            the stabiliser").
        reference_rebase: with a ``tracking_reference`` other than ``'pattern'``, the reference
            pattern starts from the estimate in a cycle whose adjuster edited the plan (the strategy
            has put the error into the plan).
        reference_leak: lambda in [0, 1]: every cycle the reference pattern's start state is pulled
            towards the estimate, q_r <- q_r + lambda (q_est - q_r) (position, velocity; 0 = never).
        reference_deadband: D [m] (default 0.02): the IK's CoM target takes of e = c_ref - c_gen (the
            un-reset reference's CoM minus the regenerated one, per axis) only what lies beyond D
            (:func:`reference_com_target`): the position-controlled body lags its pattern unpushed (up to
            12.5 mm on the push table's gait, 25 mm on the 8-step gaits), a lag the regenerated pattern
            restarts from every cycle and the reference does not; pulling on it overshoots where the
            support cannot follow (fig13). 0: all of e.
        reference_ramp: (default True) with D > 0 the target takes e s(|e|), s = clip(|e| / D - 1, 0, 1)
            (nothing up to D, all of e from 2 D); False: sign(e) max(0, |e| - D).
        reference_velocity_gate: V0 [m/s] (default 0.08; 0 = off, the loop of sessions 3-4): the ramp's
            weight becomes max(s(|e|), clip(|e_v| / V0 - 1, 0, 1)) with e_v = v_ref - v_gen, so that a fast
            deviation (a push: |e_v| 0.25-0.29 m/s in its first half second) is pulled back from its first
            millimetres while the unpushed lag (|e_v| <= 0.06-0.085 m/s, but for fig13's step-off) stays
            below the gate (:func:`reference_com_target`). Defined on the ramp: with
            ``reference_ramp=False`` it must be 0; with D = 0 it has no effect (all of e is taken).
            V0 = 0.05 / 0.08 / 0.12 measured on the push table and fig13 (docs/wholebody.md, "A velocity
            gate on the un-reset reference").
        sag_compensation: with the 'measured' estimator, command the IK's CoM that far from the
            pattern's that the *actual* CoM is where the pattern says: the offset c_est - c_cmd of
            the standing calibration (the servos sag under the load: 3.4 mm backward here).

    ``WalkConfig.of(regenerate=False, estimator='truth', ...)`` sets any field of the tree by name.
    """

    controller: ControllerConfig = field(default_factory=_robot_controller_config)
    estimator: str = "measured"
    estimator_gain: float = 0.0
    vel_tau: float = 0.02
    zmp_tau: float = 0.01
    calibration: float = 0.2
    stabilizer: Any = field(default_factory=_default_stabilizer)
    stabilizer_feet: bool = True
    estimate_frame: str = "support"
    ground_adaptation: bool = True
    ground_tau: float = 0.02
    swing_feedback: bool = True
    swing_feedback_tau: float = 0.05
    swing_feedback_error: str = "measured"
    swing_feedback_axes: str = "heading"
    swing_landing_height: str = "liftoff"
    state_blend: float = 1.0
    tracking_reference: str = "com"
    reference_rebase: bool = True
    reference_leak: float = 0.0
    reference_deadband: float = 0.02
    reference_ramp: bool = True
    reference_velocity_gate: float = 0.08
    sag_compensation: bool = False
    zmp_feedback: float = 4.0
    zmp_feedback_leak: float = 0.1
    zmp_feedback_max: float = 0.03
    settle_time: float = 1.0
    stand_tol: float = 0.03
    ik_iterations: int = 1
    swing_hard: bool = True
    contact_log_every: int = 10
    foot: str = "rigid"
    contact: str = "rigid"
    bush_aware: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.controller, ControllerConfig):
            raise ValueError(f"WalkConfig.controller must be a ControllerConfig, got {self.controller!r}")
        from zmpmpc.plants.hrp2.model.hrp2_params import CONTACT_PRESETS, FOOT_PRESETS

        if self.foot not in FOOT_PRESETS:
            raise ValueError(f"WalkConfig.foot must be one of {', '.join(FOOT_PRESETS)}, got {self.foot!r}")
        if self.contact not in CONTACT_PRESETS:
            raise ValueError(f"WalkConfig.contact must be one of {', '.join(CONTACT_PRESETS)}, got {self.contact!r}")
        if self.estimator not in ESTIMATORS:
            raise ValueError(f"estimator must be one of {ESTIMATORS}, got {self.estimator!r}")
        if not 0.0 <= self.estimator_gain <= 1.0:
            raise ValueError(f"estimator_gain must be in [0, 1], got {self.estimator_gain!r}")
        if self.estimate_frame not in ESTIMATE_FRAMES:
            raise ValueError(f"estimate_frame must be one of {ESTIMATE_FRAMES}, got {self.estimate_frame!r}")
        positive("vel_tau", self.vel_tau)
        positive("ground_tau", self.ground_tau)
        if not (isinstance(self.state_blend, (int, float)) and 0.0 <= self.state_blend <= 1.0):
            raise ValueError(f"state_blend must be in [0, 1], got {self.state_blend!r}")
        positive("swing_feedback_tau", self.swing_feedback_tau)
        if self.swing_feedback_error not in SWING_FEEDBACK_ERRORS:
            raise ValueError(f"swing_feedback_error must be one of {SWING_FEEDBACK_ERRORS}, "
                             f"got {self.swing_feedback_error!r}")
        if self.swing_landing_height not in SWING_LANDING_HEIGHTS:
            raise ValueError(f"swing_landing_height must be one of {SWING_LANDING_HEIGHTS}, "
                             f"got {self.swing_landing_height!r}")
        if self.tracking_reference not in TRACKING_REFERENCES:
            raise ValueError(f"tracking_reference must be one of {TRACKING_REFERENCES}, "
                             f"got {self.tracking_reference!r}")
        if self.swing_feedback_axes not in SWING_FEEDBACK_AXES:
            raise ValueError(f"swing_feedback_axes must be one of {SWING_FEEDBACK_AXES}, "
                             f"got {self.swing_feedback_axes!r}")
        positive("zmp_tau", self.zmp_tau)
        nonnegative("calibration", self.calibration)
        nonnegative("reference_deadband", self.reference_deadband)
        nonnegative("reference_velocity_gate", self.reference_velocity_gate)
        if self.reference_velocity_gate > 0.0 and not self.reference_ramp and self.reference_deadband > 0.0:
            raise ValueError(f"reference_velocity_gate {self.reference_velocity_gate!r} is defined on the ramp: "
                             f"with reference_ramp=False set reference_velocity_gate = 0 (allowed: 0 here, > 0 "
                             f"with reference_ramp=True)")
        if self.controller.limits.swing_limits.height > 0.2:
            raise ValueError(f"swing height must be in (0, 0.2] m, got {self.controller.limits.swing_limits.height}")
        nonnegative("settle_time", self.settle_time)
        positive("stand_tol", self.stand_tol)
        integer_in("ik_iterations", self.ik_iterations, 1, 20)
        integer_in("contact_log_every", self.contact_log_every, 0, 1000)
        nonnegative("zmp_feedback", self.zmp_feedback)
        positive("zmp_feedback_leak", self.zmp_feedback_leak)
        positive("zmp_feedback_max", self.zmp_feedback_max)



class Hrp2Adapter:
    """The MuJoCo HRP-2 with estimator, stabiliser and PlaCo IK behind the
    :class:`~zmpmpc.control.closed_loop.Plant` interface (module docstring)."""

    fall_every = 10

    def __init__(self, config: WalkConfig, pushes: Sequence[Any] = (), terrain: Any = None, sim: Any = None,
                 ik: Any = None) -> None:
        from zmpmpc.plants.hrp2.sim import Hrp2Sim, Push
        from zmpmpc.plants.hrp2.ik import WholeBodyIK

        self.cfg = config
        for p in pushes:
            if not isinstance(p, Push):
                raise ValueError(f"pushes must be zmpmpc.plants.hrp2.sim.Push objects, got {type(p).__name__}")
        self.pushes = tuple(pushes)
        if sim is None:
            sim = Hrp2Sim(terrain=terrain, foot=config.foot, contact=config.contact)
        else:
            got = (getattr(sim, "foot", "rigid"), getattr(sim, "contact", "rigid"))
            if got != (config.foot, config.contact):
                raise ValueError(f"sim: built with foot={got[0]!r}, contact={got[1]!r}, but the config has "
                                 f"foot={config.foot!r}, contact={config.contact!r}")
            sim.reset()
        self.sim = sim
        self.ik = ik if ik is not None else WholeBodyIK(iterations=config.ik_iterations, swing_hard=config.swing_hard)
        self.dt = sim.dt
        if abs(self.dt - 0.001) > 1e-12:
            raise ValueError(f"the simulation must run at dt = 1 ms, got {self.dt}")
        self.omega = config.pattern.omega
        self.layer = ReactiveLayer(sim, self.ik)
        self._measured = False
        self.timings = {"physics": 0.0, "estimator": 0.0, "stabilizer": 0.0, "ik": 0.0, "logging": 0.0}
        #: ``sensor_fault(t, q, imu_quat, gyro, wrench_left, wrench_right)`` -> the same five, corrupted: the
        #: measured estimator's inputs after each physics step (fault injection; None = the sensors as they are)
        self.sensor_fault: Any = None

    # -------------------------------------------------------------------------- set-up
    @property
    def time(self) -> float:
        """Walking-loop time [s] (the plan's time base)."""
        return self.t0 + (self.sim.time - self.t_cal)

    def sample_needs(self, regenerates: bool) -> SampleNeeds:
        """The sole targets in every sample, the un-reset reference when tracked (``tracking_reference``,
        online only), and the sample at the cycle's start for :meth:`estimate` (``state_blend``)."""
        track = self.cfg.tracking_reference if regenerates else "pattern"
        return SampleNeeds(feet=True, reference=track != "pattern", reference_rebase=self.cfg.reference_rebase,
                           reference_leak=self.cfg.reference_leak, estimate_sample=True)

    def start(self, setup: PlantSetup, n_ticks: int) -> CoMState:
        """Calibrate standing at the commanded initial pose, build the 1 ms layer, schedule the pushes."""
        from zmpmpc.plants.hrp2.sim import Push

        cfg, sim = self.cfg, self.sim
        self.track = cfg.tracking_reference if setup.regenerates else "pattern"
        plan = setup.plan
        self.t0 = plan.t0
        self.h = cfg.pattern.h
        feet0 = setup.feet
        if feet0 is None:
            raise ValueError("the HRP-2 adapter needs the feet at t0 (PlantSetup.of(controller, feet=True))")
        self._measured = cfg.estimator in ("measured", "truth")  # a StateEstimator (truth: MuJoCo's values)
        self._init_sole_heights(feet0.position)
        q0 = self._initial_pose(feet0.position, feet0.yaw)
        self.layer = self._build_layer()
        self.layer.q_cmd = q0
        self.swing_fb = (SwingFeedback(self.layer, self.dt, cfg.swing_feedback_tau, cfg.swing_feedback_error,
                                       cfg.swing_feedback_axes) if cfg.swing_feedback and self._measured else None)
        self._calibrate(int(round(cfg.calibration / self.dt)))
        self.t_cal = sim.time
        for p in self.pushes:
            sim.add_push(Push(p.magnitude, p.direction, p.duration, p.start - self.t0 + self.t_cal, p.body))
        # estimator and filter state
        self.dev_f = np.zeros(2)
        self.dev_prev = np.zeros(2)
        self.est_dev_v = np.zeros(2)
        self.p_filt = self.c0.copy()
        self.kv = min(1.0, self.dt / cfg.vel_tau)
        self.kp = min(1.0, self.dt / cfg.zmp_tau)
        self.v_gen = np.zeros(2)
        self.delta = np.zeros(2)
        self.feet_ref = {f: np.array(feet0.position[f][:2], float) for f in ("left", "right")}
        self._init_logs(n_ticks)
        self._init_fast_paths()
        self._sense()
        return CoMState.at_rest(self.c0)

    def _init_sole_heights(self, position: dict) -> None:
        """Sole target heights (``WalkConfig.ground_adaptation``): the measured standing soles (the robot's
        kinematics at the start), added to ``position[f][2]`` in place; the CoM's ground is their mean."""
        cfg, sim = self.cfg, self.sim
        self.adapt = cfg.ground_adaptation and self._measured
        z0 = {f: float(sim_foot_T(sim, f)[2, 3]) if self.adapt else 0.0 for f in ("left", "right")}
        self.ground = GroundHeights(z0, self.dt, cfg.ground_tau, cfg.swing_landing_height == "liftoff")
        for f in ("left", "right"):
            position[f][2] += z0[f]

    def _initial_pose(self, position: dict, yaw: dict) -> np.ndarray:
        """The IK placed at MuJoCo's settled waist, then solved (5 iterations) for the CoM at height h above
        the ground and the initial soles; sends those joint angles to the servos and returns them."""
        from zmpmpc.plants.hrp2.ik import foot_transform

        sim, ik = self.sim, self.ik
        T_waist = np.eye(4)
        T_waist[:3, :3] = sim.data.xmat[sim.trunk_id].reshape(3, 3)
        T_waist[:3, 3] = sim.data.xpos[sim.trunk_id]
        ik.set_state(sim.targets, T_waist)
        c_h = np.array([*ik.p_world_com()[:2], self.h + self.ground.z_ground])
        Tl = foot_transform(position["left"], yaw["left"])
        Tr = foot_transform(position["right"], yaw["right"])
        q = ik.solve(c_h, Tl, Tr, iterations=5)
        self.c0 = ik.p_world_com()[:2].copy()
        sim.set_targets(q)
        return q

    def _build_layer(self) -> ReactiveLayer:
        """The 1 ms layer of this configuration: the estimator (``WalkConfig.estimator``; with the foot bush
        modelled when ``bush_aware``), the stabiliser (:func:`stabilizer_config`), the CoM admittance."""
        from zmpmpc.plants.hrp2.estimator import EstimatorConfig, StateEstimator
        from zmpmpc.plants.hrp2.model.hrp2_params import foot_bush
        from zmpmpc.plants.hrp2.stabilizer import Stabilizer

        cfg = self.cfg
        self._bush = foot_bush(cfg.foot) if cfg.bush_aware else None
        estimator: Any = None
        if cfg.estimator == "measured":
            bush = self._bush
            if bush is None:
                estimator = StateEstimator(EstimatorConfig(com_height=self.h, ft_zero_is_dropout=True))
            else:
                estimator = StateEstimator(EstimatorConfig(com_height=self.h, foot_stiffness=bush.stiffness,
                                                           foot_damping=bush.damping, ft_zero_is_dropout=True))
        elif cfg.estimator == "truth":
            from zmpmpc.plants.hrp2.truth import TruthEstimator

            estimator = TruthEstimator(self.sim, EstimatorConfig(com_height=self.h))
        stabilizer = None
        if cfg.stabilizer is not None:
            stabilizer = Stabilizer(stabilizer_config(cfg), omega=self.omega, mass=MODEL_MASS, dt=self.dt)
        admittance = ComAdmittance(cfg.zmp_feedback, cfg.zmp_feedback_leak, cfg.zmp_feedback_max, self.dt)
        return ReactiveLayer(self.sim, self.ik, estimator, stabilizer, admittance, cfg.stabilizer_feet)

    def _calibrate(self, n_cal: int) -> None:
        """Stand ``n_cal`` ms at the commanded pose (the servos settle): the measured estimator starts at the
        MuJoCo soles and the layer's sag offset is the mean c_est - c_cmd (``sag_compensation``); the
        'commanded' estimator's offsets ``bias_c``, ``bias_p`` are the mean errors of its raw CoM and ZMP."""
        cfg, sim, layer = self.cfg, self.sim, self.layer
        self.bias_c, self.bias_p = np.zeros(2), np.zeros(2)
        sag = np.zeros(2)
        est = layer.estimator
        if est is not None:
            if self._bush is None:
                est.reset(sim.q, sim_foot_T(sim, "left"), sim_foot_T(sim, "right"), sim.imu().quat)
            else:
                est.reset(sim.q, sim_foot_T(sim, "left"), sim_foot_T(sim, "right"), sim.imu().quat,
                          wrench_left=sim.ft("left"), wrench_right=sim.ft("right"))
        n_p = 0
        for _ in range(n_cal):
            sim.step()
            if est is not None:
                imu = sim.imu()
                e = est.update(q_meas=sim.q, imu_quat=imu.quat, gyro=imu.gyro, wrench_left=sim.ft("left"),
                               wrench_right=sim.ft("right"))
                sag += e.com[:2] - self.c0
                continue
            c, p = self._raw_commanded()
            self.bias_c += c - self.c0
            if p is not None:
                self.bias_p += p - self.c0
                n_p += 1
        if n_cal:
            self.bias_c /= n_cal
            sag /= n_cal
        if n_p:
            self.bias_p /= n_p
        if cfg.estimator != "commanded":
            self.bias_c[:], self.bias_p[:] = 0.0, 0.0
        if not (cfg.sag_compensation and est is not None):
            sag[:] = 0.0
        layer.sag = sag

    def _init_logs(self, n_ticks: int) -> None:
        """The log arrays of ``n_ticks`` ticks (NaN / False where nothing is logged)."""
        K = n_ticks
        self.log = {k: np.full((K, 2), np.nan) for k in ("com", "vel", "meas", "dem", "xi", "est", "delta")}
        self.log3 = {k: np.full((K, 3), np.nan) for k in ("com_target", "com_true")}
        self.log_feet = {k: np.full((K, 2, 3), np.nan) for k in ("feet_target", "feet_actual")}
        self.log_margin = np.full(K, np.nan)
        self.log_ss = np.zeros(K, dtype=bool)
        self.log_ikf = np.zeros(K, dtype=bool)
        # the 1 ms path appends its own values of tick k to ``_rows`` (one tuple: a list append is
        # cheaper than eight array-row writes) and writes MuJoCo's rows directly; signals() moves
        # the tuples into the arrays (the same floats) and fills ``com`` (= com_true x, y) and ``xi``
        # (= com + vel / omega, elementwise: the same floats as per tick)
        self._rows: list[tuple] = []
        self._NAN2 = (np.nan, np.nan)

    def _init_fast_paths(self) -> None:
        """What the 1 ms path reads without the accessors' per-call cost: MuJoCo's functions, the body ids,
        the F/T and IMU ranges of ``sensordata`` (the same values ``Hrp2Sim.ft`` / ``imu`` return)."""
        import mujoco

        from zmpmpc.plants.hrp2.ik import foot_rows
        from zmpmpc.plants.hrp2.sim import support_margin

        sim = self.sim
        self._body_trunk = sim.trunk_id
        self._subtree_vel = mujoco.mj_subtreeVel  # what Hrp2Sim.com_velocity() calls
        self._mj_step = mujoco.mj_step
        self._foot_rows = foot_rows
        self._support_margin = support_margin
        self._body_feet = np.array([sim.foot_body_id("right"), sim.foot_body_id("left")])
        ft = [sim.ft_addresses(f) for f in ("left", "right")]
        (qa, qn), (ga, gn), _ = sim.imu_addresses
        lo = min(a for p in ft for a in p)
        hi = max(a for p in ft for a in p) + 3
        # the F/T sensors' span of sensordata (read as floats at once) and each range's offset in it
        self._ft_span = (slice(lo, hi), tuple(a - lo for p in ft for a in p))
        self._imu_slices = (slice(qa, qa + qn), slice(ga, ga + gn))

    # the layer's state, as the adapter's users read it
    @property
    def estimator(self) -> Any:
        """The layer's state estimator (None with the 'commanded' estimate)."""
        return self.layer.estimator

    @property
    def stabilizer(self) -> Any:
        """The layer's stabiliser (None without one)."""
        return self.layer.stabilizer

    @property
    def est(self) -> Any:
        """The layer's last estimate (:class:`~zmpmpc.plants.hrp2.estimator.RobotStateEstimate`)."""
        return self.layer.estimate

    @property
    def q_cmd(self) -> np.ndarray | None:
        """The joint angles last sent to the servos."""
        return self.layer.q_cmd

    @property
    def ik_failed(self) -> int:
        """IK solves that failed (the previous joint targets were kept)."""
        return self.layer.ik_failed

    @property
    def c_swing(self) -> dict:
        """The swing-sole corrections c per foot (:class:`~zmpmpc.plants.hrp2.sole_targets.SwingFeedback`;
        zeros without it)."""
        return self.swing_fb.c if self.swing_fb is not None else {"left": (0.0, 0.0), "right": (0.0, 0.0)}

    @property
    def d_com(self) -> np.ndarray:
        """The CoM admittance's offset dc (x, y) [m] (a copy)."""
        return self.layer.com_offset

    # -------------------------------------------------------------------------- snapshots
    def immutable_parts(self) -> list:
        """What a copy of this adapter shares (:meth:`~zmpmpc.control.closed_loop.LoopRun.snapshot`): the
        configuration, and the simulation and the IK (MuJoCo's and PlaCo's objects cannot be deep-copied:
        their state is saved and restored instead, :meth:`save_state`), the estimator's rigid-body model."""
        out: list = [self.cfg, self.sim, self.ik]
        if self.estimator is not None:
            out += self.estimator.shared_parts()
        return out

    def shallow_parts(self) -> list:
        """The per-tick rows (``_rows``: tuples never changed after their tick): a copy continues its own
        list of the same items."""
        return [self._rows]

    def save_state(self) -> tuple:
        """The physics and IK state a copy of a paused run needs (its shared ``sim`` and ``ik``): MuJoCo's
        ``MjData`` (copied), the pushes scheduled, and PlaCo's state (q, qd, qdd) with the declared stance."""
        import copy

        rs = self.ik.robot.state
        return (copy.copy(self.sim.data), *self.sim.push_state(),
                rs.q.copy(), rs.qd.copy(), rs.qdd.copy(), self.ik.stance)

    def restore_state(self, saved: tuple) -> None:
        """Put the shared ``sim`` and ``ik`` back into the state of :meth:`save_state` (the same bits:
        ``mj_copyData`` copies every buffer, warm start and contacts included; PlaCo's kinematics are
        recomputed from the restored state)."""
        import mujoco

        data, pushes, pushed, q, qd, qdd, stance = saved
        sim, rob = self.sim, self.ik.robot
        mujoco.mj_copyData(sim.data, sim.model, data)
        sim.restore_push_state((pushes, pushed))
        rob.state.q, rob.state.qd, rob.state.qdd = q.copy(), qd.copy(), qdd.copy()
        rob.update_kinematics()
        self.ik.set_swing(stance)

    def add_push(self, push: Any) -> None:
        """Schedule a :class:`~zmpmpc.plants.hrp2.sim.Push` (``start`` in walking-loop time) on a started run,
        as ``walk(pushes=...)`` schedules it at the start."""
        from zmpmpc.plants.hrp2.sim import Push

        if not isinstance(push, Push):
            raise ValueError(f"push must be a zmpmpc.plants.hrp2.sim.Push, got {type(push).__name__}")
        self.pushes = self.pushes + (push,)
        self.sim.add_push(Push(push.magnitude, push.direction, push.duration, push.start - self.t0 + self.t_cal,
                               push.body))

    # -------------------------------------------------------------------------- sensing
    def _raw_commanded(self) -> tuple[np.ndarray, np.ndarray | None]:
        """CoM of the IK model at the commanded joints, corrected by the feet's measured positions
        (F_z-weighted) and the IMU's attitude error about the support; and the F/T ZMP."""
        from zmpmpc.plants.hrp2.sim import measured_zmp

        sim, ik = self.sim, self.ik
        z = measured_zmp(sim)
        fzr, fzl = max(z.fz_right, 0.0), max(z.fz_left, 0.0)
        wr = 0.5 if fzr + fzl < 1.0 else fzr / (fzr + fzl)
        rob = ik.robot
        p_cmd = {"right": rob.get_T_world_frame("right_foot")[:3, 3], "left": rob.get_T_world_frame("left_foot")[:3, 3]}
        p_act = {f: sim.foot_pose(f)[0] for f in ("right", "left")}
        shift = wr * (p_act["right"] - p_cmd["right"]) + (1 - wr) * (p_act["left"] - p_cmd["left"])
        anchor = wr * p_cmd["right"] + (1 - wr) * p_cmd["left"]
        from zmpmpc.plants.hrp2.estimator import quat_wxyz_to_rot

        R_err = quat_wxyz_to_rot(sim.imu().quat) @ rob.get_T_world_frame("imu")[:3, :3].T
        c_cmd3 = rob.com_world()
        return (c_cmd3 + shift + (R_err - np.eye(3)) @ (c_cmd3 - anchor))[:2], z.combined

    def _sense(self) -> None:
        """Read the sensors after a physics step and update the estimate (every 1 ms)."""
        t_e = time.perf_counter()
        sim, cfg = self.sim, self.cfg
        # Hrp2Sim.ft() and imu() read these sensordata ranges (the wrench sign flipped)
        sd = sim.data.sensordata
        span, (lf, lt, rf, rt) = self._ft_span
        iq, ig = self._imu_slices
        v = sd[span].tolist()
        self.ft_left = ((-v[lf], -v[lf + 1], -v[lf + 2]), (-v[lt], -v[lt + 1], -v[lt + 2]))
        self.ft_right = ((-v[rf], -v[rf + 1], -v[rf + 2]), (-v[rt], -v[rt + 1], -v[rt + 2]))
        if self._measured:
            sensors = Sensors(sim.data.qpos[sim.joint_qpos_index], sd[iq], sd[ig], self.ft_left, self.ft_right)
            if self.sensor_fault is not None:  # injected sensor faults (zmpmpc.studies.robot_soak)
                sensors = Sensors(*self.sensor_fault(self.time, *sensors))
            est = self.layer.sense(sensors)
            self.ft_left, self.ft_right = self.layer.wrenches  # the held ones after a faulty sample
            if cfg.estimate_frame == "support":
                self._support_shift(est)
            # python floats: the same sums as on the arrays' elements
            dx, dy = self.delta.tolist()
            ef = est.floats  # est.com, com_velocity, dcm, zmp as floats
            cx, cy = ef[0], ef[1]
            self.c_world = (cx, cy)
            self._c_xy = (cx + dx, cy + dy)  # c_now, p_raw and v_now as floats too (the stabiliser's inputs)
            self.c_now = np.array(self._c_xy)
            self._v_xy = [ef[3], ef[4]]  # v_now: an array only where estimate() needs it
            if est.zmp is None:
                self.p_raw = None
            else:
                zx, zy = ef[8], ef[9]
                px, py = zx + dx, zy + dy
                self.p_raw = (px, py)  # the measured ZMP (x, y), python floats
                pf = self.p_filt  # p_filt += kp (p_raw - p_filt), elementwise
                f0, f1 = pf.tolist()
                kp = self.kp
                pf[0], pf[1] = f0 + kp * (px - f0), f1 + kp * (py - f1)
        else:
            c_raw, p_raw = self._raw_commanded()
            self.p_raw = None if p_raw is None else p_raw - self.bias_p
            ik_com = self.ik.robot.com_world()[:2]
            dev = c_raw - self.bias_c - ik_com  # measured deviation of the robot from the commanded CoM
            self.dev_f += self.kv * (dev - self.dev_f)
            # the estimate in the pattern's coordinates (the CoM-target offset d_com removed)
            self.c_now = ik_com - self.layer.com_offset + cfg.estimator_gain * self.dev_f
            if self.p_raw is not None:
                self.p_filt += self.kp * (self.p_raw - self.p_filt)
        self.timings["estimator"] += time.perf_counter() - t_e

    def _support_shift(self, est: Any) -> None:
        """delta = sum_f w_f (p_plan,f - p_est,f), w_f = f_z,f / sum f_z over the feet in contact
        (``WalkConfig.estimate_frame``): maps the estimator's world frame onto the plan's at the
        real support, the way hrpsys-base's stabiliser compares actual and reference CoM in the
        frame of the (actual / reference) support feet. Without contact delta is kept."""
        c = est.contact
        feet = ("left", "right") if c == "both" else (c,) if c in ("left", "right") else ()
        wsum = dx = dy = 0.0
        for f in feet:
            w = max(est.fz_left if f == "left" else est.fz_right, 1e-3)
            pe = est.sole_position(f)
            pr = self.feet_ref[f]
            dx += w * (pr[0] - pe[0])
            dy += w * (pr[1] - pe[1])
            wsum += w
        if wsum > 0.0:
            self.delta[0], self.delta[1] = dx / wsum, dy / wsum

    def estimate(self, pattern: ReferenceSample | None = None) -> StateEstimate:
        if pattern is None:
            return StateEstimate(com=self.c_now.copy(), vel=np.zeros(2), zmp=self.c_now.copy())
        if self.estimator is not None:
            c, v = self.c_now.copy(), np.array(self._v_xy)
            b = self.cfg.state_blend
            if b < 1.0:  # q_ref + b (q_est - q_ref), the pattern's state at this cycle's start
                ref = pattern
                c_r, v_r = np.array(ref.com), np.array(ref.vel)
                c, v = c_r + b * (c - c_r), v_r + b * (v - v_r)
            return StateEstimate(com=c, vel=v, zmp=self.p_filt.copy())
        return StateEstimate(com=self.c_now.copy(), vel=self.v_gen + self.est_dev_v, zmp=self.p_filt.copy())

    # -------------------------------------------------------------------------- 1 ms layer
    def apply(self, k: int, ref: ReferenceSample) -> None:
        foot_rows = self._foot_rows
        cfg = self.cfg
        if not self._measured:  # the generated velocity is the 'commanded' estimate's
            self.v_gen = np.array(ref.vel)
        feet = ref.feet
        if feet is None:
            raise ValueError("the HRP-2 adapter needs samples with the feet (its sample_needs asks for them)")
        swing = feet.swing if feet.stance is not None else None
        self.feet_ref = feet.position
        if self.adapt:
            self.ground.update(self.est, feet, ref.t, swing)
        # the sole targets as nested float lists (ik.foot_rows): the stabiliser works on those; the
        # arrays (foot_transform's) are built only where they go to the IK unchanged
        Tl_r = foot_rows(feet.position["left"], feet.yaw["left"])
        Tr_r = foot_rows(feet.position["right"], feet.yaw["right"])
        p_gen = ref.zmp_generated
        c_ref, v_ref, c_tgt = ref.com, ref.vel, ref.com
        track = self.track
        if track != "pattern":  # the un-reset reference pattern (WalkConfig.tracking_reference)
            if ref.reference is None:
                raise ValueError(f"tracking_reference={track!r} needs the un-reset reference in the samples")
            rc, rv, rp = ref.reference
            if track == "dcm" or track == "all" or track == "com_dcm":
                c_ref, v_ref = rc, rv
            if track == "all":
                p_gen = rp
            if track == "com" or track == "all" or track == "com_dcm":
                v0 = cfg.reference_velocity_gate
                c_tgt = reference_com_target(ref.com, rc, cfg.reference_deadband, cfg.reference_ramp,
                                             velocity=(ref.vel, rv, v0) if v0 > 0.0 else None)
        t_s = time.perf_counter()
        measured = self._measured  # the same values as floats (c_now, v_now, p_raw)
        bal = self.layer.balance(StabilizerInput(
            c_ref, v_ref, p_gen, self._c_xy if measured else self.c_now, self._v_xy if measured else self.v_gen,
            self.p_raw, "both" if feet.stance is None else feet.stance, Tl_r, Tr_r, self.ft_left, self.ft_right,
            ref.support if self.layer.stabilizer is not None else None))
        self.timings["stabilizer"] += time.perf_counter() - t_s
        p_dem, Tl, Tr = bal.p_demanded, bal.T_world_left, bal.T_world_right
        if self.swing_fb is not None:
            Tl, Tr = self.swing_fb.correct(feet, swing, self.delta, Tl, Tr)
        c_t = self.layer.com_target(c_tgt[0], c_tgt[1], self.h + self.ground.z_ground)
        if not measured:
            # velocity of the 'commanded' estimate: v_gen + d/dt (c_est - c_cmd), low-passed
            if k > 0:
                rate = cfg.estimator_gain * (self.dev_f - self.dev_prev) / self.dt
                self.est_dev_v += self.kv * (rate - self.est_dev_v)
            self.dev_prev = self.dev_f.copy()
        t_ik = time.perf_counter()
        if not self.layer.track(c_t, Tl, Tr, feet.stance):
            self.log_ikf[k] = True
        self.timings["ik"] += time.perf_counter() - t_ik
        t_l = time.perf_counter()
        # (each of these objects is new this tick and not changed afterwards; delta is copied)
        self._rows.append((k, p_dem, self.p_raw if self.p_raw is not None else self._NAN2,
                           self.c_world if self._measured else self.c_now, tuple(self.delta.tolist()),
                           c_t, feet.position["right"], feet.position["left"],
                           ref.single_support))
        self._log_truth(k)
        self.timings["logging"] += time.perf_counter() - t_l

    def _log_truth(self, k: int) -> None:
        sim = self.sim
        d = sim.data
        # Hrp2Sim.com(), com_velocity() and foot_pose() read these: the rows are copied from MuJoCo directly
        self.log3["com_true"][k] = d.subtree_com[self._body_trunk]
        self._subtree_vel(sim.model, d)
        self.log["vel"][k] = d.subtree_linvel[self._body_trunk, :2]
        self.log_feet["feet_actual"][k] = d.xpos[self._body_feet]
        every = self.cfg.contact_log_every
        if every and k % every == 0 and self.p_raw is not None:
            self.log_margin[k] = self._support_margin(sim, self.p_raw)  # NaN without a hull of 3 or more vertices

    def step(self, k: int) -> None:
        t_p = time.perf_counter()
        sim = self.sim
        if sim.push_pending:
            sim.step()
        else:  # Hrp2Sim.step() without pushes to apply or clear: one mj_step
            self._mj_step(sim.model, sim.data)
        self.timings["physics"] += time.perf_counter() - t_p
        self._sense()

    # -------------------------------------------------------------------------- falls and logs
    def fall_reason(self, k: int, ref: ReferenceSample) -> str | None:
        qpos = self.sim.data.qpos  # the sum is finite only if every entry is (python floats, cheap)
        if not math.isfinite(sum(qpos.tolist())) and not np.all(np.isfinite(qpos)):
            return f"t = {ref.t:.3f} s: the simulation diverged (non-finite state)"
        if self.sim.fallen():
            return f"t = {ref.t:.3f} s: waist below 0.45 m or tilted > 45 deg"
        return None

    def end_reason(self, final_support: Any) -> str | None:
        sim = self.sim
        if sim.fallen():
            return "fallen at the end of the run"
        sup = final_support
        c, v = sim.com(), sim.com_velocity()
        xi = c[:2] + v[:2] / self.omega
        d = sup.distance(float(xi[0]), float(xi[1]))
        if d > self.cfg.stand_tol:
            return (f"did not end standing: capture point {d:.3f} m outside the final support polygon "
                    f"after {self.cfg.settle_time} s of settling")
        return None

    def tick_values(self) -> dict[str, Any]:
        """The values :meth:`apply` logged for its last tick (they reach the log arrays in
        :meth:`signals`): ``zmp_demanded``, ``zmp_measured`` (NaN without contact), ``com_estimated``,
        ``estimate_shift``, ``com_target``, ``feet_target`` ((right, left) positions), ``single_support``."""
        if not self._rows:
            raise ValueError("tick_values: no tick logged since the start (or since signals())")
        _, dem, meas, est, delta, c_t, pr, pl, ss = self._rows[-1]
        return {"zmp_demanded": dem, "zmp_measured": meas, "com_estimated": est, "estimate_shift": delta,
                "com_target": c_t, "feet_target": (pr, pl), "single_support": ss}

    def _flush_rows(self) -> None:
        """Move the appended per-tick values into the log arrays (the same floats)."""
        rows = self._rows
        if not rows:
            return
        ks = np.array([r[0] for r in rows], dtype=np.intp)
        for i, arr in enumerate((self.log["dem"], self.log["meas"], self.log["est"], self.log["delta"],
                                 self.log3["com_target"]), start=1):
            arr[ks] = np.array([r[i] for r in rows], dtype=float)
        ft = self.log_feet["feet_target"]
        ft[ks, 0] = np.array([r[6] for r in rows], dtype=float)
        ft[ks, 1] = np.array([r[7] for r in rows], dtype=float)
        self.log_ss[ks] = np.array([r[8] for r in rows], dtype=bool)
        self._rows = []

    def signals(self, n: int) -> dict[str, Any]:
        sl = slice(0, n)
        self._flush_rows()
        # the CoM and the capture point xi = c + v / omega of the logged ticks (elementwise: the
        # same floats as per tick), NaN where nothing was logged
        com3 = self.log3["com_true"]
        self.log["com"][:] = com3[:, :2]
        self.log["xi"][:] = com3[:, :2] + self.log["vel"] / self.omega
        out = {"com": self.log["com"][sl], "vel": self.log["vel"][sl], "zmp_measured": self.log["meas"][sl],
               "zmp_demanded": self.log["dem"][sl], "capture_point": self.log["xi"][sl],
               "com_estimated": self.log["est"][sl], "estimate_shift": self.log["delta"][sl],
               "support_margin": self.log_margin[sl],
               "single_support": self.log_ss[sl], "ik_failed": self.log_ikf[sl],
               "_timings": dict(self.timings)}
        out.update({k: v[sl] for k, v in self.log3.items()})
        out.update({k: v[sl] for k, v in self.log_feet.items()})
        return out


def reference_com_target(c_gen: Sequence[float], c_ref: Sequence[float], deadband: float, ramp: bool = True,
                         velocity: tuple[Sequence[float], Sequence[float], float] | None = None
                         ) -> tuple[float, float]:
    """The IK's CoM target from the un-reset reference (``WalkConfig.tracking_reference='com'``): per axis,
    e = c_ref - c_gen (reference minus regenerated CoM) and the target

        c_gen + e s(|e|),  s = clip(|e| / D - 1, 0, 1)     (ramp; D = ``deadband``)
        c_gen + sign(e) max(0, |e| - D)                    (no ramp)

    so a deviation below D (the body's lag behind its pattern, unpushed) leaves the regenerated CoM as the
    target, and a push's deviation beyond 2 D (ramp) pulls the body back to the unpushed motion as the offline
    pattern would. D = 0: c_ref itself. Continuous in e (both forms); docs/wholebody.md, "Regeneration that adds
    to the stabiliser", has the measurements that chose D = 20 mm with the ramp.

    ``velocity`` = (v_gen, v_ref, V0) (``WalkConfig.reference_velocity_gate``; ramp only): the weight is
    max(s(|e|), clip(|e_v| / V0 - 1, 0, 1)) with e_v = v_ref - v_gen per axis, so a deviation that grows fast
    (a push) is taken whole once |e_v| >= 2 V0, however small |e| still is."""
    if deadband <= 0.0:
        return float(c_ref[0]), float(c_ref[1])
    out = []
    for j in (0, 1):
        g = c_gen[j]
        e = c_ref[j] - g
        if not ramp:
            out.append(g + math.copysign(max(0.0, abs(e) - deadband), e))
            continue
        w = min(1.0, max(0.0, abs(e) / deadband - 1.0))
        if velocity is not None:  # the gate: max(s(|e|), clip(|e_v| / V0 - 1, 0, 1))
            v_gen, v_ref, v0 = velocity
            w = max(w, min(1.0, max(0.0, abs(v_ref[j] - v_gen[j]) / v0 - 1.0)))
        out.append(g + e * w)
    return out[0], out[1]


def stabilizer_config(cfg: WalkConfig) -> Any:
    """The stabiliser settings a walk runs with: ``cfg.stabilizer``, except that the default one (the
    rigid model's) becomes the foot's re-tuned one (:data:`FOOT_STABILIZERS`) when the loop knows a
    foot bush (``cfg.bush_aware``, ``cfg.foot`` not rigid)."""
    st = cfg.stabilizer
    if st is None or not cfg.bush_aware or cfg.foot not in FOOT_STABILIZERS or st != _default_stabilizer():
        return st
    from dataclasses import replace

    return replace(st, **FOOT_STABILIZERS[cfg.foot])


def sim_foot_T(sim: Any, foot: str) -> np.ndarray:
    """T_world_sole (4x4) of a foot in MuJoCo."""
    p, R = sim.foot_pose(foot)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def walk(
    plan: FootstepPlan | None = None,
    adjuster: Any = "all",
    *,
    config: WalkConfig | None = None,
    pushes: Sequence[Any] = (),
    terrain: Any = None,
    sim: Any = None,
    ik: Any = None,
    on_tick: Any = None,
) -> RunResult:
    """Walk ``plan`` (default :func:`walk_plan`) with the MuJoCo HRP-2-class model (module docstring).

    Args:
        plan: footstep plan (copied); its times on the 10 ms grid, t0 = 0 is the start.
        adjuster: name for :func:`zmpmpc.adjusters.get_adjuster` or an adjuster object (online only).
        config: settings (``WalkConfig.of(regenerate=False)`` = offline).
        pushes: :class:`zmpmpc.plants.hrp2.sim.Push` with ``start`` in walking-loop time.
        terrain: a :class:`zmpmpc.plants.hrp2.sim.Terrain` (default flat).
        sim, ik: an existing ``Hrp2Sim`` / :class:`~zmpmpc.plants.hrp2.ik.WholeBodyIK` to reuse (reset here).
        on_tick: ``on_tick(k, t)`` after every 1 ms tick (progress, video frames).
    """
    wall0 = time.perf_counter()
    cfg = config if config is not None else WalkConfig()
    if not isinstance(cfg, WalkConfig):
        raise ValueError(f"config must be a WalkConfig, got {type(cfg).__name__}")
    plan = walk_plan() if plan is None else plan
    controller = PatternController(plan, adjuster, cfg.controller)
    adapter = Hrp2Adapter(cfg, pushes=pushes, terrain=terrain, sim=sim, ik=ik)
    return closed_loop(controller, adapter, plan.t_end + cfg.settle_time, "mujoco", wall0=wall0, on_tick=on_tick)


#: kept for callers of the former result type: the one result type of every plant
WalkResult = RunResult
