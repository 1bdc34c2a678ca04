/* integrate: the method table and the thin dispatch layer in front of it
 * (see include/physics/integrate.h). Each method lives in its own file. */
#include "physics/integrate.h"

#include "base/clock.h"

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The registry: one row per name a user can give integrator.method. */
typedef struct method_row {
    const char *name;
    const bk_integrator_type *type;
    const char *doc;
} method_row;

/* X(name, type, doc): the one list both tables below are made from */
#define METHODS(X)                                                                                        \
    X("bdf", &bk_integrator_bdf,                                                                           \
      "variable-order BDF 1-6, modified Newton on the band LDL^T, dense output from its history (default)") \
    X("rodas4", &bk_integrator_rodas4,                                                                     \
      "Rosenbrock RODAS4, order 4(3), L-stable, banded Cholesky, order-3 dense output")                    \
    X("gsl-msbdf", &bk_integrator_gsl, "GSL's variable-order BDF with a dense analytic Jacobian (reference)") \
    X("gsl-rk8pd", &bk_integrator_gsl, "GSL's explicit Runge-Kutta Prince-Dormand 8(9) (reference)")        \
    X("gsl-rkf45", &bk_integrator_gsl, "GSL's explicit Runge-Kutta-Fehlberg 4(5) (reference)")              \
    X("gsl-rk4imp", &bk_integrator_gsl, "GSL's implicit Gauss 4th order with a dense Jacobian (reference)") \
    X("gsl-bsimp", &bk_integrator_gsl, "GSL's implicit Bulirsch-Stoer (Bader-Deuflhard) (reference)")
#define ROW(name, type, doc) {name, type, doc},
#define NAME(name, type, doc) name,
static const method_row registry[] = {METHODS(ROW)};
static const char *const names[] = {METHODS(NAME) NULL};
#define N_METHODS (sizeof registry / sizeof registry[0])

struct bk_integrator {
    const bk_integrator_type *type;
    const char *name;
    void *state;
    bk_integ_opts opts;
    double wall0_s;
};

const char *const *bk_integrator_names(void) { return names; }

static const method_row *find_row(const char *name)
{
    for (size_t i = 0; i < N_METHODS; i++)
        if (strcmp(registry[i].name, name) == 0) return &registry[i];
    return NULL;
}

const char *bk_integrator_doc(const char *name)
{
    const method_row *r = find_row(name);
    return r ? r->doc : NULL;
}

#define BK_OPTION_STRUCT bk_integ_opts
const bk_option bk_integ_option_table[] = {
#include "physics/integrate_options.def"
};
const size_t bk_integ_option_count = sizeof bk_integ_option_table / sizeof bk_integ_option_table[0];

void bk_integ_opts_default(bk_integ_opts *o)
{
    memset(o, 0, sizeof *o);
    bk_err e;
    /* the table's defaults are valid by construction (tests/test_integrate.c) */
    if (bk_options_defaults(bk_integ_option_table, bk_integ_option_count, o, &e) < 0) abort();
    o->hmax_s = 0.0;
    o->hmin_s = 1e-14;
}

bk_integrator *bk_integrator_alloc(const char *name, const bk_ode *ode, const bk_integ_opts *opts,
                                   bk_err *err)
{
    const method_row *row = find_row(name);
    if (!row) {
        char known[256] = "";
        for (size_t k = 0; k < N_METHODS; k++)
            snprintf(known + strlen(known), sizeof known - strlen(known), "%s%s", k ? ", " : "", registry[k].name);
        bk_err_input(err, "unknown integrator \"%s\" (known: %s)", name, known);
        return NULL;
    }
    bk_integrator *it = bk_calloc(1, sizeof *it, err, "the integrator");
    if (!it) return NULL;
    it->type = row->type;
    it->name = row->name;
    it->opts = *opts;
    it->state = row->type->alloc(ode, opts, name, err);
    if (!it->state) { free(it); return NULL; }
    return it;
}

