/* test_track: the filament tracker against ground truth it never sees:
 * the shared synthetic frames (their *_truth.csv, their JSON clamp
 * positions, the analytic curves named in their manifest) and this suite's
 * own frames from tests/support_frames.c (other noise, polarity, rotation,
 * dust, vignette, moving clamp). */
#include <criterion/criterion.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "base/warn.h"
#include "camera/calib.h"
#include "camera/track.h"
#include "support_files.h"
#include "support_frames.h"

static char warned[4096];
static void keep_warning(void *ctx, const char *msg)
{
    (void)ctx;
    size_t l = strlen(warned);
    snprintf(warned + l, sizeof warned - l, "%s\n", msg);
}

/* ---- the shared frames ---- */


/* x_px,y_px,dydx,visible rows for columns 0..width-1. */
static int read_truth(const char *path, double *y, unsigned char *vis, int width)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    char line[256];
    if (!fgets(line, sizeof line, f)) {
        fclose(f);
        return -1;
    }
    int n = 0;
    while (n < width && fgets(line, sizeof line, f)) {
        char *p = strchr(line, ',');
        if (!p)
            break;
        y[n] = strtod(p + 1, NULL); /* strtod reads "nan" */
        char *last = strrchr(line, ',');
        vis[n] = (unsigned char)atoi(last + 1);
        n++;
    }
    fclose(f);
    return n == width ? 0 : -1;
}

/* The moving clamp's "filament_end" pixel position from a frame's JSON. */
static int read_moving_end(const char *path, double *col, double *row)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    static char buf[8192];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    char *p = strstr(buf, "\"moving_clamp_px\"");
    p = p ? strstr(p, "\"filament_end\"") : NULL;
    p = p ? strchr(p, '[') : NULL;
    if (!p || sscanf(p, "[ %lf , %lf", col, row) != 2)
        return -1;
    return 0;
}

static void shared_calib(bk_camera_calib *c, double rot_deg)
{
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(c, &err), 0);
    c->clamp_col_px = 62.3413; /* the frames' README: origin (62.34, 138.5) */
    c->clamp_row_px = 138.5;
    c->axis_deg = rot_deg;
}

typedef struct score {
    double rms_px, max_px, coverage;
    size_t n_visible;
} score;

static score score_frame(const bk_track_frame *f, const double *y, const unsigned char *vis)
{
    score s = {0, 0, 0, 0};
    size_t hit = 0;
    for (size_t c = 0; c < f->width; c++) {
        if (!vis[c])
            continue;
        s.n_visible++;
        if (!f->visible[c])
            continue;
        double d = f->y_px[c] - y[c];
        s.rms_px += d * d;
        s.max_px = fabs(d) > s.max_px ? fabs(d) : s.max_px;
        hit++;
    }
    s.rms_px = hit ? sqrt(s.rms_px / (double)hit) : NAN;
    s.coverage = s.n_visible ? (double)hit / (double)s.n_visible : 0;
    return s;
}

/* Tracks the named frames in order with one tracker (a sequence) or one
 * tracker per frame, and checks accuracy, coverage and the moving clamp. */
