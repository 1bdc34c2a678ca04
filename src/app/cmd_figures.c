/* cmd_figures: `buckle figures`: its flags into a bk_figures_job, then
 * app/figures does the work (see include/app/figures.h). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/commands.h"
#include "app/figures.h"

static int parse_number(const char *s, double *v)
{
    char *end;
    errno = 0;
    *v = strtod(s, &end);
    return end != s && *end == 0;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: buckle figures RUN_DIR... [--fig 1,3,4,5|all] [--format pdf|svg|png]\n"
            "                      [--width 8.6cm|17.8cm] [--dpi N] [--set figure.KEY=VALUE]\n"
            "                      [--fig1-max R] [-o DIR]\n"
            "\n"
            "The paper's figures from finished `buckle run` folders (run.txt, forces.csv,\n"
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
            "        experiment columns from RUN/tracked.csv or RUN/track/tracked.csv\n"
            "\n"
            "  --fig LIST     which figures (default all)\n"
            "  --format F     pdf (default), svg or png\n"
            "  --width W      figure width with its unit: 8.6cm (one column, default) or 17.8cm\n"
            "  --dpi N        pixels per inch of png figures (default 300)\n"
            "  --fig1-max R   right end of Fig. 1 in P/P_c (default 20)\n"
            "  --set figure.KEY=VALUE  any option below\n"
            "  -o DIR         output directory (default out/figures)\n"
            "\noptions (section.key, unit, default, meaning):\n");
    for (size_t i = 0; i < bk_fig_option_count; i++) {
        const bk_option *o = &bk_fig_option_table[i];
        fprintf(f, "  %s.%-8s %-7s %-6s %s\n", o->section, o->key, o->unit, o->def, o->doc);
    }
    fprintf(f, "\nEach file is written to NAME.tmp and renamed when whole.\n"
               "exit status: 0 ok, 1 write failure, 2 bad arguments or a missing or malformed run folder.\n");
}

/* ---- arguments and main --------------------------------------------------- */

static int parse_fig_list(bk_figures_job *a, const char *list, bk_err *err)
{
    memset(a->want, 0, sizeof a->want);
    if (!strcmp(list, "all")) { a->want[1] = a->want[3] = a->want[4] = a->want[5] = 1; return 0; }
    for (const char *p = list; *p;) {
        char *end;
        long k = strtol(p, &end, 10);
        if (end == p || (k != 1 && k != 3 && k != 4 && k != 5) || (*end && *end != ','))
            return bk_err_set(err, "--fig: expected a list of 1, 3, 4, 5 or \"all\", got \"%s\"", list);
        a->want[k] = 1;
        p = *end ? end + 1 : end;
    }
    return 0;
}

static int set_fig_option(bk_figures_job *a, const char *key, const char *value, bk_err *err)
{
    /* Points are not an SI unit the option parser knows: "9pt" means 9. */
    char bare[64];
    size_t n = strlen(value);
    if (n > 2 && n < sizeof bare && !strcmp(value + n - 2, "pt")) {
        memcpy(bare, value, n - 2);
        bare[n - 2] = 0;
        value = bare;
    }
    return bk_options_set_key(bk_fig_option_table, bk_fig_option_count, &a->o, key, value, err);
}

static int parse_set(bk_figures_job *a, const char *assign, bk_err *err)
{
    const char *eq = strchr(assign, '=');
    if (strncmp(assign, "figure.", 7) || !eq)
        return bk_err_set(err, "--set expects figure.KEY=VALUE, got \"%s\"", assign);
    char key[64];
    size_t n = (size_t)(eq - assign - 7);
    if (n >= sizeof key) return bk_err_set(err, "--set: key too long");
    memcpy(key, assign + 7, n);
    key[n] = 0;
    return set_fig_option(a, key, eq + 1, err);
}

static int parse_one(bk_figures_job *a, int argc, char **argv, int *i, bk_err *err)
{
    const char *opt = argv[*i];
    if (opt[0] != '-') {
        if (a->n_runs >= BK_FIGURES_MAX_RUNS) return bk_err_set(err, "at most %d run folders", BK_FIGURES_MAX_RUNS);
        a->runs[a->n_runs++] = opt;
        return 0;
    }
    if (*i + 1 >= argc) return bk_err_set(err, "%s needs a value", opt);
    const char *v = argv[++*i];
    if (!strcmp(opt, "--fig")) return parse_fig_list(a, v, err);
    if (!strcmp(opt, "--format")) return set_fig_option(a, "format", v, err);
    if (!strcmp(opt, "--width")) return set_fig_option(a, "width", v, err);
    if (!strcmp(opt, "--dpi")) return set_fig_option(a, "dpi", v, err);
    if (!strcmp(opt, "--set")) return parse_set(a, v, err);
    if (!strcmp(opt, "-o")) { a->out = v; return 0; }
    if (!strcmp(opt, "--fig1-max")) {
        if (!parse_number(v, &a->fig1_max) || !(a->fig1_max > 1.5) || a->fig1_max > 1e4)
            return bk_err_set(err, "--fig1-max: expected P/P_c between 1.5 and 10000, got \"%s\"", v);
        return 0;
    }
    return bk_err_set(err, "unknown option \"%s\" (see buckle figures --help)", opt);
}

static int parse_args(bk_figures_job *a, int argc, char **argv, bk_err *err)
{
    memset(a, 0, sizeof *a);
    a->out = "out/figures";
    a->fig1_max = 20;
    a->want[1] = a->want[3] = a->want[4] = a->want[5] = 1;
    if (bk_fig_opts_defaults(&a->o, err)) return -1;
    for (int i = 1; i < argc; i++)
        if (parse_one(a, argc, argv, &i, err)) return -1;
    int need_runs = a->want[3] || a->want[4] || a->want[5];
    if (need_runs && a->n_runs == 0) return bk_err_set(err, "no RUN_DIR given (see buckle figures --help)");
    return 0;
}

int bk_cmd_figures(int argc, char **argv)
{
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) { usage(stdout); return BK_EXIT_OK; }
    bk_figures_job a;
    bk_err err = {0};
    if (parse_args(&a, argc, argv, &err)) {
        fprintf(stderr, "buckle figures: %s\n", err.msg);
        return BK_EXIT_USAGE;
    }
    if (bk_figures_make(&a, &err) == 0) return BK_EXIT_OK;
    fprintf(stderr, "buckle figures: %s\n", err.msg);
    return bk_err_exit_status(&err);
}
