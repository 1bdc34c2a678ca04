/* track_job: what `buckle track` does with camera/track: the per-frame shape CSVs, tracked.csv (time, clamp,
 * kappa_exp L, coverage, piston speed), kappa_smoothing.csv (how kappa_exp
 * depends on the smoothing) and track.txt (the resolved options). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/camera_summary.h"
#include "app/track_job.h"
#include "base/outfile.h"
#include "camera/camera.h"
#include "camera/track.h"
#include "io/trajectory.h"

int bk_track_job_set(bk_track_job *a, const char *assign, bk_err *err)
{
    bk_optgroup g[2];
    return bk_optgroups_set(g, bk_track_job_groups(a, g, 2), assign, err) < 0 ? -1 : 0;
}

/* "x,y;x,y;..." in pixels. */
int bk_track_job_seed(bk_track_job *a, const char *text, bk_err *err)
{
    size_t cap = 1;
    for (const char *p = text; *p; p++)
        cap += *p == ';';
    free(a->seed);
    a->seed = malloc(2 * cap * sizeof *a->seed);
    if (!a->seed)
        return bk_err_nomem(err, NULL);
    a->n_seed = 0;
    const char *p = text;
    while (*p) {
        char *end;
        double x = strtod(p, &end);
        if (end == p || *end != ',')
            return bk_err_input(err, "--seed: expected x,y at \"%s\"", p);
        p = end + 1;
        double y = strtod(p, &end);
        if (end == p || (*end && *end != ';') || !isfinite(x) || !isfinite(y))
            return bk_err_input(err, "--seed: expected x,y at \"%s\"", p);
        a->seed[2 * a->n_seed] = x;
        a->seed[2 * a->n_seed + 1] = y;
        a->n_seed++;
        p = *end ? end + 1 : end;
    }
    if (a->n_seed < 2)
        return bk_err_input(err, "--seed needs at least two points");
    return 0;
}

int bk_track_job_sweep(bk_track_job *a, const char *text, bk_err *err)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", text);
    a->n_sweep = 0;
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        if (a->n_sweep == BK_TRACK_MAX_SWEEP)
            return bk_err_input(err, "--smooth-sweep: at most %d values", BK_TRACK_MAX_SWEEP);
        double v;
        if (bk_unit_parse(tok, "m", &v, err) < 0 || v < 0)
            return bk_err_input(err, "--smooth-sweep: bad length \"%s\"", tok);
        a->sweep_m[a->n_sweep++] = v;
    }
    return a->n_sweep ? 0 : bk_err_input(err, "--smooth-sweep: empty list");
}

int bk_track_job_init(bk_track_job *a, bk_err *err)
{
    memset(a, 0, sizeof *a);
    a->out = "out/track";
    bk_camera_select_all(&a->sel);
    if (bk_camera_calib_defaults(&a->calib, err) || bk_track_params_defaults(&a->par, err))
        return -1;
    const double sweep[] = {0, 0.003, 0.005, 0.007, 0.010, 0.015};
    a->n_sweep = sizeof sweep / sizeof sweep[0];
    memcpy(a->sweep_m, sweep, sizeof sweep);
    return 0;
}

int bk_track_job_calib(bk_track_job *a, const char *path, bk_err *err)
{
    return bk_camera_calib_load(path, &a->calib, err) || bk_track_params_load(path, &a->par, err) ? -1 : 0;
}

int bk_track_job_smooth(bk_track_job *a, const char *val, bk_err *err)
{
    if (!strcmp(val, "auto")) {
        a->par.smooth_mode = BK_SMOOTH_PLATEAU;
        return 0;
    }
    a->par.smooth_mode = BK_SMOOTH_FIXED;
    return bk_track_params_set(&a->par, "smooth", val, err);
}

size_t bk_track_job_groups(bk_track_job *a, bk_optgroup *g, size_t cap)
{
    if (cap < 2) return 0;
    g[0] = (bk_optgroup){"camera", bk_camera_option_table, bk_camera_option_count, a ? &a->calib : NULL};
    g[1] = (bk_optgroup){"track", bk_track_option_table, bk_track_option_count, a ? &a->par : NULL};
    return 2;
}

