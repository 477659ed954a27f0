/* The LIPM 1 ms layer over one 20 ms block (zmpmpc.plants.lipm._block_kernel; the computation, operation by
   operation, in its module docstring). Built with -O2 -ffp-contract=off -fno-fast-math
   -fno-unsafe-math-optimizations (zmpmpc._ckernel.LIBRARIES): the Python operations in their order. */
#include <math.h>
#include <stdint.h>

/* ConvexPolygon.project with precomputed half-planes hp (m x 3: nx, ny, d) and segments
   ed (ne x 5: ax, ay, dx, dy, L2); v0 the first vertex (loop.project_fast). */
static void project(double x, double y, const double *hp, int m, const double *ed, int ne,
                    double v0x, double v0y, double *ox, double *oy) {
    if (m > 0) {
        int inside = 1;
        for (int i = 0; i < m; i++) {
            if ((hp[3 * i] * x + hp[3 * i + 1] * y) - hp[3 * i + 2] > 1e-12) { inside = 0; break; }
        }
        if (inside) { *ox = x; *oy = y; return; }
    }
    if (ne == 0) { *ox = v0x; *oy = v0y; return; }
    double bx = v0x, by = v0y, bd = INFINITY;
    for (int i = 0; i < ne; i++) {
        const double *e = ed + 5 * i;
        double ax = e[0], ay = e[1], dx = e[2], dy = e[3], L2 = e[4];
        double t;
        if (L2 == 0.0) {
            t = 0.0;
        } else {
            double u = ((x - ax) * dx + (y - ay) * dy) / L2;
            double mn = (u < 1.0) ? u : 1.0;       /* min(1.0, u) */
            t = (mn > 0.0) ? mn : 0.0;              /* max(0.0, mn) */
        }
        double qx = ax + t * dx, qy = ay + t * dy;
        double d2 = pow(x - qx, 2.0) + pow(y - qy, 2.0);
        if (d2 < bd) { bx = qx; by = qy; bd = d2; }
    }
    *ox = bx; *oy = by;
}

static int inside_hp(double x, double y, const double *hp, int m) {
    for (int i = 0; i < m; i++) {
        if ((hp[3 * i] * x + hp[3 * i + 1] * y) - hp[3 * i + 2] > 1e-12) return 0;
    }
    return 1;
}

/* TS: the loop times of the block's ticks (n)
   P (params): 0 unused, 1 dt, 2 traj_t0, 3 T, 4 h_g, 5 lag_ff, 6 k1, 7 k2, 8 k3, 9 lk, 10 ch, 11 sh, 12 w,
   13 mw2, 14 t_plant, 15 v0x, 16 v0y, 17 rv0x, 18 rv0y, 19 stance_x, 20 stance_y, 21 margin, 22 max_e
   I (ints): 0 n, 1 k0, 2 n_u, 3 n_forces, 4 m_hp, 5 n_edges, 6 m_rhp, 7 n_redges, 8 fall_every, 9 K,
   10 lag_ff nonzero
   S (state, in/out): x, y, vx, vy, px, py, t_plant
   O (out, n x 4): designed ZMP (2), generated ZMP (2); Lc, Lv, Ld, Lm, Lx (n x 2): the logs of the
   CoM and velocity before each step, demanded and measured ZMP, capture point; Ls (n): saturated
   returns 0 (no projection acted), 1 (saturated), -1 (declined: fall check, threshold, not finite) */
