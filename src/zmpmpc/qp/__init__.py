"""QP layer: one :class:`Problem` type, one :func:`solve_problem` over many solvers.

Solver packages are imported only inside the backend modules, so importing this package
costs nothing but numpy/scipy.
"""

from zmpmpc.qp.exceptions import ParamError, ProblemError, QPError, SolveError, SolverNotFound
from zmpmpc.qp.problem import Problem
from zmpmpc.qp.solution import Solution
from zmpmpc.qp.solve import available_solvers, resolve_solver, solve_problem

__all__ = ["ParamError", "Problem", "ProblemError", "QPError", "Solution", "SolveError", "SolverNotFound",
           "available_solvers", "resolve_solver", "solve_problem"]