static void track_shared(const char *const *names, size_t n, double rot_deg, int as_sequence)
{
    const char *dir = support_camera_data();
    if (!dir)
        cr_skip_test("camera-frames data not found (set BUCKLE_CAMERA_DATA)");
    bk_camera_calib cal;
    shared_calib(&cal, rot_deg);
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    bk_tracker *t = NULL;
    for (size_t i = 0; i < n; i++) {
        char path[1200];
        bk_image img;
        snprintf(path, sizeof path, "%s/%s.png", dir, names[i]);
        cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
        if (!t || !as_sequence) {
            bk_tracker_free(t);
            t = bk_tracker_alloc(&cal, &par, &err);
            cr_assert_not_null(t, "%s", err.msg);
        }
        bk_track_frame f;
        cr_assert_eq(bk_track_frame_alloc(&f, (size_t)img.width, &err), 0);
        cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s: %s", names[i], err.msg);
        double *y = malloc((size_t)img.width * sizeof *y);
        unsigned char *vis = malloc((size_t)img.width);
        snprintf(path, sizeof path, "%s/%s_truth.csv", dir, names[i]);
        cr_assert_eq(read_truth(path, y, vis, img.width), 0, "cannot read %s", path);
        score s = score_frame(&f, y, vis);
        cr_expect_leq(s.rms_px, 0.1, "%s: centre-line RMS %.4f px", names[i], s.rms_px);
        cr_expect_geq(s.coverage, 0.99, "%s: coverage %.4f", names[i], s.coverage);
        double mc, mr;
        snprintf(path, sizeof path, "%s/%s.json", dir, names[i]);
        cr_assert_eq(read_moving_end(path, &mc, &mr), 0, "cannot read %s", path);
        cr_expect_lt(fabs(f.moving_end_px[0] - mc), 0.3, "%s: moving end %.3f, truth %.3f",
                     names[i], f.moving_end_px[0], mc);
        cr_expect_lt(fabs(f.moving_end_px[1] - mr), 0.3, "%s: moving end row %.3f, truth %.3f",
                     names[i], f.moving_end_px[1], mr);
        if (strncmp(names[i], "a_straight", 10) == 0) /* straight up to the noise: nothing to count */
            cr_expect_eq(f.kappa.n_inflect, 0, "%s: %zu inflections on a straight filament", names[i],
                         f.kappa.n_inflect);
        cr_log_info("%s: rms %.4f px, max %.3f px, coverage %.4f (%zu visible), kappaL %.3f +- "
                    "%.3f (%zu inflections)",
                    names[i], s.rms_px, s.max_px, s.coverage, s.n_visible, f.kappa.kappaL,
                    f.kappa.kappaL_se, f.kappa.n_inflect);
        free(y);
        free(vis);
        bk_track_frame_free(&f);
        bk_image_free(&img);
    }
    bk_tracker_free(t);
}

Test(track, shared_single_frames)
{
    static const char *const names[] = {"a_straight",     "b_bump",         "c_wave_n3_A020",
                                        "c_wave_n3_A200", "c_wave_n5_A050", "c_wave_n5_A120",
                                        "c_wave_n9_A030", "c_wave_n9_A100"};
    track_shared(names, sizeof names / sizeof names[0], 0.0, 0);
}

Test(track, shared_tilted_frame)
{
    static const char *const names[] = {"a_straight_tilt1deg"};
    track_shared(names, 1, 1.0, 0);
}

Test(track, shared_sequence_followed_frame_to_frame)
{
    static char buf[30][24];
    static const char *names[30];
    for (int i = 0; i < 30; i++) {
        snprintf(buf[i], sizeof buf[i], "d_seq_%03d", i);
        names[i] = buf[i];
    }
    track_shared(names, 30, 0.0, 1);
}

/* kappa_exp L against the analytic inflection points of the manifest's
 * curves y = A sin(n pi x/L) sin(pi x/L), found here by dense sampling in
 * double precision (the CSV curves are rounded to 1e-5 cm,
 * which itself fakes inflections where the curvature is small). */
static double wave(double x, const void *ctx)
{
    const double *nA = ctx;
    return nA[1] * sin(nA[0] * M_PI * x / 29.0) * sin(M_PI * x / 29.0);
}

/* n_half = 0 stands for the manifest's bump y = A (1 - cos(2 pi x/L)) / 2. */
static bk_kappa analytic_kappa(double n_half, double A_cm)
{
    enum { N = 20001 };
    static double r[2 * N], pos[N];
    double nA[2] = {n_half, A_cm};
    for (int i = 0; i < N; i++) {
        double x = 29.0 * i / (N - 1);
        r[2 * i] = x * 1e-2;
        r[2 * i + 1] = (n_half > 0 ? wave(x, nA) : A_cm * (1 - cos(2 * M_PI * x / 29.0)) / 2) * 1e-2;
    }
    return bk_kappa_of_curve(r, N, 1, N - 2, BK_MEASURE_X, 0.29, pos);
}