int lipm_block(const double *P, const int *I, const double *TS, const double *q, const double *u, const double *des,
               const double *F, const double *hp, const double *ed, const double *rhp, const double *red,
               double *S, double *O, double *Lc, double *Lv, double *Ld, double *Lm, double *Lx,
               unsigned char *Ls) {
    const int n = I[0], k0 = I[1], n_u = I[2], nf = I[3], m = I[4], ne = I[5], rm = I[6], rne = I[7];
    const int fe = I[8], K = I[9], has_lag = I[10];
    const double dt = P[1], ts0 = P[2], T = P[3], h_g = P[4], lag = P[5];
    const double k1 = P[6], k2 = P[7], k3 = P[8], lk = P[9], ch = P[10], sh = P[11], w = P[12];
    const double mw2 = P[13], v0x = P[15], v0y = P[16], rv0x = P[17], rv0y = P[18];
    const double stx = P[19], sty = P[20], margin = P[21], max_e = P[22];
    double x = S[0], y = S[1], vx = S[2], vy = S[3], px = S[4], py = S[5], tp = P[14];
    int any_sat = 0;
    for (int j = 0; j < n; j++) {
        double *o = O + 4 * j;
        int k = k0 + j;
        double t = TS[j];
        double tau_all = t - ts0;
        long ii = (long)floor(tau_all / T + 1e-9);
        if (ii > n_u - 1) ii = n_u - 1;
        double tau = tau_all - (double)ii * T;
        const double *qi = q + 6 * ii, *ui = u + 2 * ii;
        double f = tau / T;
        double r[2][5];  /* per axis: com, vel, pg, dp, pdes */
        for (int a = 0; a < 2; a++) {
            double xx = qi[a], v = qi[2 + a], ac = qi[4 + a], jj = ui[a];
            double tj = tau * jj;
            double com = xx + tau * (v + tau * (ac / 2.0 + tj / 6.0));
            double vel = v + tau * (ac + tj / 2.0);
            double pg = com - h_g * (ac + tj);
            double dp = vel - h_g * jj;
            double pd = (1.0 - f) * des[2 * ii + a] + f * des[2 * (ii + 1) + a];
            r[a][0] = com; r[a][1] = vel; r[a][2] = pg; r[a][3] = dp; r[a][4] = pd;
        }
        double Ax = has_lag ? r[0][2] + lag * r[0][3] : r[0][2] + 0.0;
        double Ay = has_lag ? r[1][2] + lag * r[1][3] : r[1][2] + 0.0;
        o[0] = r[0][4]; o[1] = r[1][4]; o[2] = r[0][2]; o[3] = r[1][2];
        Lc[2 * j] = x; Lc[2 * j + 1] = y; Lv[2 * j] = vx; Lv[2 * j + 1] = vy;
        double dx = Ax + k1 * (r[0][0] - x) + k2 * (r[0][1] - vx) + k3 * (r[0][2] - px);
        double dy = Ay + k1 * (r[1][0] - y) + k2 * (r[1][1] - vy) + k3 * (r[1][2] - py);
        double sx, sy;
        project(dx, dy, hp, m, ed, ne, v0x, v0y, &sx, &sy);
        px = px + lk * (sx - px);
        py = py + lk * (sy - py);
        double qx, qy;
        project(px, py, hp, m, ed, ne, v0x, v0y, &qx, &qy);
        if (qx != px || qy != py || sx != dx || sy != dy) any_sat = 1;
        px = qx; py = qy;
        int sat = pow(sx - dx, 2.0) + pow(sy - dy, 2.0) > 1e-14;
        double fx = 0.0, fy = 0.0, tj = tp + 1e-12;
        for (int i = 0; i < nf; i++) {
            if (F[4 * i] <= tj && tj < F[4 * i + 1]) { fx += F[4 * i + 2]; fy += F[4 * i + 3]; }
        }
        double eqx = fx / mw2, eqy = fy / mw2;
        double e = px - eqx, y0 = x - e;
        x = e + y0 * ch + vx / w * sh;
        vx = y0 * w * sh + vx * ch;
        e = py - eqy; y0 = y - e;
        y = e + y0 * ch + vy / w * sh;
        vy = y0 * w * sh + vy * ch;
        tp = tp + dt;
        Ld[2 * j] = dx; Ld[2 * j + 1] = dy; Lm[2 * j] = px; Lm[2 * j + 1] = py;
        double xix = x + vx / w, xiy = y + vy / w;
        Lx[2 * j] = xix; Lx[2 * j + 1] = xiy; Ls[j] = (unsigned char)(sat ? 1 : 0);
        if (!(isfinite(x) && isfinite(y) && isfinite(vx) && isfinite(vy) && isfinite(px) && isfinite(py)
              && isfinite(dx) && isfinite(dy))) return -1;
        if (k % fe == 0 || k == K - 1) {
            if (rm == 0 || !inside_hp(xix, xiy, rhp, rm)) {
                double cx, cy;
                project(xix, xiy, rhp, rm, red, rne, rv0x, rv0y, &cx, &cy);
                double d = hypot(xix - cx, xiy - cy);
                if (d > margin - 1e-9) return -1;
            }
            double err = hypot(x - stx, y - sty);
            if (err > max_e - 1e-9) return -1;
        }
    }
    S[0] = x; S[1] = y; S[2] = vx; S[3] = vy; S[4] = px; S[5] = py; S[6] = tp;
    return any_sat;
}

/* lipm_block with its 19 addresses in one array A (in its argument order): one argument to convert
   per call from Python instead of 19 */
#define PTR(T, v) ((T *)(intptr_t)(v))
int lipm_block_packed(const int64_t *A) {
    return lipm_block(PTR(const double, A[0]), PTR(const int, A[1]), PTR(const double, A[2]), PTR(const double, A[3]),
                      PTR(const double, A[4]), PTR(const double, A[5]), PTR(const double, A[6]),
                      PTR(const double, A[7]), PTR(const double, A[8]), PTR(const double, A[9]),
                      PTR(const double, A[10]), PTR(double, A[11]), PTR(double, A[12]), PTR(double, A[13]),
                      PTR(double, A[14]), PTR(double, A[15]), PTR(double, A[16]), PTR(double, A[17]),
                      PTR(unsigned char, A[18]));
}
