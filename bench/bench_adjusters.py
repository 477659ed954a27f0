"""Cost of one 20 ms generation cycle with the adjusters side by side: none / analytic /
qp (f5) / qp (f3) / qp (f4, linearised and enumerated timing), interleaved on the same states of one pushed rollout (so all see the same
machine load), plus how often the QP adjusters fell back to the analytic one and why.

    .venv/bin/python bench/bench_adjusters.py --out docs/adjusters/bench.json

The cycle is what the online loop does every 20 ms (``zmpmpc.online.loop.generation_cycle``:
context, p_gen(k_s+1), adjuster, plan edit) plus the generation of the next two samples. The
states are those of a forward walk (``scenarios.push_plan``) pushed inward with 0.5 BW at 50 % of
step 3 and recovered by the analytic adjuster. ``window`` restricts to the cycles inside the
Sec. VI adjustment window (0-80 % of single support), where the QP may be solved; ``solved``
restricts to the cycles in which the QP adjuster did solve (p_gen(k_s+1) outside the
permissible area: the others are the deadband's).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np

NAMES = ("none", "analytic", "qp_f5", "qp_f3", "qp_f4", "qp_f4_enum")


def _adjusters():
    from zmpmpc.adjusters import get_adjuster
    from zmpmpc.online.push_table import CountingAdjuster

    return {"none": get_adjuster("none"), "analytic": get_adjuster("analytic"),
            "qp_f5": CountingAdjuster(get_adjuster("qp"), "qp_f5"),
            "qp_f3": CountingAdjuster(get_adjuster("qp", formulation="f3"), "qp_f3"),
            "qp_f4": CountingAdjuster(get_adjuster("qp", formulation="f4"), "qp_f4"),
            "qp_f4_enum": CountingAdjuster(get_adjuster("qp", formulation="f4", timing="enumerated"), "qp_f4_enum")}


def cycle_costs(repeats: int = 3) -> dict:
    from zmpmpc.generator import CoMState, PreviewGenerator
    from zmpmpc.online.loop import LoopConfig, generation_cycle, run, single_support_phase
    from zmpmpc.online.scenarios import PushSpec, push_plan
    from zmpmpc.preview import preview_gains

    plan = push_plan()
    spec = PushSpec(step=3, phase=0.5, fraction_bw=0.5, direction="inward")
    ref = run(plan, "all", disturbances=[spec.force(plan)])
    gains = preview_gains()
    gen = PreviewGenerator(gains)
    cfg = LoopConfig()
    hg = gains.h / gains.g
    states = []
    for k in np.arange(0, len(ref.t), 20):
        q = np.array([ref.com[k], ref.vel[k], (ref.com[k] - ref.zmp_measured[max(k - 1, 0)]) / hg])
        t = float(ref.t[k])
        n = plan.step_index(t)
        ph = single_support_phase(plan, n, t)
        states.append((t, CoMState(q=q, u_prev=np.zeros(2)), ph is not None and 0.0 <= ph <= 0.8))
    adjs = _adjusters()
    none = adjs["none"]
    times = {k: [] for k in NAMES}
    win = {k: [] for k in NAMES}
    solved = {k: [] for k in NAMES}
    for _ in range(repeats):
        for t, st, in_window in states:
            for name in NAMES:
                p = plan.copy()
                n = p.step_index(t)
                inner = getattr(adjs[name], "inner", None)
                k0 = inner.stats["solves"] if inner is not None else 0
                t0 = time.perf_counter()
                generation_cycle(p, t, n, st, gains, gen, adjs[name], none, cfg, {}, [], [], 2)
                dt = time.perf_counter() - t0
                times[name].append(dt)
                if inner is not None and inner.stats["solves"] > k0:
                    solved[name].append(dt)
                if in_window:
                    win[name].append(dt)
    out: dict = {"states": len(states), "window_states": int(sum(s[2] for s in states)), "repeats": repeats}
    for name in NAMES:
        a, w = np.array(times[name]) * 1e6, np.array(win[name]) * 1e6
        out[name] = {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)), "n": int(a.size),
                     "window_median_us": float(np.median(w)), "window_p99_us": float(np.percentile(w, 99)),
                     "window_n": int(w.size)}
        ad = adjs[name]
        if hasattr(ad, "fallbacks"):
            out[name]["fallbacks"] = dict(ad.fallbacks)
            out[name]["fallback_examples"] = dict(ad.examples)
            out[name]["qp_solves"] = int(ad.inner.stats["solves"])
            sv = np.array(solved[name]) * 1e6
            if sv.size:
                out[name].update(solved_median_us=float(np.median(sv)), solved_p99_us=float(np.percentile(sv, 99)),
                                 solved_n=int(sv.size))
            out[name]["qp_fallbacks"] = int(ad.inner.stats["fallbacks"])
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=None, help="write the numbers as JSON here")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    res = cycle_costs(args.repeats)
    print(json.dumps(res, indent=2))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(res, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
