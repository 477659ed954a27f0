"""A randomized soak of the robot loop on the MuJoCo HRP-2 (``zmpmpc soak --plant mujoco --n 300 --out DIR``).

The LIPM soak's protocol (:mod:`zmpmpc.studies.soak`: its CSV / JSON keys and its resume) on the robot.
Each rollout draws, from one seeded generator per rollout index (any rollout is reproducible alone):

* a gait of :mod:`zmpmpc.studies.gaits` with 2-4 walking steps, and an adjuster (``offline``, ``shift``,
  ``shift+duration``, ``shift+position``, ``all``, ``qp``);
* a push (probability 0.7): 0-0.45 body weights on the chest, any horizontal direction, at a phase in
  [0.05, 0.9] of a random single support, 0.05-0.15 s long;
* a terrain, unknown to the plan: flat (0.3), a preset of :mod:`zmpmpc.plants.hrp2.sim.terrain`
  (``edge14``, ``edge28``, ``complex``; 0.3), or a random step edge (0.4: 7 or 14 mm, along or across
  the walking direction, its line within 6 cm of a sole's centre line / 0.1-0.6 m ahead, either side
  raised);
* one injected fault (or none), the faults a real robot has (:data:`FAULTS`):

  - ``ft_nan`` / ``ft_zero``: one or both ankle F/T sensors read NaN / exactly zero for 2-50 ms;
  - ``imu_bias``: from a random time on, the IMU attitude is off by a rotation of 0.5-3 deg about a
    random horizontal axis (a bias step);
  - ``encoder_noise``: white noise of 0.5-3 mrad on every measured joint angle for 50-300 ms;
  - ``ik_raise``: PlaCo's solve raises for 1-30 consecutive ticks;
  - ``adjuster_raise``: each adjuster call raises with probability 0.1-0.5;
  - ``qp_fail``: (the ``qp`` adjuster) each QP solve raises with probability 0.1-0.5.

  The sensor faults corrupt the measured estimator's inputs (``Hrp2Adapter.sensor_fault``), which
  sanitises them (:mod:`zmpmpc.plants.hrp2.estimator`, step 7: the last good value held, counted).

**Ground truth in the same run.** Each rollout runs once, *on without the loop's fall criteria*:
the plan, the 1 s settle of :func:`~zmpmpc.plants.hrp2.adapter.walk` and :data:`RUN_ON` s more. The
loop's own verdict is recorded where it would have ended the run (the first fall criterion that
fires, waist below 0.45 m or tilted > 45 deg every 10 ms, or at the normal run's last tick the end
criterion: fallen, or the capture point outside the final support polygon by more than
``stand_tol``); only a diverged simulation (non-finite state) stops the run early. The truth is
MuJoCo's waist: **fallen** when its height ever goes below :data:`TRUTH_MIN_HEIGHT` or, at the end
of the run-on, it is below :data:`TRUTH_END_HEIGHT` or tilted more than :data:`TRUTH_END_TILT_DEG`.
A run the loop called ``ok`` whose truth is fallen is an **undetected fall**; one it called fallen
whose truth stands is a **false fall**.

A rollout whose loop ends with status 'error' (an exception in the 1 ms layer, reported with its
reason, the logs kept) is counted under ``errors``; an exception escaping the loop is a ``crash``;
non-finite values in the controller's logs (demanded ZMP, estimate, CoM and sole targets, the
patterns) over the ticks run are a ``nan``. ``faults_caught`` sums what the loop isolated: the
controller's adjuster faults, the IK failures that kept the last targets, and the sensor samples the
estimator replaced.

Outputs: ``DIR/soak.csv`` (one line per rollout, appended as each finishes: an interrupted soak
resumes from it), ``DIR/soak.json`` (the LIPM soak's keys, plus ``errors``, ``by_fault``).
"""

from __future__ import annotations

import math
import pathlib
import time
import traceback
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

