"""``zmpmpc soak --n 1000 --out DIR``: randomized rollouts of the closed loop on the LIPM plant (random plans,
pushes, plant lag and noise, every adjuster, injected adjuster and solver failures), each checked against a
ground-truth rerun without fall criteria. Writes DIR/soak.csv (one line per rollout, resumable) and
DIR/soak.json (runs, crashes, nans, undetected_falls, false_falls, faults caught, decision times).

``--plant mujoco``: the robot loop on the MuJoCo HRP-2 (zmpmpc.studies.robot_soak): random gaits, pushes and
terrains, one injected sensor / IK / adjuster / QP fault per rollout, each checked against MuJoCo's truth in
the same run continued without the loop's fall criteria (default --n 300)."""

from __future__ import annotations

import argparse
import json

from zmpmpc.commands import Subcommands


def register(subparsers: Subcommands) -> None:
    p = subparsers.add_parser("soak", help="randomized soak of the closed loop (crashes, NaNs, undetected falls)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--plant", choices=("lipm", "mujoco"), default="lipm", help="the plant (default: %(default)s)")
    p.add_argument("--n", type=int, default=None, help="rollouts (default: 1000 on the LIPM, 300 on the robot)")
    p.add_argument("--seed", type=int, default=0, help="base seed (default: %(default)s)")
    p.add_argument("--fault-rate", type=float, default=0.05,
                   help="probability of an injected adjuster / solver failure per call (default: %(default)s)")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: CPU count)")
    p.add_argument("--attribute", action="store_true",
                   help="(--plant mujoco) after the soak, rerun every fallen rollout that had a fault without it: "
                        "DIR/attribution.json, the falls the fault caused")
    p.add_argument("--scheduler", default=None,
                   help="a Dask scheduler address (tcp://host:8786) to run the rollouts on (--plant mujoco)")
    p.add_argument("--out", default="out/soak", help="output folder (default: %(default)s)")
    from zmpmpc.commands._config import add_config_option

    add_config_option(p, help="a TOML [loop] table (LoopConfig fields, nested tables for the nested parts) for every "
                              "rollout; the soak writes DIR/config.toml")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from zmpmpc.studies.soak import soak

    robot = args.plant == "mujoco"
    if args.n is None:
        args.n = 300 if robot else 1000
    if args.n < 1:
        raise ValueError(f"--n must be >= 1, got {args.n}")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if args.scheduler is not None and not robot:
        raise ValueError("--scheduler: only with --plant mujoco (the LIPM soak runs on local processes)")
    from zmpmpc.commands.push_table import config_changes

    if robot and args.config is not None:
        raise ValueError("--config: the robot soak draws each rollout's configuration (only with --plant lipm)")
    changes = None if robot else config_changes(args.config, "lipm")  # the [loop] table's changes
    with tqdm(total=args.n, desc="soak", unit="run") as bar:
        if robot:
            from zmpmpc.studies.robot_soak import soak_robot

            s = soak_robot(args.out, n=args.n, seed=args.seed, workers=args.workers, scheduler=args.scheduler,
                           progress=lambda row: bar.update(1))
        else:
            s = soak(args.out, n=args.n, seed=args.seed, fault_rate=args.fault_rate, workers=args.workers,
                     progress=lambda row: bar.update(1), config=changes)
        bar.n = args.n
        bar.refresh()
    keys: tuple[str, ...] = ("runs", "crashes", "nans", "undetected_falls", "false_falls", "fell", "faults_caught",
                             "resumed")
    if robot:
        keys += ("errors", "truth_fallen", "injected")
    print(json.dumps({k: s[k] for k in keys}))
    if robot and args.attribute:
        from zmpmpc.studies.robot_soak import attribute_falls

        a = attribute_falls(args.out, seed=args.seed, workers=args.workers)
        print(json.dumps({k: {"falls": v["falls"], "caused_by_fault": len(v["caused_by_fault"])}
                          for k, v in a["by_fault"].items()}))
        print(f"wrote {args.out}/attribution.json")
    print(f"wrote {args.out}/soak.csv, {args.out}/soak.json")
    return 0
