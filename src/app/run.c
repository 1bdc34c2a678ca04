/* run: scene -> simulation -> output files (see include/app/run.h). */
#include "base/clock.h"
#include "app/run.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "base/outfile.h"
#include "base/util.h"
#include "app/movie.h"
#include "app/pipeline.h"
#include "app/snapstore.h"
#include "render/trace.h"
#include "io/rundir.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "physics/theory.h"
#include "app/shape_csv.h"
#include "app/tracked_shape.h"
#include "io/trajectory.h"

int bk_run_setup(const bk_scene *s, bk_model *m, bk_protocol_params *pp, double **r_init,
                 bk_integ_opts *opts, bk_err *err)
{
    size_t N = (size_t)s->filament.N;
    bk_model_init_filament(m, &s->filament);
    *pp = s->proto;
    bk_protocol_params_resolve(pp, m);
    *opts = s->integ;
    double *r = malloc(2 * (N + 1) * sizeof *r);
    if (!r) return bk_err_nomem(err, NULL);
    int rc = 0;
    if (s->shape == BK_SHAPE_MODE1) {
        rc = bk_shape_modes(N, s->filament.L_m, &s->A0_m, 1, r, err);
    } else if (s->shape == BK_SHAPE_MODES) {
        rc = bk_shape_modes(N, s->filament.L_m, s->modes_m.v, s->modes_m.n, r, err);
    } else if (s->shape == BK_SHAPE_TRACKED) {
        rc = bk_tracked_shape_read(s->tracked, N, s->filament.L_m, r, NULL, 1, err);
    } else {
        double *pts;
        size_t np;
        rc = bk_shape_csv_read(s->csv, s->filament.L_m, &pts, &np, err);
        if (rc == 0) {
            rc = bk_shape_from_polyline(N, pts, np, r, err);
            free(pts);
        }
    }
    if (rc == 0 && s->perturb_m != 0.0)
        rc = bk_shape_perturb(N, s->filament.L_m, s->perturb_m, (size_t)s->perturb_modes, (unsigned long)s->seed, r, err);
    if (rc < 0) { free(r); return bk_err_prefix(err, "initial shape"); }
    if (s->proto.kind == BK_PROTO_TRAJECTORY) {
        /* the samples ride in the beads' block, which the caller keeps
         * until its last bk_sim_alloc (the protocol copies them) */
        double *t, *d, *grown;
        size_t n, nc = 2 * (N + 1);
        if (bk_trajectory_read(s->trajectory, &t, &d, &n, err) < 0) {
            free(r);
            return bk_err_prefix(err, "protocol.trajectory");
        }
        grown = realloc(r, (nc + 2 * n) * sizeof *r);
        if (!grown) { free(r); free(t); free(d); return bk_err_nomem(err, "the trajectory"); }
        r = grown;
        memcpy(r + nc, t, n * sizeof *t);
        memcpy(r + nc + n, d, n * sizeof *d);
        free(t);
        free(d);
        pp->traj_t_s = r + nc;
        pp->traj_d_m = r + nc + n;
        pp->traj_n = n;
    }
    pp->traj_t0_s = s->camera.t_offset_s;
    *r_init = r;
    return 0;
}

