/* test_fit: the drag fit against truths it does not compute itself: a
 * circle's equal chords, a point's distance to a line, and relaxation
 * frames made by the project's simulation with a known c = 9.1 N s/m^2:
 * as noisy points (the minimiser alone), and drawn into camera-like images
 * with noise, then tracked and fitted by `buckle fit-drag`, which must give
 * c back within 1 % with an interval that holds it, on all frames and on
 * the odd and the even ones. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdlib.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "cli/commands.h"
#include "support_capture.h"
#include "camera/fit.h"
#include "io/png.h"
#include "physics/protocol.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "support_frames2.h"
#include "support_files.h"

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

/* The minimiser alone: the true T0 beads as the initial shape, and the
 * truth at the later frames sampled every 0.63 mm (a camera column) with
 * 0.06 mm Gaussian noise (the tracker's 0.1 px) as the observations. */
Test(fit, recovers_drag_from_noisy_points_of_the_truth)
{
    static double beads[N_FRAMES][2 * (N_SEG + 1)];
    truth_frames(beads);
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 7);
    bk_fit_obs obs[N_FRAMES - 1];
    for (int k = 1; k < N_FRAMES; k++) {
        bk_fit_obs *o = &obs[k - 1];
        bk_sf2_beads b = {beads[k], N_SEG + 1, 0};
        double x0 = 0.005, x1 = beads[k][2 * N_SEG] - 0.005, dx = 0.63e-3;
        o->t_s = k * DT_S;
        o->n = (size_t)((x1 - x0) / dx) + 1;
        o->xy_m = malloc(2 * o->n * sizeof *o->xy_m);
        for (size_t i = 0; i < o->n; i++) {
            double x = x0 + dx * (double)i;
            o->xy_m[2 * i] = x;
            o->xy_m[2 * i + 1] = bk_sf2_beads_curve(x * 1e2, &b) * 1e-2 +
                                 gsl_ran_gaussian(rng, 0.06e-3);
        }
    }
    gsl_rng_free(rng);
    bk_model m;
    filament(&m, 0.29, 1.0);
    bk_integ_opts io;
    bk_integ_opts_default(&io);
    io.atol_m = 1e-6; /* 1 um: well below the 63 um tracking error, and quick */
    bk_err err;
    bk_fit *fit = bk_fit_alloc(&m, BK_CLAMP_GHOST, beads[0], 0.0, obs, N_FRAMES - 1, "rodas4",
                               &io, &err);
    cr_assert_not_null(fit, "%s", err.msg);
    bk_fit_params p;
    cr_assert_eq(bk_fit_params_defaults(&p, &err), 0);
    p.drag_min_Pa_s = C_TRUE / 4;
    p.drag_max_Pa_s = C_TRUE * 4;
    p.grid = 9;
    p.tol = 1e-3;
    bk_fit_result res;
    double gc[9], gd[9];
    cr_assert_eq(bk_fit_minimise(fit, &p, NULL, gc, gd, &res, &err), 0, "%s", err.msg);
    cr_log_info("points: c = %.5f N s/m^2 in [%.5f, %.5f], D = %.4f mm, %ld sims", res.drag_Pa_s,
                res.c_lo_Ns_m2, res.c_hi_Ns_m2, res.d_min_m * 1e3, res.evaluations);
    cr_expect_lt(fabs(res.drag_Pa_s - C_TRUE), 0.005 * C_TRUE, "c = %.5f", res.drag_Pa_s);
    cr_expect(res.c_lo_Ns_m2 <= C_TRUE && C_TRUE <= res.c_hi_Ns_m2, "[%.5f, %.5f]",
              res.c_lo_Ns_m2, res.c_hi_Ns_m2);
    cr_expect(!res.lo_open && !res.hi_open);
    cr_expect_eq(res.n_frames, N_FRAMES - 1);
    /* At the optimum D is the noise, 0.06 mm, and the grid is 16^(1/8) apart. */
    cr_expect_lt(fabs(res.d_min_m - 0.06e-3), 0.005e-3, "D_min = %.4f mm", res.d_min_m * 1e3);
    cr_expect_float_eq(gc[0], C_TRUE / 4, 1e-12);
    cr_expect_float_eq(gc[8], C_TRUE * 4, 1e-9);
    for (int i = 0; i < 9; i++)
        cr_expect_geq(gd[i], res.d_min_m, "grid point %d below the optimum", i);
    /* The edges of the interval sit at the documented limit. */
    double d_lo, d_hi;
    cr_assert_eq(bk_fit_distance(fit, res.c_lo_Ns_m2, NULL, &d_lo, &err), 0);
    cr_assert_eq(bk_fit_distance(fit, res.c_hi_Ns_m2, NULL, &d_hi, &err), 0);
    double limit = sqrt(res.d_min_m * res.d_min_m + p.sigma_m * p.sigma_m / (N_FRAMES - 1));
    cr_expect_float_eq(res.d_limit_m, limit, 1e-15);
    cr_expect_lt(fabs(d_lo - limit), 0.01 * limit, "D(c_lo) = %.5f mm", d_lo * 1e3);
    cr_expect_lt(fabs(d_hi - limit), 0.01 * limit, "D(c_hi) = %.5f mm", d_hi * 1e3);
    bk_fit_free(fit);
    for (int k = 0; k < N_FRAMES - 1; k++)
        bk_fit_obs_free(&obs[k]);
}

