/* theory: normal modes of the clamped-clamped filament under constant load
 * (include/physics/theory.h): characteristic equations, their roots, mode
 * shapes, inflection points and the effective wavenumber of each mode.
 *
 * Why the search runs in k = kappa_+ L rather than in gamma: with
 * m = (kappa_- L)^2 = p - k^2, gamma = k^2 (p - k^2) decreases monotonically
 * for k > sqrt(p/2), so ascending k is descending gamma, and the roots are
 * spread fairly evenly in k (about pi apart near the top, 2 pi per parity far
 * down; near gamma = 0 see scan_step()) whereas in gamma they crowd
 * together. The growing (m > 0) and decaying
 * (m < 0) branches are one formula in m, because cos(sqrt(m)/2) and
 * sin(sqrt(m)/2)/sqrt(m) are entire functions of m; for m < 0 they become
 * cosh and sinh, which are divided by cosh(q/2) > 0 so nothing overflows and
 * the sign (all a bracketing solver needs) is kept.
 *
 * Characteristic functions, origin at the middle, trivial roots removed:
 *   symmetric:      k sin(k/2) C(m) - (m/2) S(m) cos(k/2)
 *   antisymmetric:  sin(k/2) C(m) - (k/2) cos(k/2) S(m)
 * with C(m) = cos(r/2), S(m) = sin(r/2)/(r/2), r = sqrt(m). These are the
 * paper's kappa_+ tan(kappa_+/2) = kappa_- tan(kappa_-/2) and
 * kappa_- tan(kappa_+/2) = kappa_+ tan(kappa_-/2) multiplied by the cosines
 * (so no poles), the antisymmetric one divided by kappa_- (so kappa_- = 0 is
 * no longer a root). The remaining trivial root kappa_+ = kappa_- is the
 * left end k = sqrt(p/2) of the search interval; both functions are positive
 * just to its right (their slope there is (k + sin k)/2 and (k - sin k)/2). */
#include "physics/theory.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <gsl/gsl_roots.h>

#define GL_POINTS 16           /* Gauss-Legendre nodes per panel for the norm */
#define SCAN_DK 0.02           /* scan step in kappa_+ L or |kappa_-| L, see scan_step() */
#define SCAN_START 1e-3        /* offset from the trivial root k = sqrt(p/2) */
#define BRENT_MAX_ITER 200
#define DEFAULT_INFLECT_CAP 4096

struct bk_theory_workspace {
    gsl_root_fsolver *solver;
    gsl_integration_glfixed_table *gl;
    double *pos;    /* inflection positions, units of L */
    size_t cap;
};

bk_theory_workspace *bk_theory_workspace_alloc(size_t max_inflect)
{
    bk_theory_workspace *ws = calloc(1, sizeof *ws);
    if (!ws) return NULL;
    ws->cap = max_inflect ? max_inflect : DEFAULT_INFLECT_CAP;
    ws->solver = gsl_root_fsolver_alloc(gsl_root_fsolver_brent);
    ws->gl = gsl_integration_glfixed_table_alloc(GL_POINTS);
    ws->pos = malloc(ws->cap * sizeof *ws->pos);
    if (!ws->solver || !ws->gl || !ws->pos) {
        bk_theory_workspace_free(ws);
        return NULL;
    }
    return ws;
}

void bk_theory_workspace_free(bk_theory_workspace *ws)
{
    if (!ws) return;
    if (ws->solver) gsl_root_fsolver_free(ws->solver);
    if (ws->gl) gsl_integration_glfixed_table_free(ws->gl);
    free(ws->pos);
    free(ws);
}

/* Upper end of the root search for count roots (see find_kplus). */
static double kplus_bound(double p, size_t count)
{
    return sqrt(0.5 * p) + SCAN_START + 2.0 * M_PI * ((double)count + 3.0) + 10.0;
}

size_t bk_theory_inflect_cap(double p_max, size_t n_max)
{
    return (size_t)ceil(2.0 * kplus_bound(p_max, n_max) / M_PI) + 16;
}

/* ---- units ---------------------------------------------------------- */

double bk_theory_p_from_load(double load_N, double EI_Nm2, double length_m)
{
    return length_m * length_m * load_N / EI_Nm2;
}

double bk_theory_load_from_p(double p, double EI_Nm2, double length_m)
{
    return p * EI_Nm2 / (length_m * length_m);
}

double bk_theory_rate_from_gamma(double gamma, double EI_Nm2, double drag_Pa_s, double length_m)
{
    double L2 = length_m * length_m;
    return gamma * EI_Nm2 / (drag_Pa_s * L2 * L2);
}

