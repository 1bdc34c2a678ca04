/* cmd_track: `buckle track`, the command-line face of camera/track. Owns
 * its argument parsing, the per-frame shape CSVs, tracked.csv (time, clamp,
 * kappa_exp L, coverage, piston speed), kappa_smoothing.csv (how kappa_exp
 * depends on the smoothing) and track.txt (the resolved options). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/commands.h"
#include "base/outfile.h"
#include "camera/camera.h"
#include "camera/track.h"
#include "io/png.h"

#define MAX_SWEEP 32

typedef struct track_args {
    const char *camera;
    const char *out;
    bk_camera_calib calib;
    bk_track_params par;
    double *seed;        /* col,row pairs */
    size_t n_seed;
    double sweep_m[MAX_SWEEP];
    size_t n_sweep;
} track_args;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: buckle track --camera DIR|FILE.png [--calib FILE.ini] [--seed x,y;x,y;...]\n"
            "                    [--smooth LEN] [--smooth-sweep L1,L2,...] [--set SECTION.KEY=VALUE]\n"
            "                    [-o OUTDIR]\n"
            "\n"
            "Tracks the filament in camera frames (PNG, 8/16-bit grey or colour): per pixel\n"
            "column, the extremum of the transverse intensity profile on a locally linear\n"
            "background, refined by a Gaussian fit (parabola on log-intensity); each frame\n"
            "starts from the previous one. Also finds the moving clamp in every frame.\n"
            "\n"
            "  --camera PATH        a directory of PNG frames (name order; times from\n"
            "                       DIR/times.csv rows frame,t_s or t_s, else camera.fps)\n"
            "                       or a single PNG\n"
            "  --calib FILE         INI file with sections [camera] and [track] (a scene works)\n"
            "  --seed x,y;x,y;...   seed polyline in pixels (col,row) for the first frame;\n"
            "                       default: start at the fixed clamp along the axis\n"
            "  --smooth LEN|auto    smoothing sigma before the inflection search (e.g. 0.7cm,\n"
            "                       0 = none: track.smooth, smooth_mode=fixed); auto (default):\n"
            "                       the smallest sigma from 0.3 cm up (x1.25 steps) whose\n"
            "                       inflection count holds for two more steps\n"
            "  --smooth-sweep LIST  smoothings for kappa_smoothing.csv, each with its unit\n"
            "                       (default 0,3mm,5mm,7mm,1cm,1.5cm; bare numbers are metres)\n"
            "  --set S.K=V          any option below, e.g. --set camera.fps=70\n"
            "  -o OUTDIR            output directory (default out/track)\n"
            "\noptions (section.key, unit, default, meaning):\n");
    const bk_option *tabs[2] = {bk_camera_option_table, bk_track_option_table};
    size_t ns[2] = {bk_camera_option_count, bk_track_option_count};
    for (int t = 0; t < 2; t++)
        for (size_t i = 0; i < ns[t]; i++) {
            const bk_option *o = &tabs[t][i];
            fprintf(f, "  %s.%-16s %-6s %-8s %s\n", o->section, o->key, o->unit,
                    *o->def ? o->def : "\"\"", o->doc);
        }
    fprintf(f,
            "\noutputs (each written to NAME.tmp, then renamed):\n"
            "  OUTDIR/tracked/frame_NNNNN.csv  x_px,y_px,x_cm,y_cm,visible,y_smooth_cm per column\n"
            "      (y up, origin at the fixed clamp's filament end; NaN where not tracked)\n"
            "  OUTDIR/tracked.csv   frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,piston_v_cm_s,\n"
            "      kappaL,kappaL_se,kappaL_sd,n_inflect,smooth_cm,coverage,n_tracked,n_expected,file\n"
            "  OUTDIR/kappa_smoothing.csv  frame,t_s,smooth_cm,kappaL,kappaL_se,n_inflect\n"
            "  OUTDIR/track.txt     the resolved options\n"
            "exit status: 0 ok, 1 write failure, 2 bad arguments or unreadable input.\n");
}

static int set_option(track_args *a, const char *assign, bk_err *err)
{
    const char *dot = strchr(assign, '.'), *eq = strchr(assign, '=');
    if (!dot || !eq || eq < dot)
        return bk_err_set(err, "--set expects SECTION.KEY=VALUE, got \"%s\"", assign);
    char key[128];
    size_t n = (size_t)(eq - dot - 1);
    if (n >= sizeof key)
        return bk_err_set(err, "--set: key too long");
    memcpy(key, dot + 1, n);
    key[n] = 0;
    if (strncmp(assign, "camera.", 7) == 0)
        return bk_camera_calib_set(&a->calib, key, eq + 1, err);
    if (strncmp(assign, "track.", 6) == 0)
        return bk_track_params_set(&a->par, key, eq + 1, err);
    return bk_err_set(err, "--set: unknown section in \"%s\" (camera or track)", assign);
}

