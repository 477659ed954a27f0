"""Push tables: the largest push survived, by bisection, per direction, phase and adjuster.

Protocol (used for step adjustment on large humanoids): during the walk of
:func:`zmpmpc.studies.scenarios.push_plan`, a push starts at a given phase of the single support
of one step and lasts 10 % of the single-support duration; its magnitude is a fraction of the
body weight; directions forward, backward, outward, inward (relative to the stance foot). For
each cell the largest surviving magnitude is found by bisection on [0, ``upper``] to ``tol``
(survival = the run ends standing, see :func:`zmpmpc.plants.lipm.adapter.run`). Bisection assumes that
survival is monotone in the magnitude; the table reports the bracket's lower end.

Configurations (rows): ``offline`` (the pattern generated once and tracked with ZMP feedback),
``shift`` (regeneration from the actual state, strategy a alone), ``shift+duration``,
``shift+position``, ``all``. Optional QP rows (not in the default set): ``qp`` (= ``qp-f5``, the
small adjustment QP f5 with the analytic fallback), ``qp-f3`` / ``qp-f4`` (the MPC with footsteps /
and timing as the adjuster, H = 160, move-blocked), ``qp-2step`` (f6: the next two footsteps and their
timing on the capture point), ``qp-f4-nowin`` / ``qp-f5-nowin`` (without the 0-80 % window); their
analytic fallbacks are counted per reason
in ``strategies_at_max`` under ``fallback:<reason>``.

Cells are independent: they run in a local process pool by default, or on a Dask distributed
cluster when a scheduler address is given (same code, ``scheduler="tcp://host:8786"``).
"""

from __future__ import annotations

import csv
import math
import pathlib
from dataclasses import asdict, dataclass, field, replace
from typing import Any, Callable, Iterable, Sequence

from zmpmpc._validate import positive
from zmpmpc.studies.scenarios import DIRECTIONS, PushSpec

CONFIGURATIONS: tuple[str, ...] = ("offline", "shift", "shift+duration", "shift+position", "all")
#: optional QP rows: name -> QPAdjuster settings
#: QP rows (optional). No wall-time budget here: a budget makes the fallback depend on the machine's
#: load and the table non-deterministic; the solve times are measured in bench/bench_adjusters.py.
_NO_BUDGET = {"time_budget_s": math.inf}
QP_CONFIGURATIONS: dict[str, dict[str, Any]] = {
    "qp": dict(_NO_BUDGET), "qp-f5": dict(_NO_BUDGET), "qp-f5-hard": {"soft_area": False, **_NO_BUDGET},
    "qp-f3": {"formulation": "f3", **_NO_BUDGET}, "qp-f4": {"formulation": "f4", **_NO_BUDGET},
    # f6: the next two footsteps and their timing on the capture point, no 0-80 % window (qp.TWO_STEP_SETTINGS)
    "qp-2step": {"formulation": "f6", "window": (0.0, 1.0), **_NO_BUDGET},
    # the f4 MPC and f5 without the paper's window (the swing redesign limits late changes)
    "qp-f4-nowin": {"formulation": "f4", "window": (0.0, 1.0), **_NO_BUDGET},
    "qp-f5-nowin": {"window": (0.0, 1.0), **_NO_BUDGET},
}


def fallback_key(reason: Any) -> str:
    """The push-table label of a fallback reason: the value of its
    :class:`zmpmpc.adjusters.fallback.FallbackReason` (a ValueError for anything else)."""
    from zmpmpc.adjusters.fallback import FallbackReason

    return FallbackReason(reason).value


class CountingAdjuster:
    """Delegates to ``inner`` and counts its analytic fallbacks by reason (``Adjustment.fallback``)."""

    def __init__(self, inner: Any, name: str) -> None:
        self.inner, self.name = inner, name
        self.fallbacks: dict[str, int] = {}
        self.examples: dict[str, str] = {}

    def prepare(self, *args: Any) -> int:
        """The inner adjuster's ``prepare`` (the pattern controller's call before a walk), where it has one."""
        prep = getattr(self.inner, "prepare", None)
        return int(prep(*args)) if prep is not None else 0

    def adjust(self, ctx: Any) -> Any:
        adj = self.inner.adjust(ctx)
        reason = getattr(adj, "fallback", None)
        if reason is not None:
            k = fallback_key(reason)
            self.fallbacks[k] = self.fallbacks.get(k, 0) + 1
            detail = f"{adj.info.get('fallback_detail', '')} | {adj.info.get('qp_solution', '')}"
            self.examples.setdefault(k, detail[:300])
        return adj


def make_adjuster(name: str) -> Any:
    """The adjuster of a push-table configuration (a name of ``get_adjuster`` or a QP row)."""
    if name in QP_CONFIGURATIONS:
        from zmpmpc.adjusters import get_adjuster

        return CountingAdjuster(get_adjuster("qp", **QP_CONFIGURATIONS[name]), name)
    return name
PHASES: tuple[float, ...] = (0.2, 0.5, 0.8)
#: the file in the output folder that keeps every finished cell (resume after an interruption)
CHECKPOINT = "cells.jsonl"
#: plants of the table: the LIPM plant, and the MuJoCo HRP-2 (:mod:`zmpmpc.studies.robot_push`)
PLANTS: tuple[str, ...] = ("lipm", "mujoco")
#: the robot table's default rows (the LIPM's plus the QP adjusters) and bisection
MUJOCO_CONFIGURATIONS: tuple[str, ...] = CONFIGURATIONS + ("qp", "qp-f4")
MUJOCO_TOL, MUJOCO_UPPER = 0.0625, 1.0  # 4 bisection steps on [0, 1] (docs/wholebody.md)


