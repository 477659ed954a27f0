"""Could a kernel be numba instead of C (issue 25, optional)? The cost of one call, side by side in one run:

* ``C gi solve``: the compiled Goldfarb-Idnani solver on an f5-sized QP (n = 4 variables, m = 48 rows: the QP
  adjusters' smallest and most frequent problem), called as ``gi_backend`` calls it (ctypes, 6 scalar arguments,
  the 16 buffers' addresses in one int64 array held by the workspace);
* ``numba call, 16 arrays``: an ``@njit`` function that takes the same 16 buffers and 5 scalars and does nothing
  (returns 0): what a numba form of the same solver costs before it computes anything (the dispatcher unboxes
  and type-checks every argument on each call from Python);
* ``numba call, 1 array``: the same with one array (the floor of a call into numba);
* ``C call, no work``: ``zmpmpc_gi_work_sizes`` (4 arguments, a few integer operations): the floor of a ctypes call.

    python -m venv /tmp/nb && /tmp/nb/bin/pip install "numpy==2.3.5" "numba>=0.62"
    /tmp/nb/bin/python bench/bench_numba_call.py [--out FILE.json]   # the compiled library: built on the fly

Numbers: the median of ``--rounds`` rounds of ``--calls`` calls each (per call, in microseconds). numba and numpy
only (no zmpmpc import: its ``_ckernel`` is loaded by path, so the venv needs neither scipy nor the package).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import pathlib
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _ckernel():
    spec = importlib.util.spec_from_file_location("_zmpmpc_ckernel", ROOT / "src" / "zmpmpc" / "_ckernel.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _per_call_us(fn, calls: int, rounds: int) -> float:
    out = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        out.append(1e6 * (time.perf_counter() - t0) / calls)
    return float(np.median(out))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--out", type=pathlib.Path, default=None)
    args = ap.parse_args(argv)
    if args.calls < 1 or args.rounds < 1:
        raise ValueError(f"--calls and --rounds must be >= 1, got {args.calls}, {args.rounds}")
    import numba

    ck = _ckernel()
    lib = ck.library("zmpmpc_gi")
    if lib is None:
        raise SystemExit("the compiled gi kernel is not available (a C compiler is needed)")
    # an f5-sized strictly convex QP: a random P > 0 and 48 rows, feasible (x = 0), its unconstrained optimum not
    rng = np.random.default_rng(0)
    n, m = 4, 48
    A = rng.normal(size=(n, n))
    P = A @ A.T + n * np.eye(n)
    q = 10.0 * rng.normal(size=n)  # the unconstrained optimum far out: rows become active
    G = rng.normal(size=(m, n))
    h = np.abs(rng.normal(size=m)) + 0.1  # x = 0 is feasible
    sizes = np.zeros(2, np.int64)
    lib.zmpmpc_gi_work_sizes(n, m, 0, sizes.ctypes.data)
    work, iwork = np.empty(int(sizes[0])), np.empty(int(sizes[1]), np.intc)
    x, z, zb, res, io = np.empty(n), np.empty(m), np.empty(n), np.empty(5), np.zeros(2, np.int64)
    lb, ub, Ae, be, y = np.empty(n), np.empty(n), np.empty((0, n)), np.empty(0), np.empty(0)
    arrs = [P, q, G, h, None, None, None, None, work, iwork, x, z, None, None, res, io]
    addr = np.array([0 if a is None else a.ctypes.data for a in arrs], np.int64)
    aptr = addr.ctypes.data
    f = lib.zmpmpc_gi
    rc = f(n, m, 0, aptr, 1e-12, 500)
    if rc != 0:
        raise SystemExit(f"the test QP did not solve (status {rc})")

    @numba.njit(cache=False)
    def nb16(n, m, me, P, q, G, h, A, b, lb, ub, work, iwork, x, z, y, zbox, res, io, tol, max_iter):
        return 0

    @numba.njit(cache=False)
    def nb1(P):
        return 0

    nb16(n, m, 0, P, q, G, h, Ae, be, lb, ub, work, iwork, x, z, y, zb, res, io, 1e-12, 500)  # compile
    nb1(P)
    ws, sptr = lib.zmpmpc_gi_work_sizes, sizes.ctypes.data
    cases = {
        "C gi solve (f5 size, n = 4, m = 48)": lambda: f(n, m, 0, aptr, 1e-12, 500),
        "numba call, 16 arrays + 5 scalars, no work": lambda: nb16(n, m, 0, P, q, G, h, Ae, be, lb, ub, work, iwork,
                                                                   x, z, y, zb, res, io, 1e-12, 500),
        "numba call, 1 array, no work": lambda: nb1(P),
        "C call, 4 arguments, no work (zmpmpc_gi_work_sizes)": lambda: ws(n, m, 0, sptr),
    }
    out = {"numba": numba.__version__, "numpy": np.__version__, "calls": args.calls, "rounds": args.rounds,
           "iterations_of_the_solve": int(io[0]), "per_call_us": {}}
    for r in range(2):  # two passes, the order reversed in the second: load drifts hit every case
        for name, fn in (cases.items() if r == 0 else reversed(list(cases.items()))):
            t = _per_call_us(fn, args.calls, args.rounds)
            out["per_call_us"].setdefault(name, []).append(t)
    for name, ts in out["per_call_us"].items():
        print(f"{name}: {min(ts):.2f} us per call (passes {', '.join(f'{t:.2f}' for t in ts)})")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
