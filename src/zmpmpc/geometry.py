"""Planar geometry of feet and support regions: one frame convention, one sign convention.

Frames. The world frame is x forward, y left, z up; a foot (or any planar frame) has the pose
``(x, y, theta)`` [m, m, rad] and the rotation R(theta) = [[cos, -sin], [sin, cos]] (the paper's
R_f^n, Eq. 12). A point p_w in the world has the local coordinates p_l = R^T (p_w - x_f) and back
p_w = x_f + R p_l; a free vector rotates only: v_w = R v_l.

Regions. A sole is the rectangle [-l/2, l/2] x [-w/2, w/2] of its foot frame (HRP-2: 0.2172 m x
0.138 m, PARAMETERS.md); the permissible region of Sec. VI (Fig. 10, grey) is the sole shrunk by a
margin (paper: 0.03 m) on every side. A support polygon is convex, its vertices counter-clockwise
(CCW).

Sign convention (the only one in the package): :meth:`ConvexPolygon.signed_distance` is
**positive outside** (the Euclidean distance to the polygon) and **negative inside** (minus the
depth: the distance to the nearest edge). What the robotics literature calls the stability margin
of a ZMP is its negation, :meth:`ConvexPolygon.margin` (positive inside).

Every function here is pure numpy and works on the 1 ms path: scalar points use Python floats.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Sequence, Union

import numpy as np

from zmpmpc._validate import finite_array, positive

PoseLike = Union[Sequence[float], np.ndarray, "Pose2"]
"""A planar pose (x, y, theta) [m, m, rad]: a tuple, a list, an array (3,), or a :class:`Pose2`."""


def rotation(theta: float | np.ndarray) -> np.ndarray:
    """R(theta) = [[cos, -sin], [sin, cos]] (the paper's R_f^n); for an array of angles, (k, 2, 2)."""
    if np.ndim(theta) == 0:
        c, s = math.cos(float(theta)), math.sin(float(theta))
        return np.array([[c, -s], [s, c]])
    ca, sa = np.cos(theta), np.sin(theta)
    return np.stack([np.stack([ca, -sa], -1), np.stack([sa, ca], -1)], -2)


def to_local(pose: PoseLike, p_world: np.ndarray | Sequence[float]) -> np.ndarray:
    """p_l = R^T (p_w - x_f): world point(s) (2,) or (k, 2) in the frame of ``pose``.

    ``pose`` may also be (k, 3), one pose per row of ``p_world`` (k, 2) (each sample in its stance frame).
    """
    if isinstance(pose, np.ndarray) and pose.ndim == 2:
        ca, sa = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        d = np.asarray(p_world, dtype=float) - pose[:, :2]
        return np.column_stack([ca * d[:, 0] + sa * d[:, 1], -sa * d[:, 0] + ca * d[:, 1]])
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    c, s = math.cos(th), math.sin(th)
    p = np.asarray(p_world, dtype=float)
    if p.ndim == 1:
        dx, dy = p[0] - x, p[1] - y
        return np.array([c * dx + s * dy, -s * dx + c * dy])
    d = p - np.array([x, y])
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=-1)


def to_world(pose: PoseLike, p_local: np.ndarray | Sequence[float]) -> np.ndarray:
    """p_w = x_f + R p_l: local point(s) (2,) or (k, 2) of ``pose`` in the world frame.

    ``pose`` may also be (k, 3), one pose per row of ``p_local`` (k, 2) (a plan's anchors).
    """
    if isinstance(pose, np.ndarray) and pose.ndim == 2:
        ca, sa = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        q = np.asarray(p_local, dtype=float)
        return pose[:, :2] + np.column_stack([ca * q[:, 0] - sa * q[:, 1], sa * q[:, 0] + ca * q[:, 1]])
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    c, s = math.cos(th), math.sin(th)
    p = np.asarray(p_local, dtype=float)
    if p.ndim == 1:
        return np.array([x + (c * p[0] - s * p[1]), y + (s * p[0] + c * p[1])])
    return np.stack([x + (c * p[:, 0] - s * p[:, 1]), y + (s * p[:, 0] + c * p[:, 1])], axis=-1)


def vector_to_local(theta: float, v_world: np.ndarray | Sequence[float]) -> np.ndarray:
    """v_l = R(theta)^T v_w for a free vector (2,) (no translation)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * v_world[0] + s * v_world[1], -s * v_world[0] + c * v_world[1]])


def vector_to_world(theta: float, v_local: np.ndarray | Sequence[float]) -> np.ndarray:
    """v_w = R(theta) v_l for a free vector (2,) (no translation)."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c * v_local[0] - s * v_local[1], s * v_local[0] + c * v_local[1]])


