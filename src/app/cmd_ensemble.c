/* cmd_ensemble: `buckle ensemble SCENE --members M --seed S ...` and
 * `buckle ensemble --collect DIR`. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/commands.h"
#include "app/interrupt.h"
#include "app/ensemble.h"
#include "base/option.h"

static void usage(FILE *f)
{
    fprintf(f,
            "usage: buckle ensemble [SCENE.ini | PRESET] --members M [--seed S] [--perturb AMP] [--modes K]\n"
            "                       [--jobs J] [--frames] [--set section.key=value]... [-o DIR] [--quiet]\n"
            "       buckle ensemble --collect DIR\n"
            "\n"
            "Runs M members of the scene, member k with initial.seed = S + k and a random perturbation of the\n"
            "initial shape AMP * sum_{k<=K} xi_k sin(pi s/L) sin(k pi s/L) / k^2 (xi_k standard normal), as\n"
            "ordinary runs in DIR/member_NNNN/, J at a time (default: the number of cores). Then writes\n"
            "  DIR/ensemble.csv          t_s, quantity (kappaL, P_fixed_N, P_moving_N, n_inflect), n, mean, sd,\n"
            "                            q05, q25, median, q75, q95, n_undefined, at output.shapes_at\n"
            "  DIR/ensemble_members.csv  member, t_s, kappaL, P_fixed_N, P_moving_N, n_inflect\n"
            "Results do not depend on J. --collect aggregates member_* folders made elsewhere (for example by\n"
            "cluster jobs running `buckle run SCENE --set initial.seed=K ... -o DIR/member_K`, K zero-padded\n"
            "to 4 digits).\n"
            "\n"
            "  --members M    number of members (>= 1)\n"
            "  --seed S       seed of member 0 (default 1)\n"
            "  --perturb AMP  perturbation amplitude, m or with a unit (default: the scene's initial.perturb,\n"
            "                 or 0.1 mm when that is 0)\n"
            "  --modes K      modes in the perturbation (default: initial.perturb_modes)\n"
            "  --frames       also render each member's frames (off by default)\n"
            "  -o DIR         ensemble folder (default out/<scene name>-ensemble)\n");
}

static int need(int i, int argc, char **argv)
{
    if (i + 1 >= argc) {
        fprintf(stderr, "buckle ensemble: %s needs a value\n", argv[i]);
        return 0;
    }
    return 1;
}

static int parse_long(const char *flag, const char *v, long lo, long *out)
{
    char *end;
    long x = strtol(v, &end, 10);
    if (end == v || *end || x < lo) {
        fprintf(stderr, "buckle ensemble: %s must be an integer >= %ld, got \"%s\"\n", flag, lo, v);
        return 0;
    }
    *out = x;
    return 1;
}

int bk_cmd_ensemble(int argc, char **argv)
{
    const char *scene_arg = "paper-slow", *out = NULL, *collect = NULL, *perturb = NULL;
    const char *sets[256];
    int nsets = 0, quiet = 0, frames = 0;
    long members = 0, seed = 1, modes = -1, jobs = sysconf(_SC_NPROCESSORS_ONLN);
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) { usage(stdout); return BK_EXIT_OK; }
        if (!strcmp(a, "--quiet") || !strcmp(a, "-q")) { quiet = 1; continue; }
        if (!strcmp(a, "--frames")) { frames = 1; continue; }
        if (a[0] == '-' && !need(i, argc, argv)) return BK_EXIT_USAGE;
        if (!strcmp(a, "--members")) { if (!parse_long(a, argv[++i], 1, &members)) return BK_EXIT_USAGE; }
        else if (!strcmp(a, "--seed")) { if (!parse_long(a, argv[++i], 0, &seed)) return BK_EXIT_USAGE; }
        else if (!strcmp(a, "--modes")) { if (!parse_long(a, argv[++i], 1, &modes)) return BK_EXIT_USAGE; }
        else if (!strcmp(a, "--jobs")) { if (!parse_long(a, argv[++i], 1, &jobs)) return BK_EXIT_USAGE; }
        else if (!strcmp(a, "--perturb")) perturb = argv[++i];
        else if (!strcmp(a, "--collect")) collect = argv[++i];
        else if (!strcmp(a, "-o")) out = argv[++i];
        else if (!strcmp(a, "--set")) { if (nsets < 256) sets[nsets++] = argv[++i]; }
        else if (a[0] == '-') {
            fprintf(stderr, "buckle ensemble: unknown option %s (see buckle ensemble --help)\n", a);
            return BK_EXIT_USAGE;
        } else scene_arg = a;
    }
    bk_err err;
    if (collect) {
        if (bk_ensemble_collect(collect, NULL, 0, &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
        if (!quiet) fprintf(stderr, "buckle: ensemble: wrote %s/ensemble.csv\n", collect);
        return BK_EXIT_OK;
    }
    if (members < 1) { fprintf(stderr, "buckle ensemble: --members M is required\n"); return BK_EXIT_USAGE; }
    static bk_scene scene;
    if (bk_scene_load(&scene, scene_arg, &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
    for (int i = 0; i < nsets; i++)
        if (bk_scene_set(&scene, sets[i], &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
    if (bk_scene_validate(&scene, &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
    double amp = scene.perturb_m > 0 ? scene.perturb_m : 1e-4;
    if (perturb && bk_unit_parse(perturb, "m", &amp, &err) < 0) {
        fprintf(stderr, "buckle ensemble: --perturb: %s\n", err.msg);
        return BK_EXIT_USAGE;
    }
    char dir[1024];
    if (out) snprintf(dir, sizeof dir, "%s", out);
    else snprintf(dir, sizeof dir, "out/%s-ensemble", scene.name);
    volatile sig_atomic_t *interrupted = bk_interrupt_install();
    bk_ensemble_opts eo = {members, seed, amp, modes > 0 ? modes : scene.perturb_modes, (int)jobs, dir, quiet,
                           frames, interrupted};
    if (bk_ensemble_run(&scene, &eo, &err) < 0) {
        fprintf(stderr, "buckle: %s\n", err.msg);
        return *interrupted ? BK_EXIT_INTERRUPTED : BK_EXIT_FAILED;
    }
    return BK_EXIT_OK;
}
