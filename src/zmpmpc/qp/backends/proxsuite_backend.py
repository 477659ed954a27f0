"""ProxSuite (ProxQP), native dense and sparse APIs, with a persistent warm-startable workspace.

ProxQP solves ``min 1/2 x'Hx + g'x  s.t.  A x = b,  l <= C x <= u`` (+ ``l_box <= x <= u_box``
in the dense API). Names: ``"proxqp_dense"`` (box constraints passed natively) and
``"proxqp_sparse"`` (the box is appended to C as rows). Multipliers follow qpsolvers' sign
convention already (H x + g + A'y + C'z = 0).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import scipy.sparse as sp

from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem

DEFAULT_SETTINGS: dict[str, Any] = dict(eps_abs=1e-8, eps_rel=0.0, max_iter=10000, verbose=False)


class ProxQPWorkspace:
    """A persistent ProxQP solver; ``backend`` is ``"dense"`` or ``"sparse"``.

    ``update(problem)`` calls ``QP.update`` when the dimensions match (else re-initialises);
    ``solve(warm_start)`` uses ``InitialGuess.WARM_START`` with the given point, or
    ``WARM_START_WITH_PREVIOUS_RESULT`` after the first solve.
    """

    def __init__(self, problem: Problem, backend: str = "dense", **settings: Any) -> None:
        if backend not in ("dense", "sparse"):
            raise ValueError(f"backend must be 'dense' or 'sparse', got {backend!r}")
        self.backend = backend
        self.settings = {**DEFAULT_SETTINGS, **settings}
        self.solved_once = False
        self._init(problem)

    def _data(self, problem: Problem) -> dict[str, Any]:
        n = problem.n
        if self.backend == "dense":
            D = Problem.dense_of
            d = dict(H=D(problem.P), g=problem.q, A=D(problem.A), b=problem.b,
                     C=D(problem.G), l=None if problem.G is None else np.full(problem.m_in, -np.inf),
                     u=problem.h)
            if problem.has_box:
                d["l_box"], d["u_box"] = problem.box()
            return d
        S = Problem.sparse_of
        C, u = S(problem.G), problem.h
        l = None if problem.G is None else np.full(problem.m_in, -np.inf)
        if problem.has_box:
            lb, ub = problem.box()
            I = sp.identity(n, format="csc")
            C = I if C is None else sp.vstack([C, I], format="csc")
            l = lb if l is None else np.concatenate([l, lb])
            u = ub if u is None else np.concatenate([u, ub])
        return dict(H=S(problem.P), g=problem.q, A=S(problem.A), b=problem.b, C=C, l=l, u=u)

    def _dims(self, problem: Problem) -> tuple[int, int, int, bool]:
        n_in = problem.m_in + (problem.n if (problem.has_box and self.backend == "sparse") else 0)
        return problem.n, problem.m_eq, n_in, problem.has_box

    def _init(self, problem: Problem) -> None:
        from proxsuite import proxqp

        t0 = time.perf_counter()
        self.dims = self._dims(problem)
        n, m_eq, n_in, box = self.dims
        if self.backend == "dense":
            self.qp = proxqp.dense.QP(n, m_eq, n_in, box)
        else:
            self.qp = proxqp.sparse.QP(n, m_eq, n_in)
        for k, v in self.settings.items():
            setattr(self.qp.settings, k, v)
        self.qp.init(**self._data(problem))
        self.problem = problem
        self.solved_once = False
        self.last_setup_time_s = time.perf_counter() - t0

    def update(self, problem: Problem) -> None:
        """Load new data of the same dimensions (ProxQP ``update``), else re-initialise."""
        if self._dims(problem) != self.dims or (self.backend == "sparse"):
            # the sparse update needs an identical sparsity pattern; re-init is the safe choice
            self._init(problem)
            return
        t0 = time.perf_counter()
        self.qp.update(**self._data(problem))
        self.problem = problem
        self.last_setup_time_s = time.perf_counter() - t0

    def solve(self, warm_start: WarmStart | None = None) -> BackendResult:
        from proxsuite import proxqp

        p = self.problem
        t0 = time.perf_counter()
        if warm_start is not None and warm_start.x is not None:
            self.qp.settings.initial_guess = proxqp.InitialGuess.WARM_START
            y0 = warm_start.y if p.m_eq else None
            if self.backend == "dense":
                z0 = warm_start.stacked_duals(0, p.m_in, p.n if p.has_box else 0)
            else:
                z0 = warm_start.stacked_duals(0, p.m_in, p.n if p.has_box else 0)
            self.qp.solve(np.asarray(warm_start.x, float), y0, z0)
        else:
            self.qp.settings.initial_guess = (proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
                                              if self.solved_once else proxqp.InitialGuess.NO_INITIAL_GUESS)
            self.qp.solve()
        dt = time.perf_counter() - t0
        self.solved_once = True
        r = self.qp.results
        S = proxqp.QPSolverOutput
        status = {S.PROXQP_SOLVED: "solved", S.PROXQP_MAX_ITER_REACHED: "max_iter",
                  S.PROXQP_PRIMAL_INFEASIBLE: "infeasible", S.PROXQP_DUAL_INFEASIBLE: "infeasible",
                  S.PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: "infeasible"}.get(r.info.status, "failed")
        ok = status == "solved" and np.all(np.isfinite(r.x))
        z_all = np.array(r.z, float)
        z = z_all[:p.m_in] if (ok and p.m_in) else None
        zb = z_all[p.m_in:p.m_in + p.n] if (ok and p.has_box) else None
        return BackendResult(x=np.array(r.x, float) if ok else None,
                             y=np.array(r.y, float) if (ok and p.m_eq) else None, z=z, z_box=zb,
                             status=status, solver_status=str(r.info.status),
                             solve_time_s=dt + self.last_setup_time_s, setup_time_s=self.last_setup_time_s,
                             iterations=int(r.info.iter))


def solve(problem: Problem, backend: str = "dense", warm_start: WarmStart | None = None,
          **settings: Any) -> BackendResult:
    """One-shot ProxQP solve."""
    return ProxQPWorkspace(problem, backend=backend, **settings).solve(warm_start)


def available() -> list[str]:
    try:
        import proxsuite  # noqa: F401
    except ImportError:
        return []
    return ["proxqp_dense", "proxqp_sparse"]
