/* integrate_bdf: the project's variable-order multistep integrator "bdf".
 *
 * Backward differentiation formulas of orders 1-6 in the backward-difference
 * form of Shampine & Reichelt ("The MATLAB ODE Suite", SIAM J. Sci. Comput.
 * 18, 1997; their ode15s), for
 *     D dq/dt = F(t, q),  dF/dq = -H   (see include/physics/integrate.h).
 * The history is the array of backward differences dif[j] = nabla^(j+1) q_n
 * at the current step h. A step of order k predicts q0 = q_n + sum_j dif[j]
 * and solves for the correction d = q_{n+1} - q0:
 *     D (d + psi) = hb F(t + h, q0 + d),   hb = h / gamma_k,
 *     psi = sum_{j=1..k} gamma_j nabla^j q_n / gamma_k,  gamma_j = sum_{i<=j} 1/i,
 * by modified Newton with the matrix D + hb H: symmetric and banded, so the
 * band LDL^T of physics/band.h factors it in O(N) (GSL's band LDL^T when it
 * is not positive definite, i.e. a growing mode faster than 1/hb). The local
 * error is d/(k+1) (the next backward difference).
 *
 * Why BDF: one implicit solve per Newton iteration, and one iteration per
 * step here, where RODAS4 needs six solves and six forces. Why up to order
 * 6 (ode15s and CVODE stop at 5): the eigenvalues of -D^-1 H are real (H
 * symmetric, D > 0) and BDF6 is stable on the whole negative real axis; its
 * small stability angle costs nothing here. The measured choices (README,
 * "Integrator"): the Hessian fresh at every step, at the predicted state
 * (reusing it tripled the steps: the tension direction rotates); Newton
 * accepts after one iteration when the contraction rate remembered from
 * earlier steps says the error left is small (half the force evaluations of
 * CVODE's test at the same error); the step size changes at every step
 * (a respacing costs less than the steps a quasi-constant step wastes);
 * plain BDF, not NDF (no fewer steps here).
 *
 * A step size change respaces the differences (the R U product of Shampine
 * & Reichelt), O(k^2 N). Dense output is the interpolating polynomial of the
 * history (Newton's backward form through q_{n+1}, q_n, ..., q_{n+1-k}): it
 * uses solution values only, never derivatives, so the stiff stretching
 * components stay as accurate as the step values themselves and interpolated
 * clamp forces stay smooth. Steps never cross t_limit; a step that ends on
 * it restarts the method at order 1 there when the next call goes beyond it
 * (the solution is only C1 across the piston stop: a history across it
 * would lose the order). */
#include "physics/integrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "physics/band.h"

#define KMAX 6

/* gamma_k = sum_{i=1..k} 1/i, k = 0..KMAX+1 */
static const double GAM[KMAX + 2] = {0.0, 1.0, 1.5, 11.0 / 6.0, 25.0 / 12.0, 137.0 / 60.0, 49.0 / 20.0,
                                     363.0 / 140.0};

/* The tuning of the method. Every value was chosen from the work-precision
 * measurements in README ("Integrator"), not taken on faith. */
typedef struct bdf_tune {
    int kmax;           /* highest order */
    int ndf;            /* 1: Klopfenstein-Shampine NDF coefficients, 0: plain BDF */
    double safety;      /* h_new = h / (safety * err^(1/(k+1))) */
    double grow_min;    /* a step grows only by at least this factor ... */
    double grow_max;    /* ... and at most this one */
    int wait_extra;     /* an order change waits k + wait_extra steps at the new order */
    double newton_tol;  /* Newton: converged when the estimated error <= newton_tol / erconst_k */
    int newton_maxit;   /* iterations before the step is retried */
    int jac_max_age;    /* steps a Hessian is kept (1: fresh at every step) */
    double jac_rate;    /* a Newton rate above this asks for a fresh Hessian */
    int crate_reset;    /* 1: a fresh Hessian resets the rate estimate to 1 (as CVODE does) */
    int jac_at_pred;    /* 1: the Hessian at the predicted state, 0: at the accepted q_n */
} bdf_tune;

static bdf_tune tune_default(void)
{
    return (bdf_tune){.kmax = 6, .ndf = 0, .safety = 1.2, .grow_min = 1.0, .grow_max = 10.0,
                      .wait_extra = 1, .newton_tol = 0.33, .newton_maxit = 4, .jac_max_age = 1,
                      .jac_rate = 0.2, .crate_reset = 0, .jac_at_pred = 1};
}

