"""What every benchmark script of this folder shares: writing its numbers as JSON (the folder is on
``sys.path`` when a script runs as ``python bench/<name>.py``)."""

from __future__ import annotations

import json
import pathlib
from typing import Any


def write_json(path: pathlib.Path | None, obj: Any) -> None:
    """Write ``obj`` as indented JSON to ``path`` (its folder made if missing); None: nothing."""
    if path is None:
        return
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, indent=2) + "\n")
