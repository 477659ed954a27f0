"""Compiled dense dual active-set solver (Goldfarb and Idnani) with the residual check of
:func:`zmpmpc.qp.solve.check`, for the small QPs the adjusters solve every cycle.

Problem (the package's form):

    min 1/2 x'P x + q'x   s.t.  G x <= h,  A x = b,  lb <= x <= ub        (P symmetric positive definite),

each finite bound a row (-x_i <= -lb_i, x_i <= ub_i). The method is Goldfarb and Idnani's dual
algorithm (Math. Programming 27, 1983), the one quadprog implements: start at the unconstrained optimum
x = -P^-1 q (P = L L', J = L^-T); repeatedly take the most violated row p (written as n_p'x >= b_p with
n_p = -g_p, b_p = -h_p), and with d = J'n_p, the primal step z = J_2 d_2 (J_2: the columns of J after
the q active ones) and the dual step r = R^-1 d_1 (R: the q x q upper triangle of the active normals in
the frame J), step by t = min(t1, t2), t1 = min_{r_j > 0} u_j / r_j (a multiplier reaches 0: that row
leaves), t2 = -s_p / (z'n_p) (row p becomes active: it enters). J and R are updated by Givens rotations
when a row enters (zeroing d below position q) or leaves (restoring R's triangle). Every iterate is dual
feasible (u >= 0) and the loop ends when no row is violated by more than ``tol``: then x, u satisfy the
KKT conditions, i.e. x is *the* optimum (unique: P is positive definite), the same x as any exact solver
(DAQP, quadprog) up to rounding.

Why compiled: for the adjusters' QPs (5 to 36 variables, 8 to ~100 rows) the arithmetic is ~10-40 kflop,
a few microseconds in C, far less than a call through a Python binding with its array conversions and the
residual check in numpy (docs/qp.md, "History"). The check (objective, primal
residual, stationarity residual and its scale, duality gap) uses the formulas of
:func:`zmpmpc.qp.solve.check` on the problem's data, not the solver's internal state.

The equality rows enter first, each with a full step, and never leave (quadprog's ``meq``). Multipliers are
returned in qpsolvers' convention: z >= 0 for G x <= h, y for A x = b, z_box = z_ub - z_lb, so that
P x + q + G'z + A'y + z_box = 0 at the optimum. Without a C compiler (or ``ZMPMPC_NO_KERNEL=1``) :func:`load`
returns None and the backend is not listed (:func:`zmpmpc.qp.available_solvers`).

The C is ``src/zmpmpc/_kernels/gi.c`` (its declarations in ``gi.h``, which the phase kernel includes), built by
the package's build (:mod:`zmpmpc._ckernel`).
"""

from __future__ import annotations

import ctypes

from zmpmpc import _ckernel


def load() -> ctypes.CDLL | None:
    """The compiled library ``zmpmpc_gi`` (``src/zmpmpc/_kernels/gi.c``: ``zmpmpc_gi``, ``zmpmpc_gi_work_sizes``, and
    the phase cycle of :mod:`zmpmpc.formulations._phase_kernel`), its signatures set
    (:data:`zmpmpc._ckernel.KERNELS`), or None when it is not available (:func:`zmpmpc._ckernel.library`)."""
    return _ckernel.library("zmpmpc_gi")
