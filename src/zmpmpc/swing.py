"""Swing-foot trajectories and their online redesign with velocity / acceleration limits.

Section VI: "The actual modification amount delta x_f^{n+1} may be reduced by redesigning the
swing foot trajectory stage in order to limit the maximum velocity and the acceleration of
the foot." This module implements that stage.

The horizontal swing motion (x, y per axis, world frame) is a quintic (minimum-jerk)
polynomial from the current foot state (position, velocity, acceleration) to the landing
point with zero velocity and acceleration at touchdown. For a fixed start state and
duration, the quintic is *affine* in the landing point x_f:

    x(s) = x_h(s) + x_f * (10 s^3 - 15 s^4 + 6 s^5),   s = (t - t_0) / tau,

so the limits |xdot| <= v_max and |xddot| <= a_max, checked on a dense grid, are linear
inequalities in x_f. Their intersection is the interval of reachable landing points; a
requested landing point is clipped into it, and the difference is the reduction of the
requested footstep change (reported by :meth:`SwingTrajectory.redesign`).

The limits are ours (the paper gives no numbers): v_max = 2.0 m/s and a_max = 15 m/s^2 let
an HRP-2-class robot swing 0.5 m (a 0.25 m/step walk) in 0.5 s with the nominal quintic
(peak 1.9 m/s and 11.5 m/s^2), and restrict changes late in the swing: with tau left the
quintic needs a_max >= 5.77 |delta| / tau^2, e.g. |delta| <= 0.05 m with 0.14 s left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from zmpmpc._validate import finite_array, positive

#: Grid on which the limits are checked (normalised time s in [0, 1]).
_S = np.linspace(0.0, 1.0, 101)  # peaks between grid points exceed the limit by < 0.05 %
_SHAPE_V = 30 * _S**2 - 60 * _S**3 + 30 * _S**4  # d/ds of 10 s^3 - 15 s^4 + 6 s^5
_SHAPE_A = 60 * _S - 180 * _S**2 + 120 * _S**3


@dataclass(frozen=True)
class SwingLimits:
    """Limits of the swing foot's horizontal motion, per axis.

    Attributes:
        v_max: maximum foot speed along x and along y [m/s], > 0 (default 2.0).
        a_max: maximum foot acceleration along x and along y [m/s^2], > 0 (default 15).
        height: apex height of the swing foot [m] (vertical profile only, for plots).
    """

    v_max: float = 2.0
    a_max: float = 15.0
    height: float = 0.05

    def __post_init__(self) -> None:
        positive("v_max", self.v_max)
        positive("a_max", self.a_max)
        positive("height", self.height)


def _quintic_coeffs(x0: float, v0: float, a0: float, xf: float, tau: float) -> np.ndarray:
    """Coefficients c0..c5 (normalised time s in [0, 1]) of the rest-to-target quintic."""
    c0, c1, c2 = x0, v0 * tau, 0.5 * a0 * tau * tau
    D = xf - c0 - c1 - c2
    V = -(c1 + 2.0 * c2)
    A = -2.0 * c2
    return np.array(
        [c0, c1, c2, 10 * D - 4 * V + 0.5 * A, -15 * D + 7 * V - A, 6 * D - 3 * V + 0.5 * A]
    )


def _eval(c: np.ndarray, s: float, tau: float) -> tuple[float, float, float]:
    x = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
    v = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
    a = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
    return x, v / tau, a / (tau * tau)


def reachable_interval(
    x0: float, v0: float, a0: float, tau: float, limits: SwingLimits
) -> tuple[float, float]:
    """Interval [lo, hi] of landing points reachable in ``tau`` seconds from (x0, v0, a0).

    Reachable means: the redesigned quintic (zero velocity and acceleration at touchdown)
    respects ``limits`` on the check grid. Returns (nan, nan) if no landing point does.
    """
    tau = positive("tau", tau)
    h = _quintic_coeffs(x0, v0, a0, 0.0, tau)  # homogeneous part (x_f = 0)
    s = _S
    hv = (h[1] + s * (2 * h[2] + s * (3 * h[3] + s * (4 * h[4] + s * 5 * h[5])))) / tau
    ha = (2 * h[2] + s * (6 * h[3] + s * (12 * h[4] + s * 20 * h[5]))) / tau**2
    lo, hi = -math.inf, math.inf
    for hom, shape, lim in ((hv, _SHAPE_V / tau, limits.v_max), (ha, _SHAPE_A / tau**2, limits.a_max)):
        big = np.abs(shape) > 1e-9
        if np.any(np.abs(hom[~big]) > lim * (1 + 1e-9)):
            return math.nan, math.nan
        b1 = (-lim - hom[big]) / shape[big]
        b2 = (lim - hom[big]) / shape[big]
        lo = max(lo, float(np.max(np.minimum(b1, b2))))
        hi = min(hi, float(np.min(np.maximum(b1, b2))))
    if lo > hi:
        return math.nan, math.nan
    return lo, hi


@dataclass
class _Segment:
    t0: float
    tau: float
    coeffs: np.ndarray  # (2, 6)


@dataclass
class RedesignResult:
    """Outcome of one swing redesign.

    Attributes:
        requested: requested landing point (2,) [m].
        achieved: landing point the redesigned trajectory reaches (2,) [m].
        reduction: |requested change| - |achieved change| [m] (>= 0).
        limited: True if the limits clipped the request.
    """

    requested: np.ndarray
    achieved: np.ndarray
    reduction: float
    limited: bool


@dataclass
class SwingTrajectory:
    """Horizontal swing-foot trajectory of one step, redesignable during the swing.

    Args:
        start: lift-off position (2,) [m] (the previous stance of this foot).
        target: landing position (2,) [m].
        t_liftoff: lift-off time [s] (start of single support).
        t_touchdown: touchdown time [s] (end of single support), > t_liftoff.
        limits: velocity / acceleration limits.
    """

    start: np.ndarray
    target: np.ndarray
    t_liftoff: float
    t_touchdown: float
    limits: SwingLimits = field(default_factory=SwingLimits)
    segments: list[_Segment] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.start = finite_array("start", self.start, (2,)).copy()
        self.target = finite_array("target", self.target, (2,)).copy()
        if not self.t_touchdown > self.t_liftoff:
            raise ValueError(
                f"t_touchdown must be > t_liftoff, got {self.t_touchdown!r} <= {self.t_liftoff!r}"
            )
        tau = self.t_touchdown - self.t_liftoff
        self.segments = [
            _Segment(
                self.t_liftoff,
                tau,
                np.stack([_quintic_coeffs(self.start[i], 0, 0, self.target[i], tau) for i in range(2)]),
            )
        ]

    def nominal_peaks(self) -> tuple[float, float]:
        """Peak speed and acceleration (per axis, max over axes) of the nominal quintic."""
        D = float(np.max(np.abs(self.target - self.start)))
        tau = self.t_touchdown - self.t_liftoff
        return 1.875 * D / tau, 5.7735 * D / tau**2

    def _segment_at(self, t: float):
        """The latest segment started at or before ``t`` (the last one if none has started)."""
        for sg in reversed(self.segments):
            if t >= sg.t0:
                return sg
        return self.segments[-1]

    def state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration (each (2,)) of the foot at time ``t``."""
        if t <= self.t_liftoff:
            return self.start.copy(), np.zeros(2), np.zeros(2)
        seg = self._segment_at(t)
        if t >= seg.t0 + seg.tau:
            return self.target.copy(), np.zeros(2), np.zeros(2)
        s = (t - seg.t0) / seg.tau
        out = [_eval(seg.coeffs[i], s, seg.tau) for i in range(2)]
        return (
            np.array([out[0][0], out[1][0]]),
            np.array([out[0][1], out[1][1]]),
            np.array([out[0][2], out[1][2]]),
        )

    def position(self, t: float) -> tuple[float, float]:
        """``state(t)[0]`` as python floats (the same arithmetic; the 1 ms path needs only the position)."""
        if t <= self.t_liftoff:
            return float(self.start[0]), float(self.start[1])
        seg = self._segment_at(t)
        if t >= seg.t0 + seg.tau:
            return float(self.target[0]), float(self.target[1])
        s = (t - seg.t0) / seg.tau
        return tuple(c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5])))) for c in seg.coeffs.tolist())

    def height(self, t: float) -> float:
        """Vertical foot height: a smooth bump of apex ``limits.height`` (plots only)."""
        if t <= self.t_liftoff or t >= self.t_touchdown:
            return 0.0
        s = (t - self.t_liftoff) / (self.t_touchdown - self.t_liftoff)
        return self.limits.height * 0.5 * (1.0 - math.cos(2.0 * math.pi * s))

    def redesign(self, t_now: float, new_target, new_touchdown: float | None = None) -> RedesignResult:
        """Redesign the rest of the swing towards ``new_target`` (landing at ``new_touchdown``).

        The new quintic starts from the foot state at ``t_now``. The landing point is clipped,
        per axis, into the interval the limits allow (see module docstring); if the limits
        cannot be met at all (the remaining time is too short), that axis keeps its current
        target. Returns the requested and the achieved landing point.
        """
        req = finite_array("new_target", new_target, (2,)).copy()
        prev = self.target.copy()
        td = self.t_touchdown if new_touchdown is None else float(new_touchdown)
        if td <= t_now or t_now >= self.t_touchdown:
            # already landed / landing now: nothing can change any more
            ach = self.target.copy()
            self.t_touchdown = max(self.t_touchdown, td)
        else:
            if t_now <= self.t_liftoff:
                x0, v0, a0 = self.start.copy(), np.zeros(2), np.zeros(2)
                t0 = self.t_liftoff
            else:
                x0, v0, a0 = self.state(t_now)
                t0 = t_now
            tau = td - t0
            ach = self.target.copy()
            coeffs = np.zeros((2, 6))
            for i in range(2):
                lo, hi = reachable_interval(x0[i], v0[i], a0[i], tau, self.limits)
                if not math.isnan(lo):
                    ach[i] = min(max(req[i], lo), hi)
                coeffs[i] = _quintic_coeffs(x0[i], v0[i], a0[i], ach[i], tau)
            # drop segments superseded by the new one
            self.segments = [s for s in self.segments if s.t0 < t0] + [_Segment(t0, tau, coeffs)]
            self.target = ach.copy()
            self.t_touchdown = td
        reduction = float(np.linalg.norm(req - prev) - np.linalg.norm(ach - prev))
        return RedesignResult(req, ach.copy(), max(0.0, reduction), bool(np.any(np.abs(req - ach) > 1e-12)))