typedef struct bdf {
    bk_integ_head head;   /* first: t, counts, system, options, sizes (integrate.h) */
    bdf_tune tn;
    double kappa[KMAX + 1], inv_ga[KMAX + 1], erconst[KMAX + 2];
    double h;             /* next step size (s) */
    double hd;            /* the step size the differences are spaced at */
    int k;                /* order of the next step */
    int k_last;           /* order of the last accepted step (for the dense output) */
    int n_const;          /* steps since the last order change */
    int have_interval;    /* a step was taken since the last (re)start */
    int at_break;         /* the last step ended on its t_limit: restart before going on */
    double t_break;
    double *y;            /* q_n */
    double *dif[KMAX + 2];
    double *y0, *psi, *d, *ytry, *F, *res, *inv_w, *band;
    double *old;          /* (KMAX+1) n: the differences before a respacing */
    bk_band_factor *fac;
    double hb_fact;       /* hb of the current factorization (0: none) */
    int jac_age;          /* steps since the Hessian was evaluated (-1: none) */
    double crate;         /* Newton convergence rate estimate */
    double hcap;          /* after a Newton failure at h_f: steps stay below hcap (grows 10 % a step) */
} bdf;

static void bdf_free(void *s)
{
    bdf *b = s;
    if (!b) return;
    free(b->y);
    for (int j = 0; j < KMAX + 2; j++) free(b->dif[j]);
    free(b->y0); free(b->psi); free(b->d); free(b->ytry); free(b->F); free(b->res); free(b->inv_w);
    free(b->band); free(b->old);
    bk_band_factor_free(b->fac);
    free(b);
}

static void set_coefficients(bdf *b)
{
    /* NDF: kappa of Shampine & Reichelt (orders 1-4; order 5 is plain BDF) */
    static const double NDF_KAPPA[KMAX + 1] = {0.0, -0.1850, -1.0 / 9.0, -0.0823, -0.0415, 0.0, 0.0};
    for (int k = 0; k <= KMAX; k++) b->kappa[k] = b->tn.ndf ? NDF_KAPPA[k] : 0.0;
    for (int k = 1; k <= KMAX; k++) {
        b->inv_ga[k] = 1.0 / (GAM[k] * (1.0 - b->kappa[k]));
        b->erconst[k] = b->kappa[k] * GAM[k] + 1.0 / (k + 1);
    }
    b->erconst[KMAX + 1] = 1.0 / (KMAX + 2);
}

static void *bdf_alloc(const bk_ode *ode, const bk_integ_opts *opts, const char *name, bk_err *err)
{
    (void)name;
    bdf *b = bk_integ_state_alloc(sizeof *b, ode, opts, err);
    if (!b) return NULL;
    b->tn = tune_default();
    const size_t n = b->head.n;
    int ok = 1;
#define ALLOC(ptr, count) ok &= ((ptr) = calloc((count), sizeof(double))) != NULL
    ALLOC(b->y, n);
    for (int j = 0; j < KMAX + 2; j++) ALLOC(b->dif[j], n);
    ALLOC(b->y0, n); ALLOC(b->psi, n); ALLOC(b->d, n); ALLOC(b->ytry, n); ALLOC(b->F, n); ALLOC(b->res, n);
    ALLOC(b->inv_w, n); ALLOC(b->band, n * b->head.p1); ALLOC(b->old, (KMAX + 1) * n);
#undef ALLOC
    ok &= (b->fac = bk_band_factor_alloc(n, b->head.p1 - 1)) != NULL;
    if (!ok) { bdf_free(b); bk_err_nomem(err, NULL); return NULL; }
    set_coefficients(b);
    return b;
}

static int eval_F(bdf *b, double t, const double *y, double *F)
{
    b->head.stats.force_evals++;
    return b->head.ode.force(b->head.ode.ctx, t, y, F);
}

/* (Re)starts at order 1 from (t, y): the history is h q'(t). */
static int restart(bdf *b, double h)
{
    if (eval_F(b, b->head.t, b->y, b->F) < 0) return -1;
    for (size_t i = 0; i < b->head.n; i++) b->dif[0][i] = h * b->F[i] / b->head.ode.mass[i];
    for (int j = 1; j < KMAX + 2; j++) memset(b->dif[j], 0, b->head.n * sizeof *b->dif[j]);
    b->h = b->hd = h;
    b->k = b->k_last = 1;
    b->n_const = 0;
    b->have_interval = 0;
    b->at_break = 0;
    b->jac_age = -1;
    b->hb_fact = 0.0;
    b->crate = 1.0;
    b->hcap = INFINITY;
    return 0;
}

