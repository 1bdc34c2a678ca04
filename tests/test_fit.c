/* test_fit: the drag fit against truths it does not compute itself: a
 * circle's equal chords, a point's distance to a line, and relaxation
 * frames made by the project's simulation with a known c = 9.1 N s/m^2,
 * drawn into camera-like images with noise and tracked; the fit must give
 * c back within 1 % with an interval that holds it, on all frames and on
 * the odd and the even ones. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdlib.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "app/cmd_compare.h"
#include "camera/fit.h"
#include "io/png.h"
#include "physics/protocol.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "support_frames2.h"

Test(fit, equal_chords_on_a_circle)
{
    /* A quarter circle of radius R as a fine polyline: N equal chords of
     * 2 R sin(theta/2N), theta = pi/2 (up to the polyline's own flattening). */
    enum { NP = 20001, N = 12 };
    const double R = 0.1, th = M_PI / 2;
    double *pts = malloc(2 * NP * sizeof *pts), r[2 * (N + 1)], chord;
    for (int i = 0; i < NP; i++) {
        double a = th * i / (NP - 1);
        pts[2 * i] = R * sin(a);
        pts[2 * i + 1] = R * (1 - cos(a));
    }
    bk_err err;
    cr_assert_eq(bk_fit_resample_equal_chords(pts, NP, N, r, &chord, &err), 0, "%s", err.msg);
    double want = 2 * R * sin(th / (2 * N));
    cr_expect_lt(fabs(chord - want), 1e-9, "chord %.12g, want %.12g", chord, want);
    for (int k = 0; k < N; k++) {
        double c = hypot(r[2 * k + 2] - r[2 * k], r[2 * k + 3] - r[2 * k + 1]);
        cr_expect_lt(fabs(c - chord), 1e-9, "segment %d: %.12g", k, c);
        /* every bead on the circle */
        cr_expect_lt(fabs(hypot(r[2 * k], r[2 * k + 1] - R) - R), 1e-9);
    }
    free(pts);
}

Test(fit, point_to_polyline_distance)
{
    /* A line y = x/2 through 5 beads; points at known perpendicular offsets. */
    double r[10], xy[6];
    for (int n = 0; n < 5; n++) {
        r[2 * n] = 0.01 * n;
        r[2 * n + 1] = 0.005 * n;
    }
    const double nx = -1 / sqrt(5.0), ny = 2 / sqrt(5.0), off[3] = {1e-3, -2e-3, 0};
    for (int i = 0; i < 3; i++) {
        double s = 0.01 + 0.01 * i;
        xy[2 * i] = s + off[i] * nx;
        xy[2 * i + 1] = 0.5 * s + off[i] * ny;
    }
    double mx, rms = bk_fit_curve_distance(xy, 3, r, 5, &mx);
    cr_expect_float_eq(rms, sqrt((1e-6 + 4e-6) / 3), 1e-12);
    cr_expect_float_eq(mx, 2e-3, 1e-12);
}

/* ---- relaxation frames from the simulation ---- */

enum { N_SEG = 40, N_FRAMES = 9 };
static const double C_TRUE = 9.1, DT_S = 4.0;

static void filament(bk_model *m, double L_m, double c)
{
    bk_model_init(m, N_SEG, L_m, 4e-3, 100e-6, 2.5e9, c);
}

/* The truth: a three-half-wave shape relaxing with both ends held. */
static void truth_frames(double beads[N_FRAMES][2 * (N_SEG + 1)])
{
    bk_model m;
    filament(&m, 0.29, C_TRUE);
    double amp[3] = {0.005, 0.0, 0.02}, r0[2 * (N_SEG + 1)];
    bk_err err;
    cr_assert_eq(bk_shape_modes(N_SEG, 0.29, amp, 3, r0, &err), 0, "%s", err.msg);
    bk_protocol_params pp = {.kind = BK_PROTO_RELAX};
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    o.atol_m = 1e-9;
    bk_sim *s = bk_sim_alloc(&m, &pp, r0, "rodas4", &o, &err);
    cr_assert_not_null(s, "%s", err.msg);
    for (int k = 0; k < N_FRAMES; k++) {
        cr_assert_eq(bk_sim_advance(s, k * DT_S, &err), BK_INTEG_OK, "%s", err.msg);
        memcpy(beads[k], bk_sim_beads(s), sizeof beads[k]);
    }
    bk_sim_free(s);
}