double bk_theory_gamma_from_rate(double rate_per_s, double EI_Nm2, double drag_Pa_s, double length_m)
{
    double L2 = length_m * length_m;
    return rate_per_s * drag_Pa_s * L2 * L2 / EI_Nm2;
}

/* ---- wavenumbers ----------------------------------------------------- */

int bk_theory_kappas(double p, double gamma, double *kplus, double *kminus_re,
                     double *kminus_im, bk_err *err)
{
    if (!isfinite(p) || !isfinite(gamma) || p < 0)
        return bk_err_set(err, "theory: need finite p >= 0 and gamma, got p = %g, gamma = %g", p, gamma);
    double disc = p * p - 4.0 * gamma;
    if (disc < 0)
        return bk_err_set(err, "theory: gamma = %g exceeds p^2/4 = %g: kappa_+- are complex", gamma,
                          p * p / 4.0);
    double root = sqrt(disc);
    double kp2 = 0.5 * (p + root);
    /* kappa_-^2 = gamma / kappa_+^2 avoids the cancellation in p - root */
    double km2 = kp2 > 0 ? gamma / kp2 : 0.0;
    if (kplus) *kplus = sqrt(kp2);
    if (kminus_re) *kminus_re = km2 > 0 ? sqrt(km2) : 0.0;
    if (kminus_im) *kminus_im = km2 < 0 ? sqrt(-km2) : 0.0;
    return 0;
}

double bk_theory_gamma_approx(double p, unsigned n)
{
    double npi = (double)n * M_PI;
    double inner = 2.0 * p - 4.0 * npi * npi;
    if (n == 0 || inner < 0) return NAN;
    return p * p / 4.0 - npi * npi * inner;
}

/* ---- characteristic functions --------------------------------------- */

/* C(m) and S(m) at x = 1/2 (see the top of the file), divided by
 * cosh(q/2) on the decaying branch. */
static void minus_terms(double m, double *C, double *S)
{
    if (m > 0) {
        double h = 0.5 * sqrt(m);
        *C = cos(h);
        *S = sin(h) / h;
    } else if (m < 0) {
        double h = 0.5 * sqrt(-m);
        *C = 1.0;
        *S = tanh(h) / h;
    } else {
        *C = 1.0;
        *S = 1.0;
    }
}

double bk_theory_char(double p, int parity, double k)
{
    double m = p - k * k, C, S;
    minus_terms(m, &C, &S);
    double sk = sin(0.5 * k), ck = cos(0.5 * k);
    if (parity > 0) return k * sk * C - 0.5 * m * S * ck;
    return sk * C - 0.5 * k * ck * S;
}

typedef struct char_params {
    double p;
    int parity;
} char_params;

static double char_fn(double k, void *vp)
{
    const char_params *cp = vp;
    return bk_theory_char(cp->p, cp->parity, k);
}

/* Brent on [lo, hi] (a sign change of fn); the root into *x. */
static int brent(gsl_root_fsolver *s, gsl_function *fn, double lo, double hi, double *x, bk_err *err)
{
    gsl_root_fsolver_set(s, fn, lo, hi);
    for (int it = 0; it < BRENT_MAX_ITER; it++) {
        gsl_root_fsolver_iterate(s);
        lo = gsl_root_fsolver_x_lower(s);
        hi = gsl_root_fsolver_x_upper(s);
        if (gsl_root_test_interval(lo, hi, 0.0, 4.0 * DBL_EPSILON) == GSL_SUCCESS) break;
    }
    *x = gsl_root_fsolver_root(s);
    /* Rounding can stop the interval a few ulps short of the test; accept
     * that, but not a bracket that genuinely failed to shrink. */
    if (hi - lo > 1e-10 * (1.0 + fabs(*x)))
        return bk_err_set(err, "theory: Brent did not converge on [%.17g, %.17g]", lo, hi);
    return 0;
}

static int check_args(double p, int parity, size_t count, bk_err *err)
{
    if (!(p >= 0 && p <= BK_THEORY_P_MAX))
        return bk_err_set(err, "theory: need a load 0 <= p <= %g, got %g", BK_THEORY_P_MAX, p);
    if (parity != 1 && parity != -1) return bk_err_set(err, "theory: parity must be +1 or -1, got %d", parity);
    if (count == 0) return bk_err_set(err, "theory: mode index must start at 1");
    if (count > 100000) return bk_err_set(err, "theory: %zu modes is more than supported (100000)", count);
    return 0;
}

