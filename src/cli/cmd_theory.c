/* cmd_theory: `buckle theory`, the command-line face of app/theory_table. */
#include <stdio.h>
#include <string.h>

#include "app/theory_table.h"
#include "cli/commands.h"
#include "cli/flags.h"

static int set_key(void *j, const char *key, const char *v, bk_err *e)
{
    return bk_options_set_key(bk_theory_option_table, bk_theory_option_count, j, key, v, e);
}
static int EI(void *j, const char *v, bk_err *e) { return set_key(j, "EI", v, e); }
static int c(void *j, const char *v, bk_err *e) { return set_key(j, "c", v, e); }
static int L(void *j, const char *v, bk_err *e) { return set_key(j, "L", v, e); }
static int modes(void *j, const char *v, bk_err *e) { return set_key(j, "modes", v, e); }
static int out(void *j, const char *v, bk_err *e) { return set_key(j, "o", v, e); }
static int p(void *j, const char *v, bk_err *e) { return bk_theory_job_set_load(j, "--p", v, e); }
static int ratio(void *j, const char *v, bk_err *e) { return bk_theory_job_set_load(j, "--ratio", v, e); }
static int range(void *j, const char *v, bk_err *e) { return bk_theory_job_set_load(j, "--ratio-range", v, e); }
static int init(void *j, bk_err *e) { return bk_theory_job_init(j, e); }
static int run(void *j, const bk_cli_call *call, bk_err *e) { (void)call; return bk_theory_table_write(j, e); }
static void fini(void *j) { bk_theory_job_free(j); }

static const bk_flag flags[] = {
    {"--p", NULL, "P", p, "dimensionless load p = L^2 P / EI (critical: 4 pi^2)", 0, 0, 0},
    {"--ratio", NULL, "R", ratio, "P / Pc with Pc = 4 pi^2 EI / L^2", 0, 0, 0},
    {"--ratio-range", NULL, "A:B:S", range,
     "P / Pc from A to B (inclusive) in steps of S (default 0:20:0.5);\n"
     "--p, --ratio and --ratio-range are alternatives", 0, 0, 0},
    {"--modes", NULL, "K", modes, "modes per parity, n = 1..K in descending gamma (default 3)", 0, 0, 0},
    {"--EI", NULL, "N*m^2", EI, "bending stiffness E I (default: the paper's strip, 8.33e-7 N m^2)", 0, 0, 0},
    {"--c", NULL, "N*s/m^2", c, "drag coefficient per unit length (default 9.1, the paper's 91 dyn s/cm^2)", 0, 0, 0},
    {"--L", NULL, "m", L, "filament length (default 0.29 m); values take unit suffixes, e.g. 29cm", 0, 0, 0},
    {"--output", "-o", "FILE.csv", out, "CSV file to write (via FILE.tmp and rename); default stdout", 0, 0, 0},
};

static const bk_command_spec spec = {
    .name = "theory",
    .synopsis = "[--p P | --ratio P/Pc | --ratio-range A:B:STEP] [--modes K]\n"
                "                     [--EI N*m^2] [--c N*s/m^2] [--L m] [-o FILE.csv]",
    .about = "Normal modes Psi(s) exp(Gamma t) of a clamped-clamped filament under a constant\n"
             "compressive load P in a viscous fluid: growth rates and wavenumbers as CSV.",
    BK_CLI_JOB(bk_theory_job, init, run, fini),
    BK_CLI_FLAGS(flags),
    .tail = "columns: p, P_over_Pc, P_N, parity (+1 symmetric, -1 antisymmetric), n,\n"
            "  gamma = Gamma c L^4/EI, Gamma_1_per_s, gamma_approx (paper, eps = 0),\n"
            "  kappa_plus_L, kappa_minus_L (real part), kappa_minus_im_L (imaginary part,\n"
            "  decaying modes), kappaeff_L, kappaeff_L_sd, kappaeff_L_se, n_inflect\n"
            "  (inflection criterion), fastest (1 for the fastest mode at that load; both\n"
            "  on a tie).\n",
};

int bk_cmd_theory(int argc, char **argv) { return bk_cli_main(&spec, argc, argv); }
