"""One solve interface over every backend, with a residual check on every answer.

>>> from zmpmpc.qp import Problem, solve_problem
>>> sol = solve_problem(Problem(P=[[2.0]], q=[-2.0], ub=[0.5]), "qpsolvers:daqp")
>>> sol.found, round(float(sol.x[0]), 6)
(True, 0.5)

Solver names (see :func:`available_solvers`):

* ``"osqp"``: OSQP native (:mod:`~zmpmpc.qp.backends.osqp_backend`),
* ``"proxqp_dense"``, ``"proxqp_sparse"``: ProxSuite native,
* ``"daqp"``, ``"quadprog"``: DAQP and quadprog native, on the arrays qpsolvers' wrappers build
  (the same answers without qpsolvers' per-call conversions),
* ``"gi"``: the project's compiled Goldfarb-Idnani solver (dense, exact; where a C compiler exists),
  solved and checked in one call (:mod:`~zmpmpc.qp.backends.gi_backend`),
* ``"qpsolvers:<name>"``: each solver qpsolvers finds (daqp, quadprog, clarabel, piqp, highs,
  osqp, proxqp, ...); a bare ``"<name>"`` is accepted when it is not a native name,
* ``"casadi:<plugin>"``: CasADi conic plugins that load, and ``"casadi:ipopt"`` (nlpsol).

The residual check (applied to all backends alike): a solve is ``found`` only if the solver
reports success, the primal residual (max violation, in the problem's units) is at most
``primal_tol`` and, when multipliers are returned, the relative dual residual
``||Px + q + G'z + A'y + z_box||_inf / max(1, ||Px||_inf, ||q||_inf, ||G'z||_inf, ||A'y||_inf)``
is at most ``dual_tol``. Otherwise ``status`` is the solver's failure or ``"inaccurate"``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from zmpmpc.qp.backends import FAMILIES, BackendResult, WarmStart, canonical_name, family_of
from zmpmpc.qp.exceptions import ParamError, ProblemError, SolverNotFound
from zmpmpc.qp.problem import Problem
from zmpmpc.qp.solution import Solution

#: Default tolerances of the residual check (ZMP formulations are in metres: 1e-6 m = 1 um).
PRIMAL_TOL = 1e-6
DUAL_TOL = 1e-5

#: requested spelling -> canonical installed name (filled by resolve_solver)
_RESOLVED: dict[str, str] = {}


def available_solvers() -> list[str]:
    """Every solver name :func:`solve_problem` accepts on this machine (probes every family once)."""
    return [n for b in FAMILIES.values() for n in b.names()]


def resolve_solver(solver: str) -> str:
    """Canonical name of ``solver``, checked against the installed solvers of its family only
    (the registry of :mod:`zmpmpc.qp.backends`; other families are not imported).
    Raises :class:`SolverNotFound` (a ValueError) naming that family's installed solvers."""
    hit = _RESOLVED.get(solver) if isinstance(solver, str) else None
    if hit is not None:
        return hit
    if not isinstance(solver, str) or not solver:
        raise SolverNotFound(solver, [])
    name = canonical_name(solver)
    fam = family_of(name)
    if fam is None:
        raise SolverNotFound(solver, [f"{f}:..." if f in ("qpsolvers", "casadi") else f for f in FAMILIES])
    installed = fam.names()
    if name not in installed:
        raise SolverNotFound(solver, list(installed))
    _RESOLVED[solver] = name
    return name


def as_warm_start(warm_start: Any) -> WarmStart | None:
    """None, an x vector, a :class:`Solution` or a :class:`WarmStart` -> WarmStart."""
    if warm_start is None:
        return None
    if isinstance(warm_start, WarmStart):
        return warm_start
    if isinstance(warm_start, Solution):
        if warm_start.x is None:
            return None
        return WarmStart(warm_start.x, warm_start.y, warm_start.z, warm_start.z_box)
    return WarmStart(x=np.asarray(warm_start, float).ravel())


