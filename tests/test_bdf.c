/* Tests of the variable-order BDF integrator "bdf": its order and dense
 * output on a stiff linear system with a known solution, agreement with
 * rodas4 on the model across the piston stop, the clamp force interpolated
 * between steps against a tight run, and the integrator-based validations
 * (Euler load, energy) with bdf. */
#include <criterion/criterion.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "support_sim.h"
#include "physics/integrate.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "physics/theory.h"

/* ---- a stiff linear system D q' = -H q with H = T + c T^2 (T = tridiag(-1, 2, -1)) ---- */

#define LN 40
#define LP 2
#define LC 1e3

typedef struct lin {
    double mass[LN];
    double band[LN * (LP + 1)];
} lin;

static int lin_force(void *ctx, double t, const double *q, double *F)
{
    (void)t;
    const lin *L = ctx;
    for (size_t i = 0; i < LN; i++) F[i] = 0.0;
    for (size_t c = 0; c < LN; c++)
        for (size_t j = 0; j <= LP && c + j < LN; j++) {
            double h = L->band[c * (LP + 1) + j];
            F[c + j] -= h * q[c];
            if (j) F[c] -= h * q[c + j];
        }
    return 0;
}

static int lin_hessian(void *ctx, double t, const double *q, double *H, double *dFdt)
{
    (void)t; (void)q;
    const lin *L = ctx;
    memcpy(H, L->band, sizeof L->band);
    if (dFdt) memset(dFdt, 0, LN * sizeof *dFdt);
    return 0;
}

static void lin_init(lin *L, double *q0)
{
    double T[LN][LN] = {{0}}, H[LN][LN] = {{0}};
    for (int i = 0; i < LN; i++) {
        T[i][i] = 2.0;
        if (i > 0) T[i][i - 1] = T[i - 1][i] = -1.0;
    }
    for (int i = 0; i < LN; i++)
        for (int j = 0; j < LN; j++) {
            double s = 0.0;
            for (int k = 0; k < LN; k++) s += T[i][k] * T[k][j];
            H[i][j] = T[i][j] + LC * s;
        }
    for (int c = 0; c < LN; c++) {
        L->mass[c] = 1.0 + 0.5 * sin(1.0 + c);
        for (int j = 0; j <= LP; j++) L->band[c * (LP + 1) + j] = c + j < LN ? H[c + j][c] : 0.0;
        q0[c] = sin(M_PI * (c + 1) / (LN + 1)) + 0.3 * cos(7.0 * c); /* smooth plus rough: every mode */
    }
}

/* Exact q(t): with z = D^(1/2) q, z' = -A z, A = D^(-1/2) H D^(-1/2) = V diag(lambda) V^T. */
typedef struct lin_exact {
    double lambda[LN], V[LN][LN], z0[LN], sqm[LN];
} lin_exact;

static void lin_exact_init(lin_exact *E, const lin *L, const double *q0)
{
    gsl_matrix *A = gsl_matrix_alloc(LN, LN), *V = gsl_matrix_alloc(LN, LN);
    gsl_vector *ev = gsl_vector_alloc(LN);
    gsl_eigen_symmv_workspace *w = gsl_eigen_symmv_alloc(LN);
    gsl_matrix_set_zero(A);
    for (int i = 0; i < LN; i++) E->sqm[i] = sqrt(L->mass[i]);
    for (int c = 0; c < LN; c++)
        for (int j = 0; j <= LP && c + j < LN; j++) {
            double a = L->band[c * (LP + 1) + j] / (E->sqm[c] * E->sqm[c + j]);
            gsl_matrix_set(A, c + j, c, a);
            gsl_matrix_set(A, c, c + j, a);
        }
    gsl_eigen_symmv(A, ev, V, w);
    for (int k = 0; k < LN; k++) {
        E->lambda[k] = gsl_vector_get(ev, k);
        double s = 0.0;
        for (int i = 0; i < LN; i++) {
            E->V[i][k] = gsl_matrix_get(V, i, k);
            s += E->V[i][k] * E->sqm[i] * q0[i];
        }
        E->z0[k] = s;
    }
    gsl_eigen_symmv_free(w);
    gsl_vector_free(ev);
    gsl_matrix_free(A);
    gsl_matrix_free(V);
}

