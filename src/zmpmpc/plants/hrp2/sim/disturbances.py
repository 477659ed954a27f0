"""Disturbances: a push (force on the torso for a while) and a sudden displacement.

A :class:`Push` applies a horizontal-or-any force through ``data.xfrc_applied`` at the CoM of a
body (the chest by default) while ``start <= t < start + duration``; its impulse is
``magnitude * duration`` (N s). :func:`displace` moves the free joint (waist) instantly, with
the joint angles kept, like a sudden shove of the whole robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.plants.hrp2.sim.env import Hrp2Sim


@dataclass(frozen=True)
class Push:
    """Force ``magnitude`` (N) along ``direction`` for ``duration`` s from ``start`` s.

    ``direction``: an angle in degrees in the horizontal plane (0 = +x forward, 90 = +y left)
    or a 3-vector (normalised). ``body``: the pushed body (``CHEST_LINK1`` = torso, or
    ``trunk`` = waist)."""

    magnitude: float
    direction: float | tuple[float, float, float] = 0.0
    duration: float = 0.1
    start: float = 0.0
    body: str = "CHEST_LINK1"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.magnitude) and self.magnitude >= 0.0):
            raise ValueError(f"push magnitude={self.magnitude!r}: must be >= 0 N")
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"push duration={self.duration!r}: must be > 0 s")
        if not (math.isfinite(self.start) and self.start >= 0.0):
            raise ValueError(f"push start={self.start!r}: must be >= 0 s")
        self.vector()  # validates direction

    def vector(self) -> np.ndarray:
        """The force vector, N, world frame."""
        d = self.direction
        if isinstance(d, (int, float)):
            a = math.radians(float(d))
            u = np.array([math.cos(a), math.sin(a), 0.0])
        else:
            u = np.asarray(d, dtype=float)
            if u.shape != (3,) or not np.all(np.isfinite(u)) or np.linalg.norm(u) < 1e-12:
                raise ValueError(f"push direction={d!r}: must be an angle (deg) or a nonzero 3-vector")
            u = u / np.linalg.norm(u)
        return self.magnitude * u

    @property
    def impulse(self) -> float:
        """|F| T, N s."""
        return self.magnitude * self.duration

    def active(self, t: float) -> bool:
        return self.start <= t < self.start + self.duration

    def apply(self, sim: "Hrp2Sim") -> None:
        """Add this push's force to ``xfrc_applied`` if active at ``sim.time``."""
        if self.active(sim.time):
            bid = sim.body_id(self.body)
            sim.data.xfrc_applied[bid, :3] += self.vector()


def displace(sim: "Hrp2Sim", dx: Sequence[float] = (0.0, 0.0, 0.0), dyaw_deg: float = 0.0,
             velocity: Sequence[float] | None = None) -> None:
    """Sudden displacement of the waist free joint by ``dx`` (m, world) and a yaw of
    ``dyaw_deg``; optionally also set the waist linear velocity (m/s)."""
    import mujoco

    d = np.asarray(dx, dtype=float)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) > 1.0:
        raise ValueError(f"dx={dx!r}: must be a finite 3-vector with |dx| <= 1 m")
    if not (math.isfinite(dyaw_deg) and abs(dyaw_deg) <= 180.0):
        raise ValueError(f"dyaw_deg={dyaw_deg!r}: must be in [-180, 180]")
    qpos = sim.data.qpos
    qpos[0:3] += d
    if dyaw_deg:
        a = math.radians(dyaw_deg) / 2
        qz = np.array([math.cos(a), 0.0, 0.0, math.sin(a)])
        out = np.zeros(4)
        mujoco.mju_mulQuat(out, qz, qpos[3:7].copy())
        qpos[3:7] = out
    if velocity is not None:
        v = np.asarray(velocity, dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise ValueError(f"velocity={velocity!r}: must be a finite 3-vector")
        sim.data.qvel[0:3] = v
    mujoco.mj_forward(sim.model, sim.data)
