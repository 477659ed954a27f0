"""The robot push table's cost, estimated from a sample of its cells (``python bench/bench_robot_push_time.py
[--tol 0.03125] [--base DIR] [--out FILE.json]``).

One cell per configuration of the default robot table (7 rows), each at another (direction, phase) of the
grid (row i: direction i mod 4, phase i mod 3), bisected as ``zmpmpc push-table --plant mujoco`` does it
(:func:`zmpmpc.studies.push_table.bisect_cell`, on [0, 1] bw to ``tol``) in one process, one worker: the CPU
and wall time per cell and per rollout. The full table (84 cells) is estimated as 84 x the mean CPU time per
cell (the per-worker unpushed rollouts included), over 2 workers: ``full_table_min_2_workers`` (on 2 free
cores; the machine's other load adds to the wall time). ``--base DIR``: the same cells with ``DIR/src``
first on the path in a subprocess, alternately with this tree, and the ratio base / this."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time


def sample(tol: float) -> dict:
    from zmpmpc.studies.push_table import DIRECTIONS, MUJOCO_CONFIGURATIONS, PHASES, Cell, bisect_cell

    rows = []
    for i, adj in enumerate(MUJOCO_CONFIGURATIONS):
        cell = Cell(DIRECTIONS[i % len(DIRECTIONS)], float(PHASES[i % len(PHASES)]), adj, tol=tol, upper=1.0,
                    plant="mujoco")
        c0, w0 = time.process_time(), time.perf_counter()
        r = bisect_cell(cell)
        rows.append({"direction": cell.direction, "phase": cell.phase, "adjuster": adj, "max_push_bw": r.max_push_bw,
                     "rollouts": r.rollouts, "cpu_s": time.process_time() - c0, "wall_s": time.perf_counter() - w0})
    cpu = [r["cpu_s"] for r in rows]
    n_cells = len(DIRECTIONS) * len(PHASES) * len(MUJOCO_CONFIGURATIONS)
    return {"tol": tol, "cells": rows, "cpu_s_per_cell_mean": statistics.mean(cpu),
            "cpu_s_per_rollout_mean": sum(cpu) / sum(r["rollouts"] for r in rows),
            "full_table_cells": n_cells,
            "full_table_min_2_workers": statistics.mean(cpu) * n_cells / 2 / 60, "load_average": os.getloadavg()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--tol", type=float, default=1 / 32)
    ap.add_argument("--base", default=None)
    ap.add_argument("--rounds", type=int, default=1)
    ap.add_argument("--out", default=None)
    ap.add_argument("--child", action="store_true")
    args = ap.parse_args()
    if args.child or args.base is None:
        out = sample(args.tol)
    else:
        here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")
        runs: dict[str, list] = {"base": [], "this": []}
        for _ in range(args.rounds):
            for tag, src in (("base", os.path.join(args.base, "src")), ("this", here)):
                env = dict(os.environ, PYTHONPATH=os.path.abspath(src))
                p = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", "--tol", str(args.tol)],
                                   env=env, capture_output=True, text=True, check=True)
                runs[tag].append(json.loads(p.stdout.strip().splitlines()[-1]))
        med = {t: statistics.median(r["cpu_s_per_cell_mean"] for r in v) for t, v in runs.items()}
        out = {"runs": runs, "cpu_s_per_cell_median": med, "ratio_base_over_this": med["base"] / med["this"],
               "full_table_min_2_workers": {t: m * runs[t][0]["full_table_cells"] / 2 / 60 for t, m in med.items()}}
    print(json.dumps(out))
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