@dataclass(frozen=True)
class Cell:
    """One push-table cell: a direction, a phase and a configuration."""

    direction: str
    phase: float
    adjuster: str
    step: int = 3
    upper: float = 1.5
    tol: float = 0.005
    duration_fraction: float = 0.1
    plant: str = "lipm"
    #: the run configuration's changes from a cell's default (:func:`plant_default`: ``LoopConfig.of(
    #: log_cycles=True)`` / ``WalkConfig.of(contact_log_every=0)``) as TOML text (:func:`run_config_text`;
    #: ``zmpmpc push-table --config``), "" = none
    config: str = ""
    #: the MuJoCo robot's foot and contact presets (``WalkConfig.foot``, ``.contact``; rigid on the LIPM)
    foot: str = "rigid"
    contact: str = "rigid"
    #: the robot's estimator (``WalkConfig.estimator``: 'measured' or 'truth'; mujoco only)
    estimator: str = "measured"
    #: (dx, dy) [m]: every rollout of the cell starts with the soles' midpoint there instead of at the plan's
    #: origin (a perturbed run, :func:`~zmpmpc.studies.experiments.offset_start`; mujoco only); dx or
    #: (dx, dy) given, each within +-0.05 m (:func:`~zmpmpc.studies.experiments.start_offset_xy`)
    start_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        from zmpmpc.studies.experiments import start_offset_xy

        object.__setattr__(self, "start_offset", start_offset_xy(self.start_offset))


#: the estimators a robot push table can run with (``WalkConfig.estimator``)
TABLE_ESTIMATORS: tuple[str, ...] = ("measured", "truth")


@dataclass
class CellResult:
    direction: str
    phase: float
    adjuster: str
    max_push_bw: float
    upper_failed_bw: float
    rollouts: int
    strategies_at_max: dict[str, int] = field(default_factory=dict)


#: per worker process: the LIPM rollout of (adjuster, step, phase, duration) paused before its push
_PREFIX: dict[tuple, Any] = {}


def _lipm_prefix(cell: Cell) -> Any:
    """The rollout of ``cell`` without a push, paused at the last generation cycle boundary before the
    push starts (:meth:`~zmpmpc.control.closed_loop.LoopRun.tick_of`), computed once per process.

    Every rollout of a cell is identical up to the push's start: the push is the only input that
    differs, and before it starts its force acted on no tick (F = 0 there gives e = p - 0 / (M w^2) = p,
    the same bits as no force, :meth:`~zmpmpc.plants.lipm.adapter.LIPMAdapter.add_disturbances`). The onset
    depends on (step, phase, duration), not on the magnitude or the direction, so the cells of one
    configuration and phase share one prefix too."""
    key = (cell.adjuster, cell.step, cell.phase, cell.duration_fraction) + ((cell.config,) if cell.config else ())
    r = _PREFIX.get(key)
    if r is None:
        from zmpmpc.plants.lipm.adapter import LoopConfig, start_run
        from zmpmpc.studies.scenarios import push_plan

        offline = cell.adjuster == "offline"
        plan = push_plan()
        onset = PushSpec(step=cell.step, phase=cell.phase, duration_fraction=cell.duration_fraction,
                         fraction_bw=0.0, direction=cell.direction).force(plan).t
        # the same rollout paused earlier (an earlier phase of the same row) is continued from a copy
        base = None
        for k, cand in _PREFIX.items():
            if k[:2] + k[3:] == key[:2] + key[3:] and not cand.ended and cand.k <= cand.tick_of(onset) and \
                    (base is None or cand.k > base.k):
                base = cand
        if base is not None:
            r = base.snapshot()
        else:
            r = start_run(plan, "none" if offline else make_adjuster(cell.adjuster),
                          loop=cell_config(cell, LoopConfig.of(regenerate=not offline, log_cycles=True)))
        r.advance(r.tick_of(onset))
        _PREFIX[key] = r
    return r


def lipm_rollout(cell: Cell, fraction_bw: float, share_prefix: bool = True) -> tuple[Any, Any]:
    """One LIPM rollout of ``cell`` pushed with ``fraction_bw``: (RunResult, the run's adjuster).

    ``share_prefix``: resume a copy of the cell's pre-push prefix (:func:`_lipm_prefix`) with the push
    added, instead of running from t0; the result is the same bit for bit (tests/test_push_prefix.py)."""
    from zmpmpc.plants.lipm.adapter import LoopConfig, start_run
    from zmpmpc.studies.scenarios import push_plan

    if cell.plant != "lipm":
        raise ValueError(f"plant must be 'lipm' for a LIPM rollout, got {cell.plant!r}")
    plan = push_plan()
    spec = PushSpec(step=cell.step, phase=cell.phase, duration_fraction=cell.duration_fraction,
                    fraction_bw=fraction_bw, direction=cell.direction)
    pushes = [spec.force(plan)] if fraction_bw > 0 else []
    if share_prefix:
        r = _lipm_prefix(cell).snapshot()
        if pushes:
            r.plant.add_disturbances(pushes)
    else:
        offline = cell.adjuster == "offline"
        r = start_run(plan, "none" if offline else make_adjuster(cell.adjuster), disturbances=pushes,
                      loop=cell_config(cell, LoopConfig.of(regenerate=not offline, log_cycles=True)))
    r.advance()
    return r.result(), r.controller.adjuster


