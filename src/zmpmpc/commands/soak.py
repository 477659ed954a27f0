"""``zmpmpc soak --n 1000 --out DIR``: randomized rollouts of the closed loop on the LIPM plant (random plans,
pushes, plant lag and noise, every adjuster, injected adjuster and solver failures), each checked against a
ground-truth rerun without fall criteria. Writes DIR/soak.csv (one line per rollout, resumable) and
DIR/soak.json (runs, crashes, nans, undetected_falls, false_falls, faults caught, decision times)."""

from __future__ import annotations

import argparse
import json


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser("soak", help="randomized soak of the closed loop (crashes, NaNs, undetected falls)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=1000, help="rollouts (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="base seed (default: %(default)s)")
    p.add_argument("--fault-rate", type=float, default=0.05,
                   help="probability of an injected adjuster / solver failure per call (default: %(default)s)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--out", default="out/soak", help="output folder (default: %(default)s)")
    from zmpmpc.commands._config import add_config_option

    add_config_option(p, help="a TOML [loop] table (LoopConfig fields, nested tables for the nested parts) for every "
                              "rollout; the soak writes DIR/config.toml")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from zmpmpc.studies.soak import soak

    if args.n < 1:
        raise ValueError(f"--n must be >= 1, got {args.n}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    from zmpmpc.commands.push_table import _config_changes

    changes = _config_changes(args.config, "lipm")  # the [loop] table's changes; a bad file fails here
    with tqdm(total=args.n, desc="soak", unit="run") as bar:
        s = soak(args.out, n=args.n, seed=args.seed, fault_rate=args.fault_rate, workers=args.workers,
                 progress=lambda row: bar.update(1), config=changes)
        bar.n = args.n
        bar.refresh()
    keys = ("runs", "crashes", "nans", "undetected_falls", "false_falls", "fell", "faults_caught", "resumed")
    print(json.dumps({k: s[k] for k in keys}))
    print(f"wrote {args.out}/soak.csv, {args.out}/soak.json")
    return 0
