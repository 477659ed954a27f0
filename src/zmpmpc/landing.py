"""Where the next footstep may land (Fig. 10, right), in the two forms the adjusters use.

- :class:`LandingArea`: the kinematic limits, a rectangle in the stance-foot frame whose inner
  lateral edge is the neutral position ("the swing foot cannot step inside the neutral
  position", Sec. VI). The analytic adjuster clips into it.
- :class:`StepOffsetBox`: bounds on the *offset* d of the planned next footstep, the form the QP
  formulations constrain (G_d d <= h_d). ``LandingArea.offset_box`` converts one into the other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpmpc._validate import finite_array, real
from zmpmpc.geometry import rotation, to_local, to_world

SIDES = ("left", "right")


def _side(name: str, side: str) -> float:
    if side not in SIDES:
        raise ValueError(f"{name} must be 'left' or 'right', got {side!r}")
    return 1.0 if side == "left" else -1.0


@dataclass(frozen=True)
class LandingArea:
    """Permissible landing area of the swing foot relative to the stance foot (Fig. 10, right).

    Coordinates are in the stance foot frame; "lateral" is the local y distance measured towards
    the side of the swing foot (positive = away from the stance foot).

    Attributes:
        x_min, x_max: range of the landing point along the stance foot's x [m]
            (default -0.20 .. 0.40: a 0.25 m/step gait plus 0.15 m of adjustment forward).
        lateral_min: the neutral position [m] (default 0.21, HRP-2 feet at +-0.105 m): the swing
            foot cannot step inside it (leg collision), Sec. VI.
        lateral_max: the widest step [m] (default 0.45, hip-roll limit of an HRP-2-class leg).
    """

    x_min: float = -0.20
    x_max: float = 0.40
    lateral_min: float = 0.21
    lateral_max: float = 0.45

    def __post_init__(self) -> None:
        for n in ("x_min", "x_max", "lateral_min", "lateral_max"):
            v = real(f"LandingArea.{n}", getattr(self, n))
            if not math.isfinite(v):
                raise ValueError(f"LandingArea.{n} must be finite, got {v!r}")
        if not self.x_min < self.x_max:
            raise ValueError(f"LandingArea.x_min must be < x_max, got {self.x_min} >= {self.x_max}")
        if not 0.0 <= self.lateral_min < self.lateral_max:
            raise ValueError(
                f"LandingArea needs 0 <= lateral_min < lateral_max, got {self.lateral_min}, {self.lateral_max}"
            )

    def local(self, stance_pose: np.ndarray, point_xy: np.ndarray, swing_side: str) -> tuple[float, float]:
        """(x, lateral) of a landing point in the stance foot frame; ``stance_pose`` (3,) and
        ``point_xy`` (2,) finite, ``swing_side`` 'left' or 'right'."""
        stance_pose = finite_array("stance_pose", stance_pose, (3,))
        point_xy = finite_array("point_xy", point_xy, (2,))
        sign = _side("swing_side", swing_side)
        x, y = to_local(stance_pose, point_xy)
        return float(x), sign * float(y)

    def contains(self, stance_pose, point_xy, swing_side: str, tol: float = 1e-9) -> bool:
        x, lat = self.local(stance_pose, point_xy, swing_side)
        return (self.x_min - tol <= x <= self.x_max + tol) and (
            self.lateral_min - tol <= lat <= self.lateral_max + tol
        )

    def clip(self, stance_pose, point_xy, swing_side: str) -> np.ndarray:
        """The point of the landing area nearest (per local axis) to ``point_xy``, world frame."""
        stance_pose = finite_array("stance_pose", stance_pose, (3,))
        x, lat = self.local(stance_pose, point_xy, swing_side)
        x = min(max(x, self.x_min), self.x_max)
        lat = min(max(lat, self.lateral_min), self.lateral_max)
        sign = 1.0 if swing_side == "left" else -1.0
        return to_world(stance_pose, np.array([x, sign * lat]))

    def offset_box(self, stance_pose: np.ndarray, planned_next_xy: np.ndarray, swing_side: str) -> "StepOffsetBox":
        """This area as bounds on the offset d of the planned next footstep (what the QP
        formulations constrain): forward = x_max - x0, back = x0 - x_min, outward = lateral_max - l0,
        inward = l0 - lateral_min with (x0, l0) the planned landing point in the stance frame."""
        x0, l0 = self.local(stance_pose, finite_array("planned_next_xy", planned_next_xy, (2,)), swing_side)
        return StepOffsetBox(forward=self.x_max - x0, back=x0 - self.x_min,
                             outward=self.lateral_max - l0, inward=l0 - self.lateral_min)


@dataclass(frozen=True)
class StepOffsetBox:
    """Admissible offset d of the next footstep from its planned position, in the stance-foot frame:
    local x in [-back, forward], local y (positive = away from the stance foot) in
    [-inward, outward]. Default inward = 0: "the swing foot cannot step inside the neutral
    position" (Sec. VI, Fig. 10 right). Always hard constraints (kinematic limits)."""

    forward: float = 0.15
    back: float = 0.10
    outward: float = 0.10
    inward: float = 0.0

    def __post_init__(self) -> None:
        for n in ("forward", "back", "outward", "inward"):
            v = real(f"StepOffsetBox.{n}", getattr(self, n))
            if not math.isfinite(v):
                raise ValueError(f"StepOffsetBox.{n} must be finite, got {v!r}")
        if self.forward < -self.back or self.outward < -self.inward:
            raise ValueError(
                f"StepOffsetBox must be non-empty (forward >= -back, outward >= -inward), got forward = "
                f"{self.forward}, back = {self.back}, outward = {self.outward}, inward = {self.inward}"
            )

    def rows(self, stance_theta: float, next_side: str) -> tuple[np.ndarray, np.ndarray]:
        """(G_d (4, 2), h_d (4,)) with G_d d <= h_d."""
        R = rotation(float(finite_array("stance_theta", stance_theta, ())))
        sgn = _side("next_side", next_side)
        ex, ey = R[:, 0], sgn * R[:, 1]
        G = np.array([ex, -ex, ey, -ey])
        h = np.array([self.forward, self.back, self.outward, self.inward])
        return G, h
