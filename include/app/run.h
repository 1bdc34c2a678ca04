/* run: turns a scene into a simulation, plans its output times, runs it and
 * writes run.txt, forces.csv, kappa.csv and shapes/ (frames: see pipeline). */
#ifndef BK_APP_RUN_H
#define BK_APP_RUN_H

#include <signal.h>
#include <stddef.h>

#include "app/scene.h"
#include "physics/integrate.h"
#include "physics/model.h"
#include "physics/protocol.h"

/* what happens at an output time: a CSV row, a frame, a shape file; LOG marks
 * the extra log-spaced times */
enum { BK_OUT_ROW = 1, BK_OUT_FRAME = 2, BK_OUT_SHAPE = 4, BK_OUT_LOG = 8 };

typedef struct bk_run_plan {
    size_t n;
    double *t_s;            /* sorted, unique output times */
    unsigned char *flags;   /* BK_OUT_* per time */
} bk_run_plan;

/* Model, protocol, initial beads (malloc'd, 2(N+1)) and integrator options of a scene.
 * With protocol.kind = trajectory the samples follow the beads in the same
 * block and pp points into it: keep *r_init until the last bk_sim_alloc.
 * pp->traj_t0_s is camera.t_offset. */
int bk_run_setup(const bk_scene *s, bk_model *m, bk_protocol_params *pp, double **r_init,
                 bk_integ_opts *opts, bk_err *err);
int bk_run_plan_build(const bk_scene *s, bk_run_plan *plan, bk_err *err);
void bk_run_plan_free(bk_run_plan *plan);

typedef struct bk_run_opts {
    const char *out_dir;    /* NULL: the scene's, else out/<name> */
    int quiet;              /* no progress bar */
    volatile sig_atomic_t *interrupt;
    const char *command;    /* the command line, for run.txt; NULL: none */
} bk_run_opts;

/* Checks, before any simulation, that a requested movie can be made (ffmpeg). */
int bk_run_movie_check(const bk_scene *s, bk_err *err);

/* Every check a run makes before simulating (the output plan: times
 * against t_end, shapes/ names; the movie); bad input, exit 2. */
int bk_run_check(const bk_scene *s, bk_err *err);

/* run.txt's comment with the run's largest |tension| over every output, N:
 * the colour scale of the frames when render.force_max = 0, read back by
 * the figures so that they colour the same tension the same way. */
#define BK_RUN_TENSION_MAX_KEY "tension_max_N"

/* That value from DIR/run.txt; 0 with *fmax_N = 0 when run.txt has none
 * (a run of an older buckle), -1 when run.txt cannot be read. */
int bk_run_record_tension_max(const char *dir, double *fmax_N, bk_err *err);

/* The largest |tension| over every output of the scene's run (as run.txt
 * records it), by a simulation of the physics only, with the same output
 * times as `buckle run` and so the same number: for `buckle compare`,
 * whose own times are the camera's. */
int bk_run_tension_max(const bk_scene *s, double *fmax_N, bk_err *err);

/* Runs the scene into its folder, after removing an earlier run's outputs
 * there (forces.csv, kappa.csv, run.txt, shapes/shape_t*.csv,
 * frames/frame_*.png; other files are kept); 0 on success, -1 with a message (outputs so far kept whole). */
int bk_run_execute(const bk_scene *s, const bk_run_opts *ro, bk_err *err);

#endif
