"""A run's configuration tree as a TOML file, written beside its results and read back exactly.

A file holds named sections, each a table: a configuration dataclass (``walk`` =
:class:`~zmpmpc.plants.hrp2.adapter.WalkConfig`, ``loop`` = :class:`~zmpmpc.plants.lipm.adapter.LoopConfig`,
``plant`` = :class:`~zmpmpc.plants.lipm.plant.PlantConfig`, ``scenario`` = the command's scenario) or a plain
dict (``adjuster``: its name and settings). Nested dataclasses are sub-tables (``[walk.controller.pattern]``),
as mc_rtc's configurations nest, so every field of the tree has one place in the file::

    [walk]
    estimator = "measured"
    zmp_feedback = 4.0

    [walk.controller.pattern]
    h = 0.81

Exactness: floats are written with ``repr`` (the shortest string that reads back as the same double;
``inf``/``nan`` as TOML's), so ``load`` gives back equal configurations field for field. TOML has no
null and no tuple: ``None`` is written as the string ``"None"`` and every array is read back as a
tuple (the configuration dataclasses hold tuples). Reading uses :mod:`tomllib` (Python >= 3.11) or
``tomli`` (3.10); writing is this module's (the values of a configuration: bool, int, float, str,
tuples/lists of them, nested dataclasses and dicts).

A section is turned back into its dataclass by :func:`from_table`: the class's default with the
table's fields set (nested tables into nested dataclasses, through
:func:`zmpmpc.control.config.route_settings`), so a file may also hold only the fields it changes.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
from pathlib import Path
from typing import Any, Mapping

#: how ``None`` is written (TOML has no null)
NONE = "None"

_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def to_table(obj: Any) -> dict[str, Any]:
    """A configuration dataclass (or a mapping) as nested dicts, field by field (not deep-copied
    like :func:`dataclasses.asdict`; the values themselves are kept)."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: _plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    raise ValueError(f"a configuration section must be a dataclass or a mapping, got {type(obj).__name__}")


def _plain(v: Any) -> Any:
    if dataclasses.is_dataclass(v) and not isinstance(v, type) or isinstance(v, Mapping):
        return to_table(v)
    if isinstance(v, (list, tuple)):
        return tuple(_plain(x) for x in v)
    return v


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else json.dumps(k, ensure_ascii=False)


def _value(v: Any, where: str) -> str:
    if v is None:
        return json.dumps(NONE)
    if isinstance(v, bool):
        return "true" if v else "false"
    if hasattr(v, "dtype") and getattr(v, "shape", None) == ():  # a numpy scalar
        v = v.item()
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest round-trip form: 0.1, 1e-06, 1e+16 are TOML floats
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)  # a TOML basic string (same escapes)
    if isinstance(v, tuple):
        return "[" + ", ".join(_value(x, where) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x, where)}" for k, x in v.items()) + "}"
    raise ValueError(f"{where}: cannot write a {type(v).__name__} ({v!r}) to TOML")


def _emit(lines: list[str], path: tuple[str, ...], table: dict[str, Any]) -> None:
    lines.append("[" + ".".join(_key(p) for p in path) + "]")
    subs = []
    for k, v in table.items():
        if isinstance(v, dict) and v:
            subs.append((k, v))
        else:
            lines.append(f"{_key(k)} = {_value(v, '.'.join(path + (k,)))}")
    for k, v in subs:
        lines.append("")
        _emit(lines, path + (k,), v)


def dumps(sections: Mapping[str, Any], header: str = "") -> str:
    """The TOML text of ``sections`` (name -> dataclass or mapping), one table per section, nested
    dataclasses as sub-tables; ``header`` becomes leading ``#`` comment lines."""
    lines = [f"# {h}".rstrip() for h in header.splitlines()]
    for name, obj in sections.items():
        if lines:
            lines.append("")
        _emit(lines, (name,), to_table(obj))
    return "\n".join(lines) + "\n"


def save(path: str | Path, sections: Mapping[str, Any], header: str = "") -> Path:
    """Write :func:`dumps` of ``sections`` to ``path`` (UTF-8); returns the path."""
    p = Path(path)
    p.write_text(dumps(sections, header), encoding="utf-8")
    return p


def _restore(v: Any) -> Any:
    if isinstance(v, str) and v == NONE:
        return None
    if isinstance(v, list):
        return tuple(_restore(x) for x in v)
    if isinstance(v, dict):
        return {k: _restore(x) for k, x in v.items()}
    return v


def loads(text: str) -> dict[str, dict[str, Any]]:
    """The sections of a TOML text (``"None"`` -> None, arrays -> tuples)."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef,unused-ignore]
    data = tomllib.loads(text)
    return {k: _restore(v) for k, v in data.items()}


def load(path: str | Path) -> dict[str, dict[str, Any]]:
    """The sections of the TOML file ``path``; ValueError (naming the file) if it cannot be read
    or is not TOML."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ValueError(f"--config {path}: cannot read ({exc.strerror or exc})") from None
    try:
        return loads(text)
    except Exception as exc:  # tomllib.TOMLDecodeError
        raise ValueError(f"--config {path}: not a TOML configuration ({exc})") from None


def from_table(default: Any, table: Mapping[str, Any] | None) -> Any:
    """``default`` (a configuration dataclass instance) with the fields of ``table`` set, nested
    tables into the nested dataclasses (:func:`zmpmpc.control.config.route_settings` with the
    tree's own paths, so no name is routed by guess)."""
    from zmpmpc.control.config import route_settings

    if not table:
        return default
    return route_settings(default, {k: v for k, v in table.items()}, exact=True)


def changes(default: Any, config: Any) -> dict[str, Any]:
    """The fields of ``config`` that differ from ``default`` (same dataclass type), as the nested form
    ``of`` / :func:`from_table` take: ``changes(WalkConfig(), WalkConfig.of(h=0.7))`` is
    ``{'controller': {'pattern': {'h': 0.7}}}``; ``from_table(default, changes(default, c)) == c``."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        a, b = getattr(default, f.name), getattr(config, f.name)
        if _is_dc(a) and _is_dc(b) and type(a) is type(b):
            sub = changes(a, b)
            if sub:
                out[f.name] = sub
        elif not (a is b or a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a)
                                       and math.isnan(b))):
            out[f.name] = to_table(b) if _is_dc(b) else _plain(b)
    return out


def _is_dc(v: Any) -> bool:
    return dataclasses.is_dataclass(v) and not isinstance(v, type)


def section(sections: Mapping[str, Any], name: str, path: str | Path = "") -> dict[str, Any] | None:
    """Section ``name`` of a loaded file (None when absent); ValueError if it is not a table."""
    v = sections.get(name)
    if v is not None and not isinstance(v, dict):
        raise ValueError(f"--config {path}: [{name}] must be a table, got {v!r}")
    return v
