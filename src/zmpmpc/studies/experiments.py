"""The paper's HRP-2 experiments (Sec. VII, Figs. 11, 13, 15) on the MuJoCo HRP-2-class model.

Each experiment is a footstep plan over a terrain of carpet tiles (:mod:`zmpmpc.plants.hrp2.sim.terrain`) that
the controller does **not** know (the plan is flat, z = 0, as the paper's robot had no terrain map):
a sole that lands partly on a tile touches only the tile's top, so the real support polygon
shrinks and the robot inclines during the step, the case the strategies are for (Sec. VII, first
paragraph). Every experiment is walked with the configurations :data:`CONFIGURATIONS`:

* ``offline``: the pattern generated once, never regenerated (``WalkConfig.of(regenerate=False)``);
* ``shift``: regenerated every 20 ms from the estimated actual state (Eq. 8), strategy (a) only;
* ``all``: (a) + the next-footstep change (b, alpha, Eq. 19; Eq. 26) + the step-duration change
  (c, beta, Eq. 25), combined as in Sec. VI (Figs. 9, 10);
* ``qp``: the QP adjuster (:mod:`zmpmpc.adjusters.qp`) in place of the analytic combination.

The online configurations regenerate from the estimated actual state (``walk()``'s default
``estimator='measured'``). The experiments (layouts in :data:`zmpmpc.plants.hrp2.sim.terrain.PRESETS`):

* ``fig11`` (Sec. VII-A): open/close sideways walking to the left, 0.1 m per opening, over two
  edges aligned with the walking direction x (terrain ``fig11``: the paper's 14 mm each, the same
  layout as ``fig11_14mm``; 10 mm until the early-touchdown hold, docs/experiments.md).
* ``fig13`` (Sec. VII-B): forward steps, then stepping in place with a platform edge across x under
  part of the sole (terrain ``fig13``: the paper's 28 mm, over which `all` walks and `offline` and
  `shift` fall; docs/experiments.md).
* ``fig15`` (Sec. VII-C): forward walking over a course of edges in both directions (terrain
  ``fig15``; the paper gives no dimensions: our layout of three tiles of the paper's 14 mm, chosen
  by a search so that `shift` falls and `all` walks, also for the neighbouring layouts,
  docs/experiments.md; over the five-tile ``complex`` at 14/28 mm every configuration fails).

Plots (``<name>_hrp2.png``): per configuration and axis, the generated reference ZMP p_gen and the
measured ZMP (ankle F/T sensors, through the estimator) in the stance-foot frame during each single
support, against the permissible region of Fig. 10 (the sole shrunk by the adjuster's margin,
0.03 m, grey); 1 marks the cycles that changed the step duration, 2 the cycles that changed the
next footstep (as the paper's circled 1 and 2); a fall is marked. ``<name>_hrp2_top.png``: the
tiles and the footsteps from above, planned and as walked by each configuration. The video
(``<name>_hrp2.mp4``, 30 frames per simulated second, offscreen) shows the ``all`` run.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from zmpmpc.footsteps import FootstepPlan, GaitTiming, plan_from_body_path
from zmpmpc.geometry import to_local

#: the configurations each experiment is walked with (the first three are the paper's comparison)
CONFIGURATIONS: tuple[str, ...] = ("offline", "shift", "all", "qp")
#: frames per simulated second of the videos
FPS = 30
#: the adjuster's margin: the permissible region is the sole shrunk by it (Fig. 10; analytic default)
MARGIN = 0.03
STEP_DURATION = 0.8
T_DL = 0.1


@dataclass(frozen=True)
class Experiment:
    """One of the paper's experiments: a plan over a terrain preset.

    Attributes:
        name: 'fig11', 'fig13' or 'fig15'.
        title: one line for the plots.
        terrain: a :func:`zmpmpc.plants.hrp2.sim.preset` name.
        axes: the axes plotted in the stance-foot frame (0 = x forward, 1 = y left).
        paper: what the paper reports for it (Sec. VII), for the docs and the JSON.
    """

    name: str
    title: str
    terrain: str
    axes: tuple[int, ...]
    paper: str

    def plan(self, short: bool = False) -> FootstepPlan:
        """The experiment's footstep plan (``short``: fewer steps, for CI)."""
        return PLANS[self.name](short)


