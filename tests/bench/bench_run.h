/* bench_run: one timed run of a scene with any stepper, shared by the
 * work-precision benchmark, the cost-against-N table and the stress matrix.
 * A stepper is anything with the bk_integrator calling convention (buckle's
 * own integrators, or the CVODE peer of bench_cvode.h), so every method is
 * driven by the same loop: the same output times, the same landing on the
 * piston stop, the same work per output. SI units throughout. */
#ifndef BENCH_RUN_H
#define BENCH_RUN_H

#include <stddef.h>

#include "physics/integrate.h"
#include "physics/model.h"
#include "physics/protocol.h"

typedef struct bench_stepper {
    void *state;
    int (*reset)(void *state, double t0_s, const double *q0);
    bk_integ_status (*advance)(void *state, double t_out_s, double t_limit_s, double *q_out, bk_err *err);
    const bk_integ_stats *(*stats)(const void *state);
    void (*free)(void *state);
} bench_stepper;

/* Builds the stepper called `method` on ode; returns 0 or -1 with err. */
typedef int (*bench_stepper_make)(const char *method, const bk_ode *ode, const bk_integ_opts *o,
                                  bench_stepper *s, bk_err *err);

/* buckle's integrator table (rodas4, gsl-*). */
int bench_stepper_buckle(const char *method, const bk_ode *ode, const bk_integ_opts *o, bench_stepper *s,
                         bk_err *err);

#define BENCH_MAX_SNAP 4

typedef struct bench_scene {
    char name[64];
    bk_model model;
    bk_protocol_params proto;
    double *r_init;          /* 2(N+1) bead coordinates, m (owned) */
    double t_end_s;
    size_t n_out;
    double *t_out_s;         /* sorted output times, the last is t_end_s (owned) */
    size_t n_snap;
    size_t snap_idx[BENCH_MAX_SNAP]; /* indices into t_out_s of the Table I snapshot times */
} bench_scene;

/* The paper's filament (L 0.29 m, 4 mm x 100 um, E 2.5 GPa, c 9.1 N s/m^2) with N
 * segments, A0 = 1 mm first clamped mode, compressed at v0 until stop_disp; outputs
 * at 60 frames/s plus the snapshot times. */
int bench_scene_paper(bench_scene *sc, const char *name, size_t N, double v0_m_s, double stop_disp_m,
                      double t_end_s, const double *snap_s, size_t n_snap, bk_err *err);
/* Replaces the output times by t (n sorted, last = t_end); snapshots are the
 * outputs nearest to snap_s. */
int bench_scene_set_outputs(bench_scene *sc, const double *t, size_t n, const double *snap_s, size_t n_snap,
                            bk_err *err);
void bench_scene_free(bench_scene *sc);

/* Called at every output with the state there (not timed as method work,
 * but inside the wall clock: keep it cheap). Returns 0, or -1 to stop. */
typedef int (*bench_output_fn)(void *ctx, const bk_protocol *p, size_t k, double t_s, const double *q);

typedef struct bench_result {
    bk_integ_status status;
    char msg[512];
    size_t n_done;           /* outputs reached */
    double t_reached_s;      /* last output time reached */
    bk_integ_stats stats;
    double wall_s;           /* setup + integration + outputs */
} bench_result;

/* Runs the scene with `method`. Returns 0 when the run could start (then
 * res->status says how it ended), -1 when the scene was refused (err). */
int bench_run(const bench_scene *sc, const char *method, bench_stepper_make make, const bk_integ_opts *o,
              bench_output_fn out, void *ctx, bench_result *res, bk_err *err);

/* A recorded run: the state at every output, kept with its protocol so beads
 * and forces can be measured after the clock stopped. */
typedef struct bench_trace {
    bk_protocol *proto;
    size_t dim, nc, n_out;
    const double *t_s;
    double *q;               /* n_out x dim */
    bench_result res;
} bench_trace;

int bench_trace_alloc(bench_trace *tr, const bench_scene *sc, bk_err *err);
void bench_trace_free(bench_trace *tr);
/* bench_run into tr (and a copy of the protocol for the measurements). */
int bench_trace_run(bench_trace *tr, const bench_scene *sc, const char *method, bench_stepper_make make,
                    const bk_integ_opts *o, bk_err *err);
/* Bead coordinates at output k into r (2(N+1)). */
void bench_trace_beads(const bench_trace *tr, size_t k, double *r);

typedef struct bench_errors {
    double pos_final_m;      /* largest bead distance at t_end */
    double pos_snap_m;       /* largest bead distance over the snapshot times (t_end included) */
    double force_rel;        /* largest |dF|/|F_ref| of either clamp over all outputs */
    double kappaL_abs;       /* largest |kappaL - kappaL_ref| at the snapshots (NaN if undefined) */
} bench_errors;

/* Errors of tr against ref (same scene, both complete). */
void bench_trace_compare(const bench_trace *tr, const bench_trace *ref, const bench_scene *sc, bench_errors *e);

/* Largest distance between corresponding beads of a and b (n beads). */
double bench_max_dist_m(const double *a, const double *b, size_t n_beads);

#endif
