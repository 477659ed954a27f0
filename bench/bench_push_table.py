"""Wall time of the default LIPM push table (``zmpmpc push-table --plant lipm``), this tree against a
baseline source tree, measured one after the other in one run, and whether both reproduce
``docs/push_table/push_table.csv`` byte for byte.

    git archive eb39cd4 src | tar -x -C /tmp/base_tree      # e.g. the tree before the block loop
    .venv/bin/python bench/bench_push_table.py --baseline /tmp/base_tree/src --out bench/push_table.json
    (--python-block: also this tree with ZMPMPC_NO_KERNEL=1, the LIPM block in Python)

Each variant runs in its own process (``python -m zmpmpc.cli push-table``, PYTHONPATH set to the
tree's ``src``) with the same worker count, into a fresh directory (no checkpoint to resume from).
Rounds (``--repeats``) alternate which goes first so that load drifts hit both. Reported per run:
wall time and the CPU time of the process tree (user + system of the finished children: on a shared,
loaded machine the CPU time is the steadier measure of the work; wall = CPU / workers when idle).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import resource
import subprocess
import sys
import tempfile
import time
from _benchio import write_json  # bench/ is on sys.path for a script

ROOT = pathlib.Path(__file__).resolve().parents[1]


def one(src: pathlib.Path, workers: int, keep: pathlib.Path | None = None, name: str = "",
        extra_env: dict | None = None) -> dict:
    with tempfile.TemporaryDirectory(prefix="pt_") as d:
        env = dict(os.environ, PYTHONPATH=str(src), **(extra_env or {}))
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-m", "zmpmpc.cli", "push-table", "--plant", "lipm", "--out", d,
                            "--workers", str(workers)], env=env, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
        if p.returncode != 0:
            raise SystemExit(f"push-table failed with {src}: {p.stderr[-2000:]}")
        csv = (pathlib.Path(d) / "push_table.csv").read_bytes()
    if keep is not None:
        keep.mkdir(parents=True, exist_ok=True)
        (keep / f"{name.replace(' ', '_')}.csv").write_bytes(csv)
    same = csv == (ROOT / "docs" / "push_table" / "push_table.csv").read_bytes()
    return {"wall_s": wall, "cpu_s": cpu, "csv_identical_to_docs": same, "csv": csv.decode()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--baseline", type=pathlib.Path, required=True, help="the baseline tree's src directory")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--out", type=pathlib.Path, default=None)
    ap.add_argument("--keep", type=pathlib.Path, default=None, help="keep each variant's push_table.csv here")
    ap.add_argument("--python-block", action="store_true",
                    help="also run this tree with ZMPMPC_NO_KERNEL=1 (the Python block instead of the compiled one)")
    args = ap.parse_args(argv)
    res: dict = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(),
                 "load_before": os.getloadavg(), "workers": args.workers, "runs": []}
    variants = [("this tree", ROOT / "src", {}), ("baseline", args.baseline, {})]
    if args.python_block:
        variants.insert(1, ("this tree, Python block", ROOT / "src", {"ZMPMPC_NO_KERNEL": "1"}))
    for r in range(args.repeats):
        for name, src, env in (variants if r % 2 == 0 else variants[::-1]):
            row = {"variant": name, **one(src, args.workers, args.keep, name, env), "load": os.getloadavg()}
            res["runs"].append(row)
            print(json.dumps({k: v for k, v in row.items() if k != "csv"}), flush=True)
    csvs = {x["variant"]: x.pop("csv") for x in res["runs"]}
    res["csv_identical_to_baseline"] = all(c == csvs["baseline"] for c in csvs.values())
    for key in ("wall_s", "cpu_s"):
        best = {name: min(x[key] for x in res["runs"] if x["variant"] == name) for name, _, _ in variants}
        res[f"best_{key}"] = best
        res[f"speedup_{key}"] = best["baseline"] / best["this tree"]
        if args.python_block:
            res[f"speedup_{key}_python_block"] = best["baseline"] / best["this tree, Python block"]
    res["load_after"] = os.getloadavg()
    print(json.dumps(res, indent=2))
    write_json(args.out, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
