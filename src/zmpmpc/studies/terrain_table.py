"""Terrain tables: the paper's edge experiments (Sec. VII) over random tile layouts, per height and adjuster.

The robot experiments of :mod:`zmpmpc.studies.experiments` walk one layout each, chosen by hand or by a
search (docs/experiments.md). This table walks the same three footstep plans over layouts **drawn from
a seeded distribution**, never searched for an outcome, and reports per (family, edge height,
configuration) the share of layouts walked with its Wilson 95 % interval and what the strategies did.

Families (one per experiment; the plan is the experiment's, flat, z = 0: the controller does not know
the terrain). Sole L x W = 0.2172 m x 0.138 m, stance width 0.19 m, 0.8 s steps. Every position below
is drawn independently by ``numpy.random.default_rng((family code, seed))``; a layout is named by
(family, seed) and its geometry does not depend on the height (the heights of a family walk the same
layouts: paired comparisons across heights).

* ``sideways`` (Fig. 11, :func:`~zmpmpc.studies.experiments.sideways_plan`: 3 open/close cycles of
  0.1 m to the left; left soles land at y_k = 0.195, 0.295, 0.395 m). Two edges along x, stepping up to
  the left, the second tile stacked on the first (as ``fig11``: ``Tile(-0.5, 0.5, e1, 0.9, h)``,
  ``Tile(-0.5, 0.5, e2, 0.9, h, h)``). Which left landings meet the edges: a pair k1 < k2 drawn
  uniformly from the three pairs (``fig11`` is (1, 3)); edge i at e_i = y_ki + u_i, u_i uniform over
  the part of the sole's width [-W/2, W/2] that no starting sole stands on (the starting left sole
  covers y <= 0.164 m; 2 mm clearance), i.e. uniform over where that landing can meet it (``fig11``:
  u = 0). Redrawn until e2 - e1 >= 0.02 m (two distinct edges). The tiles' sizes do not enter: they
  run past the path (x in [-0.5, 0.5] m, y up to 0.9 m). With the short plan (1 cycle): one edge.
* ``in_place`` (Fig. 13, :func:`~zmpmpc.studies.experiments.forward_then_in_place_plan`: 2 forward
  steps of 0.2 m, 4 steps in place at x = 0.4 m). One platform whose edge runs across x at
  e = 0.4 + u, u uniform on [-L/2, L/2] (the edge anywhere under the soles stepping in place;
  ``fig13``: u = 0, the heel half on it), its raised side the heel side (the robot starts on the
  platform, ``fig13``) or the toe side (a raised step ahead, the search's "toe on a raised step"),
  each with probability 1/2; 1 m deep, 1.2 m wide (as ``fig13``).
* ``forward`` (Fig. 15 and ``complex``, :func:`~zmpmpc.studies.experiments.forward_plan`: 8 forward
  steps of 0.2 m). Three tiles (``fig15``'s count), each under a distinct landing drawn uniformly
  from the seven landings at x = 0.4 ... 1.6 m (the first landing, x = 0.2 m, is left out: a tile
  there would reach under the starting soles; so is the closing step; ``fig15`` uses 0.4, 1.0,
  1.2 m). Per tile: the edge
  along x (p = 1/2; ``fig15`` E1, E3, ``complex`` tiles 1, 2, 5) at y = y_k + u, u uniform on
  [-W/2, W/2], the raised side outer or inner of the sole (p = 1/2 each; E1 outer, E3 inner); or
  across x (E2, ``complex`` 3, 4) at x = x_k + u, u uniform on [-L/2, L/2], the heel or the toe side
  raised. The tile's side lengths are uniform on [0.25, 0.5] m (``fig15``'s E1, E2: 0.3 and
  0.25-0.43 m; ``complex``'s carpet tiles: 0.5 m); along its edge it is placed at a uniform offset
  that keeps the sole's centre on it (so it covers between half and all of that sole's extent along
  the edge, E3: 74 %); it never reaches under the starting soles (x0 >= 0.111 m). Tiles may overlap
  (one surface, the same height) and may lie under other soles of the path too (a course). With the
  short plan (3 steps): two tiles, under the landings at x = 0.4 and 0.6 m.

Heights: each tile is ``h`` high (stacked layers of at most 14 mm, as the paper's carpet tiles:
``h`` = 21 mm is two layers of 10.5 mm); in ``sideways`` the second edge stands on the first (2h).

Rows (configurations): ``offline`` (the pattern generated once), ``shift``, ``all``, ``qp`` (as
:data:`zmpmpc.studies.experiments.CONFIGURATIONS`) and any adjuster of the push table by name
(:func:`zmpmpc.studies.push_table.make_adjuster`). Every run is a :func:`~zmpmpc.plants.hrp2.adapter.walk`
with the defaults, as :func:`~zmpmpc.studies.experiments.run_configuration`.

Per (family, height, configuration): ``walked`` of ``layouts`` (the run ends standing,
``RunResult.survived``), the success rate with its Wilson score 95 % interval (:func:`wilson`), and over
the **walked** layouts: the median and 90th percentile of the largest footstep change (the norm of the
largest change of a footstep's final position from the plan, carried changes included), the median total
step extension, how many walked layouts changed a step's duration / a footstep's position, and
``zmp_outside_share``: of all single-support samples in the adjustment window (20-80 % of the single
support, :data:`zmpmpc.plants.hrp2.limits.HRP2_ADJUST_WINDOW`) of the walked layouts, the share where the
generated ZMP in the stance-foot frame lies more than 1 mm outside the permissible region (the sole shrunk
by 0.03 m, Fig. 10) along x or y (:func:`window_outside`). A fall's last samples are the fall itself
(metres outside), so the falls are left out of these columns; the JSON keeps every run's numbers.

Runs are independent: a local process pool, or a Dask cluster (``scheduler``), as the push table; every
finished run is appended to ``DIR/layouts.jsonl`` and a rerun into the same folder resumes.
"""

