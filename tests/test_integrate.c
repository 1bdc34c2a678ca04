/* Tests of the time integration: the Euler load seen in a run, the energy
 * of a relaxing filament, convergence in the tolerance, and agreement of the
 * project's integrator with GSL's msbdf. */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>

#include "support_sim.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "physics/theory.h"


static double mid_height(const bk_sim *s, size_t N) { return bk_sim_beads(s)[2 * (N / 2) + 1]; }

static double euler_rate(const char *method, double ratio)
{
    bk_model m = support_paper_model(100);
    double Pc = 4 * M_PI * M_PI * m.EI_Nm2 / (m.length_m * m.length_m);
    bk_protocol_params pp = {.kind = BK_PROTO_LOAD, .load_N = ratio * Pc};
    bk_sim *s = support_make_sim(100, &pp, 1e-6, 0, method, 1e-12);
    bk_err err;
    /* let the higher modes die out, then measure the first mode's rate */
    cr_assert_eq(bk_sim_advance(s, 200.0, &err), BK_INTEG_OK, "%s", err.msg);
    double a1 = mid_height(s, 100);
    cr_assert_eq(bk_sim_advance(s, 2200.0, &err), BK_INTEG_OK, "%s", err.msg);
    double a2 = mid_height(s, 100);
    bk_sim_free(s);
    return log(a2 / a1) / 2000.0;
}

/* 0.99 P_c decays and 1.01 P_c grows, at the theory's first-mode rates. */
static void check_euler_load(const char *method)
{
    double below = euler_rate(method, 0.99), above = euler_rate(method, 1.01);
    bk_model m = support_paper_model(100);
    bk_theory_workspace *ws = bk_theory_workspace_alloc(16);
    double gb, ga;
    bk_err err;
    bk_theory_gammas(ws, 0.99 * 4 * M_PI * M_PI, +1, 1, &gb, &err);
    bk_theory_gammas(ws, 1.01 * 4 * M_PI * M_PI, +1, 1, &ga, &err);
    bk_theory_workspace_free(ws);
    double scale = m.EI_Nm2 / (m.drag_Pa_s * pow(m.length_m, 4));
    cr_log_info("%s first-mode rate at 0.99 Pc: %.4e 1/s (theory %.4e); at 1.01 Pc: %.4e (theory %.4e)", method,
                below, gb * scale, above, ga * scale);
    cr_assert_lt(below, 0.0, "0.99 P_c must decay");
    cr_assert_gt(above, 0.0, "1.01 P_c must grow");
    /* Near P_c the rate is a small difference (Gamma ~ P - P_c), so the
     * discrete Euler load (0.99985 P_c at N = 150, validation tests) and
     * N = 100 show up at the percent level: 5 % is the honest bound. */
    cr_assert_float_eq(below, gb * scale, 0.05 * fabs(gb * scale));
    cr_assert_float_eq(above, ga * scale, 0.05 * fabs(ga * scale));
}

Test(integrate, euler_load_decay_and_growth) { check_euler_load("rodas4"); }
Test(integrate, euler_load_decay_and_growth_bdf) { check_euler_load("bdf"); }

/* With both ends held the energy is a Lyapunov function: it never rises. */
static void check_energy_decreases(const char *method)
{
    bk_protocol_params pp = {.kind = BK_PROTO_RELAX};
    bk_sim *s = support_make_sim(60, &pp, 2e-2, 5e-3, method, 1e-9);
    bk_snapshot *sn = bk_snapshot_alloc(61);
    double prev = INFINITY, first = 0;
    bk_err err;
    for (int i = 0; i <= 300; i++) {
        double t = i == 0 ? 0 : 1e-6 * pow(10, 8.0 * i / 300.0); /* 1e-6 .. 100 s */
        cr_assert_eq(bk_sim_advance(s, t, &err), BK_INTEG_OK, "%s", err.msg);
        bk_sim_snapshot(s, sn, 0, BK_MEASURE_X);
        double V = sn->V_E_J + sn->V_B_J;
        if (i == 0) first = V;
        cr_assert_leq(V, prev + 1e-12 * first, "V rose from %.12g to %.12g J at t = %g s", prev, V, t);
        prev = V;
    }
    /* the ends are held closer than L, so it settles buckled, not straight */
    cr_assert_lt(prev, first, "the perturbation relaxes");
    bk_snapshot_free(sn);
    bk_sim_free(s);
}

Test(integrate, energy_never_increases_with_both_ends_held) { check_energy_decreases("rodas4"); }
Test(integrate, energy_never_increases_with_both_ends_held_bdf) { check_energy_decreases("bdf"); }

/* Bead positions after a relaxation (both ends held) from a perturbed
 * shape: smooth, stable dynamics on which the tolerance is meaningful.
 * (Under compression, unstable modes amplify any error exponentially.) */
static void run_relax(const char *method, double atol, double t, double *beads_out)
{
    bk_protocol_params pp = {.kind = BK_PROTO_RELAX};
    bk_sim *s = support_make_sim(60, &pp, 1e-2, 3e-3, method, atol);
    bk_err err;
    cr_assert_eq(bk_sim_advance(s, t, &err), BK_INTEG_OK, "%s", err.msg);
    for (size_t i = 0; i < 122; i++) beads_out[i] = bk_sim_beads(s)[i];
    bk_sim_free(s);
}

static double max_dist(const double *a, const double *b, size_t nb)
{
    double d = 0;
    for (size_t n = 0; n < nb; n++) d = fmax(d, hypot(a[2 * n] - b[2 * n], a[2 * n + 1] - b[2 * n + 1]));
    return d;
}

Test(integrate, rodas4_converges_in_its_tolerance)
{
    enum { K = 7 };
    double ref[122], r[122], err[K], tol[K], sx = 0, sy = 0, sxx = 0, sxy = 0;
    run_relax("rodas4", 1e-13, 5.0, ref);
    for (int i = 0; i < K; i++) {
        tol[i] = 1e-6 / pow(2.0, 2 * i); /* halving twice each time: 1e-6 .. 2.4e-10 */
        run_relax("rodas4", tol[i], 5.0, r);
        err[i] = max_dist(r, ref, 61);
        double x = log(tol[i]), y = log(err[i]);
        sx += x; sy += y; sxx += x * x; sxy += x * y;
        cr_assert_lt(err[i], 10 * tol[i], "error %g m at tol %g m", err[i], tol[i]);
    }
    /* an error-per-step controller of an order-4 method: global error ~ tol^(4/5) */
    double slope = (K * sxy - sx * sy) / (K * sxx - sx * sx);
    cr_log_info("rodas4 relaxation errors: %.2e .. %.2e m for tol %.0e .. %.1e m, slope %.2f", err[0], err[K - 1],
                tol[0], tol[K - 1], slope);
    cr_assert_gt(slope, 0.6);
    cr_assert_lt(slope, 1.2);
}

Test(integrate, rodas4_agrees_with_gsl_msbdf)
{
    double a[122], b[122];
    run_relax("rodas4", 1e-9, 5.0, a);
    run_relax("gsl-msbdf", 1e-9, 5.0, b);
    double d = max_dist(a, b, 61);
    cr_log_info("rodas4 vs gsl-msbdf after 5 s of relaxation, tol 1e-9 m: %.3e m", d);
    cr_assert_lt(d, 1e-8, "distance %g m", d);
}
