"""Figs. 11 and 13 on the LIPM plant: walking sideways and stepping in place with disturbances that
trigger each strategy (Sec. VII). The terrain edges of the paper's experiments incline the robot;
on the plant the same effect is a push during single support.

* ``fig11.png``: sideways walking (open/close, 0.1 m per cycle); an outward push during one step
  drives the generated ZMP beyond l_o, so the step is extended (marked 1, as in Fig. 11); an inward
  push during a later step drives it towards the next step, so the next footstep moves (marked 2).
  The grey band is the permissible lateral ZMP region of each single support (sole shrunk by
  0.03 m).
* ``fig13.png``: stepping in place with a forward and a sideward push; the permissible region is
  wide along x, so x needs only small footstep changes.

Each gait runs with ``all`` (both strategies) and with ``none``; the numbers say which survived.
"""

from __future__ import annotations

import pathlib

import numpy as np

from zmpmpc._style import pyplot, save

MARGIN = 0.03


def sideways_case(adjuster: str = "all"):
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.scenarios import PushSpec, sideways_walk

    plan = sideways_walk(n_cycles=4)
    pushes = [PushSpec(step=2, phase=0.4, fraction_bw=0.5, direction="outward"),
              PushSpec(step=5, phase=0.4, fraction_bw=0.5, direction="inward")]
    return plan, pushes, run(plan, adjuster, disturbances=[p.force(plan) for p in pushes])


def in_place_case(adjuster: str = "all"):
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.scenarios import PushSpec, stepping_in_place

    plan = stepping_in_place(n_walking_steps=8)
    pushes = [PushSpec(step=3, phase=0.4, fraction_bw=0.6, direction="forward"),
              PushSpec(step=6, phase=0.4, fraction_bw=0.5, direction="outward")]
    return plan, pushes, run(plan, adjuster, disturbances=[p.force(plan) for p in pushes])


def _shade(ax, res, axis: int, sole_half: float) -> None:
    plan = res.plan_final
    for n in range(plan.n_steps):
        if plan.is_double_support_step(n):
            continue
        a, b = plan.single_support_interval(n)
        c = plan.footsteps[n, axis]
        ax.fill_between([a, b], c - sole_half, c + sole_half, color="0.85", lw=0)


def _marks(ax, res, axis: int) -> dict:
    counts = {"duration": 0, "position": 0}
    seen = set()
    for c in res.cycles:
        if c.strategy in ("duration", "position"):
            counts[c.strategy] += 1
            key = (c.step, c.strategy)
            y = c.p_gen_next[axis]
            ax.plot(c.t, y, "o" if c.strategy == "duration" else "s", ms=3.5,
                    color="tab:blue" if c.strategy == "duration" else "tab:orange")
            if key not in seen:
                seen.add(key)
                ax.annotate("1" if c.strategy == "duration" else "2", (c.t, y), xytext=(4, 6),
                            textcoords="offset points", fontsize=9, fontweight="bold")
    return counts


def _plot(plt, res, none_res, axis_list, title, path, sole) -> dict:
    fig, axes = plt.subplots(len(axis_list), 1, figsize=(6.6, 2.6 * len(axis_list)), sharex=True, squeeze=False)
    out = {}
    for ax, axis in zip(axes[:, 0], axis_list):
        half = (sole.width if axis == 1 else sole.length) / 2 - MARGIN
        _shade(ax, res, axis, half)
        ax.plot(res.t, res.zmp_designed[:, axis], color="tab:green", lw=1, label="designed (after changes)")
        ax.plot(res.t, res.zmp_generated[:, axis], color="tab:red", lw=1, label="generated")
        ax.plot(res.t, res.zmp_measured[:, axis], color="k", lw=0.6, alpha=0.6, label="measured")
        out["xy"[axis]] = _marks(ax, res, axis)
        ax.set_ylabel(f"{'xy'[axis]} [m]")
    axes[0, 0].set_title(title + f"  (all: {res.status}, none: {none_res.status})", fontsize=9)
    axes[0, 0].legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("t [s]  (grey: permissible region; 1 = step extended, 2 = next step moved)")
    save(fig, path)
    return out


def _numbers(res, none_res) -> dict:
    s = res.summary()
    return {
        "status_all": res.status, "status_none": none_res.status, "reason_none": none_res.reason,
        "strategies": s["strategies"], "total_extension_s": s["total_extension_s"],
        "footstep_changes": s["footstep_changes"], "swing_reduction_m": s["swing_reduction_m"],
        "final_footstep_offsets_m": float(
            np.abs(res.plan_final.footsteps[:, :2] - res.plan_initial.footsteps[:, :2]).max()),
    }


def make(out_dir: pathlib.Path) -> dict:
    from zmpmpc.footsteps import Sole

    out_dir = pathlib.Path(out_dir)
    plt = pyplot()
    sole = Sole()
    _, _, side_all = sideways_case("all")
    _, _, side_none = sideways_case("none")
    m11 = _plot(plt, side_all, side_none, [1], "Fig. 11 (plant): walking sideways, outward then inward push",
                out_dir / "fig11.png", sole)
    _, _, ip_all = in_place_case("all")
    _, _, ip_none = in_place_case("none")
    m13 = _plot(plt, ip_all, ip_none, [0, 1], "Fig. 13 (plant): stepping in place, forward then outward push",
                out_dir / "fig13.png", sole)
    return {
        "png": ["fig11.png", "fig13.png"],
        "fig11": _numbers(side_all, side_none) | {"marks": m11},
        "fig13": _numbers(ip_all, ip_none) | {"marks": m13},
    }