def _width() -> float:
    from zmpmpc.plants.hrp2.adapter import MODEL_STEP_WIDTH

    return MODEL_STEP_WIDTH


def sideways_plan(short: bool = False) -> FootstepPlan:
    """Fig. 11: open/close sideways walking to the left, 0.1 m per opening, 3 cycles (short: 1)."""
    from zmpmpc.footsteps import walk_sideways

    return walk_sideways(1 if short else 3, step_length=0.10, step_width=_width(),
                         timing=GaitTiming(step_duration=STEP_DURATION, T_dl=T_DL))


def forward_then_in_place_plan(short: bool = False) -> FootstepPlan:
    """Fig. 13: 2 forward steps of 0.2 m, then 4 steps in place (short: 2 and 1)."""
    n_fwd, n_place = (2, 1) if short else (2, 4)
    body = [np.zeros(3)]
    for _ in range(n_fwd):
        body.append(body[-1] + (0.2, 0.0, 0.0))
    for _ in range(n_place):
        body.append(body[-1].copy())
    return plan_from_body_path(np.array(body), "right", _width(), STEP_DURATION, T_DL, 1.0, 1.0)


def forward_plan(short: bool = False) -> FootstepPlan:
    """Fig. 15: 8 forward steps of 0.2 m (short: 3)."""
    from zmpmpc.footsteps import walk_forward

    return walk_forward(3 if short else 8, step_length=0.2, step_width=_width(),
                        timing=GaitTiming(step_duration=STEP_DURATION, T_dl=T_DL))


PLANS: dict[str, Callable[[bool], FootstepPlan]] = {
    "fig11": sideways_plan, "fig13": forward_then_in_place_plan, "fig15": forward_plan,
}

EXPERIMENTS: dict[str, Experiment] = {
    "fig11": Experiment(
        "fig11", "Fig. 11 (HRP-2 model): walking sideways over 14 mm edges along x (paper: 14 mm)", "fig11", (1,),
        "HRP-2 walked sideways over 14 mm edges aligned with the walking direction; the duration "
        "(1) and the next stepping position (2) were changed; the generated ZMP stayed inside the "
        "permissible region throughout."),
    "fig13": Experiment(
        "fig13", "Fig. 13 (HRP-2 model): forward, then stepping in place on a 28 mm edge across x", "fig13",
        (0, 1),
        "HRP-2 walked forward, then stepped in place with a 28 mm edge under the sole; the permissible "
        "region is wide along x, so the stepping position did not need to be changed."),
    "fig15": Experiment(
        "fig15", "Fig. 15 (HRP-2 model): forward walking over a complex terrain (our layout, 14 mm edges)",
        "fig15", (0, 1),
        "HRP-2 walked through a complex terrain of carpet tiles (no dimensions given) that required "
        "all three strategies; the duration and the stepping position were changed."),
}


def experiment(name: str) -> Experiment:
    """The experiment called ``name`` (:data:`EXPERIMENTS`)."""
    if name not in EXPERIMENTS:
        raise ValueError(f"experiment must be one of {', '.join(EXPERIMENTS)}, got {name!r}")
    return EXPERIMENTS[name]