/* Scan step in k. Near gamma = 0 (kappa_- -> 0) the roots crowd in k,
 * because there k = sqrt(p + kappa_-^2) barely moves while kappa_- sweeps
 * through its own, evenly spaced, roots: dk = (|kappa_-| / k) d|kappa_-|.
 * So the step is SCAN_DK in whichever of k and |kappa_-| moves faster. */
static double scan_step(double p, double k)
{
    double km = sqrt(fabs(p - k * k));
    double ratio = (km > 1.0 ? km : 1.0) / k;
    return SCAN_DK * (ratio < 1.0 ? ratio : 1.0);
}

/* The first count roots in kappa_+ L of one parity, ascending. In the plane
 * (kappa_+, kappa_-), with an imaginary kappa_- drawn as negative, the roots
 * of one parity stay more than 3.2 apart (measured for p up to 1e5 and 40
 * modes), while a scan step moves at most ~0.2 there (right at kappa_- = 0)
 * and ~0.03 elsewhere, so no pair of roots can hide between two samples. */
static int find_kplus(bk_theory_workspace *ws, double p, int parity, size_t count, double *k_out,
                      bk_err *err)
{
    if (check_args(p, parity, count, err) < 0) return -1;
    char_params cp = {p, parity};
    gsl_function fn = {char_fn, &cp};
    double k0 = sqrt(0.5 * p) + SCAN_START;
    double kmax = kplus_bound(p, count);
    size_t found = 0;
    double klo = k0, flo = bk_theory_char(p, parity, klo);
    while (found < count) {
        double khi = klo + scan_step(p, klo), fhi = bk_theory_char(p, parity, khi);
        if (khi > kmax)
            return bk_err_set(err, "theory: found only %zu of %zu roots (parity %+d, p = %g) below k = %g",
                              found, count, parity, p, kmax);
        if (fhi == 0.0) {
            k_out[found++] = khi;
            /* step past the exact root so the next bracket starts clean */
            khi += 0.5 * SCAN_DK;
            fhi = bk_theory_char(p, parity, khi);
        } else if ((flo < 0) != (fhi < 0) && flo != 0.0) {
            if (brent(ws->solver, &fn, klo, khi, &k_out[found], err) < 0) return -1;
            found++;
        }
        klo = khi;
        flo = fhi;
    }
    return 0;
}

int bk_theory_gammas(bk_theory_workspace *ws, double p, int parity, size_t count,
                     double *gamma_out, bk_err *err)
{
    if (find_kplus(ws, p, parity, count, gamma_out, err) < 0) return -1;
    for (size_t i = 0; i < count; i++) {
        double k = gamma_out[i];
        gamma_out[i] = k * k * (p - k * k);
    }
    return 0;
}

/* ---- mode shapes ------------------------------------------------------ */

/* cosh(q x)/cosh(q/2) and sinh(q x)/cosh(q/2) for |x| <= 1/2, without overflow. */
static double sch(double q, double x)
{
    double ax = fabs(x);
    return exp(q * (ax - 0.5)) * (1.0 + exp(-2.0 * q * ax)) / (1.0 + exp(-q));
}

static double ssh(double q, double x)
{
    double ax = fabs(x);
    double v = exp(q * (ax - 0.5)) * -expm1(-2.0 * q * ax) / (1.0 + exp(-q));
    return x < 0 ? -v : v;
}

/* d-th derivative of cos(k x) (odd = 0) or sin(k x) (odd = 1), d = 0..4,
 * by quadrant so no rounded pi/2 enters the phase. */
static double trig_deriv(double k, double x, int d, int odd)
{
    double c = cos(k * x), s = sin(k * x), kd = pow(k, d);
    int quarter = (d + (odd ? 3 : 0)) % 4; /* sin(u) = cos(u - pi/2) */
    switch (quarter) {
    case 0: return kd * c;
    case 1: return -kd * s;
    case 2: return -kd * c;
    default: return kd * s;
    }
}

/* d-th derivative of U (symmetric partner) at x. */
static double U_deriv(double m, double x, int d)
{
    if (m > 0) return trig_deriv(sqrt(m), x, d, 0);
    if (m == 0) return d == 0 ? 1.0 : 0.0;
    double q = sqrt(-m), qd = pow(q, d);
    return qd * (d % 2 == 0 ? sch(q, x) : ssh(q, x));
}