/* Per-frame summary kept until tracked.csv is written at the end. */
typedef struct frame_row {
    double t_s, clamp_px[2], clamp_cm, kappaL, se, sd, coverage, smooth_m;
    size_t n_inflect, n_tracked, n_expected;
    double edge_px[2]; /* the moving clamp's inner edge; clamp_px is its clamp point */
} frame_row;

static int write_frame_csv(const char *dir, size_t k, const bk_track_frame *f,
                           const bk_camera_calib *c, bk_err *err)
{
    char name[64];
    snprintf(name, sizeof name, "frame_%05zu.csv", k);
    bk_outfile o;
    if (bk_outfile_open(&o, dir, name, err))
        return -1;
    fputs("x_px,y_px,x_cm,y_cm,visible,y_smooth_cm\n", o.f);
    for (int col = f->col_first; col <= f->col_last; col++) {
        double x_cm = NAN, y_cm = NAN, xs, ys = NAN;
        if (f->visible[col]) {
            bk_camera_px_to_cm(c, col, f->y_px[col], &x_cm, &y_cm);
            bk_camera_px_to_cm(c, col, f->y_smooth_px[col], &xs, &ys);
        }
        fprintf(o.f, "%d,%.9g,%.9g,%.9g,%d,%.9g\n", col, f->y_px[col], x_cm, y_cm,
                f->visible[col], ys);
    }
    return bk_outfile_close(&o, err);
}

static int write_summary(const char *out, const bk_recording *rec, const frame_row *rows,
                         bk_err *err)
{
    bk_outfile o;
    if (bk_outfile_open(&o, out, "tracked.csv", err))
        return -1;
    fputs("frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,piston_v_cm_s,kappaL,kappaL_se,kappaL_sd,"
          "n_inflect,smooth_cm,coverage,n_tracked,n_expected,edge_x_px,edge_y_px,file\n",
          o.f);
    size_t n = bk_recording_count(rec);
    for (size_t k = 0; k < n; k++) {
        /* Piston speed: central differences of the clamp position (one-sided
         * at the ends), positive when the clamp moves towards the fixed one. */
        size_t a = k > 0 ? k - 1 : k, b = k + 1 < n ? k + 1 : k;
        double v = b > a ? -(rows[b].clamp_cm - rows[a].clamp_cm) / (rows[b].t_s - rows[a].t_s)
                         : NAN;
        const frame_row *r = &rows[k];
        fprintf(o.f, "%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%zu,%.6g,%.6f,%zu,%zu,%.9g,%.9g,%s\n",
                k, r->t_s, r->clamp_px[0], r->clamp_px[1], r->clamp_cm, v, r->kappaL, r->se, r->sd,
                r->n_inflect, r->smooth_m * 100, r->coverage, r->n_tracked, r->n_expected,
                r->edge_px[0], r->edge_px[1], bk_recording_frame_name(rec, k));
    }
    return bk_outfile_close(&o, err);
}

static int write_options(const char *out, const bk_track_job *a, const bk_camera_calib *used,
                         bk_err *err)
{
    bk_outfile o;
    if (bk_outfile_open(&o, out, "track.txt", err))
        return -1;
    fprintf(o.f, "# buckle %s track --camera %s\n", BUCKLE_VERSION, a->camera);
    const bk_option *tabs[2] = {bk_camera_option_table, bk_track_option_table};
    const void *bases[2] = {used, &a->par};
    size_t ns[2] = {bk_camera_option_count, bk_track_option_count};
    for (int t = 0; t < 2; t++) {
        fprintf(o.f, "[%s]\n", tabs[t][0].section);
        for (size_t i = 0; i < ns[t]; i++) {
            char buf[300];
            bk_option_format(&tabs[t][i], bases[t], buf, sizeof buf);
            fprintf(o.f, "%s = %s    # %s; %s\n", tabs[t][i].key, buf, tabs[t][i].unit,
                    tabs[t][i].doc);
        }
    }
    fprintf(o.f, "# seed points: %zu\n", a->n_seed);
    return bk_outfile_close(&o, err);
}

