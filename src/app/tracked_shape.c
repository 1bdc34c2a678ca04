/* tracked_shape: a tracked frame as the initial shape, resampled to N
 * chords of the scene's rest length (see include/app/tracked_shape.h). */
#include "app/tracked_shape.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/shape_csv.h"
#include "base/warn.h"
#include "camera/fit.h"
#include "io/csv.h"

/* The chord of n_seg equal chords from end to end with heights scaled by lam. */
static int chord_at(const double *pts, size_t n, size_t n_seg, double lam, double *work, double *r,
                    double *chord, bk_err *err)
{
    for (size_t i = 0; i < n; i++) {
        work[2 * i] = pts[2 * i];
        work[2 * i + 1] = lam * pts[2 * i + 1];
    }
    return bk_fit_resample_equal_chords(work, n, n_seg, r, chord, err);
}

int bk_tracked_shape_fit(const char *what, const double *pts, size_t n, size_t n_seg, double L_m, double *r,
                         double *lambda, int warn, bk_err *err)
{
    if (bk_shape_csv_check(what, pts, n, L_m, err) < 0) return -1;
    const double X = hypot(pts[2 * n - 2], pts[2 * n - 1]), dl = L_m / (double)n_seg;
    double *work = malloc(2 * n * sizeof *work), *scaled = NULL;
    if (!work) return bk_err_nomem(err, "the tracked shape");
    /* A straight filament tracked a little long (clamp points L or more
     * apart, within the 1 % rule): scaled about the fixed clamp to leave
     * its arc 1e-6 L, the one case where the moving clamp point moves. */
    const double X_max = L_m * (1 - 1e-6);
    if (!(X < X_max)) {
        double mu = X_max / X;
        scaled = malloc(2 * n * sizeof *scaled);
        if (!scaled) {
            free(work);
            return bk_err_nomem(err, "the tracked shape");
        }
        for (size_t i = 0; i < 2 * n; i++)
            scaled[i] = mu * pts[i];
        pts = scaled;
        if (warn)
            bk_warn("%s: the clamp points are %.6g m apart, not closer than filament.L = %.6g m: the shape is scaled by "
                "%.6g about the fixed clamp, moving the moving clamp point by %.3g mm",
                what, X, L_m, mu, (X - X_max) * 1e3);
    }
    /* chord(lambda) grows with lambda from X/N at lambda = 0: bracket, bisect */
    double lo = 0.0, hi = 1.0, c;
    int rc = 0;
    for (int k = 0; rc == 0 && k < 60; k++) {
        if ((rc = chord_at(pts, n, n_seg, hi, work, r, &c, err)) < 0) break;
        if (c >= dl) break;
        lo = hi;
        hi *= 2.0;
    }
    if (rc == 0 && !(c >= dl))
        rc = bk_err_input(err, "%s: a flat shape (no height to scale to the length L)", what);
    for (int it = 0; rc == 0 && it < 200 && hi - lo > 1e-15 * hi; it++) {
        double mid = 0.5 * (lo + hi);
        if ((rc = chord_at(pts, n, n_seg, mid, work, r, &c, err)) < 0) break;
        if (c < dl) lo = mid;
        else hi = mid;
    }
    if (rc == 0) rc = chord_at(pts, n, n_seg, 0.5 * (lo + hi), work, r, &c, err);
    if (rc < 0) {
        bk_err_prefix(err, what);
        rc = bk_err_reclass(err, BK_ERR_INPUT);
    }
    if (rc == 0 && lambda) *lambda = 0.5 * (lo + hi);
    free(work);
    free(scaled);
    return rc;
}

