"""``zmpmpc push-table --plant lipm --out DIR``: the largest push survived per direction, phase and
adjuster configuration (bisection), written as DIR/push_table.csv, .md, .png and .json."""

from __future__ import annotations

import argparse
import pathlib
from typing import TYPE_CHECKING

from zmpmpc.commands import Subcommands

if TYPE_CHECKING:
    from zmpmpc.studies.push_table import PushTableSpec


def register(subparsers: Subcommands) -> None:
    from zmpmpc.adjusters import ALIASES
    from zmpmpc.studies.push_table import QP_CONFIGURATIONS

    p = subparsers.add_parser(
        "push-table",
        help="push-recovery table: largest push survived per direction / phase / adjuster",
        description=(
            "Push the walking robot at a phase of single support (10 % of it long, a fraction of body "
            "weight) forward, backward, outward and inward, and find the largest push survived by "
            "bisection, for the configurations offline, shift, shift+duration, shift+position, all. "
            "Cells run in a local process pool, or on a Dask cluster with --scheduler."
        ),
    )
    p.add_argument("--plant", choices=("lipm", "mujoco"), default="lipm",
                   help="plant: the LIPM plant or the MuJoCo HRP-2 (default: %(default)s)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/push_table"),
                   help="output folder (default: %(default)s)")
    p.add_argument("--quick", action="store_true",
                   help="small coarse table for smoke tests (2 directions, 1 phase, tol 0.05)")
    p.add_argument("--tol", type=float, default=None,
                   help="bisection tolerance [bw] (default 0.005 on lipm, 0.0625 on mujoco; quick 0.05)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler address, e.g. tcp://host:8786 (default: local process pool)")
    p.add_argument("--adjusters", default=None,
                   help="comma-separated rows (default: offline,shift,shift+duration,shift+position,all; "
                        f"on mujoco also qp,qp-f4); QP rows: {', '.join(QP_CONFIGURATIONS)} (qp = qp-f5); "
                        f"aliases: {', '.join(f'{a} = {n}' for a, n in ALIASES.items())}")
    p.add_argument("--directions", default=None,
                   help="comma-separated columns' push directions (default: all of forward,backward,outward,inward; "
                        "--quick: forward,inward)")
    p.add_argument("--phases", default=None,
                   help="comma-separated phases of the single support, each in [0, 1) (default: 0.2,0.5,0.8; "
                        "--quick: 0.5)")
    p.add_argument("--estimator", default="measured", choices=("measured", "truth"),
                   help="the robot's state estimator (mujoco only; 'truth': MuJoCo's CoM in the controller's "
                        "frame, the perfect estimate; default: %(default)s)")
    p.add_argument("--bound", action="store_true",
                   help="add the recovery-bound rows 'bound' and 'bound-1step' (zmpmpc.studies.bound, LIPM only), "
                        "their percentages and bound_fraction.png")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    from zmpmpc.commands._config import add_config_option

    add_config_option(p, help="a TOML run configuration for every cell: [loop] (LoopConfig fields, nested tables "
                              "for the nested parts) on lipm, [walk] (WalkConfig) on mujoco; the table writes "
                              "DIR/config.toml")
    from zmpmpc.commands import add_foot_arguments

    add_foot_arguments(p, note=", --plant mujoco only")
    from zmpmpc.commands.reproduce import perturb_offset

    p.add_argument("--perturb", type=perturb_offset, default=(0.0, 0.0), metavar="DX[,DY]",
                   help="--plant mujoco: start every rollout at (DX, DY) metres from the plan's origin (a perturbed "
                        "copy of the table: 1e-9 changes a walk's last bits; each within +-0.05; default 0; "
                        "bench/table_draws.py runs several)")
    p.set_defaults(run=run)


def parse_directions(text: str | None) -> tuple[str, ...] | None:
    """``--directions``: comma-separated names of :data:`zmpmpc.studies.scenarios.DIRECTIONS`, or None.
    A ValueError names the value and the allowed set (an empty list, an unknown or a repeated name)."""
    from zmpmpc.studies.scenarios import DIRECTIONS

    if text is None:
        return None
    items = [a.strip() for a in text.split(",") if a.strip()]
    if not items:
        raise ValueError(f"--directions must name at least one of {', '.join(DIRECTIONS)}, got {text!r}")
    for d in items:
        if d not in DIRECTIONS:
            raise ValueError(f"--directions: {d!r} is not a direction; allowed: {', '.join(DIRECTIONS)}")
    if len(set(items)) != len(items):
        raise ValueError(f"--directions names a direction twice: {text!r}")
    return tuple(items)