def survives(cell: Cell, fraction_bw: float) -> tuple[bool, dict[str, int]]:
    """Run one push of ``fraction_bw`` for ``cell``; (survived, strategy counts). On the LIPM the
    rollout resumes the cell's shared pre-push prefix (:func:`lipm_rollout`)."""
    if cell.plant not in PLANTS:
        raise ValueError(f"plant must be one of {', '.join(PLANTS)}, got {cell.plant!r}")
    if cell.plant == "mujoco":
        from zmpmpc.studies.robot_push import survives_on_robot

        adjuster = "none" if cell.adjuster == "offline" else make_adjuster(cell.adjuster)
        config = _robot_config(cell)
        presets = {k: v for k, v in (("foot", cell.foot), ("contact", cell.contact)) if v != "rigid"}
        if cell.estimator != "measured":
            presets["estimator"] = cell.estimator
        if presets:
            from zmpmpc.control.config import route_settings
            from zmpmpc.plants.hrp2.adapter import WalkConfig

            base = config if config is not None else WalkConfig.of(contact_log_every=0)
            config = route_settings(base, presets)
        res = survives_on_robot(cell, fraction_bw, adjuster, config=config)
        strat = res.strategies_used()
        if isinstance(adjuster, CountingAdjuster):
            strat.update({f"fallback:{k}": v for k, v in adjuster.fallbacks.items()})
        return res.survived, strat
    res, adjuster = lipm_rollout(cell, fraction_bw)
    strat = res.strategies_used()
    if isinstance(adjuster, CountingAdjuster):
        strat.update({f"fallback:{k}": v for k, v in adjuster.fallbacks.items()})
    return res.survived, strat


#: the unpushed rollout per (plant, adjuster, step, duration): it does not depend on the push's
#: direction or phase, so each worker process runs it once (results unchanged, rollouts still counted)
_UNPUSHED: dict[tuple, tuple[bool, dict[str, int]]] = {}


def _survives_unpushed(cell: Cell) -> tuple[bool, dict[str, int]]:
    key = (cell.plant, cell.adjuster, cell.step, cell.duration_fraction, cell.foot, cell.contact,
           cell.estimator, cell.start_offset) + ((cell.config,) if cell.config else ())
    if key not in _UNPUSHED:
        _UNPUSHED[key] = survives(cell, 0.0)
    ok, strat = _UNPUSHED[key]
    return ok, dict(strat)


def bisect_cell(cell: Cell) -> CellResult:
    """Largest surviving push of ``cell`` (fraction of body weight) by bisection."""
    lo, hi = 0.0, float(cell.upper)
    n = 0
    ok, strat = survives(cell, hi)
    n += 1
    if ok:
        return CellResult(cell.direction, cell.phase, cell.adjuster, hi, math.inf, n, strat)
    ok0, strat_lo = _survives_unpushed(cell)
    n += 1
    if not ok0:
        return CellResult(cell.direction, cell.phase, cell.adjuster, 0.0, 0.0, n, strat_lo)
    while hi - lo > cell.tol:
        mid = 0.5 * (lo + hi)
        ok, strat = survives(cell, mid)
        n += 1
        if ok:
            lo, strat_lo = mid, strat
        else:
            hi = mid
    return CellResult(cell.direction, cell.phase, cell.adjuster, lo, hi, n, strat_lo)


def plant_default(plant: str, text: str = "") -> Any:
    """The run configuration of a cell on ``plant`` with the changes ``text`` (before its row's regenerate)."""
    from zmpmpc.control.config_file import from_table, loads

    if plant == "mujoco":
        from zmpmpc.plants.hrp2.adapter import WalkConfig

        base: Any = WalkConfig.of(contact_log_every=0)
    else:
        from zmpmpc.plants.lipm.adapter import LoopConfig

        base = LoopConfig.of(log_cycles=True)
    return from_table(base, loads(text)["c"]) if text else base


def run_config_text(plant: str, config: dict[str, Any] | None) -> str:
    """``config`` (changes of the plant's run configuration, nested form) as a cell's TOML text, checked:
    ValueError for an unknown field or value, or for ``regenerate`` (each row sets it)."""
    if not config:
        return ""
    from zmpmpc.control.config_file import dumps

    if "regenerate" in config.get("controller", {}).get("pattern", {}):
        raise ValueError("config must not set controller.pattern.regenerate (each row sets it: offline or not)")
    text = dumps({"c": config})
    plant_default(plant, text)  # every field and value checked once, here
    return text


def cell_config(cell: Cell, base: Any) -> Any:
    """``base`` with the changes the cell carries (:attr:`Cell.config`)."""
    if not cell.config:
        return base
    from zmpmpc.control.config_file import from_table, loads

    return from_table(base, loads(cell.config)["c"])


def _robot_config(cell: Cell) -> Any:
    return plant_default("mujoco", cell.config) if cell.config else None


