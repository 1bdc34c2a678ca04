/* bench_main: `make bench` (and `buckle-bench stress`, see bench_stress.c).
 * Measures, never asserts: work-precision of buckle's bdf and rodas4 beside CVODE
 * (band, default and best settings), GSL msbdf, GSL bsimp and an explicit
 * GSL stepper on the presets; cost against N; spatial convergence. Every
 * method runs in this one invocation, interleaved, so ratios are fair on a
 * noisy machine. Tables go to stdout (markdown), CSV to out/bench/.
 * Subcommands: stress [FILTER [METHOD [ATOL_M]]], frames (bench_frames.c), process [BIN]
 * (bench_process.c: whole-process times of the binary), startup [-n REPS] [BIN...] (its start-up
 * part alone, binaries interleaved: before and after a change), memory [BIN [FRAMES_DIR]]
 * (bench_memory.c: peak RSS of whole processes), instructions [BIN...] (bench_instructions.c:
 * what each thread executes under callgrind, with and without the trace), cvode-only,
 * quick (paper-fast only), one CASE METHOD ATOL_M [REPEAT] (for profiling),
 * wp CASE METHOD,... (the work-precision of a subset of the methods, for tuning). */
#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/clock.h"
#include "base/outfile.h"
#include "bench_cvode.h"
#include "physics/band.h"
#include "bench_frames.h"
#include "bench_instructions.h"
#include "bench_memory.h"
#include "bench_process.h"
#include "bench_run.h"
#include "bench_stress.h"

#define REPS 5
#define N_TOL 10
/* the sweep proper; tighter points only for a method whose curve has not yet reached 1e-4 mm */
#define N_TOL_SWEEP 8

typedef struct wp_point {
    int done;                /* 1 measured, 0 skipped, -1 failed */
    double wall_s[REPS], med_s, min_s, max_s;
    bk_integ_stats stats;
    bench_errors err;
    double floor_s;          /* a capped run: the wall time it ran (a lower bound on the full run), else 0 */
    char note[160];
} wp_point;

static const char *const wp_methods[] = {"bdf", "rodas4", "cvode-best", "cvode-default", "gsl-msbdf", "gsl-bsimp"};
#define N_METHODS (sizeof wp_methods / sizeof wp_methods[0])
/* indices into wp_methods for the headline */
enum { M_BDF, M_RODAS4, M_CVBEST, M_CVDEF, M_MSBDF };
/* `buckle-bench wp CASE METHODS`: a subset of the methods (for tuning); all by default */
static int wp_skip[N_METHODS];
static const char *wp_case; /* NULL: both presets, with the cost and convergence sections */
static const double wp_atol_m[N_TOL] = {1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13, 1e-14};
/* a run slower than this is not repeated (one run instead of REPS) */
static const double slow_run_s = 8.0;
/* after a run slower than this (or failed), tighter tolerances of the method are skipped */
static const double give_up_s = 60.0;
/* wall cap of one run */
static const double run_cap_s = 120.0;

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void opts_for(bk_integ_opts *o, double atol_m, double cap_s)
{
    bk_integ_opts_default(o);
    o->atol_m = atol_m;
    o->rtol = 0.0;
    o->wall_cap_s = cap_s;
    o->max_steps = 50000000;
}

static void print_machine(FILE *f)
{
    FILE *c = fopen("/proc/cpuinfo", "r");
    char line[256], model[200] = "unknown CPU";
    int ncpu = 0;
    while (c && fgets(line, sizeof line, c)) {
        if (strncmp(line, "model name", 10) == 0) {
            char *p = strchr(line, ':');
            if (p && ncpu == 0) snprintf(model, sizeof model, "%s", p + 2);
            ncpu++;
        }
    }
    if (c) fclose(c);
    model[strcspn(model, "\n")] = 0;
    fprintf(f, "machine: %s, %d logical CPUs; CVODE %s\n", model, ncpu, bench_cvode_version());
}

/* ---- work-precision ---- */

