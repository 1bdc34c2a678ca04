/* bench_main: `make bench` (and `buckle-bench stress`, see bench_stress.c).
 * Measures, never asserts: work-precision of buckle's rodas4 beside CVODE
 * (band, default and best settings), GSL msbdf, GSL bsimp and an explicit
 * GSL stepper on the presets; cost against N; spatial convergence. Every
 * method runs in this one invocation, interleaved, so ratios are fair on a
 * noisy machine. Tables go to stdout (markdown), CSV to out/bench/.
 * Subcommands: stress [FILTER [METHOD]], frames (bench_frames.c), process [BIN]
 * (bench_process.c: whole-process times of the binary), cvode-only,
 * quick (paper-fast only), one CASE METHOD ATOL_M [REPEAT] (for profiling). */
#include <gsl/gsl_errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outfile.h"
#include "bench_cvode.h"
#include "bench_frames.h"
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

static const char *const wp_methods[] = {"rodas4", "cvode-best", "cvode-default", "gsl-msbdf", "gsl-bsimp"};
#define N_METHODS (sizeof wp_methods / sizeof wp_methods[0])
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
    int reps = REPS;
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

static void print_wp_table(const bench_scene *sc, wp_point pts[][N_TOL], FILE *csv)
{
    printf("\n## Work-precision: %s (N = %zu, to %.4g s, %zu outputs)\n\n", sc->name, sc->model.n_seg,
           sc->t_end_s, sc->n_out);
    printf("| method | atol (m) | wall median (ms) | min..max (ms) | steps | rejected | RHS evals | Jac evals | "
           "factorizations | pos. error final (mm) | pos. error snapshots (mm) | clamp force rel. error | "
           "kappaL error | note |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (size_t m = 0; m < N_METHODS; m++)
        for (int i = 0; i < N_TOL; i++) {
            const wp_point *p = &pts[m][i];
            if (p->done == 0) continue;
            if (p->done < 0) {
                printf("| %s | %.0e | - | - | - | - | - | - | - | - | - | - | - | %s |\n", wp_methods[m],
                       wp_atol_m[i], p->note);
                continue;
            }
            const bk_integ_stats *s = &p->stats;
            int gsl = strncmp(wp_methods[m], "gsl-", 4) == 0;
            char fact[32];
            snprintf(fact, sizeof fact, gsl ? "n/a" : "%ld", s->factorizations);
            printf("| %s | %.0e | %.2f | %.2f..%.2f | %ld | %ld | %ld | %ld | %s | %.2e | %.2e | %.2e | %.2g | %s |\n",
                   wp_methods[m], wp_atol_m[i], 1e3 * p->med_s, 1e3 * p->min_s, 1e3 * p->max_s, s->steps,
                   s->rejected, s->force_evals, s->jac_evals, fact, 1e3 * p->err.pos_final_m,
                   1e3 * p->err.pos_snap_m, p->err.force_rel, p->err.kappaL_abs, p->note);
            fprintf(csv, "%s,%s,%.3g,%d,%.6g,%.6g,%.6g,%ld,%ld,%ld,%ld,%ld,%.6g,%.6g,%.6g,%.6g,%s\n", sc->name,
                    wp_methods[m], wp_atol_m[i], REPS, p->med_s, p->min_s, p->max_s, s->steps, s->rejected,
                    s->force_evals, s->jac_evals, gsl ? -1L : s->factorizations, p->err.pos_final_m,
                    p->err.pos_snap_m, p->err.force_rel, p->err.kappaL_abs, p->note);
        }
}

static void print_headline(const bench_scene *sc, wp_point pts[][N_TOL], FILE *csv)
{
    const double levels_m[] = {1e-5, 1e-6, 1e-7};
    printf("\n### Headline %s: wall time at equal error (largest bead-position error over the snapshots)\n\n",
           sc->name);
    printf("| error (mm) | rodas4 (ms) | cvode-best (ms) | cvode-default (ms) | gsl-msbdf (ms) | "
           "speed-up vs cvode-best | vs cvode-default | vs msbdf |\n|---|---|---|---|---|---|---|---|\n");
    /* msbdf may have no curve at all, only capped runs: the time they ran
     * bounds its time at any error from below */
    double msbdf_floor_s = 0.0;
    for (int i = 0; i < N_TOL; i++) msbdf_floor_s = fmax(msbdf_floor_s, pts[3][i].floor_s);
    for (size_t l = 0; l < 3; l++) {
        double t[4];
        for (size_t m = 0; m < 4; m++) t[m] = time_at_error(pts[m], levels_m[l]);
        const int bound = isnan(t[3]) && msbdf_floor_s > 0;
        if (bound) t[3] = msbdf_floor_s;
        printf("| %.0e | %.2f | %.2f | %.2f | %s%.2f | %.2f | %.2f | %s%.2f |\n", 1e3 * levels_m[l], 1e3 * t[0],
               1e3 * t[1], 1e3 * t[2], bound ? ">= " : "", 1e3 * t[3], t[1] / t[0], t[2] / t[0], bound ? ">= " : "",
               t[3] / t[0]);
        fprintf(csv, "%s,%.3g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%d\n", sc->name, levels_m[l], t[0], t[1], t[2], t[3],
                t[1] / t[0], t[2] / t[0], t[3] / t[0], bound);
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
    if (bench_trace_run(&ref, sc, "rodas4", bench_stepper_cvode, &o, &err) < 0 || ref.res.status != BK_INTEG_OK) {
        fprintf(stderr, "bench: reference: %s%s\n", err.msg, ref.res.msg);
        return -1;
    }
    /* the reference checked by a second method: CVODE's BDF at the same tolerance */
    bench_errors xe;
    if (bench_trace_run(&chk, sc, "cvode-best", bench_stepper_cvode, &o, &err) == 0 && chk.res.status == BK_INTEG_OK) {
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
    explicit_probe(sc, "gsl-rkf45", 1e-7, csv);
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
    const char *const methods[] = {"rodas4", "cvode-best", "gsl-msbdf"};
    printf("\n## Cost against N (paper-fast to 0.25 s, atol 1e-7 m; median of 3 runs, 1 when slower than 8 s)\n\n");
    printf("| N | method | wall (ms) | steps | time per step (us) | per step per bead (ns) | note |\n"
           "|---|---|---|---|---|---|---|\n");
    for (size_t i = 0; i < sizeof Ns / sizeof Ns[0]; i++) {
        bench_scene sc;
        bk_err err = {0};
        if (bench_scene_paper(&sc, "paper-fast", Ns[i], 0.05, 0.015, 0.25, fast_snap_s, 2, &err) < 0) continue;
        for (size_t m = 0; m < 3; m++) {
            const int dense = strcmp(methods[m], "gsl-msbdf") == 0;
            if (dense && Ns[i] > 2400) {
                /* a dense Jacobian of 8000^2 doubles is 0.5 GB and one LU ~1e2 s */
                printf("| %zu | %s | - | - | - | - | skipped: dense %zu x %zu |\n", Ns[i], methods[m],
                       2 * Ns[i] - 2, 2 * Ns[i] - 2);
                continue;
            }
            bk_integ_opts o;
            opts_for(&o, 1e-7, dense ? 20.0 : 120.0);
            double w[3];
            bench_result res = {0};
            int reps = 3, k;
            for (k = 0; k < reps; k++) {
                bench_run(&sc, methods[m], bench_stepper_cvode, &o, NULL, NULL, &res, &err);
                w[k] = res.wall_s;
                if (res.status != BK_INTEG_OK || res.wall_s > slow_run_s) { k++; break; }
            }
            qsort(w, (size_t)k, sizeof w[0], cmp_d);
            double med = w[k / 2], per = med / (double)(res.stats.steps > 0 ? res.stats.steps : 1);
            char note[128] = "";
            if (res.status != BK_INTEG_OK) snprintf(note, sizeof note, "%.120s", res.msg);
            printf("| %zu | %s | %.1f | %ld | %.1f | %.1f | %s |\n", Ns[i], methods[m], 1e3 * med, res.stats.steps,
                   1e6 * per, 1e9 * per / (double)(Ns[i] + 1), note);
            fprintf(csv, "%zu,%s,%.6g,%ld,%.6g,%d,%s\n", Ns[i], methods[m], med, res.stats.steps, per, k, note);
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
                        "jac_evals,factorizations,pos_err_final_m,pos_err_snap_m,force_rel_err,kappaL_err,note");
    FILE *fh = open_csv(&hl, "headline.csv",
                        "case,error_m,rodas4_s,cvode_best_s,cvode_default_s,msbdf_s,ratio_cvode_best,"
                        "ratio_cvode_default,ratio_msbdf,msbdf_is_lower_bound");
    FILE *fc = open_csv(&cn, "cost_n.csv", "N,method,wall_median_s,steps,time_per_step_s,reps,note");
    FILE *fs = open_csv(&sp, "convergence.csv", "N,N_ref,max_bead_distance_m,observed_order");
    if (!fw || !fh || !fc || !fs) return 1;
    print_machine(stdout);
    const double slow_snap_s[] = {10.0, 33.3};
    const struct { const char *name; double v0, stop, t_end; const double *snap; } cases[] = {
        {"paper-fast", 0.05, 0.015, 0.25, fast_snap_s}, {"paper-slow", 6.2e-4, 0.021, 33.3, slow_snap_s}};
    for (size_t c = 0; c < (quick ? 1u : 2u); c++) {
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
    if (!quick) {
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
    if (argc > 1 && strcmp(argv[1], "one") == 0) return one_run(argc - 1, argv + 1);
    if (argc > 1 && strcmp(argv[1], "frames") == 0) return bench_frames_run();
    if (argc > 1 && strcmp(argv[1], "process") == 0)
        return bench_process_run(argc > 2 ? argv[2] : "build/buckle");
    return bench_all(0);
}
