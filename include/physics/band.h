/* band: the symmetric band solver shared by the project's implicit
 * integrators (rodas4, bdf). Matrices are in GSL's symmetric band layout:
 * A(i+j, i) at a[i*(p+1) + j], j = 0..p (the lower band, column by column).
 *
 * The factorization is a band Cholesky in its square-root-free form
 * A = L D L^T, written out here (GSL's gsl_linalg_cholesky_band_decomp goes
 * through generic CBLAS calls and also computes a 1-norm for a condition
 * estimate: at half-bandwidth 5 it took a fifth of a whole run, this loop a
 * fiftieth). When A is not positive definite (a growing mode faster than the
 * step), GSL's band LDL^T without pivoting is the fallback; if that fails
 * too, the caller shortens its step. */
#ifndef BK_PHYSICS_BAND_H
#define BK_PHYSICS_BAND_H

#include <stddef.h>

typedef struct bk_band_factor {
    size_t n, p;       /* order and half-bandwidth */
    double *mat;       /* the factor, n*(p+1), band layout: D on the diagonal, L below */
    double *inv_diag;  /* 1/D_i (the substitutions multiply) */
    int use_ldlt;      /* 1: mat holds GSL's LDL^T (the fallback), 0: the own factor */
} bk_band_factor;

bk_band_factor *bk_band_factor_alloc(size_t n, size_t p);
void bk_band_factor_free(bk_band_factor *f);

/* Factorizes diag(s * mass) + H (H in band layout, left unchanged): the
 * Newton and stage matrix of both integrators. Returns 0 (own factor), 1 (not
 * positive definite, LDL^T used instead) or -1 (both failed). */
int bk_band_factor_shifted(bk_band_factor *f, const double *H, double s, const double *mass);

/* Solves A x = b in place with the last successful factorization; 0 or -1. */
int bk_band_factor_solve(const bk_band_factor *f, double *b_x);

#endif
