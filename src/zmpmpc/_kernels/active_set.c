/* The compiled dual-space loop of the full f4 (zmpmpc.formulations._active_set_kernel; the algorithm in the module
   docstring of zmpmpc.formulations.mpc_active_set). Built with -O3 (zmpmpc._ckernel.LIBRARIES). */
#include <math.h>
#include <stdint.h>
#include <string.h>

/* BR(a, c)[i]: i < hk the rows of B^-1 R_a[:, c] (Z_a, B^-1 q_a), hk + h the rows of PvE B^-1 R_a[:, c] */
#define BZ(a, i, c) BR[(long)((a) * c1 + (c)) * L + (i)]
#define PZ(a, h, c) BR[(long)((a) * c1 + (c)) * L + hk + (h)]

/* LU with partial pivoting of the n x n matrix a (row-major, overwritten), solve a x = b (b overwritten by x).
   Returns 0, or 1 when a pivot is exactly 0 (singular, as LAPACK's dgesv info > 0). */
static int lu_solve(double *a, double *b, int n, int *piv) {
    for (int c = 0; c < n; c++) {
        int p = c; double best = fabs(a[c * n + c]);
        for (int r = c + 1; r < n; r++) { double v = fabs(a[r * n + c]); if (v > best) { best = v; p = r; } }
        if (best == 0.0) return 1;
        piv[c] = p;
        if (p != c) {
            for (int t = 0; t < n; t++) { double s = a[c * n + t]; a[c * n + t] = a[p * n + t]; a[p * n + t] = s; }
            double s = b[c]; b[c] = b[p]; b[p] = s;
        }
        double d = a[c * n + c];
        for (int r = c + 1; r < n; r++) {
            double f = a[r * n + c] / d;
            if (f != 0.0) {
                for (int t = c + 1; t < n; t++) a[r * n + t] -= f * a[c * n + t];
                b[r] -= f * b[c];
            }
        }
    }
    for (int r = n - 1; r >= 0; r--) {
        double s = b[r];
        for (int t = r + 1; t < n; t++) s -= a[r * n + t] * b[t];
        b[r] = s / a[r * n + r];
    }
    return 0;
}

/* inverse of the small n x n matrix s (row-major) into out by Gauss-Jordan with partial pivoting; 1: singular */
static int small_inv(const double *s, double *out, int n) {
    double a[64], e[64];
    if (n > 8) return 1;
    for (int i = 0; i < n * n; i++) { a[i] = s[i]; e[i] = 0.0; }
    for (int i = 0; i < n; i++) e[i * n + i] = 1.0;
    for (int c = 0; c < n; c++) {
        int p = c; double best = fabs(a[c * n + c]);
        for (int r = c + 1; r < n; r++) { double v = fabs(a[r * n + c]); if (v > best) { best = v; p = r; } }
        if (best == 0.0) return 1;
        if (p != c) for (int t = 0; t < n; t++) {
            double u = a[c * n + t]; a[c * n + t] = a[p * n + t]; a[p * n + t] = u;
            u = e[c * n + t]; e[c * n + t] = e[p * n + t]; e[p * n + t] = u;
        }
        double d = a[c * n + c];
        for (int t = 0; t < n; t++) { a[c * n + t] /= d; e[c * n + t] /= d; }
        for (int r = 0; r < n; r++) if (r != c) {
            double f = a[r * n + c];
            if (f != 0.0) for (int t = 0; t < n; t++) {
                a[r * n + t] -= f * a[c * n + t];
                e[r * n + t] -= f * e[c * n + t];
            }
        }
    }
    for (int i = 0; i < n * n; i++) out[i] = e[i];
    return 0;
}

/* Arguments: sizes k (v variables, 2 hk), n, H (rows of PvE), nz (ZMP rows), m (rows of G), nbnd (bound rows);
   Pb = P[:, k:] (n x nbd; P symmetric), q (n), Gb_in = G[:, k:] (m x nbd), hall (m + nbnd),
   b_idx/b_sgn (the bounds as rows sgn x_i <= sgn bound_i),
   idx (nz, sample row of PvE), Es (nz x 2), Kpp (H x H), BMT (hk x (hk + H): [B^-1; PvE B^-1]'), Mv (H x hk,
   PvE B^-1);
   A (capacity m + nbnd, in: the carried rows, out: the working set), na_io (in/out its size), max_iter, tol;
   out: x (n), lam (m + nbnd), iters; work: doubles, see the Python caller's layout (work_sizes).
   Returns 0 solved, 1 max_iter, 2 infeasible (dependent row no multiplier absorbs), 3 singular S_b or bad size. */