from __future__ import annotations

import csv
import json
import math
import pathlib
import time
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Callable, Sequence

import numpy as np

FAMILIES: tuple[str, ...] = ("sideways", "in_place", "forward")
#: the experiment (``zmpmpc reproduce``) each family is drawn from, and back
FAMILY_OF_EXPERIMENT: dict[str, str] = {"fig11": "sideways", "fig13": "in_place", "fig15": "forward"}
#: the paper's heights per family [mm] (Sec. VII: 14 mm along x, 28 mm across, the course 14 and 28 mm)
PAPER_HEIGHTS_MM: dict[str, tuple[int, ...]] = {"sideways": (14,), "in_place": (28,), "forward": (14, 28)}
HEIGHTS_MM: tuple[int, ...] = (7, 14, 21, 28, 35)
QUICK_HEIGHTS_MM: tuple[int, ...] = (14, 28)
LAYOUTS, QUICK_LAYOUTS = 20, 5
ADJUSTERS: tuple[str, ...] = ("offline", "shift", "all", "qp")
#: the foot presets of the model (issue 22, section 1: :data:`zmpmpc.plants.hrp2.model.hrp2_params.FOOT_PRESETS`)
FOOT_PRESETS: tuple[str, ...] = ("rigid", "stiff", "compliant")
#: the file in the output folder that keeps every finished run
CHECKPOINT = "layouts.jsonl"
#: a sample is outside the permissible region when beyond it by more than this [m]
OUTSIDE_TOL = 1e-3
#: two-sided 95 % normal quantile
Z95 = 1.959963984540054
CSV_COLUMNS: tuple[str, ...] = (
    "family", "height_mm", "adjuster", "layouts", "walked", "success_rate", "ci_low", "ci_high",
    "median_max_footstep_change_m", "p90_max_footstep_change_m", "median_total_extension_s",
    "layouts_with_duration_change", "layouts_with_position_change", "zmp_outside_share")

_FAMILY_CODE = {"sideways": 11, "in_place": 13, "forward": 15}
#: distribution constants (module docstring)
_START_CLEAR = 0.002  # clearance of a tile from a starting sole [m]
_MIN_EDGE_GAP = 0.02  # sideways: the second edge at least this far beyond the first [m]
_TILE_SIDE = (0.25, 0.5)  # forward: tile side lengths [m]
_FORWARD_TILES = 3


