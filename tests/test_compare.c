/* test_compare: `buckle compare` and its composed frames against truths
 * they do not compute: frames drawn (tests/support_frames*.c) from the very
 * simulation the command runs give a distance below the tracking error and
 * the same kappa L; frames drawn 2 mm off give the distance a shifted
 * curve has, s / sqrt(1 + y'^2); and the curves of a composed frame land
 * on the pixels the camera calibration maps them to, in every layout. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli/commands.h"
#include "support_capture.h"
#include "app/run.h"
#include "app/scene.h"
#include "io/png.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "render/compare.h"
#include "support_frames2.h"
#include "support_files.h"

/* Runs a command in-process, capturing what it prints (so the suite stays
 * quiet); returns its exit status and, in *text, what it printed. */
static int run_captured(int (*fn)(int, char **), int argc, char **argv, char **text)
{
    capture cap;
    capture_begin(&cap);
    int rc = fn(argc, argv);
    *text = capture_end(&cap);
    return rc;
}

static void expect_ok(int (*fn)(int, char **), int argc, char **argv)
{
    char *text;
    int rc = run_captured(fn, argc, argv, &text);
    cr_assert_eq(rc, 0, "exit status %d: %s", rc, text);
    free(text);
}

/* Exit 2 and the message that names the problem. */
static void expect_fail(int (*fn)(int, char **), int argc, char **argv, const char *needle)
{
    char *text;
    int rc = run_captured(fn, argc, argv, &text);
    cr_expect_eq(rc, 2, "exit status %d: %s", rc, text);
    cr_expect(strstr(text, needle), "expected \"%s\" in: %s", needle, text);
    free(text);
}

enum { N_SEG = 40, N_FR = 3 };
static const double DT_S = 2.0;

typedef struct cmp_case {
    char dir[200], frames[240], out[240], scene[240];
    int keep;
    double beads[N_FR][2 * (N_SEG + 1)];
} cmp_case;

/* A scene relaxing a five-half-wave shape (from a CSV) with both ends held,
 * and the truth: its own simulation at the frame times. */
static void case_make(cmp_case *c, const char *tag)
{
    c->keep = bk_sf2_workdir(c->dir, sizeof c->dir, tag);
    cr_assert_geq(c->keep, 0);
    snprintf(c->frames, sizeof c->frames, "%s/frames", c->dir);
    snprintf(c->out, sizeof c->out, "%s/out", c->dir);
    snprintf(c->scene, sizeof c->scene, "%s/relax.ini", c->dir);
    cr_assert(mkdir(c->frames, 0777) == 0 || c->keep);
    double amp[5] = {0.003, 0, 0, 0, 0.009}, r[2 * (N_SEG + 1)];
    bk_err err;
    cr_assert_eq(bk_shape_modes(N_SEG, 0.29, amp, 5, r, &err), 0, "%s", err.msg);
    char path[320];
    snprintf(path, sizeof path, "%s/shape.csv", c->dir);
    FILE *f = fopen(path, "w");
    fputs("x_m,y_m\n", f);
    for (int n = 0; n <= N_SEG; n++)
        fprintf(f, "%.17g,%.17g\n", r[2 * n], r[2 * n + 1]);
    fclose(f);
    char text[1024];
    snprintf(text, sizeof text,
             "[filament]\nN = %d\n[protocol]\nkind = relax\n[initial]\nshape = csv\ncsv = %s\n"
             "[camera]\nclamp_col = 62.3413\nclamp_row = 60\n",
             N_SEG, path);
    support_write(c->scene, text);
    bk_scene s;
    cr_assert_eq(bk_scene_load(&s, c->scene, &err), 0, "%s", err.msg);
    bk_model m;
    bk_protocol_params pp;
    bk_integ_opts o;
    double *r0;
    cr_assert_eq(bk_run_setup(&s, &m, &pp, &r0, &o, &err), 0, "%s", err.msg);
    bk_sim *sim = bk_sim_alloc(&m, &pp, r0, s.integ.method, &o, &err);
    cr_assert_not_null(sim, "%s", err.msg);
    for (int k = 0; k < N_FR; k++) {
        cr_assert_eq(bk_sim_advance(sim, k * DT_S, &err), BK_INTEG_OK, "%s", err.msg);
        memcpy(c->beads[k], bk_sim_beads(sim), sizeof c->beads[k]);
    }
    bk_sim_free(sim);
    free(r0);
}