static int cmp_time(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Two planned times are one output when they differ by rounding only (a
 * frame at 1998/60 s and shapes_at = 33.3 s): 1e-12 relative, and never by
 * as much as the shapes/ names' 1 ns, so that distinct requested times stay
 * distinct outputs, also near t = 0 (an output at 1e-10 s is not t = 0). */
static int plan_same(double a_s, double b_s)
{
    double d = fabs(a_s - b_s);
    return d <= 1e-12 * fmax(fabs(a_s), fabs(b_s)) && d < 0.5 * BK_RUNDIR_SHAPE_RES_S;
}

int bk_run_plan_build(const bk_scene *s, bk_run_plan *plan, bk_err *err)
{
    size_t nrow = (size_t)floor(s->proto.t_end_s * s->fps * (1 + 1e-12)) + 1;
    double frame_rate = s->fps * s->slowmo;
    size_t nframe = !s->frames ? 0
                    : s->frames_at_s.n ? s->frames_at_s.n
                                       : (size_t)floor(s->proto.t_end_s * frame_rate * (1 + 1e-12)) + 1;
    size_t nlog = 0;
    if (s->log_per_decade > 0 && s->log_t_min_s < s->proto.t_end_s)
        nlog = (size_t)ceil(log10(s->proto.t_end_s / s->log_t_min_s) * (double)s->log_per_decade) + 1;
    if (nrow > 100000000 || nframe > 100000000)
        return bk_err_input(err, "t_end * fps = %zu outputs (%zu frames) is too many", nrow, nframe);
    size_t cap = nrow + nframe + nlog + s->shapes_at_s.n + 1;
    double (*pairs)[2] = malloc(cap * sizeof *pairs);
    if (!pairs) return bk_err_nomem(err, "the output plan");
    size_t k = 0;
    for (size_t i = 0; i < nrow; i++) { pairs[k][0] = (double)i / s->fps; pairs[k++][1] = BK_OUT_ROW; }
    for (size_t i = 0; i < nframe; i++) {
        double t = s->frames_at_s.n ? s->frames_at_s.v[i] : (double)i / frame_rate;
        if (t > s->proto.t_end_s) {
            free(pairs);
            return bk_err_input(err, "frames.at: %.9g s is after t_end = %.9g s", t, s->proto.t_end_s);
        }
        pairs[k][0] = t;
        pairs[k++][1] = BK_OUT_ROW | BK_OUT_FRAME;
    }
    for (size_t i = 0; i < nlog; i++) {
        double t = s->log_t_min_s * pow(10.0, (double)i / (double)s->log_per_decade);
        if (t < s->proto.t_end_s) { pairs[k][0] = t; pairs[k++][1] = BK_OUT_ROW | BK_OUT_LOG; }
    }
    for (size_t i = 0; i < s->shapes_at_s.n; i++) {
        if (s->shapes_at_s.v[i] > s->proto.t_end_s) {
            free(pairs);
            return bk_err_input(err, "output.shapes_at: %.9g s is after t_end = %.9g s", s->shapes_at_s.v[i],
                                s->proto.t_end_s);
        }
        pairs[k][0] = s->shapes_at_s.v[i];
        pairs[k++][1] = BK_OUT_ROW | BK_OUT_SHAPE;
    }
    pairs[k][0] = s->proto.t_end_s; /* the final state is always written */
    pairs[k++][1] = BK_OUT_ROW | BK_OUT_SHAPE;
    qsort(pairs, k, sizeof *pairs, cmp_time);
    plan->t_s = malloc(k * sizeof *plan->t_s);
    plan->flags = calloc(k, 1);
    if (!plan->t_s || !plan->flags) {
        free(pairs);
        bk_run_plan_free(plan);
        return bk_err_nomem(err, "the output plan");
    }
    plan->n = 0;
    double last_shape = NAN;
    for (size_t i = 0; i < k; i++) {
        if (plan->n && plan_same(plan->t_s[plan->n - 1], pairs[i][0])) {
            plan->flags[plan->n - 1] |= (unsigned char)pairs[i][1];
            continue;
        }
        plan->t_s[plan->n] = pairs[i][0];
        plan->flags[plan->n++] = (unsigned char)pairs[i][1];
    }
    free(pairs);
    /* distinct shape times must have distinct shapes/ names: never overwrite one */
    for (size_t i = 0; i < plan->n; i++) {
        if (!(plan->flags[i] & BK_OUT_SHAPE)) continue;
        if (isfinite(last_shape)) {
            char a[64], b[64];
            bk_rundir_shape_name(last_shape, a, sizeof a);
            bk_rundir_shape_name(plan->t_s[i], b, sizeof b);
            if (strcmp(a, b) == 0) {
                bk_err_input(err, "output.shapes_at: %.17g s and %.17g s (or t_end) are closer than the "
                                  "shapes/ names' resolution of 1 ns and would share %s", last_shape, plan->t_s[i], a);
                bk_run_plan_free(plan);
                return -1;
            }
        }
        last_shape = plan->t_s[i];
    }
    return 0;
}

void bk_run_plan_free(bk_run_plan *plan)
{
    plan->n = 0;
    free(plan->t_s);
    free(plan->flags);
    plan->t_s = NULL;
    plan->flags = NULL;
}

static void write_forces_row(FILE *f, const bk_snapshot *sn)
{
    double v[BK_FORCES_NCOL] = {
        [BK_FORCES_T_S] = sn->t_s,
        [BK_FORCES_DISP_M] = sn->disp_m,
        [BK_FORCES_F0X_N] = sn->force0_N[0],
        [BK_FORCES_F0Y_N] = sn->force0_N[1],
        [BK_FORCES_FNX_N] = sn->forceN_N[0],
        [BK_FORCES_FNY_N] = sn->forceN_N[1],
        [BK_FORCES_P_FIXED_N] = sn->force0_N[0],
        [BK_FORCES_P_MOVING_N] = -sn->forceN_N[0],
        [BK_FORCES_V_E_J] = sn->V_E_J,
        [BK_FORCES_V_B_J] = sn->V_B_J,
        [BK_FORCES_YMAX_M] = sn->ymax_m,
    };
    bk_rundir_row_write(f, &bk_rundir_forces, NULL, v);
}

static void write_kappa_row(FILE *f, const bk_snapshot *sn)
{
    double v[BK_KAPPA_NCOL] = {
        [BK_KAPPA_T_S] = sn->t_s,
        [BK_KAPPA_KAPPAL] = sn->kappaL,
        [BK_KAPPA_KAPPAL_SE] = sn->kappaL_se,
        [BK_KAPPA_KAPPAL_SD] = sn->kappaL_sd,
        [BK_KAPPA_N_INFLECT] = (double)sn->n_inflect,
    };
    bk_rundir_row_write(f, &bk_rundir_kappa, NULL, v);
}

/* The bead table of a shapes/ file: arc length, position, and the tension of
 * the segment to the next bead (NaN at the last). */
static int write_shape(const char *dir, const bk_snapshot *sn, const bk_model *m, bk_err *err)
{
    size_t n = sn->n_beads;
    double *s_m = malloc((n ? n : 1) * sizeof *s_m), *x_m = malloc((n ? n : 1) * sizeof *x_m);
    double *y_m = malloc((n ? n : 1) * sizeof *y_m), *T_N = malloc((n ? n : 1) * sizeof *T_N);
    int rc = s_m && x_m && y_m && T_N ? 0 : bk_err_nomem(err, "a shape file");
    for (size_t i = 0; rc == 0 && i < n; i++) {
        s_m[i] = (double)i * m->dl_m;
        x_m[i] = sn->r_m[2 * i];
        y_m[i] = sn->r_m[2 * i + 1];
        T_N[i] = i + 1 < n ? sn->tension_N[i] : NAN;
    }
    if (rc == 0) {
        const double *cols[BK_SHAPE_NCOL] = {[BK_SHAPE_S_M] = s_m, [BK_SHAPE_X_M] = x_m, [BK_SHAPE_Y_M] = y_m,
                                             [BK_SHAPE_TENSION_N] = T_N};
        rc = bk_rundir_shape_write(dir, sn->t_s, cols, n, err);
    }
    free(s_m);
    free(x_m);
    free(y_m);
    free(T_N);
    return rc;
}

static int write_record(const bk_scene *s, const char *dir, const bk_sim *sim, const char *status,
                        double wall_s, const char *gl, const char *png, double fmax_N, const bk_run_opts *ro, const char *date,
                        bk_err *err)
{
    bk_outfile o;
    if (bk_outfile_open(&o, dir, BK_RUNDIR_RECORD, err) < 0) return -1;
    char date_line[96]; /* the wall time beside the date: the two lines a re-run changes */
    snprintf(date_line, sizeof date_line, "%s (wall time %.3f s)", date, wall_s);
    const bk_integ_stats *st = bk_integrator_stats(bk_sim_integrator(sim));
    const bk_model *m = bk_protocol_model(bk_sim_protocol(sim));
    bk_rundir_record rec = {
        .version = BUCKLE_VERSION,
        .scene = s->origin[0] ? s->origin : s->source,
        .status = status,
        .command = ro->command,
        .date = date_line,
        .EA_N = m->EA_N,
        .EI_Nm2 = m->EI_Nm2,
        .dl_m = m->dl_m,
        .Pc_N = BK_THEORY_P_CRIT * m->EI_Nm2 / (m->length_m * m->length_m),
        .piston_stop_s = bk_protocol_stop_time(bk_sim_protocol(sim)),
    };
    bk_rundir_record_write(o.f, &rec);
    bk_scene_write(s, o.f);
    /* comments: how this run went, not what it is told, so a re-run of this
     * file as a scene reads past them */
    fprintf(o.f, "\n; statistics of this run:\n; integrator = %s\n; steps = %ld\n; rejected = %ld\n"
            "; force_evals = %ld\n; jacobian_evals = %ld\n; factorizations = %ld\n; solves = %ld\n"
            "; indefinite = %ld\n; h_min_s = %.3g\n; h_last_s = %.3g\n",
            bk_integrator_name(bk_sim_integrator(sim)), st->steps, st->rejected, st->force_evals, st->jac_evals,
            st->factorizations, st->solves, st->indefinite, st->h_min_s, st->h_last_s);
    fprintf(o.f, "; " BK_RUN_TENSION_MAX_KEY " = %.9g (N: the largest |tension| over every output; the colour "
            "scale of the frames and figures when render.force_max = 0)\n", fmax_N);
    if (gl && gl[0]) fprintf(o.f, "; gl_context = %s (back end; GL_VENDOR; GL_RENDERER)\n", gl);
    if (png && png[0]) fprintf(o.f, "; png_deflate = %s (the frames' changed rows)\n", png);
    return bk_outfile_close(&o, err);
}

static void progress(const bk_scene *s, const char *label, double t, long frames, double t0_wall)
{
    double el = bk_clock_s() - t0_wall, frac = t / s->proto.t_end_s;
    double eta = frac > 0 ? el * (1 - frac) / frac : 0;
    int w = 30, fill = (int)(frac * w);
    fprintf(stderr, "\r%-6s [%.*s%*s] t = %.4g / %.4g s, frames %ld (%.0f/s), ETA %.1f s ", label, fill,
            "##############################", w - fill, "", t, s->proto.t_end_s, frames,
            el > 0 ? (double)frames / el : 0.0, eta);
}

/* The data pass over the output plan: write the CSV rows and shapes, keep
 * the frames' snapshots (store), every output's clamp loads (trace, for the
 * live force trace) and the largest |tension| over every output (fmax_N,
 * the colour scale), so that the frames pass after it knows the whole run. */
typedef struct pass {
    const bk_scene *s;
    const bk_run_plan *plan;
    const bk_model *m;
    const char *dir, *shapes_dir, *frames_dir;
    int claimed;          /* the folder is this run's (outputs_claim) */
    bk_snapshot **held;   /* shapes due before that, kept to be written then */
    size_t n_held;
    bk_outfile forces, kappa;
    bk_snapstore *store;  /* or NULL: no frames */
    bk_trace *trace;      /* or NULL: no live trace */
    bk_pipeline *pipe;
    const bk_run_opts *ro;
    double fmax_N;
    long frames;
    size_t rows;          /* outputs written to the CSVs */
    double t0;
} pass;

static int clear_outputs(const char *dir, const char *shapes_dir, const char *frames_dir, bk_err *err);

/* A run's folder becomes its own (the earlier run's outputs removed,
 * shapes/ and frames/ made) only once every part of the run has started:
 * the frames' render thread makes its GL context while the simulation
 * runs (60-130 ms, mostly loading libLLVM), and should it fail, the
 * folder stays as it was, the CSVs still unnamed. Returns 1 once claimed,
 * 0 while the context is still being made (wait 0), -1 on failure. */
static int outputs_claim(pass *ps, int wait, bk_err *err)
{
    if (ps->claimed) return 1;
    if (ps->pipe) {
        int ready = bk_pipeline_ready(ps->pipe, wait, err);
        if (ready <= 0) return ready;
    }
    const bk_scene *s = ps->s;
    if (clear_outputs(ps->dir, ps->shapes_dir, ps->frames_dir, err) < 0 || bk_mkdir_p(ps->shapes_dir, err) < 0 ||
        (ps->pipe && !(s->movie[0] && s->movie_only) && bk_mkdir_p(ps->frames_dir, err) < 0))
        return -1; /* clear_outputs removes frames/ when it is left empty: the pipeline made it, so make it again */
    ps->claimed = 1;
    return 1;
}

/* The shapes kept until the folder was claimed, written in their order. */
static int held_write(pass *ps, bk_err *err)
{
    for (; ps->n_held > 0; ps->n_held--) {
        bk_snapshot *h = ps->held[0];
        memmove(ps->held, ps->held + 1, (ps->n_held - 1) * sizeof *ps->held);
        int rc = write_shape(ps->shapes_dir, h, ps->m, err);
        bk_snapshot_free(h);
        if (rc < 0) {
            ps->n_held--;
            return -1;
        }
    }
    return 0;
}

/* A shape due: written, or kept until the folder is claimed. */
static int shape_out(pass *ps, const bk_snapshot *sn, bk_err *err)
{
    int claimed = outputs_claim(ps, 0, err);
    if (claimed < 0) return -1;
    if (claimed) return held_write(ps, err) < 0 ? -1 : write_shape(ps->shapes_dir, sn, ps->m, err);
    bk_snapshot **h = realloc(ps->held, (ps->n_held + 1) * sizeof *h);
    if (!h) return bk_err_nomem(err, "a shape file");
    ps->held = h;
    if (!(h[ps->n_held] = bk_snapshot_alloc(sn->n_beads))) return bk_err_nomem(err, "a shape file");
    bk_snapshot_copy(h[ps->n_held++], sn);
    return 0;
}

static void held_free(pass *ps)
{
    for (size_t i = 0; i < ps->n_held; i++) bk_snapshot_free(ps->held[i]);
    free(ps->held);
}

static int run_pass(pass *ps, bk_sim *sim, bk_snapshot *sn, bk_err *err)
{
    const bk_scene *s = ps->s;
    int tty = !ps->ro->quiet && isatty(2);
    const char *label = ps->store ? "data" : "run";
    double last_draw = 0;
    for (size_t i = 0; i < ps->plan->n; i++) {
        unsigned char fl = ps->plan->flags[i];
        int frame = (fl & BK_OUT_FRAME) && ps->store;
        bk_err e2;
        bk_integ_status st = bk_sim_advance(sim, ps->plan->t_s[i], &e2);
        if (st != BK_INTEG_OK) return bk_err_set(err, "run failed (%s): %s", bk_integ_status_str(st), e2.msg);
        /* the inflection search runs only where something uses it */
        bk_sim_snapshot(sim, sn, s->kappa || (frame && s->render.overlay), s->measure);
        const double *end = sn->r_m + 2 * (sn->n_beads - 1);
        if (end[0] <= 0.0 || end[0] > BK_SCENE_BOX_L * s->filament.L_m || fabs(end[1]) > BK_SCENE_BOX_L * s->filament.L_m)
            return bk_err_set(err, "the moving end %s at t = %.6g s (at (%.4g, %.4g) m): not a physical run of this "
                              "filament (too large a load?)",
                              end[0] <= 0.0 ? "reached the fixed clamp" : "left the box of 3 L around the fixed clamp",
                              sn->t_s, end[0], end[1]);
        for (size_t k = 0; k < ps->m->n_seg; k++) ps->fmax_N = fmax(ps->fmax_N, fabs(sn->tension_N[k]));
        write_forces_row(ps->forces.f, sn);
        if (s->kappa) write_kappa_row(ps->kappa.f, sn);
        ps->rows = i + 1;
        if ((fl & BK_OUT_SHAPE) && shape_out(ps, sn, err) < 0) return -1;
        if (ps->trace && bk_trace_push(ps->trace, sn) < 0) return bk_err_nomem(err, "the force trace");
        if (frame) {
            sn->index = ps->frames++;
            if (bk_snapstore_put(ps->store, sn, err) < 0) return -1;
        }
        if (tty && bk_clock_s() - last_draw > 0.2) {
            progress(s, label, ps->plan->t_s[i], ps->frames, ps->t0);
            last_draw = bk_clock_s();
        }
    }
    if (tty) { progress(s, label, s->proto.t_end_s, ps->frames, ps->t0); fputc('\n', stderr); }
    return 0;
}

/* The frames pass: the stored snapshots, in order, into the pipeline. */
static int frames_pass(pass *ps, bk_snapshot *sn, bk_err *err)
{
    int tty = !ps->ro->quiet && isatty(2);
    size_t n = bk_snapstore_count(ps->store);
    double last_draw = 0;
    if (bk_snapstore_rewind(ps->store, err) < 0) return -1;
    for (size_t i = 0; i < n; i++) {
        if (bk_snapstore_get(ps->store, sn, err) < 0 || bk_pipeline_push(ps->pipe, sn, err) < 0) return -1;
        if (tty && bk_clock_s() - last_draw > 0.2) {
            progress(ps->s, "frames", sn->t_s, (long)i + 1, ps->t0);
            last_draw = bk_clock_s();
        }
    }
    if (tty) { progress(ps->s, "frames", ps->s->proto.t_end_s, (long)n, ps->t0); fputc('\n', stderr); }
    return 0;
}

static int open_csv(pass *ps, const char *dir, bk_err *err)
{
    memset(&ps->forces, 0, sizeof ps->forces);
    memset(&ps->kappa, 0, sizeof ps->kappa);
    if (bk_outfile_open(&ps->forces, dir, BK_RUNDIR_FORCES, err) < 0) return -1;
    if (bk_outfile_open(&ps->kappa, dir, BK_RUNDIR_KAPPA, err) < 0) { bk_outfile_discard(&ps->forces); return -1; }
    bk_rundir_header_write(ps->forces.f, &bk_rundir_forces);
    bk_rundir_header_write(ps->kappa.f, &bk_rundir_kappa);
    return 0;
}

/* Records a failure: the first becomes the error, later ones are added to
 * it (without the run folder's name, which the first one gave), so that a
 * full disk reports every file it cost, not only the first. */
static void fail_also(int *rc, bk_err *err, const bk_err *e, const char *dir)
{
    if (*rc == 0) {
        *rc = -1;
        *err = *e;
        return;
    }
    const char *add = e->msg;
    size_t nd = strlen(dir);
    if (nd && !strncmp(add, dir, nd) && add[nd] == '/') add += nd + 1;
    size_t n = strlen(err->msg), m = strlen(add), room = sizeof err->msg - 1;
    if (n + 7 >= room) return;
    memcpy(err->msg + n, "; also ", 7);
    n += 7;
    if (n + m > room) m = room - n; /* cut, rather than drop, what does not fit */
    memcpy(err->msg + n, add, m);
    err->msg[n + m] = 0;
}

/* Keeps what was written, whole, even after a failure. */
static int close_csv(pass *ps, const char *dir, int rc, bk_err *err)
{
    bk_err e3;
    if (bk_outfile_close(&ps->forces, &e3) < 0) fail_also(&rc, err, &e3, dir);
    if (bk_outfile_close(&ps->kappa, &e3) < 0) fail_also(&rc, err, &e3, dir);
    return rc;
}

int bk_run_record_tension_max(const char *dir, double *fmax_N, bk_err *err)
{
    char path[1200], line[512];
    snprintf(path, sizeof path, "%s/%s", dir, BK_RUNDIR_RECORD);
    *fmax_N = 0;
    FILE *f = fopen(path, "r");
    if (!f) return bk_err_io(err, "%s: %s", path, strerror(errno));
    static const char key[] = "; " BK_RUN_TENSION_MAX_KEY " = ";
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, key, sizeof key - 1)) {
            char *end;
            double v = strtod(line + sizeof key - 1, &end);
            if (end != line + sizeof key - 1 && isfinite(v) && v >= 0) *fmax_N = v;
        }
    fclose(f);
    return 0;
}