# ------------------------------------------------------------------------------------- statistics
def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (Wilson 1927): with p = k/n,

        centre = (p + z^2/(2n)) / (1 + z^2/n),  half = z/(1 + z^2/n) sqrt(p(1-p)/n + z^2/(4n^2)),

    (centre - half, centre + half); z = 1.96 for 95 %. Unlike p +- z sqrt(p(1-p)/n) it stays in [0, 1]
    and is not empty at k = 0 or k = n (4 of 5: 0.376-0.964). n = 0 gives (0, 1). The interval contains p
    (exactly: at k = 0 and k = n the rounded centre -+ half would miss it by 1e-16, e.g. 10 of 10 gave an upper
    end of 0.9999999999999999, so the ends are taken at p there)."""
    if not (isinstance(n, (int, np.integer)) and isinstance(k, (int, np.integer))) or n < 0 or not 0 <= k <= n:
        raise ValueError(f"wilson: need integers 0 <= k <= n, got k={k!r}, n={n!r}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    z2 = z * z
    den = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / den
    half = z / den * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return min(p, max(0.0, centre - half)), max(p, min(1.0, centre + half))


# ---------------------------------------------------------------------------------------- layouts
def _plan(family: str, short: bool) -> Any:
    from zmpmpc.studies.experiments import forward_plan, forward_then_in_place_plan, sideways_plan

    return {"sideways": sideways_plan, "in_place": forward_then_in_place_plan, "forward": forward_plan}[family](short)


def _sole() -> tuple[float, float]:
    from zmpmpc.plants.hrp2.limits import hrp2_limits

    s = hrp2_limits().sole
    return float(s.length), float(s.width)


def _landings(plan: Any) -> list[tuple[int, str, float, float]]:
    """(footstep index, side, x, y) of every footstep that moves a sole (the first two are the stance)."""
    out: list[tuple[int, str, float, float]] = []
    last: dict[str, np.ndarray] = {}
    for n, (f, s) in enumerate(zip(plan.footsteps, plan.sides)):
        if n >= 2 and np.any(np.abs(f[:2] - last[s]) > 1e-9):
            out.append((n, s, float(f[0]), float(f[1])))
        last[s] = np.asarray(f[:2], float)
    return out


@dataclass(frozen=True)
class TileLayout:
    """One drawn layout: its family, seed, the drawn parameters (JSON) and the tiles' footprints
    (x0, x1, y0, y1, level) with ``level`` 0 on the floor, 1 stacked on a level-0 tile (sideways)."""

    family: str
    seed: int
    short: bool
    params: dict[str, Any]
    footprints: tuple[tuple[float, float, float, float, int], ...]

    def terrain(self, height_m: float) -> Any:
        """The :class:`~zmpmpc.plants.hrp2.sim.Terrain` at tile height ``height_m`` (layers of <= 14 mm)."""
        from zmpmpc.plants.hrp2.sim.terrain import TILE, Terrain, Tile

        if not (0.0 < height_m <= 0.1):
            raise ValueError(f"height must be in (0, 100] mm, got {1000 * height_m!r} mm")
        n = max(1, int(math.ceil(height_m / TILE - 1e-9)))
        layer = height_m / n
        tiles = []
        for x0, x1, y0, y1, level in self.footprints:
            base = level * height_m
            tiles += [Tile(x0, x1, y0, y1, layer, base + j * layer) for j in range(n)]
        return Terrain(f"{self.family}_s{self.seed}_{1000 * height_m:.0f}mm", tuple(tiles))


def draw_layout(family: str, seed: int, short: bool = False) -> TileLayout:
    """The layout of ``family`` named by ``seed`` (module docstring: the distributions). Deterministic:
    the same (family, seed, short) gives the same layout on every machine (NumPy's PCG64)."""
    if family not in FAMILIES:
        raise ValueError(f"family must be one of {', '.join(FAMILIES)}, got {family!r}")
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    rng = np.random.default_rng((_FAMILY_CODE[family], int(seed)))
    L, W = _sole()
    plan = _plan(family, short)
    land = _landings(plan)
    if family == "sideways":
        left = [y for _, s, _, y in land if s == "left"]
        start_top = float(plan.footsteps[1][1] if plan.sides[1] == "left" else plan.footsteps[0][1]) + W / 2
        lo = [max(y - W / 2, start_top + _START_CLEAR) for y in left]
        hi = [y + W / 2 for y in left]
        if len(left) >= 2:
            pairs = [(a, b) for a in range(len(left)) for b in range(a + 1, len(left))]
            while True:
                k1, k2 = pairs[int(rng.integers(len(pairs)))]
                e1, e2 = rng.uniform(lo[k1], hi[k1]), rng.uniform(lo[k2], hi[k2])
                if e2 - e1 >= _MIN_EDGE_GAP:
                    break
            ks, es = [k1, k2], [float(e1), float(e2)]
        else:
            ks, es = [0], [float(rng.uniform(lo[0], hi[0]))]
        side_fps = tuple((-0.5, 0.5, e, 0.9, i) for i, e in enumerate(es))
        params: dict[str, Any] = {"left_landings_y": [round(left[k], 4) for k in ks], "edges_y": es,
                  "offsets_from_sole_centre": [e - left[k] for k, e in zip(ks, es)]}
        return TileLayout(family, int(seed), short, params, side_fps)
    if family == "in_place":
        x_place = float(plan.footsteps[-1][0])
        u = float(rng.uniform(-L / 2, L / 2))
        raised = "heel" if rng.random() < 0.5 else "toe"
        e = x_place + u
        x0, x1 = (e - 1.0, e) if raised == "heel" else (e, e + 1.0)
        # the fraction of the in-place sole's length on the platform
        on = (e - (x_place - L / 2)) / L if raised == "heel" else ((x_place + L / 2) - e) / L
        params = {"edge_x": e, "offset_from_sole_centre": u, "raised": raised, "sole_fraction_raised": on}
        return TileLayout(family, int(seed), short, params, ((x0, x1, -0.6, 0.6, 0),))
    # forward
    start_front = max(float(plan.footsteps[0][0]), float(plan.footsteps[1][0])) + L / 2
    cand = [(n, s, x, y) for n, s, x, y in land if x - L / 2 > start_front + 1e-9 and n < len(plan.footsteps) - 1]
    k = min(_FORWARD_TILES, len(cand))
    picks = sorted(int(i) for i in rng.choice(len(cand), size=k, replace=False))
    tiles: list[dict[str, Any]] = []
    fps: list[tuple[float, float, float, float, int]] = []
    x_min = start_front + _START_CLEAR
    for i in picks:
        n, side, xc, yc = cand[i]
        orient = "along" if rng.random() < 0.5 else "across"
        sx, sy = (float(v) for v in rng.uniform(*_TILE_SIDE, size=2))
        if orient == "along":
            u = float(rng.uniform(-W / 2, W / 2))
            raised = "outer" if rng.random() < 0.5 else "inner"
            e = yc + u
            outward = 1.0 if side == "left" else -1.0
            up = (raised == "outer") == (outward > 0)  # the raised part has y > e
            y0, y1 = (e, e + sy) if up else (e - sy, e)
            v = float(rng.uniform(-sx / 2, sx / 2))
            x0, x1 = xc + v - sx / 2, xc + v + sx / 2
        else:
            u = float(rng.uniform(-L / 2, L / 2))
            raised = "heel" if rng.random() < 0.5 else "toe"
            e = xc + u
            x0, x1 = (e - sx, e) if raised == "heel" else (e, e + sx)
            v = float(rng.uniform(-sy / 2, sy / 2))
            y0, y1 = yc + v - sy / 2, yc + v + sy / 2
        x0 = max(x0, x_min)
        fps.append((float(x0), float(x1), float(y0), float(y1), 0))
        tiles.append({"footstep": n, "side": side, "sole_x": xc, "sole_y": yc, "edge": orient, "edge_at": e,
                      "offset_from_sole_centre": u, "raised": raised, "size_m": [sx, sy]})
    return TileLayout(family, int(seed), short, {"tiles": tiles}, tuple(fps))


def layout_seeds(n: int, seed: int = 0) -> list[int]:
    """The seeds of the ``n`` layouts of a table: seed, seed + 1, ..., seed + n - 1."""
    if not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"layouts must be an integer >= 1, got {n!r}")
    if not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    return [int(seed) + i for i in range(int(n))]


# --------------------------------------------------------------------------------- foot / contact
def model_overrides(foot: str = "rigid", contact: str = "rigid") -> dict[str, Any]:
    """The :class:`~zmpmpc.plants.hrp2.adapter.WalkConfig` fields of ``--foot`` / ``--contact``: none for
    the rigid foot and contact (today's default model), ``{'foot': .., 'contact': ..}`` otherwise, for
    ``WalkConfig.of``. A preset the model does not have
    (:data:`zmpmpc.plants.hrp2.model.hrp2_params.FOOT_PRESETS` / ``CONTACT_PRESETS``) is a ValueError naming it."""
    from zmpmpc.plants.hrp2.model.hrp2_params import CONTACT_PRESETS

    if foot not in FOOT_PRESETS:
        raise ValueError(f"foot must be one of {', '.join(FOOT_PRESETS)}, got {foot!r}")
    if contact not in CONTACT_PRESETS:
        raise ValueError(f"contact must be one of {', '.join(CONTACT_PRESETS)}, got {contact!r}")
    return {name: value for name, value in (("foot", foot), ("contact", contact)) if value != "rigid"}


