/* bench_main: `make bench`. Measures, never asserts: wall time (median of
 * repeated runs, with min and max), integrator work and the shape error
 * against a run 1000x tighter, for the presets and for growing N.
 * Writes the tables to stdout and CSV to out/bench/. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/output.h"
#include "physics/shape.h"
#include "physics/sim.h"

typedef struct bench_case {
    const char *name;
    double v0_m_s, stop_disp_m, t_end_s;
} bench_case;

typedef struct result {
    double wall_med_s, wall_min_s, wall_max_s;
    bk_integ_stats stats;
    double *beads;
} result;

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* One run of the physics alone: advance to every frame time at 60 fps
 * (as `buckle run` does), no files. */
static int run_once(const bench_case *c, size_t N, const char *method, double atol, result *res, double *wall)
{
    bk_model m;
    bk_model_init(&m, N, 0.29, 4e-3, 100e-6, 2.5e9, 9.1);
    double *r = malloc(2 * (N + 1) * sizeof *r), A0 = 1e-3;
    bk_err err;
    bk_shape_modes(N, m.length_m, &A0, 1, r, &err);
    bk_protocol_params pp = {.kind = BK_PROTO_SPEED, .v0_m_s = c->v0_m_s, .stop_disp_m = c->stop_disp_m};
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    o.atol_m = atol;
    o.rtol = 0;
    double t0 = now_s();
    bk_sim *s = bk_sim_alloc(&m, &pp, r, method, &o, &err);
    free(r);
    if (!s) { fprintf(stderr, "bench: %s\n", err.msg); return -1; }
    size_t nf = (size_t)floor(c->t_end_s * 60.0);
    for (size_t k = 1; k <= nf + 1; k++) {
        double t = k <= nf ? (double)k / 60.0 : c->t_end_s;
        if (bk_sim_advance(s, t, &err) != BK_INTEG_OK) {
            fprintf(stderr, "bench: %s\n", err.msg);
            bk_sim_free(s);
            return -1;
        }
    }
    *wall = now_s() - t0;
    res->stats = *bk_integrator_stats(bk_sim_integrator(s));
    if (res->beads) memcpy(res->beads, bk_sim_beads(s), 2 * (N + 1) * sizeof(double));
    bk_sim_free(s);
    return 0;
}

static int measure(const bench_case *c, size_t N, const char *method, double atol, int reps, result *res)
{
    double w[32];
    for (int i = 0; i < reps; i++)
        if (run_once(c, N, method, atol, res, &w[i]) < 0) return -1;
    qsort(w, (size_t)reps, sizeof w[0], cmp_d);
    res->wall_med_s = w[reps / 2];
    res->wall_min_s = w[0];
    res->wall_max_s = w[reps - 1];
    return 0;
}

static double max_dist(const double *a, const double *b, size_t N)
{
    double d = 0;
    for (size_t n = 0; n <= N; n++) d = fmax(d, hypot(a[2 * n] - b[2 * n], a[2 * n + 1] - b[2 * n + 1]));
    return d;
}

int main(void)
{
    const bench_case cases[] = {{"paper-slow", 6.2e-4, 0.021, 33.3}, {"paper-fast", 0.05, 0.015, 0.25}};
    const double atols[] = {1e-6, 1e-7, 1e-8};
    bk_err err;
    if (bk_mkdir_p("out/bench", &err) < 0) { fprintf(stderr, "bench: %s\n", err.msg); return 1; }
    bk_outfile csv;
    if (bk_outfile_open(&csv, "out/bench", "core.csv", &err) < 0) { fprintf(stderr, "bench: %s\n", err.msg); return 1; }
    fprintf(csv.f, "case,N,method,atol_m,wall_median_s,wall_min_s,wall_max_s,steps,rejected,factorizations,"
                   "final_error_m\n");
    printf("## rodas4 on the presets (N = 150, physics only, 60 outputs/s; median of 7 runs)\n\n");
    printf("| case | atol (m) | wall median (ms) | min..max (ms) | steps | rejected | factorizations | "
           "final shape error vs 1000x tighter (mm) |\n|---|---|---|---|---|---|---|---|\n");
    double ref[302], x[302];
    for (size_t ci = 0; ci < 2; ci++) {
        result rr = {.beads = ref};
        measure(&cases[ci], 150, "rodas4", atols[2] * 1e-3, 1, &rr);
        for (size_t ai = 0; ai < 3; ai++) {
            result r = {.beads = x};
            if (measure(&cases[ci], 150, "rodas4", atols[ai], 7, &r) < 0) return 1;
            double e = max_dist(x, ref, 150);
            printf("| %s | %.0e | %.2f | %.2f..%.2f | %ld | %ld | %ld | %.2e |\n", cases[ci].name, atols[ai],
                   1e3 * r.wall_med_s, 1e3 * r.wall_min_s, 1e3 * r.wall_max_s, r.stats.steps, r.stats.rejected,
                   r.stats.factorizations, 1e3 * e);
            fprintf(csv.f, "%s,150,rodas4,%.3g,%.6g,%.6g,%.6g,%ld,%ld,%ld,%.6g\n", cases[ci].name, atols[ai],
                    r.wall_med_s, r.wall_min_s, r.wall_max_s, r.stats.steps, r.stats.rejected,
                    r.stats.factorizations, e);
        }
    }
    printf("\n## Cost against N (paper-fast to 0.25 s, atol 1e-7 m, median of 3 runs)\n\n");
    printf("| N | wall median (ms) | steps | time per step (us) | per step per bead (ns) |\n|---|---|---|---|---|\n");
    const size_t Ns[] = {150, 600, 2400};
    for (size_t i = 0; i < 3; i++) {
        result r = {.beads = NULL};
        if (measure(&cases[1], Ns[i], "rodas4", 1e-7, 3, &r) < 0) return 1;
        double per = r.wall_med_s / (double)r.stats.steps;
        printf("| %zu | %.1f | %ld | %.1f | %.1f |\n", Ns[i], 1e3 * r.wall_med_s, r.stats.steps, 1e6 * per,
               1e9 * per / (double)(Ns[i] + 1));
        fprintf(csv.f, "paper-fast,%zu,rodas4,1e-7,%.6g,%.6g,%.6g,%ld,%ld,%ld,nan\n", Ns[i], r.wall_med_s,
                r.wall_min_s, r.wall_max_s, r.stats.steps, r.stats.rejected, r.stats.factorizations);
    }
    if (bk_outfile_close(&csv, &err) < 0) { fprintf(stderr, "bench: %s\n", err.msg); return 1; }
    printf("\nCSV: out/bench/core.csv\n");
    return 0;
}
