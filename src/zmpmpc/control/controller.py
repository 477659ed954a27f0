"""The walking pattern controller of Section IV, one object for every plant.

:class:`PatternController` owns the plan (and its initial copy), the preview gains and generator,
the adjuster, the swing trajectories, the faults and the current generated trajectory. A plant
adapter (:mod:`zmpmpc.control.closed_loop`) calls it at two rates (Fig. 3):

* :meth:`PatternController.cycle`, every ``gen_period`` (20 ms): the *estimated actual* state in,
  a :class:`CycleRecord` out. The designed reference ZMP is sampled from the plan (Eqs. 12-14), the
  generated ZMP p_gen(k_s + 1) is computed by preview control (Eqs. 8-10), the adjuster decides a
  change of the next footstep and / or the current step duration (Sec. VI), the swing foot is
  redesigned under its limits (which may reduce the footstep change), the plan is edited and the
  trajectory regenerated from the estimated state when the plan changed.
* :meth:`PatternController.sample`, every 1 ms: the pattern at t (:class:`ReferenceSample`: CoM,
  velocity, generated ZMP and its rate, designed ZMP, exact within a 10 ms sample: constant jerk), with
  the support polygon, fall region and phase (:meth:`PatternController.support`), the footstep of the
  step, the sole targets (:meth:`PatternController.feet`, unless :meth:`configure_samples` turned them
  off) and the un-reset reference (:meth:`keep_reference`): all a plant's 1 ms layer reads.
  :meth:`PatternController.block` gives one 20 ms period at once
  (:class:`~zmpmpc.control.reference_block.ReferenceBlock`).


``offline`` (``PatternConfig(regenerate=False)``): :meth:`PatternController.start` generates the
whole pattern once from the initial state; :meth:`cycle` is then never called.

Adjusters are isolated: an exception or a nonsensical :class:`Adjustment` (wrong type, NaN,
negative or huge extension, huge step change) is logged as a fault and replaced by "no adjustment"
for that cycle.
"""

from __future__ import annotations

import bisect
import math
import time
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from zmpmpc.adjusters.base import Adjuster, Adjustment, AdjustmentContext, NoAdjustment, PreparingAdjuster, Strategy
from zmpmpc.footsteps import _TIME_EPS, FootstepPlan, Sole, single_support_fraction
from zmpmpc.generator import CoMState, PreviewGenerator, Trajectory
from zmpmpc.control.config import ControllerConfig
from zmpmpc.control.reference_block import ReferenceBlock, constant_jerk, designed_between, sample_index
from zmpmpc.control.reference_window import ReferenceWindow
from zmpmpc.control.support import ConvexPolygon, sole_corners
from zmpmpc.swing import SwingLimits, SwingTrajectory
from zmpmpc.preview import PreviewGains, preview_gains

#: an instance of a class without running its __init__ (ReferenceSample's fast construction in sample())
_new_sample = object.__new__

#: Largest footstep change per cycle an adjuster may return before it is called nonsense [m].
MAX_DELTA_PER_CYCLE = 0.5


@dataclass
class CycleRecord:
    """One generation cycle: what the adjuster saw and did.

    Attributes:
        t: generation start k_s T [s]; step: index n of the current step; m: samples to its end.
        phase: fraction of the single support elapsed (None outside it).
        p_gen_next: p_gen(k_s + 1) with the plan before the change, world frame (2,).
        strategy: what decided the cycle (:class:`zmpmpc.adjusters.Strategy`; ``FAULT`` when the
            adjuster raised or its change was rejected).
        requested_delta / applied_delta: the footstep change asked for / applied after the
            landing-area clip and the swing redesign (2,).
        reduction: |requested| - |applied| when the swing limits reduced the change [m].
        extension_samples: nu applied to the current step.
        fault: the reason an adjustment was rejected, or None.
    """

    t: float
    step: int
    m: int
    phase: float | None
    p_gen_next: np.ndarray
    strategy: Strategy
    requested_delta: np.ndarray
    applied_delta: np.ndarray
    reduction: float
    extension_samples: int
    fault: str | None = None

    def __repr__(self) -> str:
        return (f"CycleRecord(t={self.t:.3f}, step={self.step}, m={self.m}, strategy={self.strategy!r}, "
                f"applied_delta={np.round(self.applied_delta, 4).tolist()}, nu={self.extension_samples}"
                + (f", fault={self.fault!r}" if self.fault else "") + ")")


@dataclass(frozen=True)
class StateEstimate:
    """What a plant's estimator hands to the generation cycle (world frame).

    Attributes:
        com: (2,) horizontal CoM position [m].
        vel: (2,) horizontal CoM velocity [m/s].
        zmp: (2,) measured ZMP [m] (used by ``acceleration_estimate='zmp'``, Eq. 1).
    """

    com: np.ndarray
    vel: np.ndarray
    zmp: np.ndarray


@dataclass(frozen=True)
class FeetSample:
    """Sole targets at one instant: positions (3,) and headings [rad] by side, the stance side
    (None while both feet support) and the swing foot's trajectory of the current step (None for a
    standing step or the last one; the controller's :class:`~zmpmpc.swing.SwingTrajectory`, current at
    the sample's time: read it, never change it)."""

    position: dict[str, np.ndarray]
    yaw: dict[str, float]
    stance: str | None
    swing: SwingTrajectory | None = None