# ------------------------------------------------------------------------------------------- runs
@dataclass(frozen=True)
class Task:
    """One run of the table: a layout (family, seed) at a height, walked with one configuration."""

    family: str
    height_mm: float
    seed: int
    adjuster: str
    short: bool = False
    foot: str = "rigid"
    contact: str = "rigid"
    #: the run configuration's changes from ``WalkConfig()`` as TOML text
    #: (:func:`zmpmpc.studies.push_table.run_config_text`; ``zmpmpc terrain-table --config``), "" = none
    config: str = ""
    #: (dx, dy) [m]: the walk starts with the soles' midpoint there instead of at the plan's origin on the
    #: terrain (a perturbed run, :func:`~zmpmpc.studies.experiments.offset_start`; ``--perturb``); dx or
    #: (dx, dy) given, each within +-0.05 m (:func:`~zmpmpc.studies.experiments.start_offset_xy`)
    start_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        from zmpmpc.studies.experiments import start_offset_xy

        object.__setattr__(self, "start_offset", start_offset_xy(self.start_offset))


@dataclass
class Outcome:
    """What one run did (the JSON line of :data:`CHECKPOINT`)."""

    task: dict[str, Any]
    walked: bool
    status: str
    t_end_s: float
    max_footstep_change_m: float
    total_extension_s: float
    duration_change: bool
    position_change: bool
    window_samples: int
    window_outside: int
    cycles_duration: int = 0
    cycles_position: int = 0
    wall_time_s: float = 0.0
    error: str = ""
    layout: dict[str, Any] = field(default_factory=dict)


def task_record(task: Task) -> dict[str, Any]:
    """``task`` as its JSON record (``Outcome.task``, a line of :data:`CHECKPOINT`): every field, the start
    offset as [dx, dy] and only when it is not (0, 0) (an unperturbed task's record is the one it had
    before tasks carried an offset); ``Task(**record)`` gives ``task`` back."""
    from zmpmpc.studies.experiments import offset_record

    return offset_record(task)


def _key(task: Task | dict[str, Any]) -> str:
    d = task_record(task) if isinstance(task, Task) else dict(task)
    if "start_offset" in d:  # the same key from a Task and from its JSON record (a list)
        d["start_offset"] = tuple(float(v) for v in d["start_offset"])
        if not any(d["start_offset"]):
            del d["start_offset"]
    # a task without configuration changes or start offset keeps the key it had before tasks carried them;
    # the offset is part of the key: a checkpoint line of another offset is not this run's (it runs again)
    return "|".join(f"{k}={d[k]!r}" for k in sorted(d) if not (k == "config" and not d[k]))


def walk_config(task: Task) -> Any:
    """The :class:`~zmpmpc.plants.hrp2.adapter.WalkConfig` ``task`` walks with: ``WalkConfig()`` with
    the task's configuration changes, its foot and contact presets (:func:`model_overrides`) and, on the
    ``offline`` row, ``regenerate=False``."""
    from zmpmpc.control.config import route_settings
    from zmpmpc.control.config_file import from_table, loads
    from zmpmpc.plants.hrp2.adapter import WalkConfig

    cfg = from_table(WalkConfig(), loads(task.config)["c"]) if task.config else WalkConfig()
    over = model_overrides(task.foot, task.contact)
    if task.adjuster == "offline":
        over["regenerate"] = False
    return route_settings(cfg, over) if over else cfg


def window_outside(res: Any) -> tuple[int, int]:
    """(samples, samples outside): the single-support samples within the adjustment window
    (:data:`~zmpmpc.plants.hrp2.limits.HRP2_ADJUST_WINDOW`, 20-80 % of the single support of the plan as
    walked) and those whose generated ZMP in the stance-foot frame is more than :data:`OUTSIDE_TOL` beyond
    the permissible half-extent along x or y (:func:`~zmpmpc.studies.experiments.permissible_half`)."""
    from zmpmpc.plants.hrp2.limits import HRP2_ADJUST_WINDOW
    from zmpmpc.studies.experiments import permissible_half, single_support_phase, stance_frame

    local = stance_frame(res, res.zmp_generated)
    ph = single_support_phase(res)
    w0, w1 = HRP2_ADJUST_WINDOW
    keep = np.all(np.isfinite(local), axis=1) & (ph >= w0) & (ph <= w1)
    v = local[keep]
    half = np.array([permissible_half(0), permissible_half(1)])
    out = np.any(np.abs(v) - half > OUTSIDE_TOL, axis=1)
    return int(keep.sum()), int(out.sum())


def layout_record(layout: TileLayout, height_mm: float) -> dict[str, Any]:
    """The layout's parameters and tiles (JSON)."""
    from zmpmpc.studies.experiments import terrain_record

    return {"params": layout.params, **terrain_record(layout.terrain(height_mm / 1000.0))}