@dataclass(frozen=True)
class Pose2:
    """A planar pose (x, y, theta) in SE(2): a foot, a stance frame, the body.

    ``Pose2.of(p)`` accepts any :data:`PoseLike`; the methods are :func:`to_local` /
    :func:`to_world` bound to this pose.
    """

    x: float
    y: float
    theta: float

    @classmethod
    def of(cls, pose: PoseLike) -> "Pose2":
        """The pose of a (3,) sequence or array (finite), or ``pose`` itself."""
        if isinstance(pose, Pose2):
            return pose
        a = finite_array("pose", pose, (3,))
        return cls(float(a[0]), float(a[1]), float(a[2]))

    def __getitem__(self, i: int) -> float:
        return (self.x, self.y, self.theta)[i]

    def __len__(self) -> int:
        return 3

    def as_array(self) -> np.ndarray:
        """(3,) array [x, y, theta]."""
        return np.array([self.x, self.y, self.theta])

    @property
    def xy(self) -> np.ndarray:
        """The origin x_f (2,) in the world frame."""
        return np.array([self.x, self.y])

    @property
    def R(self) -> np.ndarray:
        """R(theta) (2, 2)."""
        return rotation(self.theta)

    def to_local(self, p_world: np.ndarray | Sequence[float]) -> np.ndarray:
        """R^T (p_w - x_f), for (2,) or (k, 2)."""
        return to_local(self, p_world)

    def to_world(self, p_local: np.ndarray | Sequence[float]) -> np.ndarray:
        """x_f + R p_l, for (2,) or (k, 2)."""
        return to_world(self, p_local)

    def vector_to_local(self, v_world: np.ndarray | Sequence[float]) -> np.ndarray:
        """R^T v_w (a free vector)."""
        return vector_to_local(self.theta, v_world)

    def vector_to_world(self, v_local: np.ndarray | Sequence[float]) -> np.ndarray:
        """R v_l (a free vector)."""
        return vector_to_world(self.theta, v_local)


@dataclass(frozen=True)
class Sole:
    """Rectangular sole centred under the ankle (HRP-2: 0.2172 m x 0.138 m, PARAMETERS.md).

    In its foot frame it is [-length/2, length/2] x [-width/2, width/2]; ``margin`` arguments
    shrink every side inwards (the permissible region of Sec. VI uses 0.03 m).
    """

    length: float = 0.2172
    width: float = 0.138

    def __post_init__(self) -> None:
        positive("Sole.length", self.length)
        positive("Sole.width", self.width)

    def half_extents(self, margin: float = 0.0) -> np.ndarray:
        """(a, b): half length and half width of the sole shrunk by ``margin`` on every side."""
        a, b = self.length / 2.0 - margin, self.width / 2.0 - margin
        if a < 0.0 or b < 0.0:
            raise ValueError(f"margin must be in [0, {min(self.length, self.width) / 2}], got {margin}")
        return np.array([a, b])

    def shrunk(self, margin: float) -> "Sole":
        """The sole shrunk by ``margin`` on every side (the permissible region as a sole of its own)."""
        a, b = self.half_extents(margin)
        if a <= 0.0 or b <= 0.0:
            raise ValueError(f"margin must be < {min(self.length, self.width) / 2}, got {margin}")
        return Sole(2.0 * float(a), 2.0 * float(b))

    def contains(self, p_local: np.ndarray | Sequence[float], margin: float = 0.0, tol: float = 1e-12) -> bool:
        """|x_l| <= l/2 - margin and |y_l| <= w/2 - margin (within ``tol``), ``p_local`` in the foot frame."""
        a, b = self.length / 2.0 - margin, self.width / 2.0 - margin
        if a < 0.0 or b < 0.0:
            raise ValueError(f"margin must be in [0, {min(self.length, self.width) / 2}], got {margin}")
        return abs(float(p_local[0])) <= a + tol and abs(float(p_local[1])) <= b + tol

    def contains_world(self, pose: PoseLike, p_world: np.ndarray | Sequence[float], margin: float = 0.0,
                       tol: float = 1e-12) -> bool:
        """:meth:`contains` for a world point and the foot at ``pose`` (the analytic flow's test 1):
        ``contains(to_local(pose, p_world), margin, tol)`` with the same operations on Python floats (it runs
        in every 20 ms cycle of the analytic and QP adjusters)."""
        x, y, th = pose.tolist() if type(pose) is np.ndarray else (float(pose[0]), float(pose[1]), float(pose[2]))
        px, py = p_world.tolist() if type(p_world) is np.ndarray else (float(p_world[0]), float(p_world[1]))
        a, b = self.length / 2.0 - margin, self.width / 2.0 - margin
        if a < 0.0 or b < 0.0:
            raise ValueError(f"margin must be in [0, {min(self.length, self.width) / 2}], got {margin}")
        c, s = math.cos(th), math.sin(th)
        dx, dy = px - x, py - y
        return abs(c * dx + s * dy) <= a + tol and abs(-s * dx + c * dy) <= b + tol

    def clamp(self, p_local: np.ndarray | Sequence[float], margin: float = 0.0) -> np.ndarray:
        """The point of the shrunk sole nearest to ``p_local`` (per axis; foot frame)."""
        a, b = self.half_extents(margin)
        return np.array([min(max(float(p_local[0]), -a), a), min(max(float(p_local[1]), -b), b)])

    def corners(self, margin: float = 0.0) -> np.ndarray:
        """(4, 2) corners in the foot frame, CCW, of the sole shrunk by ``margin``."""
        a, b = self.half_extents(margin)
        return np.array([[a, b], [-a, b], [-a, -b], [a, -b]])

    def corners_world(self, pose: PoseLike, margin: float = 0.0) -> np.ndarray:
        """(4, 2) corners in the world frame, CCW, of the foot at ``pose``."""
        return sole_corners(pose, self.length, self.width, margin)

    def polygon(self, pose: PoseLike, margin: float = 0.0) -> "ConvexPolygon":
        """The sole of the foot at ``pose`` as a world-frame :class:`ConvexPolygon`."""
        return ConvexPolygon(self.corners_world(pose, margin))