/* The truth frames, drawn shift_cm above the simulated filament, frame k
 * at camera time t_cam0_s + k DT_S. */
static void case_draw_at(const cmp_case *c, double shift_cm, double t_cam0_s);

static void case_draw(const cmp_case *c, double shift_cm)
{
    case_draw_at(c, shift_cm, 0.0);
}

static void case_draw_at(const cmp_case *c, double shift_cm, double t_cam0_s)
{
    char path[320];
    snprintf(path, sizeof path, "%s/times.csv", c->frames);
    FILE *times = fopen(path, "w");
    fputs("frame,t_s\n", times);
    bk_sf_params sp;
    bk_sf2_defaults_small(&sp);
    for (int k = 0; k < N_FR; k++) {
        bk_sf2_beads b = {c->beads[k], N_SEG + 1, shift_cm};
        sp.curve = bk_sf2_beads_curve;
        sp.ctx = &b;
        sp.x_end_cm = c->beads[k][2 * N_SEG] * 1e2;
        sp.seed = 40 + (unsigned long)k;
        snprintf(path, sizeof path, "%s/f%02d.png", c->frames, k);
        char why[300];
        cr_assert_eq(bk_sf_write_png16(&sp, path, why, sizeof why), 0, "%s", why);
        fprintf(times, "f%02d,%.3f\n", k, t_cam0_s + k * DT_S);
    }
    fclose(times);
}

typedef struct cmp_csv_row {
    double t, rms, max, kexp, kexp_se, ksim, ksim_se;
    int nexp, nsim;
} cmp_csv_row;

static int read_compare_csv(const char *out, cmp_csv_row *rows, int cap)
{
    char path[320], line[512];
    snprintf(path, sizeof path, "%s/compare.csv", out);
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f, "%s", path);
    cr_assert_not_null(fgets(line, sizeof line, f));
    int n = 0;
    while (n < cap && fgets(line, sizeof line, f)) {
        cmp_csv_row *r = &rows[n];
        int k;
        if (sscanf(line, "%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%d,%d", &k, &r->t, &r->rms, &r->max,
                   &r->kexp, &r->kexp_se, &r->ksim, &r->ksim_se, &r->nexp, &r->nsim) == 10)
            n++;
    }
    fclose(f);
    return n;
}

Test(compare, frames_of_the_same_simulation_agree)
{
    static cmp_case c;
    case_make(&c, "compare");
    case_draw(&c, 0.0);
    char *argv[] = {"compare", c.scene, "--camera", c.frames, "-o", c.out, "--layout", "side",
                    "--offset", "1cm", NULL};
    expect_ok(bk_cmd_compare, 10, argv);
    cmp_csv_row rows[N_FR];
    cr_assert_eq(read_compare_csv(c.out, rows, N_FR), N_FR);
    for (int k = 0; k < N_FR; k++) {
        cr_log_info("t = %.1f s: RMS %.4f mm, max %.4f mm; kappa L exp %.3f +- %.3f (%d), sim "
                    "%.3f +- %.3f (%d)",
                    rows[k].t, rows[k].rms, rows[k].max, rows[k].kexp, rows[k].kexp_se,
                    rows[k].nexp, rows[k].ksim, rows[k].ksim_se, rows[k].nsim);
        cr_expect_float_eq(rows[k].t, k * DT_S, 1e-9);
        /* below the tracking error (the paper's 0.13 mm; 0.1 px = 0.063 mm here) */
        cr_expect_lt(rows[k].rms, 0.063, "frame %d: RMS %.4f mm", k, rows[k].rms);
        cr_expect_lt(rows[k].max, 0.3, "frame %d: max %.4f mm", k, rows[k].max);
        cr_expect_eq(rows[k].nexp, rows[k].nsim, "frame %d: inflections", k);
        cr_expect_lt(fabs(rows[k].kexp - rows[k].ksim), fmax(rows[k].kexp_se, rows[k].ksim_se),
                     "frame %d: kappa L %.3f vs %.3f", k, rows[k].kexp, rows[k].ksim);
    }
    /* The side layout: camera and simulated panels side by side. */
    char path[320];
    snprintf(path, sizeof path, "%s/compare/frame_%05d.png", c.out, N_FR - 1);
    bk_image img;
    bk_err err;
    cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
    cr_expect_eq(img.width, 2 * 586);
    cr_expect_eq(img.height, 120);
    bk_image_free(&img);
    if (!c.keep)
        bk_sf_rmtree(c.dir);
}