def run_task(task: Task) -> Outcome:
    """Walk ``task``'s layout with its configuration (as :func:`~zmpmpc.studies.experiments.run_configuration`);
    an exception of the loop (a solver, the IK) is recorded as a run that did not walk (``error``)."""
    from zmpmpc.plants.hrp2.adapter import walk
    from zmpmpc.studies.push_table import make_adjuster

    layout = draw_layout(task.family, task.seed, task.short)
    terrain = layout.terrain(task.height_mm / 1000.0)
    plan = _plan(task.family, task.short)
    cfg = walk_config(task)
    rec = layout_record(layout, task.height_mm)
    wall0 = time.perf_counter()
    try:
        adjuster = "none" if task.adjuster == "offline" else make_adjuster(task.adjuster)
        res = walk(plan, adjuster, config=cfg, terrain=terrain, sim=_perturbed_sim(task, terrain, cfg))
    except Exception as exc:  # noqa: BLE001 - a failing run never stops the table
        return Outcome(task_record(task), False, "error", math.nan, math.nan, math.nan, False, False, 0, 0,
                       wall_time_s=round(time.perf_counter() - wall0, 2),
                       error=f"{type(exc).__name__}: {exc}"[:300], layout=rec)
    s = res.summary()
    a, b = res.plan_initial, res.plan_final
    m = min(a.durations.size, b.durations.size)
    dur = bool(np.any(np.abs(b.durations[:m] - a.durations[:m]) > 1e-9))
    m = min(len(a.footsteps), len(b.footsteps))
    pos = bool(np.any(np.abs(b.footsteps[:m, :2] - a.footsteps[:m, :2]) > 1e-9))
    n_win, n_out = window_outside(res)
    return Outcome(
        task_record(task), bool(res.survived), str(res.status), round(float(res.t_end), 3),
        float(s["max_footstep_change_m"]), float(s["total_extension_s"]), dur, pos, n_win, n_out,
        cycles_duration=sum(1 for c in res.cycles if c.extension_samples > 0),
        cycles_position=sum(1 for c in res.cycles if np.any(np.asarray(c.applied_delta) != 0)),
        wall_time_s=round(float(res.wall_time), 2), layout=rec)


def _perturbed_sim(task: Task, terrain: Any, cfg: Any) -> Any:
    """The sim of a perturbed task (:attr:`Task.start_offset` not (0, 0)): an ``Hrp2Sim`` of ``terrain`` and
    the config's foot and contact whose resets start at the offset
    (:func:`~zmpmpc.studies.experiments.offset_start`); None for an unperturbed task (``walk`` builds its
    own sim, as before tasks carried an offset)."""
    if not any(task.start_offset):
        return None
    from zmpmpc.plants.hrp2.sim import Hrp2Sim
    from zmpmpc.studies.experiments import offset_start

    return offset_start(Hrp2Sim(terrain=terrain, foot=cfg.foot, contact=cfg.contact), task.start_offset)


@dataclass(frozen=True)
class TerrainTableSpec:
    """What a terrain table walks (:func:`terrain_table`): its families, heights, rows, layouts, plans,
    model presets and run configuration.

    Attributes:
        quick: the quick table (:data:`QUICK_HEIGHTS_MM`, :data:`QUICK_LAYOUTS` layouts) unless
            ``heights_mm`` / ``layouts`` say otherwise.
        families: a subset of :data:`FAMILIES` (default all), no repeats.
        heights_mm: edge heights, each in (0, 100] mm (default :data:`HEIGHTS_MM`; quick
            :data:`QUICK_HEIGHTS_MM`), no repeats.
        adjusters: the rows (default :data:`ADJUSTERS`): 'offline', a name of
            :func:`zmpmpc.adjusters.get_adjuster` or a push-table QP row, no repeats.
        layouts: layouts per (family, height), >= 1 (default :data:`LAYOUTS`; quick :data:`QUICK_LAYOUTS`).
        seed: the first layout seed, >= 0 (the layouts are seed .. seed + layouts - 1).
        short: the experiments' short plans (smoke tests).
        foot, contact: the model's presets (:func:`model_overrides`).
        config: changes of every run's ``WalkConfig`` (nested form, ``zmpmpc.control.config_file.changes``;
            not ``regenerate``: the offline row sets it).
        start_offset: dx or (dx, dy) [m], each finite and within +-0.05 m (default (0, 0)): every walk of the
            table starts with the soles' midpoint there on the terrain (:attr:`Task.start_offset`; a
            perturbed copy of the table, ``--perturb``, bench/table_draws.py). When not (0, 0) it is recorded
            in every run's task, the JSON's ``meta.start_offset_m``, config.toml's header and the
            Markdown's caption (an unperturbed table's files are the ones it wrote before). Part of a
            run's checkpoint key: a folder's lines of another offset are not resumed (they run again).

    Every value is checked when the spec is made: a ValueError names the field, its value and what
    is allowed.
    """

    quick: bool = False
    families: Sequence[str] | None = None
    heights_mm: Sequence[float] | None = None
    adjusters: Sequence[str] | None = None
    layouts: int | None = None
    seed: int = 0
    short: bool = False
    foot: str = "rigid"
    contact: str = "rigid"
    config: dict[str, Any] | None = None
    start_offset: Any = (0.0, 0.0)

    def __post_init__(self) -> None:
        from zmpmpc.studies.experiments import start_offset_xy

        object.__setattr__(self, "start_offset", start_offset_xy(self.start_offset))
        for name in ("families", "heights_mm", "adjusters"):
            v = getattr(self, name)
            if isinstance(v, str):
                raise ValueError(f"{name} must be a sequence, got the string {v!r}")
            if v is not None:
                object.__setattr__(self, name, tuple(v))
        self.tasks()  # every value checked here

    def heights(self) -> tuple[float, ...]:
        """The edge heights [mm] (given, else the default or the quick ones)."""
        return tuple(self.heights_mm) if self.heights_mm else (QUICK_HEIGHTS_MM if self.quick else HEIGHTS_MM)

    def n_layouts(self) -> int:
        """Layouts per (family, height) (given, else the default or the quick count)."""
        return self.layouts if self.layouts is not None else (QUICK_LAYOUTS if self.quick else LAYOUTS)

    def config_text(self) -> str:
        """:attr:`config` as the tasks' TOML text (:func:`zmpmpc.studies.push_table.run_config_text`, checked)."""
        from zmpmpc.studies.push_table import run_config_text

        return run_config_text("mujoco", self.config)

    def tasks(self) -> list[Task]:
        """Every run of the table (families x heights x seeds x rows), validated (:func:`check_tasks`)."""
        return check_tasks(self.families or FAMILIES, self.heights(), self.adjusters or ADJUSTERS,
                           layout_seeds(self.n_layouts(), self.seed),
                           Task("", 0.0, 0, "", self.short, self.foot, self.contact, self.config_text(),
                                self.start_offset))