#: adjusters of the robot soak ("offline": no regeneration)
ROBOT_ADJUSTERS = ("offline", "shift", "shift+duration", "shift+position", "all", "qp")
#: gaits (:func:`zmpmpc.studies.gaits.gait`)
ROBOT_GAITS = ("forward_0.2", "forward_0.25", "sideways", "in_place", "turning")
#: injected faults ("none": a clean rollout)
FAULTS = ("none", "ft_nan", "ft_zero", "imu_bias", "encoder_noise", "ik_raise", "adjuster_raise", "qp_fail")
TERRAIN_PRESETS = ("edge14", "edge28", "complex")
#: simulated time after the normal end of the run (plan + 1 s settle) [s]
RUN_ON = 2.0
#: truth: fallen when the waist ever goes below this height [m] (standing: 0.648 m; sitting on the floor ~0.2)
TRUTH_MIN_HEIGHT = 0.40
#: truth at the end of the run-on: fallen below this waist height [m] or beyond this tilt [deg]
TRUTH_END_HEIGHT = 0.50
TRUTH_END_TILT_DEG = 30.0
FIELDS = ("run", "gait", "n_steps", "adjuster", "terrain", "push_bw", "push_deg", "push_step", "push_phase", "push_s",
          "fault", "fault_t", "fault_len", "fault_size", "status", "truth", "crash", "nan", "faults",
          "injected", "ik_failed", "sanitized", "claim_t", "waist_min", "t_end", "wall_s", "reason")


@dataclass(frozen=True)
class RobotSoakCase:
    """One randomized rollout of the robot soak (module docstring for the ranges).

    ``fault_t`` is the fault's start as a fraction of the plan's walking time; ``fault_len`` its length
    (s for the sensor faults, ticks for ``ik_raise``; 0 for a step that lasts); ``fault_size`` its size
    (the IMU bias [deg], the encoder noise [rad], the failure probability); ``fault_side`` the F/T
    sensor(s) and ``fault_axis_deg`` the IMU bias axis."""

    run: int
    gait: str
    n_steps: int
    adjuster: str
    terrain: str
    edge: tuple
    push_bw: float
    push_deg: float
    push_step: int
    push_phase: float
    push_s: float
    fault: str
    fault_t: float
    fault_len: float
    fault_size: float
    fault_side: str
    fault_axis_deg: float
    seed: int


def draw_robot_case(run: int, seed: int = 0) -> RobotSoakCase:
    """The rollout ``run`` of the robot soak with base ``seed`` (deterministic)."""
    rng = np.random.default_rng([seed, run, 7])
    gait = ROBOT_GAITS[int(rng.integers(len(ROBOT_GAITS)))]
    n = int(rng.integers(2, 5))
    fault = FAULTS[int(rng.integers(len(FAULTS)))]
    adjuster = ROBOT_ADJUSTERS[int(rng.integers(len(ROBOT_ADJUSTERS)))]
    if fault == "qp_fail":
        adjuster = "qp"
    elif fault == "adjuster_raise" and adjuster == "offline":
        adjuster = "all"
    u = float(rng.random())
    edge: tuple = ()
    if u < 0.3:
        terrain = "flat"
    elif u < 0.6:
        terrain = TERRAIN_PRESETS[int(rng.integers(len(TERRAIN_PRESETS)))]
    else:
        terrain = "edge"
        height = float(rng.choice([0.007, 0.014]))
        if rng.random() < 0.5:
            y = float(rng.choice([-1.0, 1.0])) * (0.095 + float(rng.uniform(-0.06, 0.06)))
            edge = (height, "along", round(y, 4), str(rng.choice(["+", "-"])))
        else:
            edge = (height, "across", round(float(rng.uniform(0.1, 0.6)), 4), str(rng.choice(["+", "-"])))
    pushed = rng.random() < 0.7
    push_bw = float(rng.uniform(0.0, 0.45)) if pushed else 0.0
    push_deg = float(rng.uniform(0.0, 360.0))
    push_step = int(rng.integers(1, n + 1))
    push_phase = float(rng.uniform(0.05, 0.9))
    push_s = float(rng.uniform(0.05, 0.15))
    fault_t = float(rng.uniform(0.1, 0.9))
    fault_len, fault_size = 0.0, 0.0
    if fault in ("ft_nan", "ft_zero"):
        fault_len = float(rng.integers(2, 51)) * 1e-3
    elif fault == "imu_bias":
        fault_size = float(rng.uniform(0.5, 3.0))
    elif fault == "encoder_noise":
        fault_len, fault_size = float(rng.integers(50, 301)) * 1e-3, float(rng.uniform(0.5e-3, 3e-3))
    elif fault == "ik_raise":
        fault_len = float(rng.integers(1, 31))
    elif fault in ("adjuster_raise", "qp_fail"):
        fault_size = float(rng.uniform(0.1, 0.5))
    side = str(rng.choice(["left", "right", "both"]))
    axis = float(rng.uniform(0.0, 360.0))
    return RobotSoakCase(run=run, gait=gait, n_steps=n, adjuster=adjuster, terrain=terrain, edge=edge,
                         push_bw=push_bw, push_deg=push_deg, push_step=push_step, push_phase=push_phase,
                         push_s=push_s, fault=fault, fault_t=fault_t, fault_len=fault_len, fault_size=fault_size,
                         fault_side=side, fault_axis_deg=axis, seed=int(rng.integers(2**31)))


