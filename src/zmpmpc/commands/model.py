"""``zmpmpc model --foot F [--contact C] [--check] [--out FILE]``: the HRP-2-class model with a foot and
contact preset (docs/model.md).

``--check`` prints, as JSON, the static deflection of the foot's bush that MuJoCo gives under the
standing load (the whole robot's weight on one sole, 569 N) and under known ankle moments (that
load with its centre of pressure 7 cm / 5 cm from the sole centre: 39.8 N m in pitch, 28.4 N m in
roll), beside F / k (:mod:`zmpmpc.plants.hrp2.sim.bush`), plus the robot standing on both feet
(each bush beside its F/T force / k); the exit status is 1 when any measured deflection is more
than 5 % off its expected value. ``--out FILE`` writes the generated MJCF of the preset (the rigid
one is the committed models/hrp2/hrp2.xml).
"""

from __future__ import annotations

import argparse
import json

from zmpmpc.commands import Subcommands


def register(subparsers: Subcommands) -> None:
    p = subparsers.add_parser("model", help="the HRP-2 model with a foot/contact preset: check its bush (JSON), "
                                            "write its MJCF", description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
    from zmpmpc.commands import add_foot_arguments

    add_foot_arguments(p)
    p.add_argument("--check", action="store_true",
                   help="print the bush's static deflections beside F/k as JSON; exit 1 if any is > 5 %% off")
    p.add_argument("--no-standing", action="store_true", help="--check without the standing robot (faster)")
    p.add_argument("--out", default=None, help="write the preset's MJCF to this file")
    p.set_defaults(run=run, out_kind="file")


def run(args: argparse.Namespace) -> int:
    from zmpmpc.commands import rounded

    if not args.check and args.out is None:
        raise ValueError("nothing to do: give --check and/or --out FILE")
    if args.out is not None:
        from pathlib import Path

        from zmpmpc.plants.hrp2.model import build

        text = build.mjcf_string(foot=args.foot or "rigid", contact=args.contact or "rigid")
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}")
    if not args.check:
        return 0
    from zmpmpc.plants.hrp2.sim.bush import static_deflection

    res = static_deflection(args.foot or "rigid", args.contact or "rigid", standing=not args.no_standing)
    print(json.dumps(rounded(res), indent=2))
    return 0 if res["ok"] else 1