/* ---- the command ---- */

Test(fit, command_writes_c_interval_and_distance_curve)
{
    static double beads[N_FRAMES][2 * (N_SEG + 1)];
    truth_frames(beads);
    char dir[200];
    int keep = bk_sf2_workdir(dir, sizeof dir, "fit");
    cr_assert_geq(keep, 0);
    char path[600], frames[256], out[256];
    snprintf(frames, sizeof frames, "%s/frames", dir);
    snprintf(out, sizeof out, "%s/out", dir);
    cr_assert(mkdir(frames, 0777) == 0 || keep);
    snprintf(path, sizeof path, "%s/times.csv", frames);
    FILE *times = fopen(path, "w");
    fputs("frame,t_s\n", times);
    bk_sf_params sp;
    bk_sf2_defaults_small(&sp);
    for (int k = 0; k < N_FRAMES; k++) {
        bk_sf2_beads b = {beads[k], N_SEG + 1, 0};
        sp.curve = bk_sf2_beads_curve;
        sp.ctx = &b;
        sp.x_end_cm = beads[k][2 * N_SEG] * 1e2;
        sp.seed = 700 + (unsigned long)k;
        snprintf(path, sizeof path, "%s/f%02d.png", frames, k);
        char why[300];
        cr_assert_eq(bk_sf_write_png16(&sp, path, why, sizeof why), 0, "%s", why);
        fprintf(times, "f%02d,%.3f\n", k, k * DT_S);
    }
    fclose(times);
    /* The scene's c is off by a third: the search spans c/4 .. 4c around it. */
    char scene[512];
    snprintf(scene, sizeof scene, "%s/relax.ini", dir);
    support_write(scene, "[filament]\nN = 40\nc = 6 Pa*s\n[protocol]\nkind = relax\n"
                      "[camera]\nclamp_col = 62.3413\nclamp_row = 60\n");
    char *argv[] = {"fit-drag", scene, "--camera", frames, "--from", "0s", "-o", out,
                    "--set", "fit.grid=9", "--set", "fit.tol=1e-3", "--set", "integrator.atol=1e-6",
                    /* the frames are an N = 40 model's: its own N is exact here, no extrapolation */
                    "--set", "fit.richardson=false", NULL};
    capture cap;
    capture_begin(&cap);
    int rc = bk_cmd_fit_drag(16, argv);
    char *printed = capture_end(&cap);
    cr_assert_eq(rc, 0, "%s", printed);
    cr_assert(strstr(printed, "all    8 frames: c = "), "the result line: %s", printed);
    free(printed);

    snprintf(path, sizeof path, "%s/fit.txt", out);
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f);
    char line[1024];
    double c[3] = {NAN, NAN, NAN}, dyn = NAN, lo = NAN, hi = NAN;
    size_t nf[3] = {0};
    const char *names[3] = {"all", "odd", "even"};
    double L_fit = NAN;
    while (fgets(line, sizeof line, f)) {
        char name[8];
        size_t n;
        const char *rest = strstr(line, "rest length from the T0 shape ");
        if (rest)
            L_fit = strtod(rest + strlen("rest length from the T0 shape "), NULL);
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
    /* The T0 shape's equal-chord length is the drawn filament's 29 cm. */
    cr_expect_lt(fabs(L_fit - 0.29), 1e-3 * 0.29, "rest length %.6f m", L_fit);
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
    /* Per frame at the optimum: the tracking noise, nothing systematic. */
    snprintf(path, sizeof path, "%s/fit_frames.csv", out);
    f = fopen(path, "r");
    cr_assert_not_null(f);
    cr_assert_not_null(fgets(line, sizeof line, f));
    int n_odd = 0, n_rows = 0;
    while (fgets(line, sizeof line, f)) {
        int k;
        double t, rms;
        char sub[8];
        cr_assert_eq(sscanf(line, "%d,%lf,%7[a-z],%lf", &k, &t, sub, &rms), 4, "%s", line);
        cr_expect_float_eq(t, k * DT_S, 1e-9);
        cr_expect_lt(rms, 0.1, "frame %d: %.4f mm", k, rms);
        n_odd += strcmp(sub, "odd") == 0;
        n_rows++;
    }
    fclose(f);
    cr_expect_eq(n_rows, N_FRAMES - 1);
    cr_expect_eq(n_odd, (N_FRAMES - 1) / 2);
    if (!keep)
        bk_sf_rmtree(dir);
}
