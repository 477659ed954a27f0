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
"""

from __future__ import annotations

import ctypes

from zmpmpc._ckernel import compiled_library

SOURCE = r"""
#include <math.h>
#include <stdint.h>
#include <string.h>

/* an address passed in an int64 array */
#define PTR(T, v) ((T *)(intptr_t)(v))

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#define ZMP_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define ZMP_CLONES
#endif

/* a . b with four partial sums (breaks the add latency chain; the order differs from numpy's by rounding only) */
ZMP_CLONES static double dot(const double *a, const double *b, int n) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int i = 0;
    for (; i + 4 <= n; i += 4) {
        s0 += a[i] * b[i]; s1 += a[i + 1] * b[i + 1]; s2 += a[i + 2] * b[i + 2]; s3 += a[i + 3] * b[i + 3];
    }
    for (; i < n; i++) s0 += a[i] * b[i];
    return (s0 + s1) + (s2 + s3);
}

/* y += a x */
ZMP_CLONES static void axpy(double *y, const double *x, double a, int n) {
    for (int i = 0; i < n; i++) y[i] += a * x[i];
}

/* Givens rotation (c, s) with [c s; -s c] [a; b] = [hyp; 0] */
static void givens(double a, double b, double *c, double *s, double *hyp) {
    double r = hypot(a, b);
    if (r == 0.0) { *c = 1.0; *s = 0.0; *hyp = 0.0; return; }
    *c = a / r; *s = b / r; *hyp = r;
}

/* columns j, j+1 of the column-major n x n J: (J_j, J_j+1) <- (c J_j + s J_j+1, -s J_j + c J_j+1) */
ZMP_CLONES static void rot_cols(double *J, int n, int j, double c, double s) {
    double *a = J + (long)j * n, *b = a + n;
    for (int i = 0; i < n; i++) { double u = a[i], v = b[i]; a[i] = c * u + s * v; b[i] = -s * u + c * v; }
}

/* the row with d = J' n_p enters the active set at position na: rotations of J's columns zero d below na, and R
   (row stride n) gets d[0..na] as its column na */
static void enter(double *J, double *R, double *d, int n, int na) {
    for (int j = n - 1; j > na; j--) {
        if (d[j] == 0.0) continue;
        double c, s, hyp;
        givens(d[j - 1], d[j], &c, &s, &hyp);
        d[j - 1] = hyp; d[j] = 0.0;
        rot_cols(J, n, j - 1, c, s);
    }
    for (int a = 0; a <= na; a++) R[(long)a * n + na] = d[a];
}

/* r = R^-1 d for the na x na upper triangle of R (row stride n), by back substitution */
static void rsolve(const double *R, const double *d, double *r, int n, int na) {
    for (int a = na - 1; a >= 0; a--) {
        double s = d[a];
        for (int b = a + 1; b < na; b++) s -= R[(long)a * n + b] * r[b];
        r[a] = s / R[(long)a * n + a];
    }
}

/* the structure of the first nz rows of G (the condensed MPC's ZMP rows, zmpmpc.formulations.mpc_phase): row j's
   first 2 nbv entries are E[j, 0] PvE[idx[j]] and E[j, 1] PvE[idx[j]] (PvE: row-major, nbv columns), so its product
   with x takes two dots of nbv per sample instead of one of n per row; NULL or nz = 0: no structure */
typedef struct { int nz, nbv; const int64_t *idx; const double *E; const double *PvE; } zrows_t;

/* the solver (module docstring). J is column-major (J(i, j) = J[j n + i]), P and G row-major.
   k > 0: L11 (k x k, row-major) is the Cholesky factor of P[:k, :k] and Linv11 its inverse (both lower), given
   (P's leading block is constant across the calls of a caller: only the last n - k rows of L and L^-1 are computed).
   Equality rows A x = b (me of them) enter first, each oriented so that its step is a full one, and never leave
   (their multipliers may take either sign). work >= 2 n n + 4 n + 2 (2 n) + n doubles, iwork >= n + 2 n + (m + 2 n)
   ints. lb, ub may be NULL. Out: x (n), lam (m + nbnd + me: the multipliers of [G rows; bound rows] (>= 0) and
   y of the equality rows, in qpsolvers' sign), io[0] iterations, io[1] active rows,
   *nb_out the number of bound rows (their index / sign in iwork[n:], work[2 n n + 4 n:]).
   Returns 0 solved, 1 max_iter, 2 infeasible, 3 P not positive definite. */