def case_terrain(c: RobotSoakCase) -> Any:
    """The :class:`~zmpmpc.plants.hrp2.sim.terrain.Terrain` of a case."""
    from zmpmpc.plants.hrp2.sim import terrain as tr

    if c.terrain == "edge":
        h, orientation, pos, raised = c.edge
        return tr.step_edge(h, orientation, edge=pos, raised=raised)
    return tr.preset(c.terrain)


def _quat_mul(a: Any, b: Any) -> np.ndarray:
    """Hamilton product a b of (w, x, y, z) quaternions."""
    w1, x1, y1, z1 = (float(v) for v in a)
    w2, x2, y2, z2 = (float(v) for v in b)
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


class SensorFaults:
    """``Hrp2Adapter.sensor_fault`` for one case: corrupts the estimator's inputs in [t_a, t_b) (walking-loop
    time): NaN / zero wrenches, an IMU bias rotation q_bias q_meas (world-frame error, from t_a on), or
    Gaussian encoder noise. ``injected`` counts the corrupted samples."""

    def __init__(self, c: RobotSoakCase, t_a: float, t_b: float) -> None:
        self.c, self.t_a, self.t_b = c, t_a, t_b
        self.rng = np.random.default_rng(c.seed + 2)
        self.injected = 0
        half = math.radians(c.fault_size) / 2.0
        ax = math.radians(c.fault_axis_deg)
        self.q_bias = np.array([math.cos(half), math.sin(half) * math.cos(ax), math.sin(half) * math.sin(ax), 0.0])

    def __call__(self, t: float, q: Any, quat: Any, gyro: Any, wl: Any, wr: Any) -> tuple:
        c = self.c
        if not (self.t_a <= t < self.t_b):
            return q, quat, gyro, wl, wr
        self.injected += 1
        if c.fault in ("ft_nan", "ft_zero"):
            v = math.nan if c.fault == "ft_nan" else 0.0
            bad = ((v, v, v), (v, v, v))
            if c.fault_side in ("left", "both"):
                wl = bad
            if c.fault_side in ("right", "both"):
                wr = bad
        elif c.fault == "imu_bias":
            quat = _quat_mul(self.q_bias, quat)
        elif c.fault == "encoder_noise":
            q = np.asarray(q, dtype=float) + self.rng.normal(0.0, c.fault_size, size=len(q))
        return q, quat, gyro, wl, wr


class _Raising:
    """Each call raises with probability ``rate`` (seeded), else calls ``inner``; counts the raises."""

    def __init__(self, inner: Callable[..., Any], rate: float, seed: int, what: str) -> None:
        self.inner, self.rate, self.rng, self.what, self.injected = inner, rate, np.random.default_rng(seed), what, 0

    def __call__(self, *a: Any, **kw: Any) -> Any:
        if self.rng.random() < self.rate:
            self.injected += 1
            raise RuntimeError(f"injected {self.what} failure (robot soak)")
        return self.inner(*a, **kw)