Test(fit, recovers_drag_from_synthetic_relaxation_frames)
{
    static double beads[N_FRAMES][2 * (N_SEG + 1)];
    truth_frames(beads);
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    sp.noise = 3;
    bk_camera_calib cal;
    bk_sf2_calib(&sp, &cal);
    bk_track_params tp;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&tp, &err), 0);
    bk_tracker *t = bk_tracker_alloc(&cal, &tp, &err);
    cr_assert_not_null(t, "%s", err.msg);
    bk_fit_obs obs[N_FRAMES - 1];
    double r0[2 * (N_SEG + 1)], L_fit = 0;
    for (int k = 0; k < N_FRAMES; k++) {
        bk_sf2_beads b = {beads[k], N_SEG + 1, 0};
        bk_track_frame f;
        sp.seed = 500 + (unsigned long)k;
        cr_assert_eq(bk_sf2_track_beads(&sp, &b, t, &f, NULL), 0, "frame %d", k);
        if (k == 0)
            cr_assert_eq(bk_fit_initial_shape(&f, bk_tracker_calib(t), 2e-3, N_SEG, r0, &L_fit,
                                              &err), 0, "%s", err.msg);
        else
            cr_assert_eq(bk_fit_obs_from_track(&f, bk_tracker_calib(t), k * DT_S, &obs[k - 1],
                                               &err), 0, "%s", err.msg);
        bk_track_frame_free(&f);
    }
    bk_tracker_free(t);
    cr_log_info("tracked arc length %.6f cm (true 29)", L_fit * 100);
    cr_expect_lt(fabs(L_fit - 0.29), 1e-3 * 0.29);

    bk_model m;
    filament(&m, L_fit, 1.0);
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    bk_fit *fit = bk_fit_alloc(&m, BK_CLAMP_GHOST, r0, 0.0, obs, N_FRAMES - 1, "rodas4", &o, &err);
    cr_assert_not_null(fit, "%s", err.msg);
    bk_fit_params p;
    cr_assert_eq(bk_fit_params_defaults(&p, &err), 0);
    p.c_min_Ns_m2 = C_TRUE / 4;
    p.c_max_Ns_m2 = C_TRUE * 4;
    p.grid = 13;
    p.tol = 1e-3;
    unsigned char odd[N_FRAMES - 1], even[N_FRAMES - 1];
    for (int k = 0; k < N_FRAMES - 1; k++) {
        odd[k] = (k + 1) % 2;
        even[k] = !odd[k];
    }
    const unsigned char *subsets[3] = {NULL, odd, even};
    const char *names[3] = {"all", "odd", "even"};
    for (int i = 0; i < 3; i++) {
        bk_fit_result res;
        cr_assert_eq(bk_fit_minimise(fit, &p, subsets[i], NULL, NULL, &res, &err), 0, "%s",
                     err.msg);
        cr_log_info("%s frames (%zu): c = %.5f N s/m^2 in [%.5f, %.5f], D = %.4f mm, %ld sims",
                    names[i], res.n_frames, res.c_Ns_m2, res.c_lo_Ns_m2, res.c_hi_Ns_m2,
                    res.d_min_m * 1e3, res.evaluations);
        cr_expect_lt(fabs(res.c_Ns_m2 - C_TRUE), 0.01 * C_TRUE, "%s: c = %.5f", names[i],
                     res.c_Ns_m2);
        cr_expect(res.c_lo_Ns_m2 <= C_TRUE && C_TRUE <= res.c_hi_Ns_m2,
                  "%s: interval [%.5f, %.5f]", names[i], res.c_lo_Ns_m2, res.c_hi_Ns_m2);
        cr_expect(!res.lo_open && !res.hi_open, "%s: interval reaches the search range",
                  names[i]);
        /* The optimum is a minimum: D rises 5 % away on both sides. */
        double d_lo, d_hi;
        cr_assert_eq(bk_fit_distance(fit, res.c_Ns_m2 / 1.05, subsets[i], &d_lo, &err), 0);
        cr_assert_eq(bk_fit_distance(fit, res.c_Ns_m2 * 1.05, subsets[i], &d_hi, &err), 0);
        cr_expect(d_lo > res.d_min_m && d_hi > res.d_min_m);
    }
    bk_fit_free(fit);
    for (int k = 0; k < N_FRAMES - 1; k++)
        bk_fit_obs_free(&obs[k]);
}

/* ---- the command ---- */

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f, "%s", path);
    fputs(text, f);
    fclose(f);
}