@dataclass(frozen=True)
class ReferenceSample:
    """The pattern at one instant: everything the 1 ms layer of a plant reads (world frame), as
    PlaCo's ``Trajectory`` is queried by time (:meth:`PatternController.sample`).

    Attributes:
        t: time [s]; step: index n of the current step.
        com, vel: (2,) CoM position [m] and velocity [m/s] of the generated trajectory.
        zmp_generated: (2,) generated reference ZMP p = c - (h/g) c'' (Eq. 3).
        zmp_generated_rate: (2,) its time derivative dp/dt = c' - (h/g) c''' [m/s].
        zmp_designed: (2,) designed reference ZMP (Eqs. 12-14), linear between 10 ms samples.
        support, region, phase: the support polygon, the fall region and the phase ('dual', 'single',
            'standing') of the plan at t in step n (:meth:`SupportTracker.at`).
        single_support: t lies in the single support of step n (Eq. 12's interval; never standing).
        footstep: (3,) the footstep (x, y, yaw) of step n [m, rad] (a read-only row of the plan).
        feet: the sole targets (:meth:`PatternController.feet`), or None when the plant did not ask for
            them (``SampleNeeds.feet`` of :mod:`zmpmpc.control.closed_loop`).
        reference: (CoM, velocity, ZMP) of the un-reset reference pattern at t
            (:meth:`PatternController.sample_reference`) when the controller keeps it
            (:meth:`PatternController.keep_reference`), else None.
    """

    t: float
    step: int
    com: tuple[float, float]
    vel: tuple[float, float]
    zmp_generated: tuple[float, float]
    zmp_generated_rate: tuple[float, float]
    zmp_designed: np.ndarray
    support: ConvexPolygon
    region: ConvexPolygon
    phase: str
    single_support: bool
    footstep: np.ndarray
    feet: FeetSample | None = None
    reference: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] | None = None


def interpolate_sample(q0: np.ndarray, u: np.ndarray, tau: float, h_g: float) -> tuple[float, ...]:
    """(c_x, c_y, v_x, v_y, p_x, p_y): CoM position, velocity and generated ZMP tau seconds into a
    sample of constant jerk u from the state q0 (3, 2) (Eq. 4 in continuous time, p = c - (h/g) c'';
    :func:`~zmpmpc.control.reference_block.constant_jerk` per axis)."""
    cx, vx, px, _ = constant_jerk(q0[0, 0], q0[1, 0], q0[2, 0], u[0], tau, h_g)
    cy, vy, py, _ = constant_jerk(q0[0, 1], q0[1, 1], q0[2, 1], u[1], tau, h_g)
    return cx, cy, vx, vy, px, py


def single_support_phase(plan: FootstepPlan, n: int, t: float) -> float | None:
    """Fraction of step n's single-support phase elapsed at t, or None outside it / standing."""
    if plan.is_double_support_step(n):
        return None
    ts = plan.step_start_times()
    return single_support_fraction(float(ts[n]), float(ts[n + 1]), plan.T_dl, t)


def swing_for_step(plan: FootstepPlan, n: int, swings: dict[int, SwingTrajectory],
                   limits: SwingLimits) -> SwingTrajectory | None:
    """The swing trajectory of step n (created on first use and kept in ``swings``), None for a
    standing step or the last one."""
    sw = swings.get(n)  # only swing steps are ever kept (a plan's standing steps and step count never change)
    if sw is not None:
        return sw
    if plan.is_double_support_step(n) or n + 1 >= plan.n_steps:
        return None
    start, end = plan.swing_foot(n)
    sw = SwingTrajectory(start[:2], end[:2], *plan.single_support_interval(n), limits=limits)
    swings[n] = sw
    return sw


def validate_plan(plan: FootstepPlan, config: ControllerConfig) -> None:
    """Check a plan at the API boundary: timing on the sample grid, durations in range, every
    swing landing inside the landing area and reachable under the swing limits."""
    if not isinstance(plan, FootstepPlan):
        raise ValueError(f"plan must be a FootstepPlan, got {type(plan).__name__}")
    T = config.pattern.T
    lim = config.limits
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
        if ss < lim.min_single_support - 1e-9 or d > lim.max_step_duration + 1e-9:
            raise ValueError(
                f"plan.durations[{n}] = {d} s is out of range: a swing step needs a single support of "
                f">= {lim.min_single_support} s (duration >= {lim.min_single_support + plan.T_dl:.3f} s) "
                f"and a duration <= {lim.max_step_duration} s"
            )
        start, end = plan.swing_foot(n)
        side = plan.sides[n + 1] if n + 1 < plan.n_steps else plan.sides[n]
        la = lim.landing_area
        if not la.contains(plan.footsteps[n], end[:2], side):
            x, lat = la.local(plan.footsteps[n], end[:2], plan.sides[n + 1])
            raise ValueError(
                f"footstep {n + 1} violates the landing area relative to stance footstep {n}: local "
                f"x = {x:.3f} m (allowed [{la.x_min}, {la.x_max}]), lateral = {lat:.3f} m "
                f"(allowed [{la.lateral_min}, {la.lateral_max}])"
            )
        sw = SwingTrajectory(start[:2], end[:2], *plan.single_support_interval(n), limits=lim.swing_limits)
        v, a = sw.nominal_peaks()
        sl = lim.swing_limits
        if v > sl.v_max * (1 + 1e-9) or a > sl.a_max * (1 + 1e-9):
            raise ValueError(
                f"step {n}: the swing of {np.max(np.abs(end[:2] - start[:2])):.3f} m in {ss:.3f} s needs "
                f"{v:.2f} m/s and {a:.2f} m/s^2, beyond the swing limits v_max = {sl.v_max}, a_max = {sl.a_max}"
            )


