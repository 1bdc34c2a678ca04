/* test_drive: the experiment driving the simulation, against truths the
 * code under test does not compute:
 *  - protocol.kind = trajectory fed the samples of a constant-speed piston
 *    reproduces protocol.kind = speed (a second, analytic drive) to the
 *    integrator's tolerance, and a piston that rests first reproduces a
 *    relaxation followed by a speed run from its end state; the start and
 *    stop are breakpoints; a smooth record is interpolated to its
 *    interpolation error and kept monotone;
 *  - initial.shape = tracked: the N equal chords of a circular arc land on
 *    the circle, a shape squashed in height is restored by the length
 *    rule, and a length 2 % off L is refused;
 *  - the drag fit at the default N = 150 on frames drawn from an N = 600
 *    run: plain, it reads c low by more than 0.1 %; extrapolated in N it is
 *    within 0.1 % and its interval holds the truth; the measured order of
 *    the discretisation error is 2;
 *  - the joint fit of c and the camera's time offset on frames drawn with
 *    an offset from a trajectory-driven run gives both back within their
 *    intervals. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "app/tracked_shape.h"
#include "camera/fit.h"
#include "cli/commands.h"
#include "io/png.h"
#include "io/trajectory.h"
#include "support_capture.h"
#include "support_frames2.h"
#include "physics/protocol.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "support_files.h"

static const double L_M = 0.29;

static void filament(bk_model *m, size_t n_seg, double L_m, double c)
{
    bk_model_init(m, n_seg, L_m, 4e-3, 100e-6, 2.5e9, c);
}

/* Beads of a sim at the times t (n of them) into out[k]. */
static void run_to(bk_sim *s, const double *t, size_t n, double *out, size_t nc)
{
    bk_err err;
    for (size_t k = 0; k < n; k++) {
        cr_assert_eq(bk_sim_advance(s, t[k], &err), BK_INTEG_OK, "%s", err.msg);
        memcpy(out + k * nc, bk_sim_beads(s), nc * sizeof *out);
    }
}

static double max_diff(const double *a, const double *b, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++)
        m = fmax(m, fabs(a[i] - b[i]));
    return m;
}

/* ---- the trajectory protocol ---- */

enum { NS = 40 };
#define NC (2 * (NS + 1))

Test(drive, constant_speed_record_reproduces_the_speed_protocol)
{
    const double v = 0.05, t_stop = 0.3; /* 5 cm/s for 1.5 cm: the paper's fast run */
    bk_model m;
    filament(&m, NS, L_M, 9.1);
    double r0[NC], A0 = 1e-3;
    bk_err err;
    cr_assert_eq(bk_shape_modes(NS, L_M, &A0, 1, r0, &err), 0);
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    o.atol_m = 1e-12;
    bk_protocol_params sp = {.kind = BK_PROTO_SPEED, .v0_m_s = v, .stop_disp_m = v * t_stop};
    /* the record: every 20 ms, the stop among the samples, then held */
    double ts[40], ds[40];
    size_t n = 0;
    for (int i = 0; i <= 30; i++) {
        ts[n] = 0.02 * i;
        if (i == 15) ts[n] = t_stop; /* 0.3 s exactly */
        ds[n] = v * fmin(ts[n], t_stop);
        n++;
    }
    bk_protocol_params tp = {.kind = BK_PROTO_TRAJECTORY, .traj_t_s = ts, .traj_d_m = ds, .traj_n = n};
    bk_sim *a = bk_sim_alloc(&m, &sp, r0, "bdf", &o, &err), *b = bk_sim_alloc(&m, &tp, r0, "bdf", &o, &err);
    cr_assert(a && b, "%s", err.msg);
    double bp[2];
    cr_expect_eq(bk_protocol_breakpoints(bk_sim_protocol(b), bp), 1, "a piston moving from t = 0: the stop only");
    cr_expect_eq(bp[0], t_stop);
    cr_expect_eq(bk_protocol_stop_time(bk_sim_protocol(b)), t_stop);
    const double t[] = {0.05, 0.17, 0.29, 0.3, 0.31, 0.45, 0.6};
    static double ra[7 * NC], rb[7 * NC];
    run_to(a, t, 7, ra, NC);
    run_to(b, t, 7, rb, NC);
    double dmax = max_diff(ra, rb, 7 * NC);
    cr_log_info("constant-speed record vs speed protocol: max bead difference %.3g m", dmax);
    cr_expect_lt(dmax, 1e-9, "max bead difference %.3g m (atol 1e-12 m)", dmax);
    /* the drive itself, analytic: d = v t, velocity v, then held */
    const bk_protocol *p = bk_sim_protocol(b);
    double vel;
    cr_expect_float_eq(bk_protocol_travel(p, 0.123, &vel), v * 0.123, 1e-15);
    cr_expect_float_eq(vel, v, 1e-12);
    cr_expect_float_eq(bk_protocol_travel(p, 0.5, &vel), v * t_stop, 1e-15);
    cr_expect_eq(vel, 0.0);
    bk_sim_free(a);
    bk_sim_free(b);
}

/* rodas4: one-step, so a restart at the breakpoint carries no history; BDF
 * restarts at low order and the two runs differ by its global error */
