"""The sole targets of the walking robot on ground the plan does not know: their heights and the swing sole's landing.

The plan's feet (:meth:`~zmpmpc.control.controller.PatternController.feet`) stand on z = 0 and land
where the footsteps say. The robot corrects both with what it measured, before the IK
(:class:`~zmpmpc.plants.hrp2.reactive.ReactiveLayer.track`) gets them:

* :class:`GroundHeights` (``WalkConfig.ground_adaptation``): the target height z_f of each sole
  follows the ground the robot measured under it, a swing starts at the height it lifted off from
  and lands at z_land, z = z_bump(s) + (1 - s) z_liftoff + s z_land (s the swing's phase in [0, 1],
  z_bump the plan's swing profile), and the CoM's ground z_g is the f_z-weighted mean height of the
  feet in contact, low-passed.
* :class:`SwingFeedback` (``WalkConfig.swing_feedback``): an integral correction c of the swing
  sole's horizontal target by its measured landing error (the servos' static sag makes every swing
  land ahead of the plan relative to the stance foot).

Both take plain values: the feet of this tick (positions, yaws, stance), the swing of the step (its
lift-off / touch-down times and its start / target), the estimate; none queries the controller.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: |c| of the swing-sole correction [m]
SWING_CORRECTION_LIMIT = 0.02
#: time constant of the swing correction's return to 0 in dual support, and of the CoM's ground height [s]
RETURN_TAU = 0.1


class GroundHeights:
    """Sole target heights on unknown ground (module docstring; ``WalkConfig.ground_adaptation``).

    Per foot f, each tick, with the F/T contact of the estimate and the plan's stance:

    * swinging (the plan) and not (in contact past mid-swing, s > 0.5): z_f = z_plan + (1 - s) z_lift
      + s z_land (z_land = z_lift with ``land_at_liftoff``, else 0), but never below z_touch, the
      highest surface this swing touched;
    * otherwise, in contact: z_f -> z_a, the estimated sole height, first order with ``tau``
      (z_f += min(1, dt / tau) (z_a - z_f)); a swinging foot in contact (an early touchdown) first
      jumps to max(z_f, z_a) once, so that the servo stops pressing the sole into the ground;
    * not swinging: z_lift = z_f (the height of the next lift-off), z_touch cleared.

    The CoM's ground: z_g += min(1, dt / 0.1 s) (sum_f f_z,f z_f / sum_f f_z,f - z_g) over the feet
    in contact, when they carry more than 1 N.

    Args:
        heights: the initial z_f per foot [m] (the measured standing soles; zeros = the plan's ground).
        dt: the period [s]. tau: the first-order time constant of the contact heights [s].
        land_at_liftoff: z_land = z_lift (``swing_landing_height='liftoff'``), else z_land = 0.
    """

    def __init__(self, heights: dict[str, float], dt: float, tau: float, land_at_liftoff: bool = True) -> None:
        self.foot_z = {f: float(heights[f]) for f in ("left", "right")}
        self.z_lift = dict(self.foot_z)
        self.early = {"left": False, "right": False}
        self.z_touch: dict[str, float | None] = {"left": None, "right": None}
        #: the CoM's ground height z_g [m]
        self.z_ground = 0.5 * (self.foot_z["left"] + self.foot_z["right"])
        self.dt, self.tau, self.land_at_liftoff = float(dt), float(tau), bool(land_at_liftoff)

    def update(self, est: Any, feet: Any, t: float, swing: Any) -> None:
        """One tick (class docstring) on the estimate ``est``, the plan's ``feet`` (``position[f][2]``
        is set to z_f in place; ``stance`` None = both feet), at time ``t`` of the step whose swing is
        ``swing`` (``t_liftoff``, ``t_touchdown``; None = no swing)."""
        k = min(1.0, self.dt / self.tau)
        for f in ("left", "right"):
            contact = est.contact == "both" or est.contact == f
            swinging = feet.stance is not None and f != feet.stance
            s = 0.0
            if swinging and swing is not None:
                s = min(1.0, max(0.0, (t - swing.t_liftoff) / (swing.t_touchdown - swing.t_liftoff)))
            if swinging and not (contact and s > 0.5):
                land = self.z_lift[f] if self.land_at_liftoff else 0.0
                z = feet.position[f][2] + (1.0 - s) * self.z_lift[f] + s * land
                # after an early touchdown in this swing the sole is never aimed below the surface it
                # touched (the contact can chatter on an edge)
                top = self.z_touch[f]
                self.foot_z[f] = z if top is None or z >= top else top
                self.early[f] = False
            else:
                if contact:
                    z_a = est.sole_position(f)[2]
                    if swinging and not self.early[f]:
                        # touched down early while descending: stop pressing the sole into the ground
                        self.early[f] = True
                        self.foot_z[f] = max(self.foot_z[f], z_a)
                        top = self.z_touch[f]
                        self.z_touch[f] = z_a if top is None or z_a > top else top
                    self.foot_z[f] += k * (z_a - self.foot_z[f])
                if not swinging:
                    self.z_lift[f] = self.foot_z[f]
                    self.z_touch[f] = None
            feet.position[f][2] = self.foot_z[f]
        fl = est.fz_left if est.contact in ("both", "left") else 0.0
        fr = est.fz_right if est.contact in ("both", "right") else 0.0
        if fl + fr > 1.0:
            z = (fl * self.foot_z["left"] + fr * self.foot_z["right"]) / (fl + fr)
            self.z_ground += min(1.0, self.dt / RETURN_TAU) * (z - self.z_ground)


class SwingFeedback:
    """Swing-sole landing feedback (``WalkConfig.swing_feedback``; docs/wholebody.md, Landings).

    While a sole swings (the plan) and is out of contact (F/T), its correction c integrates the error
    e = x_plan - (x_meas + delta) of its horizontal position (delta the support-frame shift of the
    estimate), c' = u . e / tau along its heading u (``axes='heading'``, c = (c_u, 0)) or
    c' = e / tau per axis (``axes='both'``); held in single support, returned to 0 in dual support
    (both soles loaded, the plan's stance both), c' = -c / 0.1 s; |c| <= 2 cm per component. The sole
    target moves by c_u u (or by c). x_meas per ``error``:

    * ``'measured'``: x_kin, the estimated sole (from the measured joints, its anchor in contact);
    * ``'commanded_leg'``: x_pred, the sole of the *commanded* joints of its leg on the measured base
      (:meth:`~zmpmpc.plants.hrp2.estimator.StateEstimator.sole_position_commanded`);
    * ``'motion'``: x_kin + ((x_pred - x_kin) . m) m, the swing leg's lag along the swing's direction
      of motion m (start -> target) taken out (none below 1 cm of travel);
    * ``'feedforward'``: no integral: c -> -u . b (or -b) first order with tau,
      b = (x_pred + delta) - x_ik, x_ik the IK model's sole at the same commanded joints.

    Args:
        layer: the :class:`~zmpmpc.plants.hrp2.reactive.ReactiveLayer` (its estimate, estimator,
            commanded joints and IK are read).
        dt, tau: the period and the integral's time constant [s].
        error: 'measured' | 'commanded_leg' | 'motion' | 'feedforward'. axes: 'heading' | 'both'.
    """

    def __init__(self, layer: Any, dt: float, tau: float, error: str = "measured", axes: str = "heading") -> None:
        self.layer = layer
        self.a = float(dt) / float(tau)
        self.r = float(dt) / RETURN_TAU
        self.pred, self.motion, self.ff = error != "measured", error == "motion", error == "feedforward"
        self.both = axes == "both"
        #: the correction c per foot (u-component, 0) or (x, y) [m]
        self.c = {"left": (0.0, 0.0), "right": (0.0, 0.0)}

    def correct(self, feet: Any, swing: Any, delta: np.ndarray, T_left: np.ndarray,
                T_right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The sole targets with this tick's corrections added (copies where c != 0); ``feet`` the plan's
        (position, yaw, stance), ``swing`` the step's (``start``, ``target``; None = none), ``delta`` the
        support-frame shift."""
        est = self.layer.estimate
        out = []
        for f, T in (("left", T_left), ("right", T_right)):
            c = self.c[f]
            contact = est.contact == "both" or est.contact == f
            ux, uy = math.cos(feet.yaw[f]), math.sin(feet.yaw[f])  # the sole's forward axis
            swinging = feet.stance is not None and f != feet.stance
            if swinging and not contact and self.ff:
                c = self._feedforward(f, c, ux, uy, delta)
            elif swinging and not contact:
                ex, ey = self._error(f, feet.position[f], swing, delta)
                lim, a = SWING_CORRECTION_LIMIT, self.a
                if self.both:
                    c = (min(lim, max(-lim, c[0] + a * ex)), min(lim, max(-lim, c[1] + a * ey)))
                else:
                    e = ux * ex + uy * ey
                    c = (min(lim, max(-lim, c[0] + a * e)), 0.0)
            elif est.contact == "both" and feet.stance is None:
                r = self.r  # dual support: the sole's target returns to the plan
                c = (c[0] - r * c[0], c[1] - r * c[1])
            self.c[f] = c
            if c[0] != 0.0 or c[1] != 0.0:
                T = T.copy()
                if self.both:
                    T[0, 3] += c[0]
                    T[1, 3] += c[1]
                else:
                    T[0, 3] += c[0] * ux
                    T[1, 3] += c[0] * uy
            out.append(T)
        return out[0], out[1]

    def _feedforward(self, f: str, c: tuple, ux: float, uy: float, delta: np.ndarray) -> tuple[float, float]:
        """c -> -b (or -u . b), b = (x_pred + delta) - x_ik: where the real base puts the commanded leg's
        sole minus where the IK model has it (the same q_cmd: no swing lag, no IK residual)."""
        layer, a, lim = self.layer, self.a, SWING_CORRECTION_LIMIT
        pp = layer.estimator.sole_position_commanded(f, layer.q_cmd)
        pk = layer.ik.robot.get_T_world_frame(f + "_foot")[:3, 3]
        bx, by = pp[0] + delta[0] - pk[0], pp[1] + delta[1] - pk[1]
        if self.both:
            c = (c[0] + a * (-bx - c[0]), c[1] + a * (-by - c[1]))
        else:
            c = (c[0] + a * (-(ux * bx + uy * by) - c[0]), 0.0)
        return (min(lim, max(-lim, c[0])), min(lim, max(-lim, c[1])))

    def _error(self, f: str, position: np.ndarray, swing: Any, delta: np.ndarray) -> tuple[float, float]:
        """e = x_plan - (x_meas + delta) per ``error`` (class docstring)."""
        layer = self.layer
        pm = layer.estimate.sole_position(f)
        (px, py, _), (d0, d1) = position.tolist(), delta.tolist()
        ex = px - pm[0] - d0
        ey = py - pm[1] - d1
        if not self.pred:
            return ex, ey
        pp = layer.estimator.sole_position_commanded(f, layer.q_cmd)
        dx, dy = pp[0] - pm[0], pp[1] - pm[1]
        if self.motion:
            mx, my = (swing.target - swing.start) if swing is not None else (0.0, 0.0)
            n = math.hypot(mx, my)
            if n > 0.01:
                mx, my = mx / n, my / n
                k = dx * mx + dy * my
                dx, dy = k * mx, k * my
            else:
                dx = dy = 0.0
        return ex - dx, ey - dy