@dataclass(frozen=True)
class PushTableSpec:
    """What a push table computes (:func:`push_table`): its rows, columns, bisection and plant.

    Attributes:
        plant: one of :data:`PLANTS` ('lipm' or 'mujoco').
        quick: the small coarse table (columns forward, inward at 0.5; tol 0.05 bw) unless the fields
            below say otherwise.
        adjusters: the rows (default :data:`CONFIGURATIONS` on the LIPM, :data:`MUJOCO_CONFIGURATIONS`
            on the robot): 'offline', a name of :func:`zmpmpc.adjusters.get_adjuster` or a QP row
            (:data:`QP_CONFIGURATIONS`).
        directions, phases: the columns (default all of :data:`~zmpmpc.studies.scenarios.DIRECTIONS`
            and :data:`PHASES`; quick: forward, inward at 0.5); each phase in [0, 1).
        tol, upper: the bisection's tolerance and interval [0, upper] [bw] (default tol 0.005 on the
            LIPM, :data:`MUJOCO_TOL` on the robot, 0.05 quick; upper 1.5 on the LIPM,
            :data:`MUJOCO_UPPER` on the robot); each > 0.
        bound: add the recovery-bound rows (:func:`add_bound`; LIPM only, default or quick columns).
        config: changes of every cell's run configuration (``LoopConfig`` on the LIPM, ``WalkConfig``
            on the robot, :func:`plant_default`) in the nested form of
            :func:`zmpmpc.control.config_file.changes` (not ``regenerate``: each row sets it).
        foot, contact: the MuJoCo robot's presets (``WalkConfig.foot``, ``.contact``; rigid on the LIPM).
        estimator: the robot's (:data:`TABLE_ESTIMATORS`; 'measured' on the LIPM, which has none).
        start_offset: dx or (dx, dy) [m], each finite and within +-0.05 m (default (0, 0); mujoco only):
            every rollout starts with the soles' midpoint there (:attr:`Cell.start_offset`; a perturbed
            copy of the table, ``--perturb``, bench/table_draws.py). When not (0, 0) it is recorded in
            every cell of cells.jsonl, the JSON's ``meta.start_offset_m``, config.toml's header and the
            Markdown's caption (an unperturbed table's files are the ones it wrote before). Part of a
            cell's checkpoint key: a folder's lines of another offset are not resumed (they run again).

    Every value is checked when the spec is made: a ValueError names the field, its value and what
    is allowed.
    """

    plant: str = "lipm"
    quick: bool = False
    adjusters: Sequence[str] | None = None
    directions: Sequence[str] | None = None
    phases: Sequence[float] | None = None
    tol: float | None = None
    upper: float | None = None
    bound: bool = False
    config: dict[str, Any] | None = None
    foot: str = "rigid"
    contact: str = "rigid"
    estimator: str = "measured"
    start_offset: Any = (0.0, 0.0)

    def __post_init__(self) -> None:
        from zmpmpc.studies.experiments import start_offset_xy

        object.__setattr__(self, "start_offset", start_offset_xy(self.start_offset))
        for name in ("adjusters", "directions", "phases"):
            v = getattr(self, name)
            if isinstance(v, str):
                raise ValueError(f"{name} must be a sequence of names, got the string {v!r}")
            if v is not None:
                object.__setattr__(self, name, tuple(v))
        if self.plant not in PLANTS:
            raise ValueError(f"plant must be one of {', '.join(PLANTS)}, got {self.plant!r}")
        if self.bound and self.plant != "lipm":  # the recovery bound rows (add_bound) are LIPM-only
            raise ValueError(f"bound needs plant 'lipm' (the bound is computed on the LIPM plant), got {self.plant!r}")
        if self.bound and (self.directions or self.phases):  # the bound rows cover the default (or quick) columns
            raise ValueError("bound rows cover the default (or quick) columns: not with directions / phases")
        self.cells()  # every cell's value and the configuration checked here

    @property
    def robot(self) -> bool:
        return self.plant == "mujoco"

    def rows(self) -> tuple[str, ...]:
        """The table's rows (:attr:`adjusters` or the plant's default)."""
        return tuple(self.adjusters) if self.adjusters else (MUJOCO_CONFIGURATIONS if self.robot else CONFIGURATIONS)

    def columns(self) -> tuple[tuple[str, ...], tuple[float, ...]]:
        """The table's directions and phases (given, else the default or quick ones)."""
        dirs = tuple(self.directions) if self.directions else (("forward", "inward") if self.quick else DIRECTIONS)
        phs = tuple(self.phases) if self.phases else ((0.5,) if self.quick else PHASES)
        return dirs, phs

    def bisection(self) -> tuple[float, float]:
        """(tol, upper) of every cell's bisection (given, else the plant's and quick's defaults)."""
        upper = self.upper if self.upper is not None else (MUJOCO_UPPER if self.robot else 1.5)
        tol = self.tol or (0.05 if self.quick else (MUJOCO_TOL if self.robot else 0.005))
        return tol, upper

    def cells(self) -> list[Cell]:
        """All cells of the table (directions x phases x rows), checked (:func:`check_cells`)."""
        tol, upper = self.bisection()
        template = Cell("", 0.0, "", tol=tol, upper=upper, plant=self.plant,
                        config=run_config_text(self.plant, self.config), foot=self.foot, contact=self.contact,
                        estimator=self.estimator, start_offset=self.start_offset)
        dirs, phs = self.columns()
        return check_cells(dirs, phs, self.rows(), template)

    def meta(self, cells: Sequence[Cell]) -> dict[str, Any]:
        """The table's description in its JSON and Markdown (bisection, push, plant, rows, columns)."""
        gait = ("forward walk, 0.2 m/step, 0.8 s steps, T_dl = 0.1 s, stance width 0.19 m (wholebody.push)"
                if self.robot else "forward walk, 0.25 m/step, 0.8 s steps, T_dl = 0.1 s (scenarios.push_plan)")
        dirs, phs = self.columns()
        meta: dict[str, Any] = {
            "tol": cells[0].tol, "upper": cells[0].upper, "step": cells[0].step,
            "duration_fraction": cells[0].duration_fraction, "plant": self.plant, "quick": self.quick,
            "gait": gait, "adjusters": list(self.rows()), "directions": list(dirs), "phases": list(phs),
        }
        if (self.foot, self.contact) != ("rigid", "rigid"):
            meta.update(foot=self.foot, contact=self.contact)
        if self.robot:
            meta["estimator"] = self.estimator
        if any(self.start_offset):  # absent: (0, 0), the JSON of an unperturbed table as before
            meta["start_offset_m"] = list(self.start_offset)
        if self.config:
            meta["config"] = self.config
        return meta