Test(track, kappa_matches_analytic_inflections)
{
    const char *dir = support_camera_data();
    if (!dir)
        cr_skip_test("camera-frames data not found (set BUCKLE_CAMERA_DATA)");
    static const struct { const char *name; double n, A; } cases[] = {
        {"b_bump", 0, 1.0},         {"c_wave_n3_A020", 3, 0.2}, {"c_wave_n3_A200", 3, 2.0}, {"c_wave_n5_A050", 5, 0.5},
        {"c_wave_n5_A120", 5, 1.2}, {"c_wave_n9_A030", 9, 0.3}, {"c_wave_n9_A100", 9, 1.0},
    };
    bk_camera_calib cal;
    shared_calib(&cal, 0);
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char path[1200];
        bk_image img;
        snprintf(path, sizeof path, "%s/%s.png", dir, cases[i].name);
        cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
        bk_tracker *t = bk_tracker_alloc(&cal, &par, &err);
        bk_track_frame f;
        cr_assert_eq(bk_track_frame_alloc(&f, (size_t)img.width, &err), 0);
        cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s", err.msg);
        bk_kappa want = analytic_kappa(cases[i].n, cases[i].A);
        cr_expect_eq(f.kappa.n_inflect, want.n_inflect, "%s: %zu inflections, analytic %zu",
                     cases[i].name, f.kappa.n_inflect, want.n_inflect);
        /* The bump has a single half-wave, so the noise of its two
         * inflection positions (about 0.2 cm each at its curvature slope)
         * goes straight into kappa L: 5 %; the waves average it: 3 %. */
        double tol = cases[i].n > 0 ? 0.03 : 0.05;
        cr_expect_lt(fabs(f.kappa.kappaL - want.kappaL), tol * want.kappaL,
                     "%s: kappaL %.3f, analytic %.3f", cases[i].name, f.kappa.kappaL,
                     want.kappaL);
        /* Without smoothing, on the columns' own fits (before the curve
         * fit), the noise dominates the sign of the curvature. */
        double *work = malloc(BK_TRACK_WORK_PER_COL * f.width * sizeof *work);
        memcpy(f.y_px, f.y_col_px, f.width * sizeof *f.y_px);
        bk_kappa raw = bk_track_kappa(&f, bk_tracker_calib(t), &par, 0.0, work);
        cr_expect_gt(raw.n_inflect, 5 * want.n_inflect, "%s: raw curve gives %zu inflections",
                     cases[i].name, raw.n_inflect);
        free(work);
        bk_track_frame_free(&f);
        bk_tracker_free(t);
        bk_image_free(&img);
    }
}

/* ---- this suite's own frames ---- */

typedef struct synth_result {
    score s;
    double moving_col;
} synth_result;

static synth_result track_synth(const bk_sf_params *sp, const bk_camera_calib *cal,
                                const bk_track_params *par, bk_track_frame *keep)
{
    bk_image img;
    double *y = malloc((size_t)sp->width * sizeof *y);
    unsigned char *vis = malloc((size_t)sp->width);
    cr_assert_eq(bk_sf_render(sp, &img, y, vis), 0);
    bk_err err;
    bk_tracker *t = bk_tracker_alloc(cal, par, &err);
    cr_assert_not_null(t, "%s", err.msg);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, (size_t)img.width, &err), 0);
    cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s", err.msg);
    synth_result r = {score_frame(&f, y, vis), f.moving_end_px[0]};
    if (keep)
        *keep = f;
    else
        bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_image_free(&img);
    free(y);
    free(vis);
    return r;
}

static void synth_calib(const bk_sf_params *sp, bk_camera_calib *cal)
{
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(cal, &err), 0);
    cal->clamp_col_px = sp->origin_col;
    cal->clamp_row_px = sp->origin_row;
    cal->axis_deg = sp->rot_deg;
    cal->polarity = sp->bright ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK;
}

