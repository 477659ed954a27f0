"""Solver backends and their registry. Each module imports its solver package lazily.

Every backend returns a :class:`BackendResult`; :func:`zmpmpc.qp.solve.solve_problem` turns
it into a checked :class:`zmpmpc.qp.solution.Solution`.

Registry (filled once, here, as ``qpsolvers/solvers/__init__.py`` does): :data:`FAMILIES` maps a
family name to a :class:`Backend` (its module, how to recognise its solver names, and an adapter
``solve(problem, name, warm_start, **settings)``). A family's installed names are probed the first
time that family is asked for and cached (:meth:`Backend.names`): asking for ``"qpsolvers:daqp"``
imports qpsolvers only, never CasADi. Adding a backend = one module with ``available()`` and
``solve(...)`` + one entry in :data:`FAMILIES`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np


@dataclass
class BackendResult:
    """Raw backend answer (multipliers in qpsolvers' sign convention)."""

    x: np.ndarray | None
    y: np.ndarray | None
    z: np.ndarray | None
    z_box: np.ndarray | None
    status: str            # normalised: solved | infeasible | max_iter | time_limit | failed
    solver_status: str     # backend's own status text
    solve_time_s: float
    setup_time_s: float = float("nan")
    iterations: int = -1
    info: dict[str, Any] = field(default_factory=dict)


def split_box_duals(lam: np.ndarray, n_rows: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Split stacked multipliers [rows; box] (lengths n_rows, n)."""
    return lam[:n_rows], lam[n_rows:n_rows + n]


@dataclass
class WarmStart:
    """Initial guess: primal x and optionally the multipliers (qpsolvers sign convention)."""

    x: np.ndarray | None = None
    y: np.ndarray | None = None
    z: np.ndarray | None = None
    z_box: np.ndarray | None = None

    def stacked_duals(self, m_eq: int, m_in: int, n_box: int) -> np.ndarray | None:
        """[y; z; z_box] if every needed block is present with the right size, else None."""
        parts = []
        for v, m in ((self.y, m_eq), (self.z, m_in), (self.z_box, n_box)):
            if m == 0:
                continue
            if v is None or len(v) != m:
                return None
            parts.append(np.asarray(v, float))
        return np.concatenate(parts) if parts else None


@dataclass
class Backend:
    """One solver family: ``module`` (imported on first use), ``owns(name)`` (is ``name`` one of
    this family's canonical names?) and ``call(module, problem, name, warm_start, **settings)``."""

    family: str
    module: str
    owns: Callable[[str], bool]
    call: Callable[..., BackendResult]
    _names: tuple[str, ...] | None = field(default=None, repr=False)
    _module: Any = field(default=None, repr=False)

    def load(self) -> Any:
        """The backend module (imported on first use, then held)."""
        if self._module is None:
            self._module = importlib.import_module(self.module)
        return self._module

    def names(self) -> tuple[str, ...]:
        """The installed solver names of this family (probed once, then cached)."""
        if self._names is None:
            self._names = tuple(self.load().available())
        return self._names

    def solve(self, problem: Any, name: str, warm_start: WarmStart | None = None, **settings: Any) -> BackendResult:
        return self.call(self.load(), problem, name, warm_start, **settings)


_PKG = "zmpmpc.qp.backends"

#: The registry: family -> Backend, in the order :func:`zmpmpc.qp.available_solvers` lists them.
FAMILIES: dict[str, Backend] = {
    "osqp": Backend("osqp", f"{_PKG}.osqp_backend", lambda n: n == "osqp",
                    lambda mod, pr, name, ws, **kw: mod.solve(pr, ws, **kw)),
    "proxsuite": Backend("proxsuite", f"{_PKG}.proxsuite_backend", lambda n: n in ("proxqp_dense", "proxqp_sparse"),
                         lambda mod, pr, name, ws, **kw: mod.solve(pr, name.split("_", 1)[1], ws, **kw)),
    "daqp": Backend("daqp", f"{_PKG}.daqp_backend", lambda n: n == "daqp",
                    lambda mod, pr, name, ws, **kw: mod.solve(pr, ws, **kw)),
    "quadprog": Backend("quadprog", f"{_PKG}.quadprog_backend", lambda n: n == "quadprog",
                        lambda mod, pr, name, ws, **kw: mod.solve(pr, ws, **kw)),
    "qpsolvers": Backend("qpsolvers", f"{_PKG}.qpsolvers_backend", lambda n: n.startswith("qpsolvers:"),
                         lambda mod, pr, name, ws, **kw: mod.solve(pr, name.split(":", 1)[1], ws, **kw)),
    "active_set": Backend("active_set", f"{_PKG}.active_set_backend", lambda n: n == "active_set",
                          lambda mod, pr, name, ws, **kw: mod.solve(pr, ws, **kw)),
    "gi": Backend("gi", f"{_PKG}.gi_backend", lambda n: n == "gi",
                  lambda mod, pr, name, ws, **kw: mod.solve(pr, ws, **kw)),
    "casadi": Backend("casadi", f"{_PKG}.casadi_backend", lambda n: n.startswith("casadi:"),
                      lambda mod, pr, name, ws, **kw: mod.solve(pr, name.split(":", 1)[1], ws, **kw)),
}

#: Other spellings accepted by :func:`canonical_name` -> canonical name.
ALIASES: dict[str, str] = {"proxsuite": "proxqp_dense"}


def canonical_name(solver: str) -> str:
    """The canonical spelling of ``solver`` without probing anything: an alias, a name one family
    owns, or a bare ``"<name>"`` read as ``"qpsolvers:<name>"``."""
    solver = ALIASES.get(solver, solver)
    if any(b.owns(solver) for b in FAMILIES.values()):
        return solver
    if ":" not in solver:
        return f"qpsolvers:{solver}"
    return solver


_OWNER: dict[str, Backend] = {}


def family_of(name: str) -> Backend | None:
    """The family that owns the canonical ``name``, or None (cached per name)."""
    b = _OWNER.get(name)
    if b is not None:
        return b
    for b in FAMILIES.values():
        if b.owns(name):
            _OWNER[name] = b
            return b
    return None
