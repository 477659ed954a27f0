"""A randomized soak of the closed loop on the LIPM plant (``zmpmpc soak --n 1000 --out DIR``).

Each rollout draws, from one seeded generator per rollout index (so any rollout is reproducible
alone): a plan (forward, sideways, in place or turning; step length, width, turn, duration and
T_dl within the loop's limits), a push (magnitude 0-1.2 body weights, any horizontal direction, any
phase of any single-support step, 0.03-0.2 s long), plant lag and sensor noise, and an adjuster
(every one, the QP ones included). Faults are injected: each adjuster call raises with probability
``fault_rate`` (the controller must isolate it), and for the QP adjusters each solve fails with
probability ``fault_rate`` (the adjuster must fall back).

**Ground truth.** Each rollout is run twice: as the push tables run it, and once more with the fall
criteria switched off (``fall_margin`` and ``max_com_error`` huge) and 4 s of settling. A LIPM whose
ZMP is confined to its support polygon either stops over it or diverges exponentially (x 34 per
second at omega = 3.5 1/s), so after 4 s the truth is unambiguous: *fallen* when the CoM ends more
than 0.3 m from the final support polygon. A run that the loop called 'ok' but whose truth is fallen
is an **undetected fall**; one the loop called 'fallen' whose truth stands is a **false fall**
(detection is allowed to be early only by the fall margin's meaning: the capture point was then
already farther from every reachable support than any step could recover).

Outputs: ``DIR/soak.csv`` (one line per rollout, appended as each finishes: an interrupted soak
resumes from it), ``DIR/soak.json`` (``runs``, ``crashes``, ``nans``, ``undetected_falls``,
``false_falls``, ``faults_caught``, decision times per adjuster).
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import pathlib
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Iterator, Sequence, TypedDict

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.qp import Problem, Solution

#: adjusters the soak draws from ("offline" runs without regeneration)
SOAK_ADJUSTERS = ("offline", "shift", "shift+duration", "shift+position", "all", "qp", "qp-f3", "qp-f4")
GAITS = ("forward", "sideways", "in_place", "turning")
#: truth: fallen when the CoM ends this far [m] from the final support polygon after the long settle
TRUTH_DISTANCE = 0.3
FIELDS = ("run", "gait", "adjuster", "push_bw", "push_deg", "push_step", "push_phase", "push_s", "zmp_lag",
          "noise", "status", "truth", "crash", "nan", "faults", "fallbacks", "cycle_median_us", "cycle_max_us",
          "t_end", "reason")


@dataclass(frozen=True)
class SoakCase:
    """One randomized rollout (see the module docstring for the ranges)."""

    run: int
    gait: str
    n_walking_steps: int
    step_length: float
    step_width: float
    step_duration: float
    T_dl: float
    turn_deg: float
    adjuster: str
    push_bw: float
    push_deg: float
    push_step: int
    push_phase: float
    push_s: float
    zmp_lag: float
    noise: float
    fault_rate: float
    seed: int
    #: changes of the loop's configuration from ``LoopConfig()`` as TOML text (``zmpmpc soak --config``;
    #: :func:`zmpmpc.studies.push_table.run_config_text`), "" = none
    config: str = ""


def draw_case(run: int, seed: int = 0, fault_rate: float = 0.05) -> SoakCase:
    """The rollout ``run`` of the soak with base ``seed`` (deterministic)."""
    rng = np.random.default_rng([seed, run])
    gait = GAITS[int(rng.integers(len(GAITS)))]
    T = 0.01
    dur = round(float(rng.uniform(0.6, 1.2)) / T) * T
    T_dl = float(rng.choice([0.1, 0.2]))
    n = int(rng.integers(3, 7))
    length = float(rng.uniform(0.0, 0.3)) if gait == "forward" else float(rng.uniform(0.0, 0.2))
    width = float(rng.uniform(0.21, 0.27))
    # keep the plan inside the loop's limits (validate_plan): a swing covers 2 step lengths in the
    # single support T_ss with the quintic's peaks 1.875 d / T_ss and 5.774 d / T_ss^2 (SwingLimits
    # 2 m/s, 15 m/s^2); sideways openings stay inside the landing area's 0.45 m
    t_ss = dur - T_dl
    length = min(length, 0.95 * min(2.0 * t_ss / 1.875, 15.0 * t_ss**2 / 5.774) / 2.0)
    if gait == "sideways":
        length = min(length, 0.45 - width - 0.005)
    if gait == "turning":  # a turning step lands slightly inside the straight neutral width
        width = max(width, 0.225)
    return SoakCase(
        run=run, gait=gait, n_walking_steps=n, step_length=length,
        step_width=width, step_duration=dur, T_dl=T_dl,
        turn_deg=float(rng.uniform(-15.0, 15.0)), adjuster=SOAK_ADJUSTERS[int(rng.integers(len(SOAK_ADJUSTERS)))],
        push_bw=float(rng.uniform(0.0, 1.2)), push_deg=float(rng.uniform(0.0, 360.0)),
        push_step=int(rng.integers(1, n + 1)), push_phase=float(rng.uniform(0.0, 0.95)),
        push_s=float(rng.uniform(0.03, 0.2)), zmp_lag=float(rng.choice([0.0, float(rng.uniform(0.0, 0.05))])),
        noise=float(rng.choice([0.0, float(rng.uniform(0.0, 1.0))])), fault_rate=fault_rate,
        seed=int(rng.integers(2**31)))


class _GaitKw(TypedDict):
    """The keywords every gait builder of :mod:`zmpmpc.footsteps` takes from a case."""

    step_width: float
    timing: Any


def case_plan(c: SoakCase):
    """The footstep plan of a case."""
    from zmpmpc.footsteps import GaitTiming, step_in_place, walk_forward, walk_sideways, walk_turning

    kw = _GaitKw(step_width=c.step_width, timing=GaitTiming(step_duration=c.step_duration, T_dl=c.T_dl))
    if c.gait == "forward":
        return walk_forward(c.n_walking_steps, step_length=c.step_length, **kw)
    if c.gait == "sideways":
        return walk_sideways(max(1, c.n_walking_steps // 2), step_length=max(0.02, c.step_length), **kw)
    if c.gait == "in_place":
        return step_in_place(c.n_walking_steps, **kw)
    return walk_turning(c.n_walking_steps, step_length=c.step_length, turn_per_step=math.radians(c.turn_deg), **kw)


class FaultInjector:
    """Wraps an adjuster: each call raises with probability ``rate`` (seeded)."""

    def __init__(self, inner: Any, rate: float, seed: int) -> None:
        self.inner, self.rate = inner, rate
        self.name = getattr(inner, "name", "adjuster")
        self.rng = np.random.default_rng(seed)
        self.injected = 0

    def adjust(self, ctx: Any) -> Any:
        if self.rng.random() < self.rate:
            self.injected += 1
            raise RuntimeError("injected adjuster failure (soak)")
        return self.inner.adjust(ctx)


class _FailingSolves:
    """Patches ``zmpmpc.qp.solve_problem`` for one rollout: each solve fails with probability ``rate``."""

    def __init__(self, rate: float, seed: int) -> None:
        self.rate, self.rng, self.injected = rate, np.random.default_rng(seed + 1), 0

    def __enter__(self) -> "_FailingSolves":
        import zmpmpc.qp as qp

        self._qp, self._orig = qp, qp.solve_problem

        def solve(problem: Problem, solver: str, warm_start: Any = None, **kw: Any) -> Solution:
            sol = self._orig(problem, solver, warm_start, **kw)
            if self.rng.random() < self.rate:
                self.injected += 1
                sol.status, sol.found = "failed", False
            return sol

        qp.solve_problem = solve
        return self

    def __exit__(self, *exc: Any) -> None:
        self._qp.solve_problem = self._orig


def _rollout(c: SoakCase, plan: Any, disturbances: list, plant_kw: dict, truth: bool) -> tuple[Any, int]:
    """One run of the case (the same adjuster, faults and noise seeds both times); ``truth``: no fall
    criteria and 4 s of settling. Returns (RunResult, injected solve failures)."""
    from zmpmpc.adjusters import get_adjuster
    from zmpmpc.control.config import route_settings
    from zmpmpc.plants.lipm.adapter import LoopConfig, run
    from zmpmpc.plants.lipm.plant import PlantConfig
    from zmpmpc.studies.push_table import make_adjuster

    extra = dict(fall_margin=1e6, max_com_error=1e6) if truth else {}
    base = LoopConfig()
    if c.config:
        from zmpmpc.control.config_file import from_table, loads

        base = from_table(base, loads(c.config)["c"])
    loop = route_settings(base, {"regenerate": c.adjuster != "offline", **({"settle_time": 4.0} if truth else {})})
    inner = "none" if c.adjuster == "offline" else make_adjuster(c.adjuster)
    adj = FaultInjector(get_adjuster(inner) if isinstance(inner, str) else inner, c.fault_rate, c.seed)
    with _FailingSolves(c.fault_rate if c.adjuster.startswith("qp") else 0.0, c.seed) as fs:
        r = run(plan, adj, plant_config=PlantConfig(**plant_kw, **extra), disturbances=disturbances, loop=loop,
                seed=c.seed)
    return r, fs.injected


def _truth(r: Any) -> str:
    """'fallen' when the CoM ends more than TRUTH_DISTANCE from the final support polygon."""
    from zmpmpc.control.controller import SupportTracker
    from zmpmpc.control.config import StepLimits

    p = r.plan_final
    poly, _, _ = SupportTracker(StepLimits().sole).at(p, p.step_start_times(), r.t_end, p.n_steps - 1)
    c_end = r.com[-1]
    if not np.all(np.isfinite(c_end)):
        return "fallen"
    return "fallen" if poly.distance(float(c_end[0]), float(c_end[1])) > TRUTH_DISTANCE else "standing"


def run_case(c: SoakCase) -> dict[str, Any]:
    """One rollout and its ground truth -> one CSV row (a crash is caught and reported)."""
    from zmpmpc.plants.lipm.plant import push

    row: dict[str, Any] = {k: getattr(c, k) for k in ("run", "gait", "adjuster", "push_bw", "push_deg", "push_step",
                                                        "push_phase", "push_s", "zmp_lag", "noise")}
    row.update(status="", truth="", crash="", nan=False, faults=0, fallbacks=0, cycle_median_us=math.nan,
               cycle_max_us=math.nan, t_end=math.nan, reason="")
    try:
        plan = case_plan(c)
        step = min(c.push_step, plan.n_steps - 2)
        while step > 0 and plan.is_double_support_step(step):
            step -= 1
        a, b = plan.single_support_interval(step)
        d = (math.cos(math.radians(c.push_deg)), math.sin(math.radians(c.push_deg)))
        disturbances = [push(a + c.push_phase * (b - a), c.push_s, c.push_bw, d)] if c.push_bw > 0 else []
        plant_kw = dict(zmp_lag=c.zmp_lag, noise_com=1e-3 * c.noise, noise_vel=5e-3 * c.noise,
                        noise_zmp=2e-3 * c.noise)
        r, injected = _rollout(c, plan, disturbances, plant_kw, truth=False)
        logs = (r.com, r.vel, r.zmp_generated, r.zmp_designed, r.zmp_demanded)
        row.update(status=str(r.status), reason=r.reason[:120], t_end=round(r.t_end, 3),
                   nan=bool(not all(np.all(np.isfinite(x)) for x in logs)), faults=len(r.faults),
                   fallbacks=injected)
        if r.cycle_times.size:
            row.update(cycle_median_us=round(float(np.median(r.cycle_times)) * 1e6, 1),
                       cycle_max_us=round(float(np.max(r.cycle_times)) * 1e6, 1))
        row["truth"] = _truth(_rollout(c, plan, disturbances, plant_kw, truth=True)[0])
    except Exception as exc:  # noqa: BLE001 - a crash is what the soak counts
        row.update(crash=f"{type(exc).__name__}: {exc}"[:200], reason=traceback.format_exc(limit=3)[-300:])
    return row


@contextlib.contextmanager
def csv_sink(csv_path: pathlib.Path, fields: Sequence[str], done: dict[int, dict[str, Any]],
             progress: Callable[[dict[str, Any]], None] | None = None
             ) -> Iterator[tuple[list[dict[str, Any]], Callable[[dict[str, Any]], None]]]:
    """The resumable rows of a soak: ``(rows, keep)``, ``rows`` starting with ``done`` (the rows
    already in ``csv_path``), ``keep(row)`` appending a finished rollout to the file (flushed at once,
    so a killed run keeps it), to ``rows`` and to ``progress``. A torn last line of an interrupted run
    is ended first, and a new file gets the header."""
    new_file = not csv_path.exists() or csv_path.stat().st_size == 0
    if not new_file and not csv_path.read_bytes().endswith(b"\n"):
        with csv_path.open("a") as fh:  # end a torn last line, or the next row would be lost with it
            fh.write("\n")
    rows = list(done.values())
    with csv_path.open("a", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(fields))
        if new_file:
            w.writeheader()

        def keep(row: dict[str, Any]) -> None:
            w.writerow(row)
            fh.flush()
            rows.append(row)
            if progress:
                progress(row)

        yield rows, keep


def _done(csv_path: pathlib.Path, fields: tuple[str, ...] = FIELDS) -> dict[int, dict[str, Any]]:
    """The finished rollouts of a soak's CSV by run index (torn or unfinished lines left out)."""
    if not csv_path.exists():
        return {}
    out: dict[int, dict[str, Any]] = {}
    with csv_path.open(newline="") as fh:
        for rec in csv.DictReader(fh):
            # a torn line (the soak was killed while writing) lacks fields: run it again
            if any(rec.get(k) is None for k in fields) or not (rec["status"] or rec["crash"]):
                continue
            try:
                out[int(rec["run"])] = rec
            except ValueError:
                continue
    return out


