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

/* A = L L^T in place (L replaces A); -1 when A is not positive definite. */
static int band_cholesky(double *a, size_t n, size_t p, double *inv_diag)
{
    const size_t p1 = p + 1;
    for (size_t j = 0; j < n; j++) {
        size_t k0 = j > p ? j - p : 0;
        double d = a[j * p1];
        for (size_t k = k0; k < j; k++) {
            double l = a[k * p1 + (j - k)];
            d -= l * l;
        }
        if (!(d > 0.0)) return -1;
        double ljj = sqrt(d), inv = 1.0 / ljj;
        a[j * p1] = ljj;
        inv_diag[j] = inv; /* the substitutions multiply: no division on their serial chain */
        size_t imax = j + p < n - 1 ? j + p : n - 1;
        for (size_t i = j + 1; i <= imax; i++) {
            double v = a[j * p1 + (i - j)];
            size_t kk0 = i > p ? i - p : 0;
            for (size_t k = kk0 > k0 ? kk0 : k0; k < j; k++) v -= a[k * p1 + (i - k)] * a[k * p1 + (j - k)];
            a[j * p1 + (i - j)] = v * inv;
        }
    }
    return 0;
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
    if (band_cholesky(f->mat, n, f->p, f->inv_diag) == 0) return 0;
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
    /* L z = b, column by column; away from the end every column has p
     * entries below the diagonal, a fixed-length loop the compiler unrolls */
    size_t i = 0;
    if (p == 5)
        for (; i + 5 < n; i++) {
            const double *col = L + i * 6;
            double zi = b_x[i] * id[i];
            b_x[i] = zi;
            for (size_t j = 1; j <= 5; j++) b_x[i + j] -= col[j] * zi;
        }
    for (; i < n; i++) {
        const double *col = L + i * p1;
        double zi = b_x[i] * id[i];
        b_x[i] = zi;
        size_t jmax = n - 1 - i < p ? n - 1 - i : p;
        for (size_t j = 1; j <= jmax; j++) b_x[i + j] -= col[j] * zi;
    }
    /* L^T x = z: row i of L^T is column i of L */
    for (i = n; i-- > 0;) {
        const double *col = L + i * p1;
        const double *t = b_x + i;
        double s = t[0];
        if (p == 5 && i + 5 < n) {
            for (size_t j = 1; j <= 5; j++) s -= col[j] * t[j];
        } else {
            size_t jmax = n - 1 - i < p ? n - 1 - i : p;
            for (size_t j = 1; j <= jmax; j++) s -= col[j] * t[j];
        }
        b_x[i] = s * id[i];
    }
    return 0;
}
