/* shape: initial configurations with segments of exactly dl
 * (see include/physics/shape.h). */
#include "physics/shape.h"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static double mode_phi(size_t k, double s, double L)
{
    return sin(M_PI * s / L) * sin((double)k * M_PI * s / L);
}

/* Lays beads with the given y_n, stepping x so each segment is dl long. */
static int lay_beads(size_t N, double dl, const double *y, double *r, bk_err *err)
{
    r[0] = 0.0;
    r[1] = y[0];
    for (size_t n = 0; n < N; n++) {
        double dy = y[n + 1] - y[n];
        if (fabs(dy) >= dl)
            return bk_err_set(err, "initial shape too steep: |dy| = %g m >= dl = %g m at bead %zu; "
                              "reduce the amplitude or raise N", fabs(dy), dl, n);
        r[2 * n + 2] = r[2 * n] + sqrt(dl * dl - dy * dy);
        r[2 * n + 3] = y[n + 1];
    }
    return 0;
}

int bk_shape_modes(size_t n_seg, double length_m, const double *amp_m, size_t n_modes, double *r,
                   bk_err *err)
{
    double *y = calloc(n_seg + 1, sizeof *y);
    if (!y) return bk_err_nomem(err, NULL);
    double dl = length_m / (double)n_seg;
    for (size_t n = 0; n <= n_seg; n++)
        for (size_t k = 1; k <= n_modes; k++) y[n] += amp_m[k - 1] * mode_phi(k, (double)n * dl, length_m);
    int rc = lay_beads(n_seg, dl, y, r, err);
    free(y);
    return rc;
}

int bk_shape_perturb(size_t n_seg, double length_m, double amplitude_m, size_t n_modes,
                     unsigned long seed, double *r, bk_err *err)
{
    if (amplitude_m == 0.0 || n_modes == 0) return 0;
    double *y = malloc((n_seg + 1) * sizeof *y);
    double *xi = malloc(n_modes * sizeof *xi);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    if (!y || !xi || !rng) {
        free(y); free(xi); if (rng) gsl_rng_free(rng);
        return bk_err_nomem(err, NULL);
    }
    gsl_rng_set(rng, seed);
    for (size_t k = 0; k < n_modes; k++) xi[k] = gsl_ran_gaussian(rng, 1.0);
    double dl = length_m / (double)n_seg;
    for (size_t n = 0; n <= n_seg; n++) {
        double s = (double)n * dl, add = 0.0;
        for (size_t k = 1; k <= n_modes; k++) add += xi[k - 1] * mode_phi(k, s, length_m) / (double)(k * k);
        y[n] = r[2 * n + 1] + amplitude_m * add;
    }
    int rc = lay_beads(n_seg, dl, y, r, err);
    free(y);
    free(xi);
    gsl_rng_free(rng);
    return rc;
}

int bk_shape_from_polyline(size_t n_seg, const double *pts, size_t n_pts, double *r, bk_err *err)
{
    if (n_pts < 2) return bk_err_set(err, "a shape needs at least 2 points, got %zu", n_pts);
    double total = 0.0;
    for (size_t i = 0; i + 1 < n_pts; i++)
        total += hypot(pts[2 * i + 2] - pts[2 * i], pts[2 * i + 3] - pts[2 * i + 1]);
    if (!(total > 0.0)) return bk_err_set(err, "the shape has zero length");
    double step = total / (double)n_seg, acc = 0.0;
    size_t seg = 0;
    double seg_len = hypot(pts[2] - pts[0], pts[3] - pts[1]);
    for (size_t n = 0; n <= n_seg; n++) {
        double target = n == n_seg ? total : (double)n * step;
        while (seg + 2 < n_pts && acc + seg_len < target) {
            acc += seg_len;
            seg++;
            seg_len = hypot(pts[2 * seg + 2] - pts[2 * seg], pts[2 * seg + 3] - pts[2 * seg + 1]);
        }
        double f = seg_len > 0.0 ? (target - acc) / seg_len : 0.0;
        if (f > 1.0) f = 1.0;
        if (f < 0.0) f = 0.0;
        r[2 * n] = pts[2 * seg] + f * (pts[2 * seg + 2] - pts[2 * seg]);
        r[2 * n + 1] = pts[2 * seg + 1] + f * (pts[2 * seg + 3] - pts[2 * seg + 1]);
    }
    return 0;
}