/* First-order distance of a curve shifted by s in y: s / sqrt(1 + y'^2),
 * RMS over the tracked columns' x range, y' from the beads. */
static double shifted_rms_mm(const double *r, double s_mm, double x0, double x1)
{
    double sum = 0;
    int n = 0;
    for (double x = x0; x <= x1; x += 0.063e-2, n++) {
        int j = 0;
        while (j + 1 < N_SEG && r[2 * j + 2] < x)
            j++;
        double slope = (r[2 * j + 3] - r[2 * j + 1]) / (r[2 * j + 2] - r[2 * j]);
        sum += s_mm * s_mm / (1 + slope * slope);
    }
    return sqrt(sum / n);
}

Test(compare, a_shifted_simulation_gives_the_known_distance)
{
    static cmp_case c;
    case_make(&c, "compare-shifted");
    case_draw(&c, 0.2); /* the camera sees the filament 2 mm above the simulation */
    char *argv[] = {"compare", c.scene, "--camera", c.frames, "-o", c.out, "--no-frames", NULL};
    expect_ok(bk_cmd_compare, 7, argv);
    cmp_csv_row rows[N_FR];
    cr_assert_eq(read_compare_csv(c.out, rows, N_FR), N_FR);
    for (int k = 0; k < N_FR; k++) {
        /* tracked columns: 5 px clear of the clamps' inner edges */
        double want = shifted_rms_mm(c.beads[k], 2.0, 0.5e-2, c.beads[k][2 * N_SEG] - 0.5e-2);
        cr_log_info("t = %.1f s: RMS %.4f mm, expected %.4f mm, max %.4f mm", rows[k].t,
                    rows[k].rms, want, rows[k].max);
        cr_expect_lt(fabs(rows[k].rms - want), 0.03, "frame %d: %.4f vs %.4f mm", k, rows[k].rms,
                     want);
        cr_expect_lt(fabs(rows[k].max - 2.0), 0.15, "frame %d: max %.4f mm", k, rows[k].max);
    }
    if (!c.keep)
        bk_sf_rmtree(c.dir);
}

/* y (m) of the beads r at x (m), linear between them, and the slope. */
static double beads_y(const double *r, double x, double *slope)
{
    int j = 0;
    while (j + 1 < N_SEG && r[2 * j + 2] < x)
        j++;
    double sl = (r[2 * j + 3] - r[2 * j + 1]) / (r[2 * j + 2] - r[2 * j]);
    if (slope)
        *slope = sl;
    return r[2 * j + 1] + sl * (x - r[2 * j]);
}

/* camera.t_offset: frames whose camera clock reads TAU at the simulation's
 * t = 0 (frame k at TAU + k DT, showing the simulation at k DT). compare
 * with camera.t_offset = TAU simulates each frame at the time it shows: the
 * distance stays below the tracking error. With 0 it simulates TAU later in
 * the relaxation, and the distance is the one between the simulated shapes
 * TAU apart, computed here from the simulation itself (first order:
 * |dy| / sqrt(1 + y'^2)), within 5 %. */
