"""Do zmpmpc's solver harness and qpbenchmark agree on the recorded test set?

    .venv/bin/python bench/qpbench/compare.py --qpbenchmark docs/qp_bench/qpbenchmark/zmpmpc_closed_loop.csv \
        --out docs/qp_bench/qpbenchmark/compare.md

Reads qpbenchmark's results (``default`` settings) and solves the same problems
(``zmpmpc_closed_loop.load_npz`` of ``docs/qp_bench/problems``) with zmpmpc's harness
(``zmpmpc.qp.solve_problem(problem, "qpsolvers:<solver>")``, cold, the wall time of the qpsolvers
call, the residual check of ``solve_problem``) right after, ``--repeats`` times each (median).
Per solver and per group of problems (f5; the reduced MPC f2-f4; the full f4): success, median
runtime of both, their ratio, and the rank of each solver by median; the Spearman correlation of
the two rankings. Both measure the same thing (one qpsolvers call per problem), so on an idle
machine the medians should agree within the noise of a run (a few tens of percent on 2 shared
cores) and the rankings should match except between solvers within that noise of each other.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import sys

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

GROUPS = {"f5": lambda n: n.startswith("f5"),
          "reduced MPC (f2-f4)": lambda n: "full" not in n and not n.startswith("f5"),
          "full f4": lambda n: "full" in n, "all": lambda n: True}


def _rank(values: dict[str, float]) -> dict[str, int]:
    order = sorted(values, key=lambda k: values[k])
    return {k: i + 1 for i, k in enumerate(order)}


def _spearman(a: dict[str, int], b: dict[str, int]) -> float:
    keys = sorted(set(a) & set(b))
    if len(keys) < 2:
        return float("nan")
    x, y = np.array([a[k] for k in keys], float), np.array([b[k] for k in keys], float)
    return float(np.corrcoef(x, y)[0, 1])


def main(argv=None) -> int:
    from zmpmpc_closed_loop import PROBLEMS

    from zmpmpc.qp import Problem, solve_problem

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--qpbenchmark", type=pathlib.Path, required=True, help="qpbenchmark results CSV")
    ap.add_argument("--out", type=pathlib.Path, required=True)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    qb: dict[tuple[str, str], tuple[float, bool]] = {}
    with open(args.qpbenchmark) as fh:
        for r in csv.DictReader(fh):
            if r["settings"] == "default":
                qb[(r["problem"], r["solver"])] = (1e6 * float(r["runtime"]), r["found"] == "True")
    solvers = sorted({s for _, s in qb})
    problems = {f"{p.parent.name}_{p.stem}": Problem.from_npz(p) for p in sorted(PROBLEMS.glob("*/*.npz"))}
    ours: dict[tuple[str, str], tuple[float, bool]] = {}
    for name, pr in problems.items():
        for s in solvers:
            ts, found = [], False
            for _ in range(args.repeats):
                sol = solve_problem(pr, f"qpsolvers:{s}")
                ts.append(1e6 * sol.solve_time_s)
                found = sol.found
            ours[(name, s)] = (float(np.median(ts)), found)
    lines = ["| group | solver | qpbenchmark success | zmpmpc success | qpbenchmark median us | zmpmpc median us | "
             "ratio zmpmpc / qpbenchmark | rank qpbenchmark | rank zmpmpc |", "|---|---|---|---|---|---|---|---|---|"]
    summary = []
    for group, sel in GROUPS.items():
        names = [n for n in problems if sel(n)]
        med_q, med_o = {}, {}
        for s in solvers:
            tq = [qb[(n, s)][0] for n in names if (n, s) in qb]
            to = [ours[(n, s)][0] for n in names]
            med_q[s], med_o[s] = float(np.median(tq)), float(np.median(to))
        rq, ro = _rank(med_q), _rank(med_o)
        for s in sorted(solvers, key=lambda k: rq[k]):
            sq = np.mean([qb[(n, s)][1] for n in names if (n, s) in qb])
            so = np.mean([ours[(n, s)][1] for n in names])
            lines.append(f"| {group} | {s} | {sq:.2f} | {so:.2f} | {med_q[s]:.0f} | {med_o[s]:.0f} | "
                         f"{med_o[s] / med_q[s]:.2f} | {rq[s]} | {ro[s]} |")
        summary.append(f"* {group} ({len(names)} problems): Spearman rank correlation {_spearman(rq, ro):.2f}; "
                       f"fastest by median: qpbenchmark {min(med_q, key=med_q.get)}, "
                       f"zmpmpc {min(med_o, key=med_o.get)}; median ratio zmpmpc / qpbenchmark over solvers "
                       f"{np.median([med_o[s] / med_q[s] for s in solvers]):.2f}")
    text = ("# zmpmpc harness vs qpbenchmark on the recorded test set\n\n"
            "Written by `bench/qpbench/compare.py` (see its docstring); the qpbenchmark report is "
            "`zmpmpc_closed_loop.md` beside this file.\n\n" + "\n".join(summary) + "\n\n" + "\n".join(lines) + "\n")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
