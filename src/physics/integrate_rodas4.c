/* integrate_rodas4: the project's stiff integrator.
 *
 * RODAS4 (Hairer & Wanner, "Solving ODEs II", sec. IV.7): a 6-stage,
 * L-stable, stiffly accurate Rosenbrock method of order 4 with an embedded
 * order-3 error estimate. Why Rosenbrock: it needs no Newton iteration, only
 * one factorization and six linear solves per step, and with the exact
 * Jacobian it keeps its order on this very stiff problem (stretching relaxes
 * in ~1e-8 s; the dynamics of interest take 1e-3..1e2 s).
 *
 * Every stage system is multiplied through by the drag matrix D:
 *     (D/(h gamma) + H) K_i = F(t + alpha_i h, Y_i) + D sum_j (c_ij/h) K_j + h gamma_i dF/dt,
 * which is symmetric and banded, so a band Cholesky solves it in O(N).
 * It is positive definite unless h gamma exceeds the time of a growing mode;
 * then GSL's band LDL^T (no pivoting) is tried, and if that fails too the
 * step is rejected and shortened. The Jacobian (H, dF/dt) is evaluated once per
 * step and reused when a step is rejected; Rosenbrock methods need the
 * current Jacobian for their order, so it is not kept across accepted steps.
 * Dense output: the method's own continuous extension of order 3 (the
 * coefficients of Hairer's rodas.f), built from the stages. Why not a cubic
 * Hermite interpolant: it does not respect the stiff (stretching) subspace,
 * and a 1e-10 m error in a segment length is already a 5e-5 N error in its
 * tension, so Hermite-interpolated clamp forces came out noisy. */
#include "physics/integrate.h"

#include "physics/band.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NSTAGE 6

static const double GAMMA = 0.25;
static const double ALPHA[NSTAGE] = {0.0, 0.386, 0.21, 0.63, 1.0, 1.0};
static const double GAMMA_I[NSTAGE] = {0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0};
/* A and C, strictly lower triangular, row i holds the coefficients of stage i */
static const double A[NSTAGE][NSTAGE] = {
    {0},
    {0.1544000000000000e+01},
    {0.9466785280815826e+00, 0.2557011698983284e+00},
    {0.3314825187068521e+01, 0.2896124015972201e+01, 0.9986419139977817e+00},
    {0.1221224509226641e+01, 0.6019134481288629e+01, 0.1253708332932087e+02, -0.6878860361058950e+00},
    {0.1221224509226641e+01, 0.6019134481288629e+01, 0.1253708332932087e+02, -0.6878860361058950e+00, 1.0},
};
static const double C[NSTAGE][NSTAGE] = {
    {0},
    {-0.5668800000000000e+01},
    {-0.2430093356833875e+01, -0.2063599157091915e+00},
    {-0.1073529058151375e+00, -0.9594562251023355e+01, -0.2047028614809616e+02},
    {0.7496443313967647e+01, -0.1024680431464352e+02, -0.3399990352819905e+02, 0.1170890893206160e+02},
    {0.8083246795921522e+01, -0.7981132988064893e+01, -0.3152159432874371e+02, 0.1631930543123136e+02,
     -0.6058818238834054e+01},
};
/* y_{n+1} = Y_6 + K_6 (stiffly accurate); the error estimate is K_6 */
/* dense output: y(t_n + s h) = (1-s) y_n + s (y_{n+1} + (1-s)(c1 + s c2)),
 * c1 = sum_j D1[j] K_j, c2 = sum_j D2[j] K_j over the first five stages */
static const double D1[5] = {0.1012623508344586e+02, -0.7487995877610167e+01, -0.3480091861555747e+02,
                             -0.7992771707568823e+01, 0.1025137723295662e+01};
static const double D2[5] = {-0.6762803392801253e+00, 0.6087714651680015e+01, 0.1643084320892478e+02,
                             0.2476722511418386e+02, -0.6594389125716872e+01};

typedef struct rodas {
    bk_integ_head head;   /* first: t, counts, system, options, sizes (integrate.h) */
    double h;               /* next step size (s) */
    double t_prev;          /* start of the last accepted step */
    double *y, *f;          /* state and f = D^-1 F at t */
    double *y_prev, *cont1, *cont2; /* dense output of the last accepted step */
    double *K[NSTAGE];
    double *Y, *rhs, *Ft, *band, *inv_mass;
    bk_band_factor *fac;    /* D/(h gamma) + H, factored */
    int have_interval;
} rodas;