/* "…/frame_00012.csv" -> 12 and the folder above "tracked/". */
static int frame_index(const char *path, long *k, char *dir, size_t cap)
{
    const char *b = strrchr(path, '/');
    const char *base = b ? b + 1 : path;
    char *end;
    if (strncmp(base, "frame_", 6) != 0) return -1;
    *k = strtol(base + 6, &end, 10);
    if (end == base + 6 || strcmp(end, ".csv") != 0) return -1;
    size_t len = b ? (size_t)(b - path) : 0; /* the folder of the frame file */
    while (len > 0 && path[len - 1] == '/') len--;
    while (len > 0 && path[len - 1] != '/') len--; /* its parent */
    snprintf(dir, cap, "%.*s", (int)len, len ? path : "./");
    return 0;
}

int bk_tracked_shape_read(const char *frame_csv, size_t n_seg, double L_m, double *r, double *lambda, int warn,
                          bk_err *err)
{
    long k;
    char dir[1024], summary[1100];
    if (frame_index(frame_csv, &k, dir, sizeof dir) < 0)
        return bk_err_input(err, "%s: initial.tracked names a frame file of buckle track, OUT/tracked/frame_NNNNN.csv",
                            frame_csv);
    snprintf(summary, sizeof summary, "%stracked.csv", dir);
    bk_csv_col sc[2] = {{"frame", 0}, {"clamp_x_cm", BK_CSV_NAN_OK}};
    bk_csv_table st;
    if (bk_csv_read(summary, sc, 2, &st, err) < 0)
        return bk_err_prefix(err, "initial.tracked: the moving clamp point comes from tracked.csv beside tracked/");
    double x_end = NAN;
    for (size_t i = 0; i < st.n; i++)
        if (st.col[0][i] == (double)k) x_end = 1e-2 * st.col[1][i];
    bk_csv_table_free(&st);
    if (!isfinite(x_end))
        return bk_err_input(err, "%s: frame %ld has no moving clamp point (clamp_x_cm) there", summary, k);
    bk_csv_col fc[3] = {{"x_cm", BK_CSV_NAN_OK}, {"y_cm", BK_CSV_NAN_OK}, {"visible", 0}};
    bk_csv_col fs = {"y_smooth_cm", BK_CSV_NAN_OK | BK_CSV_OPTIONAL};
    bk_csv_col cols[4] = {fc[0], fc[1], fc[2], fs};
    bk_csv_table t;
    if (bk_csv_read(frame_csv, cols, 4, &t, err) < 0) return -1;
    double *pts = malloc(2 * (t.n + 2) * sizeof *pts);
    if (!pts) {
        bk_csv_table_free(&t);
        return bk_err_nomem(err, "the tracked shape");
    }
    size_t n = 0;
    pts[n++] = 0.0;
    pts[n++] = 0.0;
    for (size_t i = 0; i < t.n; i++) {
        double x = 1e-2 * t.col[0][i], y = t.col[3] && isfinite(t.col[3][i]) ? t.col[3][i] : t.col[1][i];
        if (t.col[2][i] == 0 || !isfinite(x) || !isfinite(y) || !(x > 0) || !(x < x_end)) continue;
        pts[n++] = x;
        pts[n++] = 1e-2 * y;
    }
    pts[n++] = x_end;
    pts[n++] = 0.0;
    bk_csv_table_free(&t);
    /* the columns as written run along the image: sort by x (rod on the left) */
    size_t np = n / 2;
    for (size_t i = 1; i < np; i++)
        for (size_t j = i; j > 0 && pts[2 * j] < pts[2 * j - 2]; j--) {
            double tx = pts[2 * j], ty = pts[2 * j + 1];
            pts[2 * j] = pts[2 * j - 2];
            pts[2 * j + 1] = pts[2 * j - 1];
            pts[2 * j - 2] = tx;
            pts[2 * j - 1] = ty;
        }
    int rc = np < 3 ? bk_err_input(err, "%s: no visible tracked column between the clamps", frame_csv)
                    : bk_tracked_shape_fit(frame_csv, pts, np, n_seg, L_m, r, lambda, warn, err);
    free(pts);
    return rc;
}
