"""The full f4's structured active-set solver against an earlier version of it, interleaved per problem in one
process (so both see the same machine load).

    git show 5514ec3:src/zmpmpc/formulations/mpc_active_set.py > /tmp/base_aset.py
    .venv/bin/python bench/bench_active_set_vs_base.py --base-module /tmp/base_aset.py [--cycles 40 --passes 3]

Problems: the first ``--cycles`` solving f4 cycles of ``tests/data/qp_cycles.npz`` posed without blocking
(``MPCFormulation(duration=True, n_blocks=160, stride=1)``, 324 variables, ~400 rows), as in
``bench_full_f4.py``. Each pass replays them in order through both solvers (each carrying its own active set,
from an empty one at the start of the pass), alternating base / this per problem; per problem the fastest
pass counts. The earlier module is loaded from its file (it imports only ``zmpmpc.qp``). Printed: median, p99
and max of the per-problem times, the number of answers that pass ``zmpmpc.qp.solve.check``, the median
per-problem ratio this / base and the largest |x this - x base|.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import pathlib
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from _benchio import write_json  # noqa: E402 - bench/ is on sys.path for a script

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def run(base_module: pathlib.Path, n_cycles: int, passes: int) -> dict:
    from record_qp_cycles import load

    from zmpmpc.adjusters.analytic import AnalyticSettings
    from zmpmpc.formulations.mpc import MPCFormulation, MPCWeights
    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC, row_codes
    from zmpmpc.qp.solve import check

    spec = importlib.util.spec_from_file_location("base_active_set", base_module)
    if spec is None or spec.loader is None:
        raise ValueError(f"--base-module: cannot load {base_module}")
    base = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(base)
    ctxs = load(HERE.parent / "tests" / "data" / "qp_cycles.npz", "f4")[:n_cycles]
    f = MPCFormulation(duration=True, weights=MPCWeights(w_slack=1e4), landing_area=AnalyticSettings().landing_area,
                       n_blocks=160, stride=1)
    posed = [f.build(c) for c in ctxs]
    maps = f._maps(ctxs[0].gains)
    k = 2 * maps.nb
    keys = [row_codes(po.data, int(round(c.t / c.gains.T))) for po, c in zip(posed, ctxs)]
    P0, n = posed[0].problem.P[:k, :k], posed[0].problem.n
    solvers = {"base": base.ActiveSetMPC(P0, n, block_token=maps), "this": ActiveSetMPC(P0, n, block_token=maps)}
    t = {s: np.full((passes, len(posed)), np.inf) for s in solvers}
    found = {s: 0 for s in solvers}
    xs: dict = {s: [] for s in solvers}
    for p in range(passes):
        for s in solvers.values():
            s.reset()
        for i, (po, kk) in enumerate(zip(posed, keys)):
            for name, s in solvers.items():
                t0 = time.perf_counter()
                raw = s.solve(po.problem, kk)
                t[name][p, i] = time.perf_counter() - t0
                found[name] += check(po.problem, raw, name).found
                if p == 0:
                    xs[name].append(raw.x)
    out: dict = {"machine": f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}", "problems": len(posed),
                 "passes": passes, "base_module": str(base_module)}
    best = {s: 1e6 * t[s].min(axis=0) for s in solvers}
    for s in solvers:
        out[s] = {"median_us": float(np.median(best[s])), "p99_us": float(np.percentile(best[s], 99)),
                  "max_us": float(best[s].max()), "found": found[s], "solves": passes * len(posed)}
    out["ratio_this_over_base_median"] = float(np.median(best["this"] / best["base"]))
    out["max_abs_x_diff"] = float(max(np.abs(a - b).max() for a, b in zip(xs["base"], xs["this"])))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--base-module", type=pathlib.Path, required=True,
                    help="an earlier src/zmpmpc/formulations/mpc_active_set.py (git show <commit>:<path> > file)")
    ap.add_argument("--cycles", type=int, default=40)
    ap.add_argument("--passes", type=int, default=3)
    ap.add_argument("--out", type=pathlib.Path, default=None)
    args = ap.parse_args(argv)
    if args.cycles < 1 or args.passes < 1:
        raise ValueError(f"--cycles and --passes must be >= 1, got {args.cycles}, {args.passes}")
    res = run(args.base_module, args.cycles, args.passes)
    print(json.dumps(res, indent=2))
    write_json(args.out, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