# ------------------------------------------------------------------------------------------ runs
def run_configuration(plan: FootstepPlan, terrain: Any, configuration: str, sim: Any = None,
                      on_tick: Callable[[int, float], None] | None = None,
                      walk_config: dict[str, Any] | None = None) -> Any:
    """Walk ``plan`` over ``terrain`` with one configuration of :data:`CONFIGURATIONS` (module
    docstring); returns the :class:`~zmpmpc.control.closed_loop.RunResult` and a dict with the QP
    adjuster's fallbacks to the analytic flow by reason (``qp_fallbacks``, empty otherwise).
    ``walk_config``: fields of :class:`~zmpmpc.plants.hrp2.adapter.WalkConfig` (``WalkConfig.of`` names)
    set for every configuration instead of the defaults (e.g. ``{'swing_feedback_error': 'motion'}``)."""
    from zmpmpc.studies.push_table import make_adjuster
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk

    if configuration not in CONFIGURATIONS:
        raise ValueError(f"configuration must be one of {', '.join(CONFIGURATIONS)}, got {configuration!r}")
    over = dict(walk_config or {})
    if "regenerate" in over:
        raise ValueError(f"walk_config must not set 'regenerate' (the configuration does), got {over!r}")
    if configuration == "offline":
        res = walk(plan, "none", config=WalkConfig.of(regenerate=False, **over), terrain=terrain, sim=sim,
                   on_tick=on_tick)
        return res, {"qp_fallbacks": {}}
    adj = make_adjuster(configuration)
    res = walk(plan, adj, config=WalkConfig.of(**over) if over else WalkConfig(), terrain=terrain, sim=sim,
               on_tick=on_tick)
    return res, {"qp_fallbacks": dict(getattr(adj, "fallbacks", {}))}


def stance_frame(res: Any, signal: np.ndarray) -> np.ndarray:
    """``signal`` (K, 2), world frame, in the frame of the stance foot of the step each sample is
    in, during single support only (NaN elsewhere): R(theta_n)^T (p - x_f^n), with the steps and
    footsteps of the plan as walked (``plan_final``: extended steps and moved feet included)."""
    plan = res.plan_final
    t = np.asarray(res.t, float)
    ts = plan.step_start_times()
    n = np.clip(np.searchsorted(ts, t + 1e-9, side="right") - 1, 0, plan.n_steps - 1)
    local = np.full((t.size, 2), np.nan)
    f = plan.footsteps[n]
    single = (t >= ts[n] + plan.T_dl / 2) & (t <= ts[n + 1] - plan.T_dl / 2) & ~plan.standing[n]
    local[single] = to_local(f[single], np.asarray(signal, float)[single])
    return local


def permissible_half(axis: int) -> float:
    """Half-extent of the permissible region along ``axis`` [m]: the sole's half length (x) or
    width (y) minus :data:`MARGIN` (Fig. 10)."""
    from zmpmpc.plants.hrp2.limits import hrp2_limits

    sole = hrp2_limits().sole
    return (sole.length if axis == 0 else sole.width) / 2 - MARGIN


def single_support_phase(res: Any) -> np.ndarray:
    """(K,) the elapsed fraction of the current single support (plan as walked), NaN outside it."""
    plan = res.plan_final
    t = np.asarray(res.t, float)
    ts = plan.step_start_times()
    n = np.clip(np.searchsorted(ts, t + 1e-9, side="right") - 1, 0, plan.n_steps - 1)
    a, b = ts[n] + plan.T_dl / 2, ts[n + 1] - plan.T_dl / 2
    ph = (t - a) / (b - a)
    return np.where((ph >= 0) & (ph <= 1) & ~plan.standing[n], ph, np.nan)


def outside_permissible(res: Any) -> dict[str, float]:
    """How far the generated ZMP leaves the permissible region in single support: the fraction of
    single-support samples outside it (by > 1 mm) and the largest excursion [m], per axis; the
    same within the adjustment window (``*_in_window``: 20-80 % of single support on the robot,
    :data:`zmpmpc.plants.hrp2.limits.HRP2_ADJUST_WINDOW`), where the strategies may act."""
    from zmpmpc.plants.hrp2.limits import HRP2_ADJUST_WINDOW

    local = stance_frame(res, res.zmp_generated)
    ph = single_support_phase(res)
    w0, w1 = HRP2_ADJUST_WINDOW
    out: dict[str, float] = {}
    for axis in (0, 1):
        for tag, keep in (("", np.isfinite(local[:, axis])),
                          ("_in_window", np.isfinite(local[:, axis]) & (ph >= w0) & (ph <= w1))):
            v = local[keep, axis]
            exc = np.maximum(np.abs(v) - permissible_half(axis), 0.0) if v.size else np.zeros(1)
            out[f"{'xy'[axis]}_fraction_outside{tag}"] = float(np.mean(exc > 1e-3)) if v.size else math.nan
            out[f"{'xy'[axis]}_max_outside_m{tag}"] = float(exc.max())
    return out