static int run_point(const bench_scene *sc, const char *method, double atol, const bench_trace *ref,
                     bench_trace *tr, wp_point *pt)
{
    bk_integ_opts o;
    opts_for(&o, atol, run_cap_s);
    bk_err err = {0};
    int reps = wp_case ? 3 : REPS; /* wp (tuning): medians of 3 */
    for (int i = 0; i < reps; i++) {
        if (bench_trace_run(tr, sc, method, bench_stepper_cvode, &o, &err) < 0 || tr->res.status != BK_INTEG_OK) {
            const char *at = strstr(tr->res.msg, "at t = ");
            double t_cap = at ? atof(at + 7) : 0.0;
            if (tr->res.status == BK_INTEG_TIME_CAP) pt->floor_s = tr->res.wall_s;
            if (tr->res.status == BK_INTEG_TIME_CAP && t_cap > 0)
                /* an estimate only: the rate changes along the run */
                snprintf(pt->note, sizeof pt->note, "capped at %.0f s wall at t = %.3g s of %.4g s "
                         "(at that rate the run would take %.3g s)", run_cap_s, t_cap, sc->t_end_s,
                         tr->res.wall_s * sc->t_end_s / t_cap);
            else
                snprintf(pt->note, sizeof pt->note, "%.150s", err.msg[0] ? err.msg : tr->res.msg);
            pt->done = -1;
            return -1;
        }
        pt->wall_s[i] = tr->res.wall_s;
        if (i == 0 && tr->res.wall_s > slow_run_s) {
            reps = 1;
            snprintf(pt->note, sizeof pt->note, "1 run (%.0f s)", tr->res.wall_s);
        }
    }
    qsort(pt->wall_s, (size_t)reps, sizeof(double), cmp_d);
    pt->med_s = pt->wall_s[reps / 2];
    pt->min_s = pt->wall_s[0];
    pt->max_s = pt->wall_s[reps - 1];
    pt->stats = tr->res.stats;
    bench_trace_compare(tr, ref, sc, &pt->err);
    pt->done = 1;
    return 0;
}

/* The explicit stepper never finishes a preset in reasonable time (the stretching
 * modes bound its step); run it under a wall cap and extrapolate from the step
 * size it settled on. */
static void explicit_probe(const bench_scene *sc, const char *method, double atol, FILE *csv)
{
    bk_integ_opts o;
    opts_for(&o, atol, 3.0);
    bench_result res;
    bk_err err = {0};
    bench_run(sc, method, bench_stepper_cvode, &o, NULL, NULL, &res, &err);
    double rate = (double)res.stats.steps / res.wall_s;
    double steps_full = sc->t_end_s / fmax(res.stats.h_last_s, 1e-300);
    printf("\n%s, atol %.0e m: %s after %.1f s wall, %ld steps (%.3g steps/s), last h %.3g s; "
           "extrapolated full run: %.3g steps, %.3g s (%.2g h)\n",
           method, atol, res.status == BK_INTEG_OK ? "finished" : bk_integ_status_str(res.status), res.wall_s,
           res.stats.steps, rate, res.stats.h_last_s, steps_full, steps_full / rate, steps_full / rate / 3600);
    fprintf(csv, "%s,%s,%.3g,extrapolated,%.6g,nan,nan,%.0f,nan,nan,nan,nan,nan,nan,nan,steps_per_s=%.6g\n",
            sc->name, method, atol, steps_full / rate, steps_full, rate);
}

/* wall time at error e (m) on a method's curve, log-log interpolation between
 * the measured points that bracket it; NaN when none do */
static double time_at_error(const wp_point *pts, double e)
{
    double best = NAN;
    for (int i = 0; i + 1 < N_TOL; i++) {
        const wp_point *a = &pts[i], *b = &pts[i + 1];
        if (a->done != 1 || b->done != 1) continue;
        double ea = a->err.pos_snap_m, eb = b->err.pos_snap_m;
        if (!((ea >= e && eb <= e) || (ea <= e && eb >= e)) || ea == eb) continue;
        double u = (log(e) - log(ea)) / (log(eb) - log(ea));
        double t = exp(log(a->med_s) + u * (log(b->med_s) - log(a->med_s)));
        if (isnan(best) || t < best) best = t; /* a curve may bend back: take its cheapest crossing */
    }
    return best;
}

/* The kernels a step of buckle's integrators is made of, each timed on its
 * own (median over batches, the scene's initial state): a run's floor is
 * its counts times these, the pure arithmetic with no integrator around it. */
typedef struct kernel_times {
    double force_s, hessian_s, factor_s, solve_s;
} kernel_times;

static double batch_median_s(double *t, int n)
{
    qsort(t, (size_t)n, sizeof *t, cmp_d);
    return t[n / 2];
}