/* "x,y;x,y;..." in pixels. */
static int parse_seed(track_args *a, const char *text, bk_err *err)
{
    size_t cap = 1;
    for (const char *p = text; *p; p++)
        cap += *p == ';';
    free(a->seed);
    a->seed = malloc(2 * cap * sizeof *a->seed);
    if (!a->seed)
        return bk_err_set(err, "out of memory");
    a->n_seed = 0;
    const char *p = text;
    while (*p) {
        char *end;
        double x = strtod(p, &end);
        if (end == p || *end != ',')
            return bk_err_set(err, "--seed: expected x,y at \"%s\"", p);
        p = end + 1;
        double y = strtod(p, &end);
        if (end == p || (*end && *end != ';') || !isfinite(x) || !isfinite(y))
            return bk_err_set(err, "--seed: expected x,y at \"%s\"", p);
        a->seed[2 * a->n_seed] = x;
        a->seed[2 * a->n_seed + 1] = y;
        a->n_seed++;
        p = *end ? end + 1 : end;
    }
    if (a->n_seed < 2)
        return bk_err_set(err, "--seed needs at least two points");
    return 0;
}

static int parse_sweep(track_args *a, const char *text, bk_err *err)
{
    char buf[512];
    snprintf(buf, sizeof buf, "%s", text);
    a->n_sweep = 0;
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        if (a->n_sweep == MAX_SWEEP)
            return bk_err_set(err, "--smooth-sweep: at most %d values", MAX_SWEEP);
        double v;
        if (bk_unit_parse(tok, "m", &v, err) < 0 || v < 0)
            return bk_err_set(err, "--smooth-sweep: bad length \"%s\"", tok);
        a->sweep_m[a->n_sweep++] = v;
    }
    return a->n_sweep ? 0 : bk_err_set(err, "--smooth-sweep: empty list");
}

/* Returns 1 for --help, 0 to run, -1 on a usage error. */
static int parse_args(int argc, char **argv, track_args *a, bk_err *err)
{
    memset(a, 0, sizeof *a);
    a->out = "out/track";
    if (bk_camera_calib_defaults(&a->calib, err) || bk_track_params_defaults(&a->par, err))
        return -1;
    const double sweep[] = {0, 0.003, 0.005, 0.007, 0.010, 0.015};
    a->n_sweep = sizeof sweep / sizeof sweep[0];
    memcpy(a->sweep_m, sweep, sizeof sweep);
    /* The calibration file goes first so that flags override it. */
    for (int i = 1; i + 1 < argc; i++)
        if (strcmp(argv[i], "--calib") == 0) {
            if (bk_camera_calib_load(argv[i + 1], &a->calib, err) ||
                bk_track_params_load(argv[i + 1], &a->par, err))
                return -1;
        }
    for (int i = 1; i < argc; i++) {
        const char *arg = argv[i];
        if (!strcmp(arg, "--help") || !strcmp(arg, "-h"))
            return 1;
        if (i + 1 >= argc)
            return bk_err_set(err, "%s: missing value (or unknown flag)", arg);
        const char *val = argv[++i];
        int rc = 0;
        if (!strcmp(arg, "--camera"))
            a->camera = val;
        else if (!strcmp(arg, "-o"))
            a->out = val;
        else if (!strcmp(arg, "--calib"))
            ; /* already read */
        else if (!strcmp(arg, "--seed"))
            rc = parse_seed(a, val, err);
        else if (!strcmp(arg, "--smooth") && !strcmp(val, "auto"))
            a->par.smooth_mode = BK_SMOOTH_PLATEAU;
        else if (!strcmp(arg, "--smooth")) {
            rc = bk_track_params_set(&a->par, "smooth", val, err);
            a->par.smooth_mode = BK_SMOOTH_FIXED;
        }
        else if (!strcmp(arg, "--smooth-sweep"))
            rc = parse_sweep(a, val, err);
        else if (!strcmp(arg, "--set"))
            rc = set_option(a, val, err);
        else
            return bk_err_set(err, "unknown flag \"%s\" (see buckle track --help)", arg);
        if (rc)
            return -1;
    }
    if (!a->camera)
        return bk_err_set(err, "--camera DIR is required");
    return 0;
}