class _RaisingAdjuster:
    """An adjuster whose ``adjust`` raises with probability ``rate``."""

    def __init__(self, inner: Any, rate: float, seed: int) -> None:
        self.inner = inner
        self.name = getattr(inner, "name", "adjuster")
        self._adjust = _Raising(inner.adjust, rate, seed, "adjuster")
        if hasattr(inner, "prepare"):
            self.prepare = inner.prepare

    @property
    def injected(self) -> int:
        return self._adjust.injected

    def adjust(self, ctx: Any) -> Any:
        return self._adjust(ctx)


class _At:
    """The ``t`` of a reference sample (what ``Hrp2Adapter.fall_reason`` reads of it)."""

    def __init__(self, t: float) -> None:
        self.t = t


def _observed_adapter(config: Any, pushes: Any, sim: Any, ik: Any, k_verdict: int, final_support: Any) -> Any:
    """An :class:`~zmpmpc.plants.hrp2.adapter.Hrp2Adapter` that runs on past the loop's fall criteria:
    ``claim`` = (t, reason) of the first fall criterion that fired up to tick ``k_verdict`` (the normal
    run's last; there also the end criterion, as :meth:`LoopRun.result` would ask it, with
    ``final_support(t)`` the final support polygon at t), the truth's waist height tracked every 10 ms
    (``waist_min``). Only a non-finite state still ends the run."""
    from zmpmpc.plants.hrp2.adapter import Hrp2Adapter

    class Observed(Hrp2Adapter):
        claim: tuple | None = None
        waist_min = math.inf

        def fall_reason(self, k: int, ref: Any) -> str | None:
            why = super().fall_reason(k, ref)
            z = float(self.sim.data.qpos[2])
            if z < self.waist_min:
                self.waist_min = z
            if why is not None and "non-finite" in why:
                return why  # a diverged simulation cannot run on
            if why is not None and self.claim is None and k < k_verdict:
                self.claim = (ref.t, why)
            return None

        def step(self, k: int) -> None:
            super().step(k)
            if k == k_verdict and self.claim is None:  # the normal run's last tick: its fall and end checks
                at: Any = _At(self.time)  # fall_reason reads only the sample's t
                why = Hrp2Adapter.fall_reason(self, k, at) or Hrp2Adapter.end_reason(self, final_support(self.time))
                if why is not None:
                    self.claim = (self.time, why)

        def end_reason(self, final_support: Any) -> str | None:
            return None

    return Observed(config, pushes=pushes, sim=sim, ik=ik)


def _truth(sim: Any, waist_min: float) -> str:
    pos, quat = sim.base_pose()
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(quat))):
        return "fallen"
    w, x, y, z = (float(v) for v in quat)
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y)))))
    fallen = waist_min < TRUTH_MIN_HEIGHT or pos[2] < TRUTH_END_HEIGHT or tilt > TRUTH_END_TILT_DEG
    return "fallen" if fallen else "standing"


_IK: dict[str, Any] = {}


