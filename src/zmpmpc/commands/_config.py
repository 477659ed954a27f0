"""``--config FILE`` of the commands that run walks: the run's configuration tree as TOML
(:mod:`zmpmpc.control.config_file`), read before the run and written beside its results.

Sections: ``[walk]`` (:class:`~zmpmpc.plants.hrp2.adapter.WalkConfig`), ``[adjuster]`` (``name``),
``[scenario]`` (the command's scenario, e.g. :class:`~zmpmpc.studies.demo.DemoScenario`). A file
written by a run (``config.toml``) given back with ``--config`` runs the same configuration; a
hand-written file may hold only the fields it changes. Options given on the command line win over
the file.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

CONFIG_HELP = ("a TOML configuration ([walk] WalkConfig fields, nested tables for the nested parts, "
               "[adjuster] name, [scenario]); the run writes its own beside its results")


#: each command's parser (``prog`` -> parser), recorded by :func:`add_config_option`: its options'
#: defaults (``ArgumentParser.get_default``) tell :func:`apply_scenario` what the command line left alone
_PARSERS: dict[str, argparse.ArgumentParser] = {}


def add_config_option(p: argparse.ArgumentParser, help: str = CONFIG_HELP) -> None:
    """Add ``--config FILE`` and record the command's parser, so that :func:`apply_scenario` knows
    which options the command line left at their defaults."""
    p.add_argument("--config", default=None, metavar="FILE", help=help)
    _PARSERS[p.prog.split()[-1]] = p


def apply_scenario(args: argparse.Namespace, sections: dict[str, Any], keys: tuple[str, ...]) -> None:
    """Set each option of ``keys`` that the command line left at its default from the file's
    ``[scenario]`` (an option given with another value wins); unknown keys: ValueError."""
    scen = sections.get("scenario") or {}
    unknown = sorted(set(scen) - set(keys))
    if unknown:
        raise ValueError(f"--config {args.config}: [scenario]: unknown key(s) {unknown}; allowed: {list(keys)}")
    parser = _PARSERS.get(args.command)
    if parser is None:
        return
    for k, v in scen.items():
        if hasattr(args, k) and getattr(args, k) == parser.get_default(k):
            setattr(args, k, v)


def load_sections(path: str | None) -> dict[str, Any]:
    """The sections of ``--config FILE`` ({} without one); ValueError naming the file otherwise."""
    if path is None:
        return {}
    from zmpmpc.control.config_file import load

    sections = load(path)
    unknown = sorted(set(sections) - {"walk", "adjuster", "scenario"})
    if unknown:
        raise ValueError(f"--config {path}: unknown section(s) {unknown}; allowed: [walk], [adjuster], [scenario]")
    return sections


def walk_config(sections: dict[str, Any], path: str | None, **flags: Any) -> Any:
    """The file's WalkConfig (the default without a [walk] table) with ``flags`` (the command line's
    explicit options, by ``WalkConfig.of`` name) set on top."""
    from zmpmpc.control.config import route_settings
    from zmpmpc.control.config_file import from_table, section
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    try:
        cfg = from_table(WalkConfig(), section(sections, "walk", path or ""))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"--config {path}: [walk]: {exc}") from None
    return route_settings(cfg, flags) if flags else cfg


def adjuster_name(sections: dict[str, Any], given: str | None, default: str) -> str:
    """The command line's adjuster, else the file's ``[adjuster] name``, else ``default``."""
    if given is not None:
        return given
    name = (sections.get("adjuster") or {}).get("name")
    return default if name is None else str(name)


def save_run_config(path: Path, command: str, **sections: Any) -> Path:
    """Write the run's configuration (``sections``: name -> dataclass or dict) to ``path``."""
    from zmpmpc.control.config_file import save

    return save(path, sections, header=f"zmpmpc {command}: the configuration of this run "
                                       f"(zmpmpc {command} --config {path.name} runs it again)")
