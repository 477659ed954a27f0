"""The ``zmpmpc`` command line.

Each subcommand lives in its own module under :mod:`zmpmpc.commands` and exposes
``register(subparsers)``; the module may import heavy packages (MuJoCo, PlaCo, solvers)
only inside the function that runs the command, so ``zmpmpc --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

#: Subcommand modules, in the order ``zmpmpc --help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "zmpmpc.commands.reproduce",
    "zmpmpc.commands.sim",
    "zmpmpc.commands.push_table",
    "zmpmpc.commands.validate",
    "zmpmpc.commands.bench",
    "zmpmpc.commands.walk",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="zmpmpc",
        description=(
            "Keep a walking humanoid in balance by adjusting its future reference ZMP "
            "(Nishiwaki & Kagami, ICRA 2010): preview control of the cart-table model, "
            "the alpha/beta sensitivities, analytic and QP adjusters."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from zmpmpc import __version__

    parser.add_argument("--version", action="version", version=f"zmpmpc {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "run", None) is None:
        parser.print_help()
        return 0
    try:
        return int(args.run(args) or 0)
    except ValueError as exc:  # bad input: one clear line, no traceback
        print(f"zmpmpc {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
