/* run: scene -> simulation -> output files (see include/app/run.h). */
#include "app/run.h"

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "base/outfile.h"
#include "base/util.h"
#include "app/pipeline.h"
#include "io/rundir.h"
#include "physics/shape.h"
#include "physics/sim.h"
#include "physics/theory.h"
#include "app/shape_csv.h"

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
    *r_init = r;
    return 0;
}

static int cmp_time(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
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
        return bk_err_set(err, "t_end * fps = %zu outputs (%zu frames) is too many", nrow, nframe);
    size_t cap = nrow + nframe + nlog + s->shapes_at_s.n + 1;
    double (*pairs)[2] = malloc(cap * sizeof *pairs);
    if (!pairs) return bk_err_nomem(err, NULL);
    size_t k = 0;
    for (size_t i = 0; i < nrow; i++) { pairs[k][0] = (double)i / s->fps; pairs[k++][1] = BK_OUT_ROW; }
    for (size_t i = 0; i < nframe; i++) {
        double t = s->frames_at_s.n ? s->frames_at_s.v[i] : (double)i / frame_rate;
        if (t > s->proto.t_end_s) {
            free(pairs);
            return bk_err_set(err, "frames.at: %g s is after t_end = %g s", t, s->proto.t_end_s);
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
            return bk_err_set(err, "output.shapes_at: %g s is after t_end = %g s", s->shapes_at_s.v[i], s->proto.t_end_s);
        }
        pairs[k][0] = s->shapes_at_s.v[i];
        pairs[k++][1] = BK_OUT_ROW | BK_OUT_SHAPE;
    }
    pairs[k][0] = s->proto.t_end_s; /* the final state is always written */
    pairs[k++][1] = BK_OUT_ROW | BK_OUT_SHAPE;
    qsort(pairs, k, sizeof *pairs, cmp_time);
    plan->t_s = malloc(k * sizeof *plan->t_s);
    plan->flags = calloc(k, 1);
    if (!plan->t_s || !plan->flags) { free(pairs); return bk_err_nomem(err, NULL); }
    plan->n = 0;
    for (size_t i = 0; i < k; i++) {
        /* times closer than 1e-9 relative are one output (e.g. 33.3 s vs frame 1998/60) */
        if (plan->n && bk_time_same(plan->t_s[plan->n - 1], pairs[i][0])) {
            plan->flags[plan->n - 1] |= (unsigned char)pairs[i][1];
            continue;
        }
        plan->t_s[plan->n] = pairs[i][0];
        plan->flags[plan->n++] = (unsigned char)pairs[i][1];
    }
    free(pairs);
    return 0;
}

void bk_run_plan_free(bk_run_plan *plan)
{
    free(plan->t_s);
    free(plan->flags);
    plan->t_s = NULL;
    plan->flags = NULL;
}

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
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
                        double wall_s, const char *gl, bk_err *err)
{
    bk_outfile o;
    if (bk_outfile_open(&o, dir, BK_RUNDIR_RECORD, err) < 0) return -1;
    const bk_integ_stats *st = bk_integrator_stats(bk_sim_integrator(sim));
    const bk_model *m = bk_protocol_model(bk_sim_protocol(sim));
    bk_rundir_record rec = {
        .version = BUCKLE_VERSION,
        .scene = s->source,
        .status = status,
        .EA_N = m->EA_N,
        .EI_Nm2 = m->EI_Nm2,
        .dl_m = m->dl_m,
        .Pc_N = BK_THEORY_P_CRIT * m->EI_Nm2 / (m->length_m * m->length_m),
        .piston_stop_s = bk_protocol_stop_time(bk_sim_protocol(sim)),
    };
    bk_rundir_record_write(o.f, &rec);
    bk_scene_write(s, o.f);
    fprintf(o.f, "\n[statistics]\nintegrator = %s\nsteps = %ld\nrejected = %ld\nforce_evals = %ld\n"
            "jacobian_evals = %ld\nfactorizations = %ld\nsolves = %ld\nindefinite = %ld\n"
            "h_min_s = %.3g\nh_last_s = %.3g\nwall_s = %.3f\n",
            bk_integrator_name(bk_sim_integrator(sim)), st->steps, st->rejected, st->force_evals, st->jac_evals,
            st->factorizations, st->solves, st->indefinite, st->h_min_s, st->h_last_s, wall_s);
    if (gl && gl[0]) fprintf(o.f, "gl_context = %s   ; back end; GL_VENDOR; GL_RENDERER\n", gl);
    return bk_outfile_close(&o, err);
}

