/* shape_csv: checking an initial-shape CSV against the filament (see
 * include/app/shape_csv.h). A 0.2 m polyline for L = 0.29 m started at
 * 310 N of compression, a 5.8 m one at 19 kN of tension, a start at
 * (0.1, 0.1) moved the clamp, and a polyline that retraced itself gave
 * -2000 N, all with exit 0 (issue 12, finding 7). */
#include "app/shape_csv.h"

#include <math.h>
#include <stdlib.h>

#include "io/rundir.h"

int bk_shape_csv_check(const char *path, const double *p, size_t n, double L_m, bk_err *err)
{
    if (n < 2) return bk_err_input(err, "%s: a shape needs at least 2 points, found %zu", path, n);
    if (hypot(p[0], p[1]) > BK_SHAPE_CSV_ORIGIN_TOL * L_m)
        return bk_err_input(err, "%s: the shape starts at (%g, %g) m, not at the fixed clamp (0, 0) (tolerance 1e-3 L)",
                            path, p[0], p[1]);
    double total = 0;
    for (size_t i = 0; i + 1 < n; i++) {
        double dx = p[2 * i + 2] - p[2 * i], dy = p[2 * i + 3] - p[2 * i + 1];
        total += hypot(dx, dy);
        if (i > 0) {
            double px = p[2 * i] - p[2 * i - 2], py = p[2 * i + 1] - p[2 * i - 1];
            if (dx * px + dy * py < 0)
                return bk_err_input(err, "%s: the polyline turns back on itself at point %zu (%g, %g) m (a turn of "
                                         "more than 90 degrees)", path, i + 1, p[2 * i], p[2 * i + 1]);
        }
    }
    if (!isfinite(total) || fabs(total - L_m) > BK_SHAPE_CSV_LENGTH_TOL * L_m)
        return bk_err_input(err, "%s: the polyline is %.6g m long, but filament.L = %.6g m (tolerance 1 %%)", path,
                            total, L_m);
    return 0;
}

int bk_shape_csv_read(const char *path, double L_m, double **pts, size_t *n, bk_err *err)
{
    if (bk_rundir_polyline_read(path, pts, n, err) < 0) return -1;
    if (bk_shape_csv_check(path, *pts, *n, L_m, err) < 0) {
        free(*pts);
        *pts = NULL;
        *n = 0;
        return -1;
    }
    return 0;
}