def sole_corners(pose: PoseLike, length: float, width: float, margin: float = 0.0) -> np.ndarray:
    """Corners (4, 2), CCW, world frame, of a ``length`` x ``width`` rectangle at ``pose`` shrunk by ``margin``.

    Raises ValueError when a size is not positive or the margin leaves no rectangle.
    """
    pose = finite_array("pose", pose, (3,))
    length = positive("length", length)
    width = positive("width", width)
    hx = length / 2.0 - margin
    hy = width / 2.0 - margin
    if hx <= 0.0 or hy <= 0.0:
        raise ValueError(
            f"margin must be < half the sole size ({min(length, width) / 2.0:.4f} m), got {margin!r}"
        )
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    return pose[:2] + local @ rotation(float(pose[2])).T


def convex_hull(points: Iterable[Sequence[float]] | np.ndarray, decimals: int | None = None) -> np.ndarray:
    """Convex hull (CCW, no repeated closing vertex, collinear points dropped) of 2-D points.

    Andrew's monotone chain. ``decimals`` rounds the points first (contact points from a
    simulator come with 1e-12 jitter; the sim uses 9), else only exact duplicates merge.
    One or two distinct points return themselves (a point, a segment).
    """
    pts = finite_array("points", points, (None, 2))
    if decimals is not None:
        pts = np.round(pts, decimals)
    if len(pts) == 0:
        raise ValueError("points must contain at least one point")
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    uniq: list[tuple[float, float]] = []
    for p in map(tuple, pts[order]):
        if not uniq or p != uniq[-1]:
            uniq.append(p)
    return np.array(_monotone_chain(uniq), dtype=float)


def _monotone_chain(uniq: list) -> list:
    """Andrew's monotone chain on distinct points sorted by (x, y): the CCW hull vertices (the
    points themselves for one or two)."""
    if len(uniq) <= 2:
        return list(uniq)

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in uniq:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(uniq):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def convex_hull_list(points: list) -> list[tuple[float, float]]:
    """:func:`convex_hull` (without ``decimals``) of finite points given as (x, y) python floats, as a
    list of tuples: the same vertices (sorting tuples orders them as ``lexsort`` does, both stable),
    without numpy (a few contact points every 10 ms)."""
    uniq: list[tuple[float, float]] = []
    for p in sorted(map(tuple, points)):
        if not uniq or p != uniq[-1]:
            uniq.append(p)
    if not uniq:
        raise ValueError("points must contain at least one point")
    return _monotone_chain(uniq)


def _project_segment(p: tuple[float, float], a, b) -> tuple[float, float, float]:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0.0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / L2))
    qx, qy = ax + t * dx, ay + t * dy
    return qx, qy, (p[0] - qx) ** 2 + (p[1] - qy) ** 2


