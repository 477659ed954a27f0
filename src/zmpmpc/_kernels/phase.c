/* One f3/f4 cycle of the QP adjusters on a phase seen before (zmpmpc.formulations._phase_kernel), solved by the
   Goldfarb-Idnani solver of gi.c (gi.h). Built with gi.c into one library, -O3 -std=c99. */
#include "gi.h"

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
    int rc = zmpmpc_gi_solve_checked(n, m, P, q, G, h, 0, 0, 0, lb, ub, k, L11, Linv11, nz ? &zr : 0, sc[2], (int)sc[3],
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