int bk_run_tension_max(const bk_scene *s, double *fmax_N, bk_err *err)
{
    bk_model m;
    bk_protocol_params pp;
    double *r0;
    bk_integ_opts io;
    bk_run_plan plan;
    *fmax_N = 0;
    if (bk_run_setup(s, &m, &pp, &r0, &io, err) < 0) return -1;
    if (bk_run_plan_build(s, &plan, err) < 0) { free(r0); return -1; }
    bk_sim *sim = bk_sim_alloc(&m, &pp, r0, s->integ.method, &io, err);
    bk_snapshot *sn = bk_snapshot_alloc(m.n_seg + 1);
    int rc = sim && sn ? 0 : -1;
    if (sim && !sn) bk_err_nomem(err, NULL);
    for (size_t i = 0; rc == 0 && i < plan.n; i++) {
        bk_integ_status st = bk_sim_advance(sim, plan.t_s[i], err);
        if (st != BK_INTEG_OK) { rc = bk_err_prefix(err, "the run's largest tension"); break; }
        bk_sim_snapshot(sim, sn, 0, s->measure);
        for (size_t k = 0; k < m.n_seg; k++) *fmax_N = fmax(*fmax_N, fabs(sn->tension_N[k]));
    }
    bk_snapshot_free(sn);
    bk_sim_free(sim);
    bk_run_plan_free(&plan);
    free(r0);
    return rc;
}

