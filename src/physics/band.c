/* band: symmetric band Cholesky with an LDL^T fallback (see
 * include/physics/band.h); shared by integrate_rodas4.c and integrate_bdf.c. */
#include "physics/band.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_linalg.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

bk_band_factor *bk_band_factor_alloc(size_t n, size_t p)
{
    bk_band_factor *f = calloc(1, sizeof *f);
    if (!f) return NULL;
    f->n = n;
    f->p = p;
    f->mat = calloc(n * (p + 1), sizeof *f->mat);
    f->inv_diag = calloc(n, sizeof *f->inv_diag);
    if (!f->mat || !f->inv_diag) { bk_band_factor_free(f); return NULL; }
    return f;
}

void bk_band_factor_free(bk_band_factor *f)
{
    if (!f) return;
    free(f->mat);
    free(f->inv_diag);
    free(f);
}

/* The factorization is the square-root-free Cholesky A = L D L^T (L unit
 * lower, stored below the diagonal; D on the diagonal, 1/D in inv_diag):
 * the same arithmetic as L L^T without the square root on the serial chain
 * of pivots. A pivot D_j <= 0 means A is not positive
 * definite: then -1, and the caller falls back to GSL's LDL^T, which
 * continues through such pivots. Left-looking, column j: */
static int ldl_column(double *a, size_t n, size_t p, size_t j, double *inv_diag, double *w)
{
    const size_t p1 = p + 1;
    size_t k0 = j > p ? j - p : 0;
    double d = a[j * p1];
    for (size_t k = k0; k < j; k++) {
        w[k - k0] = a[k * p1 + (j - k)] * a[k * p1]; /* L_jk D_k */
        d -= a[k * p1 + (j - k)] * w[k - k0];
    }
    if (!(d > 0.0)) return -1;
    double inv = 1.0 / d;
    a[j * p1] = d;
    inv_diag[j] = inv;
    size_t imax = j + p < n - 1 ? j + p : n - 1;
    for (size_t i = j + 1; i <= imax; i++) {
        double v = a[j * p1 + (i - j)];
        size_t kk0 = i > p ? i - p : 0;
        for (size_t k = kk0 > k0 ? kk0 : k0; k < j; k++) v -= a[k * p1 + (i - k)] * w[k - k0];
        a[j * p1 + (i - j)] = v * inv;
    }
    return 0;
}

/* The model's half-bandwidth, with the interior columns written out. */
static int band_ldl5(double *a, size_t n, double *inv_diag)
{
    enum { P = 5, P1 = 6 };
    double w[P + 1];
    size_t j = 0;
    for (; j < P && j < n; j++)
        if (ldl_column(a, n, P, j, inv_diag, w) < 0) return -1;
    for (; j + P < n; j++) {
        /* column j and the five before it; L_{j+r, j-m} = cm[r + m], D_{j-m} = cm[0].
         * Written out with the sums as trees: the loops were not unrolled at -O2
         * and their serial subtractions were the time */
        double *c = a + j * P1;
        const double *c1 = c - P1, *c2 = c - 2 * P1, *c3 = c - 3 * P1, *c4 = c - 4 * P1, *c5 = c - 5 * P1;
        const double w1 = c1[1] * c1[0], w2 = c2[2] * c2[0], w3 = c3[3] * c3[0], w4 = c4[4] * c4[0],
                     w5 = c5[5] * c5[0];
        const double d = c[0] - ((c1[1] * w1 + c2[2] * w2) + (c3[3] * w3 + (c4[4] * w4 + c5[5] * w5)));
        if (!(d > 0.0)) return -1;
        const double inv = 1.0 / d;
        c[0] = d;
        inv_diag[j] = inv;
        c[1] = (c[1] - ((c1[2] * w1 + c2[3] * w2) + (c3[4] * w3 + c4[5] * w4))) * inv;
        c[2] = (c[2] - ((c1[3] * w1 + c2[4] * w2) + c3[5] * w3)) * inv;
        c[3] = (c[3] - (c1[4] * w1 + c2[5] * w2)) * inv;
        c[4] = (c[4] - c1[5] * w1) * inv;
        c[5] = c[5] * inv;
    }
    for (; j < n; j++)
        if (ldl_column(a, n, P, j, inv_diag, w) < 0) return -1;
    return 0;
}