def check_tasks(families: Sequence[str], heights_mm: Sequence[float], adjusters: Sequence[str],
                seeds: Sequence[int], template: Task) -> list[Task]:
    """The tasks families x heights x seeds x adjusters, each ``template`` with its family, height, seed
    and adjuster, after checking every value (a ValueError names the bad value and the allowed ones)."""
    from zmpmpc.adjusters import ADJUSTER_NAMES, canonical_name
    from zmpmpc.studies.push_table import QP_CONFIGURATIONS

    families, heights_mm, adjusters = tuple(families), tuple(heights_mm), tuple(adjusters)
    if not families or not heights_mm or not adjusters:
        raise ValueError(f"families, heights and adjusters must not be empty, got {families!r}, {heights_mm!r}, "
                         f"{adjusters!r}")
    for f in families:
        if f not in FAMILIES:
            raise ValueError(f"family must be one of {', '.join(FAMILIES)}, got {f!r}")
    for h in heights_mm:
        if not (isinstance(h, (int, float)) and 0 < h <= 100):
            raise ValueError(f"height must be in (0, 100] mm, got {h!r}")
    for a in adjusters:
        if a != "offline" and canonical_name(a) not in ADJUSTER_NAMES and a not in QP_CONFIGURATIONS:
            raise ValueError(f"adjuster must be 'offline', one of {', '.join(ADJUSTER_NAMES)} or a QP row "
                             f"({', '.join(QP_CONFIGURATIONS)}), got {a!r}")
    for dup, what in ((families, "families"), (heights_mm, "heights"), (adjusters, "adjusters")):
        if len(set(dup)) != len(dup):
            raise ValueError(f"{what} must not repeat, got {dup!r}")
    model_overrides(template.foot, template.contact)
    return [replace(template, family=f, height_mm=float(h), seed=s, adjuster=a)
            for f in families for h in heights_mm for s in seeds for a in adjusters]


def tasks(spec: TerrainTableSpec | None = None, **legacy: Any) -> list[Task]:
    """Every run of the table ``spec`` describes (:meth:`TerrainTableSpec.tasks`; default the full table).

    Deprecated form (0.1, goes in 0.3; it warns): ``tasks(families=FAMILIES, heights_mm=HEIGHTS_MM,
    adjusters=ADJUSTERS, layouts=LAYOUTS, seed=0, short=False, foot='rigid', contact='rigid', config='')``
    (positional too) with ``config`` the runs' configuration changes as TOML text
    (:func:`zmpmpc.studies.push_table.run_config_text`) and an empty sequence an error."""
    from zmpmpc.studies._deprecated import no_mixing, warn_keywords

    if spec is not None and not isinstance(spec, TerrainTableSpec):  # the 0.1 positional families
        legacy, spec = {"families": spec, **legacy}, None
    no_mixing("tasks", spec, legacy)
    if spec is not None or not legacy:
        return (spec or TerrainTableSpec()).tasks()
    warn_keywords(TerrainTableSpec, "tasks", legacy)
    kw = dict(legacy)
    for name in ("families", "heights_mm", "adjusters"):
        if name in kw and not tuple(kw[name]):  # 0.1: an empty sequence was refused, not the default
            raise ValueError(f"families, heights and adjusters must not be empty, got {name}={kw[name]!r}")
    if isinstance(kw.get("config"), str):
        from zmpmpc.control.config_file import loads

        kw["config"] = loads(kw["config"])["c"] if kw["config"] else None
    return TerrainTableSpec(**kw).tasks()


def load_checkpoint(path: pathlib.Path) -> dict[str, Outcome]:
    """The finished runs in ``path`` by task (torn lines and foreign records skipped)."""
    from zmpmpc._checkpoint import read_jsonl

    done: dict[str, Outcome] = {}
    for rec in read_jsonl(path):
        try:
            o = Outcome(**rec)
            done[_key(Task(**o.task))] = o
        except (KeyError, TypeError):
            continue
    return done


def _json_default(v: Any) -> Any:
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(f"not JSON: {type(v).__name__}")


def run_tasks(todo: Sequence[Task], workers: int | None = None, scheduler: str | Any | None = None,
              progress: Callable[[Outcome], None] | None = None,
              checkpoint: pathlib.Path | None = None) -> list[Outcome]:
    """Run every task: in this process (``workers=1``), a process pool of ``workers`` (default: CPU count),
    or the Dask cluster at ``scheduler`` (an address, or a ``distributed.Client``). ``checkpoint``: every
    finished run is appended (and flushed) to this JSON-lines file and the runs already in it are not run
    again. Returns the outcomes in the order of ``todo``."""
    from zmpmpc._checkpoint import append_jsonl

    done = load_checkpoint(pathlib.Path(checkpoint)) if checkpoint is not None else {}
    result: dict[str, Outcome] = {}
    rest = []
    for t in todo:
        o = done.get(_key(t))
        if o is None:
            rest.append(t)
        else:
            result[_key(t)] = o
            if progress:
                progress(o)

    def finished(o: Outcome) -> None:
        result[_key(Task(**o.task))] = o
        if checkpoint is not None:
            append_jsonl(checkpoint, asdict(o), default=_json_default)
        if progress:
            progress(o)

    from zmpmpc.studies._parallel import run_each

    run_each(run_task, rest, finished, workers=workers, scheduler=scheduler)
    return [result[_key(t)] for t in todo]


