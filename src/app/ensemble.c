/* ensemble: members run as ordinary scenes in a pool of threads, then the
 * distribution of kappa_eff L and clamp forces at the snapshot times
 * (see include/app/ensemble.h). Each member depends only on its seed, and
 * aggregation reads the members in index order, so results do not depend
 * on the number of threads. */
#include "app/ensemble.h"

#include <dirent.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outfile.h"
#include "app/run.h"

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

static void *worker(void *arg)
{
    pool *pl = arg;
    bk_scene *s = malloc(sizeof *s);
    if (!s) return NULL;
    for (;;) {
        pthread_mutex_lock(&pl->lock);
        long k = pl->next < pl->eo->members ? pl->next++ : -1;
        pthread_mutex_unlock(&pl->lock);
        if (k < 0) break;
        *s = *pl->scene;
        s->seed = pl->eo->seed + k;
        s->perturb_m = pl->eo->perturb_m;
        s->perturb_modes = pl->eo->perturb_modes;
        s->frames = pl->eo->frames; /* statistics need no frames; rendering them would dominate */
        char dir[1024];
        member_dir(pl->eo->dir, k, dir, sizeof dir);
        bk_run_opts ro = {dir, 1, pl->eo->interrupt};
        pl->rc[k] = bk_run_execute(s, &ro, &pl->errs[k]);
    }
    free(s);
    return NULL;
}