static int band_ldl(double *a, size_t n, size_t p, double *inv_diag)
{
    if (p == 5) return band_ldl5(a, n, inv_diag);
    double *w = malloc((p + 1) * sizeof *w);
    if (!w) return -1;
    int rc = 0;
    for (size_t j = 0; j < n && rc == 0; j++) rc = ldl_column(a, n, p, j, inv_diag, w);
    free(w);
    return rc;
}

static void shifted_copy(double *dst, const double *H, size_t n, size_t p1, double s, const double *mass)
{
    memcpy(dst, H, n * p1 * sizeof *dst);
    for (size_t i = 0; i < n; i++) dst[i * p1] += s * mass[i];
}

int bk_band_factor_shifted(bk_band_factor *f, const double *H, double s, const double *mass)
{
    const size_t n = f->n, p1 = f->p + 1;
    shifted_copy(f->mat, H, n, p1, s, mass);
    f->use_ldlt = 0;
    if (band_ldl(f->mat, n, f->p, f->inv_diag) == 0) return 0;
    /* not positive definite: GSL's band LDL^T (no pivoting) still solves the symmetric system */
    shifted_copy(f->mat, H, n, p1, s, mass);
    gsl_matrix_view m = gsl_matrix_view_array(f->mat, n, p1);
    if (gsl_linalg_ldlt_band_decomp(&m.matrix) != GSL_SUCCESS) return -1;
    f->use_ldlt = 1;
    return 1;
}

/* The substitutions are written out because GSL's generic CBLAS dtbsv was a
 * quarter of the whole run time at half-bandwidth 5. */
int bk_band_factor_solve(const bk_band_factor *f, double *b_x)
{
    if (f->use_ldlt) {
        gsl_matrix_const_view m = gsl_matrix_const_view_array(f->mat, f->n, f->p + 1);
        gsl_vector_view v = gsl_vector_view_array(b_x, f->n);
        return gsl_linalg_ldlt_band_svx(&m.matrix, &v.vector) == GSL_SUCCESS ? 0 : -1;
    }
    const size_t n = f->n, p = f->p, p1 = p + 1;
    const double *L = f->mat, *id = f->inv_diag;
    /* L z = b (L unit lower), column by column; away from the end every
     * column has p entries below the diagonal, a fixed-length loop the
     * compiler unrolls */
    size_t i = 0;
    if (p == 5)
        for (; i + 5 < n; i++) {
            const double *col = L + i * 6;
            double zi = b_x[i];
            for (size_t j = 1; j <= 5; j++) b_x[i + j] -= col[j] * zi;
        }
    for (; i < n; i++) {
        const double *col = L + i * p1;
        double zi = b_x[i];
        size_t jmax = n - 1 - i < p ? n - 1 - i : p;
        for (size_t j = 1; j <= jmax; j++) b_x[i + j] -= col[j] * zi;
    }
    /* L^T x = D^-1 z: row i of L^T is column i of L */
    for (i = n; i-- > 0;) {
        const double *col = L + i * p1;
        const double *t = b_x + i;
        double s = t[0] * id[i];
        if (p == 5 && i + 5 < n) {
            /* x_{i+1}, just computed, enters last: the serial chain is one multiply-subtract */
            s = (s - ((col[2] * t[2] + col[3] * t[3]) + (col[4] * t[4] + col[5] * t[5]))) - col[1] * t[1];
        } else {
            size_t jmax = n - 1 - i < p ? n - 1 - i : p;
            for (size_t j = 1; j <= jmax; j++) s -= col[j] * t[j];
        }
        b_x[i] = s;
    }
    return 0;
}
