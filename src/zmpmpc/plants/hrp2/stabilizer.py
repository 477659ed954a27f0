"""Stabiliser of the position-controlled HRP-2-class robot (the 1 ms layer below the pattern).

After Kajita, Morisawa, Miura, Nakaoka, Harada, Kaneko, Kanehiro, Yokoi, "Biped walking
stabilization based on linear inverted pendulum tracking", IROS 2010 (the "EEFM" stabiliser of
hrpsys-base ``rtc/Stabilizer``; equation numbers below are that paper's as hrpsys cites them).
Four parts, each can be switched off (:class:`StabilizerConfig`); every vector is world frame
unless it says "sole frame" (x forward, y left, z up; a sole frame has its origin at the sole
centre on the ground).

1. **ZMP feedback** (Kajita 2010 Eq. (26), :func:`zmpmpc.zmp_feedback.zmp_demand`, gains by
   :func:`zmpmpc.zmp_feedback.feedback_gains`):

       p_d = p_ref + k1 (c_ref - c) + k2 (v_ref - v) + k3 (p_ref - p),

   then clipped to the support polygon. (k1, k2, k3) place the poles of the LIPM
   c'' = omega^2 (c - p) with a first-order ZMP lag T_p p' = p_d - p (``zmp_lag``: the lag from
   the *demanded* ZMP p_d to the measured one p, which is where the lag sits in that model; it is
   measured on this model with the ankle damping control closing the torque loop, see
   docs/stabilizer.md). With the poles (-13, -4, -omega), k1 = omega k2, i.e. the DCM form
   p_d = p_ref + K (xi - xi_ref) + k3 (p_ref - p), xi = c + v / omega, K = -k1 (k1, k2 < 0 here).
   Once p has settled on p_d, p - p_ref = K / (1 + k3) (xi - xi_ref) with K / (1 + k3) > 1 for any
   lag (1.73 with these poles): the ZMP goes beyond the DCM error, to the side the robot is
   falling to. K = -k1 alone exceeds 1 for T_p > 0.028 s (1.31 at this model's 0.037 s, 1.41
   at Kajita's 0.04 s).
2. **ZMP distribution** (hrpsys-base ``ZMPDistributor``, Kajita 2010 Sec. III-C). Double support:
   alpha = the position of p_d projected on the segment from the right to the left sole centre
   (0 at the right sole, 1 at the left, clipped), vertical forces f_L = alpha m g,
   f_R = (1 - alpha) m g; the moment the two forces leave about p_d,
   tau_0 = -sum_i (p_i - p_d) x f_i, is shared tau_L = alpha tau_0, tau_R = (1 - alpha) tau_0, then
   expressed in each reference sole frame (x: roll, y: pitch, about the sole centre, the torque
   of the ground on the foot, as ``Hrp2Sim.ft``). Each foot's centre of pressure is then offset
   by the same perpendicular distance of p_d from the foot line. Single support: the stance foot
   carries m g and the torque that puts its CoP at p_d (the same formula with alpha = 0 or 1).
3. **Ankle damping control** (Kajita 2010 Eqs. (16)-(17)), per foot in contact (``support``
   names it and its measured f_z exceeds ``contact_threshold``):

       d' = (tau_d - tau) / D - d / T,   |d| <= ankle_limit,   d = (d_roll, d_pitch),

   tau the measured sole-frame torque. The corrected sole target is the reference rotated about
   its own sole centre by -d: T_corr = T_ref Rot(-d_roll e_x - d_pitch e_y) (hrpsys applies
   ``rotFromRpy(-d)`` the same way). Sign: the ground torque on the foot is tau_y = -p_x f_z,
   tau_x = p_y f_z (sole-frame CoP p). If the CoP should be further *back* (tau_d,y > tau_y),
   d_pitch grows, the target is pitched by -d_pitch about y: toes up. The flat foot cannot
   follow, so the stiff ankle servo, trying to lift the toes, presses the heel into the ground
   (and pushes the shank forward): the CoP moves back, tau_y grows, the error shrinks (negative
   feedback). Roll likewise: a CoP wanted further
   *left* (tau_d,x > tau_x) makes d_roll grow; the rotation by -d_roll about x lowers the left
   edge (y > 0) of the target and lifts the right one, the servo presses the left edge and the
   CoP moves left. Rot(w) for w = (a, b, 0): positive b turns the sole x axis down (toes down),
   positive a turns the sole y axis up (left edge up). Both signs are tested against MuJoCo.
   A foot not in contact
   only relaxes, d' = -d / T.
4. **Foot force difference control** (Kajita 2010 Eq. (18)), double support only:

       dz' = (df_d - df) / D_z - dz / T_z,   |dz| <= force_difference_limit,
       df = f_L - f_R (measured sole-frame f_z), df_d = f_L,d - f_R,d (step 2),

   the left sole target is moved by -dz / 2 in world z, the right by +dz / 2 (hrpsys: d_foot_pos
   = +-pos_ctrl / 2 subtracted from the targets). Sign: more force wanted on the left
   (df_d > df) -> dz grows -> the left target goes down and the right up -> the left leg presses
   harder. In single support dz relaxes, dz' = -dz / T_z.

The IK (``WholeBodyIK``) then takes the unchanged CoM reference and the corrected sole targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from zmpmpc._validate import finite_array
from zmpmpc.zmp_feedback import feedback_gains, zmp_demand

G = 9.81


def _in_range(name: str, value: float, lo: float, hi: float, lo_open: bool = False) -> float:
    v = float(value)
    ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and v <= hi
    if not ok:
        raise ValueError(f"StabilizerConfig.{name} must be in {'(' if lo_open else '['}{lo}, {hi}], got {value!r}")
    return v


@dataclass(frozen=True)
class StabilizerConfig:
    """Settings of :class:`Stabilizer` (every field validated: a bad value raises ValueError
    naming the field, its value and the allowed range).

    Attributes:
        zmp_lag: T_p, the first-order lag from the demanded ZMP p_d to the measured ZMP of this
            model with the ankle damping loop closed [s], in (0, 0.5]. Measured by
            ``bench/bench_stabilizer.py`` (docs/stabilizer.md); Kajita's HRP-2 value (hrpsys-base
            default gains) corresponds to 0.04 s.
        poles: the three closed-loop poles of the LIPM + lag [1/s], negative; ``None`` in any
            place stands for -omega (Kajita 2010 / hrpsys: (-13, -4, -omega); with -omega the
            feedback is in DCM form).
        gains: explicit (k1, k2, k3) instead of the pole placement (benches, comparisons).
        ankle_damping: D (roll, pitch) of the ankle damping control [N m s/rad] in [1, 1e5]
            (hrpsys-base default 100, 100).
        ankle_time_constant: T of its leak back to the reference [s] in [0.01, 100] (hrpsys 1.5).
        ankle_limit: |d| limit per axis [rad] in (0, 0.5] (hrpsys 10 deg).
        force_difference_damping: D_z [N s/m] in [10, 1e7] (hrpsys-base z gain 3500).
        force_difference_time_constant: T_z [s] in [0.01, 100] (hrpsys 1.5).
        force_difference_limit: |dz| [m] in (0, 0.1] (hrpsys 2 x 0.025 = 0.05).
        contact_threshold: a foot named by ``support`` is controlled only while its measured f_z
            exceeds this [N] in [0, 1000] (25 N ours, half the estimator's contact_on).
        zmp_margin: p_d is clipped to the support polygon shrunk by this [m] in [0, 0.05).
        sole_length, sole_width: sole rectangle of the default support polygon [m]
            (0.2172 x 0.138, the published HRP-2 sole).
        enable_zmp_feedback, enable_ankle_damping, enable_force_difference: switch the parts.
            Without ZMP feedback p_d = p_ref (still clipped and distributed).
    """

    zmp_lag: float
    poles: tuple = (-13.0, -4.0, None)
    gains: tuple | None = None
    ankle_damping: tuple = (100.0, 100.0)
    ankle_time_constant: float = 1.5
    ankle_limit: float = math.radians(10.0)
    force_difference_damping: float = 3500.0
    force_difference_time_constant: float = 1.5
    force_difference_limit: float = 0.05
    contact_threshold: float = 25.0
    zmp_margin: float = 0.005
    sole_length: float = 0.2172
    sole_width: float = 0.138
    enable_zmp_feedback: bool = True
    enable_ankle_damping: bool = True
    enable_force_difference: bool = True

    def __post_init__(self) -> None:
        _in_range("zmp_lag", self.zmp_lag, 0.0, 0.5, lo_open=True)
        if len(tuple(self.poles)) != 3:
            raise ValueError(f"StabilizerConfig.poles must hold 3 values (None = -omega), got {self.poles!r}")
        for i, p in enumerate(self.poles):
            if p is not None and not (math.isfinite(float(p)) and -1e3 <= float(p) < 0.0):
                raise ValueError(f"StabilizerConfig.poles[{i}] must be in [-1000, 0) 1/s or None, got {p!r}")
        if self.gains is not None:
            g = tuple(self.gains)
            if len(g) != 3 or not all(math.isfinite(float(k)) and abs(float(k)) <= 100 for k in g):
                raise ValueError(f"StabilizerConfig.gains must be 3 finite numbers in [-100, 100], got {self.gains!r}")
        if len(tuple(self.ankle_damping)) != 2:
            raise ValueError(f"StabilizerConfig.ankle_damping must be (roll, pitch), got {self.ankle_damping!r}")
        for i, d in enumerate(self.ankle_damping):
            _in_range(f"ankle_damping[{i}]", d, 1.0, 1e5)
        _in_range("ankle_time_constant", self.ankle_time_constant, 0.01, 100.0)
        _in_range("ankle_limit", self.ankle_limit, 0.0, 0.5, lo_open=True)
        _in_range("force_difference_damping", self.force_difference_damping, 10.0, 1e7)
        _in_range("force_difference_time_constant", self.force_difference_time_constant, 0.01, 100.0)
        _in_range("force_difference_limit", self.force_difference_limit, 0.0, 0.1, lo_open=True)
        _in_range("contact_threshold", self.contact_threshold, 0.0, 1000.0)
        _in_range("zmp_margin", self.zmp_margin, 0.0, 0.0499)
        _in_range("sole_length", self.sole_length, 0.0, 1.0, lo_open=True)
        _in_range("sole_width", self.sole_width, 0.0, 1.0, lo_open=True)
        if 2 * self.zmp_margin >= min(self.sole_length, self.sole_width):
            raise ValueError(f"StabilizerConfig.zmp_margin must be < half the sole width "
                             f"({min(self.sole_length, self.sole_width) / 2} m), got {self.zmp_margin!r}")
        for n in ("enable_zmp_feedback", "enable_ankle_damping", "enable_force_difference"):
            if not isinstance(getattr(self, n), bool):
                raise ValueError(f"StabilizerConfig.{n} must be a bool, got {getattr(self, n)!r}")


class StabilizerInput(NamedTuple):
    """What :meth:`Stabilizer.update` reads in one tick (immutable; a named tuple: cheap on the 1 ms path).

    Attributes:
        c_ref, v_ref, p_ref: reference CoM, CoM velocity and ZMP [m, m/s, m] (x, y; a z component is
            ignored).
        c, v: estimated CoM and CoM velocity (x, y used).
        p_meas: measured ZMP (2,) or None (then the k3 term is dropped).
        support: 'both' | 'left' | 'right', the reference contact state.
        T_world_left, T_world_right: reference sole poses (4x4 arrays, or nested lists of python
            floats as :func:`zmpmpc.plants.hrp2.ik.foot_rows` builds them).
        wrench_left, wrench_right: (force (3,), torque (3,)) of the ground on the foot, sole frame,
            torque about the sole centre (``Hrp2Sim.ft``).
        support_polygon: optional CCW (n, 2) vertices or a ``ConvexPolygon`` to clip p_d to
            (default: the supporting sole rectangles shrunk by ``zmp_margin``).
    """

    c_ref: Any
    v_ref: Any
    p_ref: Any
    c: Any
    v: Any
    p_meas: Any
    support: str
    T_world_left: Any
    T_world_right: Any
    wrench_left: Any
    wrench_right: Any
    support_polygon: Any = None


@dataclass
class StabilizerOutput:
    """One stabiliser step.

    Attributes:
        p_demanded: (2,) p_d after the clipping to the support polygon [m].
        p_unclipped: (x, y) p_d before the clipping [m].
        T_world_left, T_world_right: corrected sole targets for the IK (4x4).
        alpha: share of the left foot in double support (1 = all on the left).
        f_desired_left, f_desired_right: distributed vertical forces [N].
        tau_desired_left, tau_desired_right: sole-frame (roll, pitch) torques [N m] (tuples: the
            log fields are plain floats, cheaper than arrays on the 1 ms path).
        rotation_left, rotation_right: ankle damping state d = (roll, pitch) [rad]; the sole
            target is rotated by -d.
        z_offset_left, z_offset_right: world z offsets of the sole targets [m] (-dz/2, +dz/2).
        controlled_left, controlled_right: the foot is in the reference support and loaded
            (f_z > contact_threshold): its damping (and the force difference) control ran.
    """

    p_demanded: np.ndarray
    p_unclipped: tuple
    T_world_left: np.ndarray
    T_world_right: np.ndarray
    alpha: float
    f_desired_left: float
    f_desired_right: float
    tau_desired_left: tuple
    tau_desired_right: tuple
    rotation_left: tuple
    rotation_right: tuple
    z_offset_left: float
    z_offset_right: float
    controlled_left: bool
    controlled_right: bool


def _rot_xy(a: float, b: float) -> list[list[float]]:
    """Rotation matrix (nested lists) by the rotation vector (a, b, 0) [rad] (Rodrigues)."""
    th = math.hypot(a, b)
    if th < 1e-15:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    kx, ky = a / th, b / th
    s, c = math.sin(th), math.cos(th)
    v = 1.0 - c
    return [[c + kx * kx * v, kx * ky * v, ky * s],
            [kx * ky * v, c + ky * ky * v, -kx * s],
            [-ky * s, kx * s, c]]


def _corrected(T: list, d0: float, d1: float, dz: float) -> np.ndarray:
    """T Rot(-d0 e_x - d1 e_y) with the translation moved by dz in z (4x4 from nested lists)."""
    (q00, q01, q02), (q10, q11, q12), (q20, q21, q22) = _rot_xy(-d0, -d1)
    (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3) = T[0], T[1], T[2]
    return np.array([
        [a0 * q00 + a1 * q10 + a2 * q20, a0 * q01 + a1 * q11 + a2 * q21, a0 * q02 + a1 * q12 + a2 * q22, a3 + 0.0],
        [b0 * q00 + b1 * q10 + b2 * q20, b0 * q01 + b1 * q11 + b2 * q21, b0 * q02 + b1 * q12 + b2 * q22, b3 + 0.0],
        [c0 * q00 + c1 * q10 + c2 * q20, c0 * q01 + c1 * q11 + c2 * q21, c0 * q02 + c1 * q12 + c2 * q22, c3 + dz],
        [0.0, 0.0, 0.0, 1.0]])


class Stabilizer:
    """Kajita 2010 stabiliser (module docstring): ZMP feedback, distribution, ankle damping, force
    difference control.

    Args:
        config: :class:`StabilizerConfig`.
        omega: LIPM natural frequency sqrt(g / h) [1/s].
        mass: total mass m [kg] (the distributed vertical force is m g).
        dt: control period [s].
    """

    def __init__(self, config: StabilizerConfig, omega: float, mass: float, dt: float = 0.001) -> None:
        if not isinstance(config, StabilizerConfig):
            raise ValueError(f"config must be a StabilizerConfig, got {type(config).__name__}")
        if not (math.isfinite(omega) and 0.5 <= omega <= 20.0):
            raise ValueError(f"omega must be in [0.5, 20] 1/s, got {omega!r}")
        if not (math.isfinite(mass) and 1.0 <= mass <= 1000.0):
            raise ValueError(f"mass must be in [1, 1000] kg, got {mass!r}")
        if not (math.isfinite(dt) and 1e-4 <= dt <= 0.02):
            raise ValueError(f"dt must be in [1e-4, 0.02] s, got {dt!r}")
        self.config = config
        self.omega = float(omega)
        self.mass = float(mass)
        self.dt = float(dt)
        self.gains: tuple[float, float, float]
        if config.gains is not None:
            k1, k2, k3 = (float(k) for k in config.gains)
            self.gains = (k1, k2, k3)
        else:
            poles = tuple(-self.omega if p is None else float(p) for p in config.poles)
            self.gains = feedback_gains(self.omega, config.zmp_lag, poles)
        self._poly_cache: dict = {}
        self._D = (float(config.ankle_damping[0]), float(config.ankle_damping[1]))
        self.reset()

    @property
    def dcm_gain(self) -> float:
        """K = -k1 of the DCM form p_d = p_ref + K (xi - xi_ref) + k3 (p_ref - p) (exact when
        k1 = omega k2, i.e. a pole at -omega)."""
        return -self.gains[0]

    @property
    def effective_dcm_gain(self) -> float:
        """K_eff = -k1 / (1 + k3): the DCM gain of the ZMP once it has settled on p_d (p = p_d
        solves (1 + k3)(p - p_ref) = K (xi - xi_ref)). With the poles (-13, -4, -omega) it is
        1 + a0 / (omega^2 a2) for every T_p (a2, a0 the coefficients of the pole polynomial):
        1.73 for this model, > 1, so the ZMP goes beyond the DCM error, to the falling side."""
        return -self.gains[0] / (1.0 + self.gains[2])

    def reset(self) -> None:
        """Zero the ankle rotations and the force-difference offset."""
        self._d = {"left": [0.0, 0.0], "right": [0.0, 0.0]}
        self._dz = 0.0

    # --------------------------------------------------------------------------- polygon
    def _polygon(self, support: str, Tl: list, Tr: list):
        """The default support polygon (cached: the reference soles rarely move)."""
        from zmpmpc.control.support import ConvexPolygon, sole_corners

        feet = {"left": Tl, "right": Tr}
        names = ("left", "right") if support == "both" else (support,)
        key = (support,) + tuple(v for n in names for v in (feet[n][0][3], feet[n][1][3], feet[n][1][0], feet[n][0][0]))
        poly = self._poly_cache.get(key)
        if poly is None:
            c = self.config
            corners = [sole_corners((feet[n][0][3], feet[n][1][3], math.atan2(feet[n][1][0], feet[n][0][0])),
                                    c.sole_length, c.sole_width, c.zmp_margin) for n in names]
            poly = ConvexPolygon(np.vstack(corners))
            if len(self._poly_cache) > 64:
                self._poly_cache.clear()
            self._poly_cache[key] = poly
        return poly

    # --------------------------------------------------------------------------- update
    def update(self, inp: StabilizerInput | None = None, /, **keywords: Any) -> StabilizerOutput:
        """One control step (module docstring, parts 1-4) on ``inp`` (:class:`StabilizerInput`: the
        reference, the estimate and the measurements of this tick).

        The keyword form ``update(c_ref=..., ..., wrench_right=...)`` of 0.2 still works (it builds the
        :class:`StabilizerInput`) with a DeprecationWarning; it goes in 0.3.

        The arithmetic runs on python floats (inputs converted once): numpy's per-call overhead
        on 2- and 3-vectors would dominate this 1 ms path.
        """
        if inp is None:
            import warnings

            warnings.warn("Stabilizer.update(c_ref=..., ...) is now Stabilizer.update(StabilizerInput(...)); "
                          "the keyword form goes in 0.3", DeprecationWarning, stacklevel=2)
            inp = StabilizerInput(**keywords)
        elif keywords:
            raise ValueError(f"Stabilizer.update takes a StabilizerInput or keywords, not both, got {sorted(keywords)}")
        support = inp.support
        if support not in ("both", "left", "right"):
            raise ValueError(f"support must be 'both', 'left' or 'right', got {support!r}")
        Tl, Tr = _rows4(inp.T_world_left), _rows4(inp.T_world_right)
        if Tl is None or Tr is None:
            Tl_a = np.asarray(inp.T_world_left, dtype=float)
            Tr_a = np.asarray(inp.T_world_right, dtype=float)
            if Tl_a.shape != (4, 4) or Tr_a.shape != (4, 4):
                raise ValueError(f"T_world_left / T_world_right must be 4x4, got {Tl_a.shape} / {Tr_a.shape}")
            Tl, Tr = Tl_a.tolist(), Tr_a.tolist()
        pdx, pdy = self._demand(inp)
        px, py = self._clip_polygon(inp.support_polygon, support, Tl, Tr).project(pdx, pdy)
        alpha, fl, fr, tau_d = self._distribute(support, Tl, Tr, px, py)
        ctrl, fz_meas = self._ankle_damping(support, tau_d, inp.wrench_left, inp.wrench_right)
        self._force_difference(support, ctrl, fl - fr, fz_meas[0] - fz_meas[1])
        # -- corrected sole targets -----------------------------------------------------------------
        zl_, zr_ = -0.5 * self._dz, 0.5 * self._dz
        (dl0, dl1), (dr0, dr1) = self._d["left"], self._d["right"]
        return StabilizerOutput(
            p_demanded=np.array([px, py]), p_unclipped=(pdx, pdy), T_world_left=_corrected(Tl, dl0, dl1, zl_),
            T_world_right=_corrected(Tr, dr0, dr1, zr_), alpha=alpha, f_desired_left=fl, f_desired_right=fr,
            tau_desired_left=tau_d[0], tau_desired_right=tau_d[1],
            rotation_left=(dl0, dl1), rotation_right=(dr0, dr1),
            z_offset_left=zl_, z_offset_right=zr_,
            controlled_left=ctrl[0], controlled_right=ctrl[1])

    def _demand(self, inp: StabilizerInput) -> tuple[float, float]:
        """Part 1, Kajita 2010 Eq. (26) per horizontal axis (:func:`~zmpmpc.zmp_feedback.zmp_demand`):
        p_d = p_ref + k1 (c_ref - c) + k2 (v_ref - v) + k3 (p_ref - p) (the k3 term dropped without a
        measured ZMP); p_d = p_ref with the feedback switched off."""
        prx, pry = _xy(inp.p_ref)
        if self.config.enable_zmp_feedback:
            crx, cry = _xy(inp.c_ref)
            vrx, vry = _xy(inp.v_ref)
            cx, cy = _xy(inp.c)
            vx, vy = _xy(inp.v)
            pmx, pmy = _xy(inp.p_meas) if inp.p_meas is not None else (None, None)
            pdx = zmp_demand(prx, crx, vrx, cx, vx, self.gains, pmx)
            pdy = zmp_demand(pry, cry, vry, cy, vy, self.gains, pmy)
        else:
            pdx, pdy = prx, pry
        if not (math.isfinite(pdx) and math.isfinite(pdy)):
            raise ValueError("stabiliser inputs must be finite (p_d is not)")
        return pdx, pdy

    def _clip_polygon(self, given: Any, support: str, Tl: list, Tr: list) -> Any:
        """The polygon p_d is clipped to: ``given`` (a ``ConvexPolygon`` or CCW (n, 2) vertices), or the
        supporting sole rectangles shrunk by ``zmp_margin``."""
        if given is None:
            return self._polygon(support, Tl, Tr)
        if hasattr(given, "project"):
            return given
        from zmpmpc.control.support import ConvexPolygon

        return ConvexPolygon(finite_array("support_polygon", given, (None, 2)))

    def _distribute(self, support: str, Tl: list, Tr: list, px: float,
                    py: float) -> tuple[float, float, float, tuple[tuple[float, float], tuple[float, float]]]:
        """Part 2 (Kajita 2010 Sec. III-C, hrpsys ``ZMPDistributor``): alpha, the vertical forces
        f_L = alpha m g, f_R = (1 - alpha) m g, and the sole-frame (roll, pitch) torques (left, right)
        tau_f = R_f^T w_f tau_0, tau_0 = -sum_i (p_i - p_d) x f_i, w_L = alpha, w_R = 1 - alpha."""
        mg = self.mass * G
        plx, ply, rx, ry = Tl[0][3], Tl[1][3], Tr[0][3], Tr[1][3]
        if support == "both":
            ex, ey = plx - rx, ply - ry
            L2 = ex * ex + ey * ey
            a = 0.5 if L2 < 1e-12 else ((px - rx) * ex + (py - ry) * ey) / L2
            alpha = min(1.0, max(0.0, a))
        else:
            alpha = 1.0 if support == "left" else 0.0
        fl, fr = alpha * mg, (1.0 - alpha) * mg
        # tau_0 = -sum (p_i - p_d) x f_i,  (r x (0, 0, F)) = (r_y F, -r_x F)
        t0x = (py - ply) * fl + (py - ry) * fr
        t0y = -(px - plx) * fl - (px - rx) * fr
        txl, tyl = alpha * t0x, alpha * t0y  # world; sole frame = R^T (tx, ty, 0)
        txr, tyr = (1.0 - alpha) * t0x, (1.0 - alpha) * t0y
        return alpha, fl, fr, ((Tl[0][0] * txl + Tl[1][0] * tyl, Tl[0][1] * txl + Tl[1][1] * tyl),
                               (Tr[0][0] * txr + Tr[1][0] * tyr, Tr[0][1] * txr + Tr[1][1] * tyr))

    def _ankle_damping(self, support: str, tau_d: tuple, wrench_left: Any,
                       wrench_right: Any) -> tuple[tuple[bool, bool], tuple[float, float]]:
        """Part 3, Kajita 2010 Eqs. (16)-(17) per foot: d' = (tau_d - tau) / D - d / T for a foot in
        the reference support with f_z > ``contact_threshold`` (else d' = -d / T), |d| <= ankle_limit
        (explicit Euler over dt). Returns (controlled, measured f_z), each (left, right)."""
        cfg, dt = self.config, self.dt
        Dr, Dp = self._D
        Ta, lim = cfg.ankle_time_constant, cfg.ankle_limit
        ctrl, fz_meas = [], []
        for k, wr, td in (("left", wrench_left, tau_d[0]), ("right", wrench_right, tau_d[1])):
            f, tq = wr
            fz = float(f[2])
            on = (support == "both" or support == k) and fz > cfg.contact_threshold
            d0, d1 = self._d[k]
            if cfg.enable_ankle_damping and on:
                d0 += dt * ((td[0] - float(tq[0])) / Dr - d0 / Ta)
                d1 += dt * ((td[1] - float(tq[1])) / Dp - d1 / Ta)
            else:
                d0 -= dt * d0 / Ta
                d1 -= dt * d1 / Ta
            self._d[k] = [min(lim, max(-lim, d0)), min(lim, max(-lim, d1))]
            ctrl.append(on)
            fz_meas.append(fz)
        return (ctrl[0], ctrl[1]), (fz_meas[0], fz_meas[1])

    def _force_difference(self, support: str, ctrl: tuple[bool, bool], df_d: float, df: float) -> None:
        """Part 4, Kajita 2010 Eq. (18), double support with both feet controlled:
        dz' = (df_d - df) / D_z - dz / T_z (else dz' = -dz / T_z), |dz| <= force_difference_limit,
        df_d = f_L,d - f_R,d, df = f_L - f_R measured."""
        cfg, dt = self.config, self.dt
        Tz, Dz, zl = cfg.force_difference_time_constant, cfg.force_difference_damping, cfg.force_difference_limit
        if cfg.enable_force_difference and support == "both" and ctrl[0] and ctrl[1]:
            dz = self._dz + dt * ((df_d - df) / Dz - self._dz / Tz)
        else:
            dz = self._dz - dt * self._dz / Tz
        self._dz = min(zl, max(-zl, dz))


def _rows4(T) -> list | None:
    """``T`` itself when it is a 4x4 nested list of python floats (``ik.foot_rows``: no conversion on
    the 1 ms path), else None (the caller converts it)."""
    if type(T) is list and len(T) == 4:
        r0, r1, r2, r3 = T
        if (type(r0) is list and type(r1) is list and type(r2) is list and type(r3) is list
                and len(r0) == 4 and len(r1) == 4 and len(r2) == 4 and len(r3) == 4):
            for r in T:
                a, b, c, d = r
                if not (type(a) is float and type(b) is float and type(c) is float and type(d) is float):
                    return None
            return T
    return None


def _xy(a) -> tuple[float, float]:
    """The x, y components of a 2- or 3-vector as python floats."""
    return float(a[0]), float(a[1])
