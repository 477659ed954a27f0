"""Cost of one 20 ms generation cycle with the adjusters side by side: none / analytic / the QP
adjusters f5, f3, f4 (linear and enumerated timing), each in two versions measured in the same
run: the cached path (``QPAdjuster(cached=True)``, native solver; the default) and the rebuild
path of before (``cached=False`` through the qpsolvers wrapper of the same solver), interleaved
on the same states of one pushed rollout (so all see the same machine load).

    .venv/bin/python bench/bench_adjusters.py --out docs/qp_bench/bench_adjusters.json
    .venv/bin/python bench/bench_adjusters.py --recorded --out docs/qp_bench/bench_adjusters_recorded.json
    git worktree add --detach /tmp/base <commit> && .venv/bin/python bench/bench_adjusters.py --recorded \
        --baseline-src /tmp/base/src --rounds 3 --out docs/qp_bench/bench_adjusters_vs_base.json
    .venv/bin/python bench/bench_adjusters.py --rollouts 2 --out docs/qp_bench/bench_adjusters_rollouts.json
    .venv/bin/python bench/bench_adjusters.py --rollouts 2 --baseline-src /tmp/base/src --rounds 2 \
        --out docs/qp_bench/bench_adjusters_rollouts_vs_base.json

The cycle is ``zmpmpc.control.controller.PatternController.cycle`` (context, p_gen(k_s+1),
adjuster, plan edit, regeneration if the plan changed) on a controller reset to the rollout's plan
before each sample (the reset is not timed). ``adjust`` is the adjuster's call alone. The states
are those of a forward walk (``scenarios.push_plan``) pushed inward with 0.5 BW at 50 % of step 3
and recovered by the analytic adjuster. ``window``: the cycles inside the Sec. VI adjustment window
(0-80 % of single support); ``solved``: the cycles in which the QP adjuster solved a QP (p_gen(k_s+1)
outside the permissible area; the others are the deadband's). ``speedup``: per solved state the
ratio rebuild / cached of the same formulation (adjust alone and whole cycle), median and p10.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import platform
import time

# one BLAS thread (set before numpy loads, inherited by --baseline-src's subprocesses): the products are
# small, and on the shared 2-core machine a threaded BLAS oversubscribes the cores (bench_full_f4.py)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from _benchio import write_json  # noqa: E402 - bench/ is on sys.path for a script

#: name -> (QPAdjuster settings) of the QP rows; None: get_adjuster(name)
QP_ROWS = {
    "qp_f5": dict(formulation="f5"),
    "qp_f3": dict(formulation="f3"),
    "qp_f4": dict(formulation="f4"),
    "qp_f4_enum": dict(formulation="f4", timing="enumerated"),
}
#: the rebuild path: the solver of before (the qpsolvers wrapper)
REBUILD_SOLVER = {"f5": "qpsolvers:quadprog", "f3": "qpsolvers:daqp", "f4": "qpsolvers:daqp"}


class _Timed:
    """Delegates to ``inner`` and records the wall time of each adjust() call and whether it solved."""

    def __init__(self, inner) -> None:
        self.inner, self.name = inner, getattr(inner, "name", "?")
        self.last = (0.0, False)

    def adjust(self, ctx):
        stats = getattr(self.inner, "stats", None)
        k0 = stats["solves"] if stats else 0
        t0 = time.perf_counter()
        adj = self.inner.adjust(ctx)
        self.last = (time.perf_counter() - t0, bool(stats) and stats["solves"] > k0)
        return adj


def _adjusters() -> dict:
    from zmpmpc.adjusters import get_adjuster

    out = {"none": get_adjuster("none"), "analytic": get_adjuster("analytic")}
    for name, kw in QP_ROWS.items():  # no wall-time budget: a loaded machine must not change the decisions
        out[name] = get_adjuster("qp", time_budget_s=np.inf, **kw)
        out[name + "_rebuild"] = get_adjuster("qp", time_budget_s=np.inf, cached=False,
                                              solver=REBUILD_SOLVER[kw["formulation"]], **kw)
    return {k: _Timed(v) for k, v in out.items()}


def _stats(a_us: np.ndarray) -> dict:
    if a_us.size == 0:
        return {}
    return {"median_us": float(np.median(a_us)), "p99_us": float(np.percentile(a_us, 99)), "n": int(a_us.size)}


def cycle_costs(repeats: int = 3) -> dict:
    from zmpmpc.generator import CoMState
    from zmpmpc.plants.lipm.adapter import run, single_support_phase
    from zmpmpc.control.controller import PatternController
    from zmpmpc.studies.scenarios import PushSpec, push_plan
    from zmpmpc.preview import preview_gains

    plan = push_plan()
    spec = PushSpec(step=3, phase=0.5, fraction_bw=0.5, direction="inward")
    ref = run(plan, "all", disturbances=[spec.force(plan)])
    gains = preview_gains()
    hg = gains.h / gains.g
    states = []
    for k in np.arange(0, len(ref.t), 20):
        q = np.array([ref.com[k], ref.vel[k], (ref.com[k] - ref.zmp_measured[max(k - 1, 0)]) / hg])
        t = float(ref.t[k])
        n = plan.step_index(t)
        if n + 1 >= plan.n_steps:
            continue
        ph = single_support_phase(plan, n, t)
        states.append((t, CoMState(q=q, u_prev=np.zeros(2)), ph is not None and 0.0 <= ph <= 0.8))
    adjs = _adjusters()
    ctls = {name: PatternController(plan, a) for name, a in adjs.items()}
    names = list(adjs)
    cyc = {k: [] for k in names}          # (state index, cycle us, adjust us, solved, in window)
    for _ in range(repeats):
        for si, (t, st, in_window) in enumerate(states):
            for name in names:
                ctl = ctls[name]
                ctl.reset(plan)
                t0 = time.perf_counter()
                ctl.cycle(t, st)
                dt = time.perf_counter() - t0
                ta, solved = adjs[name].last
                cyc[name].append((si, 1e6 * dt, 1e6 * ta, solved, in_window))
    out: dict = {"machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
                            f"{os.cpu_count()} cores, load average at the end {os.getloadavg()[0]:.1f}",
                 "states": len(states), "window_states": int(sum(s[2] for s in states)), "repeats": repeats}
    for name in names:
        rows = cyc[name]
        a = np.array([r[1] for r in rows])
        w = np.array([r[1] for r in rows if r[4]])
        sv = [r for r in rows if r[3]]
        res = {"all": _stats(a), "window": _stats(w),
               "solved_cycle": _stats(np.array([r[1] for r in sv])),
               "solved_adjust": _stats(np.array([r[2] for r in sv]))}
        inner = adjs[name].inner
        if hasattr(inner, "stats"):
            res.update(qp_solves=int(inner.stats["solves"]), qp_fallbacks=int(inner.stats["fallbacks"]),
                       solver=inner.solver, cached=inner.cached)
        out[name] = res
    for name in QP_ROWS:
        new = {(r[0], i): r for i, r in enumerate(cyc[name])}
        old = {(r[0], i): r for i, r in enumerate(cyc[name + "_rebuild"])}
        ra, rc = [], []
        for key, r in new.items():
            o = old.get(key)
            if o is not None and r[3] and o[3]:
                ra.append(o[2] / r[2])
                rc.append(o[1] / r[1])
        if ra:
            out[name]["speedup"] = {"adjust_median": float(np.median(ra)), "adjust_p10": float(np.percentile(ra, 10)),
                                    "cycle_median": float(np.median(rc)), "cycle_p10": float(np.percentile(rc, 10)),
                                    "n": len(ra)}
    return out


def recorded_costs(repeats: int = 3) -> dict:
    """adjust() alone on the recorded solving cycles of ``tests/data/qp_cycles.npz`` (the regression
    set), the variants interleaved per cycle, replayed in the recorded order through one adjuster per
    variant. Per cycle two numbers: ``first``, the first call (the per-phase caches in the state an
    in-order replay leaves them: a phase seen for the first time is a miss), and ``repeat``, the
    fastest of ``repeats`` further calls on the same cycle (the caches hit; filters preemption on a
    shared machine). Variants: ``cached`` (the default QPAdjuster), ``no_phase`` (f3/f4 with
    ``phase_cache=False``: the cached path without the per-phase maps; on a library without that
    flag the attribute is ignored), ``rebuild`` (``cached=False``, the qpsolvers wrapper)."""
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    from record_qp_cycles import load

    import zmpmpc
    from zmpmpc.adjusters.qp import QPAdjuster

    data = pathlib.Path(__file__).resolve().parents[1] / "tests" / "data" / "qp_cycles.npz"
    out: dict = {"machine": f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}", "repeats": repeats,
                 "library": str(pathlib.Path(zmpmpc.__file__).resolve().parents[1])}
    for name, form in (("f5", "f5"), ("f3", "f3"), ("f4", "f4")):
        cyc = load(data, name)
        adj = {"cached": QPAdjuster(formulation=form, time_budget_s=np.inf),
               "rebuild": QPAdjuster(formulation=form, time_budget_s=np.inf, cached=False, solver=REBUILD_SOLVER[form])}
        if form != "f5":
            adj["no_phase"] = QPAdjuster(formulation=form, time_budget_s=np.inf)
            adj["no_phase"].formulation_impl.phase_cache = False
        first = {k: [] for k in adj}
        rep = {k: [] for k in adj}
        for c in cyc:
            for k, a in adj.items():
                t0 = time.perf_counter()
                a.adjust(c)
                first[k].append(1e6 * (time.perf_counter() - t0))
            best = {k: np.inf for k in adj}
            for _ in range(repeats):
                for k, a in adj.items():
                    t0 = time.perf_counter()
                    a.adjust(c)
                    best[k] = min(best[k], 1e6 * (time.perf_counter() - t0))
            for k in adj:
                rep[k].append(best[k])
        res: dict = {"cycles": len(cyc)}
        for k in adj:
            res[k] = {"first": _stats(np.array(first[k])), "repeat": _stats(np.array(rep[k]))}
        ph = getattr(adj["cached"].formulation_impl, "phases", None)
        if ph is not None:  # the misses/hits of the in-order first calls and the repeats
            res["phase_cache"] = {"misses": ph.misses, "hits": ph.hits, "phases": len(ph.maps)}
        res["speedup_rebuild_over_cached_repeat_median"] = float(np.median(np.array(rep["rebuild"]) /
                                                                           np.array(rep["cached"])))
        out[name] = res
    return out


class _Pair:
    """An adjuster that runs ``a`` and ``b`` on every context (timing each) and returns ``a``'s answer
    (the two make the same decisions, tests/test_qp_phase.py and test_qp_incremental.py)."""

    name = "pair"

    def __init__(self, a, b) -> None:
        self.a, self.b = a, b
        self.rows: list[tuple[float, float, bool]] = []

    def prepare(self, *args):
        """Both adjusters prepare the plan as the pattern controller asks them (QPAdjuster.prepare); the time it
        takes (once per walk, before it) is kept in ``prepare_ms``."""
        t0 = time.perf_counter()
        made = self.a.prepare(*args)
        self.prepare_ms = 1e3 * (time.perf_counter() - t0)
        self.b.prepare(*args)
        return made

    def adjust(self, ctx):
        k0 = self.a.stats["solves"]
        t0 = time.perf_counter()
        out = self.a.adjust(ctx)
        t1 = time.perf_counter()
        self.b.adjust(ctx)
        t2 = time.perf_counter()
        if self.a.stats["solves"] > k0:
            self.rows.append((1e6 * (t1 - t0), 1e6 * (t2 - t1), True))
        return out


def rollout_costs(passes: int = 2) -> dict:
    """adjust() in closed loop as a push table runs it: the four pushed walks of
    ``record_qp_cycles.PUSHES`` (LIPM loop, push-table gait), a fresh QPAdjuster per rollout, the
    whole set ``passes`` times in one process; every call of the default adjuster (``cached``, the
    process-wide per-phase caches) is paired with a ``no_phase`` twin on the same context. Per pass and
    formulation: the solving calls' median / p99 of both, the phase-cache misses so far, and the time of each
    walk's ``prepare`` (the pattern controller's call before the walk, where the library has it)."""
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    from record_qp_cycles import PUSHES

    from zmpmpc.adjusters.qp import QPAdjuster
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.studies.scenarios import PushSpec, push_plan

    out: dict = {"machine": f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}", "passes": passes}
    for form in ("f5", "f3", "f4"):
        res = []
        for k in range(passes):
            rows, misses, prep_ms = [], 0, []
            for direction, phase, bw in PUSHES:
                plan = push_plan()
                a = QPAdjuster(formulation=form, time_budget_s=np.inf)
                b = QPAdjuster(formulation=form, time_budget_s=np.inf)
                if form != "f5":
                    b.formulation_impl.phase_cache = False
                pair = _Pair(a, b)
                m0 = None
                run(plan, pair, disturbances=[PushSpec(step=3, phase=phase, fraction_bw=bw, direction=direction)
                                              .force(plan)])
                ph = getattr(a.formulation_impl, "phases", None)
                if ph is not None:
                    m0 = ph.misses
                rows += pair.rows
                misses = m0 if m0 is not None else misses
                prep_ms.append(getattr(pair, "prepare_ms", float("nan")))
            ta, tb = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
            res.append({"pass": k + 1, "solving_calls": len(rows), "cached": _stats(ta), "no_phase": _stats(tb),
                        "phase_misses_total": misses, "prepare_ms": prep_ms})
        out[form] = res
    return out


def compare_trees(baseline_src: pathlib.Path, rounds: int, repeats: int, rollouts: int = 0) -> dict:
    """:func:`recorded_costs` (or, with ``rollouts``, :func:`rollout_costs` over that many passes) of the
    library at ``baseline_src`` (a ``git worktree`` of an earlier commit) and of this tree, in alternating
    subprocesses (``rounds`` each: base, this, base, ...), so both see the same machine; per formulation the
    median over rounds of each variant's median and p99, and per round the ratio base / this of the default
    ``cached`` variant."""
    import subprocess
    import sys

    here = pathlib.Path(__file__).resolve()
    this_src = here.parents[1] / "src"
    mode = ["--rollouts", str(rollouts)] if rollouts else ["--recorded", "--repeats", str(repeats)]
    runs: dict[str, list] = {"baseline": [], "this": []}
    for _ in range(rounds):
        for tag, src in (("baseline", baseline_src), ("this", this_src)):
            env = dict(os.environ, PYTHONPATH=str(src))
            r = subprocess.run([sys.executable, str(here), *mode, "--quiet"],
                               env=env, capture_output=True, text=True, check=True)
            runs[tag].append(json.loads(r.stdout))
    out: dict = {"baseline_src": str(baseline_src), "rounds": rounds, "repeats": repeats, "rollouts": rollouts,
                 "machine_loads": [r["machine"] for t in runs for r in runs[t]], "runs": runs}
    if rollouts:
        for f in ("f5", "f3", "f4"):
            summ = {}
            for k in range(rollouts):
                for tag in runs:
                    for stat in ("median_us", "p99_us"):
                        summ[f"{tag}/pass{k + 1}/cached/{stat}"] = float(np.median(
                            [r[f][k]["cached"][stat] for r in runs[tag]]))
                summ[f"ratio_baseline_over_this/pass{k + 1}/cached/median"] = [
                    b[f][k]["cached"]["median_us"] / t[f][k]["cached"]["median_us"]
                    for b, t in zip(runs["baseline"], runs["this"])]
            out[f] = summ
        return out
    for f in ("f5", "f3", "f4"):
        summ: dict = {}
        for tag in runs:
            for var in ("cached", "no_phase", "rebuild"):
                if var not in runs[tag][0][f]:
                    continue
                for kind in ("first", "repeat"):
                    for stat in ("median_us", "p99_us"):
                        vals = [r[f][var][kind][stat] for r in runs[tag]]
                        summ[f"{tag}/{var}/{kind}/{stat}"] = float(np.median(vals))
        for kind in ("first", "repeat"):
            ratios = [b[f]["cached"][kind]["median_us"] / t[f]["cached"][kind]["median_us"]
                      for b, t in zip(runs["baseline"], runs["this"])]
            summ[f"ratio_baseline_over_this/cached/{kind}/median"] = ratios
        out[f] = summ
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=None, help="write the numbers as JSON here")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--recorded", action="store_true",
                    help="adjust() alone on the recorded regression cycles instead of the rollout's cycles")
    ap.add_argument("--baseline-src", type=pathlib.Path, default=None,
                    help="with --recorded or --rollouts: also measure the library at this src/ directory (e.g. a git "
                         "worktree of an earlier commit), alternating processes with this tree's")
    ap.add_argument("--rounds", type=int, default=2, help="with --baseline-src: processes per tree")
    ap.add_argument("--rollouts", type=int, default=0,
                    help="adjust() in the closed loop: the recorded pushes, a fresh adjuster per rollout, N passes")
    ap.add_argument("--quiet", action="store_true", help="print the JSON only (for --baseline-src's subprocesses)")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    if args.rounds < 1:
        raise ValueError(f"--rounds must be >= 1, got {args.rounds}")
    if args.baseline_src is not None:
        if not (args.recorded or args.rollouts):
            raise ValueError("--baseline-src needs --recorded or --rollouts")
        if not (args.baseline_src / "zmpmpc" / "__init__.py").is_file():
            raise ValueError(f"--baseline-src must be a src/ directory holding zmpmpc/, got {args.baseline_src}")
        res = compare_trees(args.baseline_src, args.rounds, args.repeats, 0 if args.recorded else args.rollouts)
    elif args.rollouts:
        res = rollout_costs(args.rollouts)
    else:
        res = recorded_costs(args.repeats) if args.recorded else cycle_costs(args.repeats)
    print(json.dumps(res, indent=None if args.quiet else 2))
    write_json(args.out, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
