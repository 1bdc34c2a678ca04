/* theory: normal modes of a clamped-clamped filament under a constant
 * compressive load in a very viscous fluid (the paper's "Mechanical model").
 *
 * Small deflections obey c y_t = -EI y'''' - P y''. In units of L the modes
 * Psi(s) exp(Gamma t) satisfy
 *
 *     Psi'''' + p Psi'' + gamma Psi = 0,  Psi = Psi' = 0 at s = 0 and s = 1,
 *
 * with p = L^2 P / EI and gamma = Gamma c L^4 / EI (both dimensionless).
 * The wavenumbers are kappa_{+-} L = sqrt((p +- sqrt(p^2 - 4 gamma)) / 2).
 * kappa_+ is always real; kappa_- is real for growing modes (gamma > 0) and
 * imaginary for decaying ones (gamma < 0), so it is carried as
 * m = (kappa_- L)^2 of either sign. Every eigenvalue satisfies
 * gamma < p^2/4 (Rayleigh quotient with Cauchy-Schwarz), so (kappa_+ L)^2 > p/2.
 *
 * Parity sigma = +1 (symmetric about the middle) or -1 (antisymmetric);
 * n = 1, 2, ... counts the modes of one parity in descending order of gamma.
 * Everything here is dimensionless except the explicit unit helpers.
 */
#ifndef BK_PHYSICS_THEORY_H
#define BK_PHYSICS_THEORY_H

#include <math.h>
#include <stddef.h>

#include "physics/analysis.h"
#include "base/error.h"

/* Critical clamped-clamped load in units of EI/L^2: p_c = 4 pi^2. */
#define BK_THEORY_P_CRIT (4.0 * M_PI * M_PI)
/* Largest load accepted (P/Pc = 2.5e8): beyond it the scan step in kappa_+ L
 * would approach the rounding of kappa_+ L itself. */
#define BK_THEORY_P_MAX 1e10

typedef struct bk_theory_mode {
    double p;            /* load L^2 P / EI */
    int parity;          /* +1 symmetric, -1 antisymmetric */
    unsigned n;          /* 1-based index within the parity, descending gamma */
    double gamma;        /* rate Gamma c L^4 / EI */
    double kappa_plus;   /* kappa_+ L, real, > sqrt(p/2) */
    double kappa_minus2; /* (kappa_- L)^2 = p - (kappa_+ L)^2; < 0 for decaying modes */
    /* Shape, origin at the middle (x = s - 1/2):
     *   sigma=+1: Psi = a cos(kappa_+ x) + b U(x), U = cos(kappa_- x) | 1 | cosh(q x)/cosh(q/2)
     *   sigma=-1: Psi = a sin(kappa_+ x) + b V(x), V = sin(kappa_- x)/kappa_- | x | sinh(q x)/(q cosh(q/2))
     * for m > 0 | m = 0 | m < 0, q = sqrt(-m). Normalised to int_0^1 Psi^2 ds = 1,
     * with the sign chosen so that the first nonzero of Psi''(0), Psi'''(0) is positive. */
    double a, b;
} bk_theory_mode;

/* Root solver, quadrature table and an inflection buffer, allocated once. */
typedef struct bk_theory_workspace bk_theory_workspace;

/* max_inflect: capacity for inflection points of one mode (0 selects 4096);
 * bk_theory_inflect_cap() gives a safe value for given loads and modes. */
bk_theory_workspace *bk_theory_workspace_alloc(size_t max_inflect);
void bk_theory_workspace_free(bk_theory_workspace *ws);

/* An upper bound on the inflection count of modes n <= n_max at loads
 * p <= p_max: twice kappa_+ L / pi (Psi'' mixes two waves, the faster of
 * wavenumber kappa_+), using the search's own bound on kappa_+ L. */
size_t bk_theory_inflect_cap(double p_max, size_t n_max);

/* ---- units ---------------------------------------------------------- */

