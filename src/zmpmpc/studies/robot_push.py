"""The push-table protocol on the MuJoCo HRP-2 (``zmpmpc push-table --plant mujoco``).

The same protocol as the LIPM table (:mod:`zmpmpc.studies.push_table`): the gait of
:func:`robot_push_plan` (forward walking with the model's stance width), a push at a phase of the
single support of step 3 lasting 10 % of it, its magnitude a fraction of the model's body weight,
along a direction named relative to the stance foot (:func:`zmpmpc.studies.scenarios.direction_vector`),
applied horizontally on the chest (``CHEST_LINK1``). Survival = the walk ends with status 'ok'
(no fall criterion fired, the capture point inside the final support polygon after settling).

Each worker process keeps one ``Hrp2Sim`` and one ``WholeBodyIK`` and resets them per rollout
(building them costs more than a rollout's first second). A cell's ``start_offset`` (dx, dy) [m] (a
perturbed table, ``zmpmpc push-table --plant mujoco --perturb``) gets its own sim whose resets start there.

**Shared prefixes** (:data:`SHARE_PREFIX`). Up to the push every rollout of a bisection, and of every
direction of the same (configuration, phase), is the same walk: the reset, the calibration and the
steps before the push do not depend on the push's magnitude or direction. Each worker runs that
prefix once per (configuration, step, phase, duration), paused at the last generation cycle before
the push (:meth:`~zmpmpc.control.closed_loop.LoopRun.tick_of`), and runs every pushed rollout from a
copy of it (:meth:`~zmpmpc.control.closed_loop.LoopRun.snapshot`, MuJoCo's and PlaCo's state saved
and restored by :meth:`~zmpmpc.plants.hrp2.adapter.Hrp2Adapter.save_state`). A rollout from a prefix
performs the same operations as a fresh one and its logs are equal bit for bit
(``tests/test_robot_push_prefix.py``); its ``wall_time`` counts from the prefix's start.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

#: the robot's walk of the push table: 4 steps of 0.2 m/step, 0.8 s steps, T_dl = 0.1 s
ROBOT_STEP_LENGTH = 0.2

_CACHE: dict[str, Any] = {}
#: run the pushed rollouts of the table from a shared prefix (module docstring); False: each from the start
SHARE_PREFIX = True
#: the paused prefixes of this process: (configuration, step, phase, duration) -> (LoopRun, saved state)
_PREFIXES: dict[tuple, tuple[Any, tuple]] = {}


def robot_push_plan():
    """The gait of the MuJoCo push table: :func:`zmpmpc.plants.hrp2.adapter.walk_plan` with 4 steps of 0.2 m."""
    from zmpmpc.plants.hrp2.adapter import walk_plan

    return walk_plan(n_steps=4, step_length=ROBOT_STEP_LENGTH)


def robot_push(spec: Any, plan: Any) -> Any:
    """The :class:`zmpmpc.plants.hrp2.sim.Push` of a :class:`~zmpmpc.studies.scenarios.PushSpec` on the robot."""
    from zmpmpc.plants.hrp2.sim import Push
    from zmpmpc.plants.hrp2.adapter import MODEL_MASS

    f = spec.force(plan, mass=MODEL_MASS)
    F = np.asarray(f.force, dtype=float)
    mag = float(np.linalg.norm(F))
    d = (1.0, 0.0, 0.0) if mag == 0.0 else (float(F[0] / mag), float(F[1] / mag), 0.0)
    return Push(magnitude=mag, direction=d, duration=float(f.duration), start=float(f.t))


def _sim_and_ik(foot: str = "rigid", contact: str = "rigid",
                start_offset: tuple[float, ...] = (0.0, 0.0)) -> tuple[Any, Any]:
    """This process's sim of (foot, contact, start offset) and its IK; a sim with an offset starts every
    reset there (:func:`~zmpmpc.studies.experiments.offset_start`)."""
    key = "sim" if (foot, contact) == ("rigid", "rigid") else f"sim_{foot}_{contact}"
    if any(start_offset):
        key += f"_at_{start_offset[0]!r}_{start_offset[1]!r}"
    if "ik" not in _CACHE:
        from zmpmpc.plants.hrp2.ik import WholeBodyIK

        _CACHE["ik"] = WholeBodyIK()
    if key not in _CACHE:
        from zmpmpc.plants.hrp2.sim import Hrp2Sim
        from zmpmpc.studies.experiments import offset_start

        _CACHE[key] = offset_start(Hrp2Sim(foot=foot, contact=contact), start_offset)
    return _CACHE[key], _CACHE["ik"]


def survives_on_robot(cell: Any, fraction_bw: float, adjuster: Any, config: Any = None) -> Any:
    """One push of ``fraction_bw`` on the robot for a push-table ``cell``; the :class:`RunResult`. The walk
    starts at the cell's ``start_offset`` (dx, dy) [m] (a perturbed run; (0, 0) for a cell without one)."""
    from zmpmpc.studies.scenarios import PushSpec
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk

    plan = robot_push_plan()
    spec = PushSpec(step=cell.step, phase=cell.phase, duration_fraction=cell.duration_fraction,
                    fraction_bw=fraction_bw, direction=cell.direction)
    offline = cell.adjuster == "offline"
    cfg = config if config is not None else WalkConfig.of(contact_log_every=0)
    if offline:
        from zmpmpc.control.config import route_settings

        cfg = route_settings(cfg, {"regenerate": False})
    sim, ik = _sim_and_ik(cfg.foot, cfg.contact, tuple(getattr(cell, "start_offset", (0.0, 0.0))))
    pushes = [robot_push(spec, plan)] if fraction_bw > 0 else []
    if SHARE_PREFIX and config is None and pushes:
        return _from_prefix(cell, plan, cfg, "none" if offline else adjuster, pushes[0], sim, ik)
    return walk(plan, "none" if offline else adjuster, config=cfg, pushes=pushes, sim=sim, ik=ik)


