"""Cost of one PlaCo IK solve, of one 20 ms generation cycle, and the real-time factor of the
whole pattern -> IK -> MuJoCo loop.  ``python bench/bench_wholebody.py [--out FILE.json]``"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from zmpmpc.wholebody.ik import WholeBodyIK, foot_transform
from zmpmpc.wholebody.walk import WalkConfig, walk, walk_plan


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    ik = WholeBodyIK()
    Tr = foot_transform(np.array([0.0, -0.095, 0.0]))
    n = 2000
    t0 = time.perf_counter()
    for i in range(n):  # a moving target, 1 iteration each (the walk's use)
        s = i / n
        ik.solve(np.array([0.02 * s, 0.05 * s, 0.81]), foot_transform(np.array([0.1 * s, 0.095, 0.03 * s])), Tr)
    ik_ms = (time.perf_counter() - t0) / n * 1e3
    out = {"ik_solve_ms": ik_ms}
    for name, cfg, adj in (("offline", WalkConfig.of(regenerate=False), "none"), ("online_all", WalkConfig(), "all")):
        r = walk(walk_plan(), adj, config=cfg)
        out[name] = {"status": r.status, "sim_time_s": r.sim_time, "wall_time_s": r.wall_time,
                     "real_time_factor": r.sim_time / r.wall_time,
                     "cycle_ms_median": float(np.median(r.cycle_times) * 1e3) if r.cycle_times.size else None,
                     "ik_ms_per_step": r.ik_time / (r.sim_time / 0.001) * 1e3}
    print(json.dumps(out, indent=2))
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