#define METHOD "rodas4"
Test(drive, resting_piston_is_a_relaxation_then_a_speed_run)
{
    /* The record rests 0.1 s, moves at 5 cm/s for 0.2 s, then holds; its
     * clock reads 5 s at the simulation's t = 0 (traj_t0_s). The truth: a
     * relaxation to 0.1 s, then a speed run from its end state. */
    const double v = 0.05, ta = 0.1, tb = 0.3, t0 = 5.0;
    bk_model m;
    filament(&m, NS, L_M, 9.1);
    double r0[NC], A0 = 2e-3;
    bk_err err;
    cr_assert_eq(bk_shape_modes(NS, L_M, &A0, 1, r0, &err), 0);
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    o.atol_m = 1e-10;
    double ts[64], ds[64];
    size_t n = 0;
    for (int i = 0; i <= 50; i++) {
        ts[n] = t0 + 0.01 * i;
        double tt = 0.01 * i;
        ds[n++] = 0.004 + v * fmin(fmax(tt - ta, 0.0), tb - ta); /* any origin */
    }
    bk_protocol_params tp = {.kind = BK_PROTO_TRAJECTORY, .traj_t_s = ts, .traj_d_m = ds, .traj_n = n,
                             .traj_t0_s = t0};
    bk_sim *b = bk_sim_alloc(&m, &tp, r0, METHOD, &o, &err);
    cr_assert_not_null(b, "%s", err.msg);
    double bp[2];
    cr_assert_eq(bk_protocol_breakpoints(bk_sim_protocol(b), bp), 2);
    cr_expect_float_eq(bp[0], ta, 1e-12, "start %.17g", bp[0]);
    cr_expect_float_eq(bp[1], tb, 1e-12, "stop %.17g", bp[1]);
    bk_protocol_params rp = {.kind = BK_PROTO_RELAX};
    bk_sim *r = bk_sim_alloc(&m, &rp, r0, METHOD, &o, &err);
    cr_assert_not_null(r, "%s", err.msg);
    double tr[] = {0.05, ta}, rr[2 * NC];
    run_to(r, tr, 2, rr, NC);
    bk_protocol_params sp = {.kind = BK_PROTO_SPEED, .v0_m_s = v, .stop_disp_m = v * (tb - ta)};
    bk_sim *s = bk_sim_alloc(&m, &sp, rr + NC, METHOD, &o, &err);
    cr_assert_not_null(s, "%s", err.msg);
    const double t[] = {0.15, 0.25, 0.3, 0.4, 0.5};
    double ts2[5], rs[5 * NC], rb[5 * NC], rb0[NC];
    for (int k = 0; k < 5; k++)
        ts2[k] = t[k] - ta;
    double t_rest[] = {0.05};
    run_to(b, t_rest, 1, rb0, NC);
    cr_expect_lt(max_diff(rb0, rr, NC), 1e-10, "resting: the relaxation");
    run_to(b, t, 5, rb, NC);
    run_to(s, ts2, 5, rs, NC);
    double dmax = max_diff(rs, rb, 5 * NC);
    cr_log_info("resting record vs relaxation + speed run: max bead difference %.3g m", dmax);
    cr_expect_lt(dmax, 1e-8, "max bead difference %.3g m (atol 1e-10 m)", dmax);
    bk_sim_free(b);
    bk_sim_free(r);
    bk_sim_free(s);
}

Test(drive, smooth_record_interpolated_monotone)
{
    /* d(t) = D (1 - cos(pi t/T))/2 sampled every T/20: the monotone cubic
     * follows it to its O(h^3) error, keeps it monotone, and its velocity
     * follows pi D sin(pi t/T)/(2T). */
    const double D = 0.01, T = 1.0;
    double ts[21], ds[21];
    for (int i = 0; i <= 20; i++) {
        ts[i] = T * i / 20;
        ds[i] = D * (1 - cos(M_PI * ts[i] / T)) / 2;
    }
    bk_model m;
    filament(&m, NS, L_M, 9.1);
    double r0[NC], A0 = 1e-3;
    bk_err err;
    cr_assert_eq(bk_shape_modes(NS, L_M, &A0, 1, r0, &err), 0);
    bk_protocol_params tp = {.kind = BK_PROTO_TRAJECTORY, .traj_t_s = ts, .traj_d_m = ds, .traj_n = 21};
    bk_protocol *p = bk_protocol_alloc(&m, &tp, r0, &err);
    cr_assert_not_null(p, "%s", err.msg);
    double emax = 0, evmax = 0, prev = -1;
    for (int i = 0; i <= 2000; i++) {
        double t = T * i / 2000, vel, d = bk_protocol_travel(p, t, &vel);
        emax = fmax(emax, fabs(d - D * (1 - cos(M_PI * t / T)) / 2));
        evmax = fmax(evmax, fabs(vel - M_PI * D * sin(M_PI * t / T) / (2 * T)));
        cr_expect_geq(d, prev, "not monotone at t = %g", t);
        prev = d;
    }
    cr_log_info("smooth record: position error %.3g m, velocity error %.3g m/s", emax, evmax);
    /* h = 0.05 s: h^3 |d'''| = 1.25e-4 pi^3 D/2 = 2e-5 m; the slopes are
     * limited near the extrema (first order there): h |d''| = 0.05 pi^2 D/2 = 2.5e-3 m/s */
    cr_expect_lt(emax, 2e-5, "position error %.3g m", emax);
    cr_expect_lt(evmax, 2.5e-3, "velocity error %.3g m/s", evmax);
    bk_protocol_free(p);
}

