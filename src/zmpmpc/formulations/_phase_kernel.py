"""An optional compiled form of the QP adjusters' f3/f4 cycle on a support phase seen before: the QP of
:meth:`zmpmpc.formulations.mpc_phase.PhaseMaps.problem`, its solve by the dense Goldfarb-Idnani method of
:mod:`zmpmpc.qp._gi_kernel` with the residual check of :func:`zmpmpc.qp.solve.check`, and the decision of
:meth:`~zmpmpc.formulations.mpc_phase.PhaseMaps.first_zmp`, in one C call.

What the call does, in the notation of :mod:`zmpmpc.formulations.mpc_phase` (its module docstring has the
algebra, Eqs. 7, 9 and 12-15):

* out = M U (the phase's stacked products times U = [A; F; z], one column per axis);
* P = P0, q = q0, G = G0 with the cycle's entries written in: q_w (the rows "qw"), q_d ("qd"), the d-nu and
  w-nu couplings of P and G's nu column (f4: "kg", "gnu0" + "gnu1"), P_nunu and q_nu from the quadratic
  forms sum_a U_a' C U_a ("quad"), h = out_h0,x + out_h1,y plus the sole's half extents and the landing box;
  the empty-box test of :class:`zmpmpc.landing.StepOffsetBox` (return code 4, the caller raises as
  ``PhaseMaps.problem`` does);
* the solve, with the Cholesky factor of P's constant leading block blockdiag(Pww, Pww) (and its inverse)
  computed once per condensed maps: only the border rows of L and L^-1 are factored per cycle; the slack of a
  ZMP row, R_f[:, r] . p(i) through PvE (``PhaseMaps.zmp_rows``), takes two dots of nb per sample instead of one
  of n per row;
* the check's residuals, and (d, nu, p(k_s+1)) with p(1) = Pz[0] z + Pr[0](W A + s d + D W A nu) + PvE[0] w.

The problem arrays are written into the caller's buffers, so the cycle's :class:`zmpmpc.qp.Problem` is the
one the kernel solved (``tests/test_qp_phase.py`` compares it with ``PhaseMaps.problem`` entry by entry and
the decisions with the recorded ones). The arithmetic is in a different order than numpy's: the problem
agrees with ``PhaseMaps.problem`` to rounding (~1e-15 relative), not bit for bit. Without a C compiler
(or with ``ZMPMPC_NO_KERNEL=1``) :func:`load` returns None and the Python path runs.
"""

from __future__ import annotations

import ctypes

from zmpmpc import _ckernel

#: the layout integers passed to the kernel, in this order (PhaseMaps.kernel_args)
LAYOUT = ("n", "m", "nU", "rows", "nb", "K4", "n_land", "footstep", "duration", "i_d", "i_nu", "n_quad",
          "qw", "p1", "qd", "kg", "gnu0", "gnu1", "h0", "h1", "quad", "k", "nz")
#: the phase's arrays, by address, in this order
PHASE_ARRAYS = ("M", "P0", "q0", "G0", "h_half", "lb", "ub", "PvE0", "L11", "Linv11", "zidx", "zE", "PvE")
#: the cycle's buffers, by address, in this order
CYCLE_ARRAYS = ("U", "area", "out", "P", "q", "G", "h", "work", "iwork", "x", "z", "z_box", "res", "io", "dec")

def load() -> ctypes.CDLL | None:
    """The compiled library with ``zmpmpc_phase_cycle`` (``src/zmpmpc/_kernels/phase.c``) and the solver of
    :mod:`zmpmpc.qp._gi_kernel` it calls (``gi.c``, linked into the same library ``zmpmpc_gi``), or None when it is
    not available (:func:`zmpmpc._ckernel.library`)."""
    return _ckernel.library("zmpmpc_gi")
