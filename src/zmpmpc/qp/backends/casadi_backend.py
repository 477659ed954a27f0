"""CasADi: the ``conic`` QP plugins of the installed wheel, and ``nlpsol`` (ipopt).

Names: ``"casadi:<plugin>"`` for each conic plugin that actually loads (probed once with a
tiny QP; casadi 3.8.2's wheel ships qpoases, osqp, proxqp, qrqp, highs, daqp, hpipm among
others), and ``"casadi:ipopt"`` which solves the QP as an NLP through ``nlpsol``.
CasADi's conic form is ``min 1/2 x'Hx + g'x  s.t. lba <= A x <= uba, lbx <= x <= ubx``; we
stack ``A = [A_eq; G]``. CasADi's multipliers (lam_a, lam_x) satisfy H x + g + A'lam_a +
lam_x = 0, i.e. qpsolvers' convention.

Solver objects are cached per (plugin, sparsity pattern, options) so repeated solves of
same-structure problems do not pay the construction (code generation is not used).
:func:`solve_nlp` is the general NLP entry used by formulation f4 (c).
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.sparse as sp

from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem

CANDIDATE_PLUGINS: tuple[str, ...] = ("qpoases", "osqp", "proxqp", "qrqp", "highs", "daqp", "hpipm")

DEFAULT_OPTIONS: dict[str, dict[str, Any]] = {
    "qpoases": dict(printLevel="none", error_on_fail=False),
    "osqp": dict(osqp=dict(verbose=False, eps_abs=1e-7, eps_rel=1e-7, polishing=True, max_iter=20000),
                 error_on_fail=False),
    "proxqp": dict(proxqp=dict(eps_abs=1e-8, eps_rel=0.0), error_on_fail=False),
    "qrqp": dict(print_iter=False, print_header=False, error_on_fail=False),
    "highs": dict(error_on_fail=False, highs=dict(output_flag=False)),
    "daqp": dict(error_on_fail=False),
    "hpipm": dict(error_on_fail=False, hpipm=dict(mode="robust")),
    "ipopt": dict(print_time=False, ipopt=dict(print_level=0, tol=1e-10, sb="yes"), error_on_fail=False),
}

_cache: dict[Any, Any] = {}


def _csc_to_casadi(M: sp.csc_matrix) -> Any:
    import casadi as ca

    M = sp.csc_matrix(M)
    M.sort_indices()
    spars = ca.Sparsity(M.shape[0], M.shape[1], M.indptr.tolist(), M.indices.tolist())
    return ca.DM(spars, M.data.tolist())


def _pattern_key(M: sp.csc_matrix) -> tuple:
    return (M.shape, M.indptr.tobytes(), M.indices.tobytes())


def _stack(problem: Problem) -> tuple[sp.csc_matrix, sp.csc_matrix, np.ndarray, np.ndarray]:
    """(H, M, lo, up); the bounds go to lbx/ubx, and conic reads the whole (symmetric) H."""
    M, lo, up = problem.two_sided(include_box=False)
    return sp.csc_matrix(problem.P), M, lo, up


def _opts_key(opts: dict[str, Any]) -> str:
    return repr(sorted(opts.items()))


def _get_conic(plugin: str, H: sp.csc_matrix, M: sp.csc_matrix, opts: dict[str, Any]) -> Any:
    import casadi as ca

    key = (plugin, _pattern_key(H), _pattern_key(M), _opts_key(opts))
    if key not in _cache:
        Hc, Mc = _csc_to_casadi(H), _csc_to_casadi(M)
        if plugin == "ipopt":
            x = ca.MX.sym("x", H.shape[0])
            gp = ca.MX.sym("g", H.shape[0])
            # plain parametric NLP: parameters = nonzeros of H, g, nonzeros of A
            hnz = ca.MX.sym("hnz", Hc.nnz())
            anz = ca.MX.sym("anz", Mc.nnz())
            Hm = ca.MX(Hc.sparsity(), hnz)
            Am = ca.MX(Mc.sparsity(), anz)
            nlp = {"x": x, "p": ca.vertcat(hnz, gp, anz),
                   "f": 0.5 * ca.dot(x, ca.mtimes(Hm, x)) + ca.dot(gp, x), "g": ca.mtimes(Am, x)}
            _cache[key] = ca.nlpsol("qp_as_nlp", "ipopt", nlp, opts)
        else:
            _cache[key] = ca.conic("qp", plugin, {"h": Hc.sparsity(), "a": Mc.sparsity()}, opts)
        if len(_cache) > 64:
            _cache.pop(next(iter(_cache)))
    return _cache[key]


def solve(problem: Problem, plugin: str, warm_start: WarmStart | None = None, **options: Any) -> BackendResult:
    """Solve with casadi conic ``plugin`` (or ``"ipopt"`` through nlpsol)."""
    opts = {**DEFAULT_OPTIONS.get(plugin, {"error_on_fail": False}), **options}
    t0 = time.perf_counter()
    H, M, lo, up = _stack(problem)
    lb, ub = problem.box()
    try:
        S = _get_conic(plugin, H, M, opts)
    except Exception as exc:
        return BackendResult(None, None, None, None, "failed", f"construction failed: {exc}",
                             time.perf_counter() - t0)
    t_setup = time.perf_counter() - t0
    H.sort_indices()
    M.sort_indices()
    args: dict[str, Any] = dict(lbx=lb, ubx=ub)
    if warm_start is not None and warm_start.x is not None:
        args["x0"] = warm_start.x
    t1 = time.perf_counter()
    try:
        if plugin == "ipopt":
            out = S(p=np.concatenate([H.data, problem.q, M.data]), lbg=lo, ubg=up, **args)
            lam_a = np.array(out["lam_g"]).ravel()
        else:
            out = S(h=_csc_to_casadi(H), g=problem.q, a=_csc_to_casadi(M), lba=lo, uba=up, **args)
            lam_a = np.array(out["lam_a"]).ravel()
        stats = S.stats()
    except Exception as exc:
        return BackendResult(None, None, None, None, "failed", f"{type(exc).__name__}: {exc}",
                             time.perf_counter() - t0, setup_time_s=t_setup)
    dt = time.perf_counter() - t1
    ok = bool(stats.get("success", False))
    raw = str(stats.get("return_status", stats.get("unified_return_status", "")))
    status = "solved" if ok else ("infeasible" if "infeas" in raw.lower() else
                                  "max_iter" if "iter" in raw.lower() else "failed")
    x = np.array(out["x"]).ravel()
    ok = ok and bool(np.all(np.isfinite(x)))
    lam_x = np.array(out["lam_x"]).ravel()
    m_eq = problem.m_eq
    return BackendResult(x=x if ok else None,
                         y=lam_a[:m_eq] if (ok and m_eq) else None,
                         z=lam_a[m_eq:] if (ok and problem.m_in) else None,
                         z_box=lam_x if (ok and problem.has_box) else None,
                         status=status, solver_status=raw, solve_time_s=dt + t_setup,
                         setup_time_s=t_setup, iterations=int(stats.get("iter_count", -1) or -1))


@lru_cache(maxsize=1)
def available() -> list[str]:
    """CasADi plugins that load and solve a 2-variable QP (probed once)."""
    try:
        import casadi  # noqa: F401
    except ImportError:
        return []
    test = Problem(P=np.eye(2), q=np.array([1.0, -1.0]), G=np.array([[1.0, 1.0]]), h=np.array([0.5]),
                   lb=np.array([-1.0, -1.0]), ub=np.array([1.0, 1.0]))
    names = []
    with _quiet_stdout():  # qpOASES and OSQP print banners from C on the first solve
        for plugin in CANDIDATE_PLUGINS + ("ipopt",):
            try:
                r = solve(test, plugin)
            except Exception:
                continue
            if r.x is not None and np.allclose(r.x, [-1.0, 1.0], atol=1e-4):
                names.append(f"casadi:{plugin}")
    return names


@contextmanager
def _quiet_stdout():
    """Silence file descriptor 1 (C-level prints) for the duration of the block."""
    import os
    import sys

    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no real stdout (e.g. some embedded interpreters): nothing to silence
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def solve_nlp(nlp: dict[str, Any], x0: np.ndarray, *, lbx: Any = -np.inf, ubx: Any = np.inf,
              lbg: Any = -np.inf, ubg: Any = np.inf, p: Any = None, plugin: str = "ipopt",
              **options: Any) -> dict[str, Any]:
    """Solve a CasADi NLP ``{x, f, g[, p]}`` with ``nlpsol(plugin)``.

    Returns ``dict(x, f, lam_g, lam_x, success, status, time_s, iterations)``; ``success``
    is False on any non-converged exit (the caller must check it).
    """
    import casadi as ca

    opts = {**DEFAULT_OPTIONS.get(plugin, {}), **options}
    S = ca.nlpsol("nlp", plugin, nlp, opts)
    kw = dict(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    if p is not None:
        kw["p"] = p
    t0 = time.perf_counter()
    out = S(**kw)
    dt = time.perf_counter() - t0
    st = S.stats()
    return dict(x=np.array(out["x"]).ravel(), f=float(out["f"]), lam_g=np.array(out["lam_g"]).ravel(),
                lam_x=np.array(out["lam_x"]).ravel(), success=bool(st.get("success", False)),
                status=str(st.get("return_status", "")), time_s=dt, iterations=int(st.get("iter_count", -1)))
