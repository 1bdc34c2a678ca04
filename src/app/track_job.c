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
#include "base/warn.h"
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
    int low_coverage; /* below track.min_coverage */
} frame_row;

static int write_frame_csv(const char *dir, size_t k, const bk_track_frame *f,
                           const bk_camera_calib *c, bk_err *err)
{
    char name[64];
    snprintf(name, sizeof name, "frame_%05zu.csv", k);
    bk_outfile o;
    if (bk_outfile_open(&o, dir, name, err))
        return -1;
    fputs("x_px,y_px,x_cm,y_cm,visible,y_smooth_cm,y_col_px\n", o.f);
    for (int col = f->col_first; col <= f->col_last; col++) {
        double x_cm = NAN, y_cm = NAN, xs, ys = NAN;
        if (f->visible[col]) {
            bk_camera_px_to_cm(c, col, f->y_px[col], &x_cm, &y_cm);
            bk_camera_px_to_cm(c, col, f->y_smooth_px[col], &xs, &ys);
        }
        fprintf(o.f, "%d,%.9g,%.9g,%.9g,%d,%.9g,%.9g\n", col, f->y_px[col], x_cm, y_cm,
                f->visible[col], ys, f->y_col_px[col]);
    }
    return bk_outfile_close(&o, err);
}

/* tracked.csv for the first n frames (all of them, or those up to a frame
 * whose coverage stopped the run). */
static int write_summary(const char *out, const bk_recording *rec, const frame_row *rows,
                         size_t n, bk_err *err)
{
    bk_outfile o;
    if (bk_outfile_open(&o, out, "tracked.csv", err))
        return -1;
    fputs("frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,piston_v_cm_s,kappaL,kappaL_se,kappaL_sd,"
          "n_inflect,smooth_cm,coverage,n_tracked,n_expected,edge_x_px,edge_y_px,status,file\n",
          o.f);
    for (size_t k = 0; k < n; k++) {
        /* Piston speed: central differences of the clamp position (one-sided
         * at the ends), positive when the clamp moves towards the fixed one. */
        size_t a = k > 0 ? k - 1 : k, b = k + 1 < n ? k + 1 : k;
        double v = b > a ? -(rows[b].clamp_cm - rows[a].clamp_cm) / (rows[b].t_s - rows[a].t_s)
                         : NAN;
        const frame_row *r = &rows[k];
        fprintf(o.f, "%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%zu,%.6g,%.6f,%zu,%zu,%.9g,%.9g,%s,%s\n",
                k, r->t_s, r->clamp_px[0], r->clamp_px[1], r->clamp_cm, v, r->kappaL, r->se, r->sd,
                r->n_inflect, r->smooth_m * 100, r->coverage, r->n_tracked, r->n_expected,
                r->edge_px[0], r->edge_px[1], r->low_coverage ? "low_coverage" : "ok",
                bk_recording_frame_name(rec, k));
    }
    return bk_outfile_close(&o, err);
}

/* track.txt: the resolved options, and why the run stopped (stopped not
 * NULL) or how many frames were below track.min_coverage. */
static int write_options(const char *out, const bk_track_job *a, const bk_camera_calib *used,
                         const char *stopped, size_t n_low, bk_err *err)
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
    if (stopped)
        fprintf(o.f, "# stopped: %s\n", stopped);
    else
        fprintf(o.f, "# frames below track.min_coverage: %zu%s\n", n_low,
                n_low ? " (status low_coverage in tracked.csv; --keep-going)" : "");
    return bk_outfile_close(&o, err);
}

/* Tracks every frame; returns 0, or -1 with err filled and classed. */
int bk_track_job_run(bk_track_job *a, bk_err *err)
{
    if (!a->camera) return bk_err_input(err, "--camera REC is required");
    bk_recording *rec = bk_recording_open(a->camera, &a->calib, &a->sel, err);
    if (!rec)
        return -1;
    size_t n = bk_recording_count(rec);
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/tracked", a->out);
    size_t made = 0;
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
    if (bk_mkdir_p_made(dir, &made, err)) {
        status = -1;
        goto done;
    }
    if (bk_outfile_open(&sw, a->out, "kappa_smoothing.csv", err)) {
        status = -1;
        goto done;
    }
    fputs("frame,t_s,smooth_cm,kappaL,kappaL_se,n_inflect\n", sw.f);
    size_t n_done = 0, n_low = 0;
    char stopped[512] = "";
    for (size_t k = 0; k < n && !stopped[0]; k++) {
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
                         {f.moving_edge_px[0], f.moving_edge_px[1]}, f.low_coverage};
        n_done = k + 1;
        if (f.low_coverage) {
            /* The frame's own outputs are written whole either way. */
            n_low++;
            snprintf(stopped, sizeof stopped,
                     "frame %zu (%s): coverage %.2f %% is below track.min_coverage = %.2f %%; "
                     "likely cause: %s", k, bk_recording_frame_name(rec, k), 100 * f.coverage,
                     100 * a->par.min_coverage, f.cause);
            if (a->keep_going) {
                bk_warn("%s (--keep-going: tracking on)", stopped);
                stopped[0] = 0;
            }
        }
        for (size_t q = 0; q < a->n_sweep; q++) {
            bk_kappa kk = bk_track_kappa(&f, c, &a->par, a->sweep_m[q], work);
            fprintf(sw.f, "%zu,%.9g,%.9g,%.9g,%.9g,%zu\n", k, t_s, a->sweep_m[q] * 100,
                    kk.kappaL, kk.kappaL_se, kk.n_inflect);
        }
    }
    if (bk_outfile_close(&sw, err) || write_summary(a->out, rec, rows, n_done, err) ||
        bk_trajectory_write_from_tracked(a->out, err) ||
        write_options(a->out, a, bk_tracker_calib(t), stopped[0] ? stopped : NULL, n_low, err)) {
        status = -1;
    } else if (stopped[0]) {
        /* Whole outputs up to that frame; the run failed part-way (exit 1). */
        status = bk_err_set(err, "%s (outputs for frames 0..%zu in %s; --keep-going tracks on)",
                            stopped, n_done - 1, a->out);
    } else {
        char extra[96];
        snprintf(extra, sizeof extra, "%zu frame%s below track.min_coverage", n_low,
                 n_low == 1 ? "" : "s");
        bk_track_tally_print(&tally, "buckle track", n_low ? extra : NULL, a->out, stdout);
    }
done:
    bk_outfile_discard(&sw);
    if (status != 0)   /* a run stopped before its first frame's outputs leaves no folder it made */
        bk_mkdir_undo(dir, made);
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