static void rodas_free(void *s)
{
    rodas *r = s;
    if (!r) return;
    free(r->y); free(r->f); free(r->y_prev); free(r->cont1); free(r->cont2);
    for (int i = 0; i < NSTAGE; i++) free(r->K[i]);
    free(r->Y); free(r->rhs); free(r->Ft); free(r->band); free(r->inv_mass);
    bk_band_factor_free(r->fac);
    free(r);
}

static void *rodas_alloc(const bk_ode *ode, const bk_integ_opts *opts, const char *name, bk_err *err)
{
    (void)name;
    rodas *r = bk_integ_state_alloc(sizeof *r, ode, opts, err);
    if (!r) return NULL;
    size_t n = r->head.n, nb = n * r->head.p1;
    int ok = 1;
#define ALLOC(ptr, count) ok &= ((ptr) = calloc((count), sizeof(double))) != NULL
    ALLOC(r->y, n); ALLOC(r->f, n); ALLOC(r->y_prev, n); ALLOC(r->cont1, n); ALLOC(r->cont2, n);
    for (int i = 0; i < NSTAGE; i++) ALLOC(r->K[i], n);
    ALLOC(r->Y, n); ALLOC(r->rhs, n); ALLOC(r->Ft, n); ALLOC(r->band, nb);
    ALLOC(r->inv_mass, n);
#undef ALLOC
    ok &= (r->fac = bk_band_factor_alloc(n, r->head.p1 - 1)) != NULL;
    if (!ok) { rodas_free(r); bk_err_nomem(err, NULL); return NULL; }
    for (size_t i = 0; i < n; i++) r->inv_mass[i] = 1.0 / ode->mass[i];
    return r;
}

static int eval_f(rodas *r, double t, const double *y, double *f)
{
    r->head.stats.force_evals++;
    if (r->head.ode.force(r->head.ode.ctx, t, y, f) < 0) return -1;
    for (size_t i = 0; i < r->head.n; i++) f[i] *= r->inv_mass[i];
    return 0;
}

static int rodas_reset(void *s, double t0, const double *q0)
{
    rodas *r = s;
    r->head.t = t0;
    r->h = r->head.opts.h0_s > 0 ? r->head.opts.h0_s : 1e-8;
    memcpy(r->y, q0, r->head.n * sizeof *r->y);
    r->have_interval = 0;
    return eval_f(r, t0, r->y, r->f);
}

/* Builds D/(h gamma) + H and factorizes it (physics/band.h); 0 on success. */
static int factorize(rodas *r, double h)
{
    r->head.stats.factorizations++;
    int rc = bk_band_factor_shifted(r->fac, r->band, 1.0 / (h * GAMMA), r->head.ode.mass);
    if (rc != 0) { /* not positive definite: LDL^T was tried too */
        r->head.stats.indefinite++;
        r->head.stats.factorizations++;
    }
    return rc < 0 ? -1 : 0;
}

static int solve(rodas *r, double *b_x)
{
    r->head.stats.solves++;
    return bk_band_factor_solve(r->fac, b_x);
}

/* One attempt at a step of size h from (t, y). Writes y_new into Y and
 * returns the scaled RMS error, or -1 (factorization failed) / -2 (non-finite). */
static double attempt(rodas *r, double h)
{
    const size_t n = r->head.n;
    if (factorize(r, h) < 0) return -1.0;
    for (int i = 0; i < NSTAGE; i++) {
        double *Ki = r->K[i];
        if (i == 0) {
            memcpy(r->rhs, r->f, n * sizeof *r->rhs);
        } else {
            const double *a = A[i];
            for (size_t k = 0; k < n; k++) {
                double v = r->y[k];
                for (int j = 0; j < i; j++) v += a[j] * r->K[j][k];
                r->Y[k] = v;
            }
            if (eval_f(r, r->head.t + ALPHA[i] * h, r->Y, r->rhs) < 0) return -2.0;
        }
        /* rhs is f = D^-1 F here; scale the whole stage equation by D */
        const double *c = C[i], inv_h = 1.0 / h, hg = h * GAMMA_I[i];
        for (size_t k = 0; k < n; k++) {
            double cs = 0.0;
            for (int j = 0; j < i; j++) cs += c[j] * r->K[j][k];
            Ki[k] = r->head.ode.mass[k] * (r->rhs[k] + cs * inv_h) + hg * r->Ft[k];
        }
        if (solve(r, Ki) < 0) return -1.0;
    }
    /* Y_6 is in r->Y; y_new = Y_6 + K_6 */
    double sum = 0.0;
    for (size_t k = 0; k < n; k++) {
        double ynew = r->Y[k] + r->K[5][k];
        double sc = r->head.opts.atol_m + r->head.opts.rtol * fmax(fabs(r->y[k]), fabs(ynew));
        double e = r->K[5][k] / sc;
        sum += e * e;
        r->Y[k] = ynew;
    }
    double err = sqrt(sum / (double)n);
    return isfinite(err) ? err : -2.0;
}