/* p = L^2 P / EI from P [N], EI [N m^2], L [m]. */
double bk_theory_p_from_load(double load_N, double EI_Nm2, double length_m);
/* P [N] = p EI / L^2. */
double bk_theory_load_from_p(double p, double EI_Nm2, double length_m);
/* Gamma [1/s] = gamma EI / (c L^4), c [N s/m^2] the drag per unit length. */
double bk_theory_rate_from_gamma(double gamma, double EI_Nm2, double drag_Pa_s, double length_m);
/* gamma = Gamma c L^4 / EI from Gamma [1/s]. */
double bk_theory_gamma_from_rate(double rate_per_s, double EI_Nm2, double drag_Pa_s, double length_m);

/* ---- wavenumbers and the paper's approximation ------------------------ */

/* kappa_+ L and kappa_- L from (p, gamma), p >= 0, gamma <= p^2/4. For
 * gamma < 0 kappa_- is imaginary: *kminus_re = 0 and *kminus_im = |kappa_-| L;
 * otherwise *kminus_im = 0. Any output pointer may be NULL. Returns -1 if
 * gamma > p^2/4 (complex pair, never an eigenvalue) or the input is not finite. */
int bk_theory_kappas(double p, double gamma, double *kplus, double *kminus_re,
                     double *kminus_im, bk_err *err);

/* The paper's large-load form with eps = 0:
 *   gamma ~ p^2/4 - (n pi sqrt(2p - 4 pi^2 n^2))^2,
 * which is exactly the condition kappa_+ - kappa_- = 2 pi n. NaN when
 * 2p < 4 pi^2 n^2 (the square root is not real) or n = 0. */
double bk_theory_gamma_approx(double p, unsigned n);

/* ---- eigenvalues -------------------------------------------------------- */

/* The characteristic function whose zeros (in kappa_+ L > sqrt(p/2)) are the
 * modes of the given parity, with the trivial zeros removed and scaled by a
 * positive factor so it stays finite; continuous across gamma = 0. Exposed
 * for tests. */
double bk_theory_char(double p, int parity, double kplus);

/* gamma_n^sigma(p) for n = 1..count, descending, into gamma_out. Returns 0,
 * or -1 (p < 0 or not finite, parity not +-1, count = 0, a root not found). */
int bk_theory_gammas(bk_theory_workspace *ws, double p, int parity, size_t count,
                     double *gamma_out, bk_err *err);

/* Modes n = 1..count of one parity with their normalised shapes, in one
 * scan (cheaper than count calls of bk_theory_mode_solve). */
int bk_theory_modes_solve(bk_theory_workspace *ws, double p, int parity, size_t count,
                          bk_theory_mode *modes, bk_err *err);

/* One mode with its normalised shape. */
int bk_theory_mode_solve(bk_theory_workspace *ws, double p, int parity, unsigned n,
                         bk_theory_mode *mode, bk_err *err);

/* d-th derivative (0..4) of Psi with respect to s/L at s/L in [0, 1]. */
double bk_theory_mode_eval(const bk_theory_mode *mode, double s, int d);

/* Psi at ns arc positions s_m[i] in [0, length_m] (metres), dimensionless
 * values into psi. Returns -1 if a position is outside [0, L] or L <= 0. */
int bk_theory_mode_sample(const bk_theory_mode *mode, const double *s_m, size_t ns,
                          double length_m, double *psi, bk_err *err);

/* Inflection points: zeros of Psi'' in the open interval (0, 1), found by a
 * scan finer than the shortest wavelength and refined by Brent. Positions
 * in units of L, ascending, up to cap of them into pos. Returns the number
 * found (may exceed cap). Tangential zeros (no sign change) are not
 * inflections and are not reported. */
size_t bk_theory_mode_inflections(bk_theory_workspace *ws, const bk_theory_mode *mode,
                                  double *pos, size_t cap);

/* kappa_eff L of the mode by the paper's inflection criterion, through
 * bk_kappa_from_positions (so the criterion is defined once). Returns -1 if
 * the workspace's inflection buffer is too small. */
int bk_theory_mode_kappa(bk_theory_workspace *ws, const bk_theory_mode *mode, bk_kappa *out,
                         bk_err *err);

/* The fastest mode overall at p: gamma_1 of each parity (into gamma_sym,
 * gamma_anti when not NULL) and the parity of the larger one (+1 on an
 * exact tie) into *parity. */
int bk_theory_fastest(bk_theory_workspace *ws, double p, int *parity, double *gamma_sym,
                      double *gamma_anti, bk_err *err);

#endif