def check_adjustment(adj: Any, N: int) -> str | None:
    """Why an adjuster's answer is unusable, or None when it is a well-formed :class:`Adjustment`."""
    if not isinstance(adj, Adjustment):
        return f"returned {type(adj).__name__}, not an Adjustment"
    d = adj.delta_next_step
    e = adj.extension_samples
    if (type(d) is np.ndarray and d.shape == (2,) and d.dtype == np.float64 and type(e) is int
            and 0 <= e <= N and isinstance(adj.strategy, Strategy)):
        # the usual answer (the same tests as below, on a float64 (2,) array and an int)
        d0, d1 = d.tolist()
        if d0 == 0.0 and d1 == 0.0:
            return None
    d = np.asarray(adj.delta_next_step, dtype=float) if adj.delta_next_step is not None else None
    if d is None or d.shape != (2,):
        return f"delta_next_step has shape {None if d is None else d.shape}, expected (2,)"
    if d[0] == 0.0 and d[1] == 0.0:  # no footstep change (most cycles): finite, |d| = 0 (NaN != 0)
        pass
    elif not np.all(np.isfinite(d)):
        return "delta_next_step is not finite"
    elif float(np.linalg.norm(d)) > MAX_DELTA_PER_CYCLE:
        return f"|delta_next_step| = {np.linalg.norm(d):.3f} m > {MAX_DELTA_PER_CYCLE} m per cycle"
    e = adj.extension_samples
    try:
        ef = float(e)
    except (TypeError, ValueError):
        return f"extension_samples {e!r} is not a number"
    if not math.isfinite(ef) or ef != round(ef) or ef < 0 or ef > N:
        return f"extension_samples must be an integer in [0, N = {N}], got {e!r}"
    if not isinstance(adj.strategy, Strategy):  # set after construction to something else
        try:
            adj.strategy = Strategy(adj.strategy)
        except ValueError:
            return f"strategy {adj.strategy!r} is not a Strategy ({', '.join(m.value for m in Strategy)})"
    return None


#: support polygons by (sole length, width, the exact pose floats), shared by every SupportTracker of
#: the process (a ConvexPolygon is immutable and a pure function of its corner points)
_POLYGONS: dict[tuple, ConvexPolygon] = {}


class SupportTracker:
    """Which feet carry the robot at time t (from the plan), with cached polygons."""

    def __init__(self, sole: Sole) -> None:
        self.sole = sole
        self._cache: dict[tuple, ConvexPolygon] = {}
        self._memo: dict[tuple, tuple[ConvexPolygon, ConvexPolygon, str]] = {}
        self._memo_plan: FootstepPlan | None = None
        self._memo_F: np.ndarray | None = None

    def immutable_parts(self) -> list:
        """What a copy of a controller may share (:meth:`PatternController.immutable_parts`): the polygon
        cache (poses -> the polygon they define, a pure function) as a whole, its polygons and the memoised
        support polygons and fall regions."""
        out: list = [self._cache, *self._cache.values()]
        for polys in self._memo.values():
            out += polys[:2]
        return out

    def _poly(self, *poses: np.ndarray) -> ConvexPolygon:
        key = tuple(round(float(v), 12) for p in poses for v in p)
        poly = self._cache.get(key)
        if poly is None:
            # across trackers (the runs of a push table, a benchmark's repeats), polygons of the same
            # sole at exactly the same poses (every bit) are the same polygon: built once per process
            exact = (self.sole.length, self.sole.width, *(float(v) for p in poses for v in p))
            poly = _POLYGONS.get(exact)
            if poly is None:
                pts = np.vstack([sole_corners(p, self.sole.length, self.sole.width) for p in poses])
                poly = ConvexPolygon(pts)
                if len(_POLYGONS) > 4096:
                    _POLYGONS.clear()
                _POLYGONS[exact] = poly
            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = poly
        return poly

    def at(self, plan: FootstepPlan, ts: Sequence[float] | np.ndarray, t: float, n: int
           ) -> tuple[ConvexPolygon, ConvexPolygon, str]:
        """(support polygon, fall region, phase) at time t in step n; phase is 'dual', 'single' or
        'standing'; the fall region is where the ZMP can be now or right after the next touchdown.

        The answer depends on t only through which branch it takes (entering dual support, leaving
        it, standing, single support); per (step, branch) it is memoised while the plan's feet
        are unchanged (an edit replaces ``plan.footsteps``)."""
        half = plan.T_dl / 2.0
        last = plan.n_steps - 1
        eps = 1e-9
        if n >= 1 and t < ts[n] + half - eps:
            branch = 0
        elif n < last and t >= ts[n + 1] - half - eps:
            branch = 1
        elif (plan.standing[n] if 0 <= n <= last else plan.is_double_support_step(n)):  # the latter raises
            branch = 2
        else:
            branch = 3
        # the region adds F[n - 1] in dual support while t < t_n + T_dl / 2
        key = (n, branch, branch <= 1 and n >= 1 and t < ts[n] + half)
        if plan is not self._memo_plan or plan.footsteps is not self._memo_F:
            self._memo.clear()
            self._memo_plan, self._memo_F = plan, plan.footsteps
        out = self._memo.get(key)
        if out is None:
            out = self._build(plan, n, branch, key[2])
            self._memo[key] = out
        return out

    def _build(self, plan: FootstepPlan, n: int, branch: int, with_previous: bool
               ) -> tuple[ConvexPolygon, ConvexPolygon, str]:
        F = plan.footsteps
        last = plan.n_steps - 1
        if branch == 0:
            support, phase = self._poly(F[n - 1], F[n]), "dual"
        elif branch == 1:
            support, phase = self._poly(F[n], F[n + 1]), "dual"
        elif branch == 2:
            start, _ = plan.swing_foot(n)
            support, phase = self._poly(start, F[n]), "standing"
        else:
            support, phase = self._poly(F[n]), "single"
        if n < last:
            pts = [F[n], F[n + 1]] + ([F[n - 1]] if phase == "dual" and n >= 1 and with_previous else [])
            if phase == "standing":
                pts.append(plan.swing_foot(n)[0])
            region = self._poly(*pts)
        else:
            region = support
        return support, region, phase