def run_robot_case(c: RobotSoakCase) -> dict[str, Any]:
    """One rollout with its truth -> one CSV row (a crash is caught and reported)."""
    row: dict[str, Any] = {k: getattr(c, k) for k in ("run", "gait", "n_steps", "adjuster", "push_bw", "push_deg",
                                                        "push_step", "push_phase", "push_s", "fault", "fault_t",
                                                        "fault_len", "fault_size")}
    row["terrain"] = c.terrain if c.terrain != "edge" else "edge_%s_%gmm_%s%s" % (c.edge[1], 1e3 * c.edge[0],
                                                                                    c.edge[2], c.edge[3])
    row.update(status="", truth="", crash="", nan=False, faults=0, injected=0, ik_failed=0, sanitized=0,
               claim_t=math.nan, waist_min=math.nan, t_end=math.nan, wall_s=math.nan, reason="")
    wall0 = time.perf_counter()
    ik = None
    try:
        from zmpmpc.adjusters import get_adjuster
        from zmpmpc.control.closed_loop import closed_loop
        from zmpmpc.control.config import route_settings
        from zmpmpc.control.controller import PatternController
        from zmpmpc.plants.hrp2.adapter import MODEL_MASS, WalkConfig
        from zmpmpc.plants.hrp2.ik import WholeBodyIK
        from zmpmpc.plants.hrp2.sim import Hrp2Sim, Push
        from zmpmpc.studies.gaits import gait
        from zmpmpc.studies.push_table import make_adjuster

        plan = gait(c.gait, c.n_steps)
        cfg = WalkConfig.of(contact_log_every=0)
        offline = c.adjuster == "offline"
        if offline:
            cfg = route_settings(cfg, {"regenerate": False})
        pushes = []
        swings = [n for n in range(plan.n_steps) if not plan.is_double_support_step(n)]
        if c.push_bw > 0 and swings:
            step = swings[min(len(swings) - 1, max(0, c.push_step - 1))]
            a, b = plan.single_support_interval(step)
            pushes.append(Push(c.push_bw * MODEL_MASS * 9.81, c.push_deg, c.push_s, a + c.push_phase * (b - a)))
        t_walk0, t_walk1 = (plan.single_support_interval(swings[0])[0], plan.t_end) if swings else (plan.t0, plan.t_end)
        t_a = t_walk0 + c.fault_t * (t_walk1 - t_walk0)
        inner = "none" if offline else make_adjuster(c.adjuster)
        adj: Any = get_adjuster(inner) if isinstance(inner, str) else inner
        if c.fault == "adjuster_raise":
            adj = _RaisingAdjuster(adj, c.fault_size, c.seed)
        sim = Hrp2Sim(terrain=case_terrain(c))
        if "ik" not in _IK:
            _IK["ik"] = WholeBodyIK(iterations=cfg.ik_iterations, swing_hard=cfg.swing_hard)
        ik = _IK["ik"]
        dt = sim.dt
        k_verdict = int(math.floor((plan.t_end + cfg.settle_time - plan.t0) / dt + 1e-9))
        controller = PatternController(plan, adj, cfg.controller)
        adapter = _observed_adapter(cfg, pushes, sim, ik, k_verdict,
                                    lambda t: controller.support(t, controller.plan.n_steps - 1)[0])

        faults = None
        if c.fault in ("ft_nan", "ft_zero", "encoder_noise"):
            faults = SensorFaults(c, t_a, t_a + c.fault_len)
        elif c.fault == "imu_bias":
            faults = SensorFaults(c, t_a, math.inf)
        adapter.sensor_fault = faults
        ik_fail = None
        if c.fault == "ik_raise":
            n_a = int(round((t_a - plan.t0) / dt))
            ik_fail = _IkWindow(ik.solve, n_a, n_a + int(c.fault_len))
            ik.solve = ik_fail
        if c.fault == "qp_fail":  # the QP adjuster's own formulation object (make_adjuster: a counting wrapper)
            qa = getattr(adj, "inner", adj)
            qa.formulation_impl = _FailingFormulation(qa.formulation_impl, c.fault_size, c.seed)
        try:
            r = closed_loop(controller, adapter, plan.t_end + cfg.settle_time + RUN_ON, "mujoco")
        finally:
            if ik_fail is not None:
                del ik.solve
        sig = r.signals
        logs = [r.zmp_generated, r.zmp_designed, r.zmp_demanded, sig["com_estimated"], sig["com_target"],
                sig["estimate_shift"], sig["feet_target"]]
        est = adapter.estimator
        sanitized = sum(est.sanitized.values()) if est is not None else 0
        claim = adapter.claim
        if r.status == "error":
            status = "error"
        else:
            diverged = r.status == "fallen"  # only a non-finite state ends the observed run early
            status = "fallen" if (claim is not None or diverged) else "ok"
        reason = r.reason if r.status != "ok" else (claim[1] if claim is not None else "")
        injector = faults or ik_fail or (adj if c.fault == "adjuster_raise" else None)
        if c.fault == "qp_fail":
            injector = getattr(adj, "inner", adj).formulation_impl
        row["injected"] = int(getattr(injector, "injected", 0))
        row.update(status=status, truth=_truth(sim, adapter.waist_min), reason=reason[:160],
                   t_end=round(r.t_end, 3), nan=bool(not all(np.all(np.isfinite(x)) for x in logs)),
                   faults=len(r.faults), ik_failed=int(adapter.ik_failed), sanitized=int(sanitized),
                   claim_t=round(claim[0], 3) if claim is not None else math.nan,
                   waist_min=round(float(adapter.waist_min), 4))
    except Exception as exc:  # noqa: BLE001 - a crash is what the soak counts
        row.update(crash=f"{type(exc).__name__}: {exc}"[:200], reason=traceback.format_exc(limit=4)[-400:])
        if ik is not None and "solve" in vars(ik):
            del ik.solve
    row["wall_s"] = round(time.perf_counter() - wall0, 2)
    return row


