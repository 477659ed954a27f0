"""The project's own active-set solver of the condensed MPC (``"active_set"``):
:class:`zmpmpc.formulations.mpc_active_set.ActiveSetMPC` as a registry backend.

It applies to the problems of :func:`zmpmpc.formulations.mpc.build_problem_cached` and the phase path
(:mod:`zmpmpc.formulations.mpc_phase`), which carry their condensed maps as ``meta["P_vv_token"]`` (the constant
block P_vv = blockdiag(Pww, Pww)), the ZMP rows' structure ``meta["zmp_rows"]`` and the cycle's sample index
``meta["t_index"]`` (the rows' integer codes: :func:`zmpmpc.formulations.mpc_active_set.codes_of`). A workspace per
(condensed maps, n) is held here, module-wide, and carries the active set from one call to the next (a warm start
only: the optimum is unique, P is positive definite). Any other problem, or an answer the solver does not reach
(``max_iter``, ``infeasible``), goes to quadprog (Goldfarb-Idnani's dual method, exact): the result is then
quadprog's. The QP adjusters hold their own workspace instead (``MPCFormulation.solve``), so a rollout does not
depend on what ran before it in the process.
"""

from __future__ import annotations

from typing import Any

from zmpmpc.qp.backends import BackendResult, WarmStart
from zmpmpc.qp.problem import Problem

_WS: dict[tuple[int, int], tuple[Any, Any]] = {}


def available() -> list[str]:
    return ["active_set"]


def applies(problem: Problem) -> bool:
    """Whether ``problem`` carries the structure the solver uses (module docstring)."""
    cm = problem.meta.get("P_vv_token")
    return (problem.A is None and cm is not None and getattr(cm, "Pww", None) is not None
            and getattr(cm, "PvE", None) is not None and problem.meta.get("zmp_rows") is not None)


def workspace(cm: Any, n: int):
    """A new :class:`ActiveSetMPC` for problems of ``n`` variables built from the condensed maps ``cm``."""
    import numpy as np

    from zmpmpc.formulations.mpc_active_set import ActiveSetMPC

    nb = cm.Pww.shape[0]
    P_vv = np.zeros((2 * nb, 2 * nb))
    P_vv[:nb, :nb] = cm.Pww
    P_vv[nb:, nb:] = cm.Pww
    return ActiveSetMPC(P_vv, n, block_token=cm)


def solve_with(ws: Any, problem: Problem) -> BackendResult:
    """``ws.solve`` with the problem's row codes (an answer the loop does not reach is quadprog's, inside)."""
    from zmpmpc.formulations.mpc_active_set import codes_of

    return ws.solve(problem, codes_of(problem))


def solve(problem: Problem, warm_start: WarmStart | None = None, **settings: Any) -> BackendResult:
    if settings:
        raise ValueError(f"solver 'active_set' takes no settings, got {sorted(settings)}")
    from zmpmpc.qp.backends import quadprog_backend

    if not applies(problem):
        return quadprog_backend.solve(problem, warm_start)
    cm = problem.meta["P_vv_token"]
    key = (id(cm), problem.n)
    held = _WS.get(key)
    if held is None or held[0] is not cm:
        if len(_WS) > 16:
            _WS.clear()
        held = _WS[key] = (cm, workspace(cm, problem.n))
    return solve_with(held[1], problem)
