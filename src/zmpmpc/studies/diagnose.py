"""Diagnostic logs of a robot experiment run (docs/experiments.md, the diagnosis of the falls).

:func:`diagnose` walks one configuration of an experiment (:mod:`zmpmpc.studies.experiments`)
with an :class:`~zmpmpc.plants.hrp2.adapter.Hrp2Adapter` that also records, every ``every`` ms, in the
plan's support-anchored frame of the estimate (the frame the pattern and the stabiliser work in,
``WalkConfig.estimate_frame = 'support'``: world positions shifted by delta = sum_f w_f
(p_plan,f - p_est,f)):

* the estimated CoM position and velocity and MuJoCo's true ones (truth shifted by the same delta),
  so their difference is the estimation error;
* the true capture point xi = c + c' / omega (omega = sqrt(g / h), the LIPM of Eq. (1));
* the demanded ZMP p_d (the stabiliser's output, clipped to the plan's support polygon) and the
  measured (F/T) ZMP; the generated ZMP is the run's ``zmp_generated``;
* the real contact polygon: the convex hull of the sole contact points carrying >= 1 N
  (:func:`zmpmpc.plants.hrp2.sim.support_polygon`), and the margins of p_d and of the measured ZMP in it
  (:func:`zmpmpc.plants.hrp2.sim.polygon_margin`: positive inside);
* the IK's CoM target, the contact state and the landing correction c of each sole.

Only for analysis: the logging costs a convex hull per record (MuJoCo's contacts), nothing of it
enters the loop.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from zmpmpc._validate import integer_in


def diagnose(name: str, configuration: str, terrain: Any = None, every: int = 10,
             walk_config: dict[str, Any] | None = None, short: bool = False) -> tuple[Any, list[dict[str, Any]]]:
    """Walk experiment ``name`` ('fig11', 'fig13', 'fig15') with ``configuration`` ('offline',
    'shift', 'all', 'qp') over ``terrain`` (a :func:`zmpmpc.plants.hrp2.sim.preset` name, default the
    experiment's, or a :class:`~zmpmpc.plants.hrp2.sim.Terrain`, e.g. a terrain-table layout) and return
    the :class:`~zmpmpc.control.closed_loop.RunResult` and one record per
    ``every`` ms (module docstring; keys ``t``, ``contact``, ``c_est``, ``v_est``, ``c_true``,
    ``v_true``, ``xi_true``, ``p_demanded``, ``p_measured`` (None without contact), ``hull`` (n, 2),
    ``margin_demanded``, ``margin_measured`` (NaN without a polygon of area), ``com_target``,
    ``delta``, ``c_swing``). ``walk_config``: :class:`~zmpmpc.plants.hrp2.adapter.WalkConfig` fields;
    ``short``: the experiment's short plan."""
    from zmpmpc.control.closed_loop import closed_loop
    from zmpmpc.control.controller import PatternController
    from zmpmpc.studies.push_table import make_adjuster
    from zmpmpc.plants.hrp2.sim import polygon_margin, preset, support_polygon
    from zmpmpc.studies.experiments import CONFIGURATIONS, experiment
    from zmpmpc.plants.hrp2.adapter import Hrp2Adapter, WalkConfig

    exp = experiment(name)
    if configuration not in CONFIGURATIONS:
        raise ValueError(f"configuration must be one of {', '.join(CONFIGURATIONS)}, got {configuration!r}")
    every = integer_in("every", every, 1, 1000)
    over = dict(walk_config or {})
    if "regenerate" in over:
        raise ValueError(f"walk_config must not set 'regenerate' (the configuration does), got {over!r}")
    if configuration == "offline":
        cfg, adjuster = WalkConfig.of(regenerate=False, **over), "none"
    else:
        cfg, adjuster = (WalkConfig.of(**over) if over else WalkConfig()), make_adjuster(configuration)
    rows: list[dict[str, Any]] = []

    class _Logged(Hrp2Adapter):
        def apply(self, k: int, ref: Any) -> None:
            # after the tick's control step (estimate, stabiliser, IK, its logs), before the physics step
            super().apply(k, ref)
            if k % every:
                return
            sim, d = self.sim, np.array(self.delta, float)
            hull = support_polygon(sim)
            hull = hull + d if len(hull) else hull
            raw: Any = self.p_raw  # (the adapter's per-tick state, set in its methods)
            pm = None if raw is None else np.array(raw, float)
            tick = self.tick_values()  # this tick's logged values (in the arrays only after the run)
            pd = np.array(tick["zmp_demanded"], float)
            c, v = sim.com()[:2] + d, sim.com_velocity()[:2]
            area = len(hull) >= 3
            rows.append({
                "t": self.time, "contact": self.est.contact,
                "c_est": np.array(self.c_now, float), "v_est": np.array(self._v_xy, float),
                "c_true": c, "v_true": v, "xi_true": c + v / self.omega,
                "p_demanded": pd, "p_measured": pm, "hull": hull,
                "margin_demanded": polygon_margin(pd, hull) if area else math.nan,
                "margin_measured": polygon_margin(pm, hull) if area and pm is not None else math.nan,
                "com_target": np.array(tick["com_target"], float), "delta": d,
                "c_swing": {f: tuple(self.c_swing[f]) for f in ("left", "right")},
            })

    if cfg.estimator != "measured":
        raise ValueError(f"walk_config: diagnose needs estimator='measured', got {cfg.estimator!r}")
    plan = exp.plan(short)
    controller = PatternController(plan, adjuster, cfg.controller)
    adapter = _Logged(cfg, terrain=preset(exp.terrain if terrain is None else terrain) if not hasattr(terrain, "tiles")
                      else terrain)
    res = closed_loop(controller, adapter, plan.t_end + cfg.settle_time, "mujoco")
    return res, rows