def configuration_numbers(res: Any) -> dict[str, Any]:
    """The JSON record of one run."""
    from zmpmpc.studies.demo import duration_changes, position_changes

    s = res.summary()
    return {
        "fell": not res.survived, "status": str(res.status), "reason": res.reason,
        "t_end_s": round(float(res.t_end), 3), "sim_time_s": round(res.sim_time, 3),
        "wall_time_s": round(res.wall_time, 2), "samples": int(res.t.size),
        "duration_changes": duration_changes(res), "position_changes": position_changes(res),
        "cycles_duration": sum(1 for c in res.cycles if c.extension_samples > 0),
        "cycles_position": sum(1 for c in res.cycles if np.any(np.asarray(c.applied_delta) != 0)),
        "strategies": s["strategies"], "faults": s["faults"],
        "total_extension_s": s["total_extension_s"], "max_footstep_change_m": s["max_footstep_change_m"],
        "zmp_error_measured_vs_generated_m": s["zmp_error_measured_vs_generated_m"],
        "generated_zmp_outside_permissible": outside_permissible(res),
        "measured_zmp_samples": int(np.sum(np.all(np.isfinite(res.zmp_measured), axis=1))),
    }


def start_offset_xy(start_offset: float | Sequence[float]) -> tuple[float, float]:
    """:func:`run_experiment`'s ``start_offset``, dx or (dx, dy) [m], as (dx, dy); each component finite and
    within +-0.05 m (ValueError otherwise)."""
    try:  # a string, a bool or a sequence of anything but two numbers is refused by name below
        if isinstance(start_offset, (str, bytes, bool, np.bool_)):
            raise TypeError
        off = (float(start_offset), 0.0) if isinstance(start_offset, (int, float)) else tuple(map(float, start_offset))
    except (TypeError, ValueError):
        off = ()
    if len(off) != 2 or not all(np.isfinite(v) and abs(v) <= 0.05 for v in off):
        raise ValueError(f"start_offset must be dx or (dx, dy), each finite and within +-0.05 m, got {start_offset!r}")
    return off


def offset_start(sim: Any, start_offset: float | Sequence[float]) -> Any:
    """``sim`` (an :class:`~zmpmpc.plants.hrp2.sim.Hrp2Sim`) with every later ``reset()`` starting the soles'
    midpoint at ``start_offset`` = dx or (dx, dy) [m] (:func:`start_offset_xy`) on the terrain instead of at
    the plan's origin: ``reset`` bound to ``base_xy=(dx, dy)`` with ``functools.partial``
    (:func:`~zmpmpc.plants.hrp2.adapter.walk` resets the sim it is given). The plan is in the
    support-anchored frame, so the tiles move by (-dx, -dy) under it: a perturbed run. (0, 0) leaves
    ``sim`` untouched. Returns ``sim``."""
    off = start_offset_xy(start_offset)
    if any(off):
        sim.reset = functools.partial(sim.reset, base_xy=off)
    return sim


def offset_record(obj: Any) -> dict[str, Any]:
    """``obj`` (a dataclass with a ``start_offset`` (dx, dy) field: a terrain-table task, a push-table cell)
    as its JSON record: every field, the start offset as [dx, dy] and only when it is not (0, 0), so that an
    unperturbed run's record is the one it had before runs carried an offset."""
    from dataclasses import asdict

    d = asdict(obj)
    if any(obj.start_offset):
        d["start_offset"] = list(obj.start_offset)
    else:
        del d["start_offset"]
    return d