/* Tracks every frame; returns 0, or -1 with err filled and classed. */
int bk_track_job_run(bk_track_job *a, bk_err *err)
{
    bk_recording *rec = bk_recording_open(a->camera, &a->calib, &a->sel, err);
    if (!rec)
        return -1;
    size_t n = bk_recording_count(rec);
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/tracked", a->out);
    if (bk_mkdir_p(dir, err)) {
        bk_recording_close(rec);
        return -1;
    }
    bk_tracker *t = bk_tracker_alloc(&a->calib, &a->par, err);
    frame_row *rows = calloc(n, sizeof *rows);
    int status = 0;
    bk_outfile sw = {0};
    bk_track_frame f = {0};
    bk_frame img = {0};
    bk_track_tally tally = {0};
    double *work = NULL;
    if (!t || !rows) {
        status = t ? bk_err_nomem(err, "the frames") : bk_err_reclass(err, BK_ERR_INPUT);
        goto done;
    }
    if (a->n_seed && bk_tracker_set_seed(t, a->seed, a->n_seed, err)) {
        status = bk_err_reclass(err, BK_ERR_INPUT);
        goto done;
    }
    if (bk_outfile_open(&sw, a->out, "kappa_smoothing.csv", err)) {
        status = -1;
        goto done;
    }
    fputs("frame,t_s,smooth_cm,kappaL,kappaL_se,n_inflect\n", sw.f);
    for (size_t k = 0; k < n; k++) {
        if (bk_recording_read(rec, k, &img, err)) {
            status = -1;
            goto done;
        }
        int rc = 0;
        if (!f.width) {
            rc = bk_track_frame_alloc(&f, (size_t)img.width, err);
            work = rc ? NULL : malloc(BK_TRACK_WORK_PER_COL * f.width * sizeof *work);
            if (!rc && !work)
                rc = bk_err_nomem(err, NULL);
        }
        if (!rc && (rc = bk_tracker_step_frame(t, &img, &f, err)) != 0)
            bk_err_prefix(err, bk_recording_frame_name(rec, k));
        if (rc) {
            status = bk_err_reclass(err, BK_ERR_INPUT);
            goto done;
        }
        const bk_camera_calib *c = bk_tracker_calib(t);
        if (write_frame_csv(dir, k, &f, c, err)) {
            status = -1;
            goto done;
        }
        double t_s = bk_recording_time(rec, k);
        bk_track_tally_add(&tally, &f, k, t_s);
        frame_row *r = &rows[k];
        *r = (frame_row){t_s, {f.moving_end_px[0], f.moving_end_px[1]}, f.moving_end_cm,
                         f.kappa.kappaL, f.kappa.kappaL_se, f.kappa.kappaL_sd, f.coverage,
                         f.smooth_m, f.kappa.n_inflect, f.n_tracked, f.n_expected,
                         {f.moving_edge_px[0], f.moving_edge_px[1]}};
        for (size_t q = 0; q < a->n_sweep; q++) {
            bk_kappa kk = bk_track_kappa(&f, c, &a->par, a->sweep_m[q], work);
            fprintf(sw.f, "%zu,%.9g,%.9g,%.9g,%.9g,%zu\n", k, t_s, a->sweep_m[q] * 100,
                    kk.kappaL, kk.kappaL_se, kk.n_inflect);
        }
    }
    if (bk_outfile_close(&sw, err) || write_summary(a->out, rec, rows, err) ||
        bk_trajectory_write_from_tracked(a->out, err) ||
        write_options(a->out, a, bk_tracker_calib(t), err))
        status = -1;
    else
        bk_track_tally_print(&tally, "buckle track", NULL, a->out, stdout);
done:
    bk_outfile_discard(&sw);
    bk_track_frame_free(&f);
    bk_frame_free(&img);
    free(work);
    free(rows);
    bk_tracker_free(t);
    bk_recording_close(rec);
    return status;
}

void bk_track_job_free(bk_track_job *a)
{
    free(a->seed);
    a->seed = NULL;
}