void bk_integrator_free(bk_integrator *it)
{
    if (!it) return;
    it->type->free(it->state);
    free(it);
}

int bk_integrator_reset(bk_integrator *it, double t0, const double *q0)
{
    it->wall0_s = bk_clock_s();
    return it->type->reset(it->state, t0, q0);
}

bk_integ_status bk_integrator_advance(bk_integrator *it, double t_out, double t_limit, double *q_out,
                                      bk_err *err)
{
    const bk_integ_opts *o = &it->opts;
    const bk_integ_head *head = it->state; /* the state's first member */
    const bk_integ_stats *st = &head->stats;
    if (t_out > t_limit) t_out = t_limit;
    double t;
    while ((t = head->t) < t_out) {
        if (o->interrupt && *o->interrupt) {
            bk_err_set(err, "interrupted at t = %.9g s", t);
            return BK_INTEG_INTERRUPTED;
        }
        if (st->steps >= o->max_steps) {
            bk_err_set(err, "step budget of %ld steps exhausted at t = %.9g s", o->max_steps, t);
            return BK_INTEG_MAX_STEPS;
        }
        if (o->wall_cap_s > 0 && bk_clock_s() - it->wall0_s > o->wall_cap_s) {
            bk_err_set(err, "wall-clock cap of %g s reached at t = %.9g s", o->wall_cap_s, t);
            return BK_INTEG_TIME_CAP;
        }
        bk_integ_status s = it->type->step(it->state, t_out, t_limit, err);
        if (s != BK_INTEG_OK) return s;
        double t_new = head->t;
        if (t_new < t_out && st->h_last_s < o->hmin_s) {
            bk_err_set(err, "step size collapsed to %.3g s at t = %.9g s", st->h_last_s, t_new);
            return BK_INTEG_STEP_COLLAPSE;
        }
    }
    it->type->interpolate(it->state, t_out, q_out);
    return BK_INTEG_OK;
}

void *bk_integ_state_alloc(size_t size, const bk_ode *ode, const bk_integ_opts *opts, bk_err *err)
{
    bk_integ_head *h = calloc(1, size);
    if (!h) {
        bk_err_nomem(err, NULL);
        return NULL;
    }
    h->ode = *ode;
    h->opts = *opts;
    h->n = ode->dim;
    h->p1 = ode->half_bw + 1;
    return h;
}

bk_integ_status bk_integ_step_clip(const bk_integ_head *s, double h_want, double t_limit, double *h,
                                   int *last, bk_err *err)
{
    double hh = h_want;
    if (s->opts.hmax_s > 0 && hh > s->opts.hmax_s) hh = s->opts.hmax_s;
    *last = 0;
    if (s->t + hh >= t_limit || s->t + 1.01 * hh >= t_limit) {
        hh = t_limit - s->t;
        *last = 1;
    }
    *h = hh;
    if (hh < s->opts.hmin_s) {
        bk_err_set(err, "step size collapsed to %.3g s at t = %.9g s", hh, s->t);
        return BK_INTEG_STEP_COLLAPSE;
    }
    return BK_INTEG_OK;
}

const bk_integ_stats *bk_integrator_stats(const bk_integrator *it)
{
    return &((const bk_integ_head *)it->state)->stats;
}
const char *bk_integrator_name(const bk_integrator *it) { return it->name; }

const char *bk_integ_status_str(bk_integ_status s)
{
    switch (s) {
    case BK_INTEG_OK: return "ok";
    case BK_INTEG_INTERRUPTED: return "interrupted";
    case BK_INTEG_STEP_COLLAPSE: return "step size collapsed";
    case BK_INTEG_MAX_STEPS: return "step budget exhausted";
    case BK_INTEG_NONFINITE: return "non-finite state (NaN or Inf)";
    case BK_INTEG_TIME_CAP: return "wall-clock cap reached";
    case BK_INTEG_FAILED: return "failed";
    }
    return "?";
}
