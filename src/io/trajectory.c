/* trajectory: reads a piston record for the trajectory protocol and writes
 * one from tracked.csv (see include/io/trajectory.h). */
#include "io/trajectory.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outfile.h"
#include "base/warn.h"
#include "io/csv.h"

/* Which displacement column the header has: 0 disp_m, 1 clamp_x_cm, -1 none. */
static int layout_of(const char *path, bk_err *err)
{
    char **names;
    size_t nn;
    if (bk_csv_header(path, &names, &nn, err) < 0) return -2;
    int kind = -1;
    for (size_t i = 0; i < nn && kind < 0; i++) {
        if (!strcmp(names[i], "disp_m")) kind = 0;
    }
    for (size_t i = 0; i < nn && kind < 0; i++)
        if (!strcmp(names[i], "clamp_x_cm")) kind = 1;
    bk_csv_names_free(names, nn);
    return kind;
}

int bk_trajectory_read(const char *path, double **t_s, double **disp_m, size_t *n, bk_err *err)
{
    *t_s = *disp_m = NULL;
    *n = 0;
    int kind = layout_of(path, err);
    if (kind == -2) return -1;
    if (kind < 0)
        return bk_err_input(err, "%s: a trajectory needs the columns t_s and disp_m (m), or t_s and clamp_x_cm "
                                 "(a tracked.csv of buckle track)", path);
    bk_csv_col cols[2] = {{"t_s", 0}, {kind == 0 ? "disp_m" : "clamp_x_cm", 0}};
    bk_csv_table tab;
    if (bk_csv_read(path, cols, 2, &tab, err) < 0) return -1;
    int rc = 0;
    if (tab.n < 2) rc = bk_err_input(err, "%s: a trajectory needs at least 2 rows, found %zu", path, tab.n);
    for (size_t i = 1; rc == 0 && i < tab.n; i++)
        if (!(tab.col[0][i] > tab.col[0][i - 1]))
            rc = bk_err_input(err, "%s:%ld: t_s = %.9g s does not follow %.9g s (times must increase)", path,
                              tab.line[i], tab.col[0][i], tab.col[0][i - 1]);
    double *t = NULL, *d = NULL;
    if (rc == 0) {
        t = malloc(tab.n * sizeof *t);
        d = malloc(tab.n * sizeof *d);
        if (!t || !d) rc = bk_err_nomem(err, "the trajectory");
    }
    for (size_t i = 0; rc == 0 && i < tab.n; i++) {
        t[i] = tab.col[0][i];
        d[i] = kind == 0 ? tab.col[1][i] : -1e-2 * tab.col[1][i]; /* cm from the fixed clamp -> m towards it */
    }
    if (rc == 0) {
        *t_s = t;
        *disp_m = d;
        *n = tab.n;
    } else {
        free(t);
        free(d);
    }
    bk_csv_table_free(&tab);
    return rc;
}

int bk_trajectory_write_from_tracked(const char *dir, bk_err *err)
{
    char path[1100];
    snprintf(path, sizeof path, "%s/tracked.csv", dir);
    bk_csv_col cols[2] = {{"t_s", BK_CSV_NAN_OK}, {"clamp_x_cm", BK_CSV_NAN_OK}};
    bk_csv_table tab;
    if (bk_csv_read(path, cols, 2, &tab, err) < 0) return -1;
    bk_outfile o;
    if (bk_outfile_open(&o, dir, "trajectory.csv", err) < 0) {
        bk_csv_table_free(&tab);
        return -1;
    }
    fputs("# the moving clamp's displacement towards the fixed one since the first tracked frame "
          "(buckle track; protocol.kind = trajectory reads it)\n",
          o.f);
    size_t skipped = 0, first_bad = 0;
    double x0 = NAN;
    for (size_t i = 0; i < tab.n; i++) {
        double t = tab.col[0][i], x = tab.col[1][i];
        if (!isfinite(t) || !isfinite(x)) {
            if (!skipped++) first_bad = i;
            continue;
        }
        if (isnan(x0)) {
            x0 = x;
            fputs("t_s,disp_m\n", o.f);
        }
        fprintf(o.f, "%.9g,%.9g\n", t, 1e-2 * (x0 - x));
    }
    if (isnan(x0)) fputs("t_s,disp_m\n", o.f);
    if (skipped) {
        fprintf(o.f, "# %zu frame(s) without a moving clamp left out, the first at frame %zu\n", skipped, first_bad);
        bk_warn("%s: %zu frame(s) without a detected moving clamp left out of trajectory.csv (the first: frame %zu)",
                dir, skipped, first_bad);
    }
    bk_csv_table_free(&tab);
    return bk_outfile_close(&o, err);
}
