"""Core benchmark: gain computation and the cost of one 20 ms generation cycle.

One cycle = two 10 ms samples of the preview law (Eq. 8) with N = 160, both axes, from a given
state and designed reference. Reported side by side in one run:

- gains: wall time of the DARE + G_p recursion (uncached) for N = 160 and N = 320;
- cycle: median and p99 [us] of ``PreviewGenerator.generate(state, p_ref, 2)``;
- bare: the dot products the cycle cannot avoid, as one numpy call (the preview sums of both
  samples and axes, a (2 x N+1) @ (N+1 x 2) product); the ratio cycle / bare says how much of
  the cycle is overhead around that arithmetic;
- with sampling: the cycle plus sampling the designed reference from a FootstepPlan;
- with the window: what the controller does now, over the successive cycle times of a walk
  (k_s advancing 20 ms per call): the reference window shifted by two samples
  (``online.reference_window.ReferenceWindow``: the two new samples and the transition samples whose time
  changed evaluated, the rest shifted), then the cycle on the generator's checked-input path
  (``PreviewGenerator.generate_cycle``); beside it, the same times with ``plan.sample`` + ``generate``.

Usage: python bench/bench_core.py [--repeats 20000] [--out bench_core.json]
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import numpy as np

from zmpmpc import CoMState, PreviewGenerator, preview_gains, walk_forward
from zmpmpc.preview import _solve_gains


def timeit_us(fn, repeats: int) -> np.ndarray:
    out = np.empty(repeats)
    for i in range(repeats):
        t = time.perf_counter_ns()
        fn()
        out[i] = time.perf_counter_ns() - t
    return out / 1e3


def stats(samples: np.ndarray) -> dict:
    return {"median_us": float(np.median(samples)), "p99_us": float(np.percentile(samples, 99))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=20000)
    ap.add_argument("--out", default=None, help="write the numbers as JSON here")
    args = ap.parse_args()

    result: dict = {"machine": platform.processor() or platform.machine(), "python": platform.python_version(),
                    "numpy": np.__version__}
    for N in (160, 320):
        t = timeit_us(lambda: _solve_gains(0.01, 0.8, 9.81, 1e6, 1.0, N), 30)
        result[f"gains_N{N}"] = stats(t)

    gains = preview_gains()
    gen = PreviewGenerator(gains)
    plan = walk_forward(n_walking_steps=8)
    t_s = 3.03
    p_ref = plan.sample(t_s, gains.N + 2, gains.T)
    state = CoMState(q=np.array([[0.8, 0.01], [0.3, -0.05], [0.1, 0.2]]), u_prev=np.array([0.5, -0.2]))
    gen.generate(state, p_ref, 2)  # build the cached map once

    W = np.random.default_rng(0).normal(size=(2, gains.N + 1))
    window = np.ascontiguousarray(p_ref[: gains.N + 1])
    # interleave the measurements so that machine noise hits all of them alike
    cycle, bare, sampled = [], [], []
    for _ in range(10):
        cycle.append(timeit_us(lambda: gen.generate(state, p_ref, 2), args.repeats // 10))
        bare.append(timeit_us(lambda: W @ window, args.repeats // 10))
        sampled.append(timeit_us(lambda: gen.generate(state, plan.sample(t_s, gains.N + 2, gains.T), 2),
                                 args.repeats // 10))
    from zmpmpc.control.reference_window import ReferenceWindow

    n_ref = gains.N + 2
    times = [plan.t0 + 0.02 * k for k in range(int((plan.t_end - plan.t0) / 0.02))]
    win = ReferenceWindow(n_ref, gains.T)
    q0, u0 = state.q, state.u_prev

    def walk_windowed() -> np.ndarray:
        out = np.empty(len(times))
        for i, t in enumerate(times):
            c = time.perf_counter_ns()
            gen.generate_cycle(q0, u0, win.at(plan, t), 2)
            out[i] = time.perf_counter_ns() - c
        return out / 1e3

    def walk_sampled() -> np.ndarray:
        out = np.empty(len(times))
        for i, t in enumerate(times):
            c = time.perf_counter_ns()
            gen.generate(state, plan.sample(t, n_ref, gains.T), 2)
            out[i] = time.perf_counter_ns() - c
        return out / 1e3

    windowed, walk_s = [], []
    for _ in range(max(1, args.repeats // (2 * len(times)))):
        windowed.append(walk_windowed())
        walk_s.append(walk_sampled())
    cycle, bare, sampled, windowed, walk_s = (np.concatenate(x) for x in (cycle, bare, sampled, windowed, walk_s))
    result["cycle"] = stats(cycle)
    result["bare_dot_products"] = stats(bare)
    result["cycle_over_bare_median"] = result["cycle"]["median_us"] / result["bare_dot_products"]["median_us"]
    result["cycle_with_reference_sampling"] = stats(sampled)
    result["walk_cycle_with_plan_sample"] = stats(walk_s)
    result["walk_cycle_with_reference_window"] = stats(windowed)
    result["window_over_sampling_median"] = (result["walk_cycle_with_reference_window"]["median_us"]
                                             / result["walk_cycle_with_plan_sample"]["median_us"])
    result["window_cycles_resampled"] = win.resampled
    result["goal_cycle_median_us"] = 15.0
    import os

    result["load_average"] = os.getloadavg()
    print(json.dumps(result, indent=2))
    if args.out:
        with open(args.out, "w") as f:
            json.dump(result, f, indent=2)


if __name__ == "__main__":
    main()