static int gi_solve(int n, int m, const double *P, const double *q, const double *G, const double *h,
                    int me, const double *A, const double *b, const double *lb, const double *ub,
                    int k, const double *L11, const double *Linv11, const zrows_t *zr,
                    double tol, int max_iter, double *work, int *iwork, double *x, double *lam, int64_t *io,
                    int *nb_out) {
    double *J = work, *R = J + (long)n * n, *d = R + (long)n * n, *z = d + n, *r = z + n, *u = r + n;
    double *bs = u + n;               /* bound rows: their signs, then (bv) their right-hand sides */
    int *act = iwork, *bi = act + n;
    int nbnd = 0;
    if (lb) for (int i = 0; i < n; i++) if (isfinite(lb[i])) nbnd++;
    if (ub) for (int i = 0; i < n; i++) if (isfinite(ub[i])) nbnd++;
    int mall = m + nbnd;
    double *bv = bs + nbnd, *esg = bs + 4 * n;   /* esg: the orientation of each active equality row */
    int *in_act = bi + nbnd;
    {   /* bound rows: -x_i <= -lb_i, x_i <= ub_i (the finite sides), lb first */
        int c = 0;
        if (lb) for (int i = 0; i < n; i++) if (isfinite(lb[i])) { bi[c] = i; bs[c] = -1.0; bv[c] = -lb[i]; c++; }
        if (ub) for (int i = 0; i < n; i++) if (isfinite(ub[i])) { bi[c] = i; bs[c] = 1.0; bv[c] = ub[i]; c++; }
    }
    *nb_out = nbnd;
    for (int j = 0; j < mall + me; j++) { if (j < mall) in_act[j] = 0; lam[j] = 0.0; }
    io[0] = 0; io[1] = 0;
    /* P = L L' (L row-major in R as scratch); Linv = L^-1 row by row into J's columns (J = Linv') */
    double *L = R;
    if (k > 0) {
        for (int i = 0; i < k; i++) { memcpy(L + (long)i * n, L11 + (long)i * k, sizeof(double) * (size_t)(i + 1)); }
    }
    for (int i = k; i < n; i++)
        for (int j = 0; j <= i; j++) {
            double s = P[(long)i * n + j] - dot(L + (long)i * n, L + (long)j * n, j);
            if (i == j) { if (!(s > 0.0)) return 3; L[(long)i * n + i] = sqrt(s); }
            else L[(long)i * n + j] = s / L[(long)j * n + j];
        }
    memset(J, 0, sizeof(double) * (size_t)n * n);
    for (int i = 0; i < k; i++) memcpy(J + (long)i * n, Linv11 + (long)i * k, sizeof(double) * (size_t)(i + 1));
    /* row i of Linv: Linv(i, c) = (delta_ic - sum_{c <= t < i} L(i, t) Linv(t, c)) / L(i, i) */
    for (int i = k; i < n; i++) {
        const double *Li = L + (long)i * n;
        double *Ji = J + (long)i * n;  /* column i of J = row i of Linv */
        for (int c = 0; c <= i; c++) {
            double s = (i == c) ? 1.0 : 0.0;
            for (int t = c; t < i; t++) s -= Li[t] * J[(long)t * n + c];
            Ji[c] = s / Li[i];
        }
    }
    memset(R, 0, sizeof(double) * (size_t)n * n);
    /* x = -J J' q */
    for (int j = 0; j < n; j++) d[j] = dot(J + (long)j * n, q, n);
    for (int i = 0; i < n; i++) x[i] = 0.0;
    for (int j = 0; j < n; j++) axpy(x, J + (long)j * n, -d[j], n);
    int na = 0;
    long it = 0;
    /* the equality rows: sigma a_e'x >= sigma b_e, sigma chosen so that the row is violated or active; a full step */
    for (int e = 0; e < me; e++) {
        const double *a = A + (long)e * n;
        double se = dot(a, x, n) - b[e];
        double sg = se > 0.0 ? -1.0 : 1.0;
        for (int j = 0; j < n; j++) d[j] = sg * dot(J + (long)j * n, a, n);
        double dd = 0.0, d2 = 0.0;
        for (int j = 0; j < n; j++) dd += d[j] * d[j];
        for (int j = na; j < n; j++) d2 += d[j] * d[j];
        if (!(d2 > 1e-20 * dd)) {                   /* dependent on the rows already in */
            if (fabs(se) <= tol) continue;
            io[0] = it; io[1] = na; return 2;
        }
        it++;
        for (int i = 0; i < n; i++) z[i] = 0.0;
        for (int j = na; j < n; j++) axpy(z, J + (long)j * n, d[j], n);
        rsolve(R, d, r, n, na);
        double t = fabs(se) / d2;
        for (int i = 0; i < n; i++) x[i] += t * z[i];
        for (int c = 0; c < na; c++) u[c] -= t * r[c];
        enter(J, R, d, n, na);
        act[na] = mall + e; u[na] = t; esg[na] = sg; na++;
    }
    int neq = na;
    long polished = -1;   /* the iteration count at the last polish */
    for (;;) {
        /* the most violated row: h_j - g_j x < -tol */
        int p = -1; double worst = -tol;
        int nz = zr ? zr->nz : 0;
        long last = -1;
        double ax = 0.0, ay = 0.0;
        for (int j = 0; j < mall; j++) {
            if (in_act[j]) continue;
            double sj;
            if (j < nz) {                   /* a structured row: E_j . (PvE_i x_v per axis) + the border */
                int nv = zr->nbv;
                long i = zr->idx[j];
                if (i != last) {
                    const double *pv = zr->PvE + i * nv;
                    ax = dot(pv, x, nv); ay = dot(pv, x + nv, nv); last = i;
                }
                double gb = dot(G + (long)j * n + 2 * nv, x + 2 * nv, n - 2 * nv);
                sj = h[j] - (zr->E[2 * j] * ax + zr->E[2 * j + 1] * ay + gb);
            } else sj = j < m ? h[j] - dot(G + (long)j * n, x, n) : bv[j - m] - bs[j - m] * x[bi[j - m]];
            if (sj < worst) { worst = sj; p = j; }
        }
        if (p < 0 && polished != it) {
            /* polish: x and u solved again on the final active set from the factors, without the rounding the
               steps accumulated (an ill-conditioned P lets the active rows drift off by far more than tol):
               x = J_1 R^-T b_A - J_2 J_2' q, u = R^-1 (R^-T b_A + J_1' q) (N_A'x = b_A, P x + q = N_A u); then the
               rows are scanned again (a row the drift hid may be violated: the loop goes on from the polished x) */
            polished = it;
            for (int a = 0; a < na; a++) {            /* r = R^-T b_A (forward substitution, R' lower) */
                int j = act[a];
                double bA = j < m ? -h[j] : (j < mall ? -bv[j - m] : esg[a] * b[j - mall]);
                for (int c = 0; c < a; c++) bA -= R[(long)c * n + a] * r[c];
                r[a] = bA / R[(long)a * n + a];
            }
            for (int i = 0; i < n; i++) x[i] = 0.0;
            for (int a = 0; a < na; a++) axpy(x, J + (long)a * n, r[a], n);
            for (int j = na; j < n; j++) axpy(x, J + (long)j * n, -dot(J + (long)j * n, q, n), n);
            for (int a = 0; a < na; a++) d[a] = r[a] + dot(J + (long)a * n, q, n);
            for (int a = na - 1; a >= 0; a--) {
                double s = d[a];
                for (int c = a + 1; c < na; c++) s -= R[(long)a * n + c] * u[c];
                u[a] = s / R[(long)a * n + a];
            }
            continue;
        }
        if (p < 0) break;
        double uplus = 0.0;
        for (;;) {
            if (++it > max_iter) { io[0] = it; io[1] = na; return 1; }
            /* d = J' n_p, n_p = -g_p */
            if (p < m) {
                const double *g = G + (long)p * n;
                for (int j = 0; j < n; j++) d[j] = -dot(J + (long)j * n, g, n);
            } else {
                int i0 = bi[p - m]; double sg = bs[p - m];
                for (int j = 0; j < n; j++) d[j] = -sg * J[(long)j * n + i0];
            }
            /* z = J_2 d_2, r = R^-1 d_1 */
            double dd = 0.0, d2 = 0.0;
            for (int j = 0; j < n; j++) dd += d[j] * d[j];
            for (int j = na; j < n; j++) d2 += d[j] * d[j];
            int zero_z = !(d2 > 1e-20 * dd);
            for (int i = 0; i < n; i++) z[i] = 0.0;
            if (!zero_z) for (int j = na; j < n; j++) axpy(z, J + (long)j * n, d[j], n);
            rsolve(R, d, r, n, na);
            /* t1: the first active multiplier to reach 0 along -r; t2: the full step onto row p */
            double t1 = INFINITY; int l = -1;
            for (int a = neq; a < na; a++)
                if (r[a] > 0.0) { double v = u[a] / r[a]; if (v < t1) { t1 = v; l = a; } }
            double sp = p < m ? h[p] - dot(G + (long)p * n, x, n) : bv[p - m] - bs[p - m] * x[bi[p - m]];
            double t2 = zero_z ? INFINITY : -sp / d2;   /* z'n_p = d_2'd_2 */
            double t = t1 < t2 ? t1 : t2;
            if (!isfinite(t)) { io[0] = it; io[1] = na; return 2; }   /* no step: the rows are inconsistent */
            if (!zero_z) for (int i = 0; i < n; i++) x[i] += t * z[i];
            for (int a = 0; a < na; a++) u[a] -= t * r[a];
            uplus += t;
            if (t2 <= t1) {
                enter(J, R, d, n, na);   /* p enters */
                act[na] = p; u[na] = uplus; in_act[p] = 1; na++;
                break;
            }
            /* row act[l] leaves: drop column l of R, restore the triangle by rotations of its rows (and J's columns) */
            in_act[act[l]] = 0;
            for (int a = l; a < na - 1; a++) {
                act[a] = act[a + 1]; u[a] = u[a + 1];
                for (int b = 0; b < na; b++) R[(long)b * n + a] = R[(long)b * n + a + 1];
            }
            for (int b = 0; b < na; b++) R[(long)b * n + na - 1] = 0.0;
            na--;
            for (int a = l; a < na; a++) {
                double c, s, hyp;
                givens(R[(long)a * n + a], R[(long)(a + 1) * n + a], &c, &s, &hyp);
                R[(long)a * n + a] = hyp; R[(long)(a + 1) * n + a] = 0.0;
                for (int b = a + 1; b < na; b++) {
                    double v1 = R[(long)a * n + b], v2 = R[(long)(a + 1) * n + b];
                    R[(long)a * n + b] = c * v1 + s * v2;
                    R[(long)(a + 1) * n + b] = -s * v1 + c * v2;
                }
                rot_cols(J, n, a, c, s);
            }
            /* p is still violated (a partial step): go on with the same p */
        }
    }
    for (int a = 0; a < na; a++) lam[act[a]] = a < neq ? -esg[a] * u[a] : u[a];
    io[0] = it; io[1] = na;
    return 0;
}

