"""``zmpmpc walk``: the HRP-2-class model walking in MuJoCo from the project's plans
(footsteps -> designed ZMP -> preview generator -> PlaCo whole-body IK -> position servos).

Writes ``walk_<terrain>_<mode>.png`` (designed / generated / measured ZMP and CoM, x and y) and
``walk_<terrain>_<mode>.json`` (key numbers) into ``--out``; ``--mp4`` also renders a video.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from zmpmpc.commands import Subcommands


def register(subparsers: Subcommands) -> None:
    p = subparsers.add_parser("walk", help="walk the HRP-2-class model in MuJoCo (pattern -> PlaCo IK -> servos)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    from zmpmpc.commands import TERRAIN_CHOICES, add_foot_arguments  # the names are imported only by walk --help / walk

    p.add_argument("--terrain", default="flat", choices=TERRAIN_CHOICES, metavar="TERRAIN",
                   help="terrain preset of zmpmpc.plants.hrp2.sim.preset: %(choices)s (default: %(default)s)")
    p.add_argument("--adjuster", default=None, help="adjuster name (online mode), default all")
    p.add_argument("--offline", action="store_true", help="generate the pattern once (no regeneration)")
    p.add_argument("--gait", default=None, choices=("forward_0.2", "forward_0.25", "sideways", "in_place", "turning"),
                   help="a gait of zmpmpc.studies.gaits with 8 walking steps "
                        "(default: forward, --steps/--step-length)")
    p.add_argument("--estimator", default=None, choices=("measured", "commanded", "truth"),
                   help="state estimate the pattern is regenerated from (default: measured, the paper's loop)")
    p.add_argument("--steps", type=int, default=4, help="walking steps (default 4)")
    p.add_argument("--step-length", type=float, default=0.2, help="m/step (default 0.2)")
    p.add_argument("--step-duration", type=float, default=0.8, help="s (default 0.8)")
    p.add_argument("--push-bw", type=float, default=0.0, help="push on the chest, fraction of body weight (0 = none)")
    p.add_argument("--push-start", type=float, default=2.65, help="push start, walking-loop time [s]")
    p.add_argument("--push-duration", type=float, default=0.1, help="push duration [s]")
    p.add_argument("--push-direction", type=float, default=0.0, help="push direction [deg], 0 = forward")
    add_foot_arguments(p)
    p.add_argument("--out", default="out/walk", help="output directory")
    p.add_argument("--mp4", action="store_true", help="also render an MP4 (slow)")
    from zmpmpc.commands._config import add_config_option

    add_config_option(p)
    p.set_defaults(run=run)


#: the options a configuration file's [scenario] may set (the walk's plan and push)
SCENARIO = ("terrain", "gait", "steps", "step_length", "step_duration", "push_bw", "push_start", "push_duration",
            "push_direction")


def run(args: argparse.Namespace) -> int:

    from zmpmpc.plants.hrp2.sim import Push, preset
    from zmpmpc.plants.hrp2.adapter import MODEL_MASS, walk, walk_plan
    from zmpmpc.commands._config import adjuster_name, apply_scenario, load_sections, save_run_config, walk_config

    sections = load_sections(args.config)
    apply_scenario(args, sections, SCENARIO)
    if args.push_bw < 0 or args.push_bw > 2:
        raise ValueError(f"--push-bw must be in [0, 2], got {args.push_bw}")
    if args.gait is not None:
        from zmpmpc.studies.gaits import gait

        plan = gait(args.gait)
    else:
        plan = walk_plan(n_steps=args.steps, step_length=args.step_length, step_duration=args.step_duration)
    pushes: tuple[Push, ...] = ()
    if args.push_bw > 0:
        pushes = (Push(args.push_bw * MODEL_MASS * 9.81, args.push_direction, args.push_duration, args.push_start),)
    args.adjuster = adjuster_name(sections, args.adjuster, "all")
    from zmpmpc.commands import foot_flags

    cfg = walk_config(sections, args.config, **({"regenerate": False} if args.offline else {}),
                      **({"estimator": args.estimator} if args.estimator else {}), **foot_flags(args))
    res = walk(plan, args.adjuster, config=cfg, pushes=pushes, terrain=preset(args.terrain))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    mode = (("offline" if not cfg.pattern.regenerate else f"online_{args.adjuster}")
            + (f"_{args.gait}" if args.gait else ""))
    stem = out / f"walk_{args.terrain}_{mode}"
    summary = res.summary()
    summary.update(terrain=args.terrain, steps=args.steps, step_length=args.step_length,
                   step_duration=args.step_duration, push_bw=args.push_bw, push_start=args.push_start,
                   command="zmpmpc walk " + " ".join(f"--{k.replace('_', '-')} {v}" for k, v in vars(args).items()
                                                      if k not in ("run", "command") and v not in (False, None)))
    stem.with_suffix(".json").write_text(json.dumps(summary, indent=2, default=float), encoding="utf-8")
    save_run_config(stem.with_suffix(".toml"), "walk", walk=cfg, adjuster={"name": args.adjuster},
                    scenario={k: getattr(args, k) for k in SCENARIO})

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from zmpmpc.studies.demo import PLOT_FRAME, com_in_plan_frame

    # MuJoCo's CoM in the frame of the ZMP signals (the plan's, support-anchored with the measured estimate)
    com = com_in_plan_frame(res, anchored=cfg.estimator == "measured" and cfg.estimate_frame == "support")
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    for ax, i, name in ((axes[0], 0, "x"), (axes[1], 1, "y")):
        ax.plot(res.t, res.zmp_measured[:, i], color="0.6", lw=0.6, label="measured ZMP (F/T)")
        ax.plot(res.t, res.zmp_designed[:, i], "k--", lw=1.2, label="designed reference ZMP")
        ax.plot(res.t, res.zmp_generated[:, i], "C3", lw=1.2, label="generated reference ZMP")
        ax.plot(res.t, com[:, i], "C0", lw=1.0, label="CoM (MuJoCo, in the plan frame)")
        ax.set_ylabel(f"{name} [m], {PLOT_FRAME}")
        ax.grid(alpha=0.3)
    err = summary["zmp_error_measured_vs_generated_m"]
    axes[0].set_title(f"{mode}, {args.terrain}: {res.status}; |measured - generated| ZMP median "
                      f"{err['median'] * 1e3:.0f} mm, p95 {err['p95'] * 1e3:.0f} mm")
    axes[0].legend(loc="upper left", fontsize=8)
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(stem.with_suffix(".png"), dpi=110)
    plt.close(fig)
    if args.mp4:
        _render(plan, args, cfg, pushes, stem.with_suffix(".mp4"))
    print(json.dumps({k: summary.get(k) for k in ("status", "zmp_error_measured_vs_generated_m",
                                                  "zmp_inside_support_fraction", "real_time_factor")}, default=float))
    print(f"wrote {stem}.png, {stem}.json")
    return 0 if res.status == "ok" else 1


def _render(plan, args, cfg, pushes, path: Path) -> None:
    """Re-run with a frame grabbed every 40 ms (25 fps)."""
    import imageio.v2 as imageio
    import mujoco

    from zmpmpc.plants.hrp2.sim import Hrp2Sim, preset
    from zmpmpc.plants.hrp2.adapter import walk

    sim = Hrp2Sim(terrain=preset(args.terrain), foot=cfg.foot, contact=cfg.contact)
    renderer = mujoco.Renderer(sim.model, 480, 640)
    frames = []
    orig_step = sim.step

    def step(n: int = 1) -> None:
        orig_step(n)
        if int(round(sim.time * 1000)) % 40 == 0:
            cam = mujoco.MjvCamera()
            cam.lookat[:] = sim.com()
            cam.distance, cam.azimuth, cam.elevation = 3.0, 120.0, -15.0
            renderer.update_scene(sim.data, cam)
            frames.append(renderer.render().copy())

    sim.step = step  # type: ignore[method-assign]
    walk(plan, args.adjuster, config=cfg, pushes=pushes, sim=sim)
    imageio.mimsave(path, frames, fps=25)