Test(track, synthetic_noise_levels)
{
    double nA[2] = {5, 1.0};
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    const double noise[3] = {1, 3, 6};
    double rms[3];
    for (int i = 0; i < 3; i++) {
        bk_sf_params sp;
        bk_sf_defaults(&sp);
        sp.curve = wave;
        sp.ctx = nA;
        sp.noise = noise[i];
        sp.seed = 7 + (unsigned long)i;
        bk_camera_calib cal;
        synth_calib(&sp, &cal);
        synth_result r = track_synth(&sp, &cal, &par, NULL);
        rms[i] = r.s.rms_px;
        cr_log_info("noise %.0f grey levels: rms %.4f px, coverage %.4f", noise[i], r.s.rms_px,
                    r.s.coverage);
        cr_expect_geq(r.s.coverage, 0.99, "noise %g: coverage %.4f", noise[i], r.s.coverage);
    }
    cr_expect_lt(rms[0], 0.03, "noise 1: rms %.4f", rms[0]);
    cr_expect_lt(rms[1], 0.08, "noise 3: rms %.4f", rms[1]);
    cr_expect_lt(rms[2], 0.15, "noise 6: rms %.4f", rms[2]);
    /* A least-squares position error grows linearly with the noise. */
    cr_expect_gt(rms[2] / rms[1], 1.5, "rms ratio noise 6/3: %.2f", rms[2] / rms[1]);
    cr_expect_lt(rms[2] / rms[1], 2.6, "rms ratio noise 6/3: %.2f", rms[2] / rms[1]);
}

Test(track, synthetic_bright_rotated_vignetted)
{
    double nA[2] = {3, 1.5};
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    sp.curve = wave;
    sp.ctx = nA;
    sp.bright = 1;
    sp.bg = 40;
    sp.contrast = 0.4;
    sp.rot_deg = -2.0;
    sp.vignette = 0.25;
    sp.gradient = 0.3;
    sp.gradient_dir_deg = 200;
    bk_camera_calib cal;
    synth_calib(&sp, &cal);
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    synth_result r = track_synth(&sp, &cal, &par, NULL);
    double mc, mr;
    bk_sf_moving_end(&sp, &mc, &mr);
    cr_log_info("bright, -2 deg: rms %.4f px, coverage %.4f, moving end %.3f (truth %.3f)",
                r.s.rms_px, r.s.coverage, r.moving_col, mc);
    cr_expect_leq(r.s.rms_px, 0.1);
    cr_expect_geq(r.s.coverage, 0.99);
    cr_expect_lt(fabs(r.moving_col - mc), 0.3);
}

Test(track, synthetic_dust_on_the_line)
{
    double nA[2] = {5, 1.0};
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    sp.curve = wave;
    sp.ctx = nA;
    double col, row;
    /* Three dust grains right on the filament, and one beside it. */
    const double xs[4] = {6.0, 14.0, 21.0, 10.0};
    sp.n_dust = 4;
    for (int i = 0; i < 4; i++) {
        double x = xs[i];
        col = sp.origin_col + x / 0.063;
        row = sp.origin_row - wave(x, nA) / 0.063 + (i == 3 ? 4.0 : 0.0);
        sp.dust[i][0] = col;
        sp.dust[i][1] = row;
        sp.dust[i][2] = 1.3;
        sp.dust[i][3] = 0.5;
    }
    bk_camera_calib cal;
    synth_calib(&sp, &cal);
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    synth_result r = track_synth(&sp, &cal, &par, NULL);
    cr_log_info("dust: rms %.4f px, max %.3f, coverage %.4f", r.s.rms_px, r.s.max_px, r.s.coverage);
    /* Dust columns may be dropped, not mis-tracked. */
    cr_expect_leq(r.s.rms_px, 0.1);
    cr_expect_lt(r.s.max_px, 0.6);
    cr_expect_geq(r.s.coverage, 0.96);
}

Test(track, synthetic_clamp_detected_without_calibration)
{
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    bk_camera_calib cal;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&cal, &err), 0); /* clamp unset: detect */
    bk_track_params par;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    bk_image img;
    double y[586];
    unsigned char vis[586];
    cr_assert_eq(bk_sf_render(&sp, &img, y, vis), 0);
    bk_tracker *t = bk_tracker_alloc(&cal, &par, &err);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, 586, &err), 0);
    cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s", err.msg);
    /* The generator puts the clamp's inner edge a quarter clamp width
     * (12.698 / 4 px) past the filament end, centred on its row. */
    const bk_camera_calib *got = bk_tracker_calib(t);
    cr_expect_lt(fabs(got->clamp_col_px - (sp.origin_col + 12.698 / 4)), 0.3, "edge %.3f",
                 got->clamp_col_px);
    cr_expect_lt(fabs(got->clamp_row_px - sp.origin_row), 0.3, "row %.3f", got->clamp_row_px);
    score s = score_frame(&f, y, vis);
    cr_expect_leq(s.rms_px, 0.1);
    cr_expect_geq(s.coverage, 0.97);
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_image_free(&img);
}

