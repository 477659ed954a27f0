"""What limits the in-place family at 28 mm (issue 22; docs/experiments.md, "Which foot is the default"):
diagnostic logs (:func:`zmpmpc.studies.diagnose.diagnose`, every 10 ms) of terrain-table layouts, one
line per (foot, configuration, seed) with

* ``line``: the share of the single-support records whose real contact hull (the sole contact points
  carrying >= 1 N) is narrower than 5 mm (a line: the sole rolled onto the tile's edge), and the same
  share over the in-place steps (t >= 2.6 s) only;
* ``est_err``: |c_est - c_true| in the plan's support-anchored frame (mm), median over the run and the
  largest in the last 0.5 s before the end;
* ``err_10mm``: the first time |c_est - c_true| exceeds 10 mm (s; the estimate losing the body, or the fall
  beginning);
* ``pd_margin``: the median margin (mm, positive inside) of the stabiliser's demanded ZMP p_d in the real
  contact hull over the single-support records of the in-place steps; ``pm_margin`` the same for the
  measured (F/T) ZMP;
* ``changes``: the adjuster's cycles that moved a footstep / extended a step, and the time of the first.

    python bench/foot_inplace.py --foot stiff --configs offline,all --seeds 6,10,13,14,17,18 [--height 28]
        [--config FILE.toml] [--out FILE.jsonl]
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib

import numpy as np


def hull_width(h: np.ndarray) -> float:
    """The smallest width of the convex polygon ``h`` (n, 2): min over its edges of the largest distance of
    a vertex from the edge's line (0 for fewer than 3 points)."""
    if len(h) < 3:
        return 0.0
    best = math.inf
    for i in range(len(h)):
        a, b = h[i], h[(i + 1) % len(h)]
        e = b - a
        n = np.hypot(*e)
        if n < 1e-12:
            continue
        r = h - a
        d = np.abs(e[0] * r[:, 1] - e[1] * r[:, 0]) / n
        best = min(best, float(d.max()))
    return best


def summarise(res, rows, t_in_place: float = 2.6) -> dict:
    single = [r for r in rows if r["contact"] in ("left", "right")]
    sin = [r for r in single if r["t"] >= t_in_place]
    line = [hull_width(r["hull"]) < 0.005 for r in single]
    line_in = [hull_width(r["hull"]) < 0.005 for r in sin]
    err = np.array([np.hypot(*(r["c_est"] - r["c_true"])) for r in rows])
    t = np.array([r["t"] for r in rows])
    late = err[t >= t[-1] - 0.5] if len(t) else err
    e10 = next((float(tt) for tt, e in zip(t, err) if e > 0.01), None)
    pdm = [r["margin_demanded"] for r in sin if np.isfinite(r["margin_demanded"])]
    pmm = [r["margin_measured"] for r in sin if np.isfinite(r["margin_measured"])]
    pos = [c for c in res.cycles if np.any(np.asarray(c.applied_delta) != 0)]
    dur = [c for c in res.cycles if c.extension_samples > 0]
    first = min([c.t for c in pos + dur], default=None)
    return {
        "walked": bool(res.survived), "t_end_s": round(float(res.t_end), 3),
        "line_share": round(float(np.mean(line)), 3) if line else None,
        "line_share_in_place": round(float(np.mean(line_in)), 3) if line_in else None,
        "est_err_median_mm": round(1000 * float(np.median(err)), 2),
        "est_err_last_0.5s_max_mm": round(1000 * float(late.max()), 2) if len(late) else None,
        "err_10mm_t_s": None if e10 is None else round(e10, 3),
        "pd_margin_median_mm": round(1000 * float(np.median(pdm)), 1) if pdm else None,
        "pm_margin_median_mm": round(1000 * float(np.median(pmm)), 1) if pmm else None,
        "cycles_position": len(pos), "cycles_duration": len(dur),
        "first_change_t_s": None if first is None else round(float(first), 3),
        "max_footstep_change_m": round(float(res.summary()["max_footstep_change_m"]), 4),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--foot", default="stiff")
    ap.add_argument("--configs", default="offline,all")
    ap.add_argument("--seeds", default="6,10,13,14,17,18")
    ap.add_argument("--height", type=float, default=28.0, help="edge height [mm]")
    ap.add_argument("--config", default=None, help="a TOML file whose [walk] changes every run (as --config)")
    ap.add_argument("--out", type=pathlib.Path, default=None, help="append one JSON line per run")
    a = ap.parse_args()
    from zmpmpc.studies.diagnose import diagnose
    from zmpmpc.studies.terrain_table import draw_layout

    over: dict = {} if a.foot == "rigid" else {"foot": a.foot}
    if a.config:
        from zmpmpc.commands.reproduce import _walk_changes

        over = {**_walk_changes(a.config), **over}
    for seed in (int(s) for s in a.seeds.split(",")):
        layout = draw_layout("in_place", seed)
        for conf in a.configs.split(","):
            res, rows = diagnose("fig13", conf, terrain=layout.terrain(a.height / 1000), every=10,
                                 walk_config=over or None)
            rec = {"foot": a.foot, "configuration": conf, "seed": seed, "height_mm": a.height,
                   "config": a.config or "", "params": layout.params, **summarise(res, rows)}
            print(json.dumps(rec), flush=True)
            if a.out is not None:
                with a.out.open("a") as fh:
                    fh.write(json.dumps(rec) + "\n")


if __name__ == "__main__":
    main()
