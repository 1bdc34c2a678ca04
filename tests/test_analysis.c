/* Tests of the inflection-point criterion on curves with known inflections. */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>

#include "physics/analysis.h"

/* y = A sin(k pi x/L) sampled at n points: inflections at x = jL/k, j = 1..k-1
 * (the ends are excluded), so kappa L = k pi exactly. */
static bk_kappa sine_kappa(int k, size_t n, double A, bk_measure meas, double *pos_first)
{
    double L = 0.29, *r = malloc(2 * n * sizeof *r), *pos = malloc(n * sizeof *pos);
    for (size_t i = 0; i < n; i++) {
        double x = L * (double)i / (double)(n - 1);
        r[2 * i] = x;
        r[2 * i + 1] = A * sin(k * M_PI * x / L);
    }
    bk_kappa kap = bk_kappa_of_curve(r, n, 1, n - 2, meas, L, pos);
    if (pos_first) *pos_first = pos[0];
    free(r);
    free(pos);
    return kap;
}

Test(analysis, sines_give_k_pi)
{
    for (int k = 3; k <= 12; k++) {
        bk_kappa kap = sine_kappa(k, 1001, 1e-3, BK_MEASURE_X, NULL);
        cr_assert_eq(kap.n_inflect, (size_t)(k - 1), "k=%d: %zu inflection points", k, kap.n_inflect);
        cr_assert_float_eq(kap.kappaL, k * M_PI, 1e-6 * k * M_PI, "k=%d: kappaL %.9g", k, kap.kappaL);
        cr_assert_lt(kap.kappaL_se, 1e-6 * k * M_PI, "k=%d: SE %g should be ~0", k, kap.kappaL_se);
    }
}

Test(analysis, arc_length_measure_of_large_sine)
{
    /* Along the arc, every half-wave of a sine has the same length, so the
     * spacing is uniform and SE ~ 0; it is larger than L/k along x. */
    bk_kappa kx = sine_kappa(6, 4001, 0.02, BK_MEASURE_X, NULL);
    bk_kappa ks = sine_kappa(6, 4001, 0.02, BK_MEASURE_ARC, NULL);
    cr_assert_float_eq(kx.kappaL, 6 * M_PI, 1e-5 * 6 * M_PI);
    cr_assert_lt(ks.kappaL, kx.kappaL);
    cr_assert_lt(ks.kappaL_se, 1e-4 * ks.kappaL);
}

Test(analysis, inflection_located_by_interpolation)
{
    double x0;
    sine_kappa(4, 37, 1e-3, BK_MEASURE_X, &x0);
    cr_assert_float_eq(x0, 0.29 / 4, 1e-3 * 0.29, "first inflection at %g", x0);
}

Test(analysis, spread_of_spacings)
{
    /* positions 0, 1, 3 (m): spacings 1 and 2, mean 1.5: kappa L = pi L/1.5,
     * SD propagated from sd(h) = 0.7071: kappaL * 0.7071/1.5, SE = SD/sqrt(2) */
    double pos[3] = {0, 1, 3};
    bk_kappa k = bk_kappa_from_positions(pos, 3, 2.0);
    cr_assert_float_eq(k.kappaL, M_PI * 2.0 / 1.5, 1e-12);
    cr_assert_float_eq(k.kappaL_sd, k.kappaL * sqrt(0.5) / 1.5, 1e-12);
    cr_assert_float_eq(k.kappaL_se, k.kappaL_sd / sqrt(2.0), 1e-12);
    bk_kappa one = bk_kappa_from_positions(pos, 1, 2.0);
    cr_assert(isnan(one.kappaL), "one inflection point gives no wavelength");
}
