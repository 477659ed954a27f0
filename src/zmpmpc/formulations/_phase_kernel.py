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

from zmpmpc._ckernel import compiled_library

#: the layout integers passed to the kernel, in this order (PhaseMaps.kernel_args)
LAYOUT = ("n", "m", "nU", "rows", "nb", "K4", "n_land", "footstep", "duration", "i_d", "i_nu", "n_quad",
          "qw", "p1", "qd", "kg", "gnu0", "gnu1", "h0", "h1", "quad", "k", "nz")
#: the phase's arrays, by address, in this order
PHASE_ARRAYS = ("M", "P0", "q0", "G0", "h_half", "lb", "ub", "PvE0", "L11", "Linv11", "zidx", "zE", "PvE")
#: the cycle's buffers, by address, in this order
CYCLE_ARRAYS = ("U", "area", "out", "P", "q", "G", "h", "work", "iwork", "x", "z", "z_box", "res", "io", "dec")

_PHASE_SOURCE = r"""
/* one f3/f4 cycle on a phase seen before (module docstring). lay: LAYOUT; sc = [w_nu, Pr0s, tol, max_iter];
   pa: PHASE_ARRAYS' addresses; wa: CYCLE_ARRAYS' addresses. Returns gi_solve's status, or 4 for an empty
   landing box (h is then written). dec = [d_x, d_y, nu, p1_x, p1_y, const]. */
int zmpmpc_phase_cycle(const int64_t *lay, const double *sc, const int64_t *pa, const int64_t *wa) {
    const int n = (int)lay[0], m = (int)lay[1], nU = (int)lay[2], rows = (int)lay[3], nb = (int)lay[4];
    const int K4 = (int)lay[5], n_land = (int)lay[6], footstep = (int)lay[7], duration = (int)lay[8];
    const int i_d = (int)lay[9], i_nu = (int)lay[10], n_quad = (int)lay[11];
    const int o_qw = (int)lay[12], o_p1 = (int)lay[13], o_qd = (int)lay[14], o_kg = (int)lay[15];
    const int o_g0 = (int)lay[16], o_g1 = (int)lay[17], o_h0 = (int)lay[18], o_h1 = (int)lay[19];
    const int o_quad = (int)lay[20], k = (int)lay[21], nz = (int)lay[22];
    const double *M = PTR(const double, pa[0]), *P0 = PTR(const double, pa[1]), *q0 = PTR(const double, pa[2]);
    const double *G0 = PTR(const double, pa[3]), *h_half = PTR(const double, pa[4]);
    const double *lb = PTR(const double, pa[5]), *ub = PTR(const double, pa[6]), *PvE0 = PTR(const double, pa[7]);
    const double *L11 = PTR(const double, pa[8]), *Linv11 = PTR(const double, pa[9]);
    zrows_t zr = {nz, nb, PTR(const int64_t, pa[10]), PTR(const double, pa[11]), PTR(const double, pa[12])};
    const double *U = PTR(const double, wa[0]), *area = PTR(const double, wa[1]);
    double *out = PTR(double, wa[2]), *P = PTR(double, wa[3]), *q = PTR(double, wa[4]), *G = PTR(double, wa[5]);
    double *h = PTR(double, wa[6]), *work = PTR(double, wa[7]);
    int *iwork = PTR(int, wa[8]);
    double *x = PTR(double, wa[9]), *z = PTR(double, wa[10]), *zbox = PTR(double, wa[11]), *res = PTR(double, wa[12]);
    int64_t *io = PTR(int64_t, wa[13]);
    double *dec = PTR(double, wa[14]);
    /* out = M U */
    for (int r = 0; r < rows; r++) {
        const double *Mr = M + (long)r * nU;
        double s0 = 0.0, s1 = 0.0;
        for (int j = 0; j < nU; j++) { s0 += Mr[j] * U[2 * j]; s1 += Mr[j] * U[2 * j + 1]; }
        out[2 * r] = s0; out[2 * r + 1] = s1;
    }
#define OUT(r, c) out[2 * (long)(r) + (c)]
    memcpy(P, P0, sizeof(double) * (size_t)n * n);
    memcpy(q, q0, sizeof(double) * (size_t)n);
    if (m) memcpy(G, G0, sizeof(double) * (size_t)m * n);
    for (int i = 0; i < nb; i++) { q[i] = OUT(o_qw + i, 0); q[nb + i] = OUT(o_qw + i, 1); }
    double quad[3] = {0.0, 0.0, 0.0};
    for (int t = 0; t < n_quad; t++) {
        double s = 0.0;
        for (int r = 0; r < nU; r++)
            s += OUT(o_quad + t * nU + r, 0) * U[2 * r] + OUT(o_quad + t * nU + r, 1) * U[2 * r + 1];
        quad[t] = s;
    }
    for (int i = 0; i < K4 + n_land; i++) h[i] = OUT(o_h0 + i, 0) + OUT(o_h1 + i, 1);
    for (int i = 0; i < K4; i++) h[i] += h_half[i];
    if (footstep) {
        q[i_d] = OUT(o_qd, 0); q[i_d + 1] = OUT(o_qd, 1);
        for (int j = 0; j < 4; j++) h[K4 + j] += area[j];
        if (h[K4] < -h[K4 + 1] || h[K4 + 2] < -h[K4 + 3]) return 4;
    }
    if (duration) {
        for (int i = 0; i < nb; i++) {
            P[(long)i * n + i_nu] = P[(long)i_nu * n + i] = OUT(o_kg + i, 0);
            P[(long)(nb + i) * n + i_nu] = P[(long)i_nu * n + nb + i] = OUT(o_kg + i, 1);
        }
        if (footstep) {
            P[(long)i_d * n + i_nu] = P[(long)i_nu * n + i_d] = OUT(o_kg + nb, 0);
            P[(long)(i_d + 1) * n + i_nu] = P[(long)i_nu * n + i_d + 1] = OUT(o_kg + nb, 1);
        }
        P[(long)i_nu * n + i_nu] = quad[1] + sc[0];
        q[i_nu] = quad[2];
        for (int i = 0; i < K4; i++) G[(long)i * n + i_nu] = OUT(o_g0 + i, 0) + OUT(o_g1 + i, 1);
    }
    int rc = gi_solve_checked(n, m, P, q, G, h, 0, 0, 0, lb, ub, k, L11, Linv11, nz ? &zr : 0, sc[2], (int)sc[3],
                              work, iwork, x, z, 0, zbox, res, io);
    dec[5] = 0.5 * quad[0];
    if (rc != 0) return rc;
    double dx = footstep ? x[i_d] : 0.0, dy = footstep ? x[i_d + 1] : 0.0, nu = duration ? x[i_nu] : 0.0;
    dec[0] = dx; dec[1] = dy; dec[2] = nu;
    for (int c = 0; c < 2; c++) {
        double s = OUT(o_p1, c) + sc[1] * (c ? dy : dx) + nu * OUT(o_p1 + 1, c);
        for (int i = 0; i < nb; i++) s += x[c * nb + i] * PvE0[i];
        dec[3 + c] = s;
    }
#undef OUT
    return 0;
}
"""

_LIB: ctypes.CDLL | None = None
_TRIED = False


def load() -> ctypes.CDLL | None:
    """The compiled library (``zmpmpc_phase_cycle`` and the solver of :mod:`zmpmpc.qp._gi_kernel` it calls),
    built on first use, or None without a compiler."""
    global _LIB, _TRIED
    if _TRIED:
        return _LIB
    _TRIED = True
    from zmpmpc.qp import _gi_kernel

    lib = compiled_library("phase_kernel", _gi_kernel.SOURCE + _PHASE_SOURCE, ("-O3", "-std=c99"))
    if lib is None:
        return None
    vp = ctypes.c_void_p
    f = lib.zmpmpc_phase_cycle
    f.restype = ctypes.c_int
    f.argtypes = [vp, vp, vp, vp]
    lib.zmpmpc_gi_work_sizes.restype = None
    lib.zmpmpc_gi_work_sizes.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int, vp]
    _LIB = lib
    return lib
