"""Benchmark of the online loop: cost of one 20 ms generation cycle with the analytic adjuster vs
'none' (median and p99 in microseconds, measured side by side on the same states), and the
plant's simulated-time to wall-time ratio of a whole closed-loop run.

    .venv/bin/python bench/bench_online.py --out bench/online.json
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np
from _benchio import write_json  # bench/ is on sys.path for a script


def cycle_costs(repeats: int = 3) -> dict:
    """Time the generation cycle (context, adjuster, plan edit, generation) on the states of a
    pushed forward walk, for 'none' and 'analytic', interleaved so both see the same machine load.

    Each timed cycle runs on a controller just reset to the plan, so it is a *cold* cycle: the
    reference window is sampled whole, the swings and support polygons are built anew, and the
    state goes through the generator's checks (~0.7 ms on the quiet machine). The steady-state
    cycle of a running loop (the window shifted by two samples) is ``bench_core.py``'s
    ``walk_cycle_with_reference_window`` (~14 us); the difference 'analytic' - 'none' is what this
    row is for."""
    from zmpmpc.adjusters import get_adjuster
    from zmpmpc.generator import CoMState, PreviewGenerator
    from zmpmpc.control.controller import PatternController
    from zmpmpc.plants.lipm.adapter import LoopConfig, run
    from zmpmpc.studies.scenarios import PushSpec, push_plan
    from zmpmpc.preview import preview_gains

    plan = push_plan()
    spec = PushSpec(step=3, phase=0.5, fraction_bw=0.5, direction="inward")
    ref = run(plan, "all", disturbances=[spec.force(plan)])
    gains = preview_gains()
    gen = PreviewGenerator(gains)
    cfg = LoopConfig()
    # states at each 20 ms cycle of the reference run
    k_idx = np.arange(0, len(ref.t), 20)
    hg = gains.h / gains.g
    states = []
    for k in k_idx:
        q = np.array([ref.com[k], ref.vel[k], (ref.com[k] - ref.zmp_measured[max(k - 1, 0)]) / hg])
        states.append((float(ref.t[k]), CoMState(q=q, u_prev=np.zeros(2))))
    out: dict = {}
    times = {"none": [], "analytic": []}
    adjs = {"none": get_adjuster("none"), "analytic": get_adjuster("analytic")}
    ctls = {name: PatternController(plan, adj, cfg.controller) for name, adj in adjs.items()}
    for _ in range(repeats):
        for t, st in states:
            for name in ("none", "analytic"):
                ctls[name].reset(plan)
                ctls[name].cycle(t, st)  # timed inside: context, adjuster, plan edit, generation
                times[name].append(ctls[name].cycle_times[-1])
    for name, ts in times.items():
        a = np.array(ts) * 1e6
        out[name] = {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": int(a.size)}
    out["analytic_extra_median_us"] = out["analytic"]["median_us"] - out["none"]["median_us"]
    # the adjuster call alone (the part the analytic strategy adds)
    from zmpmpc.adjusters.base import AdjustmentContext
    from zmpmpc.plants.lipm.adapter import single_support_phase

    adj_t = {"none": [], "analytic": []}
    for t, st in states:
        n = plan.step_index(t)
        ts_ = plan.step_start_times()
        m = int(round((ts_[n + 1] - t) / gains.T))
        ctx = AdjustmentContext(t=t, state=st, plan=plan, gains=gains, generator=gen, step=n, m=m,
                                single_support_phase=single_support_phase(plan, n, t),
                                p_gen_next=gen.next_zmp(st, plan.sample(t, gains.N + 1, gains.T)),
                                sole=cfg.limits.sole, landing_area=cfg.limits.landing_area)
        for name in ("none", "analytic"):
            t0 = time.perf_counter()
            adjs[name].adjust(ctx)
            adj_t[name].append(time.perf_counter() - t0)
    for name, ts in adj_t.items():
        a = np.array(ts) * 1e6
        out[f"adjust_call_{name}"] = {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99))}
    return out


def realtime_ratio(repeats: int = 3) -> dict:
    """Simulated / wall time of whole closed-loop runs (forward walk of 6 steps, and the push table's
    walk pushed at 0.5 bw), the 1 ms layer advanced per 20 ms block by the compiled kernel (default,
    ``plants/lipm/_block_kernel.py``), per block in Python (``compiled=False``) and per tick
    (``block_steps=False``), interleaved; per variant the fastest of ``repeats`` runs, and the CPU
    time of the process (steadier than wall time on a shared machine)."""
    from zmpmpc.plants.lipm import _block_kernel as _lipm_kernel
    from zmpmpc.plants.lipm.adapter import LoopConfig, run
    from zmpmpc.studies.scenarios import PushSpec, forward_walk, push_plan

    walk, pushed = forward_walk(6), push_plan()
    force = [PushSpec(fraction_bw=0.5).force(pushed)]
    modes = {"compiled": {}, "python block": {"compiled": False}, "per-tick": {"block_steps": False}}
    cases = []
    for adj, plan, dist in (("analytic", walk, []), ("none", walk, []), ("offline", walk, []),
                            ("all, pushed", pushed, force)):
        for mode, mkw in modes.items():
            kw = {"regenerate": False} if adj == "offline" else {}
            cases.append((f"{adj} {mode}", plan, "none" if adj == "offline" else adj.split(",")[0], dist,
                          LoopConfig.of(**mkw, **kw)))
    out: dict = {"kernel_available": _lipm_kernel.load() is not None}
    for _ in range(repeats):
        for name, plan, adj, dist, loop in cases:
            t0, c0 = time.perf_counter(), time.process_time()
            res = run(plan, adj, loop=loop, disturbances=dist)
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            sim = res.t_end - res.t[0]
            best = out.get(name)
            if best is None or wall < best["wall_s"]:
                out[name] = {"sim_s": sim, "wall_s": wall, "sim_over_wall": sim / wall, "sim_over_cpu": sim / cpu}
    for name in [k for k in out if k.endswith(" compiled")]:
        base = name[: -len(" compiled")]
        speed = {m: out[f"{base} {m}"]["sim_over_wall"] for m in modes}
        out[f"{base}: compiled / python block speed"] = speed["compiled"] / speed["python block"]
        out[f"{base}: python block / per-tick speed"] = speed["python block"] / speed["per-tick"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=None, help="write the numbers as JSON here")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    import os

    res = {"load_before": os.getloadavg(), "cycle": cycle_costs(args.repeats), "realtime": realtime_ratio(args.repeats),
           "load_after": os.getloadavg()}
    print(json.dumps(res, indent=2))
    write_json(args.out, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
