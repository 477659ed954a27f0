"""Solver backends. Each module imports its solver package lazily (inside functions).

Every backend returns a :class:`BackendResult`; :func:`zmpmpc.qp.solve.solve_problem` turns
it into a checked :class:`zmpmpc.qp.solution.Solution`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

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