/* A growing wave with the moving clamp advancing at constant speed: the
 * tracked clamp positions give the piston speed. */
Test(track, synthetic_sequence_piston_speed)
{
    const double v_cm_s = 5.0, dt = 1.0 / 60;
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    bk_camera_calib cal;
    synth_calib(&sp, &cal);
    bk_tracker *t = bk_tracker_alloc(&cal, &par, &err);
    enum { NF = 6 };
    double t_s[NF], x_cm[NF];
    double nA[2] = {5, 0};
    for (int k = 0; k < NF; k++) {
        nA[1] = 0.3 * k; /* a 0.3 cm growth per frame: about 5 px at the crests */
        sp.curve = wave;
        sp.ctx = nA;
        sp.x_end_cm = 29.0 - v_cm_s * dt * k;
        sp.seed = 100 + (unsigned long)k;
        bk_image img;
        double y[586];
        unsigned char vis[586];
        cr_assert_eq(bk_sf_render(&sp, &img, y, vis), 0);
        bk_track_frame f;
        cr_assert_eq(bk_track_frame_alloc(&f, 586, &err), 0);
        cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s", err.msg);
        score s = score_frame(&f, y, vis);
        cr_expect_leq(s.rms_px, 0.1, "frame %d: rms %.4f", k, s.rms_px);
        cr_expect_geq(s.coverage, 0.99, "frame %d: coverage %.4f", k, s.coverage);
        t_s[k] = k * dt;
        x_cm[k] = f.moving_end_cm;
        bk_track_frame_free(&f);
        bk_image_free(&img);
    }
    /* Least-squares slope of x(t). */
    double st = 0, sx = 0, stt = 0, stx = 0;
    for (int k = 0; k < NF; k++) {
        st += t_s[k];
        sx += x_cm[k];
        stt += t_s[k] * t_s[k];
        stx += t_s[k] * x_cm[k];
    }
    double slope = (NF * stx - st * sx) / (NF * stt - st * st);
    cr_log_info("piston speed %.4f cm/s (true %.4f)", -slope, v_cm_s);
    cr_expect_lt(fabs(-slope - v_cm_s), 0.02 * v_cm_s, "speed %.4f cm/s", -slope);
    bk_tracker_free(t);
}

Test(track, seed_polyline_guides_first_frame)
{
    double nA[2] = {3, 2.0};
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    sp.curve = wave;
    sp.ctx = nA;
    bk_camera_calib cal;
    synth_calib(&sp, &cal);
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    bk_image img;
    double y[586];
    unsigned char vis[586];
    cr_assert_eq(bk_sf_render(&sp, &img, y, vis), 0);
    /* A coarse seed: 8 points on the true curve, rounded to whole pixels. */
    double seed[16];
    for (int i = 0; i < 8; i++) {
        double x = 29.0 * i / 7;
        seed[2 * i] = round(sp.origin_col + x / 0.063);
        seed[2 * i + 1] = round(sp.origin_row - wave(x, nA) / 0.063);
    }
    bk_tracker *t = bk_tracker_alloc(&cal, &par, &err);
    cr_assert_eq(bk_tracker_set_seed(t, seed, 8, &err), 0, "%s", err.msg);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, 586, &err), 0);
    cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s", err.msg);
    score s = score_frame(&f, y, vis);
    cr_expect_leq(s.rms_px, 0.1);
    cr_expect_geq(s.coverage, 0.99);
    double bad[4] = {10, 5, 5, 6};
    cr_expect_eq(bk_tracker_set_seed(t, bad, 2, &err), -1, "decreasing columns must fail");
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_image_free(&img);
}

