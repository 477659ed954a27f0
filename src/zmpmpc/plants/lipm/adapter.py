"""The LIPM plant as a plant adapter of the pattern controller, and :func:`run`.

The controller (:class:`~zmpmpc.control.controller.PatternController`) generates every 20 ms from
the *estimated* state; this module's :class:`LIPMAdapter` is the robot below it (Fig. 3):

* **Reactive feedback**, every 1 ms: the reference sample is tracked with the ZMP / CoM feedback of
  Kajita et al. (IROS 2010)

      p_d = p_gen + k1 (c_gen - c) + k2 (v_gen - v) + k3 (p_gen - p),

  whose gains place the closed-loop poles of the LIPM (+ ZMP lag) error dynamics
  (:func:`~zmpmpc.zmp_feedback.feedback_gains`; with h = 0.8 m, lag 0.04 s, poles -13, -3.5,
  -4 1/s this reproduces the published k1 = -1.414, k2 = -0.404, k3 = -0.18). With a ZMP lag tau the
  demand also carries the feedforward tau dp_gen/dt so that the lagged ZMP follows p_gen.
* **The plant**: :class:`~zmpmpc.plants.lipm.plant.LIPMPlant` (ZMP saturated on the plan's support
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

import ctypes
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence, cast


import numpy as np

from zmpmpc._ckernel import address
from zmpmpc._validate import finite_array, positive
from zmpmpc.adjusters.base import Adjuster
from zmpmpc.footsteps import FootstepPlan
from zmpmpc.generator import CoMState
from zmpmpc.control.closed_loop import LoopRun, PlantSetup, RunResult, SampleNeeds, Status, configure_for
from zmpmpc.control.config import ControllerConfig, RunConfig
from zmpmpc.control.controller import (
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
from zmpmpc.zmp_feedback import feedback_gains, zmp_demand
from zmpmpc.plants.lipm.plant import CoMShift, Disturbance, Force, LIPMPlant, PlantConfig, VelocityChange
from zmpmpc.control.reference_block import ReferenceBlock
from zmpmpc.control.support import ConvexPolygon

__all__ = [
    "LIPMAdapter", "LoopConfig", "LoopRun", "RunResult", "Status", "CycleRecord", "run", "start_run",
    "feedback_gains",
    "interpolate_sample", "single_support_phase", "swing_for_step", "validate_plan", "MAX_DELTA_PER_CYCLE",
]


def _address(name: str, a: np.ndarray, dtype: type = np.float64, shape: tuple[int | None, ...] | None = None) -> int:
    """The address of array ``a``'s data for the compiled block, after the checks of :func:`zmpmpc._ckernel.address`
    (a C-contiguous array of ``dtype`` and ``shape``, None entries free; else a ValueError naming ``name``), taken
    through ``ctypes.c_char.from_buffer`` when writable (3x cheaper than ``ndarray.ctypes.data``)."""
    if not (isinstance(a, np.ndarray) and a.dtype == dtype and a.flags.c_contiguous and shape is not None
            and a.ndim == len(shape) and all(s is None or s == d for s, d in zip(shape, a.shape))):
        return address(name, a, dtype, shape)  # raises, naming the array, when a check fails
    try:
        return ctypes.addressof(ctypes.c_char.from_buffer(cast(Any, a)))
    except (TypeError, ValueError):
        return a.ctypes.data


def polygon_edges(poly: ConvexPolygon) -> tuple[tuple[float, float, float, float, float], ...]:
    """The segments that :meth:`ConvexPolygon.project` projects on, as (a_x, a_y, d_x, d_y, |d|^2)
    with d = b - a, computed as there: every edge of a polygon with area, the one segment of two
    vertices, none for a point."""
    V = poly.vertex_list
    n = len(V)
    out = []
    for i in (range(n) if n >= 3 else range(1 if n == 2 else 0)):
        a, b = V[i], V[(i + 1) % n]
        ax, ay = a
        dx, dy = b[0] - ax, b[1] - ay
        out.append((ax, ay, dx, dy, dx * dx + dy * dy))
    return tuple(out)


def project_fast(x: float, y: float, hp: tuple, edges: tuple, v0: tuple[float, float]) -> tuple[float, float]:
    """:meth:`ConvexPolygon.project` with its edges precomputed (:func:`polygon_edges`): the same
    operations in the same order (inside test n . p - d > 1e-12 on the half-planes ``hp``, then the
    nearest point over the segments, t = clip(((p - a) . d) / |d|^2, 0, 1), q = a + t d, the first
    smallest |p - q|^2), so the result is the same bit for bit; ``v0`` is the first vertex."""
    if hp:
        for nx, ny, d in hp:
            if nx * x + ny * y - d > 1e-12:
                break
        else:
            return x, y
    if not edges:
        return v0
    bx, by, bd = v0[0], v0[1], math.inf
    for ax, ay, dx, dy, L2 in edges:
        t = 0.0 if L2 == 0.0 else max(0.0, min(1.0, ((x - ax) * dx + (y - ay) * dy) / L2))
        qx, qy = ax + t * dx, ay + t * dy
        d2 = (x - qx) ** 2 + (y - qy) ** 2
        if d2 < bd:
            bx, by, bd = qx, qy, d2
    return bx, by


@dataclass(frozen=True)
class LoopConfig(RunConfig):
    """Settings of a run on the LIPM plant: the controller's tree plus the LIPM 1 ms layer.

    Attributes:
        controller: pattern (T, h, g, R1, R2, N, gen_period, regenerate, acceleration_estimate),
            step limits (sole, landing area, swing limits, duration range) and cycle logging.
        feedback: enable the 1 ms ZMP / CoM feedback.
        feedback_poles: closed-loop poles of the feedback (None = Kajita 2010, see
            :func:`~zmpmpc.zmp_feedback.feedback_gains`).
        lag_feedforward: with a ZMP lag tau, demand p_gen + tau dp_gen/dt.
        estimator_tau: time constant of the complementary state estimator [s], used when the
            plant has sensor noise (without noise the estimate is the measurement).
        settle_time: the run continues this long after the plan's end [s]; the robot must end
            standing (capture point inside the final support polygon, within ``stand_tol``).
        stand_tol: tolerance of the final standing check [m].
        block_steps: advance the 1 ms layer one generation period (20 ms) per call where it is
            linear (:meth:`LIPMAdapter.advance_block`; the logs are identical bit for bit); False
            steps every millisecond through ``apply`` / ``step`` (the reference path of the tests).
        compiled: without sensor noise, advance the blocks with the compiled kernel
            (:mod:`zmpmpc.plants.lipm._block_kernel`, same operations, logs identical bit for bit) when a C
            compiler is available; False (or ``ZMPMPC_NO_KERNEL=1``) keeps the Python form.

    ``LoopConfig.of(regenerate=False, N=320, ...)`` builds one with any field of the tree set by name.
    """

    controller: ControllerConfig = field(default_factory=ControllerConfig)
    feedback: bool = True
    feedback_poles: tuple[float, ...] | None = None
    lag_feedforward: bool = True
    estimator_tau: float = 0.03
    settle_time: float = 1.5
    stand_tol: float = 0.005
    block_steps: bool = True
    compiled: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.controller, ControllerConfig):
            raise ValueError(f"LoopConfig.controller must be a ControllerConfig, got {self.controller!r}")
        positive("settle_time", self.settle_time)
        positive("stand_tol", self.stand_tol)
        positive("estimator_tau", self.estimator_tau)



class LIPMAdapter:
    """The LIPM plant, its estimator and its 1 ms feedback behind the :class:`~zmpmpc.control.
    closed_loop.Plant` interface (module docstring). It holds no controller: the driver hands it a
    :class:`~zmpmpc.control.closed_loop.PlantSetup` at the start, a reference sample every tick and a
    :class:`~zmpmpc.control.reference_block.ReferenceBlock` per generation period."""

    fall_every = 5

    def __init__(self, loop: LoopConfig, plant_config: PlantConfig, disturbances: Sequence[Disturbance] = (),
                 seed: int = 0, initial_com: np.ndarray | None = None) -> None:
        self.loop = loop
        self.pc = plant_config
        self.dt = plant_config.dt
        self.disturbances = tuple(disturbances)
        self.seed = seed
        self.initial_com = None if initial_com is None else finite_array("initial_com", initial_com, (2,))
        #: (the controller's ``support``, the last step) of a run started by the deprecated
        #: ``start(controller, n_ticks)`` for ``end_reason()`` without its argument (else None)
        self._legacy_final_support: tuple[Callable[[float, int], tuple], int] | None = None
        if not loop.block_steps:
            self.advance_block = None  # type: ignore[assignment]  # closed_loop then steps every tick

    @property
    def time(self) -> float:
        return float(self.plant.t)

    def sample_needs(self, regenerates: bool) -> SampleNeeds:
        """The LIPM's 1 ms layer reads the pattern, the support polygon and fall region and the footstep of
        the step: no sole targets, no un-reset reference (:class:`~zmpmpc.control.closed_loop.SampleNeeds`)."""
        return SampleNeeds(feet=False)

    def immutable_parts(self) -> list:
        """What a copy of this adapter may share (:meth:`~zmpmpc.control.closed_loop.LoopRun.snapshot`):
        the configurations, the disturbances (frozen) and the polygons (frozen) with their edge data."""
        out: list = [self.loop, self.pc, *self.disturbances]
        for ent in getattr(self, "_edges", {}).values():
            out += ent
        for ent in getattr(self, "_karr", {}).values():
            out += ent
        if getattr(self, "_kpacked", None) is not None:
            out.append(self._kpacked)  # a ctypes function: shared, it cannot be copied
        if getattr(self, "_kmv", None) is not None:
            out += self._kmv  # memoryviews cannot be copied: after_copy() makes the copy's own
        if getattr(self, "plant", None) is not None and not self.noisy:
            out.append(self.plant.rng)  # never drawn from without sensor noise (LIPMPlant.measure)
        for poly in (getattr(self, "_support", None), getattr(self, "_region", None)):
            if poly is not None:
                out.append(poly)
        return out

    def add_disturbances(self, disturbances: Sequence[Disturbance]) -> None:
        """Add disturbances to a started run (a paused :class:`~zmpmpc.control.closed_loop.LoopRun`
        or its snapshot) that begin after every tick run so far.

        A force F acts at a tick of plant time t when F.t <= t + 1e-12 < F.t + duration, an impulse
        when its time <= t + 1e-9 (:meth:`LIPMPlant.step`, :meth:`advance_block`); the ticks run so far
        have t <= plant.t - dt. A disturbance with time > plant.t - dt / 2 therefore acted on none of
        them: before it, a run that had it from the start did exactly what this one did (its terms
        were zero: e = p - 0 / (M w^2) = p), so adding it now gives that run bit for bit. An earlier
        time raises a ValueError."""
        plant = getattr(self, "plant", None)
        if plant is None:
            raise ValueError("add_disturbances needs a started run (LoopRun, after start())")
        t_min = plant.t - 0.5 * self.dt
        for d in disturbances:
            if not isinstance(d, (CoMShift, VelocityChange, Force)):
                raise ValueError(f"disturbances must be CoMShift, VelocityChange or Force, got {d!r}")
            if not d.t > t_min:
                raise ValueError(f"disturbance time must be > {t_min:.6f} s (after the ticks already run), "
                                 f"got {d.t!r}")
        plant.add_disturbances(disturbances)
        self.disturbances = self.disturbances + tuple(disturbances)

    def start(self, setup: PlantSetup, n_ticks: int) -> CoMState:
        """Reset for ``n_ticks`` ticks from the plan's t0: the plant above the designed ZMP at t0 (or at
        ``initial_com``), at rest, the feedback gains, the logs and the compiled block. (The first form,
        ``start(controller, n_ticks)``, is deprecated: it configures the controller as
        :class:`~zmpmpc.control.closed_loop.LoopRun` does and warns.)"""
        if isinstance(setup, PatternController):
            import warnings

            warnings.warn("LIPMAdapter.start(controller, n_ticks) is deprecated: pass a PlantSetup "
                          "(zmpmpc.control.closed_loop.configure_for(controller, adapter)); the old form goes in 0.3",
                          DeprecationWarning, stacklevel=2)
            ctl = setup
            self._legacy_final_support = (ctl.support, ctl.plan.n_steps - 1)  # a plan's step count never changes
            setup = configure_for(ctl, self)
        pc, cfg = self.pc, self.loop
        plan = setup.plan
        self.T = setup.pattern.T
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
        self._region: Any = None  # a ConvexPolygon after the first tick
        self._edges: dict[int, tuple] = {}  # id(polygon) -> (polygon, polygon_edges)
        self._karr: dict[int, tuple] = {}  # id(polygon) -> (polygon, arrays for the compiled kernel)
        self._kforces: tuple = (None, None, None)
        self._ktraj: tuple = (None, None)
        self._kpacked: Any = None  # the compiled block (lipm_block_packed), or None: the Python block
        self._kbuf: Any = None
        if cfg.block_steps and cfg.compiled:
            from zmpmpc.plants.lipm import _block_kernel as _lipm_kernel

            self._kpacked = _lipm_kernel.load_packed()
            if self._kpacked is not None:
                self._kernel_buffers()
        self._last_saturated = False
        #: generation periods advanced at once (linear / with the saturation) or stepped per tick
        self.block_counts = {"linear": 0, "saturated": 0, "per tick": 0}
        state0 = CoMState(q=np.array([c0, [0.0, 0.0], [0.0, 0.0]]), u_prev=np.zeros(2))
        state0.q[2] = (c0 - p0) / self.h_g
        return state0

    def estimate(self) -> StateEstimate:
        return StateEstimate(com=self.est_c, vel=self.est_v, zmp=self.est_p)

    def apply(self, k: int, ref: ReferenceSample) -> None:
        """p_d = p_gen + tau dp_gen/dt + k1 (c_gen - c) + k2 (v_gen - v) + k3 (p_gen - p) from the estimate
        (:func:`~zmpmpc.zmp_feedback.zmp_demand`); the sample's support polygon and fall region for the step."""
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
        gains = (self.k1, self.k2, self.k3)
        mx, my = est_c
        self._pd = (zmp_demand(pgx, cx, vx, mx, est_v[0], gains, est_p[0], fx),
                    zmp_demand(pgy, cy, vy, my, est_v[1], gains, est_p[1], fy))
        self._support, self._region = ref.support, ref.region
        plant = self.plant
        self.log["com"][k] = plant.com_xy
        self.log["vel"][k] = plant.vel_xy

    def step(self, k: int) -> None:
        plant, dt, w = self.plant, self.dt, self.omega
        plant.step(self._pd, self._support)
        self.log["dem"][k] = self._pd
        self.log_sat[k] = plant.saturated
        meas = plant.measure()
        self.log["meas"][k] = meas.zmp
        self.log["xi"][k] = plant.capture_xy()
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

    def advance_block(self, k0: int, block: ReferenceBlock, K: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Advance ticks k0 .. k0 + n - 1 of ``K`` (the loop times ``block.ts`` (n,), one generation period) at
        once, or return None without changing anything when the block is not linear.

        Between two generation cycles the 1 ms layer is linear: the reference is the exact
        constant-jerk interpolation of a fixed trajectory (:meth:`ReferenceBlock.samples
        <zmpmpc.control.reference_block.ReferenceBlock.samples>`, vectorised), the external force and the
        sensor noise are known inputs (drawn from the same generator in the same order: per tick CoM,
        velocity, ZMP, two values each), and per tick

            p_d = p_gen + tau dp_gen/dt + k1 (c_gen - c^) + k2 (v_gen - v^) + k3 (p_gen - p^),
            p  <- p + k_lag (p_d - p)             (first-order lag, k_lag = 1 - exp(-dt / tau)),
            c  <- e + (c - e) cosh(w dt) + v / w sinh(w dt),  v <- (c - e) w sinh(w dt) + v cosh(w dt),
            e  = p - F / (M w^2)                  (the LIPM c'' = w^2 (c - p) + F / M, exact over dt),

        (p_d by :func:`~zmpmpc.zmp_feedback.zmp_demand`, Kajita 2010 Eq. (26)) as long as neither projection
        onto the support polygon S acts (p_d and the lagged p inside S). The recursion is run as one scalar
        loop on Python floats, with the operations in the order of :meth:`apply`, :meth:`LIPMPlant.step` and
        :meth:`step`, so every logged value equals the per-millisecond path bit for bit (the numpy parts are
        elementwise, hence identical too). When a p_d or a lagged p of the block lies outside S (checked
        after the loop with the half-planes of ``ConvexPolygon.contains``), the block is integrated again
        with both projections of :meth:`LIPMPlant.step` in the loop (p_d -> proj_S(p_d), lag, proj_S again;
        S is fixed inside the block): the saturation, still exact. Without sensor noise the compiled kernel
        (:mod:`zmpmpc.plants.lipm._block_kernel`) runs the same operations, one call per segment of constant
        support.

        It returns None (the caller then steps the block per millisecond, exactly) when: the support
        polygon, fall region or step changes inside the block (the Python form), an impulse (CoM shift,
        velocity change) falls inside it, a value is not finite, or a fall check inside the block fires.
        Otherwise it returns (designed, generated) ZMP (n, 2) for the driver's logs."""
        n = block.ts.size
        if self.plant.impulse_due(n):  # an impulse due before the block's last plant time: step per ms
            return self._declined()
        ts = block.ts
        t_a, t_b = float(ts[0]), float(ts[-1])
        n_step = block.step_index(t_a)
        sup0, reg0, ph0 = block.support(t_a, n_step)
        same = False
        if block.step_index(t_b) == n_step:
            sup1, reg1, ph1 = block.support(t_b, n_step)
            same = sup0 is sup1 and reg0 is reg1 and ph0 == ph1
        if self._kpacked is not None and not self.noisy:
            if same:
                segs = [(0, n, n_step, sup0, reg0)] if sup0.halfplanes else None
            else:
                segs = self._segments(block)
            return self._declined() if segs is None else self._advance_block_compiled(k0, block, K, segs)
        if not same or not sup0.halfplanes:
            return self._declined()
        return self._advance_block_python(k0, block, K, n_step)

    def _declined(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Count a generation period stepped per tick (``advance_block`` declines it)."""
        self.block_counts["per tick"] += 1
        return None

    @staticmethod
    def _segments(block: ReferenceBlock) -> list | None:
        """The segments [j0, j1, step, support, region] of constant support covering the block's ticks, tick by
        tick as :meth:`apply` finds them, or None when a support polygon has no area (no half-planes)."""
        segs: list[list] = []
        step_index, support = block.step_index, block.support
        for j, tj in enumerate(block.ts.tolist()):
            nj = step_index(tj)
            sj, rj, _ = support(tj, nj)
            if segs and segs[-1][2] == nj and segs[-1][3] is sj and segs[-1][4] is rj:
                segs[-1][1] = j + 1
            else:
                if not sj.halfplanes:
                    return None
                segs.append([j, j + 1, nj, sj, rj])
        return segs

    def _advance_block_python(self, k0: int, block: ReferenceBlock, K: int, n_step: int
                              ) -> tuple[np.ndarray, np.ndarray] | None:
        """:meth:`advance_block` in Python (one support polygon and fall region over the block, step
        ``n_step``): the inputs, the integration (:meth:`_integrate`, again with the projections when S is
        left), the fall checks (:meth:`_falls_inside`), then the commit (:meth:`_commit`)."""
        plant = self.plant
        n = block.ts.size
        sup0, reg0, _ = block.support(float(block.ts[0]), n_step)
        com, vel, pg, dp, pdes = block.samples()
        tl = plant.tick_times(n)
        eqx, eqy = plant.force_offsets(tl)
        ff = (self.lag_ff * dp).T.tolist() if self.lag_ff else [[0.0] * n, [0.0] * n]
        inputs = (pg[:, 0].tolist(), pg[:, 1].tolist(), com[:, 0].tolist(), com[:, 1].tolist(),
                  vel[:, 0].tolist(), vel[:, 1].tolist(), ff[0], ff[1], eqx, eqy)
        noise = plant.block_noise(n) if self.noisy else None
        edges = self._edges.get(id(sup0))
        if edges is None or edges[0] is not sup0:
            H = np.array(sup0.halfplanes, dtype=float)
            edges = self._edges[id(sup0)] = (sup0, polygon_edges(sup0), H[:, 0:1], H[:, 1:2], H[:, 2:3])
        # a block after a saturated one usually saturates too: integrate it with the projections at once
        # (the same result when none acts: project returns a point inside unchanged)
        for saturate in ((True,) if self._last_saturated else (False, True)):
            out, sat, L_m, est = self._integrate(inputs, noise, saturate, sup0)
            O = np.array(out).reshape(n, 8)
            ok = bool(np.isfinite(O).all())
            if ok and not saturate:
                # neither projection acts: the points pass ConvexPolygon.contains (same arithmetic)
                # all half-planes against all 2 n points at once: n_x x + n_y y - d elementwise, as there
                _, _, hn, hy, hd = edges
                P = O[:, 0:4].reshape(2 * n, 2)
                if ((hn * P[:, 0] + hy * P[:, 1] - hd) > 1e-12).any():
                    continue  # saturation inside the block: integrate it again with the projections
            break
        if ok:
            stance = block.footsteps[n_step]
            ok = self._falls_inside(k0, K, O, reg0, (float(stance[0]), float(stance[1])))
        if not ok:
            if noise is not None:
                plant.restore_noise(noise[0])
            return self._declined()
        self.block_counts["saturated" if saturate else "linear"] += 1
        self._last_saturated = saturate and any(sat)
        self._commit(k0, O, sat, None if noise is None else L_m, est, tl[n])
        self._support, self._region = sup0, reg0
        return pdes, pg

    def _integrate(self, inputs: tuple, noise: tuple | None, saturate: bool, sup: ConvexPolygon
                   ) -> tuple[list[float], list[bool], list[float], tuple[float, ...]]:
        """One pass of the block's recursion (:meth:`advance_block`) from the plant's state and the estimate:
        per tick demanded ZMP, actual (lagged) ZMP, CoM and velocity after the step (8 floats in ``out``),
        the saturation flags, the measured ZMP (with noise) and the final estimate (c, v, p by axis)."""
        Px, Py, Cx, Cy, Vx, Vy, FFx, FFy, eqx, eqy = inputs
        n = len(Px)
        x, y, vx, vy, px, py = self.plant.state()
        ecx, ecy = float(self.est_c[0]), float(self.est_c[1])
        evx, evy = float(self.est_v[0]), float(self.est_v[1])
        epx, epy = float(self.est_p[0]), float(self.est_p[1])
        gains = (self.k1, self.k2, self.k3)
        lk, ch, sh = self.plant.step_constants
        w = self.omega
        hp, e_sup, v0 = sup.halfplanes, self._edges[id(sup)][1], sup.vertex_list[0]
        if noise is not None:
            _, ncl, nvl, npl = noise
            dt = self.pc.dt
            w2 = w * w
            hdd = 0.5 * dt * dt
            kf = self.kf
        out: list[float] = []
        put = out.extend
        sat = [False] * n
        L_m = [0.0] * (2 * n) if noise is not None else []  # measured ZMP
        for j in range(n):
            dx = zmp_demand(Px[j], Cx[j], Vx[j], ecx, evx, gains, epx, FFx[j])
            dy = zmp_demand(Py[j], Cy[j], Vy[j], ecy, evy, gains, epy, FFy[j])
            if saturate:  # LIPMPlant.step: project the demand, lag, project the lagged ZMP
                sx, sy = project_fast(dx, dy, hp, e_sup, v0)
                px = px + lk * (sx - px)
                py = py + lk * (sy - py)
                px, py = project_fast(px, py, hp, e_sup, v0)
                if (sx - dx) ** 2 + (sy - dy) ** 2 > 1e-14:
                    sat[j] = True
            else:  # both projections are the identity (checked after the loop)
                px = px + lk * (dx - px)
                py = py + lk * (dy - py)
            e = px - eqx[j]
            y0 = x - e
            x = e + y0 * ch + vx / w * sh
            vx = y0 * w * sh + vx * ch
            e = py - eqy[j]
            y0 = y - e
            y = e + y0 * ch + vy / w * sh
            vy = y0 * w * sh + vy * ch
            put((dx, dy, px, py, x, y, vx, vy))
            if noise is None:
                ecx, ecy, evx, evy, epx, epy = x, y, vx, vy, px, py
            else:
                i0 = 2 * j
                i1 = i0 + 1
                mcx, mcy = (x + ncl[i0], y + ncl[i1]) if ncl is not None else (x, y)
                mvx, mvy = (vx + nvl[i0], vy + nvl[i1]) if nvl is not None else (vx, vy)
                mpx, mpy = (px + npl[i0], py + npl[i1]) if npl is not None else (px, py)
                L_m[i0] = mpx
                L_m[i1] = mpy
                acc = w2 * (ecx - epx)
                ecx += dt * evx + hdd * acc
                evx += dt * acc
                acc = w2 * (ecy - epy)
                ecy += dt * evy + hdd * acc
                evy += dt * acc
                ecx += kf * (mcx - ecx)
                ecy += kf * (mcy - ecy)
                evx += kf * (mvx - evx)
                evy += kf * (mvy - evy)
                epx += kf * (mpx - epx)
                epy += kf * (mpy - epy)
        return out, sat, L_m, (ecx, ecy, evx, evy, epx, epy)

    def _falls_inside(self, k0: int, K: int, O: np.ndarray, reg: ConvexPolygon, stance: tuple[float, float]) -> bool:
        """The fall checks of the block's ticks (every ``fall_every`` ticks and the last one of the run, as
        :meth:`LIPMPlant.fallen` makes them) on the block's rows ``O`` (n, 8): True when none fires."""
        pc, w = self.pc, self.omega
        k_end = k0 + O.shape[0]
        out = O.ravel().tolist()
        sx_, sy_ = stance
        margin, max_e = pc.fall_margin, pc.max_com_error
        fe = self.fall_every
        checks = list(range(k0 + (-k0) % fe, k_end, fe))
        if k0 <= K - 1 < k_end and (K - 1) % fe != 0:
            checks.append(K - 1)
        hr = reg.halfplanes
        for k in checks:
            o = 8 * (k - k0)
            xx, yy = out[o + 4], out[o + 5]
            xix, xiy = xx + out[o + 6] / w, yy + out[o + 7] / w  # = XI[k - k0], elementwise the same
            outside = True
            if hr:  # a capture point inside the region (ConvexPolygon.contains) is at distance 0
                outside = False
                for nx_, ny_, d_ in hr:
                    if nx_ * xix + ny_ * xiy - d_ > 1e-12:
                        outside = True
                        break
            if outside and reg.distance(xix, xiy) > margin:
                return False
            err = math.hypot(xx - sx_, yy - sy_)
            if err > max_e or not math.isfinite(err):
                return False
        return True

    def _commit(self, k0: int, O: np.ndarray, sat: list[bool], L_m: list[float] | None, est: tuple[float, ...],
                t_end: float) -> None:
        """Write an integrated block (rows ``O`` (n, 8): demand, actual ZMP, CoM, velocity after each step) into
        the logs, the plant (at time ``t_end``) and the estimate (``est``; the measurement itself without noise,
        ``L_m`` None)."""
        n = O.shape[0]
        k_end = k0 + n
        plant = self.plant
        D, Pa, X, V = O[:, 0:2], O[:, 2:4], O[:, 4:6], O[:, 6:8]
        sl = slice(k0, k_end)
        log = self.log
        # apply logs the plant's CoM / velocity before each step: the block's start, then X, V shifted
        log["com"][k0] = plant.com_xy
        log["vel"][k0] = plant.vel_xy
        log["com"][k0 + 1:k_end] = X[:-1]
        log["vel"][k0 + 1:k_end] = V[:-1]
        log["dem"][sl] = D
        self.log_sat[sl] = sat
        log["meas"][sl] = Pa if L_m is None else np.array(L_m).reshape(n, 2)
        log["xi"][sl] = X + V / self.omega
        dx, dy, px, py, x, y, vx, vy = O[-1].tolist()
        plant.set_state((x, y, vx, vy, px, py), t_end, sat[-1], (dx, dy))
        if L_m is None:
            self.est_c = np.array([x, y])
            self.est_v = np.array([vx, vy])
            self.est_p = np.array([px, py])
        else:
            ecx, ecy, evx, evy, epx, epy = est
            self.est_c[0], self.est_c[1] = ecx, ecy
            self.est_v[0], self.est_v[1] = evx, evy
            self.est_p[0], self.est_p[1] = epx, epy
        self._pd = (dx, dy)

    def _polygon_arrays(self, poly: ConvexPolygon) -> tuple:
        """(polygon, half-planes (m, 3), segments (ne, 5), first vertex, the two arrays' addresses, m, ne)
        of ``poly`` for the compiled kernel, cached."""
        ent = self._karr.get(id(poly))
        if ent is None or ent[0] is not poly:
            hp = np.array(poly.halfplanes, dtype=float).reshape(-1, 3)
            ed = np.array(polygon_edges(poly), dtype=float).reshape(-1, 5)
            hp_ptr, ed_ptr = _address("half-planes", hp, np.float64, (None, 3)), _address("edges", ed, np.float64,
                                                                                           (None, 5))
            ent = self._karr[id(poly)] = (poly, hp, ed, poly.vertex_list[0], hp_ptr, ed_ptr, hp.shape[0], ed.shape[0])
        return ent

    def _pattern_addresses(self, block: ReferenceBlock) -> tuple[int, int, int, int]:
        """(q, u, designed ZMP addresses, n_u) of the block's pattern for the kernel: C-contiguous copies made
        once per pattern (every cycle online, once per run offline) and referenced here while in use."""
        kt = self._ktraj
        if kt[0] is not block.q or kt[1] is not block.designed:
            q = block.q if block.q.flags.c_contiguous else np.ascontiguousarray(block.q)
            u = block.u if block.u.flags.c_contiguous else np.ascontiguousarray(block.u)
            des = block.designed
            dc = des if des.flags.c_contiguous else np.ascontiguousarray(des)
            n_u = u.shape[0]
            if q.shape[0] < n_u or dc.shape[0] < n_u + 1:  # the kernel reads q[i], u[i], des[i], des[i + 1], i < n_u
                raise ValueError(f"kernel arrays: trajectory q ({q.shape[0]} samples) and the designed ZMP "
                                 f"({dc.shape[0]}) must cover the {n_u} jerk samples (+1 for the designed ZMP)")
            kt = self._ktraj = (block.q, des, q, u, dc, _address("trajectory q", q, np.float64, (None, 3, 2)),
                                _address("trajectory u", u, np.float64, (n_u, 2)),
                                _address("designed ZMP", dc, np.float64, (None, 2)), n_u)
        return kt[5], kt[6], kt[7], kt[8]

    def _force_address(self) -> tuple[int, int]:
        """(address, count) of the plant's force table for the kernel, rebuilt when a force was added."""
        plant = self.plant
        fkey = plant.force_key()
        if self._kforces[0] != fkey:
            arr = plant.force_table()
            self._kforces = (fkey, arr, _address("forces", arr, np.float64, (None, 4)))
        return self._kforces[2], self._kforces[1].shape[0]

    def _advance_block_compiled(self, k0: int, block: ReferenceBlock, K: int, segments: list
                                ) -> tuple[np.ndarray, np.ndarray] | None:
        """:meth:`advance_block` without sensor noise through the compiled kernel
        (:mod:`zmpmpc.plants.lipm._block_kernel`: the same operations in the same order, one C call per
        segment of constant support: ``segments`` = [(j0, j1, step, support, region)] covering the
        block's ticks); None (nothing changed) when the kernel declines a segment."""
        plant = self.plant
        ts = block.ts
        n = ts.size
        q_ptr, u_ptr, d_ptr, n_u = self._pattern_addresses(block)
        F_ptr, n_f = self._force_address()
        ts = ts if ts.flags.c_contiguous and ts.dtype == np.float64 else np.ascontiguousarray(ts, dtype=float)
        if n > self._kbuf[3].shape[0]:
            self._kernel_buffers(n)
        # the buffers are written through memoryviews of them (plain stores of the same doubles / ints)
        Pm, Im, Sm, Am = cast(Any, self._kmv)
        Pm[2] = block.t_start
        Pm[14] = plant.t
        Im[2] = n_u
        Im[3] = n_f
        Im[9] = K
        Sm[0], Sm[1], Sm[2], Sm[3], Sm[4], Sm[5] = plant.state()
        # addresses through the buffer protocol (3x cheaper than ndarray.ctypes.data); the arrays stay
        # referenced here during the calls
        ts_ptr = _address("ts", ts, np.float64, (None,))
        if k0 + n > self.log_sat.shape[0]:  # the kernel writes the logs' rows k0 .. k0 + n - 1
            raise ValueError(f"kernel logs: block rows {k0}..{k0 + n - 1} past the logs' {self.log_sat.shape[0]}")
        P_ptr, I_ptr, S_ptr, O_ptr, Lc, Lv, Ld, Lm, Lx, Ls, A_ptr = self._kptr
        # Am: the kernel's 19 addresses (lipm_block_packed), in lipm_block's argument order
        Am[0], Am[1], Am[3], Am[4], Am[5], Am[6], Am[11] = P_ptr, I_ptr, q_ptr, u_ptr, d_ptr, F_ptr, S_ptr
        kernel = self._kpacked
        feet = block.footsteps
        polys = self._polygon_arrays
        n_sat = 0
        for j0, j1, n_step, sup, reg in segments:
            _, _, _, v0, hp_ptr, ed_ptr, m_hp, n_ed = polys(sup)
            _, _, _, rv0, rhp_ptr, red_ptr, m_rhp, n_red = polys(reg)
            Pm[15], Pm[16] = v0
            Pm[17], Pm[18] = rv0
            Pm[19], Pm[20] = feet[n_step, :2].tolist()
            kk = k0 + j0  # the logs are written in place, rows kk.. of the (K, 2) arrays and of log_sat
            Im[0], Im[1] = j1 - j0, kk
            Im[4], Im[5], Im[6], Im[7] = m_hp, n_ed, m_rhp, n_red
            o = 16 * kk
            Am[2], Am[12] = ts_ptr + 8 * j0, O_ptr + 32 * j0
            Am[7], Am[8], Am[9], Am[10] = hp_ptr, ed_ptr, rhp_ptr, red_ptr
            Am[13], Am[14], Am[15], Am[16], Am[17], Am[18] = Lc + o, Lv + o, Ld + o, Lm + o, Lx + o, Ls + kk
            rc = kernel(A_ptr)
            if rc < 0:
                return self._declined()
            n_sat += rc
            Pm[14] = Sm[6]
        self.block_counts["saturated" if n_sat else "linear"] += 1
        O = self._kbuf[3][:n]
        k_last = k0 + n - 1
        x, y, vx, vy, px, py, tp = Sm.tolist()
        dem = tuple(self.log["dem"][k_last].tolist())
        plant.set_state((x, y, vx, vy, px, py), tp, bool(self.log_sat[k_last]), dem)
        E = np.array([x, y, vx, vy, px, py])  # the estimate (= the measurement without noise), as views
        self.est_c, self.est_v, self.est_p = E[0:2], E[2:4], E[4:6]
        self._pd = dem
        self._support, self._region = segments[-1][3], segments[-1][4]
        return O[:, 0:2], O[:, 2:4]  # views of the reused buffer: the driver copies them at once

    def _kernel_buffers(self, rows: int = 64) -> None:
        """The kernel's parameter, integer, state and output buffers (reused by every block) and
        their addresses; the constants of the run are written once."""
        pc, plant = self.pc, self.plant
        w = self.omega
        P = np.zeros(23)
        P[1], P[3], P[4], P[5] = pc.dt, self.T, self.h_g, self.lag_ff
        P[6], P[7], P[8] = self.k1, self.k2, self.k3
        P[9], P[10], P[11] = plant.step_constants
        P[12] = w
        P[13] = pc.mass * w * w
        P[21], P[22] = pc.fall_margin, pc.max_com_error
        I_ = np.zeros(11, dtype=np.intc)
        I_[8], I_[10] = self.fall_every, 1 if self.lag_ff else 0
        S = np.zeros(7)
        O = np.empty((rows, 4))
        A = np.zeros(19, dtype=np.int64)  # the addresses handed to lipm_block_packed
        self._kbuf = (P, I_, S, O, A)
        self._kernel_addresses()

    def _kernel_addresses(self) -> None:
        """The addresses the kernel writes to: its buffers and the logs (C-contiguous, (K, 2) float and
        (K,) bool), recomputed after a copy."""
        P, I_, S, O, A = self._kbuf
        log = self.log
        K = self.log_sat.shape[0]
        self._kptr = (address("params", P, np.float64, (23,)), address("ints", I_, np.intc, (11,)),
                      address("state", S, np.float64, (7,)), address("out", O, np.float64, (None, 4)),
                      *(address(f"log {key!r}", log[key], np.float64, (K, 2)) for key in ("com", "vel", "dem", "meas",
                                                                                          "xi")),
                      address("log_sat", self.log_sat, np.bool_, (K,)), address("addresses", A, np.int64, (19,)))
        # shared by a copy until its after_copy()
        self._kmv = (memoryview(P), memoryview(I_), memoryview(S), memoryview(A))

    def after_copy(self) -> None:
        """Called on a deep copy (:meth:`~zmpmpc.control.closed_loop.LoopRun.snapshot`): the copied
        kernel buffers live at other addresses; the cached addresses are recomputed."""
        if getattr(self, "_kbuf", None) is not None:
            self._kernel_addresses()
        self._karr = {}
        self._kforces = (None, None, None)
        self._ktraj = (None, None)

    def fall_reason(self, k: int, ref: ReferenceSample) -> str | None:
        stance = ref.footstep
        why = self.plant.fallen(self._region, (float(stance[0]), float(stance[1])))
        return None if why is None else f"t = {self.plant.t:.3f} s: {why}"

    def end_reason(self, final_support: ConvexPolygon | None = None) -> str | None:
        """The capture point inside the final support polygon (``final_support``, from the driver) and
        |v| <= 0.05 m/s."""
        if final_support is None:  # a run started by the deprecated start(controller, n_ticks)
            if self._legacy_final_support is None:
                raise ValueError("end_reason needs the final support polygon (final_support)")
            support, n_last = self._legacy_final_support
            final_support = support(self.plant.t, n_last)[0]

        xi = self.plant.capture_point
        d = final_support.distance(float(xi[0]), float(xi[1]))
        vx, vy = self.plant.vel_xy
        v = float(np.hypot(vx, vy))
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


def start_run(
    plan: FootstepPlan,
    adjuster: Adjuster | str | None = None,
    *,
    plant_config: PlantConfig | None = None,
    disturbances: Sequence[Disturbance] = (),
    loop: LoopConfig | None = None,
    seed: int = 0,
    initial_com: np.ndarray | None = None,
    wall0: float | None = None,
) -> LoopRun:
    """The run of :func:`run` (same arguments), started and not advanced: a
    :class:`~zmpmpc.control.closed_loop.LoopRun` to pause (``advance(k_pause)``), copy (``snapshot()``),
    extend (``plant.add_disturbances``) and resume (``advance()``, ``result()``)."""
    wall0 = time.perf_counter() if wall0 is None else wall0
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
    return LoopRun(controller, adapter, plan.t_end + cfg.settle_time, "lipm", wall0=wall0)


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
    r = start_run(plan, adjuster, plant_config=plant_config, disturbances=disturbances, loop=loop, seed=seed,
                  initial_com=initial_com)
    r.advance()
    return r.result()
