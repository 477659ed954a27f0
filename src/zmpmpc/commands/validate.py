"""``zmpmpc validate sensitivities --out DIR``: alpha/beta by FD and QP vs analytic."""

from __future__ import annotations

import argparse
import json


def _run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from zmpmpc.commands import rounded
    from zmpmpc.validation.sensitivities import run, sweep_sizes

    with tqdm(total=sum(sweep_sizes(args.quick)), desc="validate sensitivities", unit="cell",
              disable=args.no_progress) as bar:
        res = run(args.out, solver=args.solver, quick=args.quick, progress=bar.update)
    print(json.dumps(rounded({k: v for k, v in res.items() if isinstance(v, (int, float))}), indent=2))
    print(f"wrote {args.out}/sensitivities.json, mpc_sweep.json, qp_vs_analytic.png (QP in f3/f4's models vs "
          f"analytic) and sensitivities.png (FD, f5)")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("validate", help="validation sweeps (alpha/beta sensitivities)")
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    s = sub.add_parser("sensitivities", help="alpha/beta: finite differences, QP in f3/f4's models vs analytic, f5")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--solver", default="qpsolvers:daqp", help="QP solver (zmpmpc.qp.available_solvers())")
    s.add_argument("--quick", action="store_true", help="fewer sweep points")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.set_defaults(run=_run)