Test(track, smoothing_is_exact_on_quadratics_and_keeps_gaps)
{
    enum { N = 200 };
    double y[N], out[N];
    for (int i = 0; i < N; i++)
        y[i] = 3.0 - 0.2 * i + 0.004 * i * i;
    y[50] = y[51] = NAN;
    bk_track_smooth(y, N, 8.0, 2, out);
    double worst = 0;
    for (int i = 0; i < N; i++) {
        if (i == 50 || i == 51) {
            cr_expect(isnan(out[i]));
            continue;
        }
        double e = fabs(out[i] - y[i]);
        worst = e > worst ? e : worst;
    }
    cr_expect_lt(worst, 1e-9, "local quadratic fit off a quadratic by %g", worst);
}

/* The mirror image of the usual setup (rod on the left): mirroring a frame
 * must give the mirrored centre-line, the same clamp distance and the same
 * kappa. */
Test(track, mirrored_setup_rod_left)
{
    double nA[2] = {5, 1.2};
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    sp.curve = wave;
    sp.ctx = nA;
    sp.x_end_cm = 28.0;
    bk_image img;
    double y[586], ym[586];
    unsigned char vis[586], vm[586];
    cr_assert_eq(bk_sf_render(&sp, &img, y, vis), 0);
    const int W = img.width;
    for (int r = 0; r < img.height; r++)
        for (int c = 0; c < W / 2; c++) {
            float *row = img.lum + (size_t)r * W, tmp = row[c];
            row[c] = row[W - 1 - c];
            row[W - 1 - c] = tmp;
        }
    for (int c = 0; c < W; c++) {
        ym[c] = y[W - 1 - c];
        vm[c] = vis[W - 1 - c];
    }
    bk_camera_calib cal;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&cal, &err), 0);
    cal.rod_side = BK_ROD_LEFT;
    cal.clamp_col_px = W - 1 - sp.origin_col;
    cal.clamp_row_px = sp.origin_row;
    bk_track_params par;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    bk_tracker *t = bk_tracker_alloc(&cal, &par, &err);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, (size_t)W, &err), 0);
    cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s", err.msg);
    score s = score_frame(&f, ym, vm);
    double mc, mr;
    bk_sf_moving_end(&sp, &mc, &mr);
    cr_log_info("rod left: rms %.4f px, coverage %.4f, clamp x %.4f cm, kappaL %.3f (%zu)",
                s.rms_px, s.coverage, f.moving_end_cm, f.kappa.kappaL, f.kappa.n_inflect);
    cr_expect_leq(s.rms_px, 0.1);
    cr_expect_geq(s.coverage, 0.99);
    cr_expect_lt(fabs(f.moving_end_px[0] - (W - 1 - mc)), 0.3, "moving end %.3f", f.moving_end_px[0]);
    cr_expect_lt(fabs(f.moving_end_cm - 28.0), 0.02, "clamp distance %.4f cm", f.moving_end_cm);
    /* The six analytic inflections of this wave (1.96 ... 27.04 cm) all lie
     * before the visible end at 28 - 0.32 cm. */
    cr_expect_eq(f.kappa.n_inflect, 6, "%zu inflections", f.kappa.n_inflect);
    double x_cm, y_cm;
    bk_camera_px_to_cm(bk_tracker_calib(t), W - 1 - (sp.origin_col + 100), sp.origin_row - 10,
                       &x_cm, &y_cm);
    cr_expect_float_eq(x_cm, 100 * 0.063, 1e-9, "x grows towards the moving clamp");
    cr_expect_float_eq(y_cm, 10 * 0.063, 1e-9, "y stays up");
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    /* The wrong side forced: kept, with a warning naming the right one;
     * the right one: silent. */
    for (int wrong = 0; wrong < 2; wrong++) {
        cal.rod_side = wrong ? BK_ROD_RIGHT : BK_ROD_LEFT;
        t = bk_tracker_alloc(&cal, &par, &err);
        cr_assert_not_null(t, "%s", err.msg);
        cr_assert_eq(bk_track_frame_alloc(&f, (size_t)W, &err), 0);
        warned[0] = 0;
        bk_warn_fn prev = bk_warn_set_handler(keep_warning, NULL);
        (void)bk_tracker_step(t, &img, &f, &err); /* mirrored, it may track little */
        bk_warn_set_handler(prev, NULL);
        if (wrong)
            cr_expect(strstr(warned, "camera.rod_side = right, but the first frame shows the rod"
                                     " leaving it on the left") != NULL, "got: %s", warned);
        else
            cr_expect_eq(warned[0], 0, "the right side: no warning, got %s", warned);
        cr_expect_eq(bk_tracker_calib(t)->rod_side, cal.rod_side, "a given side is kept");
        bk_track_frame_free(&f);
        bk_tracker_free(t);
    }
    bk_image_free(&img);
}