Test(compare, camera_time_offset_picks_the_simulated_time)
{
    const double TAU = 1.0;
    static cmp_case c;
    case_make(&c, "compare-offset");
    case_draw_at(&c, 0.0, TAU);
    /* The simulation at the frames' camera times with offset 0: k DT + TAU. */
    bk_scene sc;
    bk_err err;
    cr_assert_eq(bk_scene_load(&sc, c.scene, &err), 0, "%s", err.msg);
    bk_model m;
    bk_protocol_params pp;
    bk_integ_opts o;
    double *r0;
    cr_assert_eq(bk_run_setup(&sc, &m, &pp, &r0, &o, &err), 0, "%s", err.msg);
    bk_sim *sim = bk_sim_alloc(&m, &pp, r0, sc.integ.method, &o, &err);
    cr_assert_not_null(sim, "%s", err.msg);
    static double late[N_FR][2 * (N_SEG + 1)];
    for (int k = 0; k < N_FR; k++) {
        cr_assert_eq(bk_sim_advance(sim, k * DT_S + TAU, &err), BK_INTEG_OK, "%s", err.msg);
        memcpy(late[k], bk_sim_beads(sim), sizeof late[k]);
    }
    bk_sim_free(sim);
    free(r0);
    char set[64], out0[300];
    snprintf(set, sizeof set, "camera.t_offset=%gs", TAU);
    snprintf(out0, sizeof out0, "%s/out0", c.dir);
    char *right[] = {"compare", c.scene, "--camera", c.frames, "-o", c.out, "--no-frames",
                     "--set", set, NULL};
    char *zero[] = {"compare", c.scene, "--camera", c.frames, "-o", out0, "--no-frames", NULL};
    expect_ok(bk_cmd_compare, 9, right);
    expect_ok(bk_cmd_compare, 7, zero);
    cmp_csv_row rr[N_FR], rz[N_FR];
    cr_assert_eq(read_compare_csv(c.out, rr, N_FR), N_FR);
    cr_assert_eq(read_compare_csv(out0, rz, N_FR), N_FR);
    for (int k = 0; k < N_FR; k++) {
        const double *a = c.beads[k], *b = late[k];
        double x0 = 0.5e-2, x1 = a[2 * N_SEG] - 0.5e-2, sum = 0;
        int n = 0;
        for (double x = x0; x <= x1; x += 0.063e-2, n++) {
            double sl, dy = beads_y(b, x, NULL) - beads_y(a, x, &sl);
            sum += dy * dy / (1 + sl * sl);
        }
        double want_mm = 1e3 * sqrt(sum / n);
        cr_log_info("camera t = %.1f s: t_offset %.1f s: RMS %.4f mm; t_offset 0: RMS %.4f mm,"
                    " expected %.4f mm", rr[k].t, TAU, rr[k].rms, rz[k].rms, want_mm);
        cr_expect_float_eq(rr[k].t, TAU + k * DT_S, 1e-9);
        cr_expect_lt(rr[k].rms, 0.063, "frame %d: RMS %.4f mm with the right offset", k, rr[k].rms);
        cr_expect_gt(want_mm, 0.3, "frame %d: the shapes %.1f s apart differ by %.4f mm only", k,
                     TAU, want_mm);
        cr_expect_lt(fabs(rz[k].rms / want_mm - 1), 0.05, "frame %d: offset 0: RMS %.4f mm, expected"
                     " %.4f mm", k, rz[k].rms, want_mm);
    }
    if (!c.keep)
        bk_sf_rmtree(c.dir);
}

/* ---- composed frames ---- */

/* Row centroid, at column col, of a colour's excess signature over the
 * background, within +-7 rows of row0. */
static double signature_row(const uint8_t *rgb, int W, int col, double row0, int yellow)
{
    double sw = 0, swr = 0;
    for (int r = (int)row0 - 7; r <= (int)row0 + 7; r++) {
        const uint8_t *p = &rgb[3 * ((size_t)r * W + col)];
        /* simulated: orange (red and green over blue); tracked: deep blue */
        double s = yellow ? 0.5 * (p[0] + p[1]) - p[2] : p[2] - 0.5 * (p[0] + p[1]);
        if (s > 20) {
            sw += s;
            swr += s * r;
        }
    }
    return sw > 0 ? swr / sw : NAN;
}

static double wave_y(double x)
{
    return 0.008 * sin(3 * M_PI * x / 0.29) * sin(M_PI * x / 0.29);
}