@dataclass(frozen=True)
class ExperimentRun:
    """What :func:`run_experiment` walks: an experiment, its configurations, plan, terrain and loop.

    Attributes:
        name: the experiment (:data:`EXPERIMENTS`: 'fig11', 'fig13', 'fig15').
        configurations: a non-empty subset of :data:`CONFIGURATIONS`, walked in this order.
        short: the experiment's short plan (smoke tests).
        terrain: another :func:`zmpmpc.plants.hrp2.sim.preset` name under the experiment's plan (e.g.
            ``fig11_14mm``, the paper's height), or a :class:`~zmpmpc.plants.hrp2.sim.Terrain` (a
            terrain-table layout, :mod:`zmpmpc.studies.terrain_table`); None: the experiment's own.
        walk_config: :class:`~zmpmpc.plants.hrp2.adapter.WalkConfig` fields set for every configuration
            (:func:`run_configuration`; recorded in the JSON as ``walk_config``).
        start_offset: dx or (dx, dy) [m], each within +-0.05 m: every walk starts with the soles' midpoint
            there instead of at the plan's origin on the terrain (``Hrp2Sim.reset(base_xy=(dx, dy))``; the plan
            is in the support-anchored frame, so the tiles move by (-dx, -dy) under it): a perturbed run
            (1e-9 m changes a walk's last bits; millimetres move the tiles under the soles); recorded in the
            JSON as ``start_offset_m`` (:func:`start_offset_xy`).

    Checked when made: a ValueError names the field, its value and what is allowed.
    """

    name: str
    configurations: Sequence[str] = CONFIGURATIONS
    short: bool = False
    terrain: Any = None
    walk_config: dict[str, Any] | None = None
    start_offset: Any = (0.0, 0.0)

    def __post_init__(self) -> None:
        experiment(self.name)
        object.__setattr__(self, "start_offset", start_offset_xy(self.start_offset))
        if isinstance(self.configurations, str):
            raise ValueError(f"configurations must be a sequence of names, got the string {self.configurations!r}")
        confs = tuple(self.configurations)
        for c in confs:
            if c not in CONFIGURATIONS:
                raise ValueError(f"configurations: each must be one of {', '.join(CONFIGURATIONS)}, got {c!r}")
        if not confs:
            raise ValueError("configurations must not be empty")
        object.__setattr__(self, "configurations", confs)

    def terrain_walked(self) -> tuple[Any, str]:
        """The terrain under the plan and its name: :attr:`terrain` as a preset name or a Terrain, else the
        experiment's preset."""
        from zmpmpc.plants.hrp2.sim import preset

        exp = experiment(self.name)
        if self.terrain is not None and not isinstance(self.terrain, str):  # a Terrain object (terrain table)
            return self.terrain, self.terrain.name
        name = exp.terrain if self.terrain is None else self.terrain
        return preset(name), name


#: run_experiment's 0.1 positional parameters after ``out_dir``
_POSITIONAL_01 = ("configurations", "video", "short", "progress", "log", "terrain", "walk_config")


