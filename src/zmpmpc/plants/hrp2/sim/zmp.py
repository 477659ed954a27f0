"""ZMP from 6-axis force/torque sensors and from contact forces.

One foot, sensor frame at the sole (d = 0), wrench (f, tau) exerted by the ground on the foot,
expressed in the sole frame (Kajita, Hirukawa, Harada, Yokoi, *Introduction to Humanoid
Robotics*, Springer 2014, Sec. 3.2.2, ZMP measurement with a 6-axis F/T sensor)::

    p_x = (-tau_y - f_x d) / f_z,    p_y = (tau_x - f_y d) / f_z,     here d = 0.

Several wrenches (both feet, or every contact point) in the world frame, the j-th acting at
point r_j with moment tau_j about r_j; the ZMP on the horizontal plane z = z0 is (same source,
the two-foot formula)::

    p_x = sum_j(-tau_jy - (r_jz - z0) f_jx + r_jx f_jz) / sum_j f_jz
    p_y = sum_j( tau_jx - (r_jz - z0) f_jy + r_jy f_jz) / sum_j f_jz

With both soles level at z0 this is the f_z-weighted mean of the per-foot ZMPs. This is the
paper's third ZMP signal, the "measured ZMP".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from zmpmpc import geometry

if TYPE_CHECKING:  # pragma: no cover
    from zmpmpc.plants.hrp2.sim.env import Hrp2Sim

#: Below this vertical force (N) a foot counts as unloaded and has no ZMP.
MIN_FZ = 5.0


def foot_zmp(force: ArrayLike, torque: ArrayLike, d: float = 0.0,
             min_fz: float = MIN_FZ) -> np.ndarray | None:
    """ZMP (x, y) in the sensor's sole frame from one F/T wrench; ``None`` if f_z < min_fz.

    ``d`` is the height of the sensor origin above the sole (0 here: the sensor frame is the
    sole frame)."""
    f = np.asarray(force, dtype=float)
    t = np.asarray(torque, dtype=float)
    if f.shape != (3,) or t.shape != (3,):
        raise ValueError("force and torque must be 3-vectors")
    if f[2] < min_fz:
        return None
    return np.array([(-t[1] - f[0] * d) / f[2], (t[0] - f[1] * d) / f[2]])


def zmp_from_wrenches(points: Iterable[ArrayLike], forces: Iterable[ArrayLike],
                      torques: Iterable[ArrayLike] | None = None, z0: float = 0.0,
                      min_fz: float = MIN_FZ) -> np.ndarray | None:
    """ZMP (x, y) on the plane z = z0 of wrenches (f_j, tau_j about r_j), world frame."""
    r = np.asarray(list(points), dtype=float).reshape(-1, 3)
    f = np.asarray(list(forces), dtype=float).reshape(-1, 3)
    t = np.zeros_like(f) if torques is None else np.asarray(list(torques), dtype=float).reshape(-1, 3)
    fz = f[:, 2].sum()
    if len(f) == 0 or fz < min_fz:
        return None
    h = r[:, 2] - z0
    px = np.sum(-t[:, 1] - h * f[:, 0] + r[:, 0] * f[:, 2]) / fz
    py = np.sum(t[:, 0] - h * f[:, 1] + r[:, 1] * f[:, 2]) / fz
    return np.array([px, py])


@dataclass(frozen=True)
class ZmpReading:
    """Measured ZMPs, world frame (x, y); a foot's entry is ``None`` when it is unloaded."""

    right: np.ndarray | None
    left: np.ndarray | None
    combined: np.ndarray | None
    fz_right: float
    fz_left: float
    z0: float


def _z0(sim: "Hrp2Sim", fz_r: float, fz_l: float) -> float:
    zr = sim.foot_pose("right")[0][2]
    zl = sim.foot_pose("left")[0][2]
    wr, wl = max(fz_r, 0.0), max(fz_l, 0.0)
    return float((wr * zr + wl * zl) / (wr + wl)) if wr + wl > 0 else float(min(zr, zl))