static int bdf_reset(void *s, double t0, const double *q0)
{
    bdf *b = s;
    b->head.t = t0;
    memcpy(b->y, q0, b->head.n * sizeof *b->y);
    return restart(b, b->head.opts.h0_s > 0 ? b->head.opts.h0_s : 1e-8);
}

/* y += a x and y = a x, the vector passes of a step. Written four at a
 * time because gcc -O2 vectorizes straight-line code (SLP) but not loops of
 * unknown length: this makes them packed SSE2 operations. */
static void axpy(size_t n, double a, const double *restrict x, double *restrict y)
{
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        y[i] += a * x[i];
        y[i + 1] += a * x[i + 1];
        y[i + 2] += a * x[i + 2];
        y[i + 3] += a * x[i + 3];
    }
    for (; i < n; i++) y[i] += a * x[i];
}

static void scale_into(size_t n, double a, const double *restrict x, double *restrict y)
{
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        y[i] = a * x[i];
        y[i + 1] = a * x[i + 1];
        y[i + 2] = a * x[i + 2];
        y[i + 3] = a * x[i + 3];
    }
    for (; i < n; i++) y[i] = a * x[i];
}

/* Respaces the differences dif[0..m-1] from step hd to h: the history
 * polynomial is unchanged, only sampled at the new spacing. With
 * R(i,j) = prod_{l=1..i} (l - 1 - j rho)/l and U = R at rho = 1 (i, j = 1..m),
 * the new differences are dif R U (Shampine & Reichelt, sec. 2.2). */
static void respace(bdf *b, double h, int m)
{
    if (h == b->hd) return;
    const double rho = h / b->hd;
    double R[KMAX + 1][KMAX + 1], U[KMAX + 1][KMAX + 1], RU[KMAX + 1][KMAX + 1];
    for (int j = 1; j <= m; j++) {
        double r = 1.0, u = 1.0;
        for (int i = 1; i <= m; i++) {
            r *= (i - 1 - j * rho) / i;
            u *= (double)(i - 1 - j) / i;
            R[i - 1][j - 1] = r;
            U[i - 1][j - 1] = u;
        }
    }
    for (int i = 0; i < m; i++)
        for (int j = 0; j < m; j++) {
            double v = 0.0;
            for (int l = 0; l < m; l++) v += R[i][l] * U[l][j];
            RU[i][j] = v;
        }
    /* new dif[j] = sum_i dif[i] RU[i][j]: whole-vector passes over a copy */
    const size_t n = b->head.n;
    for (int i = 0; i < m; i++) memcpy(b->old + (size_t)i * n, b->dif[i], n * sizeof *b->old);
    for (int j = 0; j < m; j++) {
        scale_into(n, RU[0][j], b->old, b->dif[j]);
        for (int i = 1; i < m; i++) axpy(n, RU[i][j], b->old + (size_t)i * n, b->dif[j]);
    }
    b->hd = h;
}

static double wrms(const bdf *b, const double *v)
{
    double s = 0.0;
    for (size_t i = 0; i < b->head.n; i++) {
        double e = v[i] * b->inv_w[i];
        s += e * e;
    }
    return sqrt(s / (double)b->head.n);
}

/* The Newton iteration of one attempt at step h (differences already at
 * spacing h). Returns 0 (converged: d holds the correction), 1 (did not
 * converge), 2 (non-finite force or Hessian, or the matrix is singular). */
