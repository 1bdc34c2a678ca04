/* test_theory: the normal-mode theory against truths that do not come from
 * src/physics/theory.c: the clamped-clamped beam's published roots, the
 * closed-form buckling loads and degeneracies, a finite-difference
 * eigenproblem (a second method), finite differences of the returned shapes,
 * the polyline inflection finder of src/physics/analysis.c, and the command
 * line (through BUCKLE_BIN). */
#include <criterion/criterion.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_sort_vector.h>

#include "physics/analysis.h"
#include "physics/theory.h"

static bk_theory_workspace *ws;

static void setup(void)
{
    ws = bk_theory_workspace_alloc(0);
    cr_assert_not_null(ws);
}

static void teardown(void)
{
    bk_theory_workspace_free(ws);
}

TestSuite(theory, .init = setup, .fini = teardown);

static double gamma1(double p, int parity)
{
    double g;
    bk_err e = {0};
    cr_assert_eq(bk_theory_gammas(ws, p, parity, 1, &g, &e), 0, "%s", e.msg);
    return g;
}

/* Bisection on p for gamma_1^sigma(p) = 0 (its own method, not theory.c's Brent). */
static double zero_crossing(int parity, double lo, double hi)
{
    double glo = gamma1(lo, parity);
    cr_assert(glo < 0 && gamma1(hi, parity) > 0, "no crossing in [%g, %g]", lo, hi);
    for (int i = 0; i < 200 && hi - lo > 1e-13 * hi; i++) {
        double mid = 0.5 * (lo + hi), g = gamma1(mid, parity);
        if ((g < 0) == (glo < 0)) lo = mid;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* At p = 0 the filament is the clamped-clamped Euler-Bernoulli beam:
 * gamma = -beta^4 with cos(beta) cosh(beta) = 1; published roots
 * (symmetric 4.730040745, 10.99560784; antisymmetric 7.853204624, 14.13716549). */
Test(theory, beam_roots_at_zero_load)
{
    const double sym[] = {4.730040745, 10.99560784}, anti[] = {7.853204624, 14.13716549};
    double g[2];
    bk_err e;
    cr_assert_eq(bk_theory_gammas(ws, 0.0, +1, 2, g, &e), 0, "%s", e.msg);
    for (int i = 0; i < 2; i++)
        cr_expect(fabs(pow(-g[i], 0.25) / sym[i] - 1) < 2e-10, "sym n=%d beta %.12g", i + 1, pow(-g[i], 0.25));
    cr_assert_eq(bk_theory_gammas(ws, 0.0, -1, 2, g, &e), 0, "%s", e.msg);
    for (int i = 0; i < 2; i++)
        cr_expect(fabs(pow(-g[i], 0.25) / anti[i] - 1) < 2e-10, "anti n=%d beta %.12g", i + 1, pow(-g[i], 0.25));
}

/* gamma_1^+ = 0 exactly at the Euler load of the clamped-clamped rod, p = 4 pi^2. */
Test(theory, symmetric_buckling_at_euler_load)
{
    double pc = zero_crossing(+1, 30.0, 50.0);
    cr_expect(fabs(pc / (4 * M_PI * M_PI) - 1) < 1e-10, "p = %.15g, 4 pi^2 = %.15g", pc, 4 * M_PI * M_PI);
}

/* gamma_1^- = 0 at p = k^2 with tan(k/2) = k/2 (shape A sin(kx) + Bx). The
 * root is found here by Newton on sin(h) - h cos(h), h = k/2 in (pi, 3pi/2),
 * and compared with the published k = 8.9868, P/Pc = 2.0457. */
Test(theory, antisymmetric_buckling_load)
{
    double h = 4.49;
    for (int i = 0; i < 50; i++) h -= (sin(h) - h * cos(h)) / (h * sin(h));
    double p_true = 4 * h * h;
    cr_assert(fabs(2 * h / 8.9868 - 1) < 1e-5, "tan root gives k = %.10g", 2 * h);
    double pa = zero_crossing(-1, 70.0, 90.0);
    cr_expect(fabs(pa / p_true - 1) < 1e-10, "p = %.15g, truth %.15g", pa, p_true);
    cr_expect(fabs(pa / BK_THEORY_P_CRIT / 2.0457 - 1) < 5e-5, "P/Pc = %.8g", pa / BK_THEORY_P_CRIT);
}

/* Where kappa_+ - kappa_- = 2 pi and kappa_- = l pi, both characteristic
 * equations hold: gamma_1^+ = gamma_1^- = l^2 (l+2)^2 pi^4 at
 * P/Pc = (l^2 + 2l + 2)/2 = 2.5, 5, 8.5. The fastest parity swaps there. */
Test(theory, degeneracies_and_fastest_parity)
{
    for (int l = 1; l <= 3; l++) {
        double p = M_PI * M_PI * (double)(l * l + (l + 2) * (l + 2));
        double truth = pow(M_PI, 4) * (double)(l * l * (l + 2) * (l + 2));
        double gs = gamma1(p, +1), ga = gamma1(p, -1);
        cr_expect(fabs(gs / truth - 1) < 1e-11 && fabs(ga / truth - 1) < 1e-11,
                  "l=%d: P/Pc %g sym %.15g anti %.15g truth %.15g", l, p / BK_THEORY_P_CRIT, gs, ga, truth);
    }
    cr_expect(fabs(M_PI * M_PI * 20 / BK_THEORY_P_CRIT - 5) < 1e-14);
    /* sym fastest on (2.05, 2.5), anti on (2.5, 5), sym on (5, 8.5) */
    const double ratio[] = {2.2, 3.0, 4.9, 5.1, 8.0};
    const int want[] = {+1, -1, -1, +1, +1};
    for (int i = 0; i < 5; i++) {
        int par;
        double gs, ga;
        bk_err e;
        cr_assert_eq(bk_theory_fastest(ws, ratio[i] * BK_THEORY_P_CRIT, &par, &gs, &ga, &e), 0, "%s", e.msg);
        cr_expect_eq(par, want[i], "P/Pc %g: fastest %+d (sym %g anti %g)", ratio[i], par, gs, ga);
    }
}

/* Vieta: kappa_+^2 + kappa_-^2 = p and kappa_+^2 kappa_-^2 = gamma, on both branches. */
Test(theory, kappas_satisfy_vieta)
{
    const double cases[][2] = {{100.0, 2000.0}, {100.0, -5e4}, {0.0, -500.0}, {40.0, 0.0}, {80.0, 1600.0}};
    for (int i = 0; i < 5; i++) {
        double p = cases[i][0], g = cases[i][1], kp, kr, ki;
        bk_err e;
        cr_assert_eq(bk_theory_kappas(p, g, &kp, &kr, &ki, &e), 0, "%s", e.msg);
        double km2 = kr * kr - ki * ki;
        cr_expect(kr == 0 || ki == 0);
        cr_expect(fabs(kp * kp + km2 - p) < 1e-12 * (1 + fabs(p) + fabs(km2)), "case %d sum", i);
        cr_expect(fabs(kp * kp * km2 - g) < 1e-12 * (1 + fabs(g) + p * p), "case %d product", i);
    }
    bk_err e;
    cr_expect_eq(bk_theory_kappas(10.0, 26.0, NULL, NULL, NULL, &e), -1);
    cr_expect(strstr(e.msg, "p^2/4") != NULL, "%s", e.msg);
}

/* A second method: the finite-difference eigenproblem D4 + p D2 with clamped
 * ends (ghost points mirrored), N = 200 and 400, Richardson-extrapolated.
 * Its six largest -eigenvalues must be the six largest gammas of both
 * parities merged: this also proves the scan missed no root. */
static void fd_spectrum(double p, size_t N, double *out, size_t count)
{
    double h = 1.0 / (double)(N + 1), h2 = h * h, h4 = h2 * h2;
    gsl_matrix *A = gsl_matrix_calloc(N, N);
    for (size_t i = 0; i < N; i++) {
        double ghost = (i == 0 || i == N - 1) ? 1.0 / h4 : 0.0; /* Psi_{-1} = Psi_1 */
        gsl_matrix_set(A, i, i, 6.0 / h4 - 2.0 * p / h2 + ghost);
        if (i + 1 < N) {
            gsl_matrix_set(A, i, i + 1, -4.0 / h4 + p / h2);
            gsl_matrix_set(A, i + 1, i, -4.0 / h4 + p / h2);
        }
        if (i + 2 < N) {
            gsl_matrix_set(A, i, i + 2, 1.0 / h4);
            gsl_matrix_set(A, i + 2, i, 1.0 / h4);
        }
    }
    gsl_vector *ev = gsl_vector_alloc(N);
    gsl_eigen_symm_workspace *w = gsl_eigen_symm_alloc(N);
    gsl_eigen_symm(A, ev, w);
    gsl_sort_vector(ev);
    for (size_t i = 0; i < count; i++) out[i] = -gsl_vector_get(ev, i);
    gsl_eigen_symm_free(w);
    gsl_vector_free(ev);
    gsl_matrix_free(A);
}

static int desc(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x < y) - (x > y);
}

Test(theory, spectrum_matches_finite_differences)
{
    const double ratios[] = {0.0, 2.0, 7.0, 20.0};
    for (int r = 0; r < 4; r++) {
        double p = ratios[r] * BK_THEORY_P_CRIT, all[12], f1[6], f2[6];
        bk_err e;
        cr_assert_eq(bk_theory_gammas(ws, p, +1, 6, all, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_theory_gammas(ws, p, -1, 6, all + 6, &e), 0, "%s", e.msg);
        for (int i = 0; i < 5; i++) cr_expect(all[i] > all[i + 1] && all[6 + i] > all[7 + i], "descending");
        qsort(all, 12, sizeof all[0], desc);
        fd_spectrum(p, 200, f1, 6);
        fd_spectrum(p, 400, f2, 6);
        for (int i = 0; i < 6; i++) {
            double rich = (4.0 * f2[i] - f1[i]) / 3.0;
            double scale = fmax(fabs(all[i]), p * p / 4.0 + 1.0);
            cr_expect(fabs(rich - all[i]) < 2e-5 * scale, "P/Pc %g mode %d: exact %.10g fd %.10g", ratios[r],
                      i, all[i], rich);
        }
    }
}

/* The returned shape: ODE residual and boundary conditions by finite
 * differences of Psi alone, the analytic derivatives against the same finite
 * differences, and the normalisation by Simpson's rule. */
static double fd_d4(const bk_theory_mode *m, double s, double h)
{
    static const double c[7] = {-1.0 / 6, 2.0, -13.0 / 2, 28.0 / 3, -13.0 / 2, 2.0, -1.0 / 6};
    double sum = 0;
    for (int j = 0; j < 7; j++) sum += c[j] * bk_theory_mode_eval(m, s + (j - 3) * h, 0);
    return sum / (h * h * h * h);
}

static double fd_d2(const bk_theory_mode *m, double s, double h)
{
    static const double c[5] = {-1.0 / 12, 4.0 / 3, -5.0 / 2, 4.0 / 3, -1.0 / 12};
    double sum = 0;
    for (int j = 0; j < 5; j++) sum += c[j] * bk_theory_mode_eval(m, s + (j - 2) * h, 0);
    return sum / (h * h);
}

/* one-sided fourth-order first derivative, dir = +1 forward, -1 backward */
static double fd_d1_end(const bk_theory_mode *m, double s, double h, int dir)
{
    static const double c[5] = {-25.0 / 12, 4.0, -3.0, 4.0 / 3, -1.0 / 4};
    double sum = 0;
    for (int j = 0; j < 5; j++) sum += c[j] * bk_theory_mode_eval(m, s + dir * j * h, 0);
    return dir * sum / h;
}

Test(theory, mode_shape_solves_ode_and_clamps)
{
    const double ratios[] = {0.0, 1.0, 2.0, 5.0, 20.0};
    for (int r = 0; r < 5; r++)
        for (int par = 1; par >= -1; par -= 2)
            for (unsigned n = 1; n <= 3; n++) {
                double p = ratios[r] * BK_THEORY_P_CRIT;
                bk_theory_mode m;
                bk_err e;
                cr_assert_eq(bk_theory_mode_solve(ws, p, par, n, &m, &e), 0, "%s", e.msg);
                double k = m.kappa_plus, h = 0.02 / k, scale4 = pow(k, 4), worst = 0, worstd = 0;
                for (double s = 0.05; s < 0.951; s += 0.05) {
                    double d4 = fd_d4(&m, s, h), d2 = fd_d2(&m, s, h), d0 = bk_theory_mode_eval(&m, s, 0);
                    worst = fmax(worst, fabs(d4 + p * d2 + m.gamma * d0) / scale4);
                    worstd = fmax(worstd, fabs(bk_theory_mode_eval(&m, s, 4) - d4) / scale4);
                    worstd = fmax(worstd, fabs(bk_theory_mode_eval(&m, s, 2) - d2) / (k * k));
                }
                cr_expect(worst < 1e-5, "P/Pc %g par %+d n %u: ODE residual %g", ratios[r], par, n, worst);
                cr_expect(worstd < 1e-5, "P/Pc %g par %+d n %u: derivative mismatch %g", ratios[r], par, n, worstd);
                double hb = 1e-3 / k;
                double bc[4] = {bk_theory_mode_eval(&m, 0, 0), bk_theory_mode_eval(&m, 1, 0),
                                fd_d1_end(&m, 0, hb, +1) / k, fd_d1_end(&m, 1, hb, -1) / k};
                for (int j = 0; j < 4; j++)
                    cr_expect(fabs(bc[j]) < 1e-8, "P/Pc %g par %+d n %u: BC %d residual %g", ratios[r], par, n, j, bc[j]);
                size_t N = 4000;
                double sum = 0;
                for (size_t i = 0; i <= N; i++) {
                    double v = bk_theory_mode_eval(&m, (double)i / (double)N, 0);
                    sum += v * v * ((i == 0 || i == N) ? 1 : (i % 2 ? 4 : 2));
                }
                cr_expect(fabs(sum / (3.0 * (double)N) - 1) < 1e-9, "norm %.12g", sum / (3.0 * (double)N));
                /* parity about the middle */
                double asym = bk_theory_mode_eval(&m, 0.3, 0) - par * bk_theory_mode_eval(&m, 0.7, 0);
                cr_expect(fabs(asym) < 1e-12, "parity defect %g", asym);
                cr_expect(fabs(m.gamma - k * k * (p - k * k)) < 1e-9 * (fabs(m.gamma) + p * p));
            }
}

/* Closed forms for kappa_eff at gamma = 0, where the shapes are
 * 1 - cos(2 pi s) (inflections at 1/4 and 3/4: kappa_eff L = 2 pi) and
 * A sin(k x) + B x (Psi'' ~ sin(k x): zeros pi/k apart, kappa_eff L = k). */
Test(theory, kappa_eff_closed_forms_at_threshold)
{
    bk_theory_mode m;
    bk_kappa kk;
    bk_err e;
    cr_assert_eq(bk_theory_mode_solve(ws, BK_THEORY_P_CRIT, +1, 1, &m, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_theory_mode_kappa(ws, &m, &kk, &e), 0, "%s", e.msg);
    cr_expect_eq(kk.n_inflect, 2);
    cr_expect(fabs(kk.kappaL - 2 * M_PI) < 1e-8, "kappa_eff L %.12g", kk.kappaL);
    double pos[4];
    cr_assert_eq(bk_theory_mode_inflections(ws, &m, pos, 4), 2);
    cr_expect(fabs(pos[0] - 0.25) < 1e-9 && fabs(pos[1] - 0.75) < 1e-9, "%g %g", pos[0], pos[1]);

    double h = 4.49;
    for (int i = 0; i < 50; i++) h -= (sin(h) - h * cos(h)) / (h * sin(h));
    cr_assert_eq(bk_theory_mode_solve(ws, 4 * h * h, -1, 1, &m, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_theory_mode_kappa(ws, &m, &kk, &e), 0, "%s", e.msg);
    cr_expect_eq(kk.n_inflect, 3);
    cr_expect(fabs(kk.kappaL - 2 * h) < 1e-6, "kappa_eff L %.12g, k %.12g", kk.kappaL, 2 * h);
    cr_expect(fabs(kk.kappaL_sd) < 1e-6);
}

/* The same criterion applied by src/physics/analysis.c to the mode drawn as
 * a polyline (turning-angle sign changes, linear interpolation) must agree
 * with the zeros of Psi'' found here. */
Test(theory, kappa_eff_matches_polyline_inflections)
{
    const double ratios[] = {0.5, 2.0, 5.0, 12.0, 20.0};
    size_t n = 4001;
    double *r = malloc(2 * n * sizeof *r), *work = malloc(n * sizeof *work);
    for (int i = 0; i < 5; i++)
        for (int par = 1; par >= -1; par -= 2) {
            bk_theory_mode m;
            bk_kappa mine;
            bk_err e;
            cr_assert_eq(bk_theory_mode_solve(ws, ratios[i] * BK_THEORY_P_CRIT, par, 1, &m, &e), 0, "%s", e.msg);
            cr_assert_eq(bk_theory_mode_kappa(ws, &m, &mine, &e), 0, "%s", e.msg);
            for (size_t j = 0; j < n; j++) {
                double s = (double)j / (double)(n - 1);
                r[2 * j] = s;
                r[2 * j + 1] = 1e-4 * bk_theory_mode_eval(&m, s, 0);
            }
            bk_kappa poly = bk_kappa_of_curve(r, n, 1, n - 2, BK_MEASURE_X, 1.0, work);
            cr_expect_eq(poly.n_inflect, mine.n_inflect, "P/Pc %g par %+d: %zu vs %zu", ratios[i], par,
                         poly.n_inflect, mine.n_inflect);
            cr_expect(fabs(poly.kappaL / mine.kappaL - 1) < 1e-4, "P/Pc %g par %+d: %.8g vs %.8g", ratios[i], par,
                      poly.kappaL, mine.kappaL);
            cr_expect(fabs(poly.kappaL_sd - mine.kappaL_sd) < 1e-3 * (1 + mine.kappaL_sd));
        }
    free(r);
    free(work);
}

/* The paper's eps = 0 form is exact at the degeneracies and, as eps_1 shrinks,
 * approaches the exact gamma at large load. */
static double eps_of(double p, double g)
{
    return (sqrt(p * p / 4 - g) - M_PI * sqrt(2 * p - 4 * M_PI * M_PI)) / sqrt(2 * p);
}

Test(theory, paper_approximation_converges)
{
    double p5 = 5 * BK_THEORY_P_CRIT;
    cr_expect(fabs(bk_theory_gamma_approx(p5, 1) / (64 * pow(M_PI, 4)) - 1) < 1e-13);
    cr_expect(isnan(bk_theory_gamma_approx(10.0, 1)));
    double band_lo = 0, band_hi = 0, rel_hi = 0;
    for (double r = 20; r <= 40; r += 0.25) {
        double p = r * BK_THEORY_P_CRIT;
        for (int par = 1; par >= -1; par -= 2) band_lo = fmax(band_lo, fabs(eps_of(p, gamma1(p, par))));
    }
    for (double r = 150; r <= 170; r += 0.25) {
        double p = r * BK_THEORY_P_CRIT;
        for (int par = 1; par >= -1; par -= 2) {
            double g = gamma1(p, par);
            band_hi = fmax(band_hi, fabs(eps_of(p, g)));
            rel_hi = fmax(rel_hi, fabs(bk_theory_gamma_approx(p, 1) / g - 1));
        }
    }
    cr_expect(band_hi < 0.6 * band_lo, "max |eps|: %g at P/Pc 20-40, %g at 150-170", band_lo, band_hi);
    cr_expect(band_hi < 0.1, "eps %g is not small", band_hi);
    cr_expect(rel_hi < 1e-3, "relative error %g at P/Pc 150-170", rel_hi);
}

Test(theory, unit_conversions)
{
    /* the paper's strip: E = 2.5 GPa, 4 mm x 100 um, L = 0.29 m, c = 9.1 N s/m^2 */
    double EI = 2.5e9 * 4e-3 * pow(100e-6, 3) / 12.0, L = 0.29, c = 9.1;
    double Pc = 4 * M_PI * M_PI * EI / (L * L);
    cr_expect(fabs(bk_theory_p_from_load(Pc, EI, L) / BK_THEORY_P_CRIT - 1) < 1e-14);
    cr_expect(fabs(bk_theory_load_from_p(BK_THEORY_P_CRIT, EI, L) / Pc - 1) < 1e-14);
    /* Gamma = gamma EI / (c L^4): EI = 2, c = 4, L = 0.5 gives Gamma = 8 gamma */
    cr_expect(fabs(bk_theory_rate_from_gamma(3.0, 2.0, 4.0, 0.5) - 24.0) < 1e-12);
    cr_expect(fabs(bk_theory_gamma_from_rate(24.0, 2.0, 4.0, 0.5) - 3.0) < 1e-12);
    (void)c;
}

Test(theory, sampling_and_errors)
{
    bk_theory_mode m;
    bk_err e;
    cr_assert_eq(bk_theory_mode_solve(ws, 3 * BK_THEORY_P_CRIT, -1, 2, &m, &e), 0, "%s", e.msg);
    double s[3] = {0.0, 0.1, 0.29}, psi[3];
    cr_assert_eq(bk_theory_mode_sample(&m, s, 3, 0.29, psi, &e), 0, "%s", e.msg);
    cr_expect(fabs(psi[1] - bk_theory_mode_eval(&m, 0.1 / 0.29, 0)) < 1e-15);
    cr_expect(fabs(psi[0]) < 1e-12 && fabs(psi[2]) < 1e-12);
    s[1] = 0.3;
    cr_expect_eq(bk_theory_mode_sample(&m, s, 3, 0.29, psi, &e), -1);
    cr_expect(strstr(e.msg, "outside") != NULL, "%s", e.msg);
    double g;
    cr_expect_eq(bk_theory_gammas(ws, -1.0, 1, 1, &g, &e), -1);
    cr_expect_eq(bk_theory_gammas(ws, 10.0, 0, 1, &g, &e), -1);
    cr_expect(strstr(e.msg, "parity") != NULL, "%s", e.msg);
    cr_expect_eq(bk_theory_mode_solve(ws, 10.0, 1, 0, &m, &e), -1);
    cr_expect_eq(bk_theory_gammas(ws, NAN, 1, 1, &g, &e), -1);
    /* sign convention: Psi''(0) > 0 */
    cr_assert_eq(bk_theory_mode_solve(ws, 7.0, 1, 1, &m, &e), 0, "%s", e.msg);
    cr_expect(bk_theory_mode_eval(&m, 0.0, 2) > 0);
}

/* ---- command line ------------------------------------------------------ */

/* Runs "$BUCKLE_BIN args", captures stdout into out, returns the exit status. */
static int run_cli(const char *args, char *out, size_t cap)
{
    const char *bin = getenv("BUCKLE_BIN");
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "'%s' %s 2>/dev/null", bin, args);
    FILE *f = popen(cmd, "r");
    cr_assert_not_null(f);
    size_t n = fread(out, 1, cap - 1, f);
    out[n] = 0;
    int st = pclose(f);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void require_cli(void)
{
    if (!getenv("BUCKLE_BIN")) cr_skip_test("BUCKLE_BIN is not set");
    static char buf[8192];
    if (run_cli("theory --help", buf, sizeof buf) != 0 || !strstr(buf, "--ratio"))
        cr_skip_test("the binary does not dispatch `theory` yet");
}

static int column_of(const char *header, const char *name)
{
    char h[2048];
    snprintf(h, sizeof h, "%.2047s", header);
    int col = 0;
    for (char *tok = strtok(h, ",\n"); tok; tok = strtok(NULL, ",\n"), col++)
        if (strcmp(tok, name) == 0) return col;
    return -1;
}

static double field(const char *line, int col)
{
    const char *p = line;
    for (int i = 0; i < col && p; i++) {
        p = strchr(p, ',');
        if (p) p++;
    }
    return p ? strtod(p, NULL) : NAN;
}

Test(theory, cli_csv_at_degeneracy)
{
    require_cli();
    static char out[65536];
    cr_assert_eq(run_cli("theory --ratio 5 --modes 1", out, sizeof out), 0);
    char *l1 = strchr(out, '\n');
    cr_assert_not_null(l1);
    *l1++ = 0;
    int cg = column_of(out, "gamma"), cp = column_of(out, "parity"), cf = column_of(out, "fastest");
    int cr = column_of(out, "Gamma_1_per_s");
    cr_assert(cg >= 0 && cp >= 0 && cf >= 0 && cr >= 0, "header: %s", out);
    char *l2 = strchr(l1, '\n');
    cr_assert_not_null(l2);
    *l2++ = 0;
    double truth = 64 * pow(M_PI, 4);
    cr_expect(fabs(field(l1, cg) / truth - 1) < 1e-9 && fabs(field(l2, cg) / truth - 1) < 1e-9, "%s | %s", l1, l2);
    cr_expect(field(l1, cp) * field(l2, cp) == -1.0);
    /* Gamma [1/s] = gamma EI/(c L^4) with the paper's strip */
    double EI = 2.5e9 * 4e-3 * pow(100e-6, 3) / 12.0;
    cr_expect(fabs(field(l1, cr) / (truth * EI / (9.1 * pow(0.29, 4))) - 1) < 1e-8, "%s", l1);
}

Test(theory, cli_rejects_bad_arguments)
{
    require_cli();
    static char out[4096];
    cr_expect_eq(run_cli("theory --ratio banana", out, sizeof out), 2);
    cr_expect_eq(run_cli("theory --p 1 --ratio 2", out, sizeof out), 2);
    cr_expect_eq(run_cli("theory --modes 0", out, sizeof out), 2);
    cr_expect_eq(run_cli("theory --EI -1", out, sizeof out), 2);
    cr_expect_eq(run_cli("theory --ratio-range 1:0:0.5", out, sizeof out), 2);
    cr_expect_eq(run_cli("theory --frobnicate", out, sizeof out), 2);
}

Test(theory, cli_writes_file_atomically)
{
    require_cli();
    char dir[] = "/tmp/bk_test_theory_XXXXXX", path[128], tmp[140];
    cr_assert_not_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/t.csv", dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    char args[256];
    snprintf(args, sizeof args, "theory --ratio-range 1:3:0.5 --modes 2 -o '%s'", path);
    static char out[4096];
    cr_assert_eq(run_cli(args, out, sizeof out), 0);
    cr_expect_eq(access(tmp, F_OK), -1, "temporary file left behind");
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f);
    int lines = 0;
    char line[4096];
    while (fgets(line, sizeof line, f)) lines++;
    fclose(f);
    cr_expect_eq(lines, 1 + 5 * 2 * 2, "5 loads x 2 parities x 2 modes + header, got %d lines", lines);
    remove(path);
    rmdir(dir);
}