/* d-th derivative of V (antisymmetric partner) at x: V = sin(r x)/r etc. */
static double V_deriv(double m, double x, int d)
{
    if (m > 0) {
        double r = sqrt(m);
        return d == 0 ? sin(r * x) / r : trig_deriv(r, x, d, 1) / r;
    }
    if (m == 0) return d == 0 ? x : (d == 1 ? 1.0 : 0.0);
    double q = sqrt(-m);
    if (d == 0) {
        /* sinh(q x)/(q cosh(q/2)) with expm1 so small q keeps its digits */
        double ax = fabs(x);
        double v = exp(q * (ax - 0.5)) * (-expm1(-2.0 * q * ax) / q) / (1.0 + exp(-q));
        return x < 0 ? -v : v;
    }
    return pow(q, d - 1) * (d % 2 == 1 ? sch(q, x) : ssh(q, x));
}

static double shape_raw(const bk_theory_mode *md, double s, int d)
{
    double x = s - 0.5, m = md->kappa_minus2, k = md->kappa_plus;
    if (md->parity > 0) return md->a * trig_deriv(k, x, d, 0) + md->b * U_deriv(m, x, d);
    return md->a * trig_deriv(k, x, d, 1) + md->b * V_deriv(m, x, d);
}

double bk_theory_mode_eval(const bk_theory_mode *mode, double s, int d)
{
    if (d < 0 || d > 4) return NAN;
    return shape_raw(mode, s, d);
}

/* Coefficients (a, b) from the boundary conditions at x = 1/2: the null
 * vector of the better-conditioned of the two (nearly dependent) rows. */
static void shape_coefficients(bk_theory_mode *md)
{
    double k = md->kappa_plus, m = md->kappa_minus2, C, S;
    minus_terms(m, &C, &S);
    double r1a, r1b, r2a, r2b; /* row 1: Psi(1/2) = 0, row 2: Psi'(1/2) = 0 */
    if (md->parity > 0) {
        r1a = cos(0.5 * k); r1b = C;
        r2a = -k * sin(0.5 * k); r2b = -0.5 * m * S;
    } else {
        r1a = sin(0.5 * k); r1b = 0.5 * S;
        r2a = k * cos(0.5 * k); r2b = C;
    }
    double scale2 = 1.0 / (1.0 + k); /* row 2 carries one power of k more */
    double n1 = hypot(r1a, r1b), n2 = scale2 * hypot(r2a, r2b);
    if (n1 >= n2) { md->a = r1b; md->b = -r1a; }
    else { md->a = r2b; md->b = -r2a; }
}

/* int_0^1 Psi^2 ds with panels shorter than a quarter of the shortest wavelength. */
static double shape_norm2(const bk_theory_workspace *ws, const bk_theory_mode *md)
{
    size_t panels = (size_t)ceil(2.0 * md->kappa_plus / M_PI) + 2;
    double sum = 0.0;
    for (size_t j = 0; j < panels; j++) {
        double lo = (double)j / (double)panels, hi = (double)(j + 1) / (double)panels;
        for (size_t i = 0; i < GL_POINTS; i++) {
            double xi, wi;
            gsl_integration_glfixed_point(lo, hi, i, &xi, &wi, ws->gl);
            double v = shape_raw(md, xi, 0);
            sum += wi * v * v;
        }
    }
    return sum;
}

/* Fills one mode from its root k = kappa_+ L. */
static int mode_from_root(const bk_theory_workspace *ws, double p, int parity, unsigned n, double kn,
                          bk_theory_mode *mode, bk_err *err)
{
    bk_theory_mode md = {0};
    md.p = p;
    md.parity = parity;
    md.n = n;
    md.kappa_plus = kn;
    md.kappa_minus2 = p - kn * kn;
    md.gamma = kn * kn * md.kappa_minus2;
    shape_coefficients(&md);

    double norm = sqrt(shape_norm2(ws, &md));
    if (!(norm > 0) || !isfinite(norm))
        return bk_err_set(err, "theory: degenerate mode shape (parity %+d, n = %u, p = %g)", parity, n, p);
    /* Sign convention: the clamp at s = 0 bends it one way first. */
    double d2 = shape_raw(&md, 0.0, 2), d3 = shape_raw(&md, 0.0, 3);
    double lead = fabs(d2) > 1e-9 * norm * kn * kn ? d2 : d3;
    double f = (lead < 0 ? -1.0 : 1.0) / norm;
    md.a *= f;
    md.b *= f;
    *mode = md;
    return 0;
}

