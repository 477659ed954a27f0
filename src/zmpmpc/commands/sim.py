"""``zmpmpc sim stand|push|render|view``: the MuJoCo simulation of the HRP-2-class model.

Examples::

    zmpmpc sim stand --seconds 10 --out out/sim            # stand.json (ZMP stats) + stand.png
    zmpmpc sim stand --terrain edge28 --out out/sim_edge28
    zmpmpc sim push --force 300 --direction 0 --duration 0.1 --out out/push
    zmpmpc sim push --find-threshold --direction 0 --out out/push
    zmpmpc sim render --out out/hs.png                     # or .mp4 with --seconds
    zmpmpc sim view                                         # needs a display
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time
from typing import Any

from zmpmpc.commands import Subcommands, TERRAIN_CHOICES, rounded

#: the terrain presets of zmpmpc.plants.hrp2.sim.preset (listed lazily: building the parser imports no MuJoCo)
TERRAINS = TERRAIN_CHOICES


def register(subparsers: Subcommands) -> None:
    p = subparsers.add_parser(
        "sim",
        help="simulate the HRP-2-class model in MuJoCo (stand, push, render, view)",
        description="MuJoCo simulation of the HRP-2-class model (needs the 'sim' extra).",
    )
    sub = p.add_subparsers(dest="sim_command", metavar="ACTION")

    def common(q: argparse.ArgumentParser) -> None:
        q.add_argument("--terrain", choices=TERRAINS, default="flat", metavar="TERRAIN",
                       help="terrain preset: %(choices)s (default: %(default)s)")
        q.add_argument("--model", type=pathlib.Path, default=None, help="MJCF file (default: the committed model)")

    s = sub.add_parser("stand", help="stand in half-sitting with the servos alone; ZMP statistics")
    common(s)
    s.add_argument("--seconds", type=float, default=10.0, help="simulated time (default: %(default)s)")
    s.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/sim"), help="output folder")
    s.add_argument("--no-png", action="store_true", help="skip the final-state PNG")
    s.set_defaults(run=run_stand)

    u = sub.add_parser("push", help="push the torso while standing; did it fall?")
    common(u)
    u.add_argument("--force", type=float, default=300.0, help="push force, N (default: %(default)s)")
    u.add_argument("--direction", type=float, default=0.0, help="deg, 0 = forward, 90 = left")
    u.add_argument("--duration", type=float, default=0.1, help="push duration, s (default: %(default)s)")
    u.add_argument("--at", type=float, default=0.5, help="push start, s (default: %(default)s)")
    u.add_argument("--seconds", type=float, default=3.0, help="simulated time (default: %(default)s)")
    u.add_argument("--find-threshold", action="store_true",
                   help="bisect the smallest force (N, for --duration) that makes it fall")
    u.add_argument("--mp4", action="store_true", help="also record push.mp4")
    u.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/sim"), help="output folder")
    u.set_defaults(run=run_push)

    r = sub.add_parser("render", help="render half-sitting to PNG, or simulate to MP4")
    common(r)
    r.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/sim/hrp2.png"), help=".png or .mp4")
    r.add_argument("--seconds", type=float, default=2.0, help="MP4 length, s (default: %(default)s)")
    r.add_argument("--width", type=int, default=640)
    r.add_argument("--height", type=int, default=480)
    r.set_defaults(run=run_render, out_kind="file")

    v = sub.add_parser("view", help="interactive MuJoCo viewer (needs a display)")
    common(v)
    v.add_argument("--seconds", type=float, default=None)
    v.set_defaults(run=run_view)

    def print_help(args: argparse.Namespace) -> int:  # ``zmpmpc sim`` without a subcommand
        p.print_help()
        return 0

    p.set_defaults(run=print_help)


def _sim(args: argparse.Namespace) -> Any:
    from zmpmpc.plants.hrp2.sim import Hrp2Sim, preset

    try:
        return Hrp2Sim(args.model, terrain=preset(args.terrain))
    except FileNotFoundError as exc:  # the CLI reports ValueErrors as one clear line
        raise ValueError(str(exc)) from exc


def stand_stats(sim: Any, seconds: float, every: int = 10) -> dict[str, Any]:
    """Run ``seconds`` and summarise the measured ZMP against the contact support polygon."""
    import numpy as np

    from zmpmpc.plants.hrp2.sim import measured_zmp, polygon_margin, support_polygon

    zs, margins, ts = [], [], []

    def log(s: Any) -> None:
        z = measured_zmp(s).combined
        if z is not None:
            zs.append(z)
            ts.append(s.time)
            margins.append(polygon_margin(z, support_polygon(s)))

    t0 = time.perf_counter()
    sim.run(seconds, log, every=every)
    wall = time.perf_counter() - t0
    z = np.array(zs) if zs else np.zeros((0, 2))
    out: dict[str, Any] = {
        "seconds": seconds,
        "fallen": sim.fallen(),
        "waist_height_m": float(sim.base_pose()[0][2]),
        "com_m": [float(x) for x in sim.com()],
        "zmp_samples": len(zs),
        "zmp_mean_m": z.mean(axis=0).tolist() if len(z) else None,
        "zmp_min_m": z.min(axis=0).tolist() if len(z) else None,
        "zmp_max_m": z.max(axis=0).tolist() if len(z) else None,
        "zmp_std_m": z.std(axis=0).tolist() if len(z) else None,
        "min_margin_to_support_edge_m": float(min(margins)) if margins else None,
        # after the first second (the initial settling of servos and contacts is over)
        "zmp_after_1s_min_m": z[np.array(ts) > 1.0].min(axis=0).tolist() if len(z) else None,
        "zmp_after_1s_max_m": z[np.array(ts) > 1.0].max(axis=0).tolist() if len(z) else None,
        "wall_s": wall,
        "real_time_factor_with_logging": seconds / wall if wall > 0 else None,
    }
    return out


def _write(out: pathlib.Path, name: str, data: dict[str, Any]) -> pathlib.Path:
    out.mkdir(parents=True, exist_ok=True)
    f = out / name
    f.write_text(json.dumps(data, indent=2) + "\n")
    return f


def run_stand(args: argparse.Namespace) -> int:
    if args.seconds <= 0:
        raise ValueError(f"--seconds={args.seconds}: must be > 0")
    sim = _sim(args)
    stats = {"terrain": args.terrain, **stand_stats(sim, args.seconds)}
    f = _write(args.out, "stand.json", stats)
    print(json.dumps(rounded(stats), indent=2))
    print(f"wrote {f}")
    if not args.no_png:
        _png(sim, args.out / "stand.png")
    return 1 if stats["fallen"] else 0


def _png(sim: Any, path: pathlib.Path) -> None:
    from zmpmpc.plants.hrp2.sim.render import RenderError, render_png

    try:
        print(f"wrote {render_png(sim, path)}")
    except RenderError as exc:
        print(f"no PNG: {exc}")


def _falls(sim: Any, force: float, args: argparse.Namespace) -> bool:
    from zmpmpc.plants.hrp2.sim import Push

    sim.reset()
    sim.run(args.at)
    sim.add_push(Push(force, args.direction, args.duration, start=sim.time))
    sim.run(args.seconds)
    return bool(sim.fallen())


def run_push(args: argparse.Namespace) -> int:
    from zmpmpc.plants.hrp2.sim import Push

    Push(max(args.force, 0.0), args.direction, args.duration)  # validates the arguments
    if args.force < 0:
        raise ValueError(f"--force={args.force}: must be >= 0 N")
    if args.seconds <= 0 or args.at < 0:
        raise ValueError("--seconds must be > 0 and --at >= 0")
    sim = _sim(args)
    result: dict[str, Any] = {"terrain": args.terrain, "direction_deg": args.direction,
                              "duration_s": args.duration, "start_s": args.at, "body": "CHEST_LINK1"}
    if args.find_threshold:
        lo, hi = 0.0, 2000.0
        if not _falls(sim, hi, args):
            raise ValueError("the robot survives 2000 N; use a longer --duration")
        while hi - lo > 2.0:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _falls(sim, mid, args) else (mid, hi)
        result.update(threshold_force_n=hi, survives_force_n=lo, threshold_impulse_ns=hi * args.duration)
        f = _write(args.out, "push_threshold.json", result)
    else:
        fell = _falls(sim, args.force, args)
        result.update(force_n=args.force, impulse_ns=args.force * args.duration, fallen=fell,
                      waist_final_m=[float(x) for x in sim.base_pose()[0]])
        f = _write(args.out, "push.json", result)
        if args.mp4:
            from zmpmpc.plants.hrp2.sim import Push as P
            from zmpmpc.plants.hrp2.sim.render import record_mp4

            sim.reset()
            sim.add_push(P(args.force, args.direction, args.duration, start=args.at))
            print(f"wrote {record_mp4(sim, args.out / 'push.mp4', args.at + args.seconds)}")
    print(json.dumps(rounded(result), indent=2))
    print(f"wrote {f}")
    return 0


def run_render(args: argparse.Namespace) -> int:
    from zmpmpc.plants.hrp2.sim.render import record_mp4, render_png

    sim = _sim(args)
    suffix = args.out.suffix.lower()
    if suffix == ".png":
        sim.run(0.2)
        print(f"wrote {render_png(sim, args.out, args.width, args.height)}")
    elif suffix == ".mp4":
        print(f"wrote {record_mp4(sim, args.out, args.seconds, width=args.width, height=args.height)}")
    else:
        raise ValueError(f"--out={args.out}: must end in .png or .mp4")
    return 0


def run_view(args: argparse.Namespace) -> int:
    from zmpmpc.plants.hrp2.sim.render import RenderError, view

    try:
        view(_sim(args), seconds=args.seconds)
    except RenderError as exc:
        raise ValueError(str(exc)) from exc
    return 0