static void lin_exact_at(const lin_exact *E, double t, double *q)
{
    for (int i = 0; i < LN; i++) {
        double s = 0.0;
        for (int k = 0; k < LN; k++) s += E->V[i][k] * exp(-E->lambda[k] * t) * E->z0[k];
        q[i] = s / E->sqm[i];
    }
}

/* Largest error over n_out output times in (0, t_end]; the steps taken in *steps. */
static double lin_run(const char *method, double atol, int n_out, double t_end, long *steps)
{
    lin L;
    double q0[LN], q[LN], qe[LN];
    lin_init(&L, q0);
    lin_exact E;
    lin_exact_init(&E, &L, q0);
    bk_ode ode = {.dim = LN, .half_bw = LP, .mass = L.mass, .force = lin_force, .hessian = lin_hessian, .ctx = &L};
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    o.atol_m = atol;
    o.rtol = 0.0;
    bk_err err = {0};
    bk_integrator *it = bk_integrator_alloc(method, &ode, &o, &err);
    cr_assert(it, "%s", err.msg);
    cr_assert_eq(bk_integrator_reset(it, 0.0, q0), 0);
    double e = 0.0;
    for (int k = 1; k <= n_out; k++) {
        double t = t_end * k / n_out;
        cr_assert_eq(bk_integrator_advance(it, t, 1e300, q, &err), BK_INTEG_OK, "%s", err.msg);
        lin_exact_at(&E, t, qe);
        for (int i = 0; i < LN; i++) e = fmax(e, fabs(q[i] - qe[i]));
    }
    *steps = bk_integrator_stats(it)->steps;
    bk_integrator_free(it);
    return e;
}

Test(bdf, high_order_on_a_stiff_linear_system)
{
    /* error against steps over a tolerance sweep: a method of order p has
     * error ~ steps^-p. BDF1 alone would give 1; with orders to 6 the slope is
     * steeper than 3 (it comes out steeper than 6 because the loose runs spend
     * most of their steps on the stiff start, not on accuracy) */
    enum { K = 5 };
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    double e[K];
    long st[K];
    for (int i = 0; i < K; i++) {
        double tol = 1e-5 * pow(10.0, -1.5 * i); /* 1e-5 .. 1e-11 */
        e[i] = lin_run("bdf", tol, 1, 50.0, &st[i]);
        double x = log((double)st[i]), y = log(e[i]);
        sx += x; sy += y; sxx += x * x; sxy += x * y;
        cr_assert_lt(e[i], 30 * tol, "error %g at atol %g", e[i], tol);
    }
    double slope = (K * sxy - sx * sy) / (K * sxx - sx * sx);
    cr_log_info("bdf on the linear system (stiffness ratio %.1e): errors %.2e .. %.2e in %ld .. %ld steps, "
                "observed order %.2f", 16 * LC / 0.04, e[0], e[K - 1], st[0], st[K - 1], -slope);
    cr_assert_gt(-slope, 3.0, "observed order %.2f", -slope);
}

Test(bdf, dense_output_within_the_tolerance)
{
    /* 2000 outputs between the steps, against the exact solution; one output
     * at t_end (a step point) for comparison */
    long st_dense, st_end;
    double e_dense = lin_run("bdf", 1e-9, 2000, 50.0, &st_dense);
    double e_end = lin_run("bdf", 1e-9, 1, 50.0, &st_end);
    cr_log_info("dense output: largest error %.2e over 2000 outputs (%ld steps), %.2e at t_end", e_dense, st_dense,
                e_end);
    cr_assert_lt(st_dense, 2000, "outputs must not shorten steps");
    cr_assert_eq(st_dense, st_end, "outputs must not change the step sequence");
    cr_assert_lt(e_dense, 10e-9, "dense output error %g", e_dense);
}

/* ---- the model ---- */


static double max_dist(const double *a, const double *b, size_t nb)
{
    double d = 0;
    for (size_t n = 0; n < nb; n++) d = fmax(d, hypot(a[2 * n] - b[2 * n], a[2 * n + 1] - b[2 * n + 1]));
    return d;
}

/* The paper-fast compression (5 cm/s), stopped after 5 mm (at 0.1 s), then
 * relaxing: shapes at n_out times to 0.2 s, across the breakpoint. */
#define FN 60
#define F_OUT 40
static void fast_run(const char *method, double atol, double *beads, double *force0_N, long *steps)
{
    bk_protocol_params pp = {.kind = BK_PROTO_SPEED, .v0_m_s = 0.05, .stop_disp_m = 0.005};
    bk_sim *s = support_make_sim(FN, &pp, 1e-3, 0, method, atol);
    bk_snapshot *sn = bk_snapshot_alloc(FN + 1);
    bk_err err;
    for (int k = 0; k < F_OUT; k++) {
        double t = 0.2 * (k + 1) / F_OUT;
        cr_assert_eq(bk_sim_advance(s, t, &err), BK_INTEG_OK, "%s at t = %g s", err.msg, t);
        memcpy(beads + k * 2 * (FN + 1), bk_sim_beads(s), 2 * (FN + 1) * sizeof *beads);
        if (force0_N) {
            bk_sim_snapshot(s, sn, 0, BK_MEASURE_X);
            force0_N[k] = hypot(sn->force0_N[0], sn->force0_N[1]);
        }
    }
    if (steps) *steps = bk_integrator_stats(bk_sim_integrator(s))->steps;
    bk_snapshot_free(sn);
    bk_sim_free(s);
}

Test(bdf, agrees_with_rodas4_across_the_piston_stop)
{
    static double a[F_OUT * 2 * (FN + 1)], b[F_OUT * 2 * (FN + 1)];
    /* tight enough that both are converged: buckling amplifies the early
     * errors about 1000x, and at equal atol bdf's global error is larger than
     * rodas4's (bdf at 1e-12 m is 1.2e-7 m off its own 1e-14 m run, rodas4 3.5e-10 m) */
    fast_run("rodas4", 1e-12, a, NULL, NULL);
    fast_run("bdf", 1e-14, b, NULL, NULL);
    double before = 0, after = 0;
    for (int k = 0; k < F_OUT; k++) {
        double d = max_dist(a + k * 2 * (FN + 1), b + k * 2 * (FN + 1), FN + 1);
        if (k < F_OUT / 2) before = fmax(before, d);
        else after = fmax(after, d);
    }
    cr_log_info("bdf (atol 1e-14 m) vs rodas4 (1e-12 m), paper-fast compression stopped at 0.1 s: %.2e m before the stop, "
                "%.2e m after", before, after);
    cr_assert_lt(before, 1e-8, "before the stop: %g m", before);
    cr_assert_lt(after, 1e-8, "after the stop: %g m", after);
}

Test(bdf, clamp_force_between_steps_against_a_tight_run)
{
    /* 40 outputs between steps at atol 1e-9 m against a run at 1e-13 m: the
     * interpolated clamp force must be as smooth as the reference */
    static double a[F_OUT * 2 * (FN + 1)], b[F_OUT * 2 * (FN + 1)];
    double fa[F_OUT], fb[F_OUT], fmax_N = 0, e = 0;
    long steps;
    fast_run("bdf", 1e-13, a, fa, NULL);
    fast_run("bdf", 1e-9, b, fb, &steps);
    for (int k = 0; k < F_OUT; k++) fmax_N = fmax(fmax_N, fa[k]);
    for (int k = 0; k < F_OUT; k++) e = fmax(e, fabs(fb[k] - fa[k]));
    cr_log_info("clamp force between steps: largest difference %.2e N of %.3e N (%ld steps for %d outputs)", e,
                fmax_N, steps, F_OUT);
    cr_assert_lt(e, 1e-3 * fmax_N, "clamp force off by %g N", e);
}

/* The Euler load and the energy decrease run for bdf beside rodas4 in
 * tests/test_integrate.c (one body, both methods). */
