/* Tests of the model: analytic gradient and Hessian against central finite
 * differences on random non-straight shapes, for both clamp schemes. */
#include <criterion/criterion.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_randist.h>
#include <math.h>
#include <stdlib.h>

#include "physics/model.h"

#define P1 (BK_MODEL_HALF_BW + 1)

static void random_shape(const bk_model *m, unsigned long seed, double *r)
{
    gsl_rng *rng = gsl_rng_alloc(gsl_rng_mt19937);
    gsl_rng_set(rng, seed);
    double psi = 0.0;
    r[0] = r[1] = 0.0;
    for (size_t n = 0; n < m->n_seg; n++) {
        psi += gsl_ran_gaussian(rng, 0.4);                 /* strongly bent */
        double len = m->dl_m * (1.0 + gsl_ran_gaussian(rng, 0.05)); /* strained */
        r[2 * n + 2] = r[2 * n] + len * cos(psi);
        r[2 * n + 3] = r[2 * n + 1] + len * sin(psi);
    }
    gsl_rng_free(rng);
}

static double energy(const bk_model *m, const double *r)
{
    double ve, vb;
    bk_model_energy(m, r, &ve, &vb);
    return ve + vb;
}

static double band_get(const double *band, size_t nc, size_t i, size_t j)
{
    if (i < j) { size_t t = i; i = j; j = t; }
    if (i - j > BK_MODEL_HALF_BW || i >= nc) return 0.0;
    return band[j * P1 + (i - j)];
}

static void check_derivatives(int clamp_terms, unsigned long seed)
{
    bk_model m;
    bk_model_init(&m, 12, 0.29, 4e-3, 100e-6, 2.5e9, 9.1);
    /* make stretching and bending comparable so both are tested */
    m.EA_N = 1e-3;
    m.clamp_terms = clamp_terms;
    m.t0[0] = cos(0.2); m.t0[1] = sin(0.2);
    m.tN[0] = -cos(0.1); m.tN[1] = sin(0.1);
    size_t nc = 2 * (m.n_seg + 1);
    double *r = malloc(nc * sizeof *r), *g = malloc(nc * sizeof *g), *g2 = malloc(nc * sizeof *g2);
    double *gp = malloc(nc * sizeof *gp), *gm = malloc(nc * sizeof *gm);
    double *band = malloc(nc * P1 * sizeof *band);
    random_shape(&m, seed, r);
    bk_model_hessian(&m, r, g, band);
    bk_model_gradient(&m, r, g2);
    double gscale = 0.0, hscale = 0.0;
    for (size_t i = 0; i < nc; i++) gscale = fmax(gscale, fabs(g[i]));
    for (size_t i = 0; i < nc * P1; i++) hscale = fmax(hscale, fabs(band[i]));
    double worst_g = 0.0, worst_h = 0.0;
    for (size_t i = 0; i < nc; i++) {
        cr_assert_float_eq(g[i], g2[i], 1e-15 * gscale, "gradient and hessian() disagree");
        double h = 1e-6 * m.dl_m, keep = r[i];
        r[i] = keep + h;
        double ep = energy(&m, r);
        bk_model_gradient(&m, r, gp);
        r[i] = keep - h;
        double em = energy(&m, r);
        bk_model_gradient(&m, r, gm);
        r[i] = keep;
        double fd = (ep - em) / (2 * h);
        worst_g = fmax(worst_g, fabs(fd - g[i]) / gscale);
        for (size_t j = 0; j < nc; j++) {
            double fdh = (gp[j] - gm[j]) / (2 * h);
            worst_h = fmax(worst_h, fabs(fdh - band_get(band, nc, i, j)) / hscale);
        }
    }
    cr_assert_lt(worst_g, 1e-6, "gradient vs finite differences: relative error %g", worst_g);
    cr_assert_lt(worst_h, 1e-6, "Hessian vs finite differences: relative error %g", worst_h);
    free(r); free(g); free(g2); free(gp); free(gm); free(band);
}

Test(model, gradient_hessian_fd_paper) { for (unsigned long s = 1; s <= 3; s++) check_derivatives(0, s); }
Test(model, gradient_hessian_fd_ghost) { for (unsigned long s = 1; s <= 3; s++) check_derivatives(1, s); }

Test(model, straight_unstrained_has_zero_energy_and_tension)
{
    bk_model m;
    bk_model_init(&m, 10, 0.29, 4e-3, 100e-6, 2.5e9, 9.1);
    double r[22], T[10];
    for (size_t n = 0; n <= 10; n++) { r[2 * n] = (double)n * m.dl_m; r[2 * n + 1] = 0.0; }
    double ve, vb;
    bk_model_energy(&m, r, &ve, &vb);
    cr_assert_float_eq(ve, 0.0, 1e-16); /* rounding of n*dl only */
    cr_assert_float_eq(vb, 0.0, 1e-16);
    /* uniform strain eps: T = EA eps on every segment, V_E = EA L eps^2 / 2 */
    double eps = -1e-4;
    for (size_t n = 0; n <= 10; n++) r[2 * n] *= 1.0 + eps;
    bk_model_tension(&m, r, T);
    bk_model_energy(&m, r, &ve, NULL);
    for (size_t k = 0; k < 10; k++) cr_assert_float_eq(T[k], m.EA_N * eps, 1e-9 * m.EA_N * fabs(eps));
    cr_assert_float_eq(ve, 0.5 * m.EA_N * m.length_m * eps * eps, 1e-9 * ve);
}

Test(model, bending_energy_of_circular_arc)
{
    /* A circular arc of curvature C: V_B -> EI C^2 L / 2 as N grows; the
     * discrete sum is (N-1) EI/dl (1 - cos(C dl)) exactly. */
    bk_model m;
    size_t N = 400;
    bk_model_init(&m, N, 0.29, 4e-3, 100e-6, 2.5e9, 9.1);
    m.clamp_terms = 0;
    double C = 5.0, *r = malloc(2 * (N + 1) * sizeof *r);
    for (size_t n = 0; n <= N; n++) {
        /* chord dl between beads: arc step 2 asin(C dl/2)/C */
        double phi = (double)n * 2.0 * asin(C * m.dl_m / 2.0);
        r[2 * n] = sin(phi) / C;
        r[2 * n + 1] = (1 - cos(phi)) / C;
    }
    double vb;
    bk_model_energy(&m, r, NULL, &vb);
    double theta = 2.0 * asin(C * m.dl_m / 2.0);
    double exact = (double)(N - 1) * m.EI_Nm2 / m.dl_m * (1 - cos(theta));
    cr_assert_float_eq(vb, exact, 1e-10 * exact);
    double cont = 0.5 * m.EI_Nm2 * C * C * m.length_m;
    cr_assert_float_eq(vb, cont, 5e-3 * cont, "discrete %g vs continuum %g", vb, cont);
    free(r);
}
