/* bench_stress: `make stress`: runs every scene of the stress matrix
 * (stress_check.c), prints the table and the counts, writes out/bench/stress.csv.
 * Exit status 1 when any scene failed a check. */
#include "bench_stress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outfile.h"
#include "bench_cvode.h"
#include "stress_check.h"

#define MAX_SCENES 400

/* a scene that runs longer than this (per run, wall) fails the "steps" check */
static const double scene_cap_s = 30.0;

static const char *result_of(const stress_outcome *o)
{
    return o->refused ? "refused" : o->failed ? "FAILED" : "passed";
}

static void print_row(size_t i, const stress_spec *sp, const stress_outcome *o, FILE *csv)
{
    const char *w = o->refused ? "-" : stress_check_names[o->worst];
    double wr = o->refused ? NAN : o->ratio[o->worst];
    printf("| %zu | %s | %s | %s %.2g | %.2e | %.2f..%.2f | %.1e | %ld | %.2f | %s |\n", i + 1, sp->name, result_of(o),
           w, wr, o->energy_err_J, o->seg_min, o->seg_max, o->half_change_m, o->steps, o->wall_s, o->msg);
    fprintf(csv, "%zu,\"%s\",%s,%s,%.6g", i + 1, sp->name, result_of(o), w, wr);
    for (int c = 0; c < STRESS_N_CHECKS; c++) fprintf(csv, ",%.6g", o->ratio[c]);
    fprintf(csv, ",%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%ld,%.6g,\"%s\"\n", o->dV_J,
            o->diss_J, o->diss_power_J, o->work_J, o->energy_err_J, o->quad_err_J, o->energy_unc_J,
            o->energy_err_tight_J, o->seg_min, o->seg_max, o->asym_m, o->half_change_m,
            o->err_est_m, o->steps, o->wall_s, o->msg);
}

int bench_stress_main(int argc, char **argv)
{
    static stress_spec specs[MAX_SCENES];
    size_t n = stress_matrix(specs, MAX_SCENES);
    /* optional: scenes whose name contains argv[1] ("" for all), the integrator argv[2] */
    const char *only = argc > 1 && argv[1][0] ? argv[1] : NULL;
    const char *method = argc > 2 ? argv[2] : "bdf"; /* the default integrator */
    stress_set_method(method, bench_stepper_cvode);
    const double atol_m = argc > 3 ? atof(argv[3]) : 1e-11; /* the scene default */
    if (!(atol_m > 0)) { fprintf(stderr, "stress: ATOL_M must be > 0, got %s\n", argv[3]); return 2; }
    stress_set_atol(atol_m);
    bk_outfile f = {0};
    bk_err err;
    if (bk_outfile_open(&f, "out/bench", "stress.csv", &err) < 0) {
        fprintf(stderr, "stress: %s\n", err.msg);
        return 1;
    }
    fprintf(f.f, "scene,name,result,worst_check,worst_ratio");
    for (int c = 0; c < STRESS_N_CHECKS; c++) fprintf(f.f, ",ratio_%s", stress_check_names[c]);
    fprintf(f.f, ",dV_J,dissipated_J,dissipated_from_power_J,clamp_work_J,energy_error_J,quadrature_error_J,"
                 "energy_terms_change_tight_J,energy_error_tight_J,seg_min_rel,seg_max_rel,"
                 "asymmetry_m,halving_change_m,error_estimate_m,steps,wall_s,message\n");
    printf("## Stress matrix: %zu scenes, %s at atol %.3g m (and %.3g, %.3g m for the halving check), "
           "wall cap %.0f s per run\n\n", n, method, atol_m, atol_m / 2, atol_m / 16, scene_cap_s);
    printf("Checks pass at ratio <= 1: %s.\n\n", "finite, steps, energy (|dV + dissipated - work| / (3 quadrature "
           "error + 2 |change of the three terms at atol/16| + 1e-4 of the largest term)), segments (|l/dl - 1| / 0.5), symmetry (asymmetry / 100 atol), halving "
           "(|x(atol) - x(atol/2)| / 1.5 |x(atol) - x(atol/16)|: the error of the final shape must at least halve "
           "when atol halves)");
    printf("| # | scene | result | worst check, ratio | energy error (J) | l/dl range | halving change (m) | steps | "
           "time (s) | message |\n|---|---|---|---|---|---|---|---|---|---|\n");
    size_t passed = 0, refused = 0, failed = 0, fail_by[STRESS_N_CHECKS] = {0}, run = 0;
    double total_s = 0.0;
    for (size_t i = 0; i < n; i++) {
        if (only && !strstr(specs[i].name, only)) continue;
        stress_outcome o;
        if (stress_run(&specs[i], scene_cap_s, &o) < 0) {
            fprintf(stderr, "stress: out of memory in %s\n", specs[i].name);
            return 1;
        }
        run++;
        total_s += o.wall_s;
        if (o.refused) refused++;
        else if (o.failed) {
            failed++;
            for (int c = 0; c < STRESS_N_CHECKS; c++)
                if (o.ratio[c] > 1.0) fail_by[c]++;
        } else passed++;
        print_row(i, &specs[i], &o, f.f);
        fflush(stdout);
    }
    printf("\n### Stress summary: %zu scenes, %zu passed, %zu failed, %zu refused as invalid; %.1f s in all\n\n", run,
           passed, failed, refused, total_s);
    printf("| check | scenes failing it |\n|---|---|\n");
    for (int c = 0; c < STRESS_N_CHECKS; c++) printf("| %s | %zu |\n", stress_check_names[c], fail_by[c]);
    if (bk_outfile_close(&f, &err) < 0) { fprintf(stderr, "stress: %s\n", err.msg); return 1; }
    printf("\nCSV: out/bench/stress.csv\n");
    return failed ? 1 : 0;
}
