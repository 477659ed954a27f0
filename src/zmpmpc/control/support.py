"""Support polygons of the cart-table plant and the projection that saturates the ZMP.

The ZMP of a real robot cannot leave the support polygon: the stance sole in single
support, the convex hull of both soles in dual support (Section V-A, Eqs. 12-14 define
when each phase holds). The plant of :mod:`zmpmpc.plants.lipm.plant` saturates a demanded ZMP
at the boundary of this polygon with :func:`project_to_polygon`; that saturation is what
makes the robot fall.

All polygons are convex, counter-clockwise (CCW), given as ``(n, 2)`` vertex arrays in the
world frame (x forward, y left). Poses are ``(x, y, theta)``. The polygon, the hull and the
sole rectangle live in :mod:`zmpmpc.geometry` (one sign convention); this module builds the plant's
polygons from them.
"""

from __future__ import annotations

import numpy as np

from zmpmpc._validate import finite_array
from zmpmpc.geometry import ConvexPolygon, convex_hull, sole_corners

__all__ = ["ConvexPolygon", "convex_hull", "double_support_polygon", "project_to_polygon", "sole_corners",
           "stance_polygon"]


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
