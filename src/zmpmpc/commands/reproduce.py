"""``zmpmpc reproduce FIG... --out DIR``: regenerate the paper's figures and their key numbers.

The LIPM figures (fig2 ... fig8, gaits) take seconds. The robot figures fig11, fig13, fig15 are the
paper's HRP-2 experiments on the MuJoCo model (:mod:`zmpmpc.studies.experiments`): each walks its
terrain with offline, shift, all and qp (about 10 s simulated each, about real time) and renders a
video of the ``all`` run (30 fps offscreen, ``MUJOCO_GL=egl``; minutes without a GPU) unless
``--no-video``.
"""

from __future__ import annotations

import argparse
import pathlib

from zmpmpc.commands import Subcommands


def register(subparsers: Subcommands) -> None:
    from zmpmpc.figures import FIGURES

    p = subparsers.add_parser(
        "reproduce",
        help="reproduce the paper's figures (PNG) and their key numbers (JSON)",
        description=(
            "Reproduce figures of Nishiwaki & Kagami (ICRA 2010) into DIR: DIR/<fig>.png and "
            "DIR/<fig>.json with the key numbers. Without FIG, all of them. fig11, fig13 and fig15 are "
            "the HRP-2 experiments on the MuJoCo model (minutes each; DIR/<fig>_hrp2.png, "
            "DIR/<fig>_hrp2_top.png, DIR/<fig>_hrp2.mp4, DIR/<fig>.json)."
        ),
    )
    p.add_argument("figures", nargs="*", metavar="FIG", help=f"figures to make: {', '.join(FIGURES)}, or 'all'")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/figures"),
                   help="output folder (default: %(default)s)")
    p.add_argument("--no-video", action="store_true", help="robot figures: skip the MP4")
    p.add_argument("--short", action="store_true", help="robot figures: a shorter plan (for smoke tests)")
    p.add_argument("--configurations", default=None,
                   help="robot figures: comma-separated subset of offline,shift,all,qp (default: all four)")
    from zmpmpc.commands import TERRAIN_CHOICES

    p.add_argument("--terrain", default=None, choices=TERRAIN_CHOICES, metavar="TERRAIN",
                   help="robot figures: walk the experiment's plan over this terrain preset instead of its own "
                        "(e.g. fig11_14mm, fig13_28mm, complex: the paper's heights): %(choices)s")
    from zmpmpc.commands._config import add_config_option

    add_config_option(p, help="robot figures: a TOML configuration whose [walk] table (WalkConfig fields, nested "
                              "tables for the nested parts) every configuration walks with; each robot figure "
                              "writes DIR/<fig>_config.toml")
    from zmpmpc.commands import add_foot_arguments

    add_foot_arguments(p, note=", robot figures only")
    p.add_argument("--layout-seed", type=int, default=None, metavar="S",
                   help="robot figures: walk the experiment's plan over the terrain-table layout named by seed S "
                        "(fig11: sideways, fig13: in_place, fig15: forward; zmpmpc.studies.terrain_table) instead "
                        "of the searched preset, and say where its outcome sits in the table")
    p.add_argument("--layout-height", type=float, default=None, metavar="MM",
                   help="with --layout-seed: the edge height [mm] (default: the paper's, fig11 14, fig13 28, fig15 14)")
    p.add_argument("--table", type=pathlib.Path, default=None, metavar="JSON",
                   help="with --layout-seed: the terrain_table.json to place the outcome in (default: DIR/"
                        "terrain_table.json, else docs/terrain_table/terrain_table.json if found)")
    p.add_argument("--perturb", type=perturb_offset, default=(0.0, 0.0), metavar="DX[,DY]",
                   help="robot figures: start every walk at (DX, DY) metres from the plan's origin on the terrain "
                        "(a perturbed run: 1e-9 changes a walk's last bits, millimetres move the tiles under the "
                        "soles; each within +-0.05; default 0)")
    p.set_defaults(run=run)


