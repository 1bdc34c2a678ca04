/* integrate: the method table and the thin dispatch layer in front of it
 * (see include/physics/integrate.h). Each method lives in its own file. */
#include "physics/integrate.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const bk_integrator_type *const methods[] = {&bk_integrator_rodas4, &bk_integrator_gsl};

static const char *const names[] = {"rodas4", "gsl-msbdf", "gsl-rk8pd", "gsl-rkf45", "gsl-rk4imp",
                                    "gsl-bsimp", NULL};

struct bk_integrator {
    const bk_integrator_type *type;
    const char *name;
    void *state;
};

const char *const *bk_integrator_names(void) { return names; }

void bk_integ_opts_default(bk_integ_opts *o)
{
    memset(o, 0, sizeof *o);
    o->rtol = 1e-6;
    o->atol_m = 1e-7;
    o->h0_s = 1e-8;
    o->hmax_s = 0.0;
    o->hmin_s = 1e-14;
    o->max_steps = 10000000;
}

static const bk_integrator_type *find_type(const char *name)
{
    if (strcmp(name, "rodas4") == 0) return methods[0];
    if (strncmp(name, "gsl-", 4) == 0) return methods[1];
    return NULL;
}

bk_integrator *bk_integrator_alloc(const char *name, const bk_ode *ode, const bk_integ_opts *opts,
                                   bk_err *err)
{
    size_t i = 0;
    while (names[i] && strcmp(names[i], name) != 0) i++;
    const bk_integrator_type *type = names[i] ? find_type(name) : NULL;
    if (!type) {
        char known[256] = "";
        for (size_t k = 0; names[k]; k++)
            snprintf(known + strlen(known), sizeof known - strlen(known), "%s%s", k ? ", " : "", names[k]);
        bk_err_set(err, "unknown integrator \"%s\" (known: %s)", name, known);
        return NULL;
    }
    bk_integrator *it = calloc(1, sizeof *it);
    if (!it) { bk_err_set(err, "out of memory"); return NULL; }
    it->type = type;
    it->name = names[i];
    it->state = type->alloc(ode, opts, name, err);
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
    return it->type->reset(it->state, t0, q0);
}

bk_integ_status bk_integrator_advance(bk_integrator *it, double t_out, double t_limit, double *q_out,
                                      bk_err *err)
{
    return it->type->advance(it->state, t_out, t_limit, q_out, err);
}

const bk_integ_stats *bk_integrator_stats(const bk_integrator *it) { return it->type->stats(it->state); }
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
