/* cmd_figures: `buckle figures`: its flags into a bk_figures_job, then
 * app/figures does the work (see include/app/figures.h). */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/figures.h"
#include "cli/commands.h"
#include "cli/flags.h"

#define J ((bk_figures_job *)j)
static int run_dir(void *j, const char *v, bk_err *e)
{
    if (J->n_runs >= BK_FIGURES_MAX_RUNS) return bk_err_input(e, "at most %d run folders", BK_FIGURES_MAX_RUNS);
    J->runs[J->n_runs++] = v;
    return 0;
}

static int fig_list(void *j, const char *list, bk_err *e)
{
    memset(J->want, 0, sizeof J->want);
    if (!strcmp(list, "all")) { J->want[1] = J->want[3] = J->want[4] = J->want[5] = 1; return 0; }
    for (const char *p = list; *p;) {
        char *end;
        long k = strtol(p, &end, 10);
        if (end == p || (k != 1 && k != 3 && k != 4 && k != 5) || (*end && *end != ','))
            return bk_err_input(e, "expected a list of 1, 3, 4, 5 or \"all\", got \"%s\"", list);
        J->want[k] = 1;
        p = *end ? end + 1 : end;
    }
    return 0;
}

/* Points are not an SI unit the option parser knows: "9pt" means 9. */
static int set_key(void *j, const char *key, const char *value, bk_err *e)
{
    char bare[64];
    size_t n = strlen(value);
    if (n > 2 && n < sizeof bare && !strcmp(value + n - 2, "pt")) {
        memcpy(bare, value, n - 2);
        bare[n - 2] = 0;
        value = bare;
    }
    return bk_options_set_key(bk_fig_option_table, bk_fig_option_count, &J->o, key, value, e);
}

static int set(void *j, const char *assign, bk_err *e)
{
    const char *eq = strchr(assign, '=');
    char key[64];
    size_t n = eq ? (size_t)(eq - assign) : 0;
    if (strncmp(assign, "figure.", 7) || !eq || n - 7 >= sizeof key)
        return bk_err_input(e, "--set expects figure.KEY=VALUE, got \"%s\"", assign);
    memcpy(key, assign + 7, n - 7);
    key[n - 7] = 0;
    return set_key(j, key, eq + 1, e);
}
static int format(void *j, const char *v, bk_err *e) { return set_key(j, "format", v, e); }
static int width(void *j, const char *v, bk_err *e) { return set_key(j, "width", v, e); }
static int dpi(void *j, const char *v, bk_err *e) { return set_key(j, "dpi", v, e); }
static int fig1_max(void *j, const char *v, bk_err *e)
{
    char *end;
    J->fig1_max = strtod(v, &end);
    if (end == v || *end || !(J->fig1_max > 1.5) || J->fig1_max > 1e4)
        return bk_err_input(e, "expected P/P_c between 1.5 and 10000, got \"%s\"", v);
    return 0;
}
static size_t groups(void *j, bk_optgroup *g, size_t cap)
{
    if (cap < 1) return 0;
    g[0] = (bk_optgroup){"figure", bk_fig_option_table, bk_fig_option_count, j ? &J->o : NULL};
    return 1;
}
static int init(void *j, bk_err *e)
{
    J->out = "out/figures";
    J->fig1_max = 20;
    J->want[1] = J->want[3] = J->want[4] = J->want[5] = 1;
    return bk_fig_opts_defaults(&J->o, e);
}
static int run(void *j, const bk_cli_call *call, bk_err *e)
{
    (void)call;
    if ((J->want[3] || J->want[4] || J->want[5]) && J->n_runs == 0)
        return bk_err_input(e, "no RUN_DIR given (see buckle figures --help)");
    return bk_figures_make(J, e);
}
#undef J

static const bk_flag flags[] = {
    {"--fig", NULL, "LIST", fig_list, "which figures: 1,3,4,5 or all (default all)", 0, 0, 0},
    {"--format", NULL, "F", format, "pdf (default), svg or png", 0, 0, 0},
    {"--width", NULL, "W", width, "figure width with its unit: 8.6cm (one column, default) or 17.8cm", 0, 0, 0},
    {"--dpi", NULL, "N", dpi, "pixels per inch of png figures (default 300)", 0, 0, 0},
    {"--fig1-max", NULL, "R", fig1_max, "right end of Fig. 1 in P/P_c (default 20)", 0, 0, 0},
    {"--out", "-o", "DIR", NULL, "output directory (default out/figures)", 0, 0, offsetof(bk_figures_job, out)},
};

static const bk_command_spec spec = {
    .name = "figures",
    .synopsis = "RUN_DIR... [--fig 1,3,4,5|all] [--format pdf|svg|png]\n"
                "                      [--width 8.6cm|17.8cm] [--dpi N] [--set figure.KEY=VALUE]\n"
                "                      [--fig1-max R] [-o DIR]",
    .about = "The paper's figures from finished `buckle run` folders (run.txt, forces.csv,\n"
             "kappa.csv, shapes/), with the theory computed as needed:\n"
             "  fig1  kappa_+- L of the first symmetric and antisymmetric modes against P/P_c,\n"
             "        their inflection kappa_eff L (thick, with its jumps), sqrt(p/2) (dashed);\n"
             "        inset: a mode with its inflection points (theory only, no run needed)\n"
             "  fig3  snapshot panels at each run's output.shapes_at: the rendered frame (or\n"
             "        the camera frame from RUN/camera/), the tracked (green) and simulated\n"
             "        (yellow) shapes 1 cm below, scale bars of 3 cm and 1 cm\n"
             "  fig4  clamp forces P_moving, P_fixed [mN] against t [s] (log), kappa_eff L dots\n"
             "  fig5  kappa_eff L against the mean clamp force after its maximum [mN], every\n"
             "        run, with the theory's kappa_+ L of the first symmetric mode\n"
             "  table1.csv, table1.md  kappa L at the shapes_at times with standard errors;\n"
             "        experiment columns from RUN/tracked.csv or RUN/track/tracked.csv",
    BK_CLI_JOB(bk_figures_job, init, run, NULL),
    BK_CLI_FLAGS(flags),
    .positional = "RUN_DIR",
    .max_positional = -1,
    .positional_apply = run_dir,
    .set = set,
    .groups = groups,
    .tail = "Each file is written to NAME.tmp and renamed when whole.\n",
};

int bk_cmd_figures(int argc, char **argv) { return bk_cli_main(&spec, argc, argv); }