def run_experiment(run: ExperimentRun | str, out_dir: str | Path, *legacy_args: Any, video: bool = True,
                   progress: bool = True, log: Callable[[str], None] = print, **legacy: Any) -> dict[str, Any]:
    """Walk ``run`` (:class:`ExperimentRun`) with each of its configurations, write ``<name>_hrp2.png``,
    ``<name>_hrp2_top.png`` and (``video``) ``<name>_hrp2.mp4`` of the ``all`` run (else the last) into
    ``out_dir``; return the numbers (``fell``, ``duration_changes``, ``position_changes`` of the ``all``
    run and the same per configuration under ``configurations``). ``progress``: a bar over the
    configurations; ``log`` gets a line per file written.

    Deprecated form (0.1, goes in 0.3; it warns): ``run_experiment(name, out_dir, configurations,
    video=..., short=..., terrain=..., walk_config=...)``, the experiment's name in place of the run."""
    from zmpmpc.plants.hrp2.sim import Hrp2Sim

    run, video, progress, log = _experiment_run(run, legacy_args, legacy, (video, progress, log))
    exp = experiment(run.name)
    off = run.start_offset
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = exp.plan(run.short)
    terrain, terrain_name = run.terrain_walked()
    wc = dict(run.walk_config or {})
    sim = Hrp2Sim(terrain=terrain, foot=wc.get("foot", "rigid"), contact=wc.get("contact", "rigid"))
    offset_start(sim, off)  # walk() resets the sim: every configuration starts at the offset
    results: dict[str, Any] = {}
    extra: dict[str, dict[str, Any]] = {}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(run.configurations), desc=run.name, unit="run")
    confs = tuple(run.configurations)
    video_conf = "all" if "all" in confs else confs[-1]
    files: dict[str, str] = {}
    for conf in confs:
        if bar is not None:
            bar.set_postfix_str(conf)
        recorder = _recorder(sim, run.name) if video and conf == video_conf else None
        res, info = run_configuration(plan, terrain, conf, sim=sim, on_tick=recorder.grab if recorder else None,
                                      walk_config=run.walk_config)
        results[conf], extra[conf] = res, info
        if recorder is not None:
            recorder.close()
            if recorder.write(out / f"{run.name}_hrp2.mp4"):
                files["video"] = str(out / f"{run.name}_hrp2.mp4")
        if bar is not None:
            bar.update(1)
            bar.write(f"{run.name} {conf}: {'walked' if res.survived else 'fell'} "
                      f"({res.sim_time:.1f} s simulated in {res.wall_time:.1f} s)")
    if bar is not None:
        bar.close()
    files["plot"] = plot_experiment(exp, results, out / f"{run.name}_hrp2.png")
    files["top"] = plot_top(exp, terrain, results, out / f"{run.name}_hrp2_top.png")
    numbers = experiment_numbers(run, plan, terrain, {c: configuration_numbers(r) | extra[c]
                                                      for c, r in results.items()})
    numbers["files"] = {k: Path(v).name for k, v in files.items()}
    numbers["command"] = _command(run, terrain_name, video)
    for k, v in files.items():
        log(f"wrote {k}: {v}")
    return numbers


def _experiment_run(run: Any, args: tuple, legacy: dict[str, Any],
                    execution: tuple[bool, bool, Callable[[str], None]]) -> tuple[ExperimentRun, bool, bool, Any]:
    """:func:`run_experiment`'s run and execution settings: the given run, or (deprecated, it warns) the
    run of 0.1's name, positional parameters and keywords."""
    from zmpmpc.studies._deprecated import spec_from_keywords

    if isinstance(run, ExperimentRun):
        if args or legacy:
            raise TypeError("run_experiment(): give the parameter object ExperimentRun or the deprecated "
                            f"name and keywords ({', '.join(sorted(legacy)) or 'positional'}), not both")
        return (run, *execution)
    if len(args) > len(_POSITIONAL_01):
        raise TypeError(f"run_experiment() takes at most {2 + len(_POSITIONAL_01)} positional arguments")
    given = dict(zip(_POSITIONAL_01, args))
    twice = sorted(set(given) & set(legacy))
    if twice:
        raise TypeError(f"run_experiment() got multiple values for argument {twice[0]!r}")
    kw = {**given, **legacy}
    video, progress, log = (kw.pop(k, d) for k, d in zip(("video", "progress", "log"), execution))
    return spec_from_keywords(ExperimentRun, "run_experiment", {"name": run, **kw}), video, progress, log


def _recorder(sim: Any, name: str) -> Any:
    """The video of experiment ``name`` (:class:`zmpmpc.studies.demo.VideoRecorder`, its camera azimuth
    :data:`EXPERIMENT_CAMERA`)."""
    from zmpmpc.studies.demo import VideoRecorder

    return VideoRecorder(sim, azimuth=EXPERIMENT_CAMERA.get(name, 145.0))