def parse_phases(text: str | None) -> tuple[float, ...] | None:
    """``--phases``: comma-separated fractions of the single support, each a finite number in [0, 1),
    or None. A ValueError names the value and the allowed range (empty, not a number, out of range,
    repeated)."""
    import math

    if text is None:
        return None
    items = [a.strip() for a in text.split(",") if a.strip()]
    if not items:
        raise ValueError(f"--phases must give at least one phase in [0, 1), got {text!r}")
    out = []
    for a in items:
        try:
            v = float(a)
        except ValueError:
            raise ValueError(f"--phases: {a!r} is not a number; each phase must be in [0, 1)") from None
        if not (math.isfinite(v) and 0.0 <= v < 1.0):
            raise ValueError(f"--phases: {a!r} is outside [0, 1) (a fraction of the single support)")
        out.append(v)
    if len(set(out)) != len(out):
        raise ValueError(f"--phases names a phase twice: {text!r}")
    return tuple(out)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from zmpmpc.studies.push_table import push_table

    spec = table_spec(args)
    dirs, phases = spec.columns()
    total = len(dirs) * len(phases) * (len(spec.rows()) + (2 if spec.bound else 0))
    with tqdm(total=total, desc="push table", unit="cell") as bar:
        def progress(r):
            bar.set_postfix_str(f"{r.direction}@{r.phase:g} {r.adjuster}: {r.max_push_bw:.3f} bw")
            bar.update(1)

        results, paths = push_table(args.out, spec, workers=args.workers, scheduler=args.scheduler,
                                    progress=progress)
    print(open(paths["md"]).read())
    print(f"wrote {paths['csv']}, {paths['md']}, {paths['png']}")
    return 0


def table_spec(args: argparse.Namespace) -> "PushTableSpec":
    """The :class:`~zmpmpc.studies.push_table.PushTableSpec` of the command line, its options checked
    first (a ValueError names the option, its value and what is allowed; a bad ``--config`` file fails
    before any cell runs)."""
    from zmpmpc.studies.push_table import PushTableSpec

    config = config_changes(args.config, args.plant)
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.plant != "mujoco" and (args.foot or "rigid", args.contact or "rigid") != ("rigid", "rigid"):
        raise ValueError(f"--foot {args.foot} --contact {args.contact}: only with --plant mujoco")
    if args.tol is not None and not args.tol > 0:
        raise ValueError(f"--tol must be > 0, got {args.tol}")
    rows = [a.strip() for a in args.adjusters.split(",") if a.strip()] if args.adjusters else None
    if args.adjusters is not None and not rows:
        raise ValueError(f"--adjusters must name at least one configuration, got {args.adjusters!r}")
    directions, phases = parse_directions(args.directions), parse_phases(args.phases)
    if args.estimator != "measured" and args.plant != "mujoco":
        raise ValueError(f"--estimator {args.estimator} needs --plant mujoco (the LIPM plant has no estimator)")
    perturb = getattr(args, "perturb", (0.0, 0.0))
    if any(perturb) and args.plant != "mujoco":
        raise ValueError(f"--perturb {perturb[0]!r},{perturb[1]!r} needs --plant mujoco (the LIPM plant starts "
                         f"from its state, not on a terrain)")
    return PushTableSpec(plant=args.plant, quick=args.quick, adjusters=rows, directions=directions, phases=phases,
                         tol=args.tol, bound=args.bound, config=config, foot=args.foot or "rigid",
                         contact=args.contact or "rigid", estimator=args.estimator, start_offset=perturb)


def config_changes(path: str | None, plant: str) -> dict | None:
    """The cells' configuration changes from ``--config`` ([loop] on lipm, [walk] on mujoco)."""
    if path is None:
        return None
    from zmpmpc.control.config_file import changes, from_table, load, section

    sections = load(path)
    name = "walk" if plant == "mujoco" else "loop"
    unknown = sorted(set(sections) - {name})
    if unknown:
        raise ValueError(f"--config {path}: --plant {plant} takes a [{name}] table, got {unknown}")
    from zmpmpc.studies.push_table import plant_default

    base = plant_default(plant)  # a cell's configuration without changes
    try:
        cfg = from_table(base, section(sections, name, path))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--config {path}: [{name}]: {exc}") from None
    diff = changes(base, cfg)
    if "regenerate" in diff.get("controller", {}).get("pattern", {}):
        raise ValueError(f"--config {path}: [{name}.controller.pattern] regenerate is set by each row "
                         f"(offline or not); leave it out")
    return diff or None