def resolve_adjuster(adjuster: Adjuster | str | None) -> Adjuster:
    """An adjuster object from a name of :func:`zmpmpc.adjusters.get_adjuster` (None = 'none')."""
    if isinstance(adjuster, str) or adjuster is None:
        from zmpmpc.adjusters import get_adjuster

        adjuster = get_adjuster(adjuster or "none")
    if not callable(getattr(adjuster, "adjust", None)):
        raise ValueError(f"adjuster must have an adjust(context) method, got {adjuster!r}")
    return adjuster


class PatternController:
    """Walking pattern generation of Section IV (module docstring).

    Args:
        plan: the designed footstep plan (copied; never modified; validated against the limits).
        adjuster: an adjuster object or a name (None = 'none'); unused offline.
        config: the controller's configuration tree.

    Attributes (read them; the controller changes them):
        plan: the current plan (with every change made so far); plan_initial: the designed one.
        gains, generator: preview control; trajectory: the current generated pattern.
        cycles, faults, swing_reductions, cycle_times: the logs of the generation cycles.
    """

    def __init__(self, plan: FootstepPlan, adjuster: Adjuster | str | None = None,
                 config: ControllerConfig | None = None) -> None:
        cfg = config if config is not None else ControllerConfig()
        if not isinstance(cfg, ControllerConfig):
            raise ValueError(f"config must be a ControllerConfig, got {type(cfg).__name__}")
        self.config = cfg
        pc = cfg.pattern
        self.adjuster: Adjuster = resolve_adjuster(adjuster) if pc.regenerate else NoAdjustment()
        self.gains: PreviewGains = preview_gains(T=pc.T, h=pc.h, R1=pc.R1, R2=pc.R2, N=pc.N, g=pc.g)
        self.generator = PreviewGenerator(self.gains)
        self.h_g = pc.h / pc.g
        self.n_gen = pc.samples_per_cycle
        self._fallback = NoAdjustment()
        self._support = SupportTracker(cfg.limits.sole)
        self.reset(plan)

    def reset(self, plan: FootstepPlan) -> None:
        """Start over with ``plan`` (validated, copied): the logs, swings and pattern are cleared,
        the gains, generator and adjuster kept."""
        validate_plan(plan, self.config)
        self.plan_initial = plan.copy()
        self.plan = plan.copy()
        self.swings: dict[int, SwingTrajectory] = {}
        self.cycles: list[CycleRecord] = []
        self.faults: list[tuple[float, str]] = []
        self.swing_reductions: list[tuple[float, int, float, float]] = []
        self.cycle_times: list[float] = []
        self.trajectory: Trajectory | None = None
        #: the un-reset reference pattern (:meth:`keep_reference`), None when not kept
        self.reference_trajectory: Trajectory | None = None
        self._ref_t0 = plan.t0
        self._refresh_times()
        self._traj_t0 = plan.t0
        # p_d over the pattern's samples, set with ``trajectory`` (empty, not None, before the first one, so the
        # 1 ms sample() indexes it without a None test: it runs only after its ``trajectory is None`` check)
        self._des_block: np.ndarray = np.zeros((0, 2))
        self._u_prev = np.zeros(2)
        self.window = ReferenceWindow(self.n_gen + self.gains.N, self.config.pattern.T)
        self._checked_state = False
        self._keep_ref = getattr(self, "_keep_ref", False)
        self._ref_rebase = getattr(self, "_ref_rebase", True)
        self._ref_leak = getattr(self, "_ref_leak", 0.0)
        self._sample_feet = getattr(self, "_sample_feet", True)

    def configure_samples(self, feet: bool = True) -> None:
        """Whether :meth:`sample` adds the sole targets (:attr:`ReferenceSample.feet`, default True); a plant
        that never reads them (the LIPM) saves their computation every tick. Kept across :meth:`reset`."""
        self._sample_feet = bool(feet)

    def keep_reference(self, on: bool = True, rebase_on_edit: bool = True, leak: float = 0.0) -> None:
        """Also keep the *un-reset reference pattern* (online only; call before :meth:`start`): every
        cycle the preview law (Eq. 8) is run a second time, from the reference pattern's own state at
        k_s T instead of the estimate, on the same designed reference ZMP (after this cycle's plan
        edits). It is the pattern an offline generation with the same plan edits would give (the
        preview law is a causal state feedback plus preview, so generating it in 20 ms pieces from its
        own state equals generating it at once), and it never sees the estimate: the error of the
        actual state against it is the whole deviation since the start, which the regeneration of
        :attr:`trajectory` removes every cycle. :meth:`sample_reference` gives it at 1 ms."""
        self._keep_ref = bool(on)
        self._ref_rebase = bool(rebase_on_edit)
        if not (math.isfinite(leak) and 0.0 <= leak <= 1.0):
            raise ValueError(f"keep_reference: leak must be in [0, 1], got {leak!r}")
        self._ref_leak = float(leak)
    def immutable_parts(self) -> list:
        """What a copy of this controller may share (:meth:`~zmpmpc.control.closed_loop.LoopRun.snapshot`):
        the objects the controller never changes after creating them: configuration, gains, generator,
        the designed plan, the logged cycle records and the support polygons. The generator must be
        shared: its work buffer is refilled in place through views, which a deep copy would separate."""
        out: list = [self.config, self.gains, self.generator, self.plan_initial, self._fallback]
        out += self.cycles
        out += self._support.immutable_parts()
        return out

    def shallow_parts(self) -> list:
        """The logs a copy continues on its own but whose items never change (records, times, tuples):
        copied as lists, their items shared (:meth:`~zmpmpc.control.closed_loop.LoopRun.snapshot`)."""
        return [self.cycles, self.cycle_times, self.faults, self.swing_reductions]

    def after_copy(self) -> None:
        """Called on a deep copy (:meth:`~zmpmpc.control.closed_loop.LoopRun.snapshot`): ``copy.deepcopy``
        copies a numpy view as an independent array, so state kept as views of a buffer (the reference
        window's ring) is not carried over; the copy gets a new, empty window and its next cycle
        resamples it whole, which equals the shifted window bit for bit (``ReferenceWindow``)."""
        self.window = ReferenceWindow(self.window.n, self.window.T)

    # ------------------------------------------------------------------------------ properties
    @property
    def regenerates(self) -> bool:
        return self.config.pattern.regenerate

    @property
    def adjuster_name(self) -> str:
        if not self.regenerates:
            return "offline"
        return str(getattr(self.adjuster, "name", type(self.adjuster).__name__))

    def step_index(self, t: float) -> int:
        """``plan.step_index(t)`` from the cached step start times (the 1 ms path: the plan only
        changes inside :meth:`cycle`)."""
        i = bisect.bisect_right(self._ts_list, t + _TIME_EPS) - 1
        return 0 if i < 0 else (self._last if i > self._last else i)

    def in_single_support(self, t: float, n: int) -> bool:
        """Whether t lies in the single support of step n (Eq. 12's interval; never for standing steps)."""
        if self.plan.is_double_support_step(n):
            return False
        half = self.plan.T_dl / 2.0
        return self._ts_list[n] + half <= t <= self._ts_list[n + 1] - half

    def _refresh_times(self) -> None:
        if getattr(self, "_ts", None) is self.plan.step_start_times():
            return  # unedited plan (an edit replaces the cached array)
        self._ts = self.plan.step_start_times()
        self._ts_list = [float(v) for v in self._ts]
        self._ts_arr = np.array(self._ts_list)
        self._last = self.plan.n_steps - 1
        self._standing = self.plan.standing.tolist()  # fixed per plan (no edit changes it)

    # ------------------------------------------------------------------------------ 20 ms
    def start(self, state: CoMState, t_end: float, cycle_times: Sequence[float] | np.ndarray | None = None) -> None:
        """Begin at the plan's t0 from ``state``. Offline, generate the whole pattern up to
        ``t_end`` now; online, the first :meth:`cycle` generates, and an adjuster with a ``prepare`` method (the QP
        adjuster) is given the plan and the generation cycles (``cycle_times``, the driver's; None: t0 + j
        ``gen_period`` up to ``t_end``) to make what its deciding cycles will look up (a failure there is logged in
        ``faults``, never raised)."""
        if self.regenerates:
            adjuster = self.adjuster
            if isinstance(adjuster, PreparingAdjuster):
                period = self.config.pattern.gen_period
                t0 = self.plan.t0
                times = (list(cycle_times) if cycle_times is not None else
                         [t0 + j * period for j in range(int(math.floor((t_end - t0) / period + 1e-9)) + 1)])
                lim = self.config.limits
                try:
                    adjuster.prepare(self.plan, self.gains, lim.sole, times, lim.adjust_window)
                except Exception as exc:  # noqa: BLE001 - a preparation never stops the walk
                    self.faults.append((t0, f"adjuster prepare: {type(exc).__name__}: {exc}"))
        if not self.regenerates:
            T, N = self.config.pattern.T, self.gains.N
            t0 = self.plan.t0
            n_total = int(math.ceil((t_end - t0) / T)) + 2
            full_ref = self.plan.sample(t0, n_total + N, T)
            self.trajectory = self.generator.generate(state, full_ref, n_total)
            self._des_block = full_ref[: n_total + 1]
            self._traj_t0 = t0

    def initial_state(self, t: float, estimate: StateEstimate) -> CoMState:
        """The generation's initial state q(k_s) from an estimate (Sec. IV): position and velocity
        as estimated; the acceleration from the measured ZMP by Eq. (1), qdd = (g/h)(q - p)
        (``acceleration_estimate='zmp'``), or the one the previous generation planned for t
        (``'generated'``); u(k_s - 1) of the pattern."""
        traj = self.trajectory
        zmp_acc = self.config.pattern.acceleration_estimate == "zmp" or traj is None
        c, v, p = estimate.com, estimate.vel, estimate.zmp
        if (zmp_acc and type(c) is np.ndarray and type(v) is np.ndarray and type(p) is np.ndarray
                and c.shape == v.shape == p.shape == (2,) and c.dtype == v.dtype == p.dtype == np.float64):
            # the 20 ms path on Python floats: (c - p) / (h/g) per axis is the elementwise array
            # expression below, bit for bit; the arrays' values are copied into q as they are
            cx, cy = c.tolist()
            vx, vy = v.tolist()
            px, py = p.tolist()
            h_g = self.h_g
            ax, ay = (cx - px) / h_g, (cy - py) / h_g
            if math.isfinite(cx + cy + vx + vy + ax + ay):  # finite only if every term is
                # what CoMState(q, u_prev) builds (its checks pass), without repeating them; u_prev is
                # the controller's own array, replaced (never changed in place) by every cycle
                return CoMState.checked_by_caller(np.array([cx, cy, vx, vy, ax, ay]).reshape(3, 2), self._u_prev)
        if zmp_acc or traj is None:
            acc = (estimate.com - estimate.zmp) / self.h_g
        else:
            T = self.config.pattern.T
            acc = traj.q[-1, 2] if self._traj_t0 + self.n_gen * T <= t + 1e-9 else traj.q[0, 2]
        q = np.array([estimate.com, estimate.vel, acc], dtype=float)
        if q.shape == (3, 2) and math.isfinite(sum(q.ravel().tolist())):
            # what CoMState(q, u_prev) builds (its checks pass: float arrays of the right shapes, finite;
            # a sum is finite only if every term is), without repeating them on the 20 ms path
            return CoMState.checked_by_caller(q, self._u_prev.copy())
        return CoMState(q=q, u_prev=self._u_prev.copy())  # raises the ValueError naming the field

    def cycle(self, t: float, estimate: StateEstimate | CoMState) -> CycleRecord:
        """One generation cycle at k_s T = t from the estimated actual state (module docstring);
        a :class:`~zmpmpc.generator.CoMState` is used as the initial state as it is."""
        c_start = time.perf_counter()
        # a state built here from an estimate was checked by CoMState; one handed in may have been
        # edited since, so it goes through the generator's checks
        if isinstance(estimate, CoMState):
            self._checked_state, state = False, estimate
        else:
            self._checked_state, state = True, self.initial_state(t, estimate)
        n = self.step_index(t)  # the cached step times are the plan's (refreshed after every cycle)
        rec, traj, p_ref = self._generate(t, n, state)
        if self._keep_ref:
            rt = self.reference_trajectory
            edited = rec.extension_samples > 0 or bool(rec.applied_delta[0] != 0.0 or rec.applied_delta[1] != 0.0)
            if rt is None or (edited and self._ref_rebase):  # the first cycle, or re-based on the estimate
                r_state = state
            else:
                i = int(round((t - self._ref_t0) / self.config.pattern.T))
                q_r = rt.q[i].copy()
                if self._ref_leak > 0.0:  # q_r <- q_r + leak (q_est - q_r), position and velocity
                    q_r[:2] += self._ref_leak * (state.q[:2] - q_r[:2])
                r_state = CoMState(q=q_r, u_prev=rt.u[i - 1].copy())
            self.reference_trajectory = self.generator.generate(r_state, p_ref, self.n_gen)
            self._ref_t0 = t
        self.trajectory = traj
        self._traj_t0 = t
        self._des_block = p_ref[: self.n_gen + 1].copy()  # the window is a view of a ring
        self._u_prev = traj.u[-1].copy()
        self._refresh_times()
        if self.config.log_cycles:
            self.cycles.append(rec)
        self.cycle_times.append(time.perf_counter() - c_start)
        return rec

    def _generate_from(self, state: CoMState, p_ref: np.ndarray) -> Trajectory:
        """The preview law (Eq. 8) over the cycle's n_gen samples; the generator's unchecked path
        (same arithmetic) when the state was built and checked by :meth:`initial_state`."""
        gen = self.generator
        if self._checked_state and self.n_gen <= gen.SHORT_HORIZON:
            return gen.generate_cycle(state.q, state.u_prev, p_ref, self.n_gen)
        return gen.generate(state, p_ref, self.n_gen)

    def _generate(self, t: float, n: int, state: CoMState) -> tuple[CycleRecord, Trajectory, np.ndarray]:
        """Sample the designed reference once, generate ``n_gen`` samples from ``state``, let the
        adjuster decide on p_gen(k_s + 1), apply its change (with the swing redesign) and regenerate
        only if the plan changed. Returns (record, trajectory, designed reference used)."""
        cfg = self.config
        T = cfg.pattern.T
        lim = cfg.limits
        plan, gains, gen = self.plan, self.gains, self.generator
        ts_l = self._ts_list
        m = int(round((ts_l[n + 1] - t) / T))  # the plan's step times, as floats (unedited here)
        if self._standing[n]:
            phase = None
        else:  # single_support_phase(plan, n, t) on the cached floats
            phase = single_support_fraction(ts_l[n], ts_l[n + 1], plan.T_dl, t)
        p_ref = self.window.at(plan, t)
        traj = self._generate_from(state, p_ref)
        p_next = traj.p_gen[1]
        ctx = AdjustmentContext(
            t=t, state=state, plan=plan, gains=gains, generator=gen, step=n, m=m,
            single_support_phase=phase, p_gen_next=p_next, sole=lim.sole, landing_area=lim.landing_area,
            adjust_window=lim.adjust_window,
        )
        fault = None
        try:
            adj = self.adjuster.adjust(ctx)
            fault = check_adjustment(adj, gains.N)
        except Exception as exc:  # noqa: BLE001 - fault isolation is the point
            fault = f"{type(exc).__name__}: {exc}"
        if fault is not None:
            self.faults.append((t, f"adjuster {getattr(self.adjuster, 'name', '?')!r} at t = {t:.3f} s: {fault}"))
            adj = self._fallback.adjust(ctx)
        requested = np.asarray(adj.delta_next_step, dtype=float).copy()
        r0, r1 = requested.tolist()
        applied = np.zeros(2)
        changed = False  # the footstep moved (applied != 0)
        reduction = 0.0
        nu = int(round(float(adj.extension_samples)))
        sw = swing_for_step(plan, n, self.swings, lim.swing_limits)
        if nu > 0:
            if not plan.is_double_support_step(n):
                nu = int(min(nu, max(0, round((lim.max_step_duration - plan.durations[n]) / T))))
            if nu > 0:
                plan.extend_step(n, nu * T)
                if sw is not None:
                    sw.redesign(t, sw.target, plan.single_support_interval(n)[1])
        if (r0 != 0.0 or r1 != 0.0) and sw is not None and n + 1 < plan.n_steps:
            old = plan.footsteps[n + 1, :2].copy()
            target = lim.landing_area.clip(plan.footsteps[n], old + requested, plan.sides[n + 1])
            res = sw.redesign(t, target, plan.single_support_interval(n)[1])
            applied = res.achieved - old
            if res.limited:
                reduction = float(np.linalg.norm(requested) - np.linalg.norm(applied))
                self.swing_reductions.append((t, n, float(np.linalg.norm(requested)), float(np.linalg.norm(applied))))
            changed = bool(applied[0] != 0.0 or applied[1] != 0.0)
            if changed:
                plan.move_step(n + 1, applied)
        if nu > 0 or changed:
            p_ref = self.window.resample(plan, t)  # an edit: the whole window (it changes from t_{n+1})
            traj = self._generate_from(state, p_ref)
        record = CycleRecord(
            t=t, step=n, m=m, phase=phase, p_gen_next=p_next.copy(),  # a float64 row of the trajectory
            strategy=(Strategy.FAULT if fault else adj.strategy), requested_delta=requested, applied_delta=applied,
            reduction=reduction, extension_samples=nu, fault=fault,
        )
        return record, traj, p_ref

    # ------------------------------------------------------------------------------ 1 ms
    def sample(self, t: float) -> ReferenceSample:
        """The pattern at t (constant jerk within a 10 ms sample, exact:
        :func:`~zmpmpc.control.reference_block.constant_jerk`), with the support, the phase, the footstep of
        the current step, the sole targets (:meth:`configure_samples`) and the un-reset reference
        (:meth:`keep_reference`): a :class:`ReferenceSample`."""
        traj = self.trajectory
        if traj is None:
            raise RuntimeError("no pattern yet: call start() and, online, cycle() first")
        T = self.config.pattern.T
        h_g = self.h_g
        tau_all = t - self._traj_t0
        i = sample_index(tau_all, T, traj.u.shape[0])
        tau = tau_all - i * T
        (x0, x1), (v0, v1), (a0, a1) = traj.q[i].tolist()  # python floats: the arrays' values
        j0, j1 = traj.u[i].tolist()
        cx, vx, pgx, dpx = constant_jerk(x0, v0, a0, j0, tau, h_g)
        cy, vy, pgy, dpy = constant_jerk(x1, v1, a1, j1, tau, h_g)
        f = tau / T
        (d0x, d0y), (d1x, d1y) = self._des_block[i:i + 2].tolist()
        pdes = np.array([designed_between(d0x, d1x, f), designed_between(d0y, d1y, f)])
        n = self.step_index(t)
        plan = self.plan
        ts_l = self._ts_list
        sup, region, phase = self._support.at(plan, ts_l, t, n)
        if self._standing[n]:  # in_single_support(t, n) on the cached step times
            single = False
        else:
            half = plan.T_dl / 2.0
            single = ts_l[n] + half <= t <= ts_l[n + 1] - half
        # the frozen dataclass's fields set at once (its __init__ sets them one by one through object.__setattr__,
        # twice as slow for the 1 ms path); the same object
        s = _new_sample(ReferenceSample)
        s.__dict__.update(t=t, step=n, com=(cx, cy), vel=(vx, vy), zmp_generated=(pgx, pgy),
                          zmp_generated_rate=(dpx, dpy), zmp_designed=pdes, support=sup, region=region, phase=phase,
                          single_support=single, footstep=plan.footsteps[n],
                          feet=self.feet(t, n) if self._sample_feet else None,
                          reference=self.sample_reference(t) if self._keep_ref else None)
        return s

    def sample_reference(self, t: float) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """(CoM, velocity, ZMP) of the un-reset reference pattern at t (:meth:`keep_reference`; the
        constant-jerk interpolation of :meth:`sample`, p = c - (h/g) c''); offline the pattern itself."""
        traj, t0 = (self.reference_trajectory, self._ref_t0) if self.regenerates else (self.trajectory, self._traj_t0)
        if traj is None:
            raise RuntimeError("no reference pattern: keep_reference() before start(), and a cycle() first")
        T = self.config.pattern.T
        h_g = self.h_g
        i = sample_index(t - t0, T, traj.u.shape[0])
        tau = (t - t0) - i * T
        (x0, x1), (v0, v1), (a0, a1) = traj.q[i].tolist()
        j0, j1 = traj.u[i].tolist()
        cx, vx, px, _ = constant_jerk(x0, v0, a0, j0, tau, h_g)
        cy, vy, py, _ = constant_jerk(x1, v1, a1, j1, tau, h_g)
        return (cx, cy), (vx, vy), (px, py)

    def block(self, ts: np.ndarray) -> ReferenceBlock:
        """The reference over the ticks ``ts`` (n,) of one generation period (after its :meth:`cycle`), for a
        plant that advances the period at once: a :class:`~zmpmpc.control.reference_block.ReferenceBlock` of
        the current pattern and plan (valid until the next :meth:`cycle`)."""
        traj = self.trajectory
        if traj is None:
            raise RuntimeError("no pattern yet: call start() and, online, cycle() first")
        return ReferenceBlock(ts, (traj.q, traj.u, self._des_block, self._traj_t0, self.config.pattern.T, self.h_g),
                              self.plan.footsteps, self.step_index, self.support)

    def sample_block(self, ts: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple[int, int]]:
        """:meth:`sample` at every time of ``ts`` (n,) at once: (com, vel, zmp_generated,
        zmp_generated_rate, zmp_designed), each (n, 2) (:meth:`ReferenceBlock.samples
        <zmpmpc.control.reference_block.ReferenceBlock.samples>`: the same constant-jerk interpolation on arrays,
        each element equal to :meth:`sample`'s bit for bit), and the step indices (first, last) of the first
        and the last tick."""
        com, vel, pg, dp, pdes = self.block(ts).samples()
        # the step index is monotone in t: the first and the last tick tell whether it changes
        return com, vel, pg, dp, pdes, (self.step_index(float(ts[0])), self.step_index(float(ts[-1])))

    def support(self, t: float, n: int | None = None) -> tuple[ConvexPolygon, ConvexPolygon, str]:
        """(support polygon, fall region, phase) of the plan at t (see :class:`SupportTracker`)."""
        # the cached step times as Python floats: the same comparisons as on the array, without numpy scalars
        return self._support.at(self.plan, self._ts_list, t, self.step_index(t) if n is None else n)

    def feet(self, t: float, n: int | None = None) -> FeetSample:
        """Sole targets at t: stance feet at the plan's footsteps (flat), the swing foot on its
        :class:`~zmpmpc.swing.SwingTrajectory` (x, y) with the vertical bump
        h_s (1 - cos 2 pi s) / 2 of apex ``swing_limits.height`` and a (1 - cos pi s) / 2 heading blend."""
        plan = self.plan
        n = self.step_index(t) if n is None else n
        stance_side = plan.sides[n]
        other = "left" if stance_side == "right" else "right"
        sx, sy, syaw = plan.footsteps[n].tolist()  # python floats: the same values as the array's
        pos = {stance_side: np.array([sx, sy, 0.0])}
        yaw = {stance_side: syaw}
        # plan.swing_foot(n) as python floats
        F = plan.footsteps
        if not (type(n) is int and 0 <= n < F.shape[0]):
            plan.swing_foot(n)  # its check of n (raises for an invalid step index)
        start_row = plan.initial_swing if n == 0 else F[n - 1]
        start = start_row.tolist()
        end = F[n + 1].tolist() if n + 1 < F.shape[0] else start
        lim = self.config.limits.swing_limits
        sw = swing_for_step(plan, n, self.swings, lim)
        if sw is None:
            pos[other] = np.array([start[0], start[1], 0.0])
            yaw[other] = float(start[2])
            return FeetSample(pos, yaw, None, None)
        xy = sw.position(t)
        a, b = sw.t_liftoff, sw.t_touchdown
        s = 0.0 if t <= a else 1.0 if t >= b else (t - a) / (b - a)
        z = lim.height * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))
        pos[other] = np.array([xy[0], xy[1], z])
        yaw[other] = float(start[2] + (end[2] - start[2]) * (0.5 - 0.5 * math.cos(math.pi * s)))
        return FeetSample(pos, yaw, stance_side if 0.0 < s < 1.0 else None, sw)