Test(drive, record_errors_are_named)
{
    bk_model m;
    filament(&m, NS, L_M, 9.1);
    double r0[NC], A0 = 1e-3;
    bk_err err;
    cr_assert_eq(bk_shape_modes(NS, L_M, &A0, 1, r0, &err), 0);
    double ts[3] = {0, 1, 1}, ds[3] = {0, 0.01, 0.02};
    bk_protocol_params tp = {.kind = BK_PROTO_TRAJECTORY, .traj_t_s = ts, .traj_d_m = ds, .traj_n = 3};
    cr_expect_null(bk_protocol_alloc(&m, &tp, r0, &err));
    cr_expect(strstr(err.msg, "must increase"), "%s", err.msg);
    double ts2[2] = {0, 1}, ds2[2] = {0, 0.3}; /* more than L */
    tp = (bk_protocol_params){.kind = BK_PROTO_TRAJECTORY, .traj_t_s = ts2, .traj_d_m = ds2, .traj_n = 2};
    cr_expect_null(bk_protocol_alloc(&m, &tp, r0, &err));
    cr_expect(strstr(err.msg, "not less than the filament"), "%s", err.msg);
}

/* ---- the tracked initial shape ---- */

Test(drive, tracked_arc_resamples_onto_the_circle)
{
    /* An arc of radius R through (0,0) and (X,0) whose N inscribed equal
     * chords are L/N long: 2 R sin(theta/N) = L/N over the half-angle theta. */
    enum { N = 150, NP = 3001 };
    const double th = M_PI / 3;
    const double R = L_M / (2 * N * sin(th / N));
    /* the tracked curve: a fine polyline on the arc, centre (X/2, -R cos th) */
    double *pts = malloc(2 * NP * sizeof *pts), r[2 * (N + 1)], lam;
    const double X = 2 * R * sin(th), cy = -R * cos(th);
    for (int i = 0; i < NP; i++) {
        double a = M_PI / 2 + th - 2 * th * i / (NP - 1);
        pts[2 * i] = X / 2 + R * cos(a);
        pts[2 * i + 1] = cy + R * sin(a);
    }
    pts[0] = 0, pts[1] = 0, pts[2 * NP - 2] = X, pts[2 * NP - 1] = 0;
    bk_err err;
    cr_assert_eq(bk_tracked_shape_fit("arc", pts, NP, N, L_M, r, &lam, 1, &err), 0, "%s", err.msg);
    double emax = 0, lmax = 0;
    for (int k = 0; k <= N; k++) {
        double a = M_PI / 2 + th - 2 * th * k / N;
        emax = fmax(emax, hypot(r[2 * k] - (X / 2 + R * cos(a)), r[2 * k + 1] - (cy + R * sin(a))));
        if (k < N)
            lmax = fmax(lmax, fabs(hypot(r[2 * k + 2] - r[2 * k], r[2 * k + 3] - r[2 * k + 1]) - L_M / N));
    }
    /* the fine polyline sits within its sagitta (L/3000)^2/(8R) = 8e-9 m of the arc */
    cr_log_info("tracked arc: beads within %.3g m of the circle, chords within %.3g m of L/N, lambda %.9f", emax,
                lmax, lam);
    cr_expect_lt(emax, 5e-8, "beads %.3g m off the circle", emax);
    cr_expect_lt(lmax, 1e-12, "chords %.3g m off L/N", lmax);
    cr_expect_lt(fabs(lam - 1), 1e-6, "lambda %.9f", lam);
    cr_expect_eq(r[0], 0.0);
    cr_expect_eq(r[2 * N], X, "the moving clamp point stays where tracked");

    /* squashed to 97 % height: the arc is 0.2 % shorter than L (inside the
     * 1 % rule), and the height scale restores the arc */
    for (int i = 0; i < NP; i++)
        pts[2 * i + 1] *= 0.97;
    cr_assert_eq(bk_tracked_shape_fit("squashed", pts, NP, N, L_M, r, &lam, 1, &err), 0, "%s", err.msg);
    cr_expect_lt(fabs(lam * 0.97 - 1), 1e-6, "lambda %.9f, want 1/0.97", lam);
    emax = 0;
    for (int k = 0; k <= N; k++) {
        double a = M_PI / 2 + th - 2 * th * k / N;
        emax = fmax(emax, hypot(r[2 * k] - (X / 2 + R * cos(a)), r[2 * k + 1] - (cy + R * sin(a))));
    }
    cr_expect_lt(emax, 1e-6, "restored beads %.3g m off the circle", emax);

    /* squashed to 50 %: 2 % or more short of L, refused */
    for (int i = 0; i < NP; i++)
        pts[2 * i + 1] *= 0.5 / 0.97;
    cr_expect_neq(bk_tracked_shape_fit("flat.csv", pts, NP, N, L_M, r, &lam, 1, &err), 0);
    cr_expect(strstr(err.msg, "flat.csv") && strstr(err.msg, "tolerance 1 %"), "%s", err.msg);
    cr_expect_eq(err.cls, BK_ERR_INPUT);
    /* straight and 0.02 % longer than L (frame 0 of the shared d_seq):
     * scaled to a clamp distance of (1 - 1e-6) L, the chords still L/N */
    for (int i = 0; i < NP; i++) {
        pts[2 * i] = 1.0002 * L_M * i / (NP - 1);
        pts[2 * i + 1] = 1e-6 * sin(7.0 * i);
    }
    pts[2 * NP - 1] = 0;
    cr_assert_eq(bk_tracked_shape_fit("straight", pts, NP, N, L_M, r, &lam, 0, &err), 0, "%s", err.msg);
    cr_expect_float_eq(r[2 * N], (1 - 1e-6) * L_M, 1e-12, "moving clamp at %.12g m", r[2 * N]);
    lmax = 0;
    for (int k = 0; k < N; k++)
        lmax = fmax(lmax, fabs(hypot(r[2 * k + 2] - r[2 * k], r[2 * k + 3] - r[2 * k + 1]) - L_M / N));
    cr_expect_lt(lmax, 1e-12, "chords %.3g m off L/N", lmax);
    free(pts);
}

