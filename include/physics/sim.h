/* sim: one simulation: model + protocol + integrator, advanced to output
 * times across the protocol's breakpoints, and measured into snapshots.
 * This is the physics core's entry point for the command line, the tests,
 * the fit and the ensemble. */
#ifndef BK_PHYSICS_SIM_H
#define BK_PHYSICS_SIM_H

#include "physics/analysis.h"
#include "physics/integrate.h"
#include "physics/model.h"
#include "physics/protocol.h"
#include "physics/snapshot.h"

typedef struct bk_sim bk_sim;

bk_sim *bk_sim_alloc(const bk_model *m, const bk_protocol_params *pp, const double *r_init,
                     const char *integrator, const bk_integ_opts *opts, bk_err *err);
void bk_sim_free(bk_sim *s);

/* Advances to t_s (>= the current output time). */
bk_integ_status bk_sim_advance(bk_sim *s, double t_s, bk_err *err);

double bk_sim_time(const bk_sim *s);
/* Bead coordinates at the current output time, 2(N+1). */
const double *bk_sim_beads(const bk_sim *s);
const bk_protocol *bk_sim_protocol(const bk_sim *s);
const bk_integrator *bk_sim_integrator(const bk_sim *s);

/* Fills snap (n_beads = N+1) at the current time; the inflection search runs
 * only when want_kappa. */
void bk_sim_snapshot(bk_sim *s, bk_snapshot *snap, int want_kappa, bk_measure measure);

#endif