/* ---- movies: through app/movie, with the scene's key in messages ---- */

/* Before any simulation: frames on, then the movie checks of app/movie
 * (folder, ffmpeg, a one-frame trial encode), named by frames.movie. */
int bk_run_movie_check(const bk_scene *s, bk_err *err)
{
    if (!s->movie[0]) return 0;
    char msg[1400];
    if (!s->frames) return bk_scene_fail_at(s, "frames", "movie", err, "frames.movie needs frames (frames.enabled = true)");
    if (bk_movie_check(s->movie, s->fps, msg, sizeof msg) < 0) return bk_scene_fail_at(s, "frames", "movie", err, msg);
    return 0;
}

int bk_run_check(const bk_scene *s, bk_err *err)
{
    bk_run_plan plan = {0};
    if (bk_run_plan_build(s, &plan, err) < 0) return -1;
    bk_run_plan_free(&plan);
    return bk_run_movie_check(s, err);
}

/* ---- the run folder: a run replaces an earlier run's outputs whole ---- */

/* Removes path when it is a file or a link (what a run writes); anything
 * else of that name is not the run's and stays (the run's own write then
 * reports it). */
static int remove_owned(const char *path, bk_err *err)
{
    struct stat sb;
    if (lstat(path, &sb) != 0 || !(S_ISREG(sb.st_mode) || S_ISLNK(sb.st_mode))) return 0;
    if (unlink(path) < 0 && errno != ENOENT) return bk_err_io(err, "%s: cannot remove: %s", path, strerror(errno));
    return 0;
}