Test(drive, tracked_frame_file_is_read_with_its_clamp)
{
    /* A frame file as buckle track writes it (columns in cm, the rod on the
     * left: x falling with the row, a hidden column, NaN where not seen)
     * and tracked.csv beside it; the same shape as bk_tracked_shape_fit. */
    char dir[] = "/tmp/buckle-drive-XXXXXX";
    cr_assert_not_null(mkdtemp(dir));
    char sub[300], path[400];
    snprintf(sub, sizeof sub, "%s/tracked", dir);
    cr_assert_eq(mkdir(sub, 0777), 0);
    const double X = 0.28, A = 0.033; /* arc length 0.2896 m, within 1 % of L */
    snprintf(path, sizeof path, "%s/tracked.csv", dir);
    FILE *f = fopen(path, "w");
    fprintf(f, "frame,t_s,clamp_x_cm\n0,0,27\n3,0.1,%.17g\n", X * 100);
    fclose(f);
    snprintf(path, sizeof path, "%s/frame_00003.csv", sub);
    f = fopen(path, "w");
    fputs("x_px,y_px,x_cm,y_cm,visible,y_smooth_cm\n", f);
    enum { NP = 500 };
    double pts[2 * (NP + 2)];
    size_t np = 0;
    pts[2 * np] = 0, pts[2 * np + 1] = 0, np++;
    for (int i = NP - 1; i >= 0; i--) {
        double x = X * (i + 0.5) / NP, y = A * (1 - cos(2 * M_PI * x / X)) / 2;
        int vis = i != 200;
        fprintf(f, "%d,0,%.17g,%.17g,%d,%.17g\n", i, vis ? x * 100 : NAN, y * 100 + 1, vis, vis ? y * 100 : NAN);
    }
    fclose(f);
    for (int i = 0; i < NP; i++) {
        if (i == 200)
            continue;
        double x = X * (i + 0.5) / NP;
        pts[2 * np] = x, pts[2 * np + 1] = A * (1 - cos(2 * M_PI * x / X)) / 2, np++;
    }
    pts[2 * np] = X, pts[2 * np + 1] = 0, np++;
    enum { N = 60 };
    double ra[2 * (N + 1)], rb[2 * (N + 1)], la, lb;
    bk_err err;
    cr_assert_eq(bk_tracked_shape_read(path, N, L_M, ra, &la, 1, &err), 0, "%s", err.msg);
    cr_assert_eq(bk_tracked_shape_fit("pts", pts, np, N, L_M, rb, &lb, 1, &err), 0, "%s", err.msg);
    cr_expect_lt(max_diff(ra, rb, 2 * (N + 1)), 1e-12, "the file's shape: y_smooth_cm, in order, clamp from tracked.csv");
    cr_expect_float_eq(la, lb, 1e-12);
    cr_expect_eq(ra[2 * N], X);
    /* a frame without its row in tracked.csv */
    snprintf(path, sizeof path, "%s/frame_00004.csv", sub);
    f = fopen(path, "w");
    fputs("x_cm,y_cm,visible\n1,0,1\n", f);
    fclose(f);
    cr_expect_neq(bk_tracked_shape_read(path, N, L_M, ra, &la, 1, &err), 0);
    cr_expect(strstr(err.msg, "frame 4"), "%s", err.msg);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    cr_expect_eq(system(cmd), 0);
}

/* ---- the drag fit's discretisation ---- */

/* Observations from beads: the curve sampled every camera column (0.63 mm)
 * between 5 mm from each clamp, plus Gaussian noise of sd_m (seeded). */
static void obs_from_beads(const double *r, size_t nb, double t_s, double sd_m, gsl_rng *rng, bk_fit_obs *o)
{
    double x0 = 0.005, x1 = r[2 * (nb - 1)] - 0.005, dx = 0.63e-3;
    o->t_s = t_s;
    o->n = (size_t)((x1 - x0) / dx) + 1;
    o->xy_m = malloc(2 * o->n * sizeof *o->xy_m);
    size_t j = 0;
    for (size_t i = 0; i < o->n; i++) {
        double x = x0 + dx * (double)i;
        while (j + 2 < nb && r[2 * j + 2] < x)
            j++;
        double u = (x - r[2 * j]) / (r[2 * j + 2] - r[2 * j]);
        o->xy_m[2 * i] = x;
        o->xy_m[2 * i + 1] = r[2 * j + 1] + u * (r[2 * j + 3] - r[2 * j + 1]) + (sd_m > 0 ? gsl_ran_gaussian(rng, sd_m) : 0);
    }
}