static void kernels_time(const bench_scene *sc, kernel_times *kt)
{
    enum { BATCH = 200, NB = 9 };
    memset(kt, 0, sizeof *kt);
    bk_err err = {0};
    bk_protocol *p = bk_protocol_alloc(&sc->model, &sc->proto, sc->r_init, &err);
    if (!p) return;
    const bk_ode *ode = bk_protocol_ode(p);
    const size_t n = ode->dim, nb = n * (ode->half_bw + 1);
    double *q = malloc(n * sizeof *q), *F = malloc(n * sizeof *F), *H = malloc(nb * sizeof *H);
    double *x = malloc(n * sizeof *x), t[NB];
    bk_band_factor *f = bk_band_factor_alloc(n, ode->half_bw);
    if (!q || !F || !H || !x || !f) goto done;
    bk_protocol_state_init(p, q);
    for (int b = 0; b < NB; b++) {
        double t0 = bk_clock_s();
        for (int i = 0; i < BATCH; i++) ode->force(ode->ctx, 0.0, q, F);
        t[b] = (bk_clock_s() - t0) / BATCH;
    }
    kt->force_s = batch_median_s(t, NB);
    for (int b = 0; b < NB; b++) {
        double t0 = bk_clock_s();
        for (int i = 0; i < BATCH; i++) ode->hessian(ode->ctx, 0.0, q, H, NULL);
        t[b] = (bk_clock_s() - t0) / BATCH;
    }
    kt->hessian_s = batch_median_s(t, NB);
    /* a typical step: D/hb with hb = 1e-3 s, positive definite at the straight start */
    if (bk_band_factor_shifted(f, H, 1e3, ode->mass) != 0) fprintf(stderr, "bench: kernel matrix indefinite\n");
    for (int b = 0; b < NB; b++) {
        double t0 = bk_clock_s();
        for (int i = 0; i < BATCH; i++) bk_band_factor_shifted(f, H, 1e3, ode->mass);
        t[b] = (bk_clock_s() - t0) / BATCH;
    }
    kt->factor_s = batch_median_s(t, NB);
    for (int b = 0; b < NB; b++) {
        double t0 = bk_clock_s();
        for (int i = 0; i < BATCH; i++) {
            memcpy(x, F, n * sizeof *x);
            bk_band_factor_solve(f, x);
        }
        t[b] = (bk_clock_s() - t0) / BATCH;
    }
    kt->solve_s = batch_median_s(t, NB);
done:
    bk_band_factor_free(f);
    free(q); free(F); free(H); free(x);
    bk_protocol_free(p);
}

/* the floor of a buckle run from its counts; NaN for the other methods */
static double floor_s(const char *method, const bk_integ_stats *s, const kernel_times *kt)
{
    if (strcmp(method, "bdf") != 0 && strcmp(method, "rodas4") != 0) return NAN;
    return (double)s->force_evals * kt->force_s + (double)s->jac_evals * kt->hessian_s +
           (double)s->factorizations * kt->factor_s + (double)s->solves * kt->solve_s;
}

