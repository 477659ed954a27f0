"""Per-tick cost of the robot's 1 ms layer, two trees side by side: ``python bench/bench_layer_ab.py PAIRS BASE THIS``
(BASE, THIS: checkouts, e.g. ``git archive <commit> | tar -x -C DIR``; the same tree twice is the A/A check of
the set-up's bias). One persistent worker process per tree (``--worker``: a warm-up walk, then a 2-step
forward_0.2 walk with `all` per request, on its own Hrp2Sim and WholeBodyIK) runs alternately with the other,
the order swapped every pair; per walk the CPU time per tick (``time.process_time``), the wall time per tick and
the adapter's component timings. Prints the medians, the minima and the median of the pair ratios THIS / BASE
with its quartiles (docs/wholebody.md, the 1 ms layer as one object)."""

import json
import os
import statistics
import subprocess
import sys
import time

KEYS = ("cpu", "wall", "physics", "estimator", "stabilizer", "ik", "logging")


def worker() -> None:
    from zmpmpc.plants.hrp2.adapter import WalkConfig, walk
    from zmpmpc.plants.hrp2.ik import WholeBodyIK
    from zmpmpc.plants.hrp2.sim import Hrp2Sim
    from zmpmpc.studies.gaits import gait

    sim, ik = Hrp2Sim(), WholeBodyIK()
    plan = gait("forward_0.2", 2)
    walk(plan, "all", config=WalkConfig(), sim=sim, ik=ik)  # warm-up
    print("ready", flush=True)
    for _ in sys.stdin:
        c0, w0 = time.process_time(), time.perf_counter()
        r = walk(plan, "all", config=WalkConfig(), sim=sim, ik=ik)
        c1, w1 = time.process_time(), time.perf_counter()
        n = len(r.t)
        row = {"cpu": (c1 - c0) / n * 1e3, "wall": (w1 - w0) / n * 1e3}
        row.update({k: v / n * 1e3 for k, v in r.timings.items()})
        print(json.dumps(row), flush=True)


def main() -> None:
    pairs, trees = int(sys.argv[1]), {"base": sys.argv[2], "this": sys.argv[3]}
    procs = {}
    for tag, tree in trees.items():
        env = dict(os.environ, PYTHONPATH=os.path.join(os.path.abspath(tree), "src"))
        procs[tag] = subprocess.Popen([sys.executable, os.path.abspath(__file__), "--worker"], env=env,
                                      stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        if procs[tag].stdout.readline().strip() != "ready":
            raise RuntimeError(f"the worker of {tree} did not start")
    res: dict[str, list] = {t: [] for t in trees}
    for i in range(pairs):
        for tag in (("base", "this") if i % 2 == 0 else ("this", "base")):
            p = procs[tag]
            p.stdin.write("go\n")
            p.stdin.flush()
            res[tag].append(json.loads(p.stdout.readline()))
    for p in procs.values():
        p.stdin.close()
        p.wait()
    for key in KEYS:
        ratios = [b[key] / a[key] for a, b in zip(res["base"], res["this"])]
        print(key, "ms/tick median", {t: round(statistics.median(r[key] for r in res[t]), 4) for t in trees},
              "min", {t: round(min(r[key] for r in res[t]), 4) for t in trees},
              "pair ratio this/base median", round(statistics.median(ratios), 4),
              "quartiles", [round(q, 4) for q in statistics.quantiles(ratios, n=4)])
    print("load average", os.getloadavg())


if __name__ == "__main__":
    worker() if "--worker" in sys.argv else main()
