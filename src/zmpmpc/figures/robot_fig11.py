"""Fig. 11 on the MuJoCo HRP-2-class model: walking sideways over 14 mm edges along the walking direction (Sec. VII-A).
See :mod:`zmpmpc.studies.experiments` (terrain, plan, configurations, plots, video)."""

from __future__ import annotations

import pathlib
from typing import Any


def make(out_dir: pathlib.Path, **options: Any) -> dict[str, Any]:
    """Walk the experiment with each configuration; options of :func:`zmpmpc.figures.robot.make_robot`."""
    from zmpmpc.figures.robot import make_robot

    return make_robot("fig11", out_dir, **options)
