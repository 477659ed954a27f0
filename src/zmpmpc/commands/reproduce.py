"""``zmpmpc reproduce FIG... --out DIR``: regenerate the paper's figures and their key numbers."""

from __future__ import annotations

import argparse
import pathlib


def register(subparsers: argparse._SubParsersAction) -> None:
    from zmpmpc.figures import FIGURES

    p = subparsers.add_parser(
        "reproduce",
        help="reproduce the paper's figures (PNG) and their key numbers (JSON)",
        description=(
            "Reproduce figures of Nishiwaki & Kagami (ICRA 2010) into DIR: DIR/<fig>.png and "
            "DIR/<fig>.json with the key numbers. Without FIG, all of them."
        ),
    )
    p.add_argument("figures", nargs="*", metavar="FIG", help=f"figures to make: {', '.join(FIGURES)}, or 'all'")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/figures"),
                   help="output folder (default: %(default)s)")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from zmpmpc.figures import FIGURES, make_figure

    names = list(FIGURES) if not args.figures or args.figures == ["all"] else args.figures
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ValueError(f"FIG must be among {', '.join(FIGURES)} or 'all'; unknown: {', '.join(unknown)}")
    for name in (bar := tqdm(names, desc="figures", unit="fig")):
        bar.set_postfix_str(name)
        make_figure(name, args.out)
    print(f"wrote {len(names)} figure(s) with their numbers to {args.out.resolve()}")
    return 0
