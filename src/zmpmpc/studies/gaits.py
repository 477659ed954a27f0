"""The gaits the MuJoCo HRP-2 walks, each with the model's stance width (0.19 m) and at least 8 swings.

The project's gait builders (:mod:`zmpmpc.footsteps`) with the robot's numbers; 0.8 s steps and
T_dl = 0.1 s as everywhere (:mod:`zmpmpc.studies.scenarios`):

- ``forward_0.2``, ``forward_0.25``: 8 walking steps of 0.2 / 0.25 m (Fig. 8's 0.25 m/step).
- ``sideways``: open/close sideways walking to the left, 0.1 m per opening step, 4 cycles
  (8 swings; Sec. VII-A, Fig. 11).
- ``in_place``: 8 steps in place (Sec. VII-B, Fig. 13).
- ``turning``: 8 steps of 0.15 m turning 10 deg per step (stance width 0.20 m: a turning step lands
  slightly inside the straight neutral width, which the landing area forbids).
"""

from __future__ import annotations

import numpy as np

from zmpmpc.footsteps import FootstepPlan, GaitTiming, step_in_place, walk_forward, walk_sideways, walk_turning

STEP_DURATION = 0.8
T_DL = 0.1


def _width() -> float:
    from zmpmpc.plants.hrp2.adapter import MODEL_STEP_WIDTH

    return MODEL_STEP_WIDTH


#: the step timing of every gait
TIMING = GaitTiming(step_duration=STEP_DURATION, T_dl=T_DL)


def gait(name: str, n: int = 8) -> FootstepPlan:
    """The plan of the gait called ``name`` (:data:`GAITS`) with ``n`` walking steps (cycles x 2 sideways)."""
    w = _width()
    if name == "forward_0.2":
        return walk_forward(n, step_length=0.2, step_width=w, timing=TIMING)
    if name == "forward_0.25":
        return walk_forward(n, step_length=0.25, step_width=w, timing=TIMING)
    if name == "sideways":
        return walk_sideways(max(1, n // 2), step_length=0.10, step_width=w, timing=TIMING)
    if name == "in_place":
        return step_in_place(n, step_width=w, timing=TIMING)
    if name == "turning":
        # 1 cm wider: turning steps land slightly inside the straight neutral width (landing area)
        return walk_turning(n, step_length=0.15, turn_per_step=np.deg2rad(10.0), step_width=w + 0.01,
                            timing=TIMING)
    raise ValueError(f"gait must be one of {', '.join(GAITS)}, got {name!r}")


#: the gait names of :func:`gait`
GAITS = ("forward_0.2", "forward_0.25", "sideways", "in_place", "turning")


def swing_count(plan: FootstepPlan) -> int:
    """Steps of ``plan`` in which a foot swings."""
    return sum(1 for n in range(plan.n_steps) if not plan.is_double_support_step(n) and n + 1 < plan.n_steps)
