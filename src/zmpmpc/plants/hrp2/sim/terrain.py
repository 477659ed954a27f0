"""Terrain: flat ground, step edges of carpet tiles, and a Fig. 15-like complex layout.

The paper (Sec. VII) steps on edges of stacked carpet tiles: a 14 mm edge aligned with the
walking direction (A, walking sideways, Fig. 11), a 28 mm edge across it (B, stepping in
place with the edge under the sole, Fig. 13), and a complex terrain of tiles (C, Fig. 15).
Tiles are axis-aligned boxes resting on the floor (or on another tile, ``base``), added to the
model with :class:`mujoco.MjSpec`; their geoms use the floor's contact parameters. A sole that
lands partly on a tile touches only the tile's top, so the support polygon really shrinks
(MuJoCo's box-box collider).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

#: One carpet tile's thickness in the paper (14 mm; two stacked make 28 mm).
TILE = 0.014


@dataclass(frozen=True)
class Tile:
    """An axis-aligned box, x in [x0, x1], y in [y0, y1], z in [base, base + height]."""

    x0: float
    x1: float
    y0: float
    y1: float
    height: float = TILE
    base: float = 0.0

    def __post_init__(self) -> None:
        if not (self.x1 > self.x0 and self.y1 > self.y0):
            raise ValueError(f"Tile: need x1 > x0 and y1 > y0, got {self}")
        if not (0.0 < self.height <= 0.5):
            raise ValueError(f"Tile.height={self.height!r}: must be in (0, 0.5] m")
        if not (0.0 <= self.base <= 1.0):
            raise ValueError(f"Tile.base={self.base!r}: must be in [0, 1] m")

    @property
    def top(self) -> float:
        return self.base + self.height


@dataclass(frozen=True)
class Terrain:
    """A set of tiles on the flat floor (z = 0)."""

    name: str = "flat"
    tiles: tuple[Tile, ...] = field(default_factory=tuple)

    def height_under(self, x: float, y: float, half_x: float = 0.0, half_y: float = 0.0) -> float:
        """Highest surface touching the rectangle [x +- half_x] x [y +- half_y] (0 = floor)."""
        h = 0.0
        for t in self.tiles:
            if x + half_x > t.x0 and x - half_x < t.x1 and y + half_y > t.y0 and y - half_y < t.y1:
                h = max(h, t.top)
        return h

    def add_to(self, spec: Any) -> Any:
        """Add the tiles as box geoms to a :class:`mujoco.MjSpec` (contact like ``floor``)."""
        import mujoco

        floor = spec.geom("floor")
        for i, t in enumerate(self.tiles):
            g = spec.worldbody.add_geom()
            g.name = f"tile{i}"
            g.type = mujoco.mjtGeom.mjGEOM_BOX
            g.size = [(t.x1 - t.x0) / 2, (t.y1 - t.y0) / 2, t.height / 2]
            g.pos = [(t.x0 + t.x1) / 2, (t.y0 + t.y1) / 2, t.base + t.height / 2]
            g.rgba = [0.55, 0.33, 0.28, 1.0] if i % 2 == 0 else [0.45, 0.30, 0.30, 1.0]
            if floor is not None:
                g.contype, g.conaffinity, g.condim = floor.contype, floor.conaffinity, floor.condim
                g.solref, g.solimp, g.friction = floor.solref, floor.solimp, floor.friction
        return spec


def flat() -> Terrain:
    """The bare floor."""
    return Terrain("flat", ())


def step_edge(height: float = TILE, orientation: str = "along", edge: float = 0.0,
              raised: str = "+", extent: float = 1.0, length: float = 2.0,
              center: float = 0.0) -> Terrain:
    """One edge of height ``height`` (m).

    ``orientation="along"``: the edge line is parallel to the walking direction x, at
    y = ``edge``; ``"across"``: parallel to y, at x = ``edge``. ``raised`` ``"+"`` raises the side
    of larger coordinate, ``"-"`` the other. The raised region is ``extent`` deep and ``length``
    long (centred at ``center`` along the edge). Stacked tiles of 14 mm are used for heights
    above 14 mm, as in the paper's 28 mm edge.
    """
    if not (0.0 < height <= 0.3):
        raise ValueError(f"height={height!r}: must be in (0, 0.3] m")
    if orientation not in ("along", "across"):
        raise ValueError(f"orientation={orientation!r}: must be 'along' or 'across'")
    if raised not in ("+", "-"):
        raise ValueError(f"raised={raised!r}: must be '+' or '-'")
    if extent <= 0 or length <= 0:
        raise ValueError(f"extent={extent!r}, length={length!r}: must be > 0")
    lo, hi = (edge, edge + extent) if raised == "+" else (edge - extent, edge)
    n = max(1, int(math.ceil(height / TILE - 1e-9)))
    layer = height / n
    tiles = []
    for k in range(n):
        if orientation == "along":
            tiles.append(Tile(center - length / 2, center + length / 2, lo, hi, layer, k * layer))
        else:
            tiles.append(Tile(lo, hi, center - length / 2, center + length / 2, layer, k * layer))
    return Terrain(f"edge_{orientation}_{1000 * height:.0f}mm", tuple(tiles))


def complex_layout() -> Terrain:
    """A Fig. 15-like course of 0.5 m carpet tiles for forward walking along +x, feet at
    y = +/-0.095 m. The paper's text gives no dimensions of Fig. 15; this layout (ours) has
    edges along and across the walking direction, 14 mm and 28 mm (stacked), placed so that
    soles on the nominal path land partly on them."""
    T = TILE
    return Terrain("complex", (
        Tile(0.30, 0.80, 0.12, 0.62, T),  # 14 mm, edge along x under the left sole's outer part
        Tile(0.65, 1.15, -0.62, -0.07, T),  # 14 mm, edge along x under the right sole
        Tile(1.05, 1.55, -0.40, 0.40, T),  # 28 mm (stacked) across x: the first layer
        Tile(1.15, 1.65, -0.40, 0.40, T, T),  # second layer, its edge 0.10 m further on
        Tile(1.65, 2.15, -0.40, 0.08, T),  # down to 14 mm, edge along x near the left sole
    ))


# --------------------------------------------------------------------------- the robot experiments
# Layouts of the paper's HRP-2 experiments on the MuJoCo model (zmpmpc.studies.experiments,
# docs/experiments.md). The paper gives the edge heights (14 mm, 28 mm) but not where the edges
# are: the positions below are ours, chosen against the experiments' footstep plans (model stance
# width 0.19 m, sole 0.2172 m x 0.138 m) and a search over short runs (docs/experiments.md).

#: sideways walking (Fig. 11): y of the two edges, each under the middle of a left landing
FIG11_EDGES = (0.195, 0.395)
#: their height: the paper's 14 mm (one carpet tile; ``fig11_14mm`` is the same layout). It was
#: 10 mm while every online configuration fell at 14 mm; since the early-touchdown hold of the sole
#: target (``WalkConfig.ground_adaptation``) `all` and `qp` walk it and `shift` falls
#: (docs/experiments.md)
FIG11_HEIGHT = TILE
#: stepping in place (Fig. 13): x of the edge across the walking direction (under the middle of the
#: soles stepping in place at x = 0.4 m), and its raised side ('-': the heel side)
FIG13_EDGE, FIG13_RAISED = 0.4, "-"
#: its height: the paper's 28 mm (two stacked 14 mm tiles); ``fig13_28mm`` is the same platform (the outcomes
#: per configuration, and how the height was chosen, in docs/experiments.md)
FIG13_HEIGHT = 2 * TILE


def fig11_layout(height: float = FIG11_HEIGHT, name: str = "fig11") -> Terrain:
    """Fig. 11 (Sec. VII-A), our layout: two edges of ``height`` (default :data:`FIG11_HEIGHT`)
    aligned with the walking direction x for open/close sideways walking to the left (0.1 m per
    opening, left soles landing at y = 0.195, 0.295, 0.395 m, right soles at 0.005, 0.105, 0.205 m).
    A first tile from y = 0.195 m raises the outer half of the first left landing and 57 % of the
    last right landing; a second tile stacked on it from y = 0.395 m raises the outer half of the
    third left landing (a second edge of the same height)."""
    e1, e2 = FIG11_EDGES
    return Terrain(name, (
        Tile(-0.5, 0.5, e1, 0.9, height),
        Tile(-0.5, 0.5, e2, 0.9, height, height),
    ))


def fig13_layout(height: float = FIG13_HEIGHT, name: str = "fig13") -> Terrain:
    """Fig. 13 (Sec. VII-B), our layout: a platform of ``height`` (default :data:`FIG13_HEIGHT`;
    stacked 14 mm tiles above 14 mm) whose edge runs across the walking direction at
    x = :data:`FIG13_EDGE`. The robot starts on it, walks two forward steps of 0.2 m and steps in
    place at x = 0.4 m: the heel half of each sole on the platform, the toe half over the floor
    (the real support polygon is the heel half)."""
    e = FIG13_EDGE
    lo, hi = (e, e + 1.0) if FIG13_RAISED == "+" else (e - 1.0, e)
    n = max(1, int(math.ceil(height / TILE - 1e-9)))
    return Terrain(name, tuple(Tile(lo, hi, -0.6, 0.6, height / n, k * height / n) for k in range(n)))


#: complex terrain (Fig. 15): the height of each of its three tiles [m], the paper's 14 mm (one carpet
#: tile; the layout's history in docs/experiments.md, Fig. 15: the layout search)
FIG15_HEIGHT = TILE
#: y of the first edge (along x, under the left sole at x = 0.4 m, sole centre line y = 0.095 m):
#: 7.5 mm outward of the centre line, so the outer 45 % of the sole (0.0615 of 0.138 m) is raised
FIG15_E1 = 0.1025
#: the whole course is shifted by this much along x from the sole-centred positions [m]
FIG15_SHIFT = 0.01


def fig15_layout(height: float = FIG15_HEIGHT, name: str = "fig15") -> Terrain:
    """Fig. 15 (Sec. VII-C), our layout (the paper gives no dimensions): three tiles of ``height``
    (default :data:`FIG15_HEIGHT`, the paper's 14 mm) on the path of 8 forward steps of 0.2 m (feet at
    y = +-0.095 m; left soles at x = 0.4, 0.8, 1.2, 1.6 m, right soles at 0.2, 0.6, 1.0, 1.4, 1.6 m;
    sole 0.2172 m x 0.138 m):

    * E1, an edge along x at y = :data:`FIG15_E1` under the left sole at x = 0.4 m: its outer 45 %
      raised (the tile covers the sole's whole length);
    * E2, an edge across x at x = 1.01 m under the right sole at x = 1.0 m: its heel 55 % raised;
    * E3, an edge along x at the sole centre line under the left sole at x = 1.2 m: its inner half
      raised over 74 % of the sole's length (the tile spans x = 1.13-1.29 m).

    A searched layout (a course over which `shift` falls and `all` walks, kept as a named preset; the search,
    its 71 candidates and the neighbouring layouts' outcomes are in docs/experiments.md, Fig. 15: the layout
    search). The terrain table's `forward` family draws such courses from a distribution instead
    (:mod:`zmpmpc.studies.terrain_table`).
    """
    dx = FIG15_SHIFT
    return Terrain(name, (
        Tile(0.25 + dx, 0.55 + dx, FIG15_E1, 0.45, height),
        Tile(0.75 + dx, 1.00 + dx, -0.45, -0.02, height),
        Tile(1.12 + dx, 1.28 + dx, -0.02, 0.095, height),
    ))

PRESETS = {
    "flat": flat,
    # 14 mm edge along the walking direction under the left sole: the outer 60% is raised
    "edge14": lambda: step_edge(TILE, "along", edge=0.095 - 0.0138, raised="+"),
    # 28 mm edge across the walking direction under both soles: the heel 65% is raised
    "edge28": lambda: step_edge(2 * TILE, "across", edge=0.03, raised="-"),
    "complex": complex_layout,
    # the robot experiments (zmpmpc.studies.experiments): our layouts of Figs. 11, 13, 15
    "fig11": fig11_layout,
    # the same edges at the paper's 14 mm
    "fig11_14mm": lambda: fig11_layout(TILE, "fig11_14mm"),
    "fig13": fig13_layout,
    # the same platform at the paper's 28 mm (two tiles)
    "fig13_28mm": lambda: fig13_layout(2 * TILE, "fig13_28mm"),
    "fig15": fig15_layout,
}


def preset(name: str) -> Terrain:
    """A named terrain: ``flat``, ``edge14``, ``edge28``, ``complex``, or a robot experiment's
    layout ``fig11``, ``fig13``, ``fig15``."""
    if name not in PRESETS:
        raise ValueError(f"terrain={name!r}: must be one of {sorted(PRESETS)}")
    return PRESETS[name]()
