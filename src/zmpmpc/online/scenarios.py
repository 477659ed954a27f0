"""Embedded default scenarios: the paper's gaits and the disturbances that trigger each strategy.

Step timing (the paper does not give it): steps of T_n = 0.8 s with T_dl = 0.1 s dual support,
the core's defaults (:func:`zmpmpc.footsteps.walk_forward`), a usual HRP-2 walking rhythm of that
time, and long enough that the 0..80 % adjustment window spans m T = 0.19..0.75 s where alpha is
large (Fig. 5). The Fig. 8 divergence depends little on it (see docs/online.md).

* :func:`forward_walk`: 0.25 m/step (Fig. 8).
* :func:`sideways_walk`: open/close sideways walking (Sec. VII-A): the leading foot opens by
  ``step`` and the trailing foot closes to the neutral width, so no step lands inside the neutral
  position (the landing area of Fig. 10).
* :func:`stepping_in_place` (Sec. VII-B).
* :func:`push_scenario`: a push at a phase of a step's single support, lasting a fraction of it,
  as a fraction of body weight in a named direction relative to the stance foot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from zmpmpc._validate import nonnegative, positive
from zmpmpc.footsteps import FootstepPlan, step_in_place, walk_forward, walk_sideways
from zmpmpc.online.plant import Force, push

STEP_DURATION = 0.8
T_DL = 0.1
STEP_WIDTH = 0.21

#: push directions, named relative to the stance foot of the pushed step
DIRECTIONS = ("forward", "backward", "outward", "inward")


def forward_walk(n_steps: int = 6, step_length: float = 0.25, step_duration: float = STEP_DURATION) -> FootstepPlan:
    """Forward walking at ``step_length`` m/step (Fig. 8: 0.25)."""
    return walk_forward(n_steps, step_length=step_length, step_width=STEP_WIDTH, step_duration=step_duration, T_dl=T_DL)


def sideways_walk(n_cycles: int = 4, step: float = 0.10, direction: str = "left", step_duration: float = STEP_DURATION) -> FootstepPlan:
    """Sideways walking, open/close (Sec. VII-A): :func:`zmpmpc.footsteps.walk_sideways`."""
    return walk_sideways(n_cycles, step_length=step, step_width=STEP_WIDTH, step_duration=step_duration,
                         T_dl=T_DL, direction=direction)


def stepping_in_place(n_steps: int = 8, step_duration: float = STEP_DURATION) -> FootstepPlan:
    """Stepping in place (Sec. VII-B)."""
    return step_in_place(n_steps, step_width=STEP_WIDTH, step_duration=step_duration, T_dl=T_DL)


def direction_vector(plan: FootstepPlan, step: int, direction: str) -> np.ndarray:
    """Unit world vector of a named push direction relative to the stance foot of ``step``:
    forward / backward along the foot's x; outward = towards the stance foot's own side (away from
    the body centre), inward = towards the swing foot."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}, got {direction!r}")
    th = plan.footsteps[step, 2]
    fwd = np.array([np.cos(th), np.sin(th)])
    left = np.array([-np.sin(th), np.cos(th)])
    side = 1.0 if plan.sides[step] == "left" else -1.0
    return {"forward": fwd, "backward": -fwd, "outward": side * left, "inward": -side * left}[direction]


@dataclass(frozen=True)
class PushSpec:
    """A push of the push-table protocol.

    Attributes:
        step: index of the pushed step (a single-support step of the plan).
        phase: start of the push as a fraction of that step's single support, in [0, 1).
        duration_fraction: push duration as a fraction of the single-support duration (0.1).
        fraction_bw: magnitude as a fraction of body weight M g.
        direction: one of :data:`DIRECTIONS`.
    """

    step: int = 3
    phase: float = 0.5
    duration_fraction: float = 0.1
    fraction_bw: float = 0.1
    direction: str = "forward"

    def __post_init__(self) -> None:
        if not 0.0 <= self.phase < 1.0:
            raise ValueError(f"phase must be in [0, 1), got {self.phase!r}")
        positive("duration_fraction", self.duration_fraction)
        nonnegative("fraction_bw", self.fraction_bw)
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}, got {self.direction!r}")

    def force(self, plan: FootstepPlan, mass: float = 58.0, g: float = 9.81) -> Force:
        if plan.is_double_support_step(self.step):
            raise ValueError(f"step must be a single-support step of the plan, step {self.step} is standing")
        a, b = plan.single_support_interval(self.step)
        t = a + self.phase * (b - a)
        return push(t, self.duration_fraction * (b - a), self.fraction_bw, direction_vector(plan, self.step, self.direction), mass, g)


def push_plan() -> FootstepPlan:
    """The gait of the push tables: forward walking, 0.25 m/step, 0.8 s steps, 4 walking steps."""
    return forward_walk(n_steps=4)