/* A fit with n_seg segments whose initial shape is the truth's T0 beads
 * resampled to equal chords (as fit-drag does with the T0 frame). */
static bk_fit *fit_at(size_t n_seg, const double *r_truth0, size_t nb_truth, const bk_fit_obs *obs, size_t n_obs)
{
    double *r = malloc(2 * (n_seg + 1) * sizeof *r), chord;
    bk_err err;
    cr_assert_eq(bk_fit_resample_equal_chords(r_truth0, nb_truth, n_seg, r, &chord, &err), 0, "%s", err.msg);
    bk_model m;
    filament(&m, n_seg, chord * (double)n_seg, 1.0);
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    bk_fit *f = bk_fit_alloc(&m, BK_CLAMP_GHOST, r, 0.0, obs, n_obs, "bdf", &o, &err);
    cr_assert_not_null(f, "%s", err.msg);
    free(r);
    return f;
}

Test(drive, fit_at_default_settings_on_frames_of_an_N600_run)
{
    /* The truth: N = 600, c = 9.1 N s/m^2, a shape with 1, 3 and 5
     * half-waves relaxing with both ends held, seen at 15 fps for 8 s. */
    enum { NT = 600, NOBS = 120 };
    const double C = 9.1, fps = 15;
    bk_model m;
    filament(&m, NT, L_M, C);
    double amp[5] = {0.005, 0, 0.01, 0, 0.01};
    static double r0[2 * (NT + 1)];
    bk_err err;
    cr_assert_eq(bk_shape_modes(NT, L_M, amp, 5, r0, &err), 0);
    bk_protocol_params pp = {.kind = BK_PROTO_RELAX};
    bk_integ_opts io;
    bk_integ_opts_default(&io);
    bk_sim *s = bk_sim_alloc(&m, &pp, r0, "bdf", &io, &err);
    cr_assert_not_null(s, "%s", err.msg);
    static bk_fit_obs obs[NOBS];
    for (int k = 0; k < NOBS; k++) {
        cr_assert_eq(bk_sim_advance(s, (k + 1) / fps, &err), BK_INTEG_OK, "%s", err.msg);
        obs_from_beads(bk_sim_beads(s), NT + 1, (k + 1) / fps, 0, NULL, &obs[k]);
    }
    bk_sim_free(s);
    /* the defaults of fit-drag (N = 150, its integrator and tolerances),
     * with the search about a scene c of 6 on the command test's 9-point
     * grid, and half the paper's tracking error: the interval of these
     * 120 frames is then that of 480 frames (60 fps) at the paper's */
    bk_fit_params p;
    cr_assert_eq(bk_fit_params_defaults(&p, &err), 0);
    cr_assert(p.richardson);
    p.drag_min_Pa_s = 6.0 / 4;
    p.drag_max_Pa_s = 6.0 * 4;
    p.grid = 9;
    p.sigma_m *= 0.5;
    bk_fit *f150 = fit_at(150, r0, NT + 1, obs, NOBS), *f300 = fit_at(300, r0, NT + 1, obs, NOBS);
    bk_fit_result res;
    cr_assert_eq(bk_fit_minimise(f150, &p, NULL, NULL, NULL, &res, &err), 0, "%s", err.msg);
    bk_fit_result plain = res;
    cr_assert_eq(bk_fit_extrapolate(f300, &p, NULL, &res, &err), 0, "%s", err.msg);
    cr_log_info("N = 600 frames, fit at N = 150: c = %.5f (%+.3f %%) in [%.5f, %.5f]; at 300: %.5f (%+.3f %%); "
                "extrapolated: c = %.5f (%+.4f %%) in [%.5f, %.5f]; %ld sims",
                plain.drag_Pa_s, 100 * (plain.drag_Pa_s / C - 1), plain.c_lo_Ns_m2, plain.c_hi_Ns_m2,
                res.drag_2N_Pa_s, 100 * (res.drag_2N_Pa_s / C - 1), res.drag_Pa_s, 100 * (res.drag_Pa_s / C - 1),
                res.c_lo_Ns_m2, res.c_hi_Ns_m2, res.evaluations);
    /* the problem: plain, more than 0.1 % low and the interval misses */
    cr_expect_gt(fabs(plain.drag_Pa_s / C - 1), 1e-3, "plain fit %.5f", plain.drag_Pa_s);
    cr_expect(!(plain.c_lo_Ns_m2 <= C && C <= plain.c_hi_Ns_m2), "plain interval [%.5f, %.5f]", plain.c_lo_Ns_m2,
              plain.c_hi_Ns_m2);
    /* the requirement */
    cr_expect(res.extrapolated);
    cr_expect_lt(fabs(res.drag_Pa_s / C - 1), 1e-3, "extrapolated c = %.5f", res.drag_Pa_s);
    cr_expect(res.c_lo_Ns_m2 <= C && C <= res.c_hi_Ns_m2, "interval [%.5f, %.5f]", res.c_lo_Ns_m2, res.c_hi_Ns_m2);
    cr_expect_float_eq(res.drag_N_Pa_s, plain.drag_Pa_s, 1e-15);
    /* the order: a third fit at N = 75 */
    bk_fit *f75 = fit_at(75, r0, NT + 1, obs, NOBS);
    bk_fit_result r75;
    bk_fit_params q = p;
    q.drag_min_Pa_s = C / 1.1, q.drag_max_Pa_s = C * 1.1, q.grid = 5;
    cr_assert_eq(bk_fit_minimise(f75, &q, NULL, NULL, NULL, &r75, &err), 0, "%s", err.msg);
    double order = log2((plain.drag_Pa_s - r75.drag_Pa_s) / (res.drag_2N_Pa_s - plain.drag_Pa_s));
    cr_log_info("c(75) = %.5f, c(150) = %.5f, c(300) = %.5f: measured order %.3f", r75.drag_Pa_s, plain.drag_Pa_s,
                res.drag_2N_Pa_s, order);
    cr_expect_lt(fabs(order - BK_FIT_ORDER), 0.3, "measured order %.3f", order);
    bk_fit_free(f75);
    bk_fit_free(f150);
    bk_fit_free(f300);
    for (int k = 0; k < NOBS; k++)
        bk_fit_obs_free(&obs[k]);
}