int bk_ensemble_run(const bk_scene *s, const bk_ensemble_opts *eo, bk_err *err)
{
    if (eo->members < 1) return bk_err_set(err, "--members must be >= 1, got %ld", eo->members);
    if (s->shapes_at_s.n == 0)
        return bk_err_set(err, "%s: the ensemble reports at output.shapes_at, which is empty", s->source);
    if (bk_mkdir_p(eo->dir, err) < 0) return -1;
    pool pl = {.scene = s, .eo = eo, .next = 0};
    pl.rc = calloc((size_t)eo->members, sizeof *pl.rc);
    pl.errs = calloc((size_t)eo->members, sizeof *pl.errs);
    int jobs = eo->jobs < 1 ? 1 : eo->jobs;
    pthread_t *th = calloc((size_t)jobs, sizeof *th);
    if (!pl.rc || !pl.errs || !th) {
        free(pl.rc); free(pl.errs); free(th);
        return bk_err_set(err, "out of memory");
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
        if (pl.rc[k] < 0) rc = bk_err_set(err, "member %ld (seed %ld): %s", k, eo->seed + k, pl.errs[k].msg);
    free(pl.rc); free(pl.errs); free(th);
    if (rc < 0) return rc;
    if (!eo->quiet) fprintf(stderr, "buckle: ensemble: %ld members in %s/\n", eo->members, eo->dir);
    return bk_ensemble_collect(eo->dir, s->shapes_at_s.v, s->shapes_at_s.n, err);
}

/* ---- collecting ---- */

enum { Q_KAPPA, Q_PFIX, Q_PMOV, Q_NINF, NQ };
static const char *const qnames[NQ] = {"kappaL", "P_fixed_N", "P_moving_N", "n_inflect"};

/* Reads `path` once and, for each of the n times, takes two columns
 * (0-based, col[0] and col[1]) of the row whose first field is that time
 * (within 1e-9 relative) into out[2*i], out[2*i+1]. Every time must have a row. */
static int csv_values_at(const char *path, const double *times, size_t n, const int col[2], double *out,
                         bk_err *err)
{
    FILE *f = fopen(path, "r");
    if (!f) return bk_err_set(err, "%s: cannot open", path);
    char line[4096];
    int lineno = 0;
    size_t found = 0;
    for (size_t i = 0; i < 2 * n; i++) out[i] = NAN;
    unsigned char *have = calloc(n ? n : 1, 1);
    while (have && fgets(line, sizeof line, f)) {
        if (++lineno == 1) continue;
        char *end;
        double tt = strtod(line, &end);
        if (end == line) {
            free(have);
            fclose(f);
            return bk_err_set(err, "%s:%d: not a number in the first column", path, lineno);
        }
        for (size_t i = 0; i < n; i++) {
            if (have[i] || fabs(tt - times[i]) > 1e-9 * fmax(1.0, fabs(times[i]))) continue;
            for (int c = 0; c < 2; c++) {
                char *p = line;
                for (int k = 0; k < col[c] && p; k++) { p = strchr(p, ','); if (p) p++; }
                if (!p) {
                    free(have);
                    fclose(f);
                    return bk_err_set(err, "%s:%d: fewer than %d columns", path, lineno, col[c] + 1);
                }
                out[2 * i + (size_t)c] = strtod(p, NULL);
            }
            have[i] = 1;
            found++;
        }
    }
    fclose(f);
    for (size_t i = 0; have && i < n; i++)
        if (!have[i]) {
            free(have);
            return bk_err_set(err, "%s: no row at t = %.9g s", path, times[i]);
        }
    free(have);
    return found == n ? 0 : bk_err_set(err, "out of memory");
}

/* The shapes_at times recorded in a member's run.txt. */
static int read_times(const char *member, double *times, size_t cap, size_t *n, bk_err *err)
{
    char path[1200], line[2048];
    snprintf(path, sizeof path, "%s/run.txt", member);
    FILE *f = fopen(path, "r");
    if (!f) return bk_err_set(err, "%s: cannot open", path);
    *n = 0;
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "shapes_at", 9) != 0) continue;
        char *p = strchr(line, '=');
        char *semi = strchr(line, ';');
        if (semi) *semi = 0;
        while (p && *n < cap) {
            p++;
            char *end;
            double v = strtod(p, &end);
            if (end == p) break;
            times[(*n)++] = v;
            p = strchr(end, ',');
        }
    }
    fclose(f);
    if (*n == 0) return bk_err_set(err, "%s: no shapes_at times recorded", path);
    return 0;
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static size_t list_members(const char *dir, char ***names)
{
    DIR *d = opendir(dir);
    size_t n = 0, cap = 16;
    *names = malloc(cap * sizeof **names);
    if (!d) return 0;
    for (struct dirent *e; (e = readdir(d));) {
        if (strncmp(e->d_name, "member_", 7) != 0) continue;
        if (n == cap) { cap *= 2; *names = realloc(*names, cap * sizeof **names); }
        (*names)[n++] = strdup(e->d_name);
    }
    closedir(d);
    qsort(*names, n, sizeof **names, cmp_name);
    return n;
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
    char **names;
    size_t m = list_members(dir, &names);
    int rc = 0;
    double times[64];
    double *vals = NULL;
    bk_outfile sum = {0}, per = {0};
    if (m == 0) { rc = bk_err_set(err, "%s: no member_* folders to collect", dir); goto out; }
    char first[1100];
    snprintf(first, sizeof first, "%s/%s", dir, names[0]);
    if (n_times == 0) {
        if (read_times(first, times, 64, &n_times, err) < 0) { rc = -1; goto out; }
    } else {
        if (n_times > 64) n_times = 64;
        memcpy(times, times_in, n_times * sizeof *times);
    }
    vals = malloc((size_t)NQ * n_times * m * sizeof *vals);
    if (!vals) { rc = bk_err_set(err, "out of memory"); goto out; }
    for (size_t k = 0; k < m && rc == 0; k++) {
        char kp[1200], fp[1200];
        snprintf(kp, sizeof kp, "%s/%s/kappa.csv", dir, names[k]);
        snprintf(fp, sizeof fp, "%s/%s/forces.csv", dir, names[k]);
        /* each member's two files are read once, for all the times */
        double kv[2 * 64], fv[2 * 64];
        static const int kcol[2] = {1, 4}, fcol[2] = {6, 7}; /* kappaL, n_inflect; P_fixed, P_moving */
        if (csv_values_at(kp, times, n_times, kcol, kv, err) < 0 || csv_values_at(fp, times, n_times, fcol, fv, err) < 0) {
            rc = -1;
            break;
        }
        for (size_t i = 0; i < n_times; i++) {
            double *row = vals + (i * NQ) * m;
            row[Q_KAPPA * m + k] = kv[2 * i];
            row[Q_NINF * m + k] = kv[2 * i + 1];
            row[Q_PFIX * m + k] = fv[2 * i];
            row[Q_PMOV * m + k] = fv[2 * i + 1];
        }
    }
    if (rc < 0) goto out;
    if (bk_outfile_open(&per, dir, "ensemble_members.csv", err) < 0) { rc = -1; goto out; }
    fprintf(per.f, "member,t_s,kappaL,P_fixed_N,P_moving_N,n_inflect\n");
    for (size_t k = 0; k < m; k++)
        for (size_t i = 0; i < n_times; i++) {
            double *row = vals + (i * NQ) * m;
            fprintf(per.f, "%s,%.9g,%.9g,%.9g,%.9g,%.0f\n", names[k] + 7, times[i], row[Q_KAPPA * m + k],
                    row[Q_PFIX * m + k], row[Q_PMOV * m + k], row[Q_NINF * m + k]);
        }
    if (bk_outfile_close(&per, err) < 0) { rc = -1; goto out; }
    if (bk_outfile_open(&sum, dir, "ensemble.csv", err) < 0) { rc = -1; goto out; }
    fprintf(sum.f, "t_s,quantity,n,mean,sd,q05,q25,median,q75,q95,n_undefined\n");
    for (size_t i = 0; i < n_times; i++)
        for (int q = 0; q < NQ; q++) write_stats(sum.f, times[i], qnames[q], vals + (i * NQ + (size_t)q) * m, m);
    if (bk_outfile_close(&sum, err) < 0) rc = -1;
out:
    bk_outfile_discard(&per);
    bk_outfile_discard(&sum);
    for (size_t k = 0; k < m; k++) free(names[k]);
    free(names);
    free(vals);
    return rc;
}