/* Removes the files of dir whose names have the prefix and suffix (the
 * outputs of a run: frame_*.png, shape_t*.csv, and their .tmp), nothing
 * else; then dir itself when that left it empty. */
static int remove_matching(const char *dir, const char *prefix, const char *suffix, bk_err *err)
{
    DIR *d = opendir(dir);
    if (!d) return errno == ENOENT ? 0 : bk_err_io(err, "%s: %s", dir, strerror(errno));
    size_t np = strlen(prefix), ns = strlen(suffix);
    int rc = 0;
    for (struct dirent *e; rc == 0 && (e = readdir(d));) {
        const char *n = e->d_name;
        size_t len = strlen(n), cut = len > 4 && !strcmp(n + len - 4, ".tmp") ? 4 : 0;
        if (strncmp(n, prefix, np) || len - cut < np + ns || strncmp(n + len - cut - ns, suffix, ns)) continue;
        char path[1400];
        snprintf(path, sizeof path, "%s/%s", dir, n);
        if (remove_owned(path, err) < 0) rc = -1;
    }
    closedir(d);
    if (rc == 0) (void)rmdir(dir); /* fails, as it should, when other files are left */
    return rc;
}

/* The earlier run's data files, shapes and frames go before this run writes
 * anything, so that a folder never mixes two runs; files a run does not
 * write are kept. */