static void progress(const bk_scene *s, const char *label, double t, long frames, double t0_wall)
{
    double el = now_s() - t0_wall, frac = t / s->proto.t_end_s;
    double eta = frac > 0 ? el * (1 - frac) / frac : 0;
    int w = 30, fill = (int)(frac * w);
    fprintf(stderr, "\r%-6s [%.*s%*s] t = %.4g / %.4g s, frames %ld (%.0f/s), ETA %.1f s ", label, fill,
            "##############################", w - fill, "", t, s->proto.t_end_s, frames,
            el > 0 ? (double)frames / el : 0.0, eta);
}

/* What one pass over the output plan does: write the CSV rows and shapes
 * (when csv), push frames (when pipe), and track the largest |tension| at
 * the frame times (for the colour scale of a later pass). */
typedef struct pass {
    const bk_scene *s;
    const bk_run_plan *plan;
    const bk_model *m;
    const char *shapes_dir;
    int csv;
    bk_outfile forces, kappa;
    bk_pipeline *pipe;
    const bk_run_opts *ro;
    double fmax_N;
    long frames;
    double t0;
    const char *label;
} pass;

static int run_pass(pass *ps, bk_sim *sim, bk_snapshot *sn, bk_err *err)
{
    const bk_scene *s = ps->s;
    int tty = !ps->ro->quiet && isatty(2);
    double last_draw = 0;
    for (size_t i = 0; i < ps->plan->n; i++) {
        unsigned char fl = ps->plan->flags[i];
        int frame = (fl & BK_OUT_FRAME) && s->frames;
        if (!ps->csv && !frame) continue;
        bk_err e2;
        bk_integ_status st = bk_sim_advance(sim, ps->plan->t_s[i], &e2);
        if (st != BK_INTEG_OK) return bk_err_set(err, "run failed (%s): %s", bk_integ_status_str(st), e2.msg);
        /* the inflection search runs only where something uses it */
        bk_sim_snapshot(sim, sn, (ps->csv && s->kappa) || (frame && ps->pipe && s->render.overlay), s->measure);
        const double *end = sn->r_m + 2 * (sn->n_beads - 1);
        if (end[0] <= 0.0 || end[0] > BK_SCENE_BOX_L * s->filament.L_m || fabs(end[1]) > BK_SCENE_BOX_L * s->filament.L_m)
            return bk_err_set(err, "the moving end %s at t = %.6g s (at (%.4g, %.4g) m): not a physical run of this "
                              "filament (too large a load?)",
                              end[0] <= 0.0 ? "reached the fixed clamp" : "left the box of 3 L around the fixed clamp",
                              sn->t_s, end[0], end[1]);
        if (frame)
            for (size_t k = 0; k < ps->m->n_seg; k++) ps->fmax_N = fmax(ps->fmax_N, fabs(sn->tension_N[k]));
        if (ps->csv) {
            write_forces_row(ps->forces.f, sn);
            if (s->kappa) write_kappa_row(ps->kappa.f, sn);
            if ((fl & BK_OUT_SHAPE) && write_shape(ps->shapes_dir, sn, ps->m, err) < 0) return -1;
        }
        if (frame && ps->pipe) {
            sn->index = ps->frames++;
            if (bk_pipeline_push(ps->pipe, sn, err) < 0) return -1;
        }
        if (tty && now_s() - last_draw > 0.2) {
            progress(s, ps->label, ps->plan->t_s[i], ps->frames, ps->t0);
            last_draw = now_s();
        }
    }
    if (tty) { progress(s, ps->label, s->proto.t_end_s, ps->frames, ps->t0); fputc('\n', stderr); }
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

/* ---- movies: raw RGB frames piped to ffmpeg ---- */

typedef struct movie {
    FILE *pipe;
    char tmp[1100];
} movie;

int bk_run_movie_check(const bk_scene *s, bk_err *err)
{
    if (!s->movie[0]) return 0;
    if (!s->frames) return bk_err_set(err, "frames.movie needs frames (frames.enabled = true)");
    if (system("ffmpeg -hide_banner -version >/dev/null 2>&1") != 0)
        return bk_err_set(err, "--movie %s: ffmpeg was not found (Debian: apt-get install ffmpeg)", s->movie);
    return 0;
}

/* Starts ffmpeg writing H.264 (yuv420p, even frame size) to the movie's
 * temporary name; the movie plays at output.fps, so slowmo slows it down. */
static int movie_open(movie *mv, const bk_scene *s, int width, int height, bk_err *err)
{
    char cmd[3000];
    const char *dot = strrchr(s->movie, '.');
    snprintf(mv->tmp, sizeof mv->tmp, "%.*s.tmp%s", dot ? (int)(dot - s->movie) : (int)strlen(s->movie), s->movie,
             dot ? dot : ".mp4");
    snprintf(cmd, sizeof cmd,
             "ffmpeg -hide_banner -loglevel error -y -f rawvideo -pix_fmt rgb24 -s %dx%d -r %.9g -i - "
             "-vf 'pad=ceil(iw/2)*2:ceil(ih/2)*2' -c:v libx264 -pix_fmt yuv420p '%s'",
             width, height, s->fps, mv->tmp);
    mv->pipe = popen(cmd, "w");
    if (!mv->pipe) return bk_err_set(err, "--movie %s: cannot start ffmpeg", s->movie);
    return 0;
}

static int movie_close(movie *mv, const bk_scene *s, int ok, bk_err *err)
{
    if (!mv->pipe) return 0;
    int st = pclose(mv->pipe);
    mv->pipe = NULL;
    if (!ok) { remove(mv->tmp); return 0; }
    if (st != 0) { remove(mv->tmp); return bk_err_set(err, "--movie %s: ffmpeg failed (status %d)", s->movie, st); }
    if (rename(mv->tmp, s->movie) < 0) return bk_err_set(err, "--movie %s: cannot rename the finished movie", s->movie);
    return 0;
}

static bk_pipeline *start_frames(const bk_scene *s, const char *frames_dir, size_t n_beads, double fmax_N,
                                 const bk_run_opts *ro, movie *mv, bk_err *err)
{
    if (s->movie[0]) {
        double z = s->render.zoom;
        if (movie_open(mv, s, (int)lround((double)s->render.width_px * z), (int)lround((double)s->render.height_px * z),
                       err) < 0)
            return NULL;
    }
    bk_pipeline_opts po = {
        .frames = 1,
        .frames_dir = frames_dir,
        .n_beads = n_beads,
        .render = &s->render,
        .force_max_N = fmax_N > 0.0 ? fmax_N : 1e-6,
        .png = {.zlib_level = (int)s->png_level, .filter_none = 1},
        .scene_name = s->name,
        .encoders = (int)s->encoders,
        .interrupt = ro->interrupt,
        .movie = mv->pipe,
        .skip_png = s->movie[0] && s->movie_only,
    };
    return bk_pipeline_start(&po, err);
}

/* Frames need a colour scale fixed for the whole run. When the scene does
 * not give one (render.force_max = 0), the CSV pass measures the run's
 * largest |tension| and a second pass of the same deterministic physics
 * renders the frames; otherwise one pass does both. The physics costs a
 * few per cent of the rendering, so the second pass is cheap. */
int bk_run_execute(const bk_scene *s, const bk_run_opts *ro, bk_err *err)
{
    char dir[1024], shapes_dir[1100], frames_dir[1100];
    if (ro->out_dir) snprintf(dir, sizeof dir, "%s", ro->out_dir);
    else if (s->out_dir[0]) snprintf(dir, sizeof dir, "%s", s->out_dir);
    else snprintf(dir, sizeof dir, "out/%s", s->name);
    snprintf(shapes_dir, sizeof shapes_dir, "%s/%s", dir, BK_RUNDIR_SHAPES);
    snprintf(frames_dir, sizeof frames_dir, "%s/frames", dir);
    if (bk_mkdir_p(shapes_dir, err) < 0) return -1;

    bk_model m;
    bk_protocol_params pp;
    double *r0;
    bk_integ_opts io;
    if (bk_run_setup(s, &m, &pp, &r0, &io, err) < 0) return -1;
    io.interrupt = ro->interrupt;
    bk_run_plan plan;
    if (bk_run_plan_build(s, &plan, err) < 0) { free(r0); return -1; }
    int two_pass = s->frames && s->render.force_max_N <= 0.0;
    pass ps = {.s = s, .plan = &plan, .m = &m, .shapes_dir = shapes_dir, .csv = 1, .ro = ro, .t0 = now_s(),
               .label = two_pass ? "data" : "run"};
    bk_snapshot *sn = bk_snapshot_alloc(m.n_seg + 1);
    bk_sim *sim = NULL;
    char status[600] = "ok";
    int rc = sn ? 0 : bk_err_nomem(err, NULL);
    /* with one pass, start the renderer first: a missing font or GL fails before any physics */
    movie mv = {0};
    if (rc == 0 && s->frames && !two_pass && !(ps.pipe = start_frames(s, frames_dir, m.n_seg + 1, 0, ro, &mv, err))) rc = -1;
    if (rc == 0 && !(sim = bk_sim_alloc(&m, &pp, r0, s->integ.method, &io, err))) rc = -1;
    if (rc == 0 && (rc = open_csv(&ps, dir, err)) == 0) {
        rc = run_pass(&ps, sim, sn, err);
        rc = close_csv(&ps, dir, rc, err);
    }
    if (rc == 0 && two_pass) {
        bk_sim *sim2 = NULL;
        ps.csv = 0;
        ps.label = "frames";
        if (!(ps.pipe = start_frames(s, frames_dir, m.n_seg + 1, ps.fmax_N, ro, &mv, err))) rc = -1;
        else if (!(sim2 = bk_sim_alloc(&m, &pp, r0, s->integ.method, &io, err))) rc = -1;
        else rc = run_pass(&ps, sim2, sn, err);
        bk_sim_free(sim2);
    }
    if (ps.pipe) {
        bk_err e4;
        if (bk_pipeline_finish(ps.pipe, &e4) < 0 && rc == 0) { rc = -1; *err = e4; }
    }
    {
        bk_err e5;
        if (movie_close(&mv, s, rc == 0, &e5) < 0) fail_also(&rc, err, &e5, dir);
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
    if (sim) { /* also after a failure: run.txt says why the run stopped */
        bk_err e3;
        if (write_record(s, dir, sim, status, now_s() - ps.t0, ps.pipe ? bk_pipeline_gl_describe(ps.pipe) : NULL,
                         &e3) < 0)
            fail_also(&rc, err, &e3, dir);
    }
    if (!ro->quiet && sim) {
        const bk_integ_stats *st = bk_integrator_stats(bk_sim_integrator(sim));
        fprintf(stderr, "buckle: %s: %zu outputs in %s/ (%ld steps, %ld rejected, %.3f s)\n",
                rc == 0 ? "done" : "stopped", plan.n, dir, st->steps, st->rejected, now_s() - ps.t0);
        if (ps.pipe && !(s->movie[0] && s->movie_only))
            fprintf(stderr, "buckle: %zu frames in %s/ (frame_00001.png ...)\n", bk_pipeline_frames_written(ps.pipe),
                    frames_dir);
        if (s->movie[0] && rc == 0) fprintf(stderr, "buckle: movie %s\n", s->movie);
    }
    bk_pipeline_free(ps.pipe);
    bk_snapshot_free(sn);
    bk_run_plan_free(&plan);
    bk_sim_free(sim);
    free(r0);
    return rc;
}
