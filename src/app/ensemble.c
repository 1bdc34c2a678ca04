/* ensemble: members run as ordinary scenes in a pool of threads, then the
 * distribution of kappa_eff L and clamp forces at the snapshot times
 * (see include/app/ensemble.h). Each member depends only on its seed, and
 * aggregation reads the members in index order, so results do not depend
 * on the number of threads. */
#include "app/ensemble.h"

#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outfile.h"
#include "base/util.h"
#include "app/run.h"
#include "io/rundir.h"

typedef struct pool {
    const bk_scene *scene;
    const bk_ensemble_opts *eo;
    pthread_mutex_t lock;
    long next;
    int *rc;
    bk_err *errs;
} pool;

static void member_dir(const char *dir, long k, char *out, size_t len)
{
    snprintf(out, len, "%s/member_%04ld", dir, k);
}

/* Member k's scene: the ensemble's, with its own seed and perturbation. */
static void member_scene(const bk_scene *base, const bk_ensemble_opts *eo, long k, bk_scene *s)
{
    *s = *base;
    s->seed = eo->seed + k;
    s->perturb_m = eo->perturb_m;
    s->perturb_modes = eo->perturb_modes;
    s->frames = eo->frames; /* statistics need no frames; rendering them would dominate */
}

/* Every member's inputs, before any member runs (bad input: exit 2, nothing
 * run): the checks of `buckle run` (times against t_end, colours, fonts,
 * the movie), which are the same for every member, once; the initial shape
 * with its perturbation, which is each member's own, for each; and a movie
 * asked of more than one member, which would all write the same file. */
static int members_check(const bk_scene *base, const bk_ensemble_opts *eo, bk_err *err)
{
    bk_scene *s = malloc(sizeof *s);
    if (!s) return bk_err_nomem(err, "a member's scene");
    int rc = 0;
    char who[96];
    member_scene(base, eo, 0, s);
    snprintf(who, sizeof who, "member 0 (seed %ld)", s->seed);
    if (bk_scene_validate(s, err) < 0 || bk_run_check(s, err) < 0) rc = bk_err_prefix(err, who);
    if (rc == 0 && s->frames && s->movie[0] && eo->members > 1)
        rc = bk_scene_fail_at(s, "frames", "movie", err, "every member of an ensemble would write this one movie "
                                                         "(make a member's movie with buckle run --set initial.seed=...)");
    for (long k = 0; rc == 0 && k < eo->members; k++) {
        bk_model m;
        bk_protocol_params pp;
        bk_integ_opts io;
        double *r0 = NULL;
        member_scene(base, eo, k, s);
        snprintf(who, sizeof who, "member %ld (seed %ld)", k, s->seed);
        if (bk_run_setup(s, &m, &pp, &r0, &io, err) < 0) rc = bk_err_prefix(err, who);
        free(r0);
    }
    free(s);
    return rc < 0 ? bk_err_reclass(err, BK_ERR_INPUT) : 0;
}

static void *worker(void *arg)
{
    pool *pl = arg;
    bk_scene *s = malloc(sizeof *s); /* a scene is large: not on a thread's stack */
    for (;;) {
        pthread_mutex_lock(&pl->lock);
        long k = pl->next < pl->eo->members ? pl->next++ : -1;
        pthread_mutex_unlock(&pl->lock);
        if (k < 0) break;
        if (!s) {
            pl->rc[k] = bk_err_nomem(&pl->errs[k], "a member's scene");
            continue;
        }
        member_scene(pl->scene, pl->eo, k, s);
        char dir[1024];
        member_dir(pl->eo->dir, k, dir, sizeof dir);
        bk_run_opts ro = {.out_dir = dir, .quiet = 1, .interrupt = pl->eo->interrupt};
        pl->rc[k] = bk_run_execute(s, &ro, &pl->errs[k]);
    }
    free(s);
    return NULL;
}

