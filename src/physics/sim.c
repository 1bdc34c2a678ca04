/* sim: drives one run across breakpoints and fills snapshots
 * (see include/physics/sim.h). */
#include "physics/sim.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

struct bk_sim {
    bk_protocol *proto;
    bk_integrator *integ;
    size_t nc;
    double t;
    double *q, *r, *g, *pos;
};

void bk_sim_free(bk_sim *s)
{
    if (!s) return;
    bk_integrator_free(s->integ);
    bk_protocol_free(s->proto);
    free(s->q); free(s->r); free(s->g); free(s->pos);
    free(s);
}

bk_sim *bk_sim_alloc(const bk_model *m, const bk_protocol_params *pp, const double *r_init,
                     const char *integrator, const bk_integ_opts *opts, bk_err *err)
{
    bk_sim *s = bk_calloc(1, sizeof *s, err, NULL);
    if (!s) return NULL;
    s->proto = bk_protocol_alloc(m, pp, r_init, err);
    if (!s->proto) { bk_sim_free(s); return NULL; }
    s->nc = 2 * (m->n_seg + 1);
    size_t dim = bk_protocol_dim(s->proto);
    s->q = calloc(dim, sizeof *s->q);
    s->r = calloc(s->nc, sizeof *s->r);
    s->g = calloc(s->nc, sizeof *s->g);
    s->pos = calloc(m->n_seg + 1, sizeof *s->pos);
    if (!s->q || !s->r || !s->g || !s->pos) { bk_err_nomem(err, NULL); bk_sim_free(s); return NULL; }
    s->integ = bk_integrator_alloc(integrator, bk_protocol_ode(s->proto), opts, err);
    if (!s->integ) { bk_sim_free(s); return NULL; }
    bk_protocol_state_init(s->proto, s->q);
    if (bk_integrator_reset(s->integ, 0.0, s->q) < 0) {
        bk_err_set(err, "the initial shape gives a non-finite force");
        bk_sim_free(s);
        return NULL;
    }
    bk_protocol_beads(s->proto, 0.0, s->q, s->r);
    return s;
}

bk_integ_status bk_sim_advance(bk_sim *s, double t_s, bk_err *err)
{
    /* Never step across a breakpoint (the piston starts or stops: dF/dt
     * jumps): land on each one passed exactly, then go on to the next. */
    double bp[2];
    const size_t nbp = bk_protocol_breakpoints(s->proto, bp);
    double limit = 1e300;
    bk_integ_status st;
    for (size_t i = 0; i < nbp; i++) {
        if (bp[i] <= s->t) continue;
        if (t_s <= bp[i]) { limit = bp[i]; break; }
        st = bk_integrator_advance(s->integ, bp[i], bp[i], s->q, err);
        if (st != BK_INTEG_OK) return st;
        s->t = bp[i];
    }
    st = bk_integrator_advance(s->integ, t_s, limit, s->q, err);
    if (st != BK_INTEG_OK) return st;
    s->t = t_s;
    bk_protocol_beads(s->proto, t_s, s->q, s->r);
    return BK_INTEG_OK;
}

double bk_sim_time(const bk_sim *s) { return s->t; }
const double *bk_sim_beads(const bk_sim *s) { return s->r; }
const bk_protocol *bk_sim_protocol(const bk_sim *s) { return s->proto; }
const bk_integrator *bk_sim_integrator(const bk_sim *s) { return s->integ; }

void bk_sim_snapshot(bk_sim *s, bk_snapshot *snap, int want_kappa, bk_measure measure)
{
    const bk_model *m = bk_protocol_model(s->proto);
    const size_t nb = m->n_seg + 1;
    snap->t_s = s->t;
    memcpy(snap->r_m, s->r, 2 * nb * sizeof *s->r);
    bk_model_tension(m, s->r, snap->tension_N);
    bk_protocol_clamp_forces(s->proto, s->r, s->g, snap->force0_N, snap->forceN_N);
    snap->disp_m = bk_protocol_displacement(s->proto, s->r);
    bk_model_energy(m, s->r, &snap->V_E_J, &snap->V_B_J);
    double ymax = 0.0;
    for (size_t n = 0; n < nb; n++) ymax = fmax(ymax, fabs(s->r[2 * n + 1]));
    snap->ymax_m = ymax;
    snap->has_kappa = want_kappa;
    snap->n_inflect = 0;
    snap->kappaL = snap->kappaL_se = snap->kappaL_sd = NAN;
    if (!want_kappa) return;
    size_t first, last;
    bk_protocol_interior(s->proto, &first, &last);
    size_t k = bk_inflections_find(s->r, nb, first, last, measure, snap->inflect_m, s->pos, snap->cap_inflect);
    if (k > snap->cap_inflect) k = snap->cap_inflect;
    snap->n_inflect = k;
    bk_kappa kap = bk_kappa_from_positions(s->pos, k, m->length_m);
    snap->kappaL = kap.kappaL;
    snap->kappaL_se = kap.kappaL_se;
    snap->kappaL_sd = kap.kappaL_sd;
}