def experiment_numbers(run: ExperimentRun, plan: FootstepPlan, terrain: Any,
                       per: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The experiment's JSON record: its name, title, the paper's account, the terrain and plan, the
    ``all`` run's (else the last one's) fall and changes, and ``per`` (each configuration's numbers)."""
    exp = experiment(run.name)
    main = per.get("all", per[tuple(run.configurations)[-1]])
    return {
        "experiment": run.name, "title": exp.title, "paper": exp.paper, "short": run.short,
        "terrain": terrain_record(terrain), "plan": plan_record(plan),
        "fell": main["fell"], "duration_changes": main["duration_changes"],
        "position_changes": main["position_changes"],
        "configurations": per,
        "files": {},
        "walk_config": dict(run.walk_config or {}),
        "start_offset_m": list(run.start_offset),
    }


def _command(run: ExperimentRun, terrain_name: str, video: bool) -> str:
    """The command that reproduces the record (``zmpmpc reproduce``, or the Python call with a walk_config)."""
    exp = experiment(run.name)
    if run.walk_config:
        return (f"zmpmpc.studies.experiments.run_experiment(ExperimentRun({run.name!r}, terrain={terrain_name!r}, "
                f"walk_config={dict(run.walk_config)!r}, start_offset={run.start_offset!r}), DIR, video={video})")
    off = run.start_offset
    return (f"zmpmpc reproduce {run.name} --out DIR" + (" --short" if run.short else "")
            + ("" if video else " --no-video")
            + ("" if terrain_name == exp.terrain else f" --terrain {terrain_name}")
            + (f" --perturb={off[0]!r},{off[1]!r}" if any(off) else ""))


#: camera azimuth per experiment [deg] (sideways walking is seen from the front)
EXPERIMENT_CAMERA = {"fig11": 180.0, "fig13": 135.0, "fig15": 135.0}


def terrain_record(terrain: Any) -> dict[str, Any]:
    """The tiles of ``terrain`` (JSON)."""
    return {"name": terrain.name, "tiles": [
        {"x": [t.x0, t.x1], "y": [t.y0, t.y1], "base_m": t.base, "height_m": t.height} for t in terrain.tiles]}


def plan_record(plan: FootstepPlan) -> dict[str, Any]:
    """The plan's footsteps and durations (JSON)."""
    return {"footsteps": np.round(plan.footsteps, 4).tolist(), "durations_s": np.round(plan.durations, 4).tolist(),
            "sides": list(plan.sides) if hasattr(plan, "sides") else None}


# ----------------------------------------------------------------------------------------- plots
def plot_experiment(exp: Experiment, results: dict[str, Any], path: Path) -> str:
    """The paper-style plot (module docstring): one row per configuration, one column per axis."""
    from zmpmpc._style import pyplot, save

    plt = pyplot()
    confs = list(results)
    fig, axes = plt.subplots(len(confs), len(exp.axes), figsize=(6.2 * len(exp.axes), 2.1 * len(confs) + 0.6),
                             sharex=True, squeeze=False)
    for row, conf in enumerate(confs):
        res = results[conf]
        gen = stance_frame(res, res.zmp_generated)
        meas = stance_frame(res, res.zmp_measured)
        plan = res.plan_final
        ts = plan.step_start_times()
        for col, axis in enumerate(exp.axes):
            ax = axes[row, col]
            half = permissible_half(axis)
            lim = 0.11 if axis == 0 else 0.075
            for n in range(plan.n_steps):
                if plan.standing[n] or ts[n] > res.t_end:
                    continue
                a, b = plan.single_support_interval(n)
                ax.fill_between([a, min(b, res.t_end)], -half, half, color="0.82", lw=0,
                                label="permissible region" if n == 1 else None)
            ax.plot(res.t, meas[:, axis], color="k", lw=0.5, alpha=0.55, label="measured ZMP (ankle F/T)")
            ax.plot(res.t, gen[:, axis], color="tab:red", lw=1.0, label="generated reference ZMP")
            seen: set[tuple[int, str]] = set()
            for c in res.cycles:
                changed_position = bool(np.any(np.asarray(c.applied_delta) != 0))
                if not (c.extension_samples > 0 or changed_position):
                    continue
                f = plan.footsteps[min(c.step, plan.n_steps - 1)]
                y = to_local(f, c.p_gen_next)[axis]
                dur = c.extension_samples > 0 and not changed_position
                y = float(np.clip(y, -0.95 * lim, 0.95 * lim))  # beyond the axis: drawn at its edge
                ax.plot(c.t, y, "o" if dur else "s", ms=3, color="tab:blue" if dur else "tab:orange")
                if (c.step, c.strategy) not in seen:
                    seen.add((c.step, c.strategy))
                    ax.annotate("1" if dur else "2", (c.t, y), xytext=(3, 5), textcoords="offset points",
                                fontsize=9, fontweight="bold", color="tab:blue" if dur else "tab:orange")
            if not res.survived:
                ax.axvline(res.t_end, color="tab:red", lw=1.5, ls=":")
                ax.text(res.t_end, half, " fell", color="tab:red", fontsize=8, va="bottom")
            ax.set_ylim(-lim, lim)
            ax.set_ylabel(f"{conf}\n{'xy'[axis]} in stance foot [m]\n(of the plan frame)", fontsize=8)
            if row == 0:
                ax.set_title(f"{'forward x' if axis == 0 else 'sideways y'}", fontsize=9)
    axes[0, 0].legend(fontsize=6.5, loc="lower left", ncol=3)
    for col in range(len(exp.axes)):
        axes[-1, col].set_xlabel("t [s]   1 = step duration changed, 2 = next footstep changed")
    fig.suptitle(exp.title, fontsize=10)
    save(fig, path)
    return str(path)


def plot_top(exp: Experiment, terrain: Any, results: dict[str, Any], path: Path) -> str:
    """Tiles (shade = height) and footsteps from above: planned, and as walked by each configuration."""
    from matplotlib.patches import Rectangle

    from zmpmpc._style import pyplot, save
    from zmpmpc.plants.hrp2.limits import hrp2_limits
    from zmpmpc.control.support import sole_corners

    plt = pyplot()
    sole = hrp2_limits().sole
    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    first = next(iter(results.values()))
    pts = np.vstack([first.plan_initial.footsteps[:, :2]] + [r.plan_final.footsteps[:, :2] for r in results.values()])
    xmin, xmax = pts[:, 0].min() - 0.35, pts[:, 0].max() + 0.35
    ymin, ymax = pts[:, 1].min() - 0.3, pts[:, 1].max() + 0.3
    for t in terrain.tiles:
        ax.add_patch(Rectangle((t.x0, t.y0), t.x1 - t.x0, t.y1 - t.y0, color="tab:brown",
                               alpha=0.18 + 6 * t.height * (1 + t.base / max(t.height, 1e-9)) / 2, lw=0))
        ax.text(min(t.x1, xmax) - 0.01, min(t.y1, ymax) - 0.01, f"{1000 * t.top:.0f} mm", fontsize=6, ha="right",
                va="top", color="tab:brown", clip_on=True)
    for n, f in enumerate(first.plan_initial.footsteps):
        c = sole_corners(f, sole.length, sole.width)
        c = np.vstack([c, c[:1]])
        ax.plot(c[:, 0], c[:, 1], "k--", lw=0.8, label="planned" if n == 0 else None)
    from zmpmpc.studies.demo import PLOT_FRAME, com_in_plan_frame

    for i, (conf, res) in enumerate(results.items()):
        com = com_in_plan_frame(res)  # the plan's frame, as the footsteps (the tiles: MuJoCo's, = it at the start)
        ax.plot(com[:, 0], com[:, 1], color=f"C{i}", lw=0.9,
                label=f"{conf}: CoM ({'walked' if res.survived else f'fell {res.t_end:.1f} s'})")
        if conf == "all":
            for n, f in enumerate(res.plan_final.footsteps):
                c = sole_corners(f, sole.length, sole.width)
                c = np.vstack([c, c[:1]])
                ax.plot(c[:, 0], c[:, 1], color=f"C{i}", lw=0.9, label="all: walked footsteps" if n == 0 else None)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x [m], {PLOT_FRAME}")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=6.5, loc="upper left")
    ax.set_title(f"{exp.name}: terrain '{terrain.name}' (brown: tiles, darker = higher) and footsteps", fontsize=9)
    save(fig, path)
    return str(path)
