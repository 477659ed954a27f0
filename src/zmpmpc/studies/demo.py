"""``zmpmpc demo``: the MuJoCo HRP-2 walks an embedded scenario in the paper's closed loop.

The default scenario (:class:`DemoScenario`): 4 forward steps of 0.2 m, a push of 0.45 body weight
forward at the middle of the single support of step 3 (lasting 10 % of it), then 2 cycles of
open/close sideways walking to the left of 0.1 m, with 0.8 s steps and T_dl = 0.1 s. The pattern
is regenerated every 20 ms from the estimated actual state (Sec. IV) with the ``all`` adjuster
(Sec. VI); the push is one that ``shift`` (strategy a alone) does not survive in this scenario
(measured: ``shift`` falls at 4.97 s, ``all`` walks with 8 footstep-change cycles; docs/wholebody.md),
so the recovery needs a footstep change.

Outputs in ``out_dir``: ``demo.png`` (designed / generated / measured ZMP and CoM, x and y, the
push and the step changes marked; footsteps seen from above, planned and as walked),
``demo.mp4`` (30 frames per simulated second, rendered offscreen; ``video=False`` skips it) and
``summary.json`` (``fell``, ``sim_time_s``, ``wall_time_s``, ``duration_changes``,
``position_changes`` and more).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from zmpmpc._validate import integer_in, nonnegative, positive
from zmpmpc.footsteps import FootstepPlan, plan_from_body_path

#: frames per simulated second of the video
FPS = 30


@dataclass(frozen=True)
class DemoScenario:
    """The demo's walk and push.

    Attributes:
        forward_steps, step_length: forward walking steps and their length [m].
        sideways_cycles, sideways_step: open/close sideways cycles to the left and the opening [m].
        push_bw: push magnitude as a fraction of body weight (0 = none); push_direction: one of
            'forward', 'backward', 'outward', 'inward' (relative to the stance foot);
            push_step, push_phase: the pushed single-support step and the phase the push starts at.
        terrain: a :func:`zmpmpc.plants.hrp2.sim.preset` name.
    """

    forward_steps: int = 4
    step_length: float = 0.2
    sideways_cycles: int = 2
    sideways_step: float = 0.1
    push_bw: float = 0.45
    push_direction: str = "forward"
    push_step: int = 3
    push_phase: float = 0.5
    terrain: str = "flat"

    def __post_init__(self) -> None:
        integer_in("forward_steps", self.forward_steps, 1, 20)
        integer_in("sideways_cycles", self.sideways_cycles, 0, 10)
        if not 0.0 <= self.step_length <= 0.3:
            raise ValueError(f"step_length must be in [0, 0.3] m, got {self.step_length!r}")
        if not 0.0 < self.sideways_step <= 0.2:
            raise ValueError(f"sideways_step must be in (0, 0.2] m, got {self.sideways_step!r}")
        nonnegative("push_bw", self.push_bw)
        if self.push_bw > 2.0:
            raise ValueError(f"push_bw must be in [0, 2] body weights, got {self.push_bw!r}")
        if not 0.0 <= self.push_phase < 1.0:
            raise ValueError(f"push_phase must be in [0, 1), got {self.push_phase!r}")
        positive("push_step", self.push_step)

    @classmethod
    def short(cls) -> "DemoScenario":
        """A shorter scenario (3 forward steps, the push at step 2, 1 sideways cycle) for smoke tests.

        Its push is 0.42 bw: pushed one step earlier, with one step less to recover before the
        sideways walk, ``all`` falls at 0.45 bw and walks at 0.42 (5 footstep-change cycles)."""
        return cls(forward_steps=3, sideways_cycles=1, push_step=2, push_bw=0.42)


def demo_plan(sc: DemoScenario) -> FootstepPlan:
    """Forward steps, then open/close sideways cycles: the body point moves by ``sideways_step``
    on each left swing and stays on each right swing, so the left foot opens and the right closes
    back to the neutral width (never inside it, Fig. 10)."""
    from zmpmpc.plants.hrp2.adapter import MODEL_STEP_WIDTH

    body = [np.zeros(3)]
    for _ in range(sc.forward_steps):
        body.append(body[-1] + (sc.step_length, 0.0, 0.0))
    # swings alternate right, left, ... starting with the right: swing k is a left swing for even k
    k = sc.forward_steps + 1
    for _ in range(2 * sc.sideways_cycles + (1 if sc.sideways_cycles and k % 2 == 1 else 0)):
        body.append(body[-1] + ((0.0, sc.sideways_step, 0.0) if k % 2 == 0 else (0.0, 0.0, 0.0)))
        k += 1
    return plan_from_body_path(np.array(body), "right", MODEL_STEP_WIDTH, 0.8, 0.1, 1.0, 1.0)


@dataclass(frozen=True)
class DemoRun:
    """What :func:`run_demo` walks: the scenario, the adjuster and the robot's configuration.

    Attributes:
        scenario: the walk and the push (:class:`DemoScenario`).
        adjuster: 'offline' (the pattern generated once: ``regenerate=False``), a name of
            :func:`zmpmpc.adjusters.get_adjuster` or a push-table QP row
            (:data:`zmpmpc.studies.push_table.QP_CONFIGURATIONS`).
        config: the :class:`~zmpmpc.plants.hrp2.adapter.WalkConfig` (None: ``WalkConfig()``).
        foot, contact: the robot's foot and contact presets set on it (``WalkConfig.foot``,
            ``WalkConfig.contact``; None keeps the config's).

    Checked when made: a ValueError names the field, its value and what is allowed.
    """

    scenario: DemoScenario = DemoScenario()
    adjuster: str = "all"
    config: Any = None
    foot: str | None = None
    contact: str | None = None

    def __post_init__(self) -> None:
        from zmpmpc.adjusters import ADJUSTER_NAMES, canonical_name
        from zmpmpc.plants.hrp2.model.hrp2_params import CONTACT_PRESETS, FOOT_PRESETS
        from zmpmpc.studies.push_table import QP_CONFIGURATIONS

        if not isinstance(self.scenario, DemoScenario):
            raise ValueError(f"scenario must be a DemoScenario, got {self.scenario!r}")
        a = self.adjuster
        if a != "offline" and canonical_name(a) not in ADJUSTER_NAMES and a not in QP_CONFIGURATIONS:
            raise ValueError(f"adjuster must be 'offline', one of {', '.join(ADJUSTER_NAMES)} or a QP row "
                             f"({', '.join(QP_CONFIGURATIONS)}), got {a!r}")
        if self.foot is not None and self.foot not in FOOT_PRESETS:
            raise ValueError(f"foot must be None or one of {', '.join(FOOT_PRESETS)}, got {self.foot!r}")
        if self.contact is not None and self.contact not in CONTACT_PRESETS:
            raise ValueError(f"contact must be None or one of {', '.join(CONTACT_PRESETS)}, got {self.contact!r}")

    def walk_config(self) -> Any:
        """The configuration walked: :attr:`config` (default ``WalkConfig()``) with the foot and contact
        presets set and, for 'offline', ``regenerate=False``."""
        from zmpmpc.control.config import route_settings
        from zmpmpc.plants.hrp2.adapter import WalkConfig

        cfg = self.config if self.config is not None else WalkConfig()
        presets = {k: v for k, v in (("foot", self.foot), ("contact", self.contact)) if v is not None}
        if presets:
            cfg = route_settings(cfg, presets)
        if self.adjuster == "offline":
            cfg = route_settings(cfg, {"regenerate": False})
        return cfg


#: a per-tick hook of the walk: ``hook(k, t)`` after every 1 ms tick
TickHook = Callable[[int, float], None]


def run_demo(out_dir: str | Path, run: DemoRun | None = None, *, video: bool = True, view: bool = False,
             progress: bool = True, log: Callable[[str], None] = print, **legacy: Any) -> dict[str, Any]:
    """Walk ``run`` (:class:`DemoRun`; default the demo scenario with ``all``), write the plot, the video
    (``video``), ``summary.json`` and ``config.toml`` (the run's configuration: ``[walk]``,
    ``[adjuster]``, ``[scenario]``; ``zmpmpc demo --config`` reads it) into ``out_dir``; return the
    summary. ``view`` shows the MuJoCo viewer while it walks (needs a display); ``progress`` a
    progress bar; ``log`` gets a line per file written.

    Deprecated form (0.1, goes in 0.3; it warns): ``run_demo(out_dir, scenario, adjuster=..., config=...,
    foot=..., contact=...)``, the fields of :class:`DemoRun` (the scenario also positional)."""
    from zmpmpc.plants.hrp2.adapter import walk
    from zmpmpc.plants.hrp2.sim import Hrp2Sim, preset
    from zmpmpc.studies.push_table import make_adjuster

    run = _demo_run(run, legacy)
    sc = run.scenario
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = demo_plan(sc)
    pushes = demo_pushes(sc, plan)
    cfg = run.walk_config()
    sim = Hrp2Sim(terrain=preset(sc.terrain), foot=cfg.foot, contact=cfg.contact)
    t_total = plan.t_end + cfg.settle_time
    n_ticks = int(math.floor((t_total - plan.t0) / sim.dt + 1e-9)) + 1
    bar = _progress_bar(n_ticks, sim.dt) if progress else None
    recorder = VideoRecorder(sim) if video else None
    viewer = _Viewer(sim) if view else None
    hooks: list[TickHook] = []
    if bar is not None:
        hooks.append(_bar_hook(bar))
    if recorder is not None:
        hooks.append(recorder.grab)
    if viewer is not None:
        hooks.append(viewer.show)

    def on_tick(k: int, t: float) -> None:
        for h in hooks:
            h(k, t)

    res = walk(plan, make_adjuster(run.adjuster) if run.adjuster != "offline" else "none",
               config=cfg,
               pushes=pushes, sim=sim, on_tick=on_tick)
    if bar is not None:
        bar.update(bar.total - bar.n) if res.survived else None
        bar.close()
    if viewer is not None:
        viewer.close()
    paths = write_demo_files(out, res, pushes, run, cfg, recorder)
    summary = demo_summary(res, run, pushes, paths)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n", encoding="utf-8")
    for k, v in paths.items():
        log(f"wrote {k}: {v}")
    return summary


def _demo_run(run: Any, legacy: dict[str, Any]) -> DemoRun:
    """:func:`run_demo`'s run: the given one, the default, or the deprecated keywords' (a
    :class:`DemoScenario` in its place is 0.1's positional scenario)."""
    from zmpmpc.studies._deprecated import no_mixing, spec_from_keywords

    if isinstance(run, DemoScenario) or (run is None and "scenario" in legacy):
        legacy, run = {"scenario": run, **legacy}, None
        if legacy["scenario"] is None:
            legacy["scenario"] = DemoScenario()
    no_mixing("run_demo", run, legacy, DemoRun)
    if legacy:
        return spec_from_keywords(DemoRun, "run_demo", legacy)
    return run if run is not None else DemoRun()


def demo_pushes(sc: DemoScenario, plan: FootstepPlan) -> list[Any]:
    """The scenario's push as the robot's :class:`~zmpmpc.plants.hrp2.sim.Push` (none for ``push_bw`` 0):
    at ``push_phase`` of the single support of ``push_step``, a fraction ``push_bw`` of body weight
    (:func:`zmpmpc.studies.robot_push.robot_push`)."""
    from zmpmpc.studies.robot_push import robot_push
    from zmpmpc.studies.scenarios import PushSpec

    if sc.push_bw <= 0:
        return []
    spec = PushSpec(step=sc.push_step, phase=sc.push_phase, fraction_bw=sc.push_bw, direction=sc.push_direction)
    return [robot_push(spec, plan)]


def _progress_bar(n_ticks: int, dt: float) -> Any:
    """A tqdm bar over the simulated seconds."""
    from tqdm import tqdm

    return tqdm(total=n_ticks, desc="demo", unit=" s simulated", unit_scale=dt,
                bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s simulated [{elapsed}<{remaining}]")


def _bar_hook(bar: Any) -> TickHook:
    """Advance ``bar`` by 100 ticks every 100 ms simulated."""
    def tick_bar(k: int, t: float) -> None:
        if k % 100 == 99:
            bar.update(100)

    return tick_bar


class VideoRecorder:
    """Offscreen frames of a walk, :data:`FPS` per simulated second (640 x 480), the camera
    (:func:`zmpmpc.plants.hrp2.sim.render.camera` with ``camera_args``) following the CoM; ``grab`` is
    the walk's per-tick hook."""

    def __init__(self, sim: Any, **camera_args: Any) -> None:
        from zmpmpc.plants.hrp2.sim.render import _renderer, camera

        self.sim = sim
        self.renderer = _renderer(sim, 640, 480)
        self.cam = camera(sim, **camera_args)
        self.next_frame = 0.0
        self.frames: list[np.ndarray] = []

    def grab(self, k: int, t: float) -> None:
        if k >= self.next_frame:
            self.next_frame += 1000.0 / FPS
            self.cam.lookat[:2] = self.sim.com()[:2]
            self.renderer.update_scene(self.sim.data, camera=self.cam)
            self.frames.append(self.renderer.render().copy())

    def write(self, path: Path) -> bool:
        """Write the frames as an MP4 (H.264); False if there are none."""
        if not self.frames:
            return False
        import imageio.v2 as iio2

        with iio2.get_writer(path, fps=FPS, codec="libx264", quality=7, macro_block_size=8) as w:
            for f in self.frames:
                w.append_data(f)
        return True

    def close(self) -> None:
        self.renderer.close()


class _Viewer:
    """MuJoCo's passive viewer, synced every 10 ms and held to real time (needs a display)."""

    def __init__(self, sim: Any) -> None:
        import os

        from zmpmpc.plants.hrp2.sim.render import RenderError

        if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise RenderError("--view needs a display (DISPLAY unset); "
                              "the video and plots are written anyway without it")
        import mujoco.viewer

        self.sim = sim
        self.viewer = mujoco.viewer.launch_passive(sim.model, sim.data)
        self.wall0 = time.perf_counter()

    def show(self, k: int, t: float) -> None:
        if k % 10 == 0:
            self.viewer.sync()
            lag = (k * self.sim.dt) - (time.perf_counter() - self.wall0)
            if lag > 0:
                time.sleep(lag)

    def close(self) -> None:
        self.viewer.close()


def write_demo_files(out: Path, res: Any, pushes: list[Any], run: DemoRun, cfg: Any,
                     recorder: VideoRecorder | None) -> dict[str, str]:
    """Write ``config.toml`` (``[walk]`` ``cfg``, ``[adjuster]``, ``[scenario]``), ``demo.png`` and, with
    frames, ``demo.mp4`` into ``out``; return the paths (``summary.json`` included, written by the caller)."""
    from zmpmpc.control.config_file import save

    paths = {"plot": str(out / "demo.png"), "summary": str(out / "summary.json"), "config": str(out / "config.toml")}
    save(out / "config.toml", {"walk": cfg, "adjuster": {"name": run.adjuster}, "scenario": run.scenario},
         header="zmpmpc demo: the configuration of this run (zmpmpc demo --config config.toml runs it again)")
    plot(res, pushes, out / "demo.png")
    if recorder is not None:
        if recorder.write(out / "demo.mp4"):
            paths["video"] = str(out / "demo.mp4")
        recorder.close()
    return paths


def demo_summary(res: Any, run: DemoRun, pushes: list[Any], paths: dict[str, str]) -> dict[str, Any]:
    """The run's ``summary.json``: fell, status, times, the adjuster and scenario, the duration and
    footstep changes, strategies, faults, the ZMP tracking error, the rest gap, the push, the files."""
    s = res.summary()
    return {
        "fell": not res.survived, "status": str(res.status), "reason": res.reason,
        "sim_time_s": round(res.sim_time, 3), "wall_time_s": round(res.wall_time, 3),
        "real_time_factor": round(res.sim_time / res.wall_time, 3) if res.wall_time > 0 else None,
        "adjuster": run.adjuster, "scenario": asdict(run.scenario),
        "duration_changes": duration_changes(res), "position_changes": position_changes(res),
        "strategies": s["strategies"], "faults": s["faults"],
        "zmp_error_measured_vs_generated_m": s["zmp_error_measured_vs_generated_m"],
        "plot_frame": PLOT_FRAME, "rest_zmp_minus_com": rest_gap(res),
        "push": [{"start_s": p.start, "duration_s": p.duration, "magnitude_N": round(p.magnitude, 2)} for p in pushes],
        "files": paths,
    }


def duration_changes(res: Any) -> list[dict[str, float]]:
    """Each step whose duration the adjusters changed: step, planned and final duration [s]."""
    a, b = res.plan_initial.durations, res.plan_final.durations
    return [{"step": int(n), "planned_s": round(float(a[n]), 3), "final_s": round(float(b[n]), 3)}
            for n in range(min(a.size, b.size)) if abs(b[n] - a[n]) > 1e-9]


def position_changes(res: Any) -> list[dict[str, Any]]:
    """Each footstep the adjusters moved: index, planned and final (x, y) [m]."""
    a, b = res.plan_initial.footsteps, res.plan_final.footsteps
    return [{"footstep": int(n), "planned": np.round(a[n, :2], 4).tolist(), "final": np.round(b[n, :2], 4).tolist()}
            for n in range(min(len(a), len(b))) if np.any(np.abs(b[n, :2] - a[n, :2]) > 1e-9)]


#: the frame every signal of the plots is drawn in (:func:`plan_frame_offset`)
PLOT_FRAME = "plan frame (support-anchored)"


def plan_frame_offset(res: Any, anchored: bool | None = None) -> np.ndarray:
    """(K, 2) the offset o(t) from MuJoCo's world frame to the plan's frame, anchored at the
    supporting feet as the walk's estimate is (``WalkConfig.estimate_frame = 'support'``):
    o = sum_f w_f (x_plan,f - x_true,f) over the supporting feet, x_plan,f the plan's sole target
    (signal ``feet_target``), x_true,f the sole in MuJoCo (``feet_actual``); w = 1 on the stance
    foot in single support, 1/2 on each foot otherwise. A point x of the world frame (the CoM
    from MuJoCo) is x + o in the plan frame, where the designed, generated and measured ZMP
    (the estimate shifted by the support anchoring) and the footsteps of ``plan_final`` are.

    Without it the CoM of the plots is in the world frame and the measured ZMP in the plan's:
    after the demo's push, standing, the ZMP sat 7.1 cm ahead of the CoM (the feet landed 7.1 cm
    behind their plan); with it the two agree to 0.2 mm (tests/test_demo.py).

    ``anchored``: whether the walk's measured ZMP is support-anchored (``estimator='measured'`` with
    ``estimate_frame='support'``); otherwise the plan frame is taken as the world (the 'truth' and
    'commanded' estimators, the 'world' frame: the offset is 0). None: anchored when the walk's
    ``estimate_shift`` signal was ever non-zero."""
    sig = res.signals
    if anchored is None:
        anchored = bool(np.any(np.nan_to_num(np.asarray(sig["estimate_shift"], float)) != 0.0))
    if not anchored:
        return np.zeros((np.asarray(res.t).size, 2))
    target = np.asarray(sig["feet_target"], float)[:, :, :2]  # (K, 2 feet (right, left), 2)
    actual = np.asarray(sig["feet_actual"], float)[:, :, :2]
    plan = res.plan_final
    t = np.asarray(res.t, float)
    n = np.clip(np.searchsorted(plan.step_start_times(), t + 1e-9, side="right") - 1, 0, plan.n_steps - 1)
    single = np.asarray(sig["single_support"], bool)
    stance_left = np.array([plan.sides[i] == "left" for i in n])
    w = np.full((t.size, 2), 0.5)
    w[single] = np.column_stack([~stance_left[single], stance_left[single]]).astype(float)
    off = np.einsum("kf,kfi->ki", w, target - actual)
    # ticks without a log row (NaN): the previous offset held
    bad = ~np.all(np.isfinite(off), axis=1)
    if np.any(bad) and not np.all(bad):
        idx = np.where(~bad, np.arange(t.size), 0)
        np.maximum.accumulate(idx, out=idx)
        off = off[idx]
        off[: np.argmax(~bad)] = off[np.argmax(~bad)]
    return off


def com_in_plan_frame(res: Any, anchored: bool | None = None) -> np.ndarray:
    """(K, 2) MuJoCo's CoM in the plan frame: ``res.com + plan_frame_offset(res, anchored)``."""
    return np.asarray(res.com, float)[:, :2] + plan_frame_offset(res, anchored)


def rest_gap(res: Any, window: float = 0.5) -> dict[str, list[float]]:
    """The mean measured ZMP minus CoM over the last ``window`` s of the run (standing at rest: 0 up
    to the sway), with the CoM in the plan frame (``plot_frame_m``, as plotted) and in MuJoCo's world
    frame (``world_com_m``, the former plot) [m]."""
    t = np.asarray(res.t, float)
    keep = (t >= t[-1] - window) & np.all(np.isfinite(res.zmp_measured), axis=1)
    z = np.asarray(res.zmp_measured, float)[keep]
    plan_gap = np.round(np.asarray(np.mean(z - com_in_plan_frame(res)[keep], axis=0)), 5)
    world_gap = np.round(np.asarray(np.mean(z - np.asarray(res.com, float)[keep, :2], axis=0)), 5)
    return {"plot_frame_m": [float(v) for v in plan_gap], "world_com_m": [float(v) for v in world_gap]}


def plot(res: Any, pushes: list, path: Path) -> None:
    """ZMP / CoM against time (x, y) and the footsteps from above, planned and as walked, every
    signal in the plan frame (:data:`PLOT_FRAME`, :func:`plan_frame_offset`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 7.5))
    gs = fig.add_gridspec(2, 2, width_ratios=(2.2, 1))
    com = com_in_plan_frame(res)
    for row, (i, name) in enumerate(((0, "x"), (1, "y"))):
        ax = fig.add_subplot(gs[row, 0])
        ax.plot(res.t, res.zmp_measured[:, i], color="0.65", lw=0.6, label="measured ZMP (F/T)")
        ax.plot(res.t, res.zmp_designed[:, i], "k--", lw=1.1, label="designed reference ZMP")
        ax.plot(res.t, res.zmp_generated[:, i], "C3", lw=1.1, label="generated reference ZMP")
        ax.plot(res.t, com[:, i], "C0", lw=1.0, label="CoM (MuJoCo, in the plan frame)")
        for p in pushes:
            ax.axvspan(p.start, p.start + p.duration, color="C1", alpha=0.3, label="push" if row == 0 else None)
        for c in res.cycles:
            if c.strategy in ("position", "duration"):
                ax.axvline(c.t, color="C2" if c.strategy == "position" else "C4", lw=0.5, alpha=0.6)
        ax.set_ylabel(f"{name} [m], {PLOT_FRAME}")
        ax.grid(alpha=0.3)
        if row == 0:
            ax.legend(loc="upper left", fontsize=7)
            ax.set_title(f"{res.adjuster}: {res.status}; green lines: footstep changes, purple: duration changes")
        else:
            ax.set_xlabel("t [s]")
    ax = fig.add_subplot(gs[:, 1])
    from zmpmpc.plants.hrp2.limits import hrp2_limits
    from zmpmpc.control.support import sole_corners

    sole = hrp2_limits().sole
    for plan, style, label in ((res.plan_initial, "k--", "planned"), (res.plan_final, "C2-", "walked")):
        for n, f in enumerate(plan.footsteps):
            c = sole_corners(f, sole.length, sole.width)
            c = np.vstack([c, c[:1]])
            ax.plot(c[:, 0], c[:, 1], style, lw=0.8, label=label if n == 0 else None)
    ax.plot(com[:, 0], com[:, 1], "C0", lw=0.8, label="CoM")
    ax.set_aspect("equal")
    ax.set_xlabel(f"x [m], {PLOT_FRAME}")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
