"""Subcommands of the ``zmpmpc`` command line, one module each (see :mod:`zmpmpc.cli`).

Shared helpers: :func:`check_out_dir` / :func:`check_out_file` (is ``--out`` writable, checked by
:func:`zmpmpc.cli.main` before any command computes), :class:`LazyChoices` (argparse choices
whose list needs a heavy import, made only when the list is shown or checked) and
:class:`Subcommands` (what a command's ``register(subparsers)`` uses of argparse's subparsers).
"""

from __future__ import annotations

import argparse
import math
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator, Protocol

import numpy as np


class Subcommands(Protocol):
    """What a command's ``register(subparsers)`` needs of the object ``ArgumentParser.add_subparsers()``
    returns: ``add_parser(name, **kwargs)``, which makes the command's parser (of the class
    :class:`zmpmpc.cli.Parser`) and returns it. Typed as a protocol so that the commands do not name
    argparse's private action class."""

    def add_parser(self, name: str, **kwargs: Any) -> argparse.ArgumentParser: ...


def rounded(obj: Any, digits: int = 6) -> Any:
    """``obj`` with every float rounded to ``digits`` significant digits, for printing (times such
    as 7.50100000000084 print as 7.501). The files a command writes keep full precision."""
    if isinstance(obj, bool) or obj is None:
        return obj
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return float(f"{v:.{digits}g}") if math.isfinite(v) else v
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, dict):
        return {k: rounded(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [rounded(v, digits) for v in obj]
    if isinstance(obj, np.ndarray):
        return rounded(obj.tolist(), digits)
    return obj


def _existing_ancestor(p: Path) -> Path:
    """The nearest existing path among ``p`` and its parents."""
    p = p.absolute()
    for q in (p, *p.parents):
        try:
            if q.exists():
                return q
        except OSError:  # e.g. a permission error on stat: report it on that path
            return q
    return Path(p.anchor)


def _probe_writable(option: str, path: Path | str, where: Path) -> None:
    try:
        with tempfile.TemporaryFile(dir=where):
            pass
    except OSError as exc:
        raise ValueError(f"{option}={path}: cannot write in {where} ({exc.strerror or exc})") from None


def check_out_dir(path: Path | str, option: str = "--out") -> Path:
    """Check that ``path`` is, or can be created as, a writable directory; return it as a Path.

    Nothing is created: the command makes the folder when it writes. ValueError (one line, naming
    the option and the path) if ``path`` is an existing file, lies under a file, or the nearest
    existing folder is not writable.
    """
    p = Path(path)
    if str(path).strip() == "":
        raise ValueError(f"{option} must name a directory, got an empty path")
    base = _existing_ancestor(p)
    if not base.is_dir():
        what = "is an existing file" if base == p.absolute() else f"lies under the file {base}"
        raise ValueError(f"{option}={path}: {what}, not a directory")
    _probe_writable(option, path, base)
    return p


def check_out_file(path: Path | str, option: str = "--out") -> Path:
    """Check that ``path`` can be written as a file (not a directory, its folder writable)."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{option}={path}: is a directory, a file name is expected")
    check_out_dir(p.parent if str(p.parent) else Path("."), option=f"{option} folder")
    return p


class LazyChoices:
    """argparse ``choices`` computed on first use (membership test or help), so that building the
    parser (``zmpmpc --help``) does not import the package that knows them.

    Args:
        loader: returns the names; called once.
        fallback: names to use if ``loader`` raises ImportError (an optional extra not installed).
    """

    def __init__(self, loader: Callable[[], Iterable[str]], fallback: Iterable[str] = ()) -> None:
        self._loader = loader
        self._fallback = tuple(fallback)
        self._names: tuple[str, ...] | None = None

    def names(self) -> tuple[str, ...]:
        if self._names is None:
            try:
                self._names = tuple(self._loader())
            except ImportError:
                self._names = self._fallback
        return self._names

    def __contains__(self, item: object) -> bool:
        return item in self.names()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def __len__(self) -> int:
        return len(self.names())


def _terrain_presets() -> Iterable[str]:
    from zmpmpc.plants.hrp2.sim.terrain import PRESETS  # imports zmpmpc.plants.hrp2.sim (MuJoCo): only when needed

    return list(PRESETS)


def add_foot_arguments(p: Any, note: str = "") -> None:
    """``--foot`` and ``--contact``: the MuJoCo robot's foot and contact presets
    (``WalkConfig.foot``, ``WalkConfig.contact``; :mod:`zmpmpc.plants.hrp2.model.hrp2_params`, numpy only)."""
    from zmpmpc.plants.hrp2.model.hrp2_params import CONTACT_PRESETS, FOOT_PRESETS

    p.add_argument("--foot", default=None, choices=tuple(FOOT_PRESETS),
                   help=f"foot of the MuJoCo robot: rigid, the JSK-like stiff bush or the LAAS HRP-2 compliant "
                        f"bush{note} (default: the --config file's, else rigid; docs/model.md)")
    p.add_argument("--contact", default=None, choices=tuple(CONTACT_PRESETS),
                   help=f"sole-ground contact of the MuJoCo robot: rigid, rubber (~1 mm) or carpet (~3 mm){note} "
                        f"(default: the --config file's, else rigid)")


def foot_flags(args: Any) -> dict[str, str]:
    """``--foot`` / ``--contact`` as given on the command line (the ``WalkConfig`` fields they set)."""
    return {k: v for k, v in (("foot", args.foot), ("contact", args.contact)) if v is not None}


#: the names of :func:`zmpmpc.plants.hrp2.sim.preset`, for ``--terrain`` options
TERRAIN_CHOICES = LazyChoices(_terrain_presets, fallback=("flat", "edge14", "edge28", "complex"))