Test(fit, command_writes_c_interval_and_distance_curve)
{
    static double beads[N_FRAMES][2 * (N_SEG + 1)];
    truth_frames(beads);
    char dir[] = "/tmp/buckle-fit-XXXXXX";
    cr_assert_not_null(mkdtemp(dir));
    char path[600], frames[256], out[256];
    snprintf(frames, sizeof frames, "%s/frames", dir);
    snprintf(out, sizeof out, "%s/out", dir);
    cr_assert_eq(mkdir(frames, 0777), 0);
    snprintf(path, sizeof path, "%s/times.csv", frames);
    FILE *times = fopen(path, "w");
    fputs("frame,t_s\n", times);
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    for (int k = 0; k < N_FRAMES; k++) {
        bk_sf2_beads b = {beads[k], N_SEG + 1, 0};
        sp.curve = bk_sf2_beads_curve;
        sp.ctx = &b;
        sp.x_end_cm = beads[k][2 * N_SEG] * 1e2;
        sp.seed = 700 + (unsigned long)k;
        bk_image img;
        static double row[586];
        static unsigned char vis[586];
        cr_assert_eq(bk_sf_render(&sp, &img, row, vis), 0);
        uint16_t *g = malloc((size_t)img.width * img.height * sizeof *g);
        for (size_t i = 0; i < (size_t)img.width * img.height; i++)
            g[i] = (uint16_t)lround(img.lum[i] * 65535.0);
        snprintf(path, sizeof path, "%s/f%02d.png", frames, k);
        bk_err err;
        cr_assert_eq(bk_png_write_grey16(path, g, img.width, img.height, NULL, NULL, 0, &err), 0,
                     "%s", err.msg);
        fprintf(times, "f%02d,%.3f\n", k, k * DT_S);
        free(g);
        bk_image_free(&img);
    }
    fclose(times);
    /* The scene's c is off by a third: the search spans c/4 .. 4c around it. */
    char scene[512];
    snprintf(scene, sizeof scene, "%s/relax.ini", dir);
    write_file(scene, "[filament]\nN = 40\nc = 6 Pa*s\n[protocol]\nkind = relax\n"
                      "[camera]\nclamp_col = 62.3413\nclamp_row = 138.5\n");
    char *argv[] = {"fit-drag", scene, "--camera", frames, "--from", "0s", "-o", out,
                    "--set", "fit.grid=9", "--set", "fit.tol=1e-3", NULL};
    cr_assert_eq(bk_cmd_fit_drag(12, argv), 0);

    snprintf(path, sizeof path, "%s/fit.txt", out);
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f);
    char line[1024];
    double c[3] = {NAN, NAN, NAN}, dyn = NAN, lo = NAN, hi = NAN;
    size_t nf[3] = {0};
    const char *names[3] = {"all", "odd", "even"};
    while (fgets(line, sizeof line, f)) {
        char name[8];
        size_t n;
        double cc, dd, l = NAN, h = NAN;
        if (sscanf(line, "%7s frames %zu: c = %lf N s/m^2 = %lf dyn s/cm^2, interval [%lf, %lf",
                   name, &n, &cc, &dd, &l, &h) < 4)
            continue;
        for (int s = 0; s < 3; s++)
            if (!strcmp(name, names[s])) {
                c[s] = cc;
                nf[s] = n;
                if (s == 0) {
                    dyn = dd;
                    lo = l;
                    hi = h;
                }
            }
    }
    fclose(f);
    cr_expect_eq(nf[0], N_FRAMES - 1);
    cr_expect_eq(nf[1] + nf[2], nf[0]);
    cr_log_info("command: c = %.5f (%.4f dyn s/cm^2) in [%.5f, %.5f]; odd %.5f, even %.5f", c[0],
                dyn, lo, hi, c[1], c[2]);
    for (int s = 0; s < 3; s++)
        cr_expect_lt(fabs(c[s] - C_TRUE), 0.01 * C_TRUE, "%s: c = %.5f", names[s], c[s]);
    cr_expect_float_eq(dyn, 10 * c[0], 1e-3 * dyn, "1 N s/m^2 = 10 dyn s/cm^2");
    cr_expect(lo <= C_TRUE && C_TRUE <= hi, "interval [%.5f, %.5f]", lo, hi);

    /* The distance curve: grid rows, smallest near the fitted c. */
    snprintf(path, sizeof path, "%s/distance.csv", out);
    f = fopen(path, "r");
    cr_assert_not_null(f);
    int rows = 0;
    double best_c = NAN, best_d = INFINITY;
    cr_assert_not_null(fgets(line, sizeof line, f));
    while (fgets(line, sizeof line, f)) {
        double cc, cd, d0;
        if (sscanf(line, "%lf,%lf,%lf", &cc, &cd, &d0) == 3) {
            rows++;
            if (d0 < best_d) {
                best_d = d0;
                best_c = cc;
            }
        }
    }
    fclose(f);
    cr_expect_eq(rows, 9);
    /* grid steps are 16^(1/8) = 1.41 apart */
    cr_expect_lt(fabs(log(best_c / c[0])), log(1.42) / 2 + 1e-9, "grid minimum at %g", best_c);
    bk_sf_rmtree(dir);
}
