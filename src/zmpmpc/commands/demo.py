"""``zmpmpc demo``: the MuJoCo HRP-2 walks an embedded scenario (forward, a push it recovers from
with a step change, sideways) in the paper's closed loop: the pattern regenerated every 20 ms from
the estimated actual state, the ``all`` adjuster, the stabiliser and PlaCo whole-body IK at 1 ms.
Writes DIR/demo.png, DIR/demo.mp4 (unless --no-video) and DIR/summary.json."""

from __future__ import annotations

import argparse

from zmpmpc.commands import Subcommands


def register(subparsers: Subcommands) -> None:
    p = subparsers.add_parser("demo", help="the HRP-2 walks the embedded scenario in MuJoCo (plots, video, summary)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    from zmpmpc.commands import TERRAIN_CHOICES
    from zmpmpc.studies.demo import DemoScenario  # numpy only (no MuJoCo import)

    p.add_argument("--out", default="out/demo", help="output folder (default: %(default)s)")
    p.add_argument("--adjuster", default=None,
                   help="adjuster: offline, shift, shift+duration, shift+position, all, qp, qp-f4 "
                        "(default: %(default)s)")
    p.add_argument("--terrain", default=None, choices=TERRAIN_CHOICES, metavar="TERRAIN",
                   help="terrain preset: %(choices)s (default: flat)")
    p.add_argument("--push", type=float, default=None,
                   help=f"push magnitude, fraction of body weight (default {DemoScenario().push_bw:g}, with "
                        f"--short {DemoScenario.short().push_bw:g}; 0 = none)")
    p.add_argument("--push-direction", default=None, choices=("forward", "backward", "outward", "inward"),
                   help="push direction relative to the stance foot (default: forward)")
    from zmpmpc.commands import add_foot_arguments

    add_foot_arguments(p)
    p.add_argument("--short", action="store_true", help="a shorter scenario (3 forward steps, 1 sideways cycle)")
    p.add_argument("--no-video", action="store_true", help="skip the MP4")
    p.add_argument("--view", action="store_true", help="show the MuJoCo viewer while walking (needs a display)")
    from zmpmpc.commands._config import add_config_option

    add_config_option(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from zmpmpc.studies.push_table import CONFIGURATIONS, QP_CONFIGURATIONS
    from zmpmpc.commands._config import adjuster_name, load_sections, walk_config
    from zmpmpc.control.config_file import from_table, section
    from zmpmpc.studies.demo import DemoRun, DemoScenario, run_demo

    sections = load_sections(args.config)
    args.adjuster = adjuster_name(sections, args.adjuster, "all")
    if args.adjuster not in CONFIGURATIONS and args.adjuster not in QP_CONFIGURATIONS:
        raise ValueError(f"--adjuster must be one of {', '.join(CONFIGURATIONS + tuple(QP_CONFIGURATIONS))}, "
                         f"got {args.adjuster!r}")
    sc = DemoScenario.short() if args.short else DemoScenario()
    try:
        sc = from_table(sc, section(sections, "scenario", args.config))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--config {args.config}: [scenario]: {exc}") from None
    changes = {k: v for k, v in (("terrain", args.terrain), ("push_direction", args.push_direction),
                                 ("push_bw", args.push)) if v is not None}
    sc = replace(sc, **changes)
    run = DemoRun(sc, adjuster=args.adjuster, config=walk_config(sections, args.config), foot=args.foot,
                  contact=args.contact)
    s = run_demo(args.out, run, video=not args.no_video, view=args.view)
    print(f"{'fell' if s['fell'] else 'walked'}: {s['sim_time_s']:.1f} s simulated in {s['wall_time_s']:.1f} s; "
          f"{len(s['position_changes'])} footstep changes, {len(s['duration_changes'])} duration changes")
    return 0