def _from_prefix(cell: Any, plan: Any, cfg: Any, adjuster: Any, push: Any, sim: Any, ik: Any) -> Any:
    """The pushed rollout of ``cell`` from this process's paused prefix of its (configuration, step, phase,
    duration), made on first use with ``adjuster`` (module docstring). A :class:`~zmpmpc.studies.push_table.
    CountingAdjuster` handed in gets the counts of the rollout's own copy of the prefix's adjuster."""
    from zmpmpc.control.closed_loop import LoopRun
    from zmpmpc.control.controller import PatternController
    from zmpmpc.plants.hrp2.adapter import Hrp2Adapter

    key = (cell.adjuster, cell.step, cell.phase, cell.duration_fraction,
           tuple(getattr(cell, "start_offset", (0.0, 0.0))))
    got = _PREFIXES.get(key)
    if got is None:
        import copy

        wall0 = time.perf_counter()
        own = adjuster if isinstance(adjuster, str) else copy.deepcopy(adjuster)  # the caller's stays unused
        adapter = Hrp2Adapter(cfg, sim=sim, ik=ik)
        run = LoopRun(PatternController(plan, own, cfg.controller), adapter,
                      plan.t_end + cfg.settle_time, "mujoco", wall0=wall0)
        run.advance(run.tick_of(push.start))
        if len(_PREFIXES) >= 32:
            _PREFIXES.clear()
        got = _PREFIXES[key] = (run, adapter.save_state())
    base, saved = got
    twin = base.snapshot()
    if not base.ended:  # (a prefix that fell before the push ends every rollout alike)
        plant: Any = twin.plant  # the snapshot's copy of the Hrp2Adapter
        plant.restore_state(saved)
        plant.add_push(push)
        twin.advance()
    counted: Any = twin.controller.adjuster
    if hasattr(adjuster, "fallbacks") and hasattr(counted, "fallbacks"):
        adjuster.fallbacks.clear()
        adjuster.fallbacks.update(counted.fallbacks)
        adjuster.examples.clear()
        adjuster.examples.update(counted.examples)
    return twin.result()