int bk_ensemble_run(const bk_scene *s, const bk_ensemble_opts *eo, bk_err *err)
{
    if (eo->members < 1 || eo->members > BK_ENSEMBLE_MAX_MEMBERS)
        return bk_err_set(err, "--members must be between 1 and %d, got %ld", BK_ENSEMBLE_MAX_MEMBERS, eo->members);
    if (s->shapes_at_s.n == 0)
        return bk_err_set(err, "%s: the ensemble reports at output.shapes_at, which is empty", s->source);
    if (members_check(s, eo, err) < 0) return -1;
    if (bk_mkdir_p(eo->dir, err) < 0) return -1;
    pool pl = {.scene = s, .eo = eo, .next = 0};
    pl.rc = calloc((size_t)eo->members, sizeof *pl.rc);
    pl.errs = calloc((size_t)eo->members, sizeof *pl.errs);
    int jobs = eo->jobs < 1 ? 1 : eo->jobs;
    pthread_t *th = calloc((size_t)jobs, sizeof *th);
    if (!pl.rc || !pl.errs || !th) {
        free(pl.rc); free(pl.errs); free(th);
        return bk_err_nomem(err, NULL);
    }
    pthread_mutex_init(&pl.lock, NULL);
    int started = 0;
    for (int j = 0; j < jobs; j++)
        if (pthread_create(&th[j], NULL, worker, &pl) == 0) started++;
    if (started == 0) worker(&pl); /* no threads available: run here */
    for (int j = 0; j < started; j++) pthread_join(th[j], NULL);
    pthread_mutex_destroy(&pl.lock);
    int rc = 0;
    for (long k = 0; k < eo->members && rc == 0; k++)
        if (pl.rc[k] < 0) {
            bk_err_set(err, "member %ld (seed %ld): %s", k, eo->seed + k, pl.errs[k].msg);
            rc = bk_err_reclass(err, pl.errs[k].cls); /* an interrupted member is an interrupted ensemble */
        }
    free(pl.rc); free(pl.errs); free(th);
    if (rc < 0) return rc;
    if (!eo->quiet) fprintf(stderr, "buckle: ensemble: %ld members in %s/\n", eo->members, eo->dir);
    return bk_ensemble_collect(eo->dir, s->shapes_at_s.v, s->shapes_at_s.n, err);
}

/* ---- collecting ---- */

enum { Q_KAPPA, Q_PFIX, Q_PMOV, Q_NINF, NQ };
static const char *const qnames[NQ] = {"kappaL", "P_fixed_N", "P_moving_N", "n_inflect"};

/* For each of the n times, the row of the table whose t_s is that time
 * (the first, within 1e-9 relative); every time must have one. */
static int rows_at(const bk_csv_table *t, size_t t_col, const double *times, size_t n, size_t *row, bk_err *err)
{
    for (size_t i = 0; i < n; i++) {
        row[i] = t->n;
        for (size_t r = 0; r < t->n && row[i] == t->n; r++)
            if (bk_time_same(t->col[t_col][r], times[i])) row[i] = r;
        if (row[i] == t->n) return bk_err_input(err, "%s: no row at t = %.9g s", t->path, times[i]);
    }
    return 0;
}

/* A member's kappaL, n_inflect (kappa.csv) and clamp forces (forces.csv) at
 * the times, each file read once, its columns found by name. */
static int member_values(const char *dir, const double *times, size_t n, double *vals, size_t m, size_t k,
                         bk_err *err)
{
    char kp[1200], fp[1200];
    snprintf(kp, sizeof kp, "%s/%s", dir, BK_RUNDIR_KAPPA);
    snprintf(fp, sizeof fp, "%s/%s", dir, BK_RUNDIR_FORCES);
    bk_csv_table K, F;
    size_t rk[BK_OPT_MAXREALS], rf[BK_OPT_MAXREALS];
    if (bk_rundir_table_read(kp, &bk_rundir_kappa, &K, err) < 0) return -1;
    if (bk_rundir_table_read(fp, &bk_rundir_forces, &F, err) < 0) { bk_csv_table_free(&K); return -1; }
    int rc = rows_at(&K, BK_KAPPA_T_S, times, n, rk, err);
    if (rc == 0) rc = rows_at(&F, BK_FORCES_T_S, times, n, rf, err);
    for (size_t i = 0; rc == 0 && i < n; i++) {
        double *row = vals + (i * NQ) * m;
        row[Q_KAPPA * m + k] = K.col[BK_KAPPA_KAPPAL][rk[i]];
        row[Q_NINF * m + k] = K.col[BK_KAPPA_N_INFLECT][rk[i]];
        row[Q_PFIX * m + k] = F.col[BK_FORCES_P_FIXED_N][rf[i]];
        row[Q_PMOV * m + k] = F.col[BK_FORCES_P_MOVING_N][rf[i]];
    }
    bk_csv_table_free(&K);
    bk_csv_table_free(&F);
    return rc;
}

/* The shapes_at times recorded in a member's run.txt. */
static int read_times(const char *member, double *times, size_t cap, size_t *n, bk_err *err)
{
    bk_rundir_info info;
    if (bk_rundir_info_read(member, &info, err) < 0) return -1;
    *n = info.shapes_at_s.n < cap ? info.shapes_at_s.n : cap;
    memcpy(times, info.shapes_at_s.v, *n * sizeof *times);
    if (*n == 0) return bk_err_input(err, "%s/%s: no output.shapes_at times recorded", member, BK_RUNDIR_RECORD);
    return 0;
}