/* ---- the joint fit of c and the camera's time offset ---- */

/* The truth of the offset tests. The piston record in camera time into ts
 * and ds (60 samples/s): it rests until 1.0 s, pushes 2 mm at 1 cm/s, then
 * holds. The filament (N = nt, drag c) is driven by it from camera time
 * tau, from a shape of one and three half-waves (OFFSET_AMP: out of
 * equilibrium, so it relaxes at once); tp and io get what it was made with. */
static const double OFFSET_AMP[3] = {0.005, 0, 0.02};

static bk_sim *offset_truth(int nt, double *ts, double *ds, int nrec, double tau, double c, bk_protocol_params *tp,
                            bk_integ_opts *io)
{
    for (int i = 0; i < nrec; i++) {
        ts[i] = i / 60.0;
        ds[i] = 0.01 * fmin(fmax(ts[i] - 1.0, 0.0), 0.2);
    }
    *tp = (bk_protocol_params){.kind = BK_PROTO_TRAJECTORY, .traj_t_s = ts, .traj_d_m = ds, .traj_n = (size_t)nrec,
                               .traj_t0_s = tau};
    bk_model m;
    filament(&m, (size_t)nt, L_M, c);
    double *r0 = malloc(2 * ((size_t)nt + 1) * sizeof *r0);
    cr_assert_not_null(r0);
    bk_err err;
    cr_assert_eq(bk_shape_modes((size_t)nt, L_M, OFFSET_AMP, 3, r0, &err), 0);
    bk_integ_opts_default(io);
    bk_sim *s = bk_sim_alloc(&m, tp, r0, "bdf", io, &err);
    free(r0); /* the protocol keeps its own copy */
    cr_assert_not_null(s, "%s", err.msg);
    return s;
}

