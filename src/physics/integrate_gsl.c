/* integrate_gsl: GSL odeiv2 steppers behind the project's integrator
 * interface, as references and baselines (dense Jacobian, so implicit GSL
 * steppers cost O(N^3) per factorization: that is the point of comparing).
 * Steps are shortened to land on output times (GSL has no dense output). */
#include "physics/integrate.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct gsl_wrap {
    bk_integ_head head;   /* first: t, counts, system, options, sizes (integrate.h) */
    double h;
    double *y, *F, *band, *Ft;
    gsl_odeiv2_system sys;
    /* msbdf needs its driver; the driver owns step, control and evolve, and
     * the loop below calls evolve_apply itself so it can stop between steps */
    gsl_odeiv2_driver *driver;
    gsl_odeiv2_step *step;
    gsl_odeiv2_control *control;
    gsl_odeiv2_evolve *evolve;
} gsl_wrap;

static int gw_func(double t, const double y[], double f[], void *params)
{
    gsl_wrap *w = params;
    w->head.stats.force_evals++;
    if (w->head.ode.force(w->head.ode.ctx, t, y, f) < 0) return GSL_EBADFUNC;
    for (size_t i = 0; i < w->head.n; i++) f[i] /= w->head.ode.mass[i];
    return GSL_SUCCESS;
}

/* dfdy = -D^-1 H, expanded from the band to GSL's dense row-major matrix. */
static int gw_jac(double t, const double y[], double *dfdy, double dfdt[], void *params)
{
    gsl_wrap *w = params;
    const size_t n = w->head.n, p1 = w->head.p1;
    w->head.stats.jac_evals++;
    if (w->head.ode.hessian(w->head.ode.ctx, t, y, w->band, w->Ft) < 0) return GSL_EBADFUNC;
    memset(dfdy, 0, n * n * sizeof *dfdy);
    for (size_t c = 0; c < n; c++)
        for (size_t j = 0; j < p1 && c + j < n; j++) {
            double h = w->band[c * p1 + j];
            size_t r = c + j;
            dfdy[r * n + c] = -h / w->head.ode.mass[r];
            dfdy[c * n + r] = -h / w->head.ode.mass[c];
        }
    for (size_t i = 0; i < n; i++) dfdt[i] = w->Ft[i] / w->head.ode.mass[i];
    return GSL_SUCCESS;
}

static const gsl_odeiv2_step_type *step_type(const char *name)
{
    if (strcmp(name, "gsl-msbdf") == 0) return gsl_odeiv2_step_msbdf;
    if (strcmp(name, "gsl-rk8pd") == 0) return gsl_odeiv2_step_rk8pd;
    if (strcmp(name, "gsl-rkf45") == 0) return gsl_odeiv2_step_rkf45;
    if (strcmp(name, "gsl-rk4imp") == 0) return gsl_odeiv2_step_rk4imp;
    if (strcmp(name, "gsl-bsimp") == 0) return gsl_odeiv2_step_bsimp;
    return NULL;
}

static void gw_free(void *s)
{
    gsl_wrap *w = s;
    if (!w) return;
    if (w->driver) gsl_odeiv2_driver_free(w->driver);
    free(w->y); free(w->F); free(w->band); free(w->Ft);
    free(w);
}

static void *gw_alloc(const bk_ode *ode, const bk_integ_opts *opts, const char *name, bk_err *err)
{
    const gsl_odeiv2_step_type *T = step_type(name);
    if (!T) { bk_err_set(err, "unknown GSL stepper \"%s\"", name); return NULL; }
    gsl_wrap *w = bk_integ_state_alloc(sizeof *w, ode, opts, err);
    if (!w) return NULL;
    w->y = calloc(w->head.n, sizeof *w->y);
    w->F = calloc(w->head.n, sizeof *w->F);
    w->Ft = calloc(w->head.n, sizeof *w->Ft);
    w->band = calloc(w->head.n * w->head.p1, sizeof *w->band);
    w->sys = (gsl_odeiv2_system){gw_func, gw_jac, w->head.n, w};
    /* the same weights as rodas4: atol + rtol |y| (no derivative term) */
    w->driver = gsl_odeiv2_driver_alloc_standard_new(&w->sys, T, opts->h0_s > 0 ? opts->h0_s : 1e-8,
                                                     opts->atol_m, opts->rtol, 1.0, 0.0);
    if (!w->y || !w->F || !w->Ft || !w->band || !w->driver) {
        gw_free(w);
        bk_err_nomem(err, NULL);
        return NULL;
    }
    w->step = w->driver->s;
    w->control = w->driver->c;
    w->evolve = w->driver->e;
    return w;
}

static int gw_reset(void *s, double t0, const double *q0)
{
    gsl_wrap *w = s;
    w->head.t = t0;
    w->h = w->head.opts.h0_s > 0 ? w->head.opts.h0_s : 1e-8;
    memcpy(w->y, q0, w->head.n * sizeof *w->y);
    gsl_odeiv2_evolve_reset(w->evolve);
    gsl_odeiv2_step_reset(w->step);
    return 0;
}

/* One step of GSL's evolve towards t_out: GSL's steppers have no dense
 * output of their own here, so they land on every output time. */
static bk_integ_status gw_step(void *s, double t_out, double t_limit, bk_err *err)
{
    gsl_wrap *w = s;
    if (t_out > t_limit) t_out = t_limit;
    if (w->head.opts.hmax_s > 0 && w->h > w->head.opts.hmax_s) w->h = w->head.opts.hmax_s;
    int rc = gsl_odeiv2_evolve_apply(w->evolve, w->control, w->step, &w->sys, &w->head.t, t_out, &w->h, w->y);
    if (rc != GSL_SUCCESS) {
        bk_err_set(err, "GSL %s failed at t = %.9g s: %s", w->step->type->name, w->head.t, gsl_strerror(rc));
        return rc == GSL_EBADFUNC ? BK_INTEG_NONFINITE : BK_INTEG_FAILED;
    }
    w->head.stats.steps = (long)w->evolve->count;
    w->head.stats.rejected = (long)w->evolve->failed_steps;
    w->head.stats.h_last_s = w->h;
    return BK_INTEG_OK;
}

static void gw_interpolate(const void *s, double t, double *q_out)
{
    const gsl_wrap *w = s;
    (void)t; /* the steps land on t */
    memcpy(q_out, w->y, w->head.n * sizeof *q_out);
}

const bk_integrator_type bk_integrator_gsl = {.alloc = gw_alloc, .free = gw_free, .reset = gw_reset, .step = gw_step,
                                              .interpolate = gw_interpolate};