def measured_zmp(sim: "Hrp2Sim", z0: float | None = None, compensate_sole: bool = True) -> ZmpReading:
    """The measured ZMP from the two ankle F/T sensors: per foot (in world coordinates, on
    that sole's plane) and combined on the plane z0 (default: the f_z-weighted sole height).

    ``compensate_sole`` adds back the static weight of the sole plate below each sensor
    (m_s = 0.2 kg at c_s): f += m_s g e_z, tau += c_s x (m_s g e_z), the usual calibration of
    the mass below an F/T sensor; its inertial forces are not compensated."""
    pts, fs, ts, per = [], [], [], {}
    fz = {}
    for foot in ("right", "left"):
        f_s, t_s = sim.ft(foot)
        pos, rot = sim.ft_pose(foot)  # the wrench's frame (above the bush, if any)
        if compensate_sole:
            m_s, c_s = sim.sole_plate(foot)
            w = rot.T @ np.array([0.0, 0.0, m_s * 9.81])  # plate weight (reversed), sole frame
            f_s = f_s + w
            t_s = t_s + np.cross(c_s, w)
        p_local = foot_zmp(f_s, t_s)
        per[foot] = None if p_local is None else (pos + rot @ np.array([p_local[0], p_local[1], 0.0]))[:2]
        pts.append(pos)
        fs.append(rot @ f_s)
        ts.append(rot @ t_s)
        fz[foot] = float((rot @ f_s)[2])
    z = _z0(sim, fz["right"], fz["left"]) if z0 is None else z0
    comb = zmp_from_wrenches(pts, fs, ts, z0=z)
    return ZmpReading(per["right"], per["left"], comb, fz["right"], fz["left"], z)


def contact_zmp(sim: "Hrp2Sim", z0: float | None = None) -> ZmpReading:
    """The same quantities from MuJoCo's contact forces on the sole geoms (validation)."""
    pts: dict[str, list[np.ndarray]] = {"right": [], "left": []}
    fs: dict[str, list[np.ndarray]] = {"right": [], "left": []}
    for foot, pos, force in sim.sole_contacts():
        pts[foot].append(pos)
        fs[foot].append(force)
    per: dict[str, np.ndarray | None] = {}
    fz: dict[str, float] = {}
    for foot in ("right", "left"):
        fz[foot] = float(sum(f[2] for f in fs[foot])) if fs[foot] else 0.0
        zf = sim.foot_pose(foot)[0][2]
        per[foot] = zmp_from_wrenches(pts[foot], fs[foot], z0=zf) if fs[foot] else None
    z = _z0(sim, fz["right"], fz["left"]) if z0 is None else z0
    comb = zmp_from_wrenches(pts["right"] + pts["left"], fs["right"] + fs["left"], z0=z)
    return ZmpReading(per["right"], per["left"], comb, fz["right"], fz["left"], z)


def convex_hull(points: np.ndarray) -> np.ndarray:
    """CCW convex hull of contact points, rounded to 1e-9 m first (:func:`zmpmpc.geometry.convex_hull`)."""
    return geometry.convex_hull(np.asarray(points, dtype=float).reshape(-1, 2), decimals=9)


def polygon_margin(p: Sequence[float] | np.ndarray, hull: np.ndarray) -> float:
    """Stability margin (m) of p in the CCW convex polygon ``hull``: positive inside (the distance to
    the nearest edge), negative outside (minus the distance to the polygon); ``-inf`` when the
    hull has no area. :meth:`zmpmpc.geometry.ConvexPolygon.margin`, i.e. ``-signed_distance``."""
    h = np.asarray(hull, dtype=float)
    if len(h) < 3:
        return -math.inf
    return geometry.ConvexPolygon(h).margin(float(p[0]), float(p[1]))


def inside_polygon(p: Sequence[float] | np.ndarray, hull: np.ndarray, margin: float = 0.0) -> bool:
    """True when p is inside the CCW convex polygon ``hull`` by at least ``margin`` metres."""
    return polygon_margin(p, hull) >= margin


def support_margin(sim: "Hrp2Sim", p: Sequence[float] | np.ndarray, min_force: float = 1.0) -> float:
    """``polygon_margin(p, support_polygon(sim, min_force))`` when that hull has three or more vertices,
    NaN otherwise: the same rounding (1e-9 m), hulls and half-planes in python floats (the walk logs it
    every 10 ms; :func:`zmpmpc.geometry.convex_hull_list`)."""
    pts = sim.sole_contact_points(min_force)
    if not pts:
        return math.nan
    a = np.array(pts)
    if not np.isfinite(a).all():
        h = support_polygon(sim, min_force)  # raises, naming the bad value
        return polygon_margin(p, h) if len(h) >= 3 else math.nan
    poly = geometry.ConvexPolygon.from_points_list(np.round(a, 9).tolist())  # the hull, once
    if not poly.has_area:
        return math.nan
    return poly.margin(float(p[0]), float(p[1]))


def support_polygon(sim: "Hrp2Sim", min_force: float = 1.0) -> np.ndarray:
    """Convex hull (x, y) of the sole contact points carrying at least ``min_force`` N."""
    pts = sim.sole_contact_points(min_force)  # the sole_contacts() with force[2] >= min_force
    return convex_hull(np.array(pts)) if pts else np.zeros((0, 2))