def check_cells(directions: Sequence[str], phases: Sequence[float], adjusters: Sequence[str],
                template: Cell) -> list[Cell]:
    """The cells directions x phases x adjusters, each ``template`` with its direction, phase and
    adjuster, after checking every value (a ValueError names the field, the value and what is
    allowed): the plant (:data:`PLANTS`), the foot and contact presets (only with 'mujoco'), the
    estimator (:data:`TABLE_ESTIMATORS`, only with 'mujoco'), tol and upper > 0, the directions, the
    phases in [0, 1) and the adjusters."""
    plant, foot, contact, estimator = template.plant, template.foot, template.contact, template.estimator
    if plant not in PLANTS:
        raise ValueError(f"plant must be one of {', '.join(PLANTS)}, got {plant!r}")
    from zmpmpc.plants.hrp2.model.hrp2_params import CONTACT_PRESETS, FOOT_PRESETS

    if foot not in FOOT_PRESETS or contact not in CONTACT_PRESETS:
        raise ValueError(f"foot must be one of {', '.join(FOOT_PRESETS)} and contact one of "
                         f"{', '.join(CONTACT_PRESETS)}, got foot={foot!r}, contact={contact!r}")
    if plant != "mujoco" and (foot, contact) != ("rigid", "rigid"):
        raise ValueError(f"foot={foot!r}, contact={contact!r}: the foot and contact presets need plant 'mujoco', "
                         f"got {plant!r}")
    if estimator not in TABLE_ESTIMATORS:
        raise ValueError(f"estimator must be one of {', '.join(TABLE_ESTIMATORS)}, got {estimator!r}")
    if estimator != "measured" and plant != "mujoco":
        raise ValueError(f"estimator {estimator!r} needs plant 'mujoco' (the LIPM plant has no estimator), "
                         f"got plant {plant!r}")
    if any(template.start_offset) and plant != "mujoco":
        raise ValueError(f"start_offset {template.start_offset!r} needs plant 'mujoco' (the LIPM plant starts "
                         f"from its state, not on a terrain), got plant {plant!r}")
    positive("tol", template.tol)
    positive("upper", template.upper)
    for d in directions:
        if d not in DIRECTIONS:
            raise ValueError(f"direction must be among {', '.join(DIRECTIONS)}, got {d!r}")
    for p in phases:
        if not 0.0 <= float(p) < 1.0:
            raise ValueError(f"phases must be in [0, 1), got {p!r}")
    from zmpmpc.adjusters import ADJUSTER_NAMES, canonical_name

    for a in adjusters:
        if a != "offline" and canonical_name(a) not in ADJUSTER_NAMES and a not in QP_CONFIGURATIONS:
            raise ValueError(f"adjuster must be 'offline', one of {', '.join(ADJUSTER_NAMES)} or a QP row "
                             f"({', '.join(QP_CONFIGURATIONS)}), got {a!r}")
    return [replace(template, direction=d, phase=float(p), adjuster=a)
            for d in directions for p in phases for a in adjusters]


def grid(spec: PushTableSpec | None = None, **legacy: Any) -> list[Cell]:
    """All cells of the table ``spec`` describes (:meth:`PushTableSpec.cells`; default: the full LIPM table).

    Deprecated form (0.1, goes in 0.3; it warns): ``grid(directions=..., phases=..., adjusters=...,
    tol=0.005, upper=1.5, plant='lipm', config='', foot='rigid', contact='rigid', estimator='measured')``
    with its defaults (tol and upper not the plant's) and ``config`` as a cell's TOML text
    (:func:`run_config_text`)."""
    from zmpmpc.studies._deprecated import no_mixing, warn_keywords

    if spec is not None and not isinstance(spec, PushTableSpec):  # the 0.1 positional directions
        legacy, spec = {"directions": spec, **legacy}, None
    no_mixing("grid", spec, legacy)
    if spec is not None or not legacy:
        return (spec or PushTableSpec()).cells()
    warn_keywords(PushTableSpec, "grid", legacy)
    kw: dict[str, Any] = {"directions": DIRECTIONS, "phases": PHASES, "adjusters": CONFIGURATIONS, "tol": 0.005,
                          "upper": 1.5, **legacy}
    positive("tol", kw["tol"])  # 0.1: a tolerance of 0 was refused, not the default
    if isinstance(kw.get("config"), str):
        from zmpmpc.control.config_file import loads

        kw["config"] = loads(kw["config"])["c"] if kw["config"] else None
    cells = PushTableSpec(**kw).cells()
    return cells if all(len(kw[k]) for k in ("directions", "phases", "adjusters")) else []




def _cell_key(c: Cell | dict) -> str:
    """One cell's identity in a checkpoint (every field of :class:`Cell`; a field missing from an older
    checkpoint's record takes its default, so those records still resume)."""
    d = asdict(c) if isinstance(c, Cell) else {**_CELL_DEFAULTS, **c}
    d["start_offset"] = tuple(float(v) for v in d["start_offset"])  # a Cell's tuple, a record's list
    # the fields added since 0.1 leave the key at their defaults: a default cell keeps the key it had;
    # the start offset is in the key otherwise, so a line of another offset is not this run's (it runs again)
    d = {k: v for k, v in d.items() if not (k in _CELL_DEFAULTS and v == _CELL_DEFAULTS[k])}
    return "|".join(f"{k}={d[k]!r}" for k in sorted(d))


_CELL_DEFAULTS = {"estimator": "measured", "config": "", "foot": "rigid", "contact": "rigid",
                  "start_offset": (0.0, 0.0)}


def cell_record(cell: Cell) -> dict[str, Any]:
    """``cell`` as its record in :data:`CHECKPOINT`: every field, the start offset as [dx, dy] and only
    when it is not (0, 0) (an unperturbed cell's record is the one it had before cells carried an offset)."""
    from zmpmpc.studies.experiments import offset_record

    return offset_record(cell)


def load_checkpoint(path: pathlib.Path) -> dict[str, CellResult]:
    """The finished cells of an interrupted run: ``path`` holds one JSON line per finished cell
    (``{"cell": ..., "result": ...}``, :mod:`zmpmpc._checkpoint`)."""
    from zmpmpc._checkpoint import read_jsonl

    done: dict[str, CellResult] = {}
    for rec in read_jsonl(path):
        try:
            done[_cell_key(rec["cell"])] = CellResult(**rec["result"])
        except (KeyError, TypeError):
            continue
    return done