static void print_wp_table(const bench_scene *sc, wp_point pts[][N_TOL], FILE *csv)
{
    kernel_times kt;
    kernels_time(sc, &kt);
    printf("\n%s kernels alone (median of 9 batches of 200, N = %zu): force %.2f us, Hessian %.2f us, "
           "factorization %.2f us, solve %.2f us; a run's floor = its counts times these\n", sc->name,
           sc->model.n_seg, 1e6 * kt.force_s, 1e6 * kt.hessian_s, 1e6 * kt.factor_s, 1e6 * kt.solve_s);
    printf("\n## Work-precision: %s (N = %zu, to %.4g s, %zu outputs)\n\n", sc->name, sc->model.n_seg,
           sc->t_end_s, sc->n_out);
    printf("| method | atol (m) | wall median (ms) | min..max (ms) | steps | rejected | RHS evals | Jac evals | "
           "factorizations | solves | kernel floor (ms) | pos. error final (mm) | pos. error snapshots (mm) | "
           "clamp force rel. error | kappaL error | note |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (size_t m = 0; m < N_METHODS; m++)
        for (int i = 0; i < N_TOL; i++) {
            const wp_point *p = &pts[m][i];
            if (p->done == 0) continue;
            if (p->done < 0) {
                printf("| %s | %.0e | - | - | - | - | - | - | - | - | - | - | - | - | - | %s |\n", wp_methods[m],
                       wp_atol_m[i], p->note);
                continue;
            }
            const bk_integ_stats *s = &p->stats;
            int gsl = strncmp(wp_methods[m], "gsl-", 4) == 0;
            const int cv = strncmp(wp_methods[m], "cvode", 5) == 0;
            char fact[32], solves[32];
            snprintf(fact, sizeof fact, gsl ? "n/a" : "%ld", s->factorizations);
            snprintf(solves, sizeof solves, gsl || cv ? "n/a" : "%ld", s->solves);
            const double fl = floor_s(wp_methods[m], s, &kt);
            char flr[32];
            snprintf(flr, sizeof flr, isnan(fl) ? "n/a" : "%.2f", 1e3 * fl);
            printf("| %s | %.0e | %.2f | %.2f..%.2f | %ld | %ld | %ld | %ld | %s | %s | %s | %.2e | %.2e | %.2e | %.2g | %s |\n",
                   wp_methods[m], wp_atol_m[i], 1e3 * p->med_s, 1e3 * p->min_s, 1e3 * p->max_s, s->steps,
                   s->rejected, s->force_evals, s->jac_evals, fact, solves, flr, 1e3 * p->err.pos_final_m,
                   1e3 * p->err.pos_snap_m, p->err.force_rel, p->err.kappaL_abs, p->note);
            fprintf(csv, "%s,%s,%.3g,%d,%.6g,%.6g,%.6g,%ld,%ld,%ld,%ld,%ld,%ld,%.6g,%.6g,%.6g,%.6g,%.6g,%s\n", sc->name,
                    wp_methods[m], wp_atol_m[i], REPS, p->med_s, p->min_s, p->max_s, s->steps, s->rejected,
                    s->force_evals, s->jac_evals, gsl ? -1L : s->factorizations, gsl || cv ? -1L : s->solves, fl,
                    p->err.pos_final_m,
                    p->err.pos_snap_m, p->err.force_rel, p->err.kappaL_abs, p->note);
        }
}

static void print_headline(const bench_scene *sc, wp_point pts[][N_TOL], FILE *csv)
{
    const double levels_m[] = {1e-5, 1e-6, 1e-7};
    printf("\n### Headline %s: wall time at equal error (largest bead-position error over the snapshots)\n\n",
           sc->name);
    printf("| error (mm) | bdf (ms) | rodas4 (ms) | cvode-best (ms) | cvode-default (ms) | gsl-msbdf (ms) | "
           "bdf speed-up vs cvode-best | vs cvode-default | vs rodas4 | vs msbdf |\n"
           "|---|---|---|---|---|---|---|---|---|---|\n");
    /* msbdf may have no curve at all, only capped runs: the time they ran
     * bounds its time at any error from below */
    double msbdf_floor_s = 0.0;
    for (int i = 0; i < N_TOL; i++) msbdf_floor_s = fmax(msbdf_floor_s, pts[M_MSBDF][i].floor_s);
    for (size_t l = 0; l < 3; l++) {
        double t[5];
        for (size_t m = 0; m < 5; m++) t[m] = time_at_error(pts[m], levels_m[l]);
        const int bound = isnan(t[M_MSBDF]) && msbdf_floor_s > 0;
        if (bound) t[M_MSBDF] = msbdf_floor_s;
        printf("| %.0e | %.2f | %.2f | %.2f | %.2f | %s%.2f | %.2f | %.2f | %.2f | %s%.2f |\n", 1e3 * levels_m[l],
               1e3 * t[M_BDF], 1e3 * t[M_RODAS4], 1e3 * t[M_CVBEST], 1e3 * t[M_CVDEF], bound ? ">= " : "",
               1e3 * t[M_MSBDF], t[M_CVBEST] / t[M_BDF], t[M_CVDEF] / t[M_BDF], t[M_RODAS4] / t[M_BDF],
               bound ? ">= " : "", t[M_MSBDF] / t[M_BDF]);
        fprintf(csv, "%s,%.3g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d\n", sc->name, levels_m[l], t[M_BDF],
                t[M_RODAS4], t[M_CVBEST], t[M_CVDEF], t[M_MSBDF], t[M_CVBEST] / t[M_BDF], t[M_CVDEF] / t[M_BDF],
                t[M_RODAS4] / t[M_BDF], t[M_MSBDF] / t[M_BDF], bound);
    }
}

static int work_precision(const bench_scene *sc, FILE *csv, FILE *hcsv)
{
    bk_err err = {0};
    bench_trace ref, tr, chk;
    if (bench_trace_alloc(&ref, sc, &err) < 0 || bench_trace_alloc(&tr, sc, &err) < 0 ||
        bench_trace_alloc(&chk, sc, &err) < 0) {
        fprintf(stderr, "bench: %s\n", err.msg);
        return -1;
    }
    const double atol_ref = wp_atol_m[N_TOL_SWEEP - 1] * 1e-3;
    bk_integ_opts o;
    opts_for(&o, atol_ref, 0.0);
    /* wp (tuning) runs take CVODE's reference: rodas4's takes minutes at this tolerance */
    const char *ref_method = wp_case ? "cvode-best" : "rodas4";
    if (bench_trace_run(&ref, sc, ref_method, bench_stepper_cvode, &o, &err) < 0 || ref.res.status != BK_INTEG_OK) {
        fprintf(stderr, "bench: reference: %s%s\n", err.msg, ref.res.msg);
        return -1;
    }
    /* the reference checked by a second method: CVODE's BDF at the same tolerance */
    bench_errors xe;
    if (!wp_case && bench_trace_run(&chk, sc, "cvode-best", bench_stepper_cvode, &o, &err) == 0 &&
        chk.res.status == BK_INTEG_OK) {
        bench_trace_compare(&chk, &ref, sc, &xe);
        printf("\n%s reference: rodas4 at atol %.0e m (%ld steps, %.2f s); cross-check cvode-best at the same atol "
               "(%ld steps): largest bead distance %.2e mm at the snapshots, clamp force rel. %.2e, kappaL %.2g\n",
               sc->name, atol_ref, ref.res.stats.steps, ref.res.wall_s, chk.res.stats.steps, 1e3 * xe.pos_snap_m,
               xe.force_rel, xe.kappaL_abs);
    } else {
        printf("\n%s reference cross-check failed: %s%s\n", sc->name, err.msg, chk.res.msg);
    }
    static wp_point pts[N_METHODS][N_TOL];
    memset(pts, 0, sizeof pts);
    int stop[N_METHODS] = {0};
    /* tolerance-major, method-minor: a slow spell of the machine hits every method alike */
    for (int i = 0; i < N_TOL; i++)
        for (size_t m = 0; m < N_METHODS; m++) {
            if (wp_skip[m]) continue;
            if (stop[m]) {
                snprintf(pts[m][i].note, sizeof pts[m][i].note, "skipped: looser point too slow");
                continue;
            }
            if (i >= N_TOL_SWEEP && (pts[m][i - 1].done != 1 || pts[m][i - 1].err.pos_snap_m <= 1e-7)) continue;
            run_point(sc, wp_methods[m], wp_atol_m[i], &ref, &tr, &pts[m][i]);
            if (i >= N_TOL_SWEEP && pts[m][i].done == 1)
                snprintf(pts[m][i].note, sizeof pts[m][i].note, "beyond the sweep: reference only %.0fx tighter",
                         wp_atol_m[i] / atol_ref);
            if (pts[m][i].done < 0 || pts[m][i].med_s > give_up_s) stop[m] = 1;
        }
    print_wp_table(sc, pts, csv);
    if (!wp_case) explicit_probe(sc, "gsl-rkf45", 1e-7, csv);
    print_headline(sc, pts, hcsv);
    bench_trace_free(&ref);
    bench_trace_free(&tr);
    bench_trace_free(&chk);
    return 0;
}

/* ---- cost against N, spatial convergence ---- */

static const double fast_snap_s[] = {0.0625, 0.25};

static void cost_against_N(FILE *csv)
{
    const size_t Ns[] = {50, 150, 600, 2400, 4000};
    const char *const methods[] = {"bdf", "rodas4", "cvode-best", "gsl-msbdf"};
    const double atols_m[] = {1e-7, 1e-10};
    printf("\n## Cost against N (paper-fast to 0.25 s, atol 1e-7 and 1e-10 m; median of 3 runs, 1 when slower "
           "than 8 s; msbdf at 1e-7 m only)\n\n");
    printf("| N | atol (m) | method | wall (ms) | steps | time per step (us) | per step per bead (ns) | "
           "cvode-best / this | note |\n|---|---|---|---|---|---|---|---|---|\n");
    for (size_t i = 0; i < sizeof Ns / sizeof Ns[0]; i++) {
        bench_scene sc;
        bk_err err = {0};
        if (bench_scene_paper(&sc, "paper-fast", Ns[i], 0.05, 0.015, 0.25, fast_snap_s, 2, &err) < 0) continue;
        for (size_t a = 0; a < 2; a++) {
        double med_m[4] = {NAN, NAN, NAN, NAN};
        bench_result res_m[4];
        char note_m[4][128];
        for (size_t m = 0; m < 4; m++) {
            const int dense = strcmp(methods[m], "gsl-msbdf") == 0;
            note_m[m][0] = 0;
            if (dense && a > 0) continue;
            if (dense && Ns[i] > 2400) {
                /* a dense Jacobian of 8000^2 doubles is 0.5 GB and one LU ~1e2 s */
                snprintf(note_m[m], sizeof note_m[m], "skipped: dense %zu x %zu", 2 * Ns[i] - 2, 2 * Ns[i] - 2);
                continue;
            }
            bk_integ_opts o;
            opts_for(&o, atols_m[a], dense ? 20.0 : 120.0);
            double w[3];
            bench_result res = {0};
            int reps = 3, k;
            for (k = 0; k < reps; k++) {
                bench_run(&sc, methods[m], bench_stepper_cvode, &o, NULL, NULL, &res, &err);
                w[k] = res.wall_s;
                if (res.status != BK_INTEG_OK || res.wall_s > slow_run_s) { k++; break; }
            }
            qsort(w, (size_t)k, sizeof w[0], cmp_d);
            med_m[m] = w[k / 2];
            res_m[m] = res;
            if (res.status != BK_INTEG_OK) snprintf(note_m[m], sizeof note_m[m], "%.120s", res.msg);
        }
        for (size_t m = 0; m < 4; m++) {
            if (isnan(med_m[m])) {
                if (note_m[m][0])
                    printf("| %zu | %.0e | %s | - | - | - | - | - | %s |\n", Ns[i], atols_m[a], methods[m], note_m[m]);
                continue;
            }
            const long st = res_m[m].stats.steps;
            double med = med_m[m], per = med / (double)(st > 0 ? st : 1);
            printf("| %zu | %.0e | %s | %.1f | %ld | %.1f | %.1f | %.2f | %s |\n", Ns[i], atols_m[a], methods[m],
                   1e3 * med, st, 1e6 * per, 1e9 * per / (double)(Ns[i] + 1), med_m[2] / med, note_m[m]);
            fprintf(csv, "%zu,%.3g,%s,%.6g,%ld,%.6g,%.6g,%s\n", Ns[i], atols_m[a], methods[m], med, st, per,
                    med_m[2] / med, note_m[m]);
        }
        }
        bench_scene_free(&sc);
    }
}

/* Shapes at 0.25 s of runs with N dividing the finest N: bead n of a coarse
 * run sits at the same arc length as bead n (N_fine/N) of the finest. */
static void spatial_convergence(FILE *csv)
{
    const size_t Ns[] = {50, 100, 200, 400, 800, 2000, 4000}, nN = sizeof Ns / sizeof Ns[0];
    const size_t Nf = Ns[nN - 1];
    double *shape[sizeof Ns / sizeof Ns[0]] = {0};
    const double atol = 1e-10;
    for (size_t i = 0; i < nN; i++) {
        bench_scene sc;
        bench_trace tr;
        bk_err err = {0};
        const double t_end[] = {0.25};
        if (bench_scene_paper(&sc, "paper-fast", Ns[i], 0.05, 0.015, 0.25, fast_snap_s, 2, &err) < 0) continue;
        bench_scene_set_outputs(&sc, t_end, 1, t_end, 1, &err);
        bk_integ_opts o;
        opts_for(&o, atol, 0.0);
        if (bench_trace_alloc(&tr, &sc, &err) == 0 &&
            bench_trace_run(&tr, &sc, "rodas4", bench_stepper_buckle, &o, &err) == 0 && tr.res.status == BK_INTEG_OK) {
            shape[i] = malloc(2 * (Ns[i] + 1) * sizeof(double));
            if (shape[i]) bench_trace_beads(&tr, 0, shape[i]);
        }
        bench_trace_free(&tr);
        bench_scene_free(&sc);
    }
    printf("\n## Spatial convergence (paper-fast, shape at 0.25 s, rodas4 atol %.0e m, against N = %zu)\n\n", atol, Nf);
    printf("| N | largest bead distance to N = %zu (mm) | observed order |\n|---|---|---|\n", Nf);
    double e_prev = NAN;
    for (size_t i = 0; i + 1 < nN; i++) {
        if (!shape[i] || !shape[nN - 1]) continue;
        size_t stride = Nf / Ns[i];
        double e = 0.0;
        for (size_t n = 0; n <= Ns[i]; n++) {
            const double *a = shape[i] + 2 * n, *b = shape[nN - 1] + 2 * n * stride;
            e = fmax(e, hypot(a[0] - b[0], a[1] - b[1]));
        }
        double order = i > 0 ? log(e_prev / e) / log((double)Ns[i] / (double)Ns[i - 1]) : NAN;
        printf("| %zu | %.3e | %.2f |\n", Ns[i], 1e3 * e, order);
        fprintf(csv, "%zu,%zu,%.6g,%.4g\n", Ns[i], Nf, e, order);
        e_prev = e;
    }
    for (size_t i = 0; i < nN; i++) free(shape[i]);
}

static FILE *open_csv(bk_outfile *f, const char *name, const char *header)
{
    bk_err err;
    if (bk_outfile_open(f, "out/bench", name, &err) < 0) {
        fprintf(stderr, "bench: %s\n", err.msg);
        return NULL;
    }
    fprintf(f->f, "%s\n", header);
    return f->f;
}

static int bench_all(int quick)
{
    bk_outfile wp = {0}, hl = {0}, cn = {0}, sp = {0};
    bk_err err;
    FILE *fw = open_csv(&wp, "work_precision.csv",
                        "case,method,atol_m,reps,wall_median_s,wall_min_s,wall_max_s,steps,rejected,rhs_evals,"
                        "jac_evals,factorizations,solves,kernel_floor_s,pos_err_final_m,pos_err_snap_m,force_rel_err,kappaL_err,note");
    FILE *fh = open_csv(&hl, "headline.csv",
                        "case,error_m,bdf_s,rodas4_s,cvode_best_s,cvode_default_s,msbdf_s,ratio_cvode_best,"
                        "ratio_cvode_default,ratio_rodas4,ratio_msbdf,msbdf_is_lower_bound");
    FILE *fc = open_csv(&cn, "cost_n.csv", "N,atol_m,method,wall_median_s,steps,time_per_step_s,ratio_cvode_best,note");
    FILE *fs = open_csv(&sp, "convergence.csv", "N,N_ref,max_bead_distance_m,observed_order");
    if (!fw || !fh || !fc || !fs) return 1;
    print_machine(stdout);
    const double slow_snap_s[] = {10.0, 33.3};
    const struct { const char *name; double v0, stop, t_end; const double *snap; } cases[] = {
        {"paper-fast", 0.05, 0.015, 0.25, fast_snap_s}, {"paper-slow", 6.2e-4, 0.021, 33.3, slow_snap_s}};
    for (size_t c = 0; c < (quick ? 1u : 2u); c++) {
        if (wp_case && strcmp(wp_case, cases[c].name) != 0) continue;
        bench_scene sc;
        if (bench_scene_paper(&sc, cases[c].name, 150, cases[c].v0, cases[c].stop, cases[c].t_end, cases[c].snap, 2,
                              &err) < 0) {
            fprintf(stderr, "bench: %s\n", err.msg);
            return 1;
        }
        work_precision(&sc, fw, fh);
        bench_scene_free(&sc);
        fflush(stdout);
    }
    if (!quick && !wp_case) {
        cost_against_N(fc);
        spatial_convergence(fs);
    }
    int rc = 0;
    bk_outfile *all[] = {&wp, &hl, &cn, &sp};
    for (size_t i = 0; i < 4; i++)
        if (bk_outfile_close(all[i], &err) < 0) { fprintf(stderr, "bench: %s\n", err.msg); rc = 1; }
    printf("\nCSV: out/bench/work_precision.csv headline.csv cost_n.csv convergence.csv\n");
    return rc;
}

/* `buckle-bench cvode-only`: the CVODE rows alone, for a second binary linked
 * against another CVODE build (Debian's), to compare the builds. */
static int cvode_only(void)
{
    print_machine(stdout);
    bench_scene sc;
    bk_err err;
    if (bench_scene_paper(&sc, "paper-fast", 150, 0.05, 0.015, 0.25, fast_snap_s, 2, &err) < 0) return 1;
    printf("\n| method | atol (m) | wall median (ms) | min..max (ms) | steps |\n|---|---|---|---|---|\n");
    const char *const methods[] = {"cvode-best", "cvode-default"};
    for (int i = 1; i < 5; i++)
        for (size_t m = 0; m < 2; m++) {
            bk_integ_opts o;
            opts_for(&o, wp_atol_m[i], 60.0);
            double w[REPS];
            bench_result res;
            for (int k = 0; k < REPS; k++) {
                bench_run(&sc, methods[m], bench_stepper_cvode, &o, NULL, NULL, &res, &err);
                w[k] = res.wall_s;
            }
            qsort(w, REPS, sizeof w[0], cmp_d);
            printf("| %s | %.0e | %.2f | %.2f..%.2f | %ld |\n", methods[m], wp_atol_m[i], 1e3 * w[REPS / 2], 1e3 * w[0],
                   1e3 * w[REPS - 1], res.stats.steps);
        }
    bench_scene_free(&sc);
    return 0;
}

/* `buckle-bench one CASE METHOD ATOL_M [REPEAT]`: one run, for profiling */
static int one_run(int argc, char **argv)
{
    if (argc < 4) { fprintf(stderr, "usage: buckle-bench one paper-fast|paper-slow METHOD ATOL_M [REPEAT]\n"); return 2; }
    const int slow = strcmp(argv[1], "paper-slow") == 0;
    const double slow_snap_s[] = {10.0, 33.3};
    bench_scene sc;
    bk_err err = {0};
    if (bench_scene_paper(&sc, argv[1], 150, slow ? 6.2e-4 : 0.05, slow ? 0.021 : 0.015, slow ? 33.3 : 0.25,
                          slow ? slow_snap_s : fast_snap_s, 2, &err) < 0) return 1;
    bk_integ_opts o;
    opts_for(&o, atof(argv[3]), 600.0);
    bench_result res = {0};
    for (int k = 0; k < (argc > 4 ? atoi(argv[4]) : 1); k++)
        bench_run(&sc, argv[2], bench_stepper_cvode, &o, NULL, NULL, &res, &err);
    printf("%s %s atol %s: %s %s; %.3f s, %ld steps, %ld rejected, %ld RHS, %ld Jac, %ld factorizations\n", argv[1],
           argv[2], argv[3], bk_integ_status_str(res.status), res.msg, res.wall_s, res.stats.steps,
           res.stats.rejected, res.stats.force_evals, res.stats.jac_evals, res.stats.factorizations);
    bench_scene_free(&sc);
    return 0;
}

int main(int argc, char **argv)
{
    gsl_set_error_handler_off(); /* as buckle's main: GSL failures come back as codes */
    bk_err err;
    if (bk_mkdir_p("out/bench", &err) < 0) { fprintf(stderr, "bench: %s\n", err.msg); return 1; }
    if (argc > 1 && strcmp(argv[1], "stress") == 0) return bench_stress_main(argc - 1, argv + 1);
    if (argc > 1 && strcmp(argv[1], "cvode-only") == 0) return cvode_only();
    if (argc > 1 && strcmp(argv[1], "quick") == 0) return bench_all(1);
    if (argc > 3 && strcmp(argv[1], "wp") == 0) { /* wp CASE METHOD,METHOD,...: work-precision of a subset */
        wp_case = argv[2];
        for (size_t m = 0; m < N_METHODS; m++) {
            const char *p = strstr(argv[3], wp_methods[m]);
            size_t l = strlen(wp_methods[m]);
            wp_skip[m] = !(p && (p == argv[3] || p[-1] == ',') && (p[l] == 0 || p[l] == ','));
        }
        return bench_all(0);
    }
    if (argc > 1 && strcmp(argv[1], "one") == 0) return one_run(argc - 1, argv + 1);
    if (argc > 1 && strcmp(argv[1], "frames") == 0) return bench_frames_run();
    if (argc > 1 && strcmp(argv[1], "process") == 0)
        return bench_process_run(argc > 2 ? argv[2] : "build/buckle");
    if (argc > 1 && strcmp(argv[1], "startup") == 0) { /* startup [-n REPS] [BIN...] */
        int reps = 21, a = 2;
        if (argc > 3 && strcmp(argv[2], "-n") == 0) reps = atoi(argv[3]), a = 4;
        const char *def = "build/buckle";
        return argc > a ? bench_startup_run((const char *const *)argv + a, argc - a, reps)
                        : bench_startup_run(&def, 1, reps);
    }
    if (argc > 1 && strcmp(argv[1], "instructions") == 0) { /* instructions [BIN...]; BENCH_SCENE=paper-fast */
        const char *def = "build/buckle", *scene = getenv("BENCH_SCENE");
        scene = scene && scene[0] ? scene : "paper-slow";
        return argc > 2 ? bench_instructions_run((const char *const *)argv + 2, argc - 2, scene)
                        : bench_instructions_run(&def, 1, scene);
    }
    if (argc > 1 && strcmp(argv[1], "memory") == 0)
        return bench_memory_run(argc > 2 ? argv[2] : "build/buckle",
                                argc > 3 ? argv[3] : "../shared/data/camera-frames");
    return bench_all(0);
}