def perturb_offset(text: str) -> tuple[float, float]:
    """``--perturb DX[,DY]``: the start offset [m], each component finite and within +-0.05 m (an
    ``argparse.ArgumentTypeError`` naming the flag, the value and the range otherwise; also the parser of
    ``zmpmpc terrain-table`` / ``push-table --perturb``)."""
    try:
        v = [float(s) for s in text.split(",")]
    except ValueError:
        v = []
    if len(v) not in (1, 2) or not all(abs(x) <= 0.05 for x in v):  # abs(nan) <= 0.05 is False
        raise argparse.ArgumentTypeError(f"--perturb must be DX or DX,DY in metres, each within +-0.05, got {text!r}")
    return (v[0], v[1] if len(v) == 2 else 0.0)


_offset = perturb_offset  # the former name (tests/test_robot_experiments.py)


def _table_json(args: argparse.Namespace) -> pathlib.Path | None:
    """The terrain table to place a seeded layout in: --table, else DIR/terrain_table.json, else the
    committed docs/terrain_table/terrain_table.json (from the working folder or the source tree)."""
    if args.table is not None:
        if not args.table.is_file():
            raise ValueError(f"--table={args.table}: no such file")
        return args.table
    here = pathlib.Path(__file__).resolve().parents[3]
    for cand in (pathlib.Path(args.out) / "terrain_table.json", pathlib.Path("docs/terrain_table/terrain_table.json"),
                 here / "docs" / "terrain_table" / "terrain_table.json"):
        if cand.is_file():
            return cand
    return None


def _seeded_layout(name: str, args: argparse.Namespace) -> tuple[object, dict]:
    """The terrain of ``--layout-seed`` for robot figure ``name`` and its record (family, seed, height)."""
    from zmpmpc.studies.terrain_table import FAMILY_OF_EXPERIMENT, PAPER_HEIGHTS_MM, draw_layout, layout_record

    family = FAMILY_OF_EXPERIMENT[name]
    h = args.layout_height if args.layout_height is not None else float(PAPER_HEIGHTS_MM[family][0])
    if not 0 < h <= 100:
        raise ValueError(f"--layout-height must be in (0, 100] mm, got {h!r}")
    layout = draw_layout(family, args.layout_seed, short=args.short)
    return layout.terrain(h / 1000.0), {"family": family, "seed": args.layout_seed, "height_mm": h,
                                         "short": args.short, "layout": layout_record(layout, h)}