def _append_checkpoint(path: pathlib.Path, cell: Cell, r: CellResult) -> None:
    from zmpmpc._checkpoint import append_jsonl

    append_jsonl(path, {"cell": cell_record(cell), "result": asdict(r)})


def run_cells(
    cells: Sequence[Cell],
    workers: int | None = None,
    scheduler: str | Any | None = None,
    progress: Callable[[CellResult], None] | None = None,
    checkpoint: pathlib.Path | None = None,
) -> list[CellResult]:
    """Bisect every cell in parallel: a process pool of ``workers`` (default: CPU count), or the
    Dask cluster at ``scheduler`` (an address such as ``tcp://host:8786``, or a
    ``distributed.Client``). ``workers=1`` without a scheduler runs in this process.

    ``checkpoint``: a JSON-lines file; every finished cell is appended (and flushed) as it completes,
    and the cells already in it are not run again, so a run interrupted (Ctrl-C, a killed worker)
    resumes where it stopped and returns what an uninterrupted run returns."""
    out: list[CellResult] = []
    if checkpoint is not None:
        checkpoint = pathlib.Path(checkpoint)
        checkpoint.parent.mkdir(parents=True, exist_ok=True)
        done = load_checkpoint(checkpoint)
        todo = []
        for c in cells:
            r = done.get(_cell_key(c))
            if r is None:
                todo.append(c)
            else:
                out.append(r)
                if progress:
                    progress(r)
        by_key = {(c.direction, c.phase, c.adjuster): c for c in cells}
        user_progress = progress

        def progress(r: CellResult) -> None:  # noqa: F811 - the checkpointing wrapper
            _append_checkpoint(checkpoint, by_key[(r.direction, r.phase, r.adjuster)], r)
            if user_progress:
                user_progress(r)

        cells_to_run: Sequence[Cell] = todo
    else:
        cells_to_run = cells
    order = {(c.direction, c.phase, c.adjuster): i for i, c in enumerate(cells)}
    out += _run(cells_to_run, workers, scheduler, progress)
    out.sort(key=lambda r: order[(r.direction, r.phase, r.adjuster)])
    return out


def _warm_up(cells: Sequence[Cell]) -> None:
    """Before a local pool starts its workers: where they are forked from this process (the default
    start method on Linux) they inherit its memory, so the work every worker would repeat is done here
    once: import the LIPM loop, build the preview gains, load the compiled block kernel, and run the
    LIPM cells' pre-push prefixes (:func:`_lipm_prefix`) and unpushed rollouts (:func:`_survives_unpushed`).
    Results are unchanged (the same rollouts, computed in another process)."""
    import multiprocessing

    lipm = [c for c in cells if c.plant == "lipm"]
    if not lipm or multiprocessing.get_start_method() != "fork":
        return
    from zmpmpc.plants.lipm import _block_kernel as _lipm_kernel

    _lipm_kernel.load()
    for c in sorted(lipm, key=lambda c: c.phase):  # each row's prefixes in order: each continues the last
        _lipm_prefix(c)
    for c in lipm:
        _survives_unpushed(c)


def _run(cells: Sequence[Cell], workers: int | None, scheduler: str | Any | None,
         progress: Callable[[CellResult], None] | None) -> list[CellResult]:
    from zmpmpc.studies._parallel import run_each

    out: list[CellResult] = []

    def finished(r: CellResult) -> None:
        out.append(r)
        if progress:
            progress(r)

    run_each(bisect_cell, cells, finished, workers=workers, scheduler=scheduler,
             before_pool=lambda: _warm_up(cells))
    return out


def write_outputs(results: Sequence[CellResult], out_dir: pathlib.Path, meta: dict[str, Any]) -> dict[str, str]:
    """Write push_table.csv, push_table.md, push_table.png and push_table.json into ``out_dir``."""
    import json

    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "push_table.csv"
    with csv_path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["direction", "phase", "adjuster", "max_push_bw"])
        for r in results:
            w.writerow([r.direction, f"{r.phase:g}", r.adjuster, f"{r.max_push_bw:.4f}"])
    md = markdown_table(results, meta)
    (out_dir / "push_table.md").write_text(md)
    (out_dir / "push_table.json").write_text(
        json.dumps({"meta": meta,
                    "cells": [asdict(r) | {"upper_failed_bw": (None if math.isinf(r.upper_failed_bw)
                                                               else r.upper_failed_bw)}
                              for r in results]}, indent=2)
        + "\n"
    )
    plot(results, out_dir / "push_table.png")
    return {"csv": str(csv_path), "md": str(out_dir / "push_table.md"), "png": str(out_dir / "push_table.png")}


def markdown_table(results: Sequence[CellResult], meta: dict[str, Any] | None = None) -> str:
    """One row per configuration, one column per (direction, phase); largest push survived [bw]."""
    cols = sorted({(r.direction, r.phase) for r in results}, key=lambda c: (DIRECTIONS.index(c[0]), c[1]))
    rows = [a for a in CONFIGURATIONS if any(r.adjuster == a for r in results)]
    rows += sorted({r.adjuster for r in results} - set(rows))
    val = {(r.adjuster, r.direction, r.phase): r for r in results}
    head = "| configuration | " + " | ".join(f"{d} @{p:g}" for d, p in cols) + " |"
    sep = "|---|" + "---:|" * len(cols)
    lines = [head, sep]
    for a in rows:
        cells = []
        for d, p in cols:
            r = val.get((a, d, p))
            if r is None:
                cells.append("")
            else:
                s = f"{r.max_push_bw:.3f}"
                cells.append(("≥" + s) if math.isinf(r.upper_failed_bw) else s)
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    text = "\n".join(lines) + "\n"
    if meta:
        text += (
            f"\nLargest push survived, as a fraction of body weight, by bisection to {meta.get('tol')} bw "
            f"on [0, {meta.get('upper')}]; push at the given phase of the single support of step "
            f"{meta.get('step')}, lasting {meta.get('duration_fraction')} of it. Plant: {meta.get('plant')}.\n"
        )
        off = meta.get("start_offset_m") or (0.0, 0.0)
        if any(off):
            text += (f"\nA perturbed copy of the table: every rollout started with the soles' midpoint at "
                     f"(dx, dy) = ({off[0]!r}, {off[1]!r}) m from the plan's origin (--perturb).\n")
    return text


