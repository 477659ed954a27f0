"""The project's compiled dense dual active-set solver (``"gi"``): Goldfarb and Idnani's method
(:mod:`zmpmpc.qp._gi_kernel`, the algorithm quadprog implements) in C, called through ctypes.

For strictly convex QPs: ``min 1/2 x'Px + q'x  s.t.  G x <= h, A x = b, lb <= x <= ub``, P positive definite
(the QP adjusters' f3, f4 and f5 problems: 4 to 36 variables). Exact: the optimum
is unique, so the answer is every exact solver's up to rounding (tests/test_qp_gi.py: against quadprog
and DAQP on the recorded closed-loop problems and on random ones). No warm start (the adjusters'
problems are solved from the unconstrained optimum in a few iterations). A P that is not positive definite, an
infeasible problem or the iteration cap give a ``failed`` /
``infeasible`` / ``max_iter`` result, never an exception.

:func:`solve_checked` is the adjusters' path: the solve and the residual check of
:func:`zmpmpc.qp.solve.check` (same formulas, computed in C from the problem's data) in one call, the
:class:`~zmpmpc.qp.solution.Solution` built directly; ``solve`` is the registry's (``solve_problem``
then checks in Python). Listed by :func:`zmpmpc.qp.available_solvers` only where the kernel compiles
(a C compiler; not with ``ZMPMPC_NO_KERNEL=1``).
"""

from __future__ import annotations

import threading
import time
from typing import Any, NamedTuple

import numpy as np

from zmpmpc._ckernel import address
from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem
from zmpmpc.qp.solution import Solution

#: status code of the kernel -> (normalised status, text) (also the phase kernel's: formulations/_phase_kernel)
STATUS = {0: ("solved", "optimal"), 1: ("max_iter", "iteration limit"), 2: ("infeasible", "no step: infeasible rows"),
           3: ("failed", "P is not positive definite")}
#: stopping tolerance of the kernel: a row violated by at most this much [the rows' units] counts as satisfied
TOL = 1e-12
#: cap on the active-set changes per solve (the adjusters' problems need 1-20)
MAX_ITER = 500

class _Workspace:
    """The kernel's buffers for problems of one size (n, m, which bound sides), their addresses computed once
    (``ndarray.ctypes.data`` costs more per call than a copy into a held buffer; docs/qp.md, "History")."""

    def __init__(self, lib: Any, n: int, m: int, me: int, has_lb: bool, has_ub: bool) -> None:
        sizes = np.zeros(2, np.int64)
        lib.zmpmpc_gi_work_sizes(n, m, me, sizes.ctypes.data)
        self.P, self.q, self.G, self.h = np.empty((n, n)), np.empty(n), np.empty((m, n)), np.empty(m)
        self.A, self.b, self.y = np.empty((me, n)), np.empty(me), np.empty(me)
        self.lb = np.empty(n) if has_lb else None
        self.ub = np.empty(n) if has_ub else None
        self.work, self.iwork = np.empty(int(sizes[0])), np.empty(int(sizes[1]), np.intc)
        self.x, self.z, self.z_box = np.empty(n), np.empty(m), np.empty(n)
        self.res, self.io = np.empty(5), np.zeros(2, np.int64)
        f, nw = np.float64, int(sizes[0])
        # zmpmpc_gi's a[]: (name, array or None: absent, dtype, shape), each checked before its address is taken
        arrs = (("P", self.P, f, (n, n)), ("q", self.q, f, (n,)), ("G", self.G if m else None, f, (m, n)),
                ("h", self.h if m else None, f, (m,)), ("A", self.A if me else None, f, (me, n)),
                ("b", self.b if me else None, f, (me,)), ("lb", self.lb, f, (n,)), ("ub", self.ub, f, (n,)),
                ("work", self.work, f, (nw,)), ("iwork", self.iwork, np.intc, (int(sizes[1]),)), ("x", self.x, f, (n,)),
                ("z", self.z, f, (m,)), ("y", self.y if me else None, f, (me,)),
                ("z_box", self.z_box if (has_lb or has_ub) else None, f, (n,)), ("res", self.res, f, (5,)),
                ("io", self.io, np.int64, (2,)))
        self.addr = np.array([0 if a is None else address(name, a, dt, shape) for name, a, dt, shape in arrs], np.int64)
        self.addr_ptr = address("addresses", self.addr, np.int64, (16,))
        self.fn = lib.zmpmpc_gi


#: the workspaces per thread (the buffers are overwritten by every call) and size
_TLS = threading.local()


def available() -> list[str]:
    from zmpmpc.qp import _gi_kernel

    return ["gi"] if _gi_kernel.load() is not None else []


class KernelRun(NamedTuple):
    """The outputs of one kernel call: the status code ``rc`` (:data:`STATUS`), the primal ``x`` (n,), the
    multipliers of G (``z``, (m,) or None), of A (``y``, (me,) or None) and of the bounds (``z_box``, (n,) or None),
    ``res`` = [objective, primal residual, dual residual, dual scale, duality gap], ``io`` = [iterations, active
    rows] and the call's wall time ``dt`` [s]."""

    rc: int
    x: np.ndarray | None
    z: np.ndarray | None
    y: np.ndarray | None
    z_box: np.ndarray | None
    res: list[float]
    io: list[int]
    dt: float