def run(args: argparse.Namespace) -> int:
    import importlib
    import json

    from tqdm import tqdm

    from zmpmpc.figures import FIGURES, ROBOT_FIGURES, make_figure

    names = list(FIGURES) if not args.figures or args.figures == ["all"] else args.figures
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"FIG must be among {', '.join(FIGURES)} or 'all'; unknown: {', '.join(unknown)}")
    confs = None
    if args.configurations is not None:
        from zmpmpc.studies.experiments import CONFIGURATIONS

        confs = tuple(c.strip() for c in args.configurations.split(",") if c.strip())
        bad = [c for c in confs if c not in CONFIGURATIONS]
        if bad or not confs:
            raise ValueError(f"--configurations must be a comma-separated subset of {','.join(CONFIGURATIONS)}, "
                             f"got {args.configurations!r}")
    walk_changes = _walk_changes(args.config) if any(n in ROBOT_FIGURES for n in names) else None
    if args.layout_seed is not None:
        if args.layout_seed < 0:
            raise ValueError(f"--layout-seed must be >= 0, got {args.layout_seed}")
        if args.terrain is not None:
            raise ValueError("--layout-seed and --terrain exclude each other (both name the terrain)")
        not_robot = [n for n in names if n not in ROBOT_FIGURES]
        if not_robot:
            raise ValueError(f"--layout-seed applies to the robot figures {', '.join(ROBOT_FIGURES)} only; "
                             f"got {', '.join(not_robot)}")
    elif args.layout_height is not None or args.table is not None:
        raise ValueError("--layout-height and --table need --layout-seed")
    for name in (bar := tqdm(names, desc="figures", unit="fig")):
        bar.set_postfix_str(name)
        if name in ROBOT_FIGURES:
            out = pathlib.Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            terrain, seeded = (args.terrain, None) if args.layout_seed is None else _seeded_layout(name, args)
            from zmpmpc.commands import foot_flags

            walk_changes = {**(walk_changes or {}), **foot_flags(args)}
            numbers = importlib.import_module(FIGURES[name]).make(
                out, video=not args.no_video, short=args.short, configurations=confs, terrain=terrain,
                walk_config=walk_changes or None, **({"start_offset": args.perturb} if any(args.perturb) else {}))
            _save_walk_config(out / f"{name}_config.toml", name, walk_changes or {})
            if seeded is not None:
                numbers["terrain_layout"] = seeded
                numbers["command"] = (f"zmpmpc reproduce {name} --out DIR --layout-seed {args.layout_seed} "
                                      f"--layout-height {seeded['height_mm']:g}" + (" --short" if args.short else "")
                                      + ("" if not args.no_video else " --no-video")
                                      + (f" --perturb={args.perturb[0]!r},{args.perturb[1]!r}"
                                         if any(args.perturb) else ""))
                table = _table_json(args)
                if table is not None:
                    from zmpmpc.studies.terrain_table import find_in_table

                    where = find_in_table(json.loads(table.read_text()), seeded["family"], seeded["height_mm"],
                                          args.layout_seed)
                    numbers["terrain_table"] = {"table": str(table), "configurations": where}
                    for conf, w in where.items():
                        row, mine = w["table_row"], w["this_layout_in_table"]
                        here = numbers["configurations"].get(conf)
                        bar.write(
                            f"{name} seed {args.layout_seed} {conf}: "
                            + ("not run here" if here is None else ("fell" if here["fell"] else "walked"))
                            + "; in the table: "
                            + ("layout not in it" if mine is None else ("walked" if mine["walked"] else "fell"))
                            + f", its row {row['walked']}/{row['layouts']} walked "
                              f"({100 * row['ci_low']:.0f}-{100 * row['ci_high']:.0f} %)")
                else:
                    bar.write(f"{name}: no terrain_table.json found (--table) to place seed {args.layout_seed} in")
            (out / f"{name}.json").write_text(json.dumps(numbers, indent=2, sort_keys=True, default=float) + "\n")
            bar.write(f"{name}: " + ", ".join(
                f"{c} {'fell at %.1f s' % r['t_end_s'] if r['fell'] else 'walked'}"
                for c, r in numbers["configurations"].items()))
        else:
            make_figure(name, args.out)
    print(f"wrote {len(names)} figure(s) with their numbers to {args.out.resolve()}")
    return 0


def _walk_changes(path: str | None) -> dict:
    """The robot figures' ``walk_config``: the fields of ``--config``'s [walk] that differ from
    ``WalkConfig()`` (nested form; {} without a file). ``regenerate`` is the configuration's."""
    from zmpmpc.commands._config import load_sections, walk_config
    from zmpmpc.control.config_file import changes
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    if path is None:
        return {}
    diff = changes(WalkConfig(), walk_config(load_sections(path), path))
    if "regenerate" in diff.get("controller", {}).get("pattern", {}):
        raise ValueError(f"--config {path}: [walk.controller.pattern] regenerate is set by each configuration "
                         f"(offline, shift, all, qp); leave it out")
    return diff


def _save_walk_config(path: pathlib.Path, name: str, walk_changes: dict) -> None:
    from zmpmpc.commands._config import save_run_config
    from zmpmpc.control.config_file import from_table
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    save_run_config(path, "reproduce " + name, walk=from_table(WalkConfig(), walk_changes))
