"""Checkpoints of long commands: one JSON line per finished unit of work, appended as it completes.

A run interrupted (Ctrl-C, a killed worker) leaves every finished line; a line torn by a kill
while writing is skipped when read and ended before the next append, so it never takes a good
line with it. Used by the push tables, the solver bench and the sensitivity validation.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Iterator


def read_jsonl(path: str | os.PathLike[str]) -> Iterator[dict[str, Any]]:
    """The complete JSON objects of ``path`` (none if it does not exist; torn lines skipped)."""
    p = Path(path)
    if not p.exists():
        return
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if isinstance(rec, dict):
            yield rec


def append_jsonl(path: str | os.PathLike[str], record: dict[str, Any], default: Any = None) -> None:
    """Append ``record`` as one line and flush it to disk (after ending a torn last line)."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    torn = p.exists() and p.stat().st_size > 0 and not p.read_bytes().endswith(b"\n")
    with p.open("a", encoding="utf-8") as fh:
        fh.write(("\n" if torn else "") + json.dumps(record, default=default) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
