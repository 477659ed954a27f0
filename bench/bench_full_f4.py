"""The full f4 (N = H = 160, no move blocking, every single-support sample constrained) on the
recorded closed-loop cycles, in the condensed and the sparse form, solvers side by side.

    .venv/bin/python bench/bench_full_f4.py --out docs/qp_bench/full_f4.json [--cycles 40 --sparse-cycles 6 --repeats 3]

Problems: the f4 contexts of ``tests/data/qp_cycles.npz`` in which the QP adjuster solved (pushed
push-table walks), posed by ``MPCFormulation(duration=True, n_blocks=160, stride=1)``: 324 variables
(v_x, v_y, d, nu, s), ~400 ZMP rows. Variants, each timed as the backend call (setup + solve, or
update + solve for a workspace) on the same problems in one run:

* condensed cold: quadprog, daqp (native), ProxQP dense;
* condensed warm: ProxQP dense and OSQP workspaces updated cycle to cycle, warm-started from the
  previous solution (the previous active set for ProxQP's and OSQP's duals);
* condensed, constant Hessian factor: P_vv (the 320 x 320 block of v) does not change between cycles,
  so R_vv^-1 is computed once and quadprog gets R^-1 by a block Cholesky of the 4-row border
  (``quadprog_backend.BorderedFactor``, ``factorized=True``);
* condensed structured active set (``formulations.mpc_active_set.ActiveSetMPC``): P_vv^-1 once,
  P^-1 per cycle by the 4 x 4 Schur complement of the border, x = x_u - P^-1 G_A' lambda on the
  active rows only; with the condensed maps as its token the loop runs in the rows' space (K = G P^-1 G'
  from the constant K_pp, Lawson-Hanson steps), compiled when a C compiler is available
  (``ZMPMPC_NO_KERNEL=1``: numpy); the previous cycle's active set carried by integer row codes
  (``row_codes``), and the same from an empty set: 'cold';
* sparse (states as variables, ``zmpmpc.formulations.sparse_mpc``, 1604 variables, 1280 equality
  rows): Clarabel, OSQP, PIQP, ProxQP sparse, cold (fewer cycles and one run: they are slow here).

The condensed variants are run ``--repeats`` times and each problem keeps its fastest run.

Every answer is compared with quadprog cold: |d| and p(k_s+1) differences [m], nu [samples].
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import sys
import time

# one BLAS thread for every variant (set before numpy loads): the problems are small, and on the shared
# 2-core machine a threaded BLAS oversubscribes the cores (2-4x slower medians measured here)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from _benchio import write_json  # noqa: E402 - bench/ is on sys.path for a script

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def _best(runs: list[list]) -> list:
    """Per problem the run with the least backend time (repeats filter out preemption on a shared
    machine; the answers of the repeats are the same)."""
    return [min(col, key=lambda s: s.solve_time_s) for col in zip(*runs)]


def run(n_cycles: int, n_sparse: int, repeats: int = 1) -> dict:
    from record_qp_cycles import load

    from zmpmpc.adjusters.analytic import AnalyticSettings
    from zmpmpc.formulations import sparse_mpc
    from zmpmpc.formulations.mpc import MPCFormulation, MPCWeights, first_zmp
    from zmpmpc.qp import solve_problem
    from zmpmpc.qp.backends import quadprog_backend
    from zmpmpc.qp.backends.osqp_backend import OSQPWorkspace
    from zmpmpc.qp.backends.proxsuite_backend import ProxQPWorkspace
    from zmpmpc.qp.solve import check

    ctxs = load(HERE.parent / "tests" / "data" / "qp_cycles.npz", "f4")[:n_cycles]
    w = MPCWeights(w_slack=1e4)
    f = MPCFormulation(duration=True, weights=w, landing_area=AnalyticSettings().landing_area, n_blocks=160, stride=1)
    posed, build_t = [], []
    for c in ctxs:
        t0 = time.perf_counter()
        posed.append(f.build(c))
        build_t.append(time.perf_counter() - t0)
    maps = f._maps(ctxs[0].gains)

    def decide(x, po, c):
        d, nu, p1 = first_zmp(x, po.data, c.gains, footstep=True, duration=True, weights=w, blocks=f.blocks, maps=maps)
        return d, nu, p1

    ref = []
    for po, c in zip(posed, ctxs):
        s = solve_problem(po.problem, "quadprog")
        ref.append(decide(s.x, po, c) if s.found else None)
    out: dict = {"problems": len(posed), "n_vars": posed[0].problem.n, "n_ineq": posed[0].problem.m_in,
                 "build_median_us": 1e6 * float(np.median(build_t)), "variants": {},
                 "machine": f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}"}

    def record(name, sols, decisions, k):
        t = np.array([1e6 * s.solve_time_s for s in sols])
        found = np.array([s.found for s in sols])
        dd, dn, dp = [], [], []
        for dec, r in zip(decisions, ref[:k]):
            if dec is None or r is None:
                continue
            dd.append(float(np.max(np.abs(dec[0] - r[0]))))
            dn.append(abs(dec[1] - r[1]))
            dp.append(float(np.max(np.abs(dec[2] - r[2]))))
        out["variants"][name] = {"problems": len(sols), "success_rate": float(found.mean()),
                                 "median_us": float(np.median(t)), "p99_us": float(np.percentile(t, 99)),
                                 "max_d_diff_m": max(dd, default=float("nan")),
                                 "max_nu_diff": max(dn, default=float("nan")),
                                 "max_p1_diff_m": max(dp, default=float("nan"))}
        print(name, json.dumps(out["variants"][name]))

    for solver in ("quadprog", "daqp", "proxqp_dense"):
        sols = _best([[solve_problem(po.problem, solver) for po in posed] for _ in range(repeats)])
        record(f"condensed cold {solver}", sols, [decide(s.x, po, c) if s.found else None
                                                  for s, po, c in zip(sols, posed, ctxs)], len(posed))
    for name, make in (("proxqp_dense", lambda pr: ProxQPWorkspace(pr, "dense")), ("osqp", OSQPWorkspace)):
        runs = []
        for _ in range(repeats):  # each repeat: a fresh workspace through the whole sequence
            ws, seq = None, []
            for po in posed:
                if ws is None:
                    ws = make(po.problem)
                else:
                    ws.update(po.problem)
                seq.append(check(po.problem, ws.solve(), name))
            runs.append(seq)
        sols = _best(runs)
        record(f"condensed warm {name}", sols, [decide(s.x, po, c) if s.found else None
                                                for s, po, c in zip(sols, posed, ctxs)], len(posed))
    k = 2 * maps.nb
    t0 = time.perf_counter()
    fac = quadprog_backend.BorderedFactor(posed[0].problem.P[:k, :k], posed[0].problem.n)
    out["factor_once_us"] = 1e6 * (time.perf_counter() - t0)
    sols = _best([[check(po.problem, quadprog_backend.solve_factorized(po.problem, fac), "quadprog(factorized)")
                   for po in posed] for _ in range(repeats)])
    record("condensed constant-factor quadprog", sols, [decide(s.x, po, c) if s.found else None
                                                         for s, po, c in zip(sols, posed, ctxs)], len(posed))
    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC, row_codes

    t0 = time.perf_counter()
    aset = ActiveSetMPC(posed[0].problem.P[:k, :k], posed[0].problem.n, block_token=maps)
    out["active_set_factor_once_us"] = 1e6 * (time.perf_counter() - t0)
    keys = [row_codes(po.data, int(round(c.t / c.gains.T))) for po, c in zip(posed, ctxs)]
    runs, iters = [], []
    for _ in range(repeats):  # each repeat: the whole sequence from an empty active set
        aset.reset()
        seq = []
        for po, kk in zip(posed, keys):
            seq.append(check(po.problem, aset.solve(po.problem, kk), "active-set"))
            iters.append(aset.last_iterations)
        runs.append(seq)
    sols = _best(runs)
    record("condensed structured active set (constant P_vv^-1, previous active set)", sols,
           [decide(s.x, po, c) if s.found else None for s, po, c in zip(sols, posed, ctxs)], len(posed))
    out["active_set_iterations_median"] = float(np.median(iters))
    out["active_set_iterations_max"] = int(np.max(iters))
    out["active_set_fallbacks_warm"] = aset.fallbacks
    aset.fallbacks = 0
    runs = []
    for _ in range(repeats):  # the same without the carried active set (each solve from x_u)
        seq = []
        for po in posed:
            aset.reset()
            seq.append(check(po.problem, aset.solve(po.problem), "active-set cold"))
        runs.append(seq)
    sols = _best(runs)
    out["active_set_fallbacks_cold"] = aset.fallbacks
    record("condensed structured active set, cold (from the preview law x_u)", sols,
           [decide(s.x, po, c) if s.found else None for s, po, c in zip(sols, posed, ctxs)], len(posed))
    sp_posed = []
    for po, c in list(zip(posed, ctxs))[:n_sparse]:
        sp_posed.append(sparse_mpc.build_sparse_problem(po.data, c.gains, duration=True, weights=w,
                                                        landing=f._landing(c)))
    out["sparse_n_vars"], out["sparse_nnz_P"] = sp_posed[0].n, int(sp_posed[0].P.nnz)
    out["sparse_n_eq"] = sp_posed[0].m_eq
    for solver in ("qpsolvers:clarabel", "osqp", "qpsolvers:piqp", "proxqp_sparse"):
        sols = [solve_problem(pr, solver) for pr in sp_posed]
        record(f"sparse cold {solver}", sols, [sparse_mpc.decision(s.x, po.data, c.gains, True) if s.found else None
                                               for s, po, c in zip(sols, posed, ctxs)], len(sp_posed))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=pathlib.Path, default=None)
    ap.add_argument("--cycles", type=int, default=40)
    ap.add_argument("--sparse-cycles", type=int, default=6)
    ap.add_argument("--repeats", type=int, default=3, help="condensed variants: per problem the fastest of R runs")
    args = ap.parse_args(argv)
    if args.cycles < 1 or args.sparse_cycles < 1:
        raise ValueError(f"--cycles and --sparse-cycles must be >= 1, got {args.cycles}, {args.sparse_cycles}")
    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    res = run(args.cycles, min(args.sparse_cycles, args.cycles), args.repeats)
    res["repeats"] = args.repeats
    write_json(args.out, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