/* the residuals of zmpmpc.qp.solve.check at (x, z, zbox): res = [obj, primal residual, dual residual,
   dual scale max(1, |P x|, |q|, |G'z|), duality gap]; z may be NULL (m = 0), zbox NULL (no box) */
static void qp_check(int n, int m, const double *P, const double *q, const double *G, const double *h,
                     int me, const double *A, const double *b, const double *lb, const double *ub,
                     const double *x, const double *z, const double *y, const double *zbox, double *tmp, double *res) {
    double *Px = tmp, *Gz = tmp + n, *Ay = tmp + 2 * n;
    double xPx = 0.0, qx = 0.0;
    for (int i = 0; i < n; i++) {
        double s = dot(P + (long)i * n, x, n);
        Px[i] = s; xPx += x[i] * s; qx += q[i] * x[i];
        Gz[i] = 0.0; Ay[i] = 0.0;
    }
    double pres = 0.0, gap = xPx + qx;
    for (int j = 0; j < m; j++) {
        const double *g = G + (long)j * n;
        double v = dot(g, x, n) - h[j];
        if (v > pres) pres = v;
        if (z) {
            if (z[j] != 0.0) axpy(Gz, g, z[j], n);
            if (isfinite(h[j])) gap += h[j] * z[j];
        }
    }
    for (int e = 0; e < me; e++) {
        const double *a = A + (long)e * n;
        double v = fabs(dot(a, x, n) - b[e]);
        if (v > pres) pres = v;
        if (y) { axpy(Ay, a, y[e], n); gap += b[e] * y[e]; }
    }
    if (lb) for (int i = 0; i < n; i++) { double v = lb[i] - x[i]; if (v > pres) pres = v; }
    if (ub) for (int i = 0; i < n; i++) { double v = x[i] - ub[i]; if (v > pres) pres = v; }
    double dres = 0.0, scale = 1.0;
    for (int i = 0; i < n; i++) {
        double ri = Px[i] + q[i] + Gz[i] + Ay[i] + (zbox ? zbox[i] : 0.0);
        if (fabs(ri) > dres) dres = fabs(ri);
        if (fabs(Px[i]) > scale) scale = fabs(Px[i]);
        if (fabs(q[i]) > scale) scale = fabs(q[i]);
        if (z && fabs(Gz[i]) > scale) scale = fabs(Gz[i]);
        if (y && fabs(Ay[i]) > scale) scale = fabs(Ay[i]);
        if (zbox) {
            if (lb && isfinite(lb[i]) && zbox[i] < 0.0) gap += lb[i] * zbox[i];
            if (ub && isfinite(ub[i]) && zbox[i] > 0.0) gap += ub[i] * zbox[i];
        }
    }
    res[0] = 0.5 * xPx + qx; res[1] = pres; res[2] = dres; res[3] = scale; res[4] = fabs(gap);
}

