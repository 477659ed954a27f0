"""The ``zmpmpc`` command line.

Each subcommand lives in its own module under :mod:`zmpmpc.commands` and exposes
``register(subparsers)``; the module may import heavy packages (MuJoCo, PlaCo, solvers)
only inside the function that runs the command, so ``zmpmpc --help`` stays fast.

Errors: every error (a bad option, bad input, an unwritable ``--out``, a missing optional package,
any failure of the command) is one line ``zmpmpc <command>: error: ...`` on stderr and exit
status 2 (130 on Ctrl-C). ``--out`` is checked before the command computes anything
(:func:`zmpmpc.commands.check_out_dir`; a command whose ``--out`` is a file sets
``out_kind="file"``). Set ``ZMPMPC_TRACEBACK=1`` to get the traceback of an unexpected error.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import re
import sys
from typing import NoReturn, Sequence

#: Subcommand modules, in the order ``zmpmpc --help`` lists them.
COMMAND_MODULES: tuple[str, ...] = (
    "zmpmpc.commands.demo",
    "zmpmpc.commands.reproduce",
    "zmpmpc.commands.sim",
    "zmpmpc.commands.push_table",
    "zmpmpc.commands.terrain_table",
    "zmpmpc.commands.soak",
    "zmpmpc.commands.validate",
    "zmpmpc.commands.bench",
    "zmpmpc.commands.walk",
    "zmpmpc.commands.model",
)

_RST = (
    (re.compile(r":[a-z]+:`~?([^`]+)`"), r"\1"),  # :func:`zmpmpc.x.f` -> zmpmpc.x.f
    (re.compile(r"``([^`]+)``"), r"\1"),  # ``--out`` -> --out
)


def plain_text(text: str) -> str:
    """Help text without reStructuredText markup (docstrings are reused as descriptions)."""
    for pattern, repl in _RST:
        text = pattern.sub(repl, text)
    return text


class UsageError(Exception):
    """A command-line usage error, reported by :func:`main` as one line."""


def finite_float(text: str) -> float:
    """A float option's value, refused unless finite (``nan``, ``inf`` parse as floats but no option means them)."""
    v = float(text)
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return v


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (raised, so :func:`main` returns 2) and help without RST markup; every
    ``type=float`` option is parsed by :func:`finite_float` (subcommands' parsers are of this class too)."""

    def add_argument(self, *args, **kwargs):
        if kwargs.get("type") is float:
            kwargs["type"] = finite_float
        return super().add_argument(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: error: {message} (see {self.prog} --help)")

    def format_help(self) -> str:
        return plain_text(super().format_help())

    def format_usage(self) -> str:
        return plain_text(super().format_usage())


def version_text() -> str:
    """``zmpmpc --version``: the version, then each compiled kernel and where it was loaded from (or why not)."""
    from zmpmpc import __version__, compiled_kernels

    lines = [f"zmpmpc {__version__}", "compiled kernels:"]
    for k in compiled_kernels().values():
        lines.append(f"  {k.name}: " + (f"loaded ({k.origin}: {k.path})" if k.loaded else f"not loaded ({k.reason})"))
    return "\n".join(lines)


class _Version(argparse.Action):
    """``--version``, its text made only when asked for (it loads the kernels' libraries)."""

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="zmpmpc",
        description=(
            "Keep a walking humanoid in balance by adjusting its future reference ZMP "
            "(Nishiwaki & Kagami, ICRA 2010): preview control of the cart-table model, "
            "the alpha/beta sensitivities, analytic and QP adjusters."
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action=_Version, nargs=0,
                        help="print the version and the compiled kernels (zmpmpc.compiled_kernels()) and exit")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(subparsers)
    return parser


def check_outputs(args: argparse.Namespace) -> None:
    """Check ``--out`` (if the command has one) before the command computes anything."""
    out = getattr(args, "out", None)
    if out is None:
        return
    from zmpmpc.commands import check_out_dir, check_out_file

    (check_out_file if getattr(args, "out_kind", "dir") == "file" else check_out_dir)(out)


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split())


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(_one_line(exc), file=sys.stderr)
        return 2
    if getattr(args, "run", None) is None:
        parser.print_help()
        return 0
    prefix = f"zmpmpc {args.command}: error:"
    try:
        check_outputs(args)
        return int(args.run(args) or 0)
    except KeyboardInterrupt:
        print(f"zmpmpc {args.command}: interrupted", file=sys.stderr)
        return 130
    except UsageError as exc:
        print(_one_line(exc), file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:  # bad input, unwritable paths: one clear line, no traceback
        detail = _one_line(exc)
        if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in detail:
            detail += f": {exc.filename}"
        print(f"{prefix} {detail}", file=sys.stderr)
        return 2
    except ImportError as exc:
        name = getattr(exc, "name", None) or _one_line(exc)
        print(f"{prefix} needs the optional package {name!r} (pip install -e '.[all]'): {_one_line(exc)}",
              file=sys.stderr)
        return 2
    except Exception as exc:  # noqa: BLE001 - the CLI's contract: one line, rc 2
        if os.environ.get("ZMPMPC_TRACEBACK"):
            raise
        print(f"{prefix} {type(exc).__name__}: {_one_line(exc)} (ZMPMPC_TRACEBACK=1 for the traceback)",
              file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