def _run(problem: Problem, tol: float, max_iter: int) -> KernelRun:
    """The :class:`KernelRun` of one kernel call on ``problem`` (copied into the held buffers of its size; the
    outputs are copies)."""
    from zmpmpc.qp import _gi_kernel

    P, G, A = problem.P, problem.G, problem.A
    n = P.shape[0]
    m = 0 if G is None else G.shape[0]
    me = 0 if A is None else A.shape[0]
    lb, ub = problem.lb, problem.ub
    key = (n, m, me, lb is not None, ub is not None)
    held: dict | None = getattr(_TLS, "work", None)
    if held is None:
        held = _TLS.work = {}
    ws = held.get(key)
    if ws is None:
        lib = _gi_kernel.load()
        if lib is None:
            raise RuntimeError("the 'gi' kernel is not available (no C compiler, or ZMPMPC_NO_KERNEL is set)")
        if len(held) > 64:
            held.clear()
        ws = held[key] = _Workspace(lib, n, m, me, key[3], key[4])
    ws.P[:] = Problem.dense_of(P)
    ws.q[:] = problem.q
    if m:
        ws.G[:] = Problem.dense_of(G)
        ws.h[:] = problem.h
    if me:
        ws.A[:] = Problem.dense_of(A)
        ws.b[:] = problem.b
    if ws.lb is not None:
        ws.lb[:] = lb
    if ws.ub is not None:
        ws.ub[:] = ub
    t0 = time.perf_counter()
    rc = ws.fn(n, m, me, ws.addr_ptr, float(tol), int(max_iter))
    dt = time.perf_counter() - t0
    return KernelRun(rc, ws.x.copy(), ws.z.copy() if m else None, ws.y.copy() if me else None,
                     ws.z_box.copy() if key[3] or key[4] else None, ws.res.tolist(), ws.io.tolist(), dt)


def solve(problem: Problem, warm_start: WarmStart | None = None, tol: float = TOL, max_iter: int = MAX_ITER,
          **settings: Any) -> BackendResult:
    """One solve (the registry's adapter; ``warm_start`` is ignored: the method starts from the
    unconstrained optimum). Settings: ``tol``, ``max_iter``; any other is an error."""
    if settings:
        raise ValueError(f"solver 'gi' takes the settings tol and max_iter only, got {sorted(settings)}")
    rc, x, z, y, z_box, res, io, dt = _run(problem, tol, max_iter)
    status, text = STATUS[rc]
    if rc != 0:
        return BackendResult(None, None, None, None, status, text, dt, iterations=int(io[0]))
    return BackendResult(x=x, y=y, z=z, z_box=z_box, status=status,
                         solver_status=f"{text} ({int(io[0])} iterations, {int(io[1])} active)", solve_time_s=dt,
                         iterations=io[0])


def solution_of(run: KernelRun, primal_tol: float, dual_tol: float) -> Solution:
    """The :class:`Solution` of a kernel call ``run`` (:class:`KernelRun`) with :func:`zmpmpc.qp.solve.check`'s
    ``found`` test: solved, primal residual <= ``primal_tol`` and relative dual residual <= ``dual_tol``."""
    rc, x, z, y, z_box, res, io, dt = run
    status, text = STATUS[rc]
    if rc != 0:
        return Solution(solver="gi", status=status, found=False, x=None, solve_time_s=dt, iterations=int(io[0]),
                        solver_status=text)
    obj, pres, dres, scale, gap = res
    rel = dres / scale
    found = pres <= primal_tol and rel <= dual_tol
    return Solution(solver="gi", status="solved" if found else "inaccurate", found=found, x=x, y=y, z=z, z_box=z_box,
                    obj=obj, primal_residual=pres, dual_residual=dres, solve_time_s=dt, iterations=int(io[0]),
                    solver_status=f"{text} ({int(io[0])} iterations, {int(io[1])} active)",
                    info={"relative_dual_residual": rel}, _gap=gap)


def solve_checked(problem: Problem, primal_tol: float | None = None, dual_tol: float | None = None,
                  tol: float = TOL, max_iter: int = MAX_ITER, **settings: Any) -> Solution:
    """Solve and check in one kernel call: the :class:`Solution` that ``solve_problem(problem, "gi")``
    returns (the same ``found`` test and residuals, from the same formulas; the duality gap computed, not
    deferred)."""
    from zmpmpc.qp.solve import DUAL_TOL, PRIMAL_TOL

    if settings:
        raise ValueError(f"solver 'gi' takes the settings tol and max_iter only, got {sorted(settings)}")
    return solution_of(_run(problem, tol, max_iter), PRIMAL_TOL if primal_tol is None else primal_tol,
                       DUAL_TOL if dual_tol is None else dual_tol)
