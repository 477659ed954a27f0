"""Reproduced figures of the paper: one module per figure, each with ``make(out_dir) -> dict``.

``make`` writes ``<name>.png`` (and any extra plots) into ``out_dir`` and returns the key numbers,
which ``zmpmpc reproduce`` writes beside it as ``<name>.json``.
"""

from __future__ import annotations

import importlib
import json
import pathlib
from typing import Any

#: figure name -> module path (imported only when the figure is asked for)
FIGURES: dict[str, str] = {
    "fig2": "zmpmpc.figures.fig2",
    "fig5": "zmpmpc.figures.fig5",
    "fig6": "zmpmpc.figures.fig6",
    "fig7": "zmpmpc.figures.fig7",
    "fig8": "zmpmpc.figures.fig8",
    "gaits": "zmpmpc.figures.gaits",  # Figs. 11 and 13 on the LIPM plant: fig11.png, fig13.png
    # the paper's HRP-2 experiments on the MuJoCo model (minutes each): fig11_hrp2.png, fig11_hrp2.mp4, ...
    "fig11": "zmpmpc.figures.robot_fig11",
    "fig13": "zmpmpc.figures.robot_fig13",
    "fig15": "zmpmpc.figures.robot_fig15",
}

#: the robot figures: their ``make`` also takes ``video``, ``short``, ``configurations``, ``progress``
ROBOT_FIGURES: tuple[str, ...] = ("fig11", "fig13", "fig15")


def make_figure(name: str, out_dir: pathlib.Path) -> dict[str, Any]:
    """Run figure ``name`` into ``out_dir`` and write ``out_dir/<name>.json``; returns the numbers."""
    if name not in FIGURES:
        raise ValueError(f"figure must be one of {', '.join(FIGURES)}; got {name!r}")
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    numbers = importlib.import_module(FIGURES[name]).make(out_dir)
    (out_dir / f"{name}.json").write_text(json.dumps(numbers, indent=2, sort_keys=True) + "\n")
    return numbers