Test(drive, joint_fit_of_drag_and_time_offset_on_a_trajectory_run)
{
    /* The record in camera time (60 samples/s): the piston rests until
     * 1.0 s, pushes 2 mm at 1 cm/s, then holds. The truth starts at camera
     * time 0.7 s from a shape of one and three half-waves (out of
     * equilibrium, so it relaxes at once), with N = 320 and c = 9.1; the
     * camera sees it from 0.8 s to 6.8 s, every 0.2 s, with the tracker's
     * 0.06 mm noise. The fit (N = NF, extrapolated with 2 NF) starts from
     * c = 6 and an offset of 0.4 s. */
    enum { NT = 320, NREC = 481, NOBS = 31, NF = 40 };
    const double C = 9.1, TAU = 0.7, T_OBS0 = 0.8;
    static double ts[NREC], ds[NREC];
    bk_protocol_params tp;
    bk_integ_opts io;
    bk_sim *s = offset_truth(NT, ts, ds, NREC, TAU, C, &tp, &io);
    bk_err err;
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, 11);
    static bk_fit_obs obs[NOBS];
    for (int k = 0; k < NOBS; k++) {
        double t_cam = T_OBS0 + 0.2 * k;
        cr_assert_eq(bk_sim_advance(s, t_cam - TAU, &err), BK_INTEG_OK, "%s", err.msg);
        obs_from_beads(bk_sim_beads(s), NT + 1, t_cam, 0.06e-3, rng, &obs[k]);
    }
    gsl_rng_free(rng);
    bk_sim_free(s);
    bk_fit *fit[2];
    for (int level = 0; level < 2; level++) {
        size_t n = (size_t)NF << level;
        bk_model mf;
        filament(&mf, n, L_M, 1.0);
        double *rf = malloc(2 * (n + 1) * sizeof *rf);
        cr_assert_eq(bk_shape_modes(n, L_M, OFFSET_AMP, 3, rf, &err), 0);
        tp.traj_t0_s = 0.4; /* the scene's guess; the fit's own start */
        fit[level] = bk_fit_alloc_driven(&mf, &tp, rf, 0.4, obs, NOBS, "bdf", &io, &err);
        cr_assert_not_null(fit[level], "%s", err.msg);
        free(rf);
    }
    bk_fit_params p;
    cr_assert_eq(bk_fit_params_defaults(&p, &err), 0);
    bk_fit_result res;
    cr_assert_eq(bk_fit_minimise_offset(fit[0], &p, NULL, 6.0, 0.4, &res, &err), 0, "%s", err.msg);
    bk_fit_result plain = res;
    cr_assert_eq(bk_fit_extrapolate(fit[1], &p, NULL, &res, &err), 0, "%s", err.msg);
    cr_log_info("joint fit, N = %d: c = %.4f in [%.4f, %.4f], t_offset = %.4f s in [%.4f, %.4f]; extrapolated "
                "with %d: c = %.4f (%+.3f %%) in [%.4f, %.4f], t_offset = %.4f s in [%.4f, %.4f] (truth %.1f s); D = "
                "%.4f mm; %ld sims",
                NF, plain.drag_Pa_s, plain.c_lo_Ns_m2, plain.c_hi_Ns_m2, plain.t_offset_s, plain.t_lo_s,
                plain.t_hi_s, 2 * NF, res.drag_Pa_s, 100 * (res.drag_Pa_s / C - 1), res.c_lo_Ns_m2, res.c_hi_Ns_m2,
                res.t_offset_s, res.t_lo_s, res.t_hi_s, TAU, res.d_min_m * 1e3, res.evaluations);
    cr_expect(res.has_offset && res.extrapolated);
    cr_expect(res.c_lo_Ns_m2 <= C && C <= res.c_hi_Ns_m2, "c interval [%.4f, %.4f]", res.c_lo_Ns_m2,
              res.c_hi_Ns_m2);
    cr_expect(res.t_lo_s <= TAU && TAU <= res.t_hi_s, "offset interval [%.4f, %.4f] s", res.t_lo_s, res.t_hi_s);
    cr_expect_lt(fabs(res.drag_Pa_s / C - 1), 0.01, "c = %.4f", res.drag_Pa_s);
    cr_expect_lt(fabs(res.t_offset_s - TAU), 0.05, "t_offset = %.4f s", res.t_offset_s);
    /* at the optimum D is the noise */
    cr_expect_lt(fabs(res.d_min_m - 0.06e-3), 0.01e-3, "D_min = %.4f mm", res.d_min_m * 1e3);
    for (int level = 0; level < 2; level++)
        bk_fit_free(fit[level]);
    for (int k = 0; k < NOBS; k++)
        bk_fit_obs_free(&obs[k]);
}

/* ---- the commands: fit-drag --fit-offset on drawn frames ---- */

