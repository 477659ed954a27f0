"""The LIPM closed loop's real-time factor of this tree against another source tree, side by side.

    .venv/bin/python bench/bench_online_vs_base.py --baseline /tmp/base/src [--rounds 3] [--repeats 5]

(the baseline e.g. from ``git archive <commit> | tar -x -C /tmp/base``). Each round runs, for each
tree in turn, one subprocess with ``PYTHONPATH`` set to that tree, which times ``--repeats`` runs of
each default walk (the 9.1 s forward walk with ``all``, ``none``, offline; the push-table walk pushed
forward at 0.5 bw with ``all``) after one warm-up run, and reports simulated / wall time of its
fastest run and of its first (cold) run; the rounds alternate the trees so both see the same machine
load. Per tree and walk the best over the rounds is kept, and per round the ratio this / baseline of
the two neighbouring subprocesses; the best-over-rounds ratio and the median of the per-round ratios
are printed with the load average before and after (the machine is shared: read the ratios; the
median of the paired rounds is the steadier one when the load changes during the run).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys

from _benchio import write_json

CHILD = r"""
import json, sys, time
t_import = time.perf_counter()
from zmpmpc.plants.lipm.adapter import LoopConfig, run
from zmpmpc.studies.scenarios import PushSpec, forward_walk, push_plan
walk, pp = forward_walk(6), push_plan()
force = [PushSpec(fraction_bw=0.5).force(pp)]
cases = {"all": (walk, "all", [], LoopConfig()), "none": (walk, "none", [], LoopConfig()),
         "offline": (walk, "none", [], LoopConfig.of(regenerate=False)),
         "all, pushed": (pp, "all", force, LoopConfig())}
out, cold = {}, {}
for i in range(int(sys.argv[1]) + 1):
    for name, (plan, adj, dist, loop) in cases.items():
        t0 = time.perf_counter()
        r = run(plan, adj, loop=loop, disturbances=dist)
        x = (r.t_end - r.t[0]) / (time.perf_counter() - t0)
        if i == 0:
            cold[name] = x  # the first run of the process (nothing cached yet but the compiled kernel)
        else:
            out[name] = max(out.get(name, 0.0), x)
print(json.dumps({"best": out, "cold": cold}))
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", type=pathlib.Path, required=True, help="the other tree's src/ folder")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", type=pathlib.Path, default=None)
    args = ap.parse_args(argv)
    here = pathlib.Path(__file__).resolve().parents[1] / "src"
    trees = {"this": str(here), "baseline": str(args.baseline.resolve())}
    res: dict = {k: {"best": {}, "cold": {}} for k in trees}
    rounds: list[dict] = []
    load_before = os.getloadavg()
    for _ in range(args.rounds):
        rounds.append({})
        for name, src in trees.items():
            env = dict(os.environ, PYTHONPATH=src)
            p = subprocess.run([sys.executable, "-c", CHILD, str(args.repeats)], env=env, capture_output=True,
                               text=True, check=True)
            o = json.loads(p.stdout)
            rounds[-1][name] = o["best"]
            for kind in ("best", "cold"):
                for k, v in o[kind].items():
                    res[name][kind][k] = max(res[name][kind].get(k, 0.0), v)
    out = {"load_before": load_before, "load_after": os.getloadavg(), "rounds": args.rounds,
           "repeats": args.repeats, "sim_over_wall": res,
           "ratio_best": {k: res["this"]["best"][k] / res["baseline"]["best"][k] for k in res["this"]["best"]},
           "ratio_cold": {k: res["this"]["cold"][k] / res["baseline"]["cold"][k] for k in res["this"]["cold"]},
           "ratio_per_round": {k: [r["this"][k] / r["baseline"][k] for r in rounds] for k in res["this"]["best"]},
           "rounds_sim_over_wall": rounds}
    out["ratio_median_of_rounds"] = {k: statistics.median(v) for k, v in out["ratio_per_round"].items()}
    for k in res["this"]["best"]:
        print(f"{k:12s} this {res['this']['best'][k]:6.1f}x  baseline {res['baseline']['best'][k]:6.1f}x  "
              f"ratio {out['ratio_best'][k]:.2f}, median of rounds {out['ratio_median_of_rounds'][k]:.2f}   "
              f"(cold first run: {res['this']['cold'][k]:6.1f}x vs "
              f"{res['baseline']['cold'][k]:6.1f}x)")
    print(f"load average before {load_before}, after {out['load_after']}")
    write_json(args.out, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
