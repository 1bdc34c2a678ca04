/* ensemble: many members of one scene, each with its own seeded random
 * perturbation of the initial shape, run in parallel as ordinary runs
 * (DIR/member_NNNN/), and the distribution of kappa_eff L and of the clamp
 * forces at the scene's snapshot times (output.shapes_at). */
#ifndef BK_APP_ENSEMBLE_H
#define BK_APP_ENSEMBLE_H

#include <signal.h>

#include "app/scene.h"

/* Most members of one ensemble (each is a run folder). */
#define BK_ENSEMBLE_MAX_MEMBERS 1000000

typedef struct bk_ensemble_opts {
    long members;          /* M */
    long seed;             /* member k uses initial.seed = seed + k */
    double perturb_m;      /* perturbation amplitude (initial.perturb) */
    long perturb_modes;    /* modes in the perturbation (initial.perturb_modes) */
    int jobs;              /* worker threads; results do not depend on it */
    const char *dir;       /* ensemble folder */
    int quiet;
    int frames;            /* render each member's frames (default off) */
    volatile sig_atomic_t *interrupt;
} bk_ensemble_opts;

/* Runs the members and then collects them. */
int bk_ensemble_run(const bk_scene *s, const bk_ensemble_opts *eo, bk_err *err);

/* Aggregates dir/member_* (each a finished run) into dir/ensemble.csv at the
 * given times (if n_times = 0, the times in the members' run.txt shapes_at). */
int bk_ensemble_collect(const char *dir, const double *times, size_t n_times, bk_err *err);

#endif