def check(problem: Problem, raw: BackendResult, solver: str, primal_tol: float = PRIMAL_TOL,
          dual_tol: float = DUAL_TOL) -> Solution:
    """Turn a backend answer into a :class:`Solution`, recomputing residuals from the data."""
    x = raw.x
    sol = Solution(solver=solver, status=raw.status, found=False, x=x, y=raw.y, z=raw.z, z_box=raw.z_box,
                   solve_time_s=raw.solve_time_s, setup_time_s=raw.setup_time_s, iterations=raw.iterations,
                   solver_status=raw.solver_status, info=dict(raw.info))
    if x is None or x.shape != (problem.n,):
        sol.x = None
        if sol.status == "solved":
            sol.status = "failed"
        return sol
    # the formulas of Problem.objective / primal_residual / dual_residual / duality_gap, with the
    # products P x, G'z, A'y computed once and as few array operations as they allow (this runs in
    # every QP-adjuster cycle)
    P, q = problem.P, problem.q
    Px = P @ x
    qx = float(q @ x)
    xPx = float(x @ Px)
    sol.obj = 0.5 * xPx + qx
    sol.primal_residual = problem.primal_residual(x)
    G, A = problem.G, problem.A
    has_duals = (raw.z is not None or problem.m_in == 0) and (raw.y is not None or problem.m_eq == 0) \
        and (raw.z_box is not None or not problem.has_box)
    rel_dual = 0.0
    if has_duals:
        y, z, z_box = raw.y, raw.z, raw.z_box
        r = Px + q
        scaled = [Px, q]
        Gtz = Aty = None
        if G is not None and z is not None:
            Gtz = G.T @ z
            r += Gtz
            scaled.append(Gtz)
        if A is not None and y is not None:
            Aty = A.T @ y
            r += Aty
            scaled.append(Aty)
        box = z_box is not None and problem.has_box
        if box:
            r += z_box

        def gap() -> float:  # qpsolvers' duality gap, on first access of Solution.duality_gap
            g = xPx + qx
            if Gtz is not None and z is not None:
                assert problem.h is not None  # G and h come together (Problem)
                fin = np.isfinite(problem.h)
                g += float(problem.h[fin] @ z[fin])
            if Aty is not None:
                assert problem.b is not None and y is not None  # Aty = A'y was formed: A, b and y are set
                g += float(problem.b @ y)
            if box and z_box is not None:
                lb, ub = problem.box()
                zn, zp = np.minimum(z_box, 0.0), np.maximum(z_box, 0.0)
                fl, fu = np.isfinite(lb), np.isfinite(ub)
                g += float(lb[fl] @ zn[fl] + ub[fu] @ zp[fu])
            return abs(g)

        sol.defer_duality_gap(gap)  # Solution.duality_gap calls it on first access
        sol.dual_residual = float(np.abs(r).max())
        scale = max(1.0, float(np.abs(np.concatenate(scaled)).max()))
        rel_dual = sol.dual_residual / scale
        sol.info["relative_dual_residual"] = rel_dual
    ok = raw.status in ("solved", "inaccurate")
    accurate = sol.primal_residual <= primal_tol and rel_dual <= dual_tol
    sol.found = bool(ok and accurate)
    sol.status = "solved" if sol.found else ("inaccurate" if ok else raw.status)
    return sol


def solve_problem(problem: Problem, solver: str, warm_start: Any = None, *,
                  primal_tol: float = PRIMAL_TOL, dual_tol: float = DUAL_TOL, **settings: Any) -> Solution:
    """Solve ``problem`` with ``solver`` and check the answer.

    Args:
        problem: the QP.
        solver: a name from :func:`available_solvers` (:class:`SolverNotFound` otherwise).
        warm_start: None, an initial x, or a previous :class:`Solution` (x and multipliers).
        primal_tol: max constraint violation accepted (problem units).
        dual_tol: max relative stationarity residual accepted.
        **settings: passed to the solver (its own option names).

    Returns:
        a :class:`Solution`; ``found`` is False (with status and residuals) on any failure.
    """
    if not isinstance(problem, Problem):
        raise ProblemError(f"problem must be a zmpmpc.qp.Problem, got {type(problem).__name__}")
    if not (primal_tol > 0 and dual_tol > 0):
        raise ParamError(f"primal_tol and dual_tol must be > 0, got {primal_tol}, {dual_tol}")
    name = resolve_solver(solver)
    ws = as_warm_start(warm_start)
    if ws is not None and ws.x is not None and ws.x.shape != (problem.n,):
        raise ParamError(f"warm_start x must have length {problem.n}, got {ws.x.shape}")
    if name == "gi":  # the compiled solver checks its answer in the same call, with check()'s formulas
        from zmpmpc.qp.backends import gi_backend

        return gi_backend.solve_checked(problem, primal_tol, dual_tol, **settings)
    family = family_of(name)
    assert family is not None  # resolve_solver returned a name some family owns
    raw = family.solve(problem, name, ws, **settings)
    return check(problem, raw, name, primal_tol, dual_tol)