class _IkWindow:
    """``WholeBodyIK.solve`` raising on its calls number n_a <= i < n_b (call 0 is the adapter's start)."""

    def __init__(self, inner: Callable[..., Any], n_a: int, n_b: int) -> None:
        self.inner, self.n_a, self.n_b, self.i, self.injected = inner, n_a, n_b, 0, 0

    def __call__(self, *a: Any, **kw: Any) -> Any:
        i = self.i
        self.i += 1
        if self.n_a <= i < self.n_b:
            self.injected += 1
            raise RuntimeError("injected PlaCo solve failure (robot soak)")
        return self.inner(*a, **kw)


class _FailingFormulation:
    """The QP adjuster's formulation with its QP build / solve (``build`` and a fused ``build_and_solve``)
    raising with probability ``rate`` per decision: a QP that fails inside the adjuster."""

    def __init__(self, impl: Any, rate: float, seed: int) -> None:
        self._impl = impl
        self._raise = _Raising(lambda f, *a, **kw: f(*a, **kw), rate, seed + 3, "QP solve")

    @property
    def injected(self) -> int:
        return self._raise.injected

    def __getattr__(self, name: str) -> Any:
        attr = getattr(self._impl, name)  # AttributeError where the formulation has no such method
        if name in ("build", "build_and_solve"):
            return lambda *a, **kw: self._raise(attr, *a, **kw)
        return attr