static int clear_outputs(const char *dir, const char *shapes_dir, const char *frames_dir, bk_err *err)
{
    static const char *const files[] = {BK_RUNDIR_FORCES, BK_RUNDIR_KAPPA, BK_RUNDIR_RECORD};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[1400];
        snprintf(path, sizeof path, "%s/%s", dir, files[i]);
        if (remove_owned(path, err) < 0) return -1;
    }
    if (remove_matching(shapes_dir, "shape_t", ".csv", err) < 0) return -1;
    return remove_matching(frames_dir, "frame_", ".png", err);
}

static bk_pipeline *start_frames(const bk_scene *s, const char *frames_dir, size_t n_beads, double fmax_N,
                                 const bk_run_opts *ro, bk_movie *mv, bk_err *err)
{
    if (s->movie[0]) {
        double z = s->render.zoom;
        /* the movie plays at output.fps, so slowmo slows it down */
        if (bk_movie_open(mv, s->movie, (int)lround((double)s->render.width_px * z),
                          (int)lround((double)s->render.height_px * z), s->fps, err) < 0)
            return NULL;
    }
    bk_pipeline_opts po = {
        .frames = 1,
        .frames_dir = frames_dir,
        .n_beads = n_beads,
        .render = &s->render,
        .force_max_N = fmax_N > 0.0 ? fmax_N : 1e-6,
        .png = {.zlib_level = (int)s->png_level, .filter_none = 1, .deflate = (int)s->png_deflate,
                .codes = (int)s->png_codes},
        .scene_name = s->name,
        .encoders = (int)s->encoders,
        .interrupt = ro->interrupt,
        .movie = mv->pipe,
        .skip_png = s->movie[0] && s->movie_only,
        .start_async = 1,
    };
    return bk_pipeline_start(&po, err);
}