int dual_loop(int k, int n, int H, int nz, int m, int nbnd,
              const double *Pb, const double *q, const double *Gb_in, const double *hall,
              const int64_t *b_idx, const double *b_sgn, const int64_t *idx, const double *Es,
              const double *Kpp, const double *BMT, const double *Mv,
              int64_t *A, int64_t *na_io, int max_iter, double tol,
              double *x, double *lam_out, int64_t *iters, double *work, int64_t *iwork) {
    int hk = k / 2, nbd = n - k, c1 = nbd + 1, mall = m + nbnd;
    if (nbd < 1 || nbd > 8 || 2 * hk != k) return 3;
    /* work layout */
    int L = hk + H;
    double *BR = work;                       /* 2 c1 columns of L: [B^-1; PvE B^-1] [P_vb,a q_a] */
    double *Gb = BR + (long)2 * c1 * L;      /* mall x nbd */
    double *U = Gb + mall * nbd;             /* mall x nbd */
    double *US = U + mall * nbd;             /* mall x nbd */
    double *r0 = US + mall * nbd;            /* mall */
    double *r = r0 + mall;                   /* mall */
    double *Kc = r + mall;                   /* mall columns of mall (column c at Kc + c * mall) */
    double *KA = Kc + (long)mall * mall;     /* mall x mall */
    double *z = KA + (long)mall * mall;      /* mall */
    double *lam = z + mall;                  /* mall */
    double *cdir = lam + mall;               /* mall */
    double *wv = cdir + mall;                /* 2 x H */
    double *xu = wv + 2 * H;                 /* n */
    int *piv = (int *)iwork;                 /* mall ints (iwork holds mall longs) */
    double Sb[64], Sbi[64], w[8], w2[8], yb[8];
    /* R_a = [P[a hk + i, k + c] (c < nbd), q[a hk + i]]; BR(a, c) = [B^-1; PvE B^-1] R_a[:, c] (length
       L = hk + H), accumulated over BMT = [B^-1; PvE B^-1]' (rows contiguous: vectorisable), zeros skipped;
       one pass over BMT (its row jj stays in cache for every column) */
    for (int i = 0; i < 2 * c1 * L; i++) BR[i] = 0.0;
    for (int jj = 0; jj < hk; jj++) {
        const double *restrict bm = BMT + (long)jj * L;
        for (int a = 0; a < 2; a++) for (int c = 0; c < c1; c++) {
            double v = (c < nbd) ? Pb[(long)(a * hk + jj) * nbd + c] : q[a * hk + jj];
            if (v == 0.0) continue;
            double *restrict out = BR + (long)(a * c1 + c) * L;
            for (int i = 0; i < L; i++) out[i] += bm[i] * v;
        }
    }
    /* S_b = P_bb - sum_a P_b,a Z_a */
    for (int b1 = 0; b1 < nbd; b1++) for (int b2 = 0; b2 < nbd; b2++) {
        double s = Pb[(long)(k + b1) * nbd + b2];
        for (int a = 0; a < 2; a++)
            for (int i = 0; i < hk; i++) s -= Pb[(long)(a * hk + i) * nbd + b1] * BZ(a, i, b2);  /* P symmetric */
        Sb[b1 * nbd + b2] = s;
    }
    if (small_inv(Sb, Sbi, nbd)) return 3;
    /* w = S_b^-1 (q_b - sum_a Z_a' q_a); x_u = [Z_a w - B^-1 q_a; -w] */
    {
        double t[8];
        for (int b = 0; b < nbd; b++) {
            double s = q[k + b];
            for (int a = 0; a < 2; a++)
                for (int i = 0; i < hk; i++) s -= BZ(a, i, b) * q[a * hk + i];
            t[b] = s;
        }
        for (int b = 0; b < nbd; b++) {
            double s = 0.0;
            for (int c = 0; c < nbd; c++) s += Sbi[b * nbd + c] * t[c];
            w[b] = s;
        }
        for (int a = 0; a < 2; a++)
            for (int i = 0; i < hk; i++) {
                double s = 0.0;
                for (int b = 0; b < nbd; b++) s += BZ(a, i, b) * w[b];
                xu[a * hk + i] = s - BZ(a, i, nbd);
            }
        for (int b = 0; b < nbd; b++) xu[k + b] = -w[b];
    }
    /* rows: G_b, U = G_v Z - G_b, r0 = G x_u - h, US = U S_b^-1 */
    for (int j = 0; j < mall; j++) {
        double *gb = Gb + (long)j * nbd, *u = U + (long)j * nbd;
        if (j < m) for (int b = 0; b < nbd; b++) gb[b] = Gb_in[(long)j * nbd + b];
        else {
            for (int b = 0; b < nbd; b++) gb[b] = 0.0;
            gb[b_idx[j - m] - k] = b_sgn[j - m];
        }
        double s = -hall[j];
        for (int b = 0; b < nbd; b++) { u[b] = -gb[b]; s += gb[b] * xu[k + b]; }
        if (j < nz) {
            long ij = idx[j];
            double ex = Es[2 * j], ey = Es[2 * j + 1];
            double t = 0.0;
            for (int b = 0; b < nbd; b++) {
                double gz = ex * PZ(0, ij, b) + ey * PZ(1, ij, b);
                u[b] += gz;
                t += gz * w[b];
            }
            s += t - ex * PZ(0, ij, nbd) - ey * PZ(1, ij, nbd);
        }
        r0[j] = s;
        double *us = US + (long)j * nbd;
        for (int b = 0; b < nbd; b++) {
            double v = 0.0;
            for (int c = 0; c < nbd; c++) v += u[c] * Sbi[c * nbd + b];
            us[b] = v;
        }
    }
    long na = *na_io;
    /* the column K[:, j] into slot c */
    #define COL(jj, slot) do { \
        long j_ = (jj); double *col_ = Kc + (long)(slot) * mall; const double *uj_ = U + j_ * nbd; \
        for (int i_ = 0; i_ < mall; i_++) { const double *us_ = US + (long)i_ * nbd; double v_ = 0.0; \
            for (int b_ = 0; b_ < nbd; b_++) { v_ += us_[b_] * uj_[b_]; } col_[i_] = v_; } \
        if (j_ < nz) { const double *kr_ = Kpp + idx[j_] * (long)H; double ex_ = Es[2 * j_], ey_ = Es[2 * j_ + 1]; \
            for (int i_ = 0; i_ < nz; i_++) col_[i_] += (Es[2 * i_] * ex_ + Es[2 * i_ + 1] * ey_) * kr_[idx[i_]]; } \
    } while (0)
    for (long c = 0; c < na; c++) { COL(A[c], c); lam[c] = 0.0; }
    int it = 0, status = 1;
    while (it < max_iter) {
        it++;
        if (na) {
            for (long a = 0; a < na; a++) {
                z[a] = r0[A[a]];
                for (long b = 0; b < na; b++) KA[a * na + b] = Kc[b * mall + A[a]];
            }
            if (lu_solve(KA, z, (int)na, piv)) { na--; continue; }
            double alpha = INFINITY; int anyneg = 0;
            for (long a = 0; a < na; a++) if (z[a] < 0.0) {
                anyneg = 1; double ra = lam[a] / (lam[a] - z[a]); if (ra < alpha) alpha = ra;
            }
            if (anyneg) {
                long o = 0;
                for (long a = 0; a < na; a++) {
                    int out = 0;
                    if (z[a] < 0.0) { double ra = lam[a] / (lam[a] - z[a]); if (ra <= alpha) out = 1; }
                    double la = lam[a] + alpha * (z[a] - lam[a]);
                    if (!out) {
                        if (o != a) { A[o] = A[a]; memcpy(Kc + o * mall, Kc + a * mall, sizeof(double) * mall); }
                        lam[o] = la; o++;
                    }
                }
                na = o;
                continue;
            }
            for (long a = 0; a < na; a++) lam[a] = z[a];
            for (int i = 0; i < mall; i++) r[i] = r0[i];
            for (long a = 0; a < na; a++) { const double *col = Kc + a * mall; double la = lam[a];
                for (int i = 0; i < mall; i++) r[i] -= col[i] * la; }
        } else {
            for (int i = 0; i < mall; i++) r[i] = r0[i];
        }
        long j = 0; double best = r[0];
        for (int i = 1; i < mall; i++) if (r[i] > best) { best = r[i]; j = i; }
        int inA = 0;
        for (long a = 0; a < na; a++) if (A[a] == j) { inA = 1; break; }
        if (best > tol && !inA) {
            COL(j, na);
            int partner = 0;
            if (j < nz) for (long a = 0; a < na; a++) if (A[a] == (j ^ 1)) { partner = 1; break; }
            if (na && (j >= nz || partner)) {
                for (long a = 0; a < na; a++) {
                    cdir[a] = Kc[na * mall + A[a]];
                    for (long b = 0; b < na; b++) KA[a * na + b] = Kc[b * mall + A[a]];
                }
                double kdot = 0.0;
                int sing = lu_solve(KA, cdir, (int)na, piv);
                double Kjj = Kc[na * mall + j];
                for (long a = 0; a < na; a++) kdot += Kc[na * mall + A[a]] * cdir[a];   /* K_Aj . c */
                double ref = Kjj > 1e-300 ? Kjj : 1e-300;
                if (!sing && Kjj - kdot <= 1e-10 * ref) {
                    double cmax = 0.0;
                    for (long a = 0; a < na; a++) if (fabs(cdir[a]) > cmax) cmax = fabs(cdir[a]);
                    double thr = 1e-12 * (cmax > 1.0 ? cmax : 1.0);
                    double t = INFINITY; long iout = -1;
                    for (long a = 0; a < na; a++) if (cdir[a] > thr) {
                        double ra = lam[a] / cdir[a];
                        if (ra < t) { t = ra; iout = a; }
                    }
                    if (iout < 0) { status = 2; break; }
                    for (long a = 0; a < na; a++) lam[a] -= t * cdir[a];
                    A[na] = j; lam[na] = t;
                    long o = 0;
                    for (long a = 0; a <= na; a++) {
                        if (a == iout) continue;
                        if (o != a) { A[o] = A[a]; memcpy(Kc + o * mall, Kc + a * mall, sizeof(double) * mall); }
                        lam[o] = lam[a]; o++;
                    }
                    na = o;
                    continue;
                }
            }
            A[na] = j; lam[na] = 0.0; na++;
            continue;
        }
        status = 0;
        break;
    }
    #undef COL
    *iters = it;
    *na_io = na;
    for (long a = 0; a < na; a++) lam_out[a] = lam[a];
    for (int i = 0; i < n; i++) x[i] = xu[i];
    if (status != 0 || na == 0) return status;
    /* x = x_u - P^-1 G_A' lambda: wv_a = sum lambda_j Es_j,a e_{i_j}, y_b = G_b,A' lambda */
    for (int i = 0; i < 2 * H; i++) wv[i] = 0.0;
    for (int b = 0; b < nbd; b++) yb[b] = 0.0;
    for (long a = 0; a < na; a++) {
        long j = A[a]; double la = lam[a];
        for (int b = 0; b < nbd; b++) yb[b] += Gb[j * nbd + b] * la;
        if (j < nz) { wv[idx[j]] += la * Es[2 * j]; wv[H + idx[j]] += la * Es[2 * j + 1]; }
    }
    {
        double t[8];
        for (int b = 0; b < nbd; b++) {
            double s = yb[b];
            for (int aa = 0; aa < 2; aa++)
                for (int i = 0; i < H; i++) s -= PZ(aa, i, b) * wv[aa * H + i];
            t[b] = s;
        }
        for (int b = 0; b < nbd; b++) {
            double s = 0.0;
            for (int c = 0; c < nbd; c++) s += Sbi[b * nbd + c] * t[c];
            w2[b] = s;
        }
    }
    for (int aa = 0; aa < 2; aa++) {
        double *xa = x + aa * hk;
        for (int i = 0; i < hk; i++) {
            double s = 0.0;
            for (int b = 0; b < nbd; b++) s += BZ(aa, i, b) * w2[b];
            xa[i] += s;
        }
        for (int h = 0; h < H; h++) {
            double wh = wv[aa * H + h];
            if (wh == 0.0) continue;
            const double *mv = Mv + (long)h * hk;
            for (int i = 0; i < hk; i++) xa[i] -= mv[i] * wh;
        }
    }
    for (int b = 0; b < nbd; b++) x[k + b] -= w2[b];
    return 0;
}