static int newton(bdf *b, double h)
{
    const size_t n = b->head.n;
    const int k = b->k;
    const double hb = h * b->inv_ga[k], tn = b->head.t + h;
    memcpy(b->y0, b->y, n * sizeof *b->y0);
    scale_into(n, GAM[1] * b->inv_ga[k], b->dif[0], b->psi);
    axpy(n, 1.0, b->dif[0], b->y0);
    for (int j = 1; j < k; j++) {
        axpy(n, 1.0, b->dif[j], b->y0);
        axpy(n, GAM[j + 1] * b->inv_ga[k], b->dif[j], b->psi);
    }
    for (;;) {
        int fresh = 0;
        if (b->jac_age < 0 || b->jac_age >= b->tn.jac_max_age) {
            b->head.stats.jac_evals++;
            if (b->tn.jac_at_pred ? b->head.ode.hessian(b->head.ode.ctx, tn, b->y0, b->band, NULL) < 0
                                  : b->head.ode.hessian(b->head.ode.ctx, b->head.t, b->y, b->band, NULL) < 0)
                return 2;
            b->jac_age = 0;
            b->hb_fact = 0.0;
            fresh = 1;
        }
        if (b->hb_fact != hb) {
            b->head.stats.factorizations++;
            int rc = bk_band_factor_shifted(b->fac, b->band, 1.0 / hb, b->head.ode.mass);
            if (rc != 0) { b->head.stats.indefinite++; b->head.stats.factorizations++; }
            if (rc < 0) { b->hb_fact = 0.0; return 2; }
            b->hb_fact = hb;
        }
        /* the factorization is of (D/hb + H); the residual is scaled to match */
        double nrm_old = 0.0, rate = fresh && b->tn.crate_reset ? 1.0 : b->crate;
        int conv = 0, diverged = 0;
        memset(b->d, 0, n * sizeof *b->d);
        for (int it = 0; it < b->tn.newton_maxit; it++) {
            for (size_t i = 0; i < n; i++) b->ytry[i] = b->y0[i] + b->d[i];
            if (eval_F(b, tn, b->ytry, b->F) < 0) return 2;
            const double ih = 1.0 / hb;
            for (size_t i = 0; i < n; i++) b->res[i] = b->F[i] - ih * b->head.ode.mass[i] * (b->psi[i] + b->d[i]);
            b->head.stats.solves++;
            if (bk_band_factor_solve(b->fac, b->res) < 0) return 2;
            for (size_t i = 0; i < n; i++) b->d[i] += b->res[i];
            double nrm = wrms(b, b->res);
            if (!isfinite(nrm)) return 2;
            if (it > 0) {
                double r = nrm / nrm_old;
                rate = fmax(0.3 * rate, r);
                if (r > 0.9) { diverged = 1; break; }
            }
            /* the error left in d: nrm rho/(1 - rho) for a contraction rate rho; before a
             * second iteration measures it, the rate remembered from earlier steps */
            double rho = fmin(rate, 0.9), est = nrm * rho / (1.0 - rho);
            if (it == 0) est = fmin(est, nrm);
            if (est <= b->tn.newton_tol / b->erconst[k] || nrm <= 1e-12) { conv = 1; break; }
            nrm_old = nrm;
        }
        b->crate = fmin(rate, 1.0);
        if (conv) {
            if (rate > b->tn.jac_rate) b->jac_age = b->tn.jac_max_age; /* slow: a fresh Hessian next step */
            return 0;
        }
        (void)diverged;
        if (fresh) return 1;
        b->jac_age = -1; /* a stale Hessian: retry this step with a fresh one */
    }
}

