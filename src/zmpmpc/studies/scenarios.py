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

import warnings
from dataclasses import dataclass

import numpy as np

from zmpmpc._validate import integer_in, nonnegative, positive, real
from zmpmpc.footsteps import FootstepPlan, GaitTiming, step_in_place, walk_forward, walk_sideways
from zmpmpc.plants.lipm.plant import Force, push

STEP_DURATION = 0.8
T_DL = 0.1
STEP_WIDTH = 0.21

#: push directions, named relative to the stance foot of the pushed step
DIRECTIONS = ("forward", "backward", "outward", "inward")


def _walking_steps(fn: str, n_walking_steps: int | None, n_steps: int | None, default: int) -> int:
    """``n_walking_steps``, or the deprecated keyword ``n_steps`` (same meaning) with a warning."""
    if n_steps is None:
        return default if n_walking_steps is None else n_walking_steps
    if n_walking_steps is not None:
        raise ValueError(f"{fn}: give n_walking_steps only (n_steps is its deprecated name), got both "
                         f"n_walking_steps={n_walking_steps!r} and n_steps={n_steps!r}")
    warnings.warn(f"{fn}(n_steps=...) is deprecated: it counts walking steps (plan.n_steps = "
                  f"n_walking_steps + 3); use {fn}(n_walking_steps=...)", DeprecationWarning, stacklevel=3)
    return n_steps


def forward_walk(
    n_walking_steps: int | None = None, step_length: float = 0.25, step_duration: float = STEP_DURATION,
    *, n_steps: int | None = None,
) -> FootstepPlan:
    """Forward walking at ``step_length`` m/step (Fig. 8: 0.25), ``n_walking_steps`` (default 6)
    walking steps: :func:`zmpmpc.footsteps.walk_forward` (``plan.n_steps == n_walking_steps + 3``)."""
    n = _walking_steps("forward_walk", n_walking_steps, n_steps, 6)
    return walk_forward(n, step_length=step_length, step_width=STEP_WIDTH,
                        timing=GaitTiming(step_duration=step_duration, T_dl=T_DL))


def sideways_walk(n_cycles: int = 4, step: float = 0.10, direction: str = "left",
                  step_duration: float = STEP_DURATION) -> FootstepPlan:
    """Sideways walking, open/close (Sec. VII-A): :func:`zmpmpc.footsteps.walk_sideways`."""
    return walk_sideways(n_cycles, step_length=step, step_width=STEP_WIDTH,
                         timing=GaitTiming(step_duration=step_duration, T_dl=T_DL), direction=direction)


def stepping_in_place(
    n_walking_steps: int | None = None, step_duration: float = STEP_DURATION, *, n_steps: int | None = None
) -> FootstepPlan:
    """Stepping in place (Sec. VII-B), ``n_walking_steps`` (default 8) swings."""
    n = _walking_steps("stepping_in_place", n_walking_steps, n_steps, 8)
    return step_in_place(n, step_width=STEP_WIDTH, timing=GaitTiming(step_duration=step_duration, T_dl=T_DL))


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
        integer_in("step", self.step, 0)
        if not 0.0 <= real("phase", self.phase) < 1.0:
            raise ValueError(f"phase must be in [0, 1), got {self.phase!r}")
        positive("duration_fraction", self.duration_fraction)
        nonnegative("fraction_bw", self.fraction_bw)
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction must be one of {', '.join(DIRECTIONS)}, got {self.direction!r}")

    def force(self, plan: FootstepPlan, mass: float = 58.0, g: float = 9.81) -> Force:
        integer_in("step", self.step, 0, plan.n_steps - 1)
        if plan.is_double_support_step(self.step):
            raise ValueError(f"step must be a single-support step of the plan, step {self.step} is standing")
        a, b = plan.single_support_interval(self.step)
        t = a + self.phase * (b - a)
        return push(t, self.duration_fraction * (b - a), self.fraction_bw,
                    direction_vector(plan, self.step, self.direction), mass, g)


def push_plan() -> FootstepPlan:
    """The gait of the push tables: forward walking, 0.25 m/step, 0.8 s steps, 4 walking steps."""
    return forward_walk(n_walking_steps=4)