def _set_derived(poly: "ConvexPolygon", v: list) -> None:
    """The derived fields of a polygon of hull vertices ``v``: the half-planes n . p <= d with outward unit normals
    (``_halfplanes``) and the vertices (``_verts``), as python floats for the 1 ms loop."""
    hp = []
    if len(v) >= 3:
        for i in range(len(v)):
            a, b = v[i], v[(i + 1) % len(v)]
            ex, ey = b[0] - a[0], b[1] - a[1]
            L = math.hypot(ex, ey)
            nx, ny = ey / L, -ex / L
            hp.append((nx, ny, nx * a[0] + ny * a[1]))
    object.__setattr__(poly, "_halfplanes", tuple(hp))
    object.__setattr__(poly, "_verts", tuple((float(a), float(b)) for a, b in v))


@dataclass(frozen=True)
class ConvexPolygon:
    """A convex polygon with containment, signed distance (> 0 outside) and projection.

    Attributes:
        vertices: (n, 2) vertices (n >= 1; 1 = a point, 2 = a segment); three or more are
            replaced by their convex hull, CCW; a read-only copy (a polygon is immutable and may be shared).
    """

    vertices: np.ndarray
    _halfplanes: tuple[tuple[float, float, float], ...] = field(init=False, repr=False, compare=False)
    _verts: tuple[tuple[float, float], ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        v = finite_array("vertices", self.vertices, (None, 2))
        if len(v) == 0:
            raise ValueError("vertices must hold at least one vertex")
        if len(v) >= 3:
            v = convex_hull(v)
        v = np.array(v, dtype=float)  # own read-only copy: polygons are shared (online.controller caches them)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)
        _set_derived(self, v.tolist())

    @classmethod
    def from_points_list(cls, points: list) -> "ConvexPolygon":
        """``ConvexPolygon(np.array(points))`` for finite (x, y) python floats (three or more
        distinct points; :func:`convex_hull_list`, the same vertices and half-planes)."""
        v = convex_hull_list(points) if len(points) >= 3 else [tuple(p) for p in points]
        poly = cls.__new__(cls)
        verts = np.array(v, dtype=float).reshape(-1, 2)
        verts.setflags(write=False)
        object.__setattr__(poly, "vertices", verts)
        _set_derived(poly, v)
        return poly

    @property
    def halfplanes(self) -> tuple[tuple[float, float, float], ...]:
        """The half-planes n . p <= d (outward unit normal n, offset d) of a polygon with area, as float
        triples (CCW edge order; none for a point or a segment)."""
        return self._halfplanes

    @property
    def vertex_list(self) -> tuple[tuple[float, float], ...]:
        """The vertices as (x, y) float pairs (the values of :attr:`vertices`)."""
        return self._verts

    @property
    def has_area(self) -> bool:

        """True for three or more hull vertices (a point or a segment has no inside)."""
        return bool(self._halfplanes)

    def contains(self, x: float, y: float, tol: float = 1e-12) -> bool:
        """True if (x, y) lies inside or on the boundary (within ``tol``)."""
        if not self._halfplanes:
            return self.distance(x, y) <= tol
        for nx, ny, d in self._halfplanes:
            if nx * x + ny * y - d > tol:
                return False
        return True

    def project(self, x: float, y: float) -> tuple[float, float]:
        """Nearest point of the polygon to (x, y) (the point itself if inside)."""
        if self._halfplanes and self.contains(x, y):
            return x, y
        V = self._verts
        if len(V) == 1:
            return V[0]
        best = (V[0][0], V[0][1], math.inf)
        n = len(V)
        for i in (range(n) if n >= 3 else range(1)):
            qx, qy, d2 = _project_segment((x, y), V[i], V[(i + 1) % n])
            if d2 < best[2]:
                best = (qx, qy, d2)
        return best[0], best[1]

    def distance(self, x: float, y: float) -> float:
        """Euclidean distance from (x, y) to the polygon (0 inside)."""
        qx, qy = self.project(x, y) if (len(self._verts) < 3 or not self.contains(x, y)) else (x, y)
        return math.hypot(x - qx, y - qy)

    def signed_distance(self, x: float, y: float) -> float:
        """Distance outside (> 0) or minus the depth inside (< 0; polygons with area; 0 on the edge)."""
        if self._halfplanes and self.contains(x, y):
            return max(nx * x + ny * y - d for nx, ny, d in self._halfplanes)
        return self.distance(x, y)

    def margin(self, x: float, y: float) -> float:
        """The stability margin of a ZMP at (x, y): ``-signed_distance`` (> 0 inside)."""
        return -self.signed_distance(x, y)