/* Takes one accepted step, never beyond t_limit. */
static bk_integ_status step(bdf *b, double t_limit, bk_err *err)
{
    const size_t n = b->head.n;
    int fails = 0;
    for (size_t i = 0; i < n; i++) b->inv_w[i] = 1.0 / (b->head.opts.atol_m + b->head.opts.rtol * fabs(b->y[i]));
    for (;;) {
        double h;
        int last;
        if (bk_integ_step_clip(&b->head, b->h, t_limit, &h, &last, err) != BK_INTEG_OK)
            return BK_INTEG_STEP_COLLAPSE;
        int k = b->k;
        if (h != b->hd) respace(b, h, k + 1 <= KMAX + 1 ? k + 1 : KMAX + 1);
        int nr = newton(b, h);
        if (nr != 0) { /* no convergence, or non-finite/singular: shorten hard and retry */
            b->head.stats.rejected++;
            b->h = (nr == 2 ? 0.25 : 0.3) * h;
            b->hcap = 0.7 * h;
            b->n_const = 0;
            fails++;
            continue;
        }
        double err_k = b->erconst[k] * wrms(b, b->d);
        if (!isfinite(err_k)) {
            b->head.stats.rejected++;
            b->h = 0.25 * h;
            continue;
        }
        if (err_k > 1.0) {
            b->head.stats.rejected++;
            fails++;
            double fac = fails == 1 ? fmax(0.1, 0.833 * pow(err_k, -1.0 / (k + 1))) : 0.5 * fmin(1.0, 0.833 * pow(err_k, -1.0 / (k + 1)));
            if (k > 1) { /* would the order below allow a longer step? */
                for (size_t i = 0; i < n; i++) b->res[i] = b->dif[k - 1][i] + b->d[i];
                double e1 = b->erconst[k - 1] * wrms(b, b->res);
                double fac1 = fmax(0.1, 0.769 * pow(fmax(e1, 1e-300), -1.0 / k));
                if (fac1 > fac || fails >= 3) { fac = fmin(1.0, fmax(fac, fac1)); b->k = k - 1; }
            }
            b->h = fac * h;
            b->n_const = 0;
            continue;
        }
        /* accepted: update the differences to q_{n+1} */
        double *const *dif = b->dif;
        for (size_t i = 0; i < n; i++) {
            dif[k + 1][i] = b->d[i] - dif[k][i];
            dif[k][i] = b->d[i];
        }
        for (int j = k - 1; j >= 0; j--) axpy(n, 1.0, dif[j + 1], dif[j]);
        for (size_t i = 0; i < n; i++) b->y[i] = b->y0[i] + b->d[i];
        b->head.t = last ? t_limit : b->head.t + h;
        b->k_last = k;
        b->have_interval = 1;
        b->head.stats.steps++;
        b->head.stats.h_last_s = h;
        if (b->head.stats.steps == 1 || h < b->head.stats.h_min_s) b->head.stats.h_min_s = h;
        if (b->jac_age >= 0) b->jac_age++;
        b->n_const++;
        if (last && t_limit < 1e299) { b->at_break = 1; b->t_break = t_limit; }
        /* the next step size and order */
        const bdf_tune *tn = &b->tn;
        double fac = 1.0 / (tn->safety * pow(fmax(err_k, 1e-10), 1.0 / (k + 1)));
        int k_new = k;
        if (b->n_const >= k + tn->wait_extra) {
            if (k > 1) {
                double e1 = b->erconst[k - 1] * wrms(b, dif[k - 1]);
                double f1 = 1.0 / (1.3 * tn->safety / 1.2 * pow(fmax(e1, 1e-10), 1.0 / k));
                if (f1 > fac) { fac = f1; k_new = k - 1; }
            }
            if (k < tn->kmax && b->n_const >= k + 1) {
                double e1 = b->erconst[k + 1] * wrms(b, dif[k + 1]);
                double f1 = 1.0 / (1.4 * tn->safety / 1.2 * pow(fmax(e1, 1e-10), 1.0 / (k + 2)));
                if (f1 > fac) { fac = f1; k_new = k + 1; }
            }
        }
        if (fails) fac = fmin(fac, 1.0); /* no growth right after a rejection */
        if (fac < 1.0 && fac > 0.9) fac = 1.0;
        if (fac > 1.0 && fac < tn->grow_min) fac = 1.0;
        fac = fmin(fac, tn->grow_max);
        if (k_new != k) { b->k = k_new; b->n_const = 0; }
        double h_new = fmin(h * fac, fmax(h, b->hcap));
        b->hcap *= 1.1;
        /* a step cut short by t_limit says nothing about the next size */
        b->h = last ? fmax(b->h, h_new) : h_new;
        return BK_INTEG_OK;
    }
}

/* q(t) for t in [t_n - h, t_n] from the history (Newton backward form). */
static void dense(const bdf *b, double t, double *q)
{
    const double s = (t - b->head.t) / b->hd;
    double c[KMAX + 1];
    double prod = 1.0;
    for (int j = 0; j < b->k_last; j++) {
        prod *= (s + j) / (j + 1);
        c[j] = prod;
    }
    memcpy(q, b->y, b->head.n * sizeof *q);
    for (int j = 0; j < b->k_last; j++) axpy(b->head.n, c[j], b->dif[j], q);
}

/* One accepted step (the registry's loop owns the guards). Past a
 * breakpoint the history describes the other side: restart there. */
static bk_integ_status bdf_step(void *s, double t_out, double t_limit, bk_err *err)
{
    (void)t_out; /* dense output covers t_out; steps only stop at t_limit */
    bdf *b = s;
    if (b->at_break && b->head.t == b->t_break && t_limit > b->head.t) {
        double h = b->head.stats.h_last_s > 0 ? b->head.stats.h_last_s : b->h;
        if (b->k_last >= 2) { /* order 1 error ~ h^2 |q''| / 2, q'' from the history */
            double ypp = wrms(b, b->dif[1]) / (b->hd * b->hd);
            if (ypp > 0) h = fmin(h, 0.5 * sqrt(2.0 / ypp));
        }
        if (restart(b, h) < 0) {
            bk_err_set(err, "non-finite force at t = %.9g s", b->head.t);
            return BK_INTEG_NONFINITE;
        }
    }
    return step(b, t_limit, err);
}

static void bdf_interpolate(const void *s, double t, double *q_out)
{
    const bdf *b = s;
    if (t == b->head.t || !b->have_interval || t < b->head.t - b->hd)
        memcpy(q_out, b->y, b->head.n * sizeof *q_out);
    else
        dense(b, t, q_out);
}

const bk_integrator_type bk_integrator_bdf = {.alloc = bdf_alloc, .free = bdf_free, .reset = bdf_reset, .step = bdf_step,
                                              .interpolate = bdf_interpolate};