Test(track, cubic_smoothing_is_exact_on_cubics_at_uneven_samples)
{
    enum { N = 150 };
    double x[N], y[N], out[N];
    for (int i = 0; i < N; i++) {
        x[i] = i + 0.4 * sin(1.7 * i); /* uneven but increasing */
        y[i] = 1.0 + 0.3 * x[i] - 0.01 * x[i] * x[i] + 2e-5 * x[i] * x[i] * x[i];
    }
    bk_track_smooth_xy(x, y, N, 6.0, 3, out);
    double worst = 0;
    for (int i = 0; i < N; i++)
        worst = fmax(worst, fabs(out[i] - y[i]));
    cr_expect_lt(worst, 1e-9, "local cubic off a cubic by %g", worst);
    /* A quadratic fit cannot follow the cubic term: the check has teeth. */
    bk_track_smooth_xy(x, y, N, 6.0, 2, out);
    worst = 0;
    for (int i = 0; i < N; i++)
        worst = fmax(worst, fabs(out[i] - y[i]));
    cr_expect_gt(worst, 1e-4, "quadratic fit error %g", worst);
}

/* The lengths that replaced pixel counts: their defaults are the former
 * pixel values at 0.63 mm/px (so the shared frames track as before) and
 * scale with the camera; the old column count max_gap is refused, naming
 * its successor, rather than read as metres. */
Test(track, pixel_sizes_are_lengths_and_old_keys_are_refused)
{
    bk_track_params p;
    bk_err err = {0};
    cr_assert_eq(bk_track_params_defaults(&p, &err), 0);
    bk_calib_px px;
    cr_assert_eq(bk_calib_sizes(&p, 0.63, &px, &err), 0, "%s", err.msg);
    cr_expect_eq(px.block, 13);
    cr_expect_eq(px.edge, 3);
    cr_expect_eq(px.ground_near, 25);
    cr_expect_eq(px.ground_far, 40);
    cr_expect_eq(px.ground_half, 10);
    cr_expect_eq(px.polarity, 6);
    cr_expect_eq(bk_track_len_px(p.gap_m, 0.63), 12);
    cr_expect_eq(bk_track_len_px(p.outlier_window_m, 0.63), 10);
    cr_expect_eq(bk_track_len_px(p.line_sigma_max_m, 0.63), 4);
    cr_assert_eq(bk_calib_sizes(&p, 0.315, &px, &err), 0, "%s", err.msg);
    cr_expect_eq(px.block, 26);
    cr_expect_eq(px.ground_far, 80);
    /* Too small in pixels for the finder: refused, naming the key. */
    cr_expect_neq(bk_calib_sizes(&p, 10.0, &px, &err), 0);
    cr_expect(strstr(err.msg, "track.clamp_block"), "%s", err.msg);
    char path[] = "/tmp/buckle-track-ini-XXXXXX";
    int fd = mkstemp(path);
    cr_assert_geq(fd, 0);
    FILE *f = fdopen(fd, "w");
    fputs("[track]\nmax_gap = 12\n", f);
    fclose(f);
    cr_expect_neq(bk_track_params_load(path, &p, &err), 0);
    cr_expect(strstr(err.msg, ":2:") && strstr(err.msg, "renamed: it is now \"gap\", in m"), "%s",
              err.msg);
    remove(path);
    cr_expect_neq(bk_track_params_set(&p, "max_gap", "12", &err), 0);
    cr_expect(strstr(err.msg, "\"gap\""), "%s", err.msg);
    /* and through --set, which every command routes by section */
    bk_optgroup g = {"track", bk_track_option_table, bk_track_option_count, &p};
    cr_expect_lt(bk_optgroups_set(&g, 1, "track.max_gap=12", &err), 0);
    cr_expect(strstr(err.msg, "renamed: it is now track.gap, in m"), "%s", err.msg);
}