/* the work sizes of gi_solve_checked for (n, m): out[0] doubles, out[1] ints */
void zmpmpc_gi_work_sizes(int n, int m, int me, int64_t *out) {
    out[0] = 2L * n * n + 4L * n + 5L * n + (m + 2L * n + me) + 3L * n;
    out[1] = n + 2L * n + (m + 2L * n);
}

/* solve and check: x (n), z (m), zbox (n, written when lb or ub is given), res (5), io (2).
   Returns gi_solve's status; res is written only on 0. */
static int gi_solve_checked(int n, int m, const double *P, const double *q, const double *G, const double *h,
                            int me, const double *A, const double *b,
                            const double *lb, const double *ub, int k, const double *L11, const double *Linv11,
                            const zrows_t *zr, double tol, int max_iter, double *work, int *iwork,
                            double *x, double *z, double *y, double *zbox, double *res, int64_t *io) {
    double *lam = work + 2L * n * n + 9L * n;
    double *tmp = lam + m + 2 * n + me;
    int nbnd = 0;
    int rc = gi_solve(n, m, P, q, G, h, me, A, b, lb, ub, k, L11, Linv11, zr, tol, max_iter, work, iwork, x, lam, io,
                      &nbnd);
    if (rc != 0) return rc;
    for (int j = 0; j < m; j++) z[j] = lam[j];
    for (int e = 0; e < me; e++) y[e] = lam[m + nbnd + e];
    if (lb || ub) {
        const int *bi = iwork + n;
        const double *bs = work + 2L * n * n + 4L * n;
        for (int i = 0; i < n; i++) zbox[i] = 0.0;
        for (int c = 0; c < nbnd; c++) zbox[bi[c]] += bs[c] * lam[m + c];
    }
    qp_check(n, m, P, q, G, h, me, A, b, lb, ub, x, m ? z : 0, me ? y : 0, (lb || ub) ? zbox : 0, tmp, res);
    return 0;
}