# ------------------------------------------------------------------------------------------ table
def _pct(v: Sequence[float], q: float) -> float:
    return float(np.percentile(np.asarray(v, float), q)) if len(v) else math.nan


def summarise(outcomes: Sequence[Outcome]) -> list[dict[str, Any]]:
    """One row per (family, height_mm, adjuster) in the order first met (module docstring: the columns)."""
    groups: dict[tuple[str, float, str], list[Outcome]] = {}
    for o in outcomes:
        t = o.task
        groups.setdefault((t["family"], float(t["height_mm"]), t["adjuster"]), []).append(o)
    rows = []
    for (fam, h, adj), os_ in groups.items():
        w = [o for o in os_ if o.walked]
        lo, hi = wilson(len(w), len(os_))
        n_win = sum(o.window_samples for o in w)
        rows.append({
            "family": fam, "height_mm": h, "adjuster": adj, "layouts": len(os_), "walked": len(w),
            "success_rate": len(w) / len(os_), "ci_low": lo, "ci_high": hi,
            "median_max_footstep_change_m": _pct([o.max_footstep_change_m for o in w], 50),
            "p90_max_footstep_change_m": _pct([o.max_footstep_change_m for o in w], 90),
            "median_total_extension_s": _pct([o.total_extension_s for o in w], 50),
            "layouts_with_duration_change": sum(o.duration_change for o in w),
            "layouts_with_position_change": sum(o.position_change for o in w),
            "zmp_outside_share": (sum(o.window_outside for o in w) / n_win) if n_win else math.nan,
        })
    return rows


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def _share(v: float) -> str:
    return "" if math.isnan(v) else f"{100 * v:.2f} %"


def _height(h: float) -> str:
    return f"{h:g}"


def write_csv(rows: Sequence[dict[str, Any]], path: pathlib.Path) -> None:
    with pathlib.Path(path).open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([_height(r[c]) if c == "height_mm" else _fmt(r[c]) for c in CSV_COLUMNS])


def markdown_table(rows: Sequence[dict[str, Any]], meta: dict[str, Any] | None = None) -> str:
    head = ("| family | h [mm] | configuration | walked | rate (95 % CI) | largest footstep change median / p90 [m] "
            "| extension median [s] | walked with duration / position change | generated ZMP outside (window) |")
    lines = [head, "|---|---:|---|---:|---|---|---:|---|---:|"]
    for r in rows:
        def m(v: float, d: int = 3) -> str:
            return "" if math.isnan(v) else f"{v:.{d}f}"

        lines.append(
            f"| {r['family']} | {_height(r['height_mm'])} | {r['adjuster']} | {r['walked']}/{r['layouts']} | "
            f"{100 * r['success_rate']:.0f} % ({100 * r['ci_low']:.0f}-{100 * r['ci_high']:.0f}) | "
            f"{m(r['median_max_footstep_change_m'])} / {m(r['p90_max_footstep_change_m'])} | "
            f"{m(r['median_total_extension_s'], 2)} | {r['layouts_with_duration_change']} / "
            f"{r['layouts_with_position_change']} | "
            f"{_share(r['zmp_outside_share'])} |")
    text = "\n".join(lines) + "\n"
    if meta:
        off = meta.get("start_offset_m") or (0.0, 0.0)
        text += (f"\nLayouts drawn from the seeded distributions of zmpmpc.studies.terrain_table (seeds "
                 f"{meta['seeds'][0]}-{meta['seeds'][-1]}, never searched), the experiments' flat plans"
                 f"{' (short)' if meta.get('short') else ''}; foot {meta.get('foot')}, contact "
                 f"{meta.get('contact')}. Rate: share of layouts walked (ended standing), Wilson 95 % interval. "
                 "The change and ZMP columns are over the walked layouts; ZMP outside: share of the 20-80 % "
                 "single-support samples with the generated ZMP > 1 mm outside the permissible region.\n")
        if any(off):
            text += (f"\nA perturbed copy of the table: every walk started with the soles' midpoint at "
                     f"(dx, dy) = ({off[0]!r}, {off[1]!r}) m from the plan's origin on the terrain "
                     f"(--perturb).\n")
    return text


def plot(rows: Sequence[dict[str, Any]], path: pathlib.Path) -> None:
    """Success rate (with the Wilson interval) against height, one panel per family, a line per configuration."""
    from zmpmpc._style import pyplot, save

    plt = pyplot()
    fams = [f for f in FAMILIES if any(r["family"] == f for r in rows)]
    adjs = list(dict.fromkeys(r["adjuster"] for r in rows))
    fig, axes = plt.subplots(1, len(fams), figsize=(4.2 * len(fams), 3.4), squeeze=False, sharey=True)
    for ax, fam in zip(axes[0], fams):
        for i, a in enumerate(adjs):
            rs = sorted((r for r in rows if r["family"] == fam and r["adjuster"] == a), key=lambda r: r["height_mm"])
            if not rs:
                continue
            h = np.array([r["height_mm"] for r in rs]) + (i - (len(adjs) - 1) / 2) * 0.4
            y = np.array([r["success_rate"] for r in rs])
            err = np.array([[r["success_rate"] - r["ci_low"] for r in rs],
                            [r["ci_high"] - r["success_rate"] for r in rs]])
            ax.errorbar(h, 100 * y, yerr=100 * err, marker="o", ms=4, lw=1.2, capsize=2, label=a, color=f"C{i}")
        for hp in PAPER_HEIGHTS_MM.get(fam, ()):
            ax.axvline(hp, color="0.7", lw=0.8, ls=":")
        ax.set_title(f"{fam} (dotted: the paper's height)", fontsize=9)
        ax.set_xlabel("edge height [mm]")
        ax.set_ylim(-5, 105)
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("layouts walked [%] (Wilson 95 %)")
    axes[0][-1].legend(fontsize=7, loc="lower left")
    save(fig, path)