/* The calibration's own mapping, with the panel's place and offset as the
 * header documents them: the truth for the composed pixels. */
static void expected_px(const bk_camera_calib *cal, int layout, int panel, double offset_m,
                        double x, double y, double *col, double *row)
{
    double off = panel == 1 && layout != BK_COMPARE_OVERLAY ? 0 : offset_m;
    bk_camera_cm_to_px(cal, x * 1e2, (y - off) * 1e2, col, row);
    if (panel == 1 && layout == BK_COMPARE_SIDE)
        *col += 586;
    if (panel == 1 && layout == BK_COMPARE_STACKED)
        *row += 278;
}

/* Checks that the curve y(x) + dy lands on the rows the calibration gives
 * at the columns its points map to; bk_compare_to_px must agree. */
static void check_curve(const bk_compare *cmp, const bk_camera_calib *cal, const uint8_t *rgb,
                        int W, int layout, int panel, double dy, int yellow, const char *what)
{
    double worst = 0;
    for (double x = 0.03; x < 0.27; x += 0.017) {
        double col, row, c2, r2, cc, rc;
        expected_px(cal, layout, panel, 0.01, x, wave_y(x) + dy, &col, &row);
        expected_px(cal, layout, panel, 0.01, x + 1e-5, wave_y(x + 1e-5) + dy, &c2, &r2);
        bk_compare_to_px(cmp, cal, panel, x, wave_y(x) + dy, &cc, &rc);
        cr_expect(fabs(cc - col) < 1e-9 && fabs(rc - row) < 1e-9, "%s: to_px", what);
        int ic = (int)lround(col);
        double want = row + (r2 - row) / (c2 - col) * (ic - col);
        double got = signature_row(rgb, W, ic, want, yellow);
        worst = fmax(worst, fabs(got - want));
        cr_expect_lt(fabs(got - want), 0.25, "%s at x = %.3f m: row %.3f, want %.3f", what, x, got,
                     want);
    }
    cr_log_info("%s: worst row error %.3f px", what, worst);
}

Test(compare, curves_land_where_the_calibration_says)
{
    const int W = 586, H = 278;
    bk_camera_calib cal;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&cal, &err), 0);
    cal.clamp_col_px = 62.3413;
    cal.clamp_row_px = 138.5;
    cal.axis_deg = 1.5; /* a slightly rotated camera */
    bk_image cam = {W, H, malloc((size_t)W * H * sizeof(float)), NULL, 0, NULL, NULL};
    for (size_t i = 0; i < (size_t)W * H; i++)
        cam.lum[i] = 0.5f;
    enum { NT = 460 };
    static double trk[2 * NT];
    for (int i = 0; i < NT; i++) {
        trk[2 * i] = 0.29 * i / (NT - 1);
        trk[2 * i + 1] = wave_y(trk[2 * i]);
    }
    /* the simulated filament 8 mm below the tracked one */
    bk_snapshot *s = bk_snapshot_alloc(201);
    for (int n = 0; n <= 200; n++) {
        s->r_m[2 * n] = 0.29 * n / 200;
        s->r_m[2 * n + 1] = wave_y(s->r_m[2 * n]) - 0.008;
    }
    bk_compare_frame f = {1.0, trk, NT, NULL, 0, NAN, NAN, s, NAN, NAN, NAN, NAN};
    const int layouts[3] = {BK_COMPARE_OVERLAY, BK_COMPARE_SIDE, BK_COMPARE_STACKED};
    const char *names[3] = {"overlay", "side", "stacked"};
    for (int l = 0; l < 3; l++) {
        bk_compare_opts o;
        cr_assert_eq(bk_compare_opts_defaults(&o, &err), 0);
        o.layout = layouts[l];
        o.offset_m = 0.01;
        o.legend = 0;
        bk_compare *cmp = bk_compare_alloc(&o, W, H, &err);
        cr_assert_not_null(cmp, "%s", err.msg);
        int CW = bk_compare_width(cmp), CH = bk_compare_height(cmp);
        cr_expect_eq(CW, l == 1 ? 2 * W : W);
        cr_expect_eq(CH, l == 2 ? 2 * H : H);
        uint8_t *rgb = malloc(3 * (size_t)CW * CH);
        cr_assert_eq(bk_compare_draw(cmp, &cam, &cal, &f, &err), 0, "%s", err.msg);
        cr_assert_eq(bk_compare_read_rgb(cmp, rgb, &err), 0, "%s", err.msg);
        char what[64];
        snprintf(what, sizeof what, "%s tracked", names[l]);
        check_curve(cmp, &cal, rgb, CW, layouts[l], 0, 0, 0, what);
        snprintf(what, sizeof what, "%s simulated", names[l]);
        check_curve(cmp, &cal, rgb, CW, layouts[l], l ? 1 : 0, -0.008, 1, what);
        /* The camera frame stays as it was away from the curves. */
        const uint8_t *p = &rgb[3 * ((size_t)20 * CW + 300)];
        cr_expect(p[0] == 128 && p[1] == 128 && p[2] == 128, "background %d %d %d", p[0], p[1],
                  p[2]);
        free(rgb);
        bk_compare_free(cmp);
    }
    bk_snapshot_free(s);
    free(cam.lum);
}