/* the registry's entry: a[] = addresses of P, q, G, h, A, b, lb, ub (0: absent), work, iwork, x, z, y, zbox, res, io */
int zmpmpc_gi(int n, int m, int me, const int64_t *a, double tol, int max_iter) {
    return gi_solve_checked(n, m, PTR(const double, a[0]), PTR(const double, a[1]), PTR(const double, a[2]),
                            PTR(const double, a[3]), me, PTR(const double, a[4]), PTR(const double, a[5]),
                            PTR(const double, a[6]), PTR(const double, a[7]), 0, 0, 0, 0, tol, max_iter,
                            PTR(double, a[8]), PTR(int, a[9]), PTR(double, a[10]), PTR(double, a[11]),
                            PTR(double, a[12]), PTR(double, a[13]), PTR(double, a[14]), PTR(int64_t, a[15]));
}
"""

_LIB: ctypes.CDLL | None = None
_TRIED = False


def load() -> ctypes.CDLL | None:
    """The compiled library (``zmpmpc_gi``, ``zmpmpc_gi_work_sizes``) with argument types
    set, built on first use (:func:`zmpmpc._ckernel.compiled_library`), or None without a compiler."""
    global _LIB, _TRIED
    if _TRIED:
        return _LIB
    _TRIED = True
    lib = compiled_library("gi_kernel", SOURCE, ("-O3", "-std=c99"))
    if lib is None:
        return None
    vp, i = ctypes.c_void_p, ctypes.c_int
    f = lib.zmpmpc_gi
    f.restype = i
    f.argtypes = [i, i, i, vp, ctypes.c_double, i]
    lib.zmpmpc_gi_work_sizes.restype = None
    lib.zmpmpc_gi_work_sizes.argtypes = [i, i, i, vp]
    _LIB = lib
    return lib