int bk_theory_modes_solve(bk_theory_workspace *ws, double p, int parity, size_t count,
                          bk_theory_mode *modes, bk_err *err)
{
    if (check_args(p, parity, count, err) < 0) return -1;
    double *k = malloc(count * sizeof *k);
    if (!k) return bk_err_nomem(err, "the roots");
    int rc = find_kplus(ws, p, parity, count, k, err);
    for (size_t i = 0; rc == 0 && i < count; i++)
        rc = mode_from_root(ws, p, parity, (unsigned)(i + 1), k[i], &modes[i], err);
    free(k);
    return rc;
}

int bk_theory_mode_solve(bk_theory_workspace *ws, double p, int parity, unsigned n,
                         bk_theory_mode *mode, bk_err *err)
{
    if (check_args(p, parity, n, err) < 0) return -1;
    double *k = malloc((size_t)n * sizeof *k);
    if (!k) return bk_err_nomem(err, "the roots");
    int rc = find_kplus(ws, p, parity, n, k, err);
    if (rc == 0) rc = mode_from_root(ws, p, parity, n, k[n - 1], mode, err);
    free(k);
    return rc;
}

int bk_theory_mode_sample(const bk_theory_mode *mode, const double *s_m, size_t ns,
                          double length_m, double *psi, bk_err *err)
{
    if (!(length_m > 0) || !isfinite(length_m))
        return bk_err_set(err, "theory: sampling needs a length L > 0 m, got %g", length_m);
    for (size_t i = 0; i < ns; i++) {
        double s = s_m[i] / length_m;
        if (!(s >= 0.0 && s <= 1.0))
            return bk_err_set(err, "theory: sample position %g m is outside [0, %g] m", s_m[i], length_m);
        psi[i] = shape_raw(mode, s, 0);
    }
    return 0;
}

/* ---- inflection points and kappa_eff ----------------------------------- */

static double curvature_fn(double s, void *vp)
{
    return shape_raw(vp, s, 2);
}

size_t bk_theory_mode_inflections(bk_theory_workspace *ws, const bk_theory_mode *mode,
                                  double *pos, size_t cap)
{
    /* zeros of Psi'' are about pi/kappa_+ apart: 8 samples per unit of kappa_+ L
     * puts ~25 samples between neighbours */
    size_t steps = (size_t)ceil(8.0 * mode->kappa_plus);
    if (steps < 256) steps = 256;
    /* Samples below a rounding floor have no trustworthy sign: at some loads
     * Psi'' vanishes exactly at a clamp, and rounding would otherwise put a
     * spurious inflection a few ulps inside the end. */
    double peak = 0.0;
    for (size_t i = 0; i <= steps; i++) peak = fmax(peak, fabs(shape_raw(mode, (double)i / (double)steps, 2)));
    double noise = 1e-9 * peak;
    gsl_function fn = {curvature_fn, (void *)mode};
    size_t count = 0;
    double s_sig = NAN, f_sig = 0.0; /* last sample above the floor */
    for (size_t i = 0; i <= steps; i++) {
        double s = (double)i / (double)steps, f = shape_raw(mode, s, 2);
        if (fabs(f) <= noise) continue;
        if (!isnan(s_sig) && (f < 0) != (f_sig < 0)) {
            double root;
            if (brent(ws->solver, &fn, s_sig, s, &root, NULL) < 0) root = 0.5 * (s_sig + s);
            if (root > 0.0 && root < 1.0) {
                if (count < cap) pos[count] = root;
                count++;
            }
        }
        s_sig = s;
        f_sig = f;
    }
    return count;
}

int bk_theory_mode_kappa(bk_theory_workspace *ws, const bk_theory_mode *mode, bk_kappa *out,
                         bk_err *err)
{
    size_t count = bk_theory_mode_inflections(ws, mode, ws->pos, ws->cap);
    if (count > ws->cap)
        return bk_err_set(err, "theory: %zu inflection points exceed the workspace's %zu", count, ws->cap);
    *out = bk_kappa_from_positions(ws->pos, count, 1.0);
    return 0;
}

int bk_theory_fastest(bk_theory_workspace *ws, double p, int *parity, double *gamma_sym,
                      double *gamma_anti, bk_err *err)
{
    double gs, ga;
    if (bk_theory_gammas(ws, p, +1, 1, &gs, err) < 0) return -1;
    if (bk_theory_gammas(ws, p, -1, 1, &ga, err) < 0) return -1;
    if (gamma_sym) *gamma_sym = gs;
    if (gamma_anti) *gamma_anti = ga;
    if (parity) *parity = ga > gs ? -1 : +1;
    return 0;
}