Test(drive, fit_drag_fits_the_offset_of_drawn_frames)
{
    /* As the joint fit above, end to end: the truth (N = 160) drawn into
     * camera-like frames with noise, a trajectory.csv in camera time, and
     * a scene with kind = trajectory, c = 6 and camera.t_offset = 0.4 s;
     * fit-drag --fit-offset must give c and the offset back. */
    enum { NT = 160, NREC = 481, NOBS = 12 };
    const double C = 9.1, TAU = 0.7;
    char dir[200];
    int keep = bk_sf2_workdir(dir, sizeof dir, "drive-fit");
    cr_assert_geq(keep, 0);
    char path[600], frames[300], out[300], traj[300];
    snprintf(frames, sizeof frames, "%s/frames", dir);
    snprintf(out, sizeof out, "%s/out", dir);
    snprintf(traj, sizeof traj, "%s/trajectory.csv", dir);
    cr_assert(mkdir(frames, 0777) == 0 || keep);
    static double ts[NREC], ds[NREC];
    bk_protocol_params tp;
    bk_integ_opts io;
    bk_sim *s = offset_truth(NT, ts, ds, NREC, TAU, C, &tp, &io);
    bk_err err;
    FILE *tf = fopen(traj, "w");
    fputs("t_s,disp_m\n", tf);
    for (int i = 0; i < NREC; i++)
        fprintf(tf, "%.17g,%.17g\n", ts[i], ds[i]);
    fclose(tf);
    snprintf(path, sizeof path, "%s/times.csv", frames);
    FILE *times = fopen(path, "w");
    fputs("frame,t_s\n", times);
    bk_sf_params sp;
    bk_sf2_defaults_small(&sp);
    for (int k = 0; k < NOBS; k++) {
        double t_cam = 0.8 + 0.4 * k;
        cr_assert_eq(bk_sim_advance(s, t_cam - TAU, &err), BK_INTEG_OK, "%s", err.msg);
        bk_sf2_beads b = {bk_sim_beads(s), NT + 1, 0};
        sp.curve = bk_sf2_beads_curve;
        sp.ctx = &b;
        sp.x_end_cm = bk_sim_beads(s)[2 * NT] * 1e2;
        sp.seed = 900 + (unsigned long)k;
        snprintf(path, sizeof path, "%s/f%02d.png", frames, k);
        char why[300];
        cr_assert_eq(bk_sf_write_png16(&sp, path, why, sizeof why), 0, "%s", why);
        fprintf(times, "f%02d,%.6f\n", k, t_cam);
    }
    fclose(times);
    bk_sim_free(s);
    char scene[600], text[1200];
    snprintf(scene, sizeof scene, "%s/driven.ini", dir);
    snprintf(text, sizeof text,
             "[filament]\nN = 40\nc = 6 Pa*s\n[protocol]\nkind = trajectory\ntrajectory = %s\nt_end = 10 s\n"
             "[initial]\nshape = modes\nmodes = 0.5 cm, 0, 2 cm\n"
             "[camera]\nclamp_col = 62.3413\nclamp_row = 60\nt_offset = 0.4 s\n",
             traj);
    support_write(scene, text);
    char *argv[] = {"fit-drag", scene, "--camera", frames, "--from", "0.8s", "--fit-offset", "-o", out,
                    "--set", "fit.grid=5", "--set", "fit.tol=1e-3", NULL};
    capture cap;
    capture_begin(&cap);
    int rc = bk_cmd_fit_drag(13, argv);
    char *printed = capture_end(&cap);
    cr_assert_eq(rc, 0, "%s", printed);
    double c = NAN, lo = NAN, hi = NAN, t = NAN, tlo = NAN, thi = NAN;
    const char *line = strstr(printed, "all ");
    cr_assert_not_null(line, "%s", printed);
    cr_assert_eq(sscanf(line, "all %*d frames: c = %lf N s/m^2 (%*f dyn s/cm^2) in [%lf, %lf], D = %*f mm, t_offset = %lf "
                              "s in [%lf, %lf]",
                        &c, &lo, &hi, &t, &tlo, &thi),
                 6, "%s", printed);
    cr_log_info("fit-drag --fit-offset on %d drawn frames: c = %.4f in [%.4f, %.4f] (truth %.1f), t_offset = %.4f s "
                "in [%.4f, %.4f] (truth %.1f)",
                NOBS, c, lo, hi, C, t, tlo, thi, TAU);
    cr_expect(lo <= C && C <= hi, "c interval [%.4f, %.4f]", lo, hi);
    cr_expect(tlo <= TAU && TAU <= thi, "offset interval [%.4f, %.4f]", tlo, thi);
    cr_expect_lt(fabs(c / C - 1), 0.02, "c = %.4f", c);
    cr_expect_lt(fabs(t - TAU), 0.1, "t_offset = %.4f", t);
    cr_expect(strstr(printed, "buckle fit-drag:"), "the summary line: %s", printed);
    free(printed);
    snprintf(path, sizeof path, "%s/fit.txt", out);
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f);
    char buf[4096];
    size_t nread = fread(buf, 1, sizeof buf - 1, f);
    buf[nread] = 0;
    fclose(f);
    cr_expect(strstr(buf, "Richardson in N"), "%s", buf);
    cr_expect(strstr(buf, "all  t_offset = "), "%s", buf);
    if (!keep)
        bk_sf_rmtree(dir);
}

/* ---- track's trajectory.csv ---- */

Test(drive, trajectory_csv_from_tracked_csv_reads_back)
{
    /* tracked.csv's clamp_x_cm falls as the clamp moves in: 29, 28.9,
     * (no clamp), 28.7 cm -> disp 0, 1, 3 mm; the frame without a clamp
     * is left out with a warning. Read back, tracked.csv itself gives the
     * same displacements relative to its first row. */
    char dir[] = "/tmp/buckle-traj-XXXXXX";
    cr_assert_not_null(mkdtemp(dir));
    char path[300];
    snprintf(path, sizeof path, "%s/tracked.csv", dir);
    support_write(path, "frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,file\n0,0,1,1,29,a\n1,0.5,1,1,28.9,b\n"
                     "2,1,nan,nan,nan,c\n3,1.5,1,1,28.7,d\n");
    bk_err err;
    warnings_begin();
    cr_assert_eq(bk_trajectory_write_from_tracked(dir, &err), 0, "%s", err.msg);
    const char *w = warnings_end();
    cr_expect_not_null(strstr(w, "1 frame(s) without a detected moving clamp left out") && strstr(w, "frame 2"),
                       "%s", w);
    snprintf(path, sizeof path, "%s/trajectory.csv", dir);
    double *t, *d;
    size_t n;
    cr_assert_eq(bk_trajectory_read(path, &t, &d, &n, &err), 0, "%s", err.msg);
    cr_assert_eq(n, 3);
    const double wt[3] = {0, 0.5, 1.5}, wd[3] = {0, 1e-3, 3e-3};
    for (size_t i = 0; i < 3; i++) {
        cr_expect_float_eq(t[i], wt[i], 1e-12);
        cr_expect_float_eq(d[i], wd[i], 1e-12, "row %zu: %.9g m", i, d[i]);
    }
    free(t);
    free(d);
    snprintf(path, sizeof path, "%s/tracked.csv", dir);
    support_write(path, "frame,t_s,clamp_x_cm\n0,0,29\n1,0.5,28.9\n");
    cr_assert_eq(bk_trajectory_read(path, &t, &d, &n, &err), 0, "%s", err.msg);
    cr_expect_float_eq(d[1] - d[0], 1e-3, 1e-12);
    free(t);
    free(d);
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    cr_expect_eq(system(cmd), 0);
}
