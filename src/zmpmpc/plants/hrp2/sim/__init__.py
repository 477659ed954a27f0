"""MuJoCo simulation of the HRP-2-class model (needs the ``sim`` extra: mujoco, imageio).

Importing this package sets ``MUJOCO_GL=egl`` when no display is available and the variable
is unset, so offscreen rendering works on headless machines.
"""

from __future__ import annotations

import os
import sys

if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
    os.environ["MUJOCO_GL"] = "egl"

from zmpmpc.plants.hrp2.sim.disturbances import Push, displace  # noqa: E402
from zmpmpc.plants.hrp2.sim.env import Hrp2Sim, ImuReading, leg_ik  # noqa: E402
from zmpmpc.plants.hrp2.sim.terrain import Terrain, Tile, complex_layout, flat, preset, step_edge  # noqa: E402
from zmpmpc.plants.hrp2.sim.zmp import (  # noqa: E402
    ZmpReading,
    contact_zmp,
    convex_hull,
    foot_zmp,
    inside_polygon,
    measured_zmp,
    polygon_margin,
    support_margin,
    support_polygon,
    zmp_from_wrenches,
)

__all__ = [
    "Hrp2Sim", "ImuReading", "Push", "Terrain", "Tile", "ZmpReading", "complex_layout",
    "contact_zmp", "convex_hull", "displace", "flat", "foot_zmp", "inside_polygon", "leg_ik",
    "measured_zmp", "polygon_margin", "preset", "step_edge", "support_margin", "support_polygon", "zmp_from_wrenches",
]
