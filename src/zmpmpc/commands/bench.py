"""``zmpmpc bench solvers --out DIR [--quick]``: formulation x solver x horizon x warm/cold on
QPs recorded from closed-loop rollouts with pushes (the online loop, analytic adjuster).

Writes DIR/solvers.csv (formulation, horizon, solver, warm_start, problems, success_rate,
median_us, p99_us, sgm_us, max_primal_res, median_dual_res) and DIR/problems/<formulation>_H<H>/
NNNN.npz (the recorded test set, ``Problem.from_npz``). Shifted geometric mean (qpbenchmark
convention): sgm = exp(mean(log(max(1, t + sh)))) - sh with t in microseconds and sh = 10 us
(qpbenchmark uses a shift of 10 in its time unit); failures count at the time limit (the
20 ms cycle).
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path
from typing import Any

import numpy as np

TIME_LIMIT_US = 20000.0
SHIFT_US = 10.0


def sgm(times_us: np.ndarray, found: np.ndarray) -> float:
    t = np.where(found, times_us, TIME_LIMIT_US)
    return float(np.exp(np.mean(np.log(np.maximum(1.0, t + SHIFT_US)))) - SHIFT_US)


class _Recorder:
    """Delegates to the analytic adjuster and records the QPs of every formulation per cycle."""

    name = "recorder"

    def __init__(self, horizons, quick: bool) -> None:
        from zmpmpc.adjusters.analytic import AnalyticAdjuster

        self.inner = AnalyticAdjuster()
        self.horizons = horizons
        self.problems: dict[str, list] = {}
        #: (reduced input, blocks, full input) per recorded cycle at H = 160 (accuracy of the reduced f4)
        self.f4_pairs: list[tuple] = []

    def adjust(self, ctx):
        from zmpmpc.formulations import mpc, f5_adjustment as f5
        from zmpmpc.formulations.common import InputSettings, geometric_blocks, mpc_input_from_plan

        phase = ctx.single_support_phase
        n = ctx.step
        if phase is not None and phase <= 0.8 and n + 1 < ctx.plan.n_steps and 1 <= ctx.m <= ctx.gains.N:
            plan = ctx.plan
            fi = f5.f5_input(ctx.gains, ctx.p_gen_next, plan.footsteps[n], plan.footsteps[n + 1],
                             plan.sides[n + 1], ctx.m, settings=InputSettings(nu_max=40))
            self.problems.setdefault("f5", []).append(f5.build_problem(fi))
            w = mpc.MPCWeights(w_slack=1e4)
            for H in self.horizons:
                inp = mpc_input_from_plan(plan, ctx.state, ctx.t, ctx.gains, H, InputSettings(stride=5, nu_max=40))
                bl = geometric_blocks(H, 16)
                for key, fl in (("f2", (False, False)), ("f3", (True, False)), ("f4", (True, True))):
                    self.problems.setdefault(f"{key}_H{H}", []).append(
                        mpc.build_problem(inp, ctx.gains, footstep=fl[0], duration=fl[1], weights=w, blocks=bl))
                if H == 160:
                    # the full f4 from the cached condensed maps (build_problem's QP up to rounding) with the
                    # structure the project's solver uses (meta: P_vv_token, zmp_rows, t_index)
                    inpf = mpc_input_from_plan(plan, ctx.state, ctx.t, ctx.gains, H, InputSettings(stride=1, nu_max=40))
                    pr = mpc.build_problem_cached(inpf, ctx.gains, footstep=True, duration=True, weights=w)
                    pr.meta["t_index"] = int(round(ctx.t / ctx.gains.T))
                    self.problems.setdefault("f4_H160_full", []).append(pr)
                    self.f4_pairs.append((inp, bl, inpf, ctx.gains))
        return self.inner.adjust(ctx)


def record(quick: bool, recorder: bool = False):
    from zmpmpc.footsteps import walk_forward
    from zmpmpc.plants.lipm.adapter import run
    from zmpmpc.plants.lipm.plant import push

    plan = walk_forward(4 if quick else 6)
    ts = plan.step_start_times()
    rec = _Recorder((160,) if quick else (80, 160), quick)
    pushes = [push(ts[2] + 0.15, 0.1, 0.2, (0, -1)), push(ts[3] + 0.3, 0.1, 0.25, (1, 0))]
    run(plan, rec, disturbances=pushes)
    return rec if recorder else rec.problems


def reduced_vs_full(pairs, solver: str = "qpsolvers:quadprog") -> dict[str, Any]:
    """Accuracy cost of the fast reduced f4 (16 geometric blocks of v, every 5th single-support
    sample constrained) against the full f4 (no blocking, every sample) on the same recorded cycles.

    Both are f4 (a) (linearised timing, soft ZMP constraints, w_slack = 1e4), solved by ``solver``.
    Per cycle: |p(k_s+1) difference| (the generated ZMP that the cycle adopts, Eq. 9/10 with the
    optimised u(k_s)), |d difference| (next-footstep offset), |nu difference| (continuous
    extension) and whether the *decision* changes: the integer extension ceil(nu) (as the QP
    adjuster applies it) differs, or d differs by more than 1 mm, or one moves the footstep
    (|d| > 1e-7 m) and the other does not.
    """
    from zmpmpc.formulations import mpc
    from zmpmpc.qp import solve_problem

    w = mpc.MPCWeights(w_slack=1e4)
    dp, dd, dn, changed, failed = [], [], [], 0, 0
    ext_full = move_full = 0
    for inp, bl, inpf, gains in pairs:
        out: list[dict[str, Any]] = []  # the reduced and the full f4's unpacked solutions
        for ii, blocks in ((inp, bl), (inpf, None)):
            pr = mpc.build_problem(ii, gains, footstep=True, duration=True, weights=w, blocks=blocks)
            sol = solve_problem(pr, solver)
            if not sol.found:
                break
            assert sol.x is not None  # a found solution has x (qp.solve.check)
            out.append(mpc.unpack(sol.x, ii, gains, footstep=True, duration=True, weights=w, blocks=blocks))
        if len(out) < 2:  # one of the two was not found
            failed += 1
            continue
        r, f = out
        dp.append(float(np.linalg.norm(r["p"][0] - f["p"][0])))
        dd.append(float(np.linalg.norm(r["d"] - f["d"])))
        dn.append(abs(r["nu"] - f["nu"]))
        ceil = [int(math.ceil(x["nu"] - 1e-6)) if x["nu"] > 1e-6 else 0 for x in (r, f)]
        moves = [bool(np.any(np.abs(x["d"]) > 1e-7)) for x in (r, f)]
        ext_full += int(ceil[1] > 0)
        move_full += int(moves[1])
        changed += int(ceil[0] != ceil[1] or dd[-1] > 1e-3 or moves[0] != moves[1])
    a = lambda v, fn: float(fn(v)) if v else float("nan")  # noqa: E731
    return dict(cycles=len(pairs), failed=failed, solver=solver,
                p_next_diff_median_m=a(dp, np.median), p_next_diff_max_m=a(dp, np.max),
                d_diff_median_m=a(dd, np.median), d_diff_max_m=a(dd, np.max),
                nu_diff_median=a(dn, np.median), nu_diff_max=a(dn, np.max),
                decision_changed=int(changed),
                cycles_full_extends=ext_full, cycles_full_moves_step=move_full,
                notes="reduced = 16 blocks, stride 5; full = no blocking, stride 1; H = 160")


def bench(problems: dict[str, list], solvers: list[str], max_problems: int, progress=None,
          checkpoint: Path | None = None) -> list[dict[str, Any]]:
    """One row per (formulation, solver, warm start). ``checkpoint``: a JSON-lines file; each finished
    row is appended as it completes and rows already in it are not measured again (an interrupted
    bench resumes; the resumed rows keep the timings of the run that measured them).

    ``active_set`` (the project's structured solver, :mod:`zmpmpc.formulations.mpc_active_set`) runs only on the
    formulations whose problems all carry its structure (:func:`zmpmpc.qp.backends.active_set_backend.applies`:
    the full f4), anywhere else it would be quadprog under another name. One workspace per row (its constant
    P_vv^-1 and K_pp made before the timed solves, as an adjuster holds it): warm carries the previous problem's
    active set, cold starts each solve from the unconstrained optimum (``reset``)."""
    from zmpmpc.qp import solve_problem
    from zmpmpc.qp.backends import active_set_backend
    from zmpmpc.qp.backends.osqp_backend import OSQPWorkspace
    from zmpmpc.qp.backends.proxsuite_backend import ProxQPWorkspace
    from zmpmpc.qp.solve import check

    from zmpmpc._checkpoint import append_jsonl, read_jsonl

    done = {rec["key"]: rec["row"] for rec in read_jsonl(checkpoint) if "key" in rec and "row" in rec} \
        if checkpoint is not None else {}
    rows = []
    for key, probs in problems.items():
        probs = probs[:max_problems]
        for solver in solvers:
            if key == "f4_H160_full" and solver.startswith("casadi:ipopt"):
                continue
            if solver == "active_set" and not (probs and all(active_set_backend.applies(pr) for pr in probs)):
                continue
            for warm in (False, True):
                ck = f"{key}|{solver}|{warm}|{len(probs)}"
                if ck in done:
                    rows.append(done[ck])
                    if progress is not None:
                        progress.update(len(probs))
                    continue
                times, found, pres, dres = [], [], [], []
                prev, ws = None, None
                aset = (active_set_backend.workspace(probs[0].meta["P_vv_token"], probs[0].n)
                        if solver == "active_set" else None)
                for pr in probs:
                    if aset is not None:
                        if not warm:
                            aset.reset()
                        sol = check(pr, active_set_backend.solve_with(aset, pr), solver)
                    elif warm and solver in ("osqp", "proxqp_dense"):
                        if ws is None:
                            ws = OSQPWorkspace(pr) if solver == "osqp" else ProxQPWorkspace(pr, "dense")
                        else:
                            ws.update(pr)
                        sol = check(pr, ws.solve(), solver)
                    else:
                        sol = solve_problem(pr, solver, warm_start=prev if warm else None)
                    prev = sol if sol.found else None
                    times.append(1e6 * sol.solve_time_s)
                    found.append(sol.found)
                    pres.append(sol.primal_residual)
                    dres.append(sol.dual_residual)
                    if progress is not None:
                        progress.update(1)
                t, f = np.array(times), np.array(found)
                rows.append(dict(formulation=key.split("_H")[0] + ("_full" if key.endswith("full") else ""),
                                 horizon=probs[0].meta.get("H", 0) if probs else 0,
                                 n_vars=probs[0].n, n_ineq=probs[0].m_in, solver=solver, warm_start=warm,
                                 problems=len(probs), success_rate=float(f.mean()),
                                 median_us=float(np.median(t)), p99_us=float(np.percentile(t, 99)),
                                 sgm_us=sgm(t, f), max_primal_res=float(np.nanmax(pres)),
                                 median_dual_res=float(np.nanmedian(dres))))
                if checkpoint is not None:
                    append_jsonl(checkpoint, {"key": ck, "row": rows[-1]})
    return rows


def markdown_table(rows: list[dict[str, Any]]) -> str:
    """The solvers.csv rows as a Markdown table (times in microseconds)."""
    head = ("| formulation | H | vars/ineq | solver | warm | problems | success | median us | p99 us | sgm us |\n"
            "|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        warm = str(r["warm_start"]) in ("True", "1", "true")
        lines.append(f"| {r['formulation']} | {r['horizon']} | {r['n_vars']}/{r['n_ineq']} | {r['solver']} | "
                     f"{'warm' if warm else 'cold'} | {r['problems']} | {float(r['success_rate']):.2f} | "
                     f"{float(r['median_us']):.0f} | {float(r['p99_us']):.0f} | {float(r['sgm_us']):.0f} |")
    return head + "\n".join(lines) + "\n"


def _run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from zmpmpc.commands import rounded

    from zmpmpc.qp import available_solvers

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    import json
    import time

    t_start = time.perf_counter()
    rec = record(args.quick, recorder=True)
    problems = rec.problems
    for key, probs in problems.items():
        d = out / "problems" / key
        d.mkdir(parents=True, exist_ok=True)
        for i, pr in enumerate(probs[: args.export]):
            pr.to_npz(d / f"{i:04d}.npz")
    solvers = args.solvers.split(",") if args.solvers else [
        s for s in available_solvers() if s not in ("casadi:ipopt", "qpsolvers:osqp", "casadi:osqp", "casadi:proxqp",
                                                    "proxqp_sparse", "casadi:highs", "casadi:daqp")]
    maxp = 30 if args.quick else 120
    from zmpmpc.qp.backends.active_set_backend import applies

    total = sum(2 * min(len(p), maxp) for p in problems.values() for s in solvers
                if s != "active_set" or all(applies(pr) for pr in p[:maxp]))
    with tqdm(total=total, desc="bench solvers", disable=args.no_progress) as bar:
        rows = bench(problems, solvers, maxp, bar, checkpoint=out / "solvers.partial.jsonl")
    with open(out / "solvers.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (out / "solvers.md").write_text(markdown_table(rows))
    best: dict[tuple[Any, Any, Any], dict[str, Any]] = {}  # (formulation, horizon, warm_start) -> row
    for r in rows:
        k = (r["formulation"], r["horizon"], r["warm_start"])
        if r["success_rate"] == 1.0 and (k not in best or r["median_us"] < best[k]["median_us"]):
            best[k] = r
    for k, r in sorted(best.items(), key=lambda kv: str(kv[0])):
        print(f"{k}: best {r['solver']} median {r['median_us']:.0f} us p99 {r['p99_us']:.0f} us "
              f"({r['n_vars']} vars, {r['n_ineq']} ineq)")
    acc = reduced_vs_full(rec.f4_pairs)
    acc["bench_wall_time_s"] = time.perf_counter() - t_start
    acc["problems_per_formulation"] = {k: min(len(p), maxp) for k, p in problems.items()}
    (out / "reduced_vs_full.json").write_text(json.dumps(acc, indent=2) + "\n")
    print("reduced vs full f4:", json.dumps(rounded(acc), indent=2))
    print(f"wrote {out}/solvers.csv, {out}/reduced_vs_full.json and {out}/problems/")
    return 0


def register(subparsers) -> None:
    p = subparsers.add_parser("bench", help="benchmarks (QP solvers on recorded closed-loop problems)")
    sub = p.add_subparsers(dest="what", metavar="WHAT", required=True)
    s = sub.add_parser("solvers", help="formulation x solver x horizon x warm/cold on recorded problems")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--quick", action="store_true", help="one horizon, 30 problems per formulation")
    s.add_argument("--solvers", default="", help="comma-separated solver names (default: all but slow duplicates)")
    s.add_argument("--export", type=int, default=20, help="problems exported per formulation as npz")
    s.add_argument("--no-progress", action="store_true")
    s.set_defaults(run=_run)