/* Per-frame summary kept until tracked.csv is written at the end. */
typedef struct frame_row {
    double t_s, clamp_px[2], clamp_cm, kappaL, se, sd, coverage, smooth_m;
    size_t n_inflect, n_tracked, n_expected;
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

static int write_summary(const char *out, const bk_camera_seq *seq, const frame_row *rows,
                         bk_err *err)
{
    bk_outfile o;
    if (bk_outfile_open(&o, out, "tracked.csv", err))
        return -1;
    fputs("frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,piston_v_cm_s,kappaL,kappaL_se,kappaL_sd,"
          "n_inflect,smooth_cm,coverage,n_tracked,n_expected,file\n",
          o.f);
    for (size_t k = 0; k < seq->n; k++) {
        /* Piston speed: central differences of the clamp position (one-sided
         * at the ends), positive when the clamp moves towards the fixed one. */
        size_t a = k > 0 ? k - 1 : k, b = k + 1 < seq->n ? k + 1 : k;
        double v = b > a ? -(rows[b].clamp_cm - rows[a].clamp_cm) / (rows[b].t_s - rows[a].t_s)
                         : NAN;
        const frame_row *r = &rows[k];
        fprintf(o.f, "%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%zu,%.6g,%.6f,%zu,%zu,%s\n", k,
                r->t_s, r->clamp_px[0], r->clamp_px[1], r->clamp_cm, v, r->kappaL, r->se, r->sd,
                r->n_inflect, r->smooth_m * 100, r->coverage, r->n_tracked, r->n_expected,
                seq->paths[k]);
    }
    return bk_outfile_close(&o, err);
}

static int write_options(const char *out, const track_args *a, const bk_camera_calib *used,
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

/* Tracks every frame; returns 0, or the exit status with err filled. */
static int run(track_args *a, bk_err *err)
{
    bk_camera_seq seq;
    if (bk_camera_seq_open(a->camera, &a->calib, &seq, err))
        return BK_EXIT_USAGE;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/tracked", a->out);
    if (bk_mkdir_p(dir, err)) {
        bk_camera_seq_free(&seq);
        return BK_EXIT_FAILED;
    }
    bk_tracker *t = bk_tracker_alloc(&a->calib, &a->par, err);
    frame_row *rows = calloc(seq.n, sizeof *rows);
    int status = BK_EXIT_OK;
    bk_outfile sw = {0};
    bk_track_frame f = {0};
    double *work = NULL;
    if (!t || !rows) {
        status = t ? (bk_err_set(err, "out of memory"), BK_EXIT_FAILED) : BK_EXIT_USAGE;
        goto done;
    }
    if (a->n_seed && bk_tracker_set_seed(t, a->seed, a->n_seed, err)) {
        status = BK_EXIT_USAGE;
        goto done;
    }
    if (bk_outfile_open(&sw, a->out, "kappa_smoothing.csv", err)) {
        status = BK_EXIT_FAILED;
        goto done;
    }
    fputs("frame,t_s,smooth_cm,kappaL,kappaL_se,n_inflect\n", sw.f);
    for (size_t k = 0; k < seq.n; k++) {
        bk_image img;
        if (bk_png_read(seq.paths[k], 0, &img, err)) {
            status = BK_EXIT_USAGE;
            goto done;
        }
        int rc = 0;
        if (!f.width) {
            rc = bk_track_frame_alloc(&f, (size_t)img.width, err);
            work = rc ? NULL : malloc(BK_TRACK_WORK_PER_COL * f.width * sizeof *work);
            if (!rc && !work)
                rc = bk_err_set(err, "out of memory");
        }
        if (!rc && (rc = bk_tracker_step(t, &img, &f, err)) != 0)
            bk_err_prefix(err, seq.paths[k]);
        bk_image_free(&img);
        if (rc) {
            status = BK_EXIT_USAGE;
            goto done;
        }
        const bk_camera_calib *c = bk_tracker_calib(t);
        if (write_frame_csv(dir, k, &f, c, err)) {
            status = BK_EXIT_FAILED;
            goto done;
        }
        frame_row *r = &rows[k];
        *r = (frame_row){seq.t_s[k], {f.moving_end_px[0], f.moving_end_px[1]}, f.moving_end_cm,
                         f.kappa.kappaL, f.kappa.kappaL_se, f.kappa.kappaL_sd, f.coverage,
                         f.smooth_m, f.kappa.n_inflect, f.n_tracked, f.n_expected};
        for (size_t q = 0; q < a->n_sweep; q++) {
            bk_kappa kk = bk_track_kappa(&f, c, &a->par, a->sweep_m[q], work);
            fprintf(sw.f, "%zu,%.9g,%.9g,%.9g,%.9g,%zu\n", k, seq.t_s[k], a->sweep_m[q] * 100,
                    kk.kappaL, kk.kappaL_se, kk.n_inflect);
        }
    }
    if (bk_outfile_close(&sw, err) || write_summary(a->out, &seq, rows, err) ||
        write_options(a->out, a, bk_tracker_calib(t), err))
        status = BK_EXIT_FAILED;
done:
    bk_outfile_discard(&sw);
    bk_track_frame_free(&f);
    free(work);
    free(rows);
    bk_tracker_free(t);
    bk_camera_seq_free(&seq);
    return status;
}

int bk_cmd_track(int argc, char **argv)
{
    track_args a;
    bk_err err = {0};
    int prc = parse_args(argc, argv, &a, &err);
    if (prc == 1) {
        usage(stdout);
        free(a.seed);
        return BK_EXIT_OK;
    }
    if (prc < 0) {
        fprintf(stderr, "buckle track: %s\n", err.msg);
        free(a.seed);
        return BK_EXIT_USAGE;
    }
    int status = run(&a, &err);
    free(a.seed);
    if (status != BK_EXIT_OK)
        fprintf(stderr, "buckle track: %s\n", err.msg);
    return status;
}