def plot(results: Sequence[CellResult], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    phases = sorted({r.phase for r in results})
    adjs = [a for a in CONFIGURATIONS if any(r.adjuster == a for r in results)] + sorted(
        {r.adjuster for r in results} - set(CONFIGURATIONS)
    )
    val = {(r.adjuster, r.direction, r.phase): r.max_push_bw for r in results}
    fig, axes = plt.subplots(1, len(phases), figsize=(3.6 * len(phases), 3.2), squeeze=False, sharey=True)
    x = np.arange(len(DIRECTIONS))
    wdt = 0.8 / max(1, len(adjs))
    for ax, ph in zip(axes[0], phases):
        for i, a in enumerate(adjs):
            ys = [val.get((a, d, ph), np.nan) for d in DIRECTIONS]
            ax.bar(x + (i - (len(adjs) - 1) / 2) * wdt, ys, wdt, label=a)
        ax.set_xticks(x, DIRECTIONS)
        ax.set_title(f"push at {ph:g} of single support")
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("largest push survived [body weight]")
    axes[0][-1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def push_table(out_dir: pathlib.Path, spec: PushTableSpec | None = None, *, workers: int | None = None,
               scheduler: str | Any | None = None, progress: Callable[[CellResult], None] | None = None,
               **legacy: Any) -> tuple[list[CellResult], dict[str, str]]:
    """The table ``spec`` describes (:class:`PushTableSpec`; default: the full LIPM table) written to
    ``out_dir``: push_table.csv, .md, .png, .json, and ``config.toml`` (the configuration every cell
    walks). The robot's bisection defaults to tol 0.0625 bw on [0, 1] (a rollout costs seconds, not
    milliseconds). Every finished cell is appended to ``out_dir/cells.jsonl`` as it completes; running
    again into the same folder skips those cells (resume after Ctrl-C or a killed worker).
    Execution: ``workers`` (local processes, default the CPU count), ``scheduler`` (a Dask address or
    client), ``progress`` (called with each finished cell). With ``spec.bound`` the recovery-bound rows
    are added (:func:`add_bound`).

    Deprecated form (0.1, goes in 0.3; it warns): the fields of :class:`PushTableSpec` as keywords,
    ``push_table(out_dir, quick=True, adjusters=[...], plant=..., ...)``."""
    spec = _push_table_spec(spec, legacy)
    cells = spec.cells()
    meta = spec.meta(cells)
    out_dir = pathlib.Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    save_cell_config(out_dir / "config.toml", spec)
    results = run_cells(cells, workers=workers, scheduler=scheduler, progress=progress,
                        checkpoint=out_dir / CHECKPOINT)
    if spec.bound:
        return add_bound(results, out_dir, meta, quick=spec.quick, workers=workers, progress=progress)
    return results, write_outputs(results, out_dir, meta)


def _push_table_spec(spec: Any, legacy: dict[str, Any]) -> PushTableSpec:
    """:func:`push_table`'s spec: the given one, the default, or the deprecated keywords'
    (:func:`zmpmpc.studies._deprecated.resolve_spec`)."""
    from zmpmpc.studies._deprecated import resolve_spec

    return resolve_spec(PushTableSpec, "push_table", spec, legacy)


def save_cell_config(path: pathlib.Path, spec: PushTableSpec) -> None:
    """Write the run configuration every cell of ``spec`` walks (``[loop]`` on the LIPM, ``[walk]`` on
    the robot; ``zmpmpc push-table --config`` reads it back)."""
    from zmpmpc.control.config_file import save

    name = "walk" if spec.robot else "loop"
    off = spec.start_offset
    save(path, {name: plant_default(spec.plant, run_config_text(spec.plant, spec.config))},
         header=f"zmpmpc push-table --plant {spec.plant}: the run configuration of every cell (regenerate: "
                f"false on the offline row); zmpmpc push-table --config config.toml uses it again"
                + (f"; every rollout started at (dx, dy) = ({off[0]!r}, {off[1]!r}) m (--perturb={off[0]!r},"
                   f"{off[1]!r}, not a configuration field)" if any(off) else ""))


def iter_names(results: Iterable[CellResult]) -> list[str]:
    return [f"{r.direction}@{r.phase:g}/{r.adjuster}" for r in results]


# -- the recovery bound rows (zmpmpc.studies.bound) ---------------------------------------------------
#: the branch and bound's time budget per cell row [s] (a cell that does not close in it states its gap)
BOUND_MAX_TIME = 30.0


def bound_results(quick: bool = False, workers: int | None = None,
                  progress: Callable[[CellResult], None] | None = None) -> tuple[list[CellResult], list[Any]]:
    """The recovery-bound rows of the LIPM table (:mod:`zmpmpc.studies.bound`) as push-table results:
    ``bound`` / ``bound-1step`` the proven upper bounds, ``bound-attained`` / ``bound-1step-attained``
    the best certified trajectories, ``plan_in_loop`` the attained plan handed to the loop
    (``rollouts`` = LPs solved); and the bound's own results."""
    from zmpmpc.studies.bound import BoundSettings, bound_table

    def cells_of(b: Any) -> list[CellResult]:
        out = []
        extra = {"lp_solves": b.lp_solves, "replays": b.replays, "gap": b.info.get("gap")}
        for name, v in ((b.row, b.upper_bound), (b.row + "-attained", b.max_push_bw),
                        ("plan_in_loop", b.info.get("plan_in_loop_bw"))):
            if v is None or not math.isfinite(v):
                continue
            capped = v >= b.upper - 1e-9
            out.append(CellResult(b.direction, b.phase, name, float(v), math.inf if capped else float(v),
                                  b.lp_solves, extra))
        return out

    dirs, phases = (("forward", "inward"), (0.5,)) if quick else (DIRECTIONS, PHASES)

    def report(b: Any) -> None:
        if progress:
            for c in cells_of(b):
                progress(c)

    raw = bound_table(dirs, phases, workers=workers, progress=report,
                      settings=BoundSettings(in_loop=True, max_time=BOUND_MAX_TIME))
    return [c for b in raw for c in cells_of(b)], raw


def bound_markdown(results: Sequence[CellResult]) -> str:
    """Each adjuster as a percentage of the ``bound`` row per cell ('≤' where the bound hit the cap)."""
    bound = {(r.direction, r.phase): r for r in results if r.adjuster == "bound"}
    cols = sorted(bound, key=lambda c: (DIRECTIONS.index(c[0]), c[1]))
    rows = [a for a in CONFIGURATIONS if any(r.adjuster == a for r in results)]
    rows += sorted({r.adjuster for r in results} - set(rows) - {"bound"})
    val = {(r.adjuster, r.direction, r.phase): r.max_push_bw for r in results}
    lines = ["| % of bound | " + " | ".join(f"{d} @{p:g}" for d, p in cols) + " |", "|---|" + "---:|" * len(cols)]
    for a in rows:
        cells = []
        for c in cols:
            v, b = val.get((a, *c)), bound[c]
            cells.append("" if v is None or b.max_push_bw <= 0 else
                         ("≤" if math.isinf(b.upper_failed_bw) else "") + f"{100.0 * v / b.max_push_bw:.1f}")
        lines.append(f"| {a} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def plot_bound_fraction(results: Sequence[CellResult], path: pathlib.Path) -> None:
    """Bar plot of each adjuster as a fraction of the ``bound`` row, per cell."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    bound = {(r.direction, r.phase): r.max_push_bw for r in results if r.adjuster == "bound"}
    phases = sorted({p for _, p in bound})
    adjs = [a for a in CONFIGURATIONS if any(r.adjuster == a for r in results)]
    adjs += sorted({r.adjuster for r in results} - set(adjs) - {"bound"})
    val = {(r.adjuster, r.direction, r.phase): r.max_push_bw for r in results}
    fig, axes = plt.subplots(1, len(phases), figsize=(3.8 * len(phases), 3.2), squeeze=False, sharey=True)
    x = np.arange(len(DIRECTIONS))
    wdt = 0.8 / max(1, len(adjs))
    for ax, ph in zip(axes[0], phases):
        for i, a in enumerate(adjs):
            ys = [val.get((a, d, ph), np.nan) / bound[(d, ph)] if bound.get((d, ph)) else np.nan for d in DIRECTIONS]
            ax.bar(x + (i - (len(adjs) - 1) / 2) * wdt, ys, wdt, label=a)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set_xticks(x, DIRECTIONS)
        ax.set_title(f"push at {ph:g} of single support")
        ax.grid(True, alpha=0.3)
    axes[0][0].set_ylabel("largest push / bound")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(adjs), 9), fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def add_bound(results: list[CellResult], out_dir: pathlib.Path, meta: dict[str, Any], quick: bool = False,
              workers: int | None = None, progress: Callable[[CellResult], None] | None = None,
              ) -> tuple[list[CellResult], dict[str, str]]:
    """Add the bound rows to ``results`` and write the table with them, the percentages
    (appended to push_table.md), bound_fraction.png and bound.json (timing, footholds, replay)."""
    import json

    rows, raw = bound_results(quick=quick, workers=workers, progress=progress)
    results = list(results) + rows
    meta = dict(meta, bound="zmpmpc.studies.bound(_bb): bound = proven upper bound (branch and bound over a "
                "McCormick / timing-box LP relaxation), -attained = best certified trajectory, plan_in_loop = the "
                "attained plan in the loop; push known at its start (non-causal)")
    paths = write_outputs(results, out_dir, meta)
    out_dir = pathlib.Path(out_dir)
    md = pathlib.Path(paths["md"])
    gaps = ["| cell | row | bound (upper) | attained | gap % | closed |", "|---|---|---:|---:|---:|---|"]
    for b in raw:
        gaps.append(f"| {b.direction} @{b.phase:g} | {b.row} | {b.upper_bound:.4f} | {b.max_push_bw:.4f} | "
                    f"{100.0 * b.info.get('gap', float('nan')):.2f} | {'yes' if b.info.get('bb_closed') else 'no'} |")
    md.write_text(md.read_text() + "\nThe bound rows' gaps (upper bound vs best certified trajectory):\n\n"
                  + "\n".join(gaps) + "\n\nEach configuration as a percentage of `bound` (the upper bound):\n\n"
                  + bound_markdown(results))
    plot_bound_fraction(results, out_dir / "bound_fraction.png")
    (out_dir / "bound.json").write_text(json.dumps([
        {"direction": b.direction, "phase": b.phase, "row": b.row, "upper_bound_bw": b.upper_bound,
         "attained_bw": b.max_push_bw, "max_push_bw": b.max_push_bw,
         "extensions_s": list(b.extensions), "footholds": b.footholds.round(4).tolist(), "lp_solves": b.lp_solves,
         "replay": b.replay_status, "max_saturation_m": b.max_saturation, "wall_time_s": round(b.wall_time, 2),
         **{k: v for k, v in b.info.items()}} for b in raw], indent=1) + "\n")
    paths["bound_png"] = str(out_dir / "bound_fraction.png")
    return results, paths
