"""``zmpmpc terrain-table --plant mujoco --out DIR``: the paper's edge experiments over seeded random tile
layouts (:mod:`zmpmpc.studies.terrain_table`), per family, edge height and configuration, written as
DIR/terrain_table.csv, .md, .json and .png; every finished run kept in DIR/layouts.jsonl (a rerun resumes)."""

from __future__ import annotations

import argparse
import pathlib
import shlex
import sys
from typing import TYPE_CHECKING

from zmpmpc.commands import Subcommands

if TYPE_CHECKING:
    from zmpmpc.studies.terrain_table import TerrainTableSpec


def _list(text: str | None, option: str, kind: type = str) -> list | None:
    if text is None:
        return None
    items = [t.strip() for t in text.split(",") if t.strip()]
    if not items:
        raise ValueError(f"{option} must name at least one value, got {text!r}")
    if kind is float:
        try:
            return [float(t) for t in items]
        except ValueError:
            raise ValueError(f"{option} must be comma-separated numbers [mm], got {text!r}") from None
    return items


def register(subparsers: Subcommands) -> None:
    p = subparsers.add_parser(
        "terrain-table",
        help="terrain table: share of random edge layouts walked per family / height / adjuster",
        description=(
            "Walk the paper's three edge experiments (sideways over edges along x: fig11; forward then in "
            "place with an edge across the sole: fig13; forward over several tiles: fig15) over tile layouts "
            "drawn from a seeded distribution (never searched), at several edge heights, with each "
            "configuration; report the share walked (Wilson 95 % interval), the footstep and duration changes "
            "and the generated ZMP outside the permissible region. Runs go to a local process pool, or a Dask "
            "cluster with --scheduler; DIR/layouts.jsonl keeps every finished run and a rerun resumes."),
    )
    p.add_argument("--plant", choices=("mujoco",), default="mujoco",
                   help="plant: the MuJoCo HRP-2 (the only one with terrain; default: %(default)s)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/terrain_table"),
                   help="output folder (default: %(default)s)")
    p.add_argument("--quick", action="store_true",
                   help="5 layouts per (family, height), heights 14 and 28 mm only")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--scheduler", default=None,
                   help="Dask scheduler address, e.g. tcp://host:8786 (default: local process pool)")
    p.add_argument("--adjusters", default=None,
                   help="comma-separated rows (default: offline,shift,all,qp); any push-table row by name")
    p.add_argument("--families", default=None,
                   help="comma-separated subset of sideways,in_place,forward (default: all)")
    p.add_argument("--heights", default=None,
                   help="comma-separated edge heights [mm] (default: 7,14,21,28,35; --quick: 14,28)")
    p.add_argument("--layouts", type=int, default=None, help="layouts per (family, height) (default 20; --quick 5)")
    p.add_argument("--foot", choices=("rigid", "stiff", "compliant"), default="rigid",
                   help="foot preset (the ankle bush; default: %(default)s)")
    p.add_argument("--contact", default="rigid", choices=("rigid", "rubber", "carpet"),
                   help="sole-ground contact preset (default: %(default)s; docs/model.md)")
    p.add_argument("--seed", type=int, default=0, help="first layout seed; layouts use seed .. seed+N-1 (default 0)")
    p.add_argument("--short", action="store_true", help="the experiments' short plans (smoke tests)")
    from zmpmpc.commands.reproduce import perturb_offset

    p.add_argument("--perturb", type=perturb_offset, default=(0.0, 0.0), metavar="DX[,DY]",
                   help="start every walk at (DX, DY) metres from the plan's origin on the terrain (a perturbed "
                        "copy of the table: 1e-9 changes a walk's last bits; each within +-0.05; default 0; "
                        "bench/table_draws.py runs several)")
    from zmpmpc.commands._config import add_config_option

    add_config_option(p, help="a TOML run configuration for every run: a [walk] table (WalkConfig fields, nested "
                              "tables for the nested parts); the table writes DIR/config.toml")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from zmpmpc.studies.terrain_table import terrain_table

    spec = table_spec(args)  # validates first
    todo = spec.tasks()
    command = "zmpmpc " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["terrain-table"] else ""
    with tqdm(total=len(todo), desc="terrain table", unit="run") as bar:
        def progress(o):
            t = o.task
            bar.set_postfix_str(f"{t['family']} {t['height_mm']:g} mm s{t['seed']} {t['adjuster']}: "
                                f"{'walked' if o.walked else o.status}")
            bar.update(1)

        _, paths = terrain_table(args.out, spec, workers=args.workers, scheduler=args.scheduler,
                                 progress=progress, command=command)
    print(open(paths["md"]).read())
    print(f"wrote {paths['csv']}, {paths['md']}, {paths['json']}, {paths['png']}")
    return 0


def table_spec(args: argparse.Namespace) -> "TerrainTableSpec":
    """The :class:`~zmpmpc.studies.terrain_table.TerrainTableSpec` of the command line, its options
    checked (a ValueError names the option, its value and what is allowed; a bad ``--config`` file
    fails before any run)."""
    from zmpmpc.commands.push_table import config_changes
    from zmpmpc.studies.terrain_table import TerrainTableSpec

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.layouts is not None and args.layouts < 1:
        raise ValueError(f"--layouts must be >= 1, got {args.layouts}")
    if args.seed < 0:
        raise ValueError(f"--seed must be >= 0, got {args.seed}")
    adjusters = _list(args.adjusters, "--adjusters")
    families = _list(args.families, "--families")
    heights = _list(args.heights, "--heights", float)
    changes = config_changes(args.config, "mujoco")  # the [walk] table's changes; a bad file fails here
    return TerrainTableSpec(quick=args.quick, families=families, heights_mm=heights, adjusters=adjusters,
                            layouts=args.layouts, seed=args.seed, short=args.short, foot=args.foot,
                            contact=args.contact, config=changes, start_offset=getattr(args, "perturb", (0.0, 0.0)))