static void write_stats(FILE *f, double t, const char *q, double *v, size_t m)
{
    size_t k = 0;
    for (size_t i = 0; i < m; i++)
        if (isfinite(v[i])) v[k++] = v[i];
    if (k == 0) {
        fprintf(f, "%.9g,%s,0,nan,nan,nan,nan,nan,nan,nan,%zu\n", t, q, m);
        return;
    }
    gsl_sort(v, 1, k);
    double mean = gsl_stats_mean(v, 1, k), sd = k > 1 ? gsl_stats_sd_m(v, 1, k, mean) : 0.0;
    fprintf(f, "%.9g,%s,%zu,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%zu\n", t, q, k, mean, sd,
            gsl_stats_quantile_from_sorted_data(v, 1, k, 0.05), gsl_stats_quantile_from_sorted_data(v, 1, k, 0.25),
            gsl_stats_quantile_from_sorted_data(v, 1, k, 0.50), gsl_stats_quantile_from_sorted_data(v, 1, k, 0.75),
            gsl_stats_quantile_from_sorted_data(v, 1, k, 0.95), m - k);
}

int bk_ensemble_collect(const char *dir, const double *times_in, size_t n_times, bk_err *err)
{
    char **names = NULL;
    size_t m = 0;
    int rc = 0;
    double times[BK_OPT_MAXREALS];
    double *vals = NULL;
    bk_outfile sum = {0}, per = {0};
    if (bk_rundir_members_list(dir, &names, &m, err) < 0) { rc = -1; goto out; }
    if (m == 0) { rc = bk_err_input(err, "%s: no member_* folders to collect", dir); goto out; }
    char first[1100];
    snprintf(first, sizeof first, "%s/%s", dir, names[0]);
    if (n_times == 0) {
        if (read_times(first, times, BK_OPT_MAXREALS, &n_times, err) < 0) { rc = -1; goto out; }
    } else {
        if (n_times > BK_OPT_MAXREALS) n_times = BK_OPT_MAXREALS; /* a list holds no more */
        memcpy(times, times_in, n_times * sizeof *times);
    }
    vals = malloc((size_t)NQ * n_times * m * sizeof *vals);
    if (!vals) { rc = bk_err_nomem(err, "the ensemble's values"); goto out; }
    for (size_t k = 0; k < m && rc == 0; k++) {
        char md[1100];
        snprintf(md, sizeof md, "%s/%s", dir, names[k]);
        rc = member_values(md, times, n_times, vals, m, k, err);
    }
    if (rc < 0) goto out;
    if (bk_outfile_open(&per, dir, BK_RUNDIR_MEMBERS, err) < 0) { rc = -1; goto out; }
    bk_rundir_header_write(per.f, &bk_rundir_members);
    for (size_t k = 0; k < m; k++)
        for (size_t i = 0; i < n_times; i++) {
            double *row = vals + (i * NQ) * m;
            double v[BK_MEMBERS_NCOL] = {
                [BK_MEMBERS_T_S] = times[i],
                [BK_MEMBERS_KAPPAL] = row[Q_KAPPA * m + k],
                [BK_MEMBERS_P_FIXED_N] = row[Q_PFIX * m + k],
                [BK_MEMBERS_P_MOVING_N] = row[Q_PMOV * m + k],
                [BK_MEMBERS_N_INFLECT] = row[Q_NINF * m + k],
            };
            bk_rundir_row_write(per.f, &bk_rundir_members, names[k] + 7, v);
        }
    if (bk_outfile_close(&per, err) < 0) { rc = -1; goto out; }
    if (bk_outfile_open(&sum, dir, BK_RUNDIR_ENSEMBLE, err) < 0) { rc = -1; goto out; }
    fprintf(sum.f, "t_s,quantity,n,mean,sd,q05,q25,median,q75,q95,n_undefined\n");
    for (size_t i = 0; i < n_times; i++)
        for (int q = 0; q < NQ; q++) write_stats(sum.f, times[i], qnames[q], vals + (i * NQ + (size_t)q) * m, m);
    if (bk_outfile_close(&sum, err) < 0) rc = -1;
out:
    bk_outfile_discard(&per);
    bk_outfile_discard(&sum);
    bk_csv_names_free(names, m);
    free(vals);
    return rc;
}
