"""The closed loop of Fig. 3 for any plant: the pattern controller over a plant adapter.

A plant adapter is the robot as the controller sees it, with one small interface
(:class:`Plant`): ``start`` (reset from a :class:`PlantSetup`, and the initial CoM state), ``estimate``
(the estimated actual state for the 20 ms generation), ``apply`` (the 1 ms reactive layer: the
reference sample -> the actuation command: a demanded ZMP on the LIPM plant; stabiliser and whole-body
IK on the MuJoCo HRP-2), ``step`` (advance the physics by dt, read the sensors, update the estimator),
the fall checks and the plant's own logs. :func:`closed_loop` drives a :class:`PatternController` and
a :class:`Plant` and returns one :class:`RunResult` with one status vocabulary (:class:`Status`).

The adapter never sees the controller (generation apart from execution, as PlaCo's ``Trajectory``):
the driver hands it a :class:`PlantSetup` at the start, a
:class:`~zmpmpc.control.controller.ReferenceSample` every tick (the pattern, the support polygon and
phase, the feet, the un-reset reference), a :class:`~zmpmpc.control.reference_block.ReferenceBlock`
per generation period to a plant that advances blocks (:class:`AdvancesBlocks`) and the final support
polygon at the end. What a plant wants in its samples it declares (:class:`DeclaresSampleNeeds`).

Adding a plant (a different robot model) means writing one adapter; see docs/ARCHITECTURE.md.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, Callable, Protocol, cast, runtime_checkable


import numpy as np

from zmpmpc.footsteps import FootstepPlan
from zmpmpc.generator import CoMState
from zmpmpc.control.controller import CycleRecord, FeetSample, PatternController, ReferenceSample, StateEstimate
from zmpmpc.control.config import PatternConfig
from zmpmpc.control.reference_block import ReferenceBlock
from zmpmpc.control.support import ConvexPolygon


class Status(str, Enum):
    """Outcome of a run: ``ok`` (walked the plan and ended standing), ``fallen`` (a fall criterion
    fired, or it did not end standing), ``error`` (the plant itself failed: non-finite physics, an
    exception in the 1 ms layer; the logs up to then are kept)."""

    OK = "ok"
    FALLEN = "fallen"
    ERROR = "error"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class PlantSetup:
    """What a plant is given at the start of a run (:meth:`Plant.start`) instead of the controller.

    Attributes:
        plan: the designed footstep plan (the controller's copy of it, never changed; the current
            plan's data reach the plant through the samples).
        pattern: the pattern settings (T, h, g, gen_period, ...).
        regenerates: whether the controller regenerates online (False: the offline pattern).
        feet: the sole targets at the plan's t0 in step 0 (a new object the plant may change), or None
            when the plant declared it needs no feet (:class:`SampleNeeds`).
    """

    plan: FootstepPlan
    pattern: PatternConfig
    regenerates: bool
    feet: FeetSample | None

    @classmethod
    def of(cls, controller: PatternController, feet: bool = True) -> "PlantSetup":
        """The setup of a run of ``controller`` (the feet at t0 when ``feet``)."""
        plan = controller.plan_initial
        return cls(plan=plan, pattern=controller.config.pattern, regenerates=controller.regenerates,
                   feet=controller.feet(plan.t0, 0) if feet else None)


@dataclass(frozen=True)
class SampleNeeds:
    """What a plant asks of the reference samples (:class:`DeclaresSampleNeeds`).

    Attributes:
        feet: the sole targets in every sample (:attr:`ReferenceSample.feet`; False: None, cheaper).
        reference: keep the un-reset reference pattern (:meth:`PatternController.keep_reference`) and put
            it in every sample (:attr:`ReferenceSample.reference`), with ``reference_rebase``
            (``rebase_on_edit``) and ``reference_leak`` (``leak``).
        estimate_sample: the driver calls ``plant.estimate(ref)`` with the sample at the plant's time
            (None before the first pattern) instead of ``plant.estimate()``.
    """

    feet: bool = True
    reference: bool = False
    reference_rebase: bool = True
    reference_leak: float = 0.0
    estimate_sample: bool = False


@runtime_checkable
class DeclaresSampleNeeds(Protocol):
    """Optional: a plant that declares what its samples must carry (default: ``SampleNeeds()``, the feet and
    no reference). :class:`LoopRun` asks it before :meth:`Plant.start` and configures the controller."""

    def sample_needs(self, regenerates: bool) -> SampleNeeds: ...


@runtime_checkable
class AdvancesBlocks(Protocol):
    """Optional: a plant that can advance a whole generation period at once where its 1 ms layer is linear
    (the LIPM adapter). ``advance_block(k, block, K)`` advances ticks k .. k + n - 1 of ``K`` (``block.ts``)
    and returns the (designed, generated) ZMP (n, 2) for the driver's logs, or None without changing
    anything (the driver then steps the block per tick). An ``advance_block`` attribute set to None
    declines every block."""

    def advance_block(self, k: int, block: ReferenceBlock, K: int) -> tuple[np.ndarray, np.ndarray] | None: ...


def configure_for(controller: PatternController, plant: Any) -> PlantSetup:
    """Configure ``controller`` for what ``plant`` declares (:class:`DeclaresSampleNeeds`: the feet in the
    samples, the un-reset reference) and return the plant's :class:`PlantSetup`."""
    needs = plant.sample_needs(controller.regenerates) if isinstance(plant, DeclaresSampleNeeds) else SampleNeeds()
    controller.configure_samples(feet=needs.feet)
    if needs.reference:
        controller.keep_reference(True, needs.reference_rebase, needs.reference_leak)
    return PlantSetup.of(controller, feet=needs.feet)


def _old_forms(plant: Any) -> tuple[bool, bool]:
    """(start takes the controller, end_reason takes no argument): the plant protocol of 0.2.0's
    first form (deprecated), told by ``start``'s first parameter name and ``end_reason``'s arity."""
    import inspect

    try:
        first = next(iter(inspect.signature(plant.start).parameters), "")
    except (TypeError, ValueError):
        first = ""
    try:
        no_arg = len(inspect.signature(plant.end_reason).parameters) == 0
    except (TypeError, ValueError):
        no_arg = False
    return first in ("controller", "ctl"), no_arg


@runtime_checkable
class Plant(Protocol):
    """What :func:`closed_loop` needs from a plant (see module docstring).

    Attributes:
        dt: the reactive layer's period [s] (1 ms); it divides the preview sample T.
        fall_every: check the fall criteria every this many ticks.
        time: the plant's clock [s], in the plan's time base.
    """

    dt: float
    fall_every: int

    @property
    def time(self) -> float:
        """The plant's clock [s] (the plan's time base)."""

    def start(self, setup: PlantSetup, n_ticks: int) -> CoMState:
        """Reset for a run of ``n_ticks`` ticks from the plan's t0 (``setup``: the designed plan, the pattern
        settings, the feet at t0); return the initial CoM state. (A ``start(controller, n_ticks)``, the
        first form, still runs for one release, with a DeprecationWarning.)"""

    def estimate(self) -> StateEstimate:
        """The estimated actual state now (for :meth:`PatternController.cycle`); with
        ``SampleNeeds.estimate_sample``, ``estimate(ref)``: ref the sample at the plant's time, or None."""

    def apply(self, k: int, ref: ReferenceSample) -> None:
        """The 1 ms layer at tick k: turn the reference sample (the pattern, the support polygon and fall
        region, the phase, the feet and the un-reset reference as declared) into the actuation command."""

    def step(self, k: int) -> None:
        """Advance the physics by dt, read the sensors, update the estimator, log tick k."""

    def fall_reason(self, k: int, ref: ReferenceSample) -> str | None:
        """Why the robot is falling now (a full sentence with the time), or None."""

    def end_reason(self, final_support: ConvexPolygon) -> str | None:
        """At the end of the run: why it did not end standing (``final_support``: the support polygon of
        the final plan's last step at the plant's time), or None."""

    def signals(self, n: int) -> dict[str, Any]:
        """The plant's logs of the first ``n`` ticks: at least ``com``, ``vel``, ``zmp_measured``,
        ``zmp_demanded``, ``capture_point`` ((n, 2) arrays each); more arrays under their own names, and
        optionally ``_timings`` (a dict[str, float], wall time per component [s], not an array: hence
        the ``Any`` values)."""


@runtime_checkable
class SharesOnCopy(Protocol):
    """The optional copy hints of a controller or plant for :meth:`LoopRun.snapshot` (each one alone: ``isinstance``
    asks for the one method): the objects never changed after their creation, which a copy shares."""

    def immutable_parts(self) -> list: ...


@runtime_checkable
class CopiesShallow(Protocol):
    """Optional copy hint: the lists whose items are shared objects, which a copy copies shallowly."""

    def shallow_parts(self) -> list: ...


@runtime_checkable
class AfterCopy(Protocol):
    """Optional copy hook: called on the copy after :meth:`LoopRun.snapshot` (rebuild views, caches)."""

    def after_copy(self) -> None: ...


#: the signals every plant logs (moved from ``signals`` into the :class:`RunResult` fields)
COMMON_SIGNALS = ("com", "vel", "zmp_measured", "zmp_demanded", "capture_point")


@dataclass(repr=False)
class RunResult:
    """Outcome and logs of one closed-loop run, for any plant.

    Attributes:
        status: :class:`Status` (compares equal to 'ok', 'fallen', 'error').
        reason: why the status is not 'ok' ('' when it is).
        t_end: time the run stopped [s].
        t: (K,) plant times [s] (1 ms).
        com, vel: (K, 2) CoM position / velocity of the plant (its physics, not the estimate).
        zmp_designed, zmp_generated, zmp_measured, zmp_demanded: (K, 2) the paper's three ZMP
            signals (Sec. IV) plus the 1 ms layer's demand.
        capture_point: (K, 2) xi = c + c' / omega of the plant.
        signals: plant-specific (K, ...) logs, e.g. ``saturated`` (LIPM), ``com_target``,
            ``com_estimated``, ``com_true``, ``feet_target``, ``feet_actual``, ``support_margin``,
            ``single_support`` (MuJoCo HRP-2).
        cycles: per-generation records; faults: (t, message) of every adjuster fault.
        plan_initial, plan_final: the designed plan and the plan after all changes.
        swing_reductions: (t, step, requested |delta|, achieved |delta|) of every clipped redesign.
        adjuster: adjuster name ('offline' without regeneration).
        plant: the plant's name ('lipm', 'mujoco').
        wall_time: wall-clock duration of the run [s]; cycle_times: per generation cycle [s].
        timings: plant-specific wall time per component [s] (e.g. 'physics', 'ik').
    """

    status: Status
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
    signals: dict[str, np.ndarray]
    cycles: list[CycleRecord]
    faults: list[tuple[float, str]]
    plan_initial: FootstepPlan
    plan_final: FootstepPlan
    swing_reductions: list[tuple[float, int, float, float]]
    adjuster: str
    plant: str
    wall_time: float
    cycle_times: np.ndarray
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def saturated(self) -> np.ndarray:
        """Deprecated (0.2.0): ``signals["saturated"]``, the LIPM plant's ZMP-saturation flags."""
        import warnings

        warnings.warn("RunResult.saturated is deprecated: use RunResult.signals['saturated']",
                      DeprecationWarning, stacklevel=2)
        return self.signals["saturated"]

    @property
    def survived(self) -> bool:
        """True when the run ended with status 'ok'."""
        return self.status == Status.OK

    @property
    def sim_time(self) -> float:
        """Simulated time covered by the logs [s]."""
        return float(self.t[-1] - self.t[0]) if self.t.size > 1 else 0.0

    def __repr__(self) -> str:
        return (f"RunResult(plant={self.plant!r}, adjuster={self.adjuster!r}, status={str(self.status)!r}, "
                f"t_end={self.t_end:.3f}, samples={self.t.size}, cycles={len(self.cycles)}, "
                f"faults={len(self.faults)}, wall_time={self.wall_time:.2f})")

    def strategies_used(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self.cycles:
            out[c.strategy] = out.get(c.strategy, 0) + 1
        return out

    def walking_mask(self) -> np.ndarray:
        """Samples from the first lift-off to the last touchdown of the *final* plan."""
        p = self.plan_final
        swings = [n for n in range(p.n_steps) if not p.is_double_support_step(n)]
        if not swings:
            return np.zeros_like(self.t, dtype=bool)
        a = p.single_support_interval(swings[0])[0]
        b = p.single_support_interval(swings[-1])[1]
        return (self.t >= a) & (self.t <= b)

    def zmp_error(self, mask: np.ndarray | None = None) -> dict[str, float]:
        """|measured - generated| ZMP [m] (median, p95, max, n) over ``mask`` (default: walking)."""
        m = self.walking_mask() if mask is None else mask
        e = np.linalg.norm(self.zmp_measured - self.zmp_generated, axis=1)[m]
        e = e[np.isfinite(e)]
        if e.size == 0:
            return {"median": math.nan, "p95": math.nan, "max": math.nan, "n": 0}
        return {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)), "max": float(e.max()),
                "n": int(e.size)}

    def inside_fraction(self, margin: float = 0.0, mask: np.ndarray | None = None) -> float:
        """Fraction of samples (default: walking) with the measured ZMP inside the contact support
        polygon by at least ``margin`` [m] (needs the ``support_margin`` signal, else NaN)."""
        s = self.signals.get("support_margin")
        if s is None:
            return math.nan
        m = self.walking_mask() if mask is None else mask
        s = s[m]
        s = s[np.isfinite(s)]
        return float(np.mean(s >= margin)) if s.size else math.nan

    def summary(self) -> dict[str, Any]:
        """Key numbers (JSON-serialisable)."""
        fs = (self.plan_final.footsteps[:, :2] - self.plan_initial.footsteps[:, :2]
              if self.plan_final.n_steps == self.plan_initial.n_steps else np.zeros((1, 2)))
        out: dict[str, Any] = {
            "status": str(self.status),
            "reason": self.reason,
            "t_end": round(self.t_end, 6),
            "plant": self.plant,
            "adjuster": self.adjuster,
            "strategies": self.strategies_used(),
            "faults": len(self.faults),
            "total_extension_s": round(
                float(np.sum(self.plan_final.durations) - np.sum(self.plan_initial.durations)), 6),
            "footstep_changes": int(sum(1 for c in self.cycles if np.any(c.applied_delta != 0))),
            "max_footstep_change_m": float(np.max(np.linalg.norm(fs, axis=1))),
            "swing_reduction_m": float(sum(r[2] - r[3] for r in self.swing_reductions)),
            "sim_time_s": round(self.sim_time, 6),
            "wall_time_s": self.wall_time,
            "real_time_factor": self.sim_time / self.wall_time if self.wall_time > 0 else math.nan,
            "zmp_error_measured_vs_generated_m": self.zmp_error(),
            "cycle_time_median_ms": float(np.median(self.cycle_times) * 1e3) if self.cycle_times.size else math.nan,
        }
        if "support_margin" in self.signals:
            out["zmp_inside_support_fraction"] = self.inside_fraction()
            out["zmp_inside_support_fraction_10mm"] = self.inside_fraction(0.01)
        if self.timings:
            ticks = max(1, self.t.size)
            out["timing_per_tick_ms"] = {k: v / ticks * 1e3 for k, v in self.timings.items()}
        return out


