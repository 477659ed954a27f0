"""Fig. 13 on the MuJoCo HRP-2-class model: forward,
then stepping in place with a 28 mm edge under the sole (Sec. VII-B).
See :mod:`zmpmpc.studies.experiments` (terrain, plan, configurations, plots, video)."""

from __future__ import annotations

import pathlib
from typing import Any


def make(out_dir: pathlib.Path, **options: Any) -> dict[str, Any]:
    """Walk the experiment with each configuration; options of :func:`zmpmpc.figures.robot.make_robot`."""
    from zmpmpc.figures.robot import make_robot

    return make_robot("fig13", out_dir, **options)