/* Frames need the whole run before the first of them: the colour scale
 * (render.force_max = 0: the largest |tension| over every output) and the
 * live trace's history (every output, not only the frames). So the data
 * pass simulates once, writing the data and keeping the frames' snapshots
 * in a store, and the frames pass draws them from there: one simulation,
 * the same colours for a frame whether the run renders 2401 frames or only
 * that one (--frames-at), since both runs make the same outputs. The
 * renderer starts first and makes its context while the simulation runs;
 * nothing of the earlier run's is replaced before it has it (outputs_claim),
 * so a run whose GL fails leaves the folder as it found it. */
int bk_run_execute(const bk_scene *s, const bk_run_opts *ro, bk_err *err)
{
    char dir[1024], shapes_dir[1100], frames_dir[1100];
    if (ro->out_dir) snprintf(dir, sizeof dir, "%s", ro->out_dir);
    else if (s->out_dir[0]) snprintf(dir, sizeof dir, "%s", s->out_dir);
    else snprintf(dir, sizeof dir, "out/%s", s->name);
    snprintf(shapes_dir, sizeof shapes_dir, "%s/%s", dir, BK_RUNDIR_SHAPES);
    snprintf(frames_dir, sizeof frames_dir, "%s/frames", dir);

    bk_model m;
    bk_protocol_params pp;
    double *r0;
    bk_integ_opts io;
    if (bk_run_setup(s, &m, &pp, &r0, &io, err) < 0) return -1;
    io.interrupt = ro->interrupt;
    bk_run_plan plan;
    if (bk_run_plan_build(s, &plan, err) < 0) { free(r0); return -1; }
    size_t made;
    if (bk_mkdir_p_made(dir, &made, err) < 0) {
        bk_run_plan_free(&plan);
        free(r0);
        return -1;
    }
    char date[32] = "";
    time_t now = time(NULL);
    struct tm utc;
    if (gmtime_r(&now, &utc)) strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &utc);
    pass ps = {.s = s, .plan = &plan, .m = &m, .dir = dir, .shapes_dir = shapes_dir, .frames_dir = frames_dir,
               .ro = ro, .t0 = bk_clock_s()};
    bk_snapshot *sn = bk_snapshot_alloc(m.n_seg + 1);
    bk_sim *sim = NULL;
    char status[600] = "ok";
    int rc = sn ? 0 : bk_err_nomem(err, NULL);
    bk_movie mv = {0};
    if (rc == 0 && s->frames) {
        if (!(ps.store = bk_snapstore_alloc(dir, err))) rc = -1;
        else if (s->render.trace && !(ps.trace = bk_trace_alloc())) rc = bk_err_nomem(err, "the force trace");
        else if (!(ps.pipe = start_frames(s, frames_dir, m.n_seg + 1, 0, ro, &mv, err))) rc = -1;
    }
    if (rc == 0 && !(sim = bk_sim_alloc(&m, &pp, r0, s->integ.method, &io, err))) rc = -1;
    /* The earlier run's outputs go once every part has started (at once
     * without frames): a run that cannot start (no GL, a library missing, a
     * movie it cannot write) leaves the folder as it found it. */
    if (rc == 0 && outputs_claim(&ps, 0, err) < 0) rc = -1;
    if (rc == 0 && (rc = open_csv(&ps, dir, err)) == 0) {
        rc = run_pass(&ps, sim, sn, err);
        bk_err ec;
        if (outputs_claim(&ps, 1, rc == 0 ? err : &ec) < 0) { /* nothing of this run's is named */
            if (rc == 0) rc = -1;
            else if (strcmp(ec.msg, err->msg) != 0) fail_also(&rc, err, &ec, dir); /* the pass may have met it */
            bk_outfile_discard(&ps.forces);
            bk_outfile_discard(&ps.kappa);
        } else {
            if (held_write(&ps, &ec) < 0) fail_also(&rc, err, &ec, dir);
            rc = close_csv(&ps, dir, rc, err);
        }
    }
    if (rc == 0 && ps.pipe) {
        if (ps.trace) bk_trace_seal(ps.trace);
        bk_pipeline_run_set(ps.pipe, s->render.force_max_N > 0 ? s->render.force_max_N
                                     : ps.fmax_N > 0             ? ps.fmax_N
                                                                 : 1e-6,
                            ps.trace);
        rc = frames_pass(&ps, sn, err);
    }
    if (ps.pipe) {
        bk_err e4;
        if (bk_pipeline_finish(ps.pipe, &e4) < 0 && rc == 0) { rc = -1; *err = e4; }
    }
    {
        bk_err e5;
        if (bk_movie_close(&mv, rc == 0, &e5) < 0) fail_also(&rc, err, &e5, dir);
    }
    if (rc < 0 && ro->interrupt && *ro->interrupt && !strstr(err->msg, "interrupted by ")) {
        char why[sizeof err->msg];
        snprintf(why, sizeof why, "%s", err->msg);
        int sig = *ro->interrupt;
        bk_err_set(err, "interrupted by %s: %s",
                   sig == SIGTERM ? "SIGTERM" : sig == SIGHUP ? "SIGHUP" : sig == SIGINT ? "SIGINT" : "a signal", why);
        err->cls = BK_ERR_INTERRUPTED;
        err->signal = sig;
    }
    if (rc < 0) snprintf(status, sizeof status, "%s", err->msg);
    if (sim && ps.claimed) { /* also after a failure: run.txt says why the run stopped */
        bk_err e3;
        if (write_record(s, dir, sim, status, bk_clock_s() - ps.t0, ps.pipe ? bk_pipeline_gl_describe(ps.pipe) : NULL,
                         ps.pipe ? bk_pipeline_png_describe(ps.pipe) : NULL,
                         ps.fmax_N, ro, date, &e3) < 0)
            fail_also(&rc, err, &e3, dir);
    }
    if (!ro->quiet && sim) {
        const bk_integ_stats *st = bk_integrator_stats(bk_sim_integrator(sim));
        char of[64] = "";
        if (rc != 0) snprintf(of, sizeof of, "%zu of ", ps.rows);
        if (!ps.claimed)
            fprintf(stderr, "buckle: stopped before writing anything: %s/ is left as it was (%ld steps, %ld rejected, "
                            "%.3f s)\n",
                    dir, st->steps, st->rejected, bk_clock_s() - ps.t0);
        else
            fprintf(stderr, "buckle: %s: %s%zu outputs in %s/ (%ld steps, %ld rejected, %.3f s)\n",
                    rc == 0 ? "done" : "stopped", of, plan.n, dir, st->steps, st->rejected, bk_clock_s() - ps.t0);
        size_t nf = ps.pipe ? bk_pipeline_frames_written(ps.pipe) : 0;
        if (ps.claimed && ps.pipe && !(s->movie[0] && s->movie_only))
            fprintf(stderr, "buckle: %zu frames in %s/%s\n", nf, frames_dir, nf > 0 ? " (frame_00001.png ...)" : "");
        if (s->movie[0] && rc == 0) fprintf(stderr, "buckle: movie %s\n", s->movie);
    }
    bk_pipeline_free(ps.pipe);
    held_free(&ps);
    bk_snapstore_free(ps.store);
    if (!ps.claimed) bk_mkdir_undo(dir, made);
    bk_trace_free(ps.trace);
    bk_snapshot_free(sn);
    bk_run_plan_free(&plan);
    bk_sim_free(sim);
    free(r0);
    return rc;
}