/* Takes one accepted step, never beyond t_limit. */
static bk_integ_status step(rodas *r, double t_limit, bk_err *err)
{
    const size_t n = r->head.n;
    r->head.stats.jac_evals++;
    if (r->head.ode.hessian(r->head.ode.ctx, r->head.t, r->y, r->band, r->Ft) < 0) {
        bk_err_set(err, "Hessian evaluation failed at t = %.9g s", r->head.t);
        return BK_INTEG_NONFINITE;
    }
    double facmax = 6.0;
    for (;;) {
        double h;
        int last;
        if (bk_integ_step_clip(&r->head, r->h, t_limit, &h, &last, err) != BK_INTEG_OK)
            return BK_INTEG_STEP_COLLAPSE;
        double e = attempt(r, h);
        if (e < 0.0) {  /* singular or non-finite: shorten hard and retry */
            r->head.stats.rejected++;
            r->h = 0.25 * h;
            facmax = 1.0;
            continue;
        }
        double fac = 0.9 * pow(fmax(e, 1e-10), -0.25);
        fac = fmin(facmax, fmax(0.2, fac));
        if (e > 1.0) {
            r->head.stats.rejected++;
            r->h = h * fmin(fac, 0.5);
            facmax = 1.0;
            continue;
        }
        /* accepted: keep the interval for dense output */
        memcpy(r->y_prev, r->y, n * sizeof *r->y);
        for (size_t k = 0; k < n; k++) {
            double c1 = 0.0, c2 = 0.0;
            for (int j = 0; j < 5; j++) {
                c1 += D1[j] * r->K[j][k];
                c2 += D2[j] * r->K[j][k];
            }
            r->cont1[k] = c1;
            r->cont2[k] = c2;
        }
        r->t_prev = r->head.t;
        memcpy(r->y, r->Y, n * sizeof *r->y);
        r->head.t = last ? t_limit : r->head.t + h;
        if (eval_f(r, r->head.t, r->y, r->f) < 0) {
            bk_err_set(err, "non-finite force at t = %.9g s", r->head.t);
            return BK_INTEG_NONFINITE;
        }
        r->have_interval = 1;
        r->head.stats.steps++;
        r->head.stats.h_last_s = h;
        if (r->head.stats.steps == 1 || h < r->head.stats.h_min_s) r->head.stats.h_min_s = h;
        /* a step cut short by t_limit says nothing about the next size */
        r->h = last ? fmax(r->h, h * fac) : h * fac;
        return BK_INTEG_OK;
    }
}

static void dense(const rodas *r, double t, double *q)
{
    double s = (t - r->t_prev) / (r->head.t - r->t_prev), s1 = 1.0 - s;
    for (size_t k = 0; k < r->head.n; k++)
        q[k] = s1 * r->y_prev[k] + s * (r->y[k] + s1 * (r->cont1[k] + s * r->cont2[k]));
}

static bk_integ_status rodas_step(void *s, double t_out, double t_limit, bk_err *err)
{
    (void)t_out; /* dense output covers t_out; steps only stop at t_limit */
    return step(s, t_limit, err);
}

static void rodas_interpolate(const void *s, double t, double *q_out)
{
    const rodas *r = s;
    if (t == r->head.t || !r->have_interval || t < r->t_prev)
        memcpy(q_out, r->y, r->head.n * sizeof *q_out);
    else
        dense(r, t, q_out);
}

const bk_integrator_type bk_integrator_rodas4 = {.alloc = rodas_alloc, .free = rodas_free, .reset = rodas_reset, .step = rodas_step,
                                                 .interpolate = rodas_interpolate};