class LoopRun:
    """One closed-loop run of Fig. 3 that can be paused at a generation-cycle boundary, copied and
    resumed: :func:`closed_loop` is ``LoopRun(...).advance()`` then :meth:`result`.

    The run's whole state is this object (the controller, the plant adapter, the tick counter and
    the driver's logs), so ``copy.deepcopy`` of a paused run (:meth:`snapshot`) continues exactly as
    the original would: a run resumed from a snapshot performs the same floating-point operations in
    the same order as an uninterrupted one and its :class:`RunResult` is equal bit for bit (except
    ``wall_time`` and ``cycle_times``). The push tables use it to run the part of a rollout before the
    push once and every bisection rollout from a copy (:mod:`zmpmpc.studies.push_table`)."""

    def __init__(self, controller: PatternController, plant: Plant, t_stop: float, plant_name: str,
                 wall0: float | None = None, on_tick: Callable[[int, float], None] | None = None) -> None:
        self.wall0 = time.perf_counter() if wall0 is None else wall0
        self.controller, self.plant, self.plant_name, self.on_tick = controller, plant, plant_name, on_tick
        plan = controller.plan
        dt = plant.dt
        pc = controller.config.pattern
        ms_per_T = pc.T / dt
        if abs(ms_per_T - round(ms_per_T)) > 1e-9:
            raise ValueError(f"plant dt = {dt} must divide the preview sample T = {pc.T}")
        self.dt = dt
        self.gen_every = int(round(pc.gen_period / dt))
        self.t0 = plan.t0
        self.K = K = int(math.floor((t_stop - self.t0) / dt + 1e-9)) + 1
        #: the loop times t0 + k dt of every tick (the same elementwise products and sums as per block)
        self.ts = self.t0 + np.arange(K) * dt
        old_start, self._old_end = _old_forms(plant)
        self._estimate_sample = False
        if old_start:
            import warnings

            warnings.warn(f"{type(plant).__name__}.start(controller, n_ticks) is deprecated: a plant's start takes "
                          "a PlantSetup (zmpmpc.control.closed_loop.PlantSetup) and reads the controller's data "
                          "in the reference samples; the old form goes in 0.3", DeprecationWarning, stacklevel=3)
            state0 = cast(Any, plant).start(controller, K)

        else:
            if isinstance(plant, DeclaresSampleNeeds):
                self._estimate_sample = plant.sample_needs(controller.regenerates).estimate_sample
            state0 = plant.start(configure_for(controller, plant), K)
        # the generation cycles' times, t0 + k dt as advance() computes them (numpy's elementwise k * dt and t0 + x
        # are Python's)
        controller.start(state0, t_stop, cycle_times=self.ts[::self.gen_every].tolist())
        # the logged tick times: t0 + k dt, the value the per-tick path writes (Python's k * dt and t0 + x
        # are numpy's elementwise ones), filled up front so that a block need not copy its times
        self.log_t = self.ts.copy()
        self.des = np.full((K, 2), np.nan)
        self.gen = np.full((K, 2), np.nan)
        self.status, self.reason = Status.OK, ""
        self.k = 0
        self.k_done = 0
        self.ended = False

    def tick_of(self, t: float) -> int:
        """The last generation-cycle boundary tick k (a multiple of ``gen_every``) whose time
        t0 + k dt is <= t: pausing there (:meth:`advance` with ``k_pause``) runs no tick at or after t."""
        k = int(math.floor((t - self.t0) / self.dt + 1e-9))
        return max(0, min(self.K, k - k % self.gen_every))

    def snapshot(self) -> "LoopRun":
        """An independent copy of this (paused) run: ``copy.deepcopy`` (class docstring)."""
        import copy

        # objects never changed after their creation (configurations, gains, polygons, finished cycle
        # records: the parts' ``immutable_parts()``) are shared by the copy instead of copied
        # and lists whose items are such objects (``shallow_parts()``) are copied shallowly
        memo: dict[int, Any] = {id(self.ts): self.ts}
        for part in (self.controller, self.plant):
            for obj in (part.immutable_parts() if isinstance(part, SharesOnCopy) else ()):
                memo[id(obj)] = obj
            for obj in (part.shallow_parts() if isinstance(part, CopiesShallow) else ()):
                memo[id(obj)] = copy.copy(obj)
        twin = copy.deepcopy(self, memo)
        for part in (twin.controller, twin.plant):
            if isinstance(part, AfterCopy):
                part.after_copy()
        return twin

    def advance(self, k_pause: int | None = None) -> bool:
        """Run generation periods until tick ``k_pause`` (None: the end; a multiple of ``gen_every``
        stops before that cycle) or until the run ends; True when it has ended (then :meth:`result`)."""
        controller, plant = self.controller, self.plant
        K, t0, dt, gen_every = self.K, self.t0, self.dt, self.gen_every
        log_t, des, gen = self.log_t, self.des, self.gen
        regen = controller.regenerates
        fall_every = int(plant.fall_every)
        on_tick = self.on_tick
        status, reason = self.status, self.reason
        k_done = self.k_done
        k_end = K if k_pause is None else min(K, int(k_pause))
        # a plant that can advance a whole generation period at once (``advance_block``, e.g. the LIPM
        # adapter) is asked to, block by block; it declines (None) when the block is not linear and the
        # block is then stepped per tick below, exactly as without it
        block = plant.advance_block if on_tick is None and isinstance(plant, AdvancesBlocks) else None
        k = self.k
        while k < k_end:
            t = t0 + k * dt
            if regen and k % gen_every == 0:
                controller.cycle(t, self._estimate(controller, plant))
            k_stop = min(K, k + gen_every - k % gen_every)
            if block is not None:
                logged = block(k, controller.block(self.ts[k:k_stop]), K)
                if logged is not None:  # log_t[k:k_stop] is ts already (it starts as a copy of self.ts)
                    des[k:k_stop], gen[k:k_stop] = logged
                    k = k_done = k_stop
                    continue
            for k in range(k, k_stop):
                t = t0 + k * dt
                ref = controller.sample(t)
                try:
                    plant.apply(k, ref)
                    log_t[k] = t
                    des[k] = ref.zmp_designed
                    gen[k] = ref.zmp_generated
                    plant.step(k)
                except Exception as exc:  # noqa: BLE001 - the run reports it and keeps its logs
                    status, reason = Status.ERROR, f"t = {t:.3f} s: the plant failed: {type(exc).__name__}: {exc}"
                    k_done = k + 1
                    log_t[k] = t
                    break
                k_done = k + 1
                if on_tick is not None:
                    on_tick(k, t)
                if k % fall_every == 0 or k == K - 1:
                    why = plant.fall_reason(k, ref)
                    if why is not None:
                        status, reason = Status.FALLEN, why
                        break
            if status != Status.OK:
                break
            k = k_stop
        self.k, self.k_done, self.status, self.reason = k, k_done, status, reason
        self.ended = status != Status.OK or k >= K
        return self.ended

    def _estimate(self, controller: PatternController, plant: Plant) -> StateEstimate:
        """The plant's estimate for the cycle (with the sample at its time when it declared
        ``estimate_sample``)."""
        if not self._estimate_sample:
            return plant.estimate()
        ref = controller.sample(plant.time) if controller.trajectory is not None else None
        return cast(Any, plant).estimate(ref)

    def result(self) -> RunResult:
        """The :class:`RunResult` of the ended run (after the end criterion); a ValueError before the end."""
        if not self.ended:
            raise ValueError(f"the run has not ended: tick {self.k} of {self.K} (call advance() first)")
        plant, controller = self.plant, self.controller
        if self.status == Status.OK:
            if self._old_end:
                why = cast(Any, plant).end_reason()
            else:
                why = plant.end_reason(controller.support(plant.time, controller.plan.n_steps - 1)[0])
            if why is not None:
                self.status, self.reason = Status.FALLEN, why
        k_done = self.k_done
        sig = plant.signals(k_done)
        common = {name: sig.pop(name) for name in COMMON_SIGNALS}
        timings: dict[str, float] = sig.pop("_timings", {})
        return RunResult(
            status=self.status, reason=self.reason, t_end=float(plant.time), t=self.log_t[:k_done].copy(),
            zmp_designed=self.des[:k_done], zmp_generated=self.gen[:k_done], signals=sig,
            cycles=controller.cycles, faults=controller.faults, plan_initial=controller.plan_initial,
            plan_final=controller.plan, swing_reductions=controller.swing_reductions,
            adjuster=controller.adjuster_name, plant=self.plant_name, wall_time=time.perf_counter() - self.wall0,
            cycle_times=np.array(controller.cycle_times), timings=timings, **common,
        )


def closed_loop(controller: PatternController, plant: Plant, t_stop: float, plant_name: str,
                wall0: float | None = None, on_tick: Callable[[int, float], None] | None = None) -> RunResult:
    """Run ``controller`` on ``plant`` from the plan's t0 to ``t_stop`` (Fig. 3): every
    ``gen_period`` a generation cycle from ``plant.estimate()``, every dt the reference sample into
    ``plant.apply`` and ``plant.step``; the fall criteria every ``plant.fall_every`` ticks and the
    end criterion after the last tick. An exception in the plant ends the run with status 'error'
    and keeps the logs; an adjuster's exception never does (the controller isolates it).
    ``on_tick(k, t)`` is called after every tick (progress bars, video frames). :class:`LoopRun` is
    the same run, pausable and copyable."""
    r = LoopRun(controller, plant, t_stop, plant_name, wall0=wall0, on_tick=on_tick)
    r.advance()
    return r.result()