/* ---- bad input ---- */

Test(compare, bad_arguments_and_broken_frames_exit_2)
{
    static cmp_case c;
    case_make(&c, "compare-bad");
    case_draw(&c, 0.0);
    char *no_camera[] = {"compare", c.scene, NULL};
    expect_fail(bk_cmd_compare, 2, no_camera, "--camera REC is required");
    char *bad_layout[] = {"compare", c.scene, "--camera", c.frames, "--layout", "diagonal", NULL};
    expect_fail(bk_cmd_compare, 6, bad_layout, "compare.layout must be one of overlay|side|stacked");
    char *no_from[] = {"fit-drag", c.scene, "--camera", c.frames, NULL};
    expect_fail(bk_cmd_fit_drag, 4, no_from, "--from T0 is required");
    char *bad_set[] = {"fit-drag", c.scene, "--camera", c.frames, "--from", "0", "--set",
                       "fit.nonsense=1", NULL};
    expect_fail(bk_cmd_fit_drag, 8, bad_set, "unknown key fit.nonsense");
    /* A truncated frame: a clean error naming it, exit 2, no crash. */
    char path[320];
    snprintf(path, sizeof path, "%s/f01.png", c.frames);
    cr_assert_eq(truncate(path, 200), 0);
    char *argv[] = {"compare", c.scene, "--camera", c.frames, "-o", c.out, "--no-frames", NULL};
    expect_fail(bk_cmd_compare, 7, argv, "f01.png: malformed or truncated PNG");
    char *fit[] = {"fit-drag", c.scene, "--camera", c.frames, "--from", "0", "-o", c.out, NULL};
    expect_fail(bk_cmd_fit_drag, 8, fit, "f01.png: malformed or truncated PNG");
    /* nor does a first frame that cannot be tracked leave the folder it would have written in
     * (the frames are 586 x 120 px) */
    snprintf(path, sizeof path, "%s/f00.png", c.frames);
    static uint16_t flat[586 * 120];
    for (size_t i = 0; i < sizeof flat / sizeof *flat; i++) flat[i] = 40000;
    bk_err e;
    cr_assert_eq(bk_png_write_grey16(path, flat, 586, 120, NULL, NULL, 0, &e), 0, "%s", e.msg);
    char fresh[400], *blank[] = {"compare", c.scene, "--camera", c.frames, "-o", fresh, NULL};
    snprintf(fresh, sizeof fresh, "%s/new/deeper", c.out);
    char *text;
    int rc = run_captured(bk_cmd_compare, 6, blank, &text);
    cr_expect_neq(rc, 0, "a blank first frame fails: %s", text);
    cr_expect(strstr(text, "f00.png"), "names the frame: %s", text);
    free(text);
    snprintf(fresh, sizeof fresh, "%s/new", c.out);
    cr_expect_neq(access(fresh, F_OK), 0, "%s was made and left", fresh);
    if (!c.keep)
        bk_sf_rmtree(c.dir);
}