def soak_robot(out_dir: str | pathlib.Path, n: int = 300, seed: int = 0, workers: int | None = None,
               scheduler: Any = None, progress: Callable[[dict[str, Any]], None] | None = None) -> dict[str, Any]:
    """Run the robot soak (module docstring); resume from ``out_dir/soak.csv``; write ``soak.json``.
    ``workers`` local processes (default: the CPU count), or a Dask cluster at ``scheduler`` (an address
    such as ``tcp://host:8786`` or a ``distributed.Client``)."""
    import json

    from zmpmpc._validate import integer_in
    from zmpmpc.studies.soak import _done, csv_sink

    n = integer_in("n", n, 1, 10**6)
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "soak.csv"
    done = _done(csv_path, FIELDS)
    if csv_path.exists() and csv_path.stat().st_size > 0:
        head = csv_path.read_text(encoding="utf-8").split("\n", 1)[0]
        if head.split(",") != list(FIELDS):
            raise ValueError(f"{csv_path}: its columns are not the robot soak's {FIELDS} (another soak's file?)")
    cases = [draw_robot_case(i, seed) for i in range(n) if i not in done]
    t0 = time.perf_counter()
    with csv_sink(csv_path, FIELDS, done, progress) as (rows, keep):
        from zmpmpc.studies._parallel import run_each

        run_each(run_robot_case, cases, keep, workers=workers, scheduler=scheduler)
    summary = summarize_robot(rows)
    summary.update(seed=seed, wall_time_s=round(time.perf_counter() - t0, 2), resumed=len(done), plant="mujoco",
                   run_on_s=RUN_ON, truth={"min_height_m": TRUTH_MIN_HEIGHT, "end_height_m": TRUTH_END_HEIGHT,
                                           "end_tilt_deg": TRUTH_END_TILT_DEG})
    (out / "soak.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


def summarize_robot(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The LIPM soak's counts (:func:`zmpmpc.studies.soak.summarize`) over robot rollouts, plus ``errors``
    (runs the loop ended with status 'error', with their reasons) and the counts per injected fault."""
    from zmpmpc.studies.soak import csv_bool as b, csv_float as f

    crashes = [r for r in rows if r.get("crash")]
    ok = [r for r in rows if not r.get("crash")]
    by_fault: dict[str, dict[str, int]] = {}
    for r in ok:
        d = by_fault.setdefault(str(r["fault"]), {"runs": 0, "fell": 0, "errors": 0, "caught_runs": 0,
                                                  "undetected_falls": 0, "false_falls": 0})
        d["runs"] += 1
        d["fell"] += r["status"] == "fallen"
        d["errors"] += r["status"] == "error"
        d["caught_runs"] += (f(r["faults"]) + f(r["ik_failed"]) + f(r["sanitized"])) > 0
        d["undetected_falls"] += r["status"] == "ok" and r["truth"] == "fallen"
        d["false_falls"] += r["status"] == "fallen" and r["truth"] == "standing"
    walls = [f(r["wall_s"]) for r in rows if math.isfinite(f(r.get("wall_s")))]
    return {
        "runs": len(rows), "crashes": len(crashes), "nans": sum(1 for r in ok if b(r["nan"])),
        "undetected_falls": sum(1 for r in ok if r["status"] == "ok" and r["truth"] == "fallen"),
        "false_falls": sum(1 for r in ok if r["status"] == "fallen" and r["truth"] == "standing"),
        "fell": sum(1 for r in ok if r["status"] == "fallen"),
        "truth_fallen": sum(1 for r in ok if r["truth"] == "fallen"),
        "errors": sum(1 for r in ok if r["status"] == "error"),
        "faults_caught": int(sum(f(r["faults"]) + f(r["ik_failed"]) + f(r["sanitized"]) for r in ok)),
        "injected": int(sum(f(r["injected"]) for r in ok)),
        "by_fault": dict(sorted(by_fault.items())),
        "rollout_wall_s_median": round(float(np.median(walls)), 2) if walls else math.nan,
        "error_examples": [r["reason"] for r in ok if r["status"] == "error"][:5],
        "crash_examples": [r["crash"] for r in crashes[:5]],
    }


def attribute_falls(out_dir: str | pathlib.Path, seed: int = 0, workers: int | None = None) -> dict[str, Any]:
    """Which falls did the injected fault cause? Every rollout of ``out_dir/soak.csv`` that fell (truth)
    with a fault is run again without it (the same case, ``fault='none'``); a fall that does not happen
    without the fault is the fault's. Writes ``out_dir/attribution.json``: per fault kind the falls, those
    that also happen without the fault (the push or the terrain), and those the fault caused (run indices)."""
    import csv
    import dataclasses
    import json
    import os
    from concurrent.futures import ProcessPoolExecutor

    out = pathlib.Path(out_dir)
    rows = list(csv.DictReader((out / "soak.csv").open(newline="")))
    fell = [r for r in rows if not r.get("crash") and r["truth"] == "fallen" and r["fault"] != "none"]
    cases = [dataclasses.replace(draw_robot_case(int(r["run"]), seed), fault="none") for r in fell]
    nw = workers if workers is not None else (os.cpu_count() or 1)
    if nw <= 1:
        again = [run_robot_case(c) for c in cases]
    else:
        with ProcessPoolExecutor(max_workers=nw) as ex:
            again = list(ex.map(run_robot_case, cases))
    res: dict[str, Any] = {}
    for r, a in zip(fell, again):
        d = res.setdefault(r["fault"], {"falls": 0, "also_without_fault": 0, "caused_by_fault": [], "crashed": 0})
        d["falls"] += 1
        if a.get("crash"):
            d["crashed"] += 1
        elif a["truth"] == "fallen":
            d["also_without_fault"] += 1
        else:
            d["caused_by_fault"].append(int(r["run"]))
    summary = {"seed": seed, "rollouts_rerun": len(cases), "by_fault": dict(sorted(res.items()))}
    (out / "attribution.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary
