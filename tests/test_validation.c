/* Validation of the discrete model against the continuum: the slowest
 * relaxation rate of the clamped-clamped beam, the growth rates of the
 * normal-mode theory under a constant load, and the Euler load. Rates come
 * from the linearised discrete system: the generalised eigenproblem
 * H v = -Gamma D v of the transverse coordinates about the straight,
 * uniformly compressed state. */
#include <criterion/criterion.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>
#include <math.h>
#include <stdlib.h>

#include "support_sim.h"
#include "physics/model.h"
#include "physics/protocol.h"
#include "physics/theory.h"

#define BETA1 4.730040745
#define P1 (BK_MODEL_HALF_BW + 1)

typedef struct rates {
    double sym, anti; /* largest Gamma (1/s) of each parity */
} rates;


static double euler_load(const bk_model *m) { return 4 * M_PI * M_PI * m->EI_Nm2 / (m->length_m * m->length_m); }

/* Largest growth rate of each parity at compressive load P (N). */
static rates linear_rates(size_t N, int clamp, double P_N)
{
    bk_model m = support_paper_model(N);
    double *r = malloc(2 * (N + 1) * sizeof *r);
    double strain = -P_N / m.EA_N;
    for (size_t n = 0; n <= N; n++) { r[2 * n] = (double)n * m.dl_m * (1 + strain); r[2 * n + 1] = 0; }
    bk_protocol_params pp = {.kind = BK_PROTO_LOAD, .clamp = clamp, .load_N = P_N};
    bk_err err;
    bk_protocol *p = bk_protocol_alloc(&m, &pp, r, &err);
    cr_assert(p, "%s", err.msg);
    const bk_ode *ode = bk_protocol_ode(p);
    size_t dim = ode->dim;
    double *q = malloc(dim * sizeof *q), *band = malloc(dim * P1 * sizeof *band);
    bk_protocol_state_init(p, q);
    ode->hessian(ode->ctx, 0.0, q, band, NULL);
    /* transverse coordinates: the odd entries among the free beads (x,y pairs) */
    size_t ny = (dim - 1) / 2;
    gsl_matrix *A = gsl_matrix_calloc(ny, ny), *V = gsl_matrix_alloc(ny, ny);
    for (size_t i = 0; i < ny; i++)
        for (size_t j = 0; j <= i; j++) {
            size_t gi = 2 * i + 1, gj = 2 * j + 1;
            if (gi - gj > BK_MODEL_HALF_BW) continue;
            double h = band[gj * P1 + (gi - gj)] / sqrt(ode->mass[gi] * ode->mass[gj]);
            gsl_matrix_set(A, i, j, h);
            gsl_matrix_set(A, j, i, h);
        }
    gsl_vector *eval = gsl_vector_alloc(ny);
    gsl_eigen_symmv_workspace *w = gsl_eigen_symmv_alloc(ny);
    gsl_eigen_symmv(A, eval, V, w);
    rates out = {-INFINITY, -INFINITY};
    for (size_t k = 0; k < ny; k++) {
        double sym = 0, anti = 0;
        for (size_t i = 0; i < ny; i++) {
            double a = gsl_matrix_get(V, i, k), b = gsl_matrix_get(V, ny - 1 - i, k);
            sym += (a + b) * (a + b);
            anti += (a - b) * (a - b);
        }
        double G = -gsl_vector_get(eval, k);
        if (sym > anti) out.sym = fmax(out.sym, G);
        else out.anti = fmax(out.anti, G);
    }
    gsl_eigen_symmv_free(w);
    gsl_vector_free(eval);
    gsl_matrix_free(A);
    gsl_matrix_free(V);
    free(q); free(band); free(r);
    bk_protocol_free(p);
    return out;
}

static double continuum_rate(double ratio, int parity)
{
    bk_model m = support_paper_model(150);
    double p = 4 * M_PI * M_PI * ratio, g;
    bk_theory_workspace *ws = bk_theory_workspace_alloc(64);
    bk_err err;
    cr_assert_eq(bk_theory_gammas(ws, p, parity, 1, &g, &err), 0, "%s", err.msg);
    bk_theory_workspace_free(ws);
    return g * m.EI_Nm2 / (m.drag_Pa_s * pow(m.length_m, 4));
}

static double order(double e1, double e2) { return log(fabs(e1) / fabs(e2)) / log(2.0); }

Test(validation, relaxation_rate_ghost_clamp_second_order)
{
    bk_model m = support_paper_model(150);
    double exact = -pow(BETA1, 4) * m.EI_Nm2 / (m.drag_Pa_s * pow(m.length_m, 4));
    double e[3];
    size_t Ns[3] = {75, 150, 300};
    for (int i = 0; i < 3; i++) e[i] = linear_rates(Ns[i], BK_CLAMP_GHOST, 0.0).sym / exact - 1;
    cr_log_info("relaxation rate rel. error, ghost: N=75 %.3e, 150 %.3e, 300 %.3e; orders %.2f %.2f",
                e[0], e[1], e[2], order(e[0], e[1]), order(e[1], e[2]));
    cr_assert_lt(fabs(e[1]), 2e-3, "error at N=150 is %g", e[1]);
    cr_assert_geq(order(e[0], e[1]), 1.8);
    cr_assert_geq(order(e[1], e[2]), 1.8);
}

Test(validation, relaxation_rate_paper_clamp_first_order)
{
    bk_model m = support_paper_model(150);
    double exact = -pow(BETA1, 4) * m.EI_Nm2 / (m.drag_Pa_s * pow(m.length_m, 4));
    double e150 = linear_rates(150, BK_CLAMP_PAPER, 0.0).sym / exact - 1;
    double e300 = linear_rates(300, BK_CLAMP_PAPER, 0.0).sym / exact - 1;
    cr_log_info("relaxation rate rel. error, paper clamp: N=150 %.3e, 300 %.3e, order %.2f", e150, e300,
                order(e150, e300));
    /* the documented weakness of the paper's scheme: a few percent, first order */
    cr_assert_gt(fabs(e150), 0.01);
    cr_assert_lt(order(e150, e300), 1.3);
    cr_assert_gt(order(e150, e300), 0.7);
}

static void check_growth(double ratio, int parity)
{
    bk_model m = support_paper_model(150);
    double P = ratio * euler_load(&m);
    double exact = continuum_rate(ratio, parity);
    size_t Ns[3] = {75, 150, 300};
    double e[3];
    for (int i = 0; i < 3; i++) {
        rates r = linear_rates(Ns[i], BK_CLAMP_GHOST, P);
        e[i] = (parity > 0 ? r.sym : r.anti) / exact - 1;
    }
    cr_log_info("P/Pc=%g parity %+d: Gamma %.6g 1/s, rel. err N=75 %.2e 150 %.2e 300 %.2e, orders %.2f %.2f",
                ratio, parity, exact, e[0], e[1], e[2], order(e[0], e[1]), order(e[1], e[2]));
    cr_assert_gt(exact, 0.0, "a growing mode is expected");
    cr_assert_lt(fabs(e[1]), 5e-3, "growth rate error at N=150: %g", e[1]);
    cr_assert_geq(order(e[0], e[1]), 1.8);
    cr_assert_geq(order(e[1], e[2]), 1.8);
}

Test(validation, growth_rate_2Pc_symmetric) { check_growth(2.0, +1); }
Test(validation, growth_rate_5Pc_symmetric) { check_growth(5.0, +1); }
Test(validation, growth_rate_5Pc_antisymmetric) { check_growth(5.0, -1); }
Test(validation, growth_rate_20Pc_symmetric) { check_growth(20.0, +1); }
Test(validation, growth_rate_20Pc_antisymmetric) { check_growth(20.0, -1); }

Test(validation, antisymmetric_still_decays_at_2Pc)
{
    bk_model m = support_paper_model(150);
    rates r = linear_rates(150, BK_CLAMP_GHOST, 2.0 * euler_load(&m));
    cr_assert_lt(r.anti, 0.0, "the first antisymmetric mode grows only above 2.05 P_c");
    cr_assert_gt(r.sym, 0.0);
}

Test(validation, discrete_euler_load)
{
    bk_model m = support_paper_model(150);
    double Pc = euler_load(&m), lo = 0.9, hi = 1.1;
    cr_assert_lt(linear_rates(150, BK_CLAMP_GHOST, lo * Pc).sym, 0.0);
    cr_assert_gt(linear_rates(150, BK_CLAMP_GHOST, hi * Pc).sym, 0.0);
    for (int it = 0; it < 30; it++) {
        double mid = 0.5 * (lo + hi);
        if (linear_rates(150, BK_CLAMP_GHOST, mid * Pc).sym > 0) hi = mid;
        else lo = mid;
    }
    cr_log_info("discrete Euler load at N=150: %.6f P_c", 0.5 * (lo + hi));
    cr_assert_lt(fabs(0.5 * (lo + hi) - 1.0), 1e-3);
}
