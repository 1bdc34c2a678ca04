/* cmd_ensemble: `buckle ensemble SCENE --members M --seed S ...` and
 * `buckle ensemble --collect DIR`. */
#include <stddef.h>
#include <stdio.h>
#include <unistd.h>

#include "app/ensemble.h"
#include "cli/commands.h"
#include "cli/flags.h"

typedef struct ens_job {
    bk_scene scene;  /* first: the scene flags take the job for its scene */
    const char *out, *collect, *perturb;
    int quiet, frames;
    long members, seed, modes, jobs;
} ens_job;

#define J ((ens_job *)j)
static int members(void *j, const char *v, bk_err *e) { return bk_cli_long(v, 1, 1000000, &J->members, e); }
static int seed(void *j, const char *v, bk_err *e) { return bk_cli_long(v, 0, 4294967295L, &J->seed, e); }
static int modes(void *j, const char *v, bk_err *e) { return bk_cli_long(v, 1, 10000, &J->modes, e); }
static int jobs(void *j, const char *v, bk_err *e) { return bk_cli_long(v, 1, 1024, &J->jobs, e); }
static int init(void *j, bk_err *e)
{
    (void)e;
    J->seed = 1;
    J->modes = -1;
    J->jobs = sysconf(_SC_NPROCESSORS_ONLN);
    return 0;
}
static int run(void *j, const bk_cli_call *call, bk_err *e)
{
    if (J->collect) {
        if (bk_ensemble_collect(J->collect, NULL, 0, e) < 0) return -1;
        if (!J->quiet) fprintf(stderr, "buckle: ensemble: wrote %s/ensemble.csv\n", J->collect);
        return 0;
    }
    if (J->members < 1) return bk_err_input(e, "--members M is required");
    if (bk_scene_validate(&J->scene, e) < 0) return -1;
    double amp = J->scene.perturb_m > 0 ? J->scene.perturb_m : 1e-4;
    if (J->perturb && bk_unit_parse(J->perturb, "m", &amp, e) < 0) return bk_err_prefix(e, "--perturb");
    char dir[1024];
    snprintf(dir, sizeof dir, J->out ? "%s" : "out/%s-ensemble", J->out ? J->out : J->scene.name);
    bk_ensemble_opts eo = {J->members, J->seed, amp, J->modes > 0 ? J->modes : J->scene.perturb_modes,
                           (int)J->jobs, dir, J->quiet, J->frames, call->stop};
    return bk_ensemble_run(&J->scene, &eo, e);
}
#undef J

static const bk_flag flags[] = {
    {"--members", NULL, "M", members, "number of members (1 to 10^6)", 0, 0, 0},
    {"--seed", NULL, "S", seed, "seed of member 0 (default 1)", 0, 0, 0},
    {"--perturb", NULL, "AMP", NULL,
     "perturbation amplitude, m or with a unit (default: the scene's initial.perturb,\n"
     "or 0.1 mm when that is 0)", 0, 0, offsetof(ens_job, perturb)},
    {"--modes", NULL, "K", modes, "modes in the perturbation (default: initial.perturb_modes)", 0, 0, 0},
    {"--jobs", NULL, "J", jobs, "members run at a time (default: the number of cores)", 0, 0, 0},
    {"--frames", NULL, NULL, NULL, "also render each member's frames (off by default)", 0, 0, offsetof(ens_job, frames)},
    {"--collect", NULL, "DIR", NULL, "only aggregate the member_* folders in DIR", 0, 0, offsetof(ens_job, collect)},
    {"--out", "-o", "DIR", NULL, "ensemble folder (default out/<scene name>-ensemble)", 0, 0, offsetof(ens_job, out)},
    {"--quiet", "-q", NULL, NULL, "no progress on stderr", 0, 0, offsetof(ens_job, quiet)},
};

static const bk_command_spec spec = {
    .name = "ensemble",
    .synopsis = "[SCENE.ini | PRESET] --members M [--seed S] [--perturb AMP] [--modes K]\n"
                "                       [--jobs J] [--frames] [--set section.key=value]... [-o DIR] [--quiet]\n"
                "       buckle ensemble --collect DIR",
    .about =
        "Runs M members of the scene, member k with initial.seed = S + k and a random perturbation of the\n"
        "initial shape AMP * sum_{k<=K} xi_k sin(pi s/L) sin(k pi s/L) / k^2 (xi_k standard normal), as\n"
        "ordinary runs in DIR/member_NNNN/, J at a time. Then writes\n"
        "  DIR/ensemble.csv          t_s, quantity (kappaL, P_fixed_N, P_moving_N, n_inflect), n, mean, sd,\n"
        "                            q05, q25, median, q75, q95, n_undefined, at output.shapes_at\n"
        "  DIR/ensemble_members.csv  member, t_s, kappaL, P_fixed_N, P_moving_N, n_inflect\n"
        "Results do not depend on J. --collect aggregates member_* folders made elsewhere (for example by\n"
        "cluster jobs running `buckle run SCENE --set initial.seed=K ... -o DIR/member_K`, K zero-padded\n"
        "to 4 digits).",
    BK_CLI_JOB(ens_job, init, run, NULL),
    BK_CLI_FLAGS(flags),
    BK_CLI_SCENE_ARGUMENT,
    .interruptible = 1,
};

int bk_cmd_ensemble(int argc, char **argv) { return bk_cli_main(&spec, argc, argv); }