def write_outputs(outcomes: Sequence[Outcome], out_dir: pathlib.Path, meta: dict[str, Any]) -> dict[str, str]:
    """``terrain_table.csv``, ``.md``, ``.json`` (meta, rows, every run with its seed, layout and outcome)
    and ``.png`` into ``out_dir``."""
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rows = summarise(outcomes)
    paths = {k: str(out_dir / f"terrain_table.{k}") for k in ("csv", "md", "json", "png")}
    write_csv(rows, pathlib.Path(paths["csv"]))
    pathlib.Path(paths["md"]).write_text(markdown_table(rows, meta))

    def clean(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v

    pathlib.Path(paths["json"]).write_text(json.dumps(clean({
        "meta": meta, "rows": rows, "runs": [asdict(o) for o in outcomes]}), indent=1, default=_json_default) + "\n")
    plot(rows, pathlib.Path(paths["png"]))
    return paths


def terrain_table(out_dir: pathlib.Path, spec: TerrainTableSpec | None = None, *, workers: int | None = None,
                  scheduler: str | Any | None = None, progress: Callable[[Outcome], None] | None = None,
                  command: str = "", **legacy: Any) -> tuple[list[Outcome], dict[str, str]]:
    """The table ``spec`` describes (:class:`TerrainTableSpec`, module docstring; default the full
    table) into ``out_dir``, with ``config.toml`` (the configuration walked). Resumes from
    ``out_dir/layouts.jsonl``. Execution: ``workers`` (local processes, default the CPU count),
    ``scheduler`` (a Dask address or client), ``progress`` (called with each finished run),
    ``command`` (the command line, recorded in the JSON).

    Deprecated form (0.1, goes in 0.3; it warns): the fields of :class:`TerrainTableSpec` as keywords,
    ``terrain_table(out_dir, quick=True, families=[...], heights_mm=[...], ...)``."""
    spec = _terrain_table_spec(spec, legacy)
    todo = spec.tasks()
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    from zmpmpc.control.config_file import save

    off = spec.start_offset
    save(out_dir / "config.toml", {"walk": walk_config(Task("forward", 14.0, 0, "all", config=spec.config_text()))},
         header="zmpmpc terrain-table: the run configuration of every run (regenerate: false on the offline row; "
                "--foot/--contact set on it); zmpmpc terrain-table --config config.toml uses it again"
                + (f"; every walk started at (dx, dy) = ({off[0]!r}, {off[1]!r}) m (--perturb={off[0]!r},"
                   f"{off[1]!r}, not a configuration field)" if any(off) else ""))
    wall0 = time.perf_counter()
    outcomes = run_tasks(todo, workers=workers, scheduler=scheduler, progress=progress,
                         checkpoint=out_dir / CHECKPOINT)
    meta = {
        "command": command, "quick": spec.quick, "short": spec.short,
        "families": list(dict.fromkeys(t.family for t in todo)), "heights_mm": list(spec.heights()),
        "adjusters": list(dict.fromkeys(t.adjuster for t in todo)), "seeds": layout_seeds(spec.n_layouts(), spec.seed),
        "foot": spec.foot, "contact": spec.contact, **({"config": spec.config} if spec.config else {}),
        **({"start_offset_m": list(spec.start_offset)} if any(spec.start_offset) else {}),
        "runs": len(outcomes), "errors": sum(o.status == "error" for o in outcomes),
        "wall_time_this_invocation_s": round(time.perf_counter() - wall0, 1),
        "run_wall_time_sum_s": round(sum(o.wall_time_s for o in outcomes), 1),
        "workers": workers, "scheduler": None if scheduler is None else str(scheduler),
        "distribution": "zmpmpc.studies.terrain_table module docstring (docs/experiments.md, The terrain table)",
    }
    return outcomes, write_outputs(outcomes, out_dir, meta)


def _terrain_table_spec(spec: Any, legacy: dict[str, Any]) -> TerrainTableSpec:
    """:func:`terrain_table`'s spec: the given one, the default, or the deprecated keywords'
    (:func:`zmpmpc.studies._deprecated.resolve_spec`)."""
    from zmpmpc.studies._deprecated import resolve_spec

    return resolve_spec(TerrainTableSpec, "terrain_table", spec, legacy)


def find_in_table(table: dict[str, Any], family: str, height_mm: float, seed: int) -> dict[str, Any]:
    """Where the layout (family, seed) at ``height_mm`` sits in a table's JSON: per configuration that
    layout's outcome in the table (or None if the table did not run it) and the row's walked / layouts and
    interval."""
    out: dict[str, Any] = {}
    for r in table.get("rows", []):
        if r["family"] != family or abs(float(r["height_mm"]) - float(height_mm)) > 1e-9:
            continue
        run = next((o for o in table.get("runs", []) if o["task"]["family"] == family
                    and abs(float(o["task"]["height_mm"]) - float(height_mm)) < 1e-9
                    and int(o["task"]["seed"]) == int(seed) and o["task"]["adjuster"] == r["adjuster"]), None)
        out[r["adjuster"]] = {
            "table_row": {k: r[k] for k in ("walked", "layouts", "success_rate", "ci_low", "ci_high")},
            "this_layout_in_table": None if run is None else {
                k: run[k] for k in ("walked", "status", "t_end_s", "max_footstep_change_m", "total_extension_s")},
        }
    return out