def soak(out_dir: str | pathlib.Path, n: int = 1000, seed: int = 0, fault_rate: float = 0.05,
         workers: int | None = None, progress: Callable[[dict[str, Any]], None] | None = None,
         config: dict[str, Any] | None = None) -> dict[str, Any]:
    """Run the soak (module docstring); resume from ``out_dir/soak.csv``; write ``soak.json``.
    ``config``: changes of every rollout's ``LoopConfig`` from ``LoopConfig()`` (nested form; each
    rollout still sets ``regenerate`` and the truth run's settling); written as ``out_dir/config.toml``
    (a soak resumed with another configuration is refused)."""
    from zmpmpc._validate import integer_in

    n = integer_in("n", n, 1, 10**6)
    if not 0.0 <= fault_rate <= 1.0:
        raise ValueError(f"fault_rate must be in [0, 1], got {fault_rate!r}")
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    csv_path = out / "soak.csv"
    done = _done(csv_path)
    from dataclasses import replace

    from zmpmpc.control.config_file import dumps, from_table, loads
    from zmpmpc.plants.lipm.adapter import LoopConfig
    from zmpmpc.studies.push_table import run_config_text

    text = run_config_text("lipm", config)
    written = dumps({"loop": from_table(LoopConfig(), loads(text)["c"]) if text else LoopConfig()},
                    header="zmpmpc soak: every rollout's LoopConfig before its own regenerate / settling")
    cfg_path = out / "config.toml"
    if done and cfg_path.exists() and cfg_path.read_text(encoding="utf-8") != written:
        raise ValueError(f"{csv_path} was run with another configuration ({cfg_path}); use another folder")
    cfg_path.write_text(written, encoding="utf-8")
    cases = [replace(draw_case(i, seed, fault_rate), config=text) for i in range(n) if i not in done]
    t0 = time.perf_counter()
    with csv_sink(csv_path, FIELDS, done, progress) as (rows, keep):
        nw = workers if workers is not None else (os.cpu_count() or 1)
        if nw <= 1:
            for c in cases:
                keep(run_case(c))
        else:
            with ProcessPoolExecutor(max_workers=nw) as ex:
                for f in as_completed([ex.submit(run_case, c) for c in cases]):
                    keep(f.result())
    summary = summarize(rows)
    summary.update(seed=seed, fault_rate=fault_rate, config=config or {},
                   wall_time_s=round(time.perf_counter() - t0, 2), resumed=len(done), truth_distance_m=TRUTH_DISTANCE)
    (out / "soak.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    return summary


def csv_bool(v: Any) -> bool:
    """A rollout row's boolean, as run_case returns it (True) or as the CSV holds it ('True')."""
    return v is True or str(v) == "True"


def csv_float(v: Any) -> float:
    """A rollout row's number, from the row or the CSV ('' or None: nan)."""
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def summarize(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts and decision-time percentiles over the rollouts (rows from run_case or the CSV)."""
    b, f = csv_bool, csv_float
    crashes = [r for r in rows if r.get("crash")]
    ok = [r for r in rows if not r.get("crash")]
    times: dict[str, list[float]] = {}
    for r in ok:
        if math.isfinite(f(r["cycle_max_us"])):
            times.setdefault(r["adjuster"], []).append(f(r["cycle_max_us"]))
    return {
        "runs": len(rows), "crashes": len(crashes), "nans": sum(1 for r in ok if b(r["nan"])),
        "undetected_falls": sum(1 for r in ok if r["status"] == "ok" and r["truth"] == "fallen"),
        "false_falls": sum(1 for r in ok if r["status"] == "fallen" and r["truth"] == "standing"),
        "fell": sum(1 for r in ok if r["status"] == "fallen"),
        "faults_caught": int(sum(f(r["faults"]) for r in ok)),
        "fallbacks": int(sum(f(r["fallbacks"]) for r in ok)),
        "worst_cycle_us_by_adjuster": {a: {"median": round(float(np.median(v)), 1), "max": round(float(np.max(v)), 1),
                                           "runs": len(v)} for a, v in sorted(times.items())},
        "crash_examples": [r["crash"] for r in crashes[:5]],
    }
