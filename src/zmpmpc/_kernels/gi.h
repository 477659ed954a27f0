/* The dense Goldfarb-Idnani solver of zmpmpc.qp._gi_kernel (its module docstring has the method), shared by
   gi.c (the registry's solver, zmpmpc_gi) and phase.c (the compiled f3/f4 cycle, zmpmpc_phase_cycle): compiled
   once, in gi.c. */
#ifndef ZMPMPC_GI_H
#define ZMPMPC_GI_H

#include <math.h>
#include <stdint.h>
#include <string.h>

/* an address passed in an int64 array */
#define PTR(T, v) ((T *)(intptr_t)(v))

/* the structure of the first nz rows of G (the condensed MPC's ZMP rows, zmpmpc.formulations.mpc_phase): row j's
   first 2 nbv entries are E[j, 0] PvE[idx[j]] and E[j, 1] PvE[idx[j]] (PvE: row-major, nbv columns), so its product
   with x takes two dots of nbv per sample instead of one of n per row; NULL or nz = 0: no structure */
typedef struct { int nz, nbv; const int64_t *idx; const double *E; const double *PvE; } zrows_t;

/* the work sizes of zmpmpc_gi_solve_checked for (n, m, me): out[0] doubles, out[1] ints */
void zmpmpc_gi_work_sizes(int n, int m, int me, int64_t *out);

/* solve and check: x (n), z (m), zbox (n, written when lb or ub is given), res (5), io (2).
   Returns gi_solve's status; res is written only on 0. */
int zmpmpc_gi_solve_checked(int n, int m, const double *P, const double *q, const double *G, const double *h,
                            int me, const double *A, const double *b,
                            const double *lb, const double *ub, int k, const double *L11, const double *Linv11,
                            const zrows_t *zr, double tol, int max_iter, double *work, int *iwork,
                            double *x, double *z, double *y, double *zbox, double *res, int64_t *io);

/* the registry's entry: a[] = addresses of P, q, G, h, A, b, lb, ub (0: absent), work, iwork, x, z, y, zbox, res, io */
int zmpmpc_gi(int n, int m, int me, const int64_t *a, double tol, int max_iter);

#endif
