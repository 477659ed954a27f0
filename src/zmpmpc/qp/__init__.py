"""QP layer: one :class:`Problem` type, one :func:`solve_problem` over many solvers.

Solver packages are imported only inside the backend modules, so importing this package
costs nothing but numpy/scipy.
"""

from zmpmpc.qp.problem import Problem
from zmpmpc.qp.solution import Solution, SolveError
from zmpmpc.qp.solve import available_solvers, resolve_solver, solve_problem

__all__ = ["Problem", "Solution", "SolveError", "available_solvers", "resolve_solver", "solve_problem"]
