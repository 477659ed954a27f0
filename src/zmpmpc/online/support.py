"""Support polygons of the cart-table plant and the projection that saturates the ZMP.

The ZMP of a real robot cannot leave the support polygon: the stance sole in single
support, the convex hull of both soles in dual support (Section V-A, Eqs. 12-14 define
when each phase holds). The plant of :mod:`zmpmpc.online.plant` saturates a demanded ZMP
at the boundary of this polygon with :func:`project_to_polygon`; that saturation is what
makes the robot fall.

All polygons are convex, counter-clockwise (CCW), given as ``(n, 2)`` vertex arrays in the
world frame (x forward, y left). Poses are ``(x, y, theta)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from zmpmpc._validate import finite_array, positive


def sole_corners(pose, length: float, width: float, margin: float = 0.0) -> np.ndarray:
    """Corners (4, 2), CCW, of a sole rectangle centred at ``pose = (x, y, theta)``.

    Args:
        pose: foot pose in the world frame (x, y, theta) [m, m, rad].
        length, width: sole size along the foot's local x and y [m], > 0.
        margin: shrink every edge inwards by this distance [m] (the paper's permissible
            region uses 0.03 m, Section VI); must leave a non-empty rectangle.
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
    c, s = math.cos(pose[2]), math.sin(pose[2])
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    R = np.array([[c, -s], [s, c]])
    return pose[:2] + local @ R.T


def convex_hull(points) -> np.ndarray:
    """Convex hull (CCW, no repeated closing vertex) of a set of 2-D points (Andrew's monotone chain)."""
    pts = finite_array("points", points, (None, 2))
    if len(pts) == 0:
        raise ValueError("points must contain at least one point")
    order = np.lexsort((pts[:, 1], pts[:, 0]))
    P = [tuple(p) for p in pts[order]]
    # remove exact duplicates while keeping order
    uniq: list[tuple[float, float]] = []
    for p in P:
        if not uniq or p != uniq[-1]:
            uniq.append(p)
    if len(uniq) <= 2:
        return np.array(uniq, dtype=float)

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list[tuple[float, float]] = []
    for p in uniq:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 1e-15:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(uniq):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 1e-15:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1], dtype=float)


def _project_segment(p: tuple[float, float], a, b) -> tuple[float, float, float]:
    ax, ay = a
    dx, dy = b[0] - ax, b[1] - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0.0 else max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / L2))
    qx, qy = ax + t * dx, ay + t * dy
    return qx, qy, (p[0] - qx) ** 2 + (p[1] - qy) ** 2


@dataclass(frozen=True)
class ConvexPolygon:
    """A convex polygon with fast containment, signed distance and projection.

    Attributes:
        vertices: (n, 2) CCW vertices (n >= 1; 1 = point, 2 = segment).
    """

    vertices: np.ndarray

    def __post_init__(self) -> None:
        v = finite_array("vertices", self.vertices, (None, 2))
        if len(v) == 0:
            raise ValueError("vertices must hold at least one vertex")
        if len(v) >= 3:
            v = convex_hull(v)
        object.__setattr__(self, "vertices", v)
        # half-planes n . p <= d with outward unit normals, as python floats for the 1 ms loop
        hp = []
        if len(v) >= 3:
            for i in range(len(v)):
                a, b = v[i], v[(i + 1) % len(v)]
                ex, ey = b[0] - a[0], b[1] - a[1]
                L = math.hypot(ex, ey)
                nx, ny = ey / L, -ex / L
                hp.append((nx, ny, nx * a[0] + ny * a[1]))
        object.__setattr__(self, "_halfplanes", tuple(hp))
        object.__setattr__(self, "_verts", tuple((float(a), float(b)) for a, b in v))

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
        best = None
        n = len(V)
        edges = range(n) if n >= 3 else range(1)
        for i in edges:
            qx, qy, d2 = _project_segment((x, y), V[i], V[(i + 1) % n])
            if best is None or d2 < best[2]:
                best = (qx, qy, d2)
        return best[0], best[1]

    def distance(self, x: float, y: float) -> float:
        """Euclidean distance from (x, y) to the polygon (0 inside)."""
        qx, qy = self.project(x, y) if (len(self._verts) < 3 or not self.contains(x, y)) else (x, y)
        return math.hypot(x - qx, y - qy)

    def signed_distance(self, x: float, y: float) -> float:
        """Distance outside (> 0) or minus the depth inside (< 0; for polygons with area)."""
        if self._halfplanes and self.contains(x, y):
            return max(nx * x + ny * y - d for nx, ny, d in self._halfplanes)
        return self.distance(x, y)


def project_to_polygon(point, polygon: ConvexPolygon) -> np.ndarray:
    """Projection of a point (2,) onto a convex polygon: the saturation of a demanded ZMP."""
    p = finite_array("point", point, (2,))
    return np.array(polygon.project(float(p[0]), float(p[1])))


def stance_polygon(pose, length: float, width: float) -> ConvexPolygon:
    """Single-support polygon: the stance sole rectangle rotated by the foot yaw."""
    return ConvexPolygon(sole_corners(pose, length, width))


def double_support_polygon(pose_a, pose_b, length: float, width: float) -> ConvexPolygon:
    """Dual-support polygon: the convex hull of both sole rectangles."""
    return ConvexPolygon(
        np.vstack([sole_corners(pose_a, length, width), sole_corners(pose_b, length, width)])
    )


def to_local(pose, point) -> np.ndarray:
    """Express a world point (2,) in the frame of ``pose = (x, y, theta)``: R^T (p - x_f)."""
    pose = np.asarray(pose, dtype=float)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    d = np.asarray(point, dtype=float) - pose[:2]
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])


def to_world_vector(pose, vec) -> np.ndarray:
    """Rotate a local vector (2,) of ``pose`` into the world frame: R v."""
    pose = np.asarray(pose, dtype=float)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    v = np.asarray(vec, dtype=float)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])
