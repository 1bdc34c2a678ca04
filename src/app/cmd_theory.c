/* cmd_theory: `buckle theory`, the command-line face of physics/theory.
 * Owns its argument parsing, its option table (EI, c, L, modes, output) and
 * the CSV layout: one row per (load, parity, mode). */
#include "app/cmd_theory.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outfile.h"
#include "base/option.h"
#include "physics/theory.h"

#define MAX_LOADS 100000

typedef struct theory_opts {
    double EI_Nm2;   /* bending stiffness E I */
    double c_Pas;    /* drag per unit length, N s/m^2 = Pa s */
    double L_m;      /* filament length */
    long modes;      /* modes per parity */
    char out[BK_OPT_STRLEN];
} theory_opts;

/* Positive reals: the range is checked in parse_args (a closed range
 * cannot exclude 0). EI default: the paper's acetate strip, E = 2.5 GPa, I = w e^3/12 with
 * w = 4 mm, e = 100 um: 2.5e9 * 4e-3 * 1e-12 / 12. */
static const bk_option theory_options[] = {
    {"theory", "EI", BK_OPT_REAL, "N*m^2", "8.3333333333333333e-7", 1, 0, NULL,
     offsetof(theory_opts, EI_Nm2), "bending stiffness E I (paper: E = 2.5 GPa, 4 mm x 100 um strip)"},
    {"theory", "c", BK_OPT_REAL, "Pa*s", "9.1", 1, 0, NULL, offsetof(theory_opts, c_Pas),
     "drag coefficient per unit length, N s/m^2 (paper: 91 dyn s/cm^2)"},
    {"theory", "L", BK_OPT_REAL, "m", "0.29", 1, 0, NULL, offsetof(theory_opts, L_m),
     "filament length"},
    {"theory", "modes", BK_OPT_INT, "1", "3", 1, 1000, NULL, offsetof(theory_opts, modes),
     "modes per parity, n = 1..K in descending gamma"},
    {"theory", "o", BK_OPT_STRING, "", "", 0, -1, NULL, offsetof(theory_opts, out),
     "CSV file to write (via FILE.tmp and rename); empty = stdout"},
};
#define N_OPTIONS (sizeof theory_options / sizeof theory_options[0])

/* Loads to tabulate, as dimensionless p = L^2 P / EI. */
typedef struct load_list {
    size_t n;
    double *p;
} load_list;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: buckle theory [--p P | --ratio P/Pc | --ratio-range A:B:STEP] [--modes K]\n"
            "                     [--EI N*m^2] [--c N*s/m^2] [--L m] [-o FILE.csv]\n"
            "\n"
            "Normal modes Psi(s) exp(Gamma t) of a clamped-clamped filament under a constant\n"
            "compressive load P in a viscous fluid: growth rates and wavenumbers as CSV.\n"
            "\n"
            "load (one of; default --ratio-range 0:20:0.5):\n"
            "  --p P                 dimensionless load p = L^2 P / EI (critical: 4 pi^2)\n"
            "  --ratio R             P / Pc with Pc = 4 pi^2 EI / L^2\n"
            "  --ratio-range A:B:S   P / Pc from A to B (inclusive) in steps of S\n"
            "options:\n");
    for (size_t i = 0; i < N_OPTIONS; i++) {
        const bk_option *o = &theory_options[i];
        char flag[32];
        snprintf(flag, sizeof flag, "%s%s", strcmp(o->key, "o") == 0 ? "-" : "--", o->key);
        fprintf(f, "  %-8s %-8s %s (default %s)\n", flag, o->unit, o->doc, *o->def ? o->def : "stdout");
    }
    fprintf(f,
            "Values accept unit suffixes, e.g. --L 29cm, --c 91dyn*s/cm^2.\n"
            "\n"
            "columns: p, P_over_Pc, P_N, parity (+1 symmetric, -1 antisymmetric), n,\n"
            "  gamma = Gamma c L^4/EI, Gamma_1_per_s, gamma_approx (paper, eps = 0),\n"
            "  kappa_plus_L, kappa_minus_L (real part), kappa_minus_im_L (imaginary part,\n"
            "  decaying modes), kappaeff_L, kappaeff_L_sd, kappaeff_L_se, n_inflect\n"
            "  (inflection criterion), fastest (1 for the fastest mode at that load; both\n"
            "  on a tie).\n"
            "exit status: 0 ok, 1 computation or write failure, 2 bad arguments.\n");
}

static const bk_option *find_option(const char *flag)
{
    const char *name = flag[0] == '-' && flag[1] == '-' ? flag + 2 : flag[0] == '-' ? flag + 1 : NULL;
    if (!name || !*name) return NULL;
    for (size_t i = 0; i < N_OPTIONS; i++)
        if (strcmp(theory_options[i].key, name) == 0) return &theory_options[i];
    if (strcmp(name, "output") == 0) return &theory_options[N_OPTIONS - 1];
    return NULL;
}

static int parse_real(const char *text, const char *what, double *out, bk_err *err)
{
    double v;
    if (bk_unit_parse(text, "1", &v, err) < 0) return bk_err_prefix(err, what);
    if (v < 0) return bk_err_set(err, "%s must be >= 0, got \"%s\"", what, text);
    *out = v;
    return 0;
}

/* "A:B:STEP" in P/Pc into a list of p. */
static int parse_range(const char *text, load_list *loads, bk_err *err)
{
    char buf[256];
    if (snprintf(buf, sizeof buf, "%s", text) >= (int)sizeof buf)
        return bk_err_set(err, "--ratio-range: too long");
    char *c1 = strchr(buf, ':'), *c2 = c1 ? strchr(c1 + 1, ':') : NULL;
    if (!c1 || !c2 || strchr(c2 + 1, ':'))
        return bk_err_set(err, "--ratio-range wants A:B:STEP, got \"%s\"", text);
    *c1 = *c2 = 0;
    double a, b, step;
    if (parse_real(buf, "--ratio-range start", &a, err) < 0 ||
        parse_real(c1 + 1, "--ratio-range end", &b, err) < 0 ||
        parse_real(c2 + 1, "--ratio-range step", &step, err) < 0)
        return -1;
    if (!(b >= a)) return bk_err_set(err, "--ratio-range: end %g is below start %g", b, a);
    if (!(step > 0)) return bk_err_set(err, "--ratio-range: step must be > 0");
    /* the tolerance keeps B itself when (B - A)/STEP is whole up to rounding */
    double count = floor((b - a) / step * (1.0 + 1e-12) + 1e-9) + 1.0;
    if (count > MAX_LOADS) return bk_err_set(err, "--ratio-range: %.0f loads, at most %d", count, MAX_LOADS);
    loads->n = (size_t)count;
    loads->p = malloc(loads->n * sizeof *loads->p);
    if (!loads->p) return bk_err_set(err, "out of memory");
    for (size_t i = 0; i < loads->n; i++) loads->p[i] = (a + (double)i * step) * BK_THEORY_P_CRIT;
    return 0;
}

static int single_load(load_list *loads, double p, bk_err *err)
{
    loads->n = 1;
    loads->p = malloc(sizeof *loads->p);
    if (!loads->p) return bk_err_set(err, "out of memory");
    loads->p[0] = p;
    return 0;
}

/* Fills opts and loads from argv; -1 with a message on a bad argument,
 * 1 when --help was printed. */
static int parse_args(int argc, char **argv, theory_opts *opts, load_list *loads, bk_err *err)
{
    if (bk_options_defaults(theory_options, N_OPTIONS, opts, err) < 0) return -1;
    const char *load_flag = NULL, *load_text = NULL;
    for (int i = 1; i < argc; i++) {
        char *arg = argv[i], *val = NULL, flag[64];
        if (strcmp(arg, "--help") == 0 || strcmp(arg, "-h") == 0) return 1;
        char *eq = strncmp(arg, "--", 2) == 0 ? strchr(arg, '=') : NULL;
        size_t flen = eq ? (size_t)(eq - arg) : strlen(arg);
        if (flen >= sizeof flag) return bk_err_set(err, "unknown argument \"%s\"", arg);
        memcpy(flag, arg, flen);
        flag[flen] = 0;
        if (eq) val = eq + 1;
        else if (i + 1 < argc) val = argv[i + 1];
        int is_load = strcmp(flag, "--p") == 0 || strcmp(flag, "--ratio") == 0 || strcmp(flag, "--ratio-range") == 0;
        const bk_option *o = is_load ? NULL : find_option(flag);
        if (!is_load && !o) return bk_err_set(err, "unknown argument \"%s\" (see buckle theory --help)", arg);
        if (!val) return bk_err_set(err, "%s needs a value", flag);
        if (!eq) i++;
        if (is_load) {
            if (load_flag) return bk_err_set(err, "%s and %s are alternatives: give one", load_flag, flag);
            load_flag = strcmp(flag, "--p") == 0 ? "--p" : strcmp(flag, "--ratio") == 0 ? "--ratio" : "--ratio-range";
            load_text = val;
        } else if (bk_option_set(o, opts, val, err) < 0) {
            return -1;
        }
    }
    /* the table cannot say "strictly positive", so the physical checks live here */
    const double *pos[] = {&opts->EI_Nm2, &opts->c_Pas, &opts->L_m};
    const char *names[] = {"--EI", "--c", "--L"};
    for (int k = 0; k < 3; k++)
        if (!(*pos[k] > 0)) return bk_err_set(err, "%s must be > 0, got %g", names[k], *pos[k]);
    int rc;
    if (!load_flag) rc = parse_range("0:20:0.5", loads, err);
    else if (strcmp(load_flag, "--ratio-range") == 0) rc = parse_range(load_text, loads, err);
    else {
        double v;
        if (parse_real(load_text, load_flag, &v, err) < 0) return -1;
        rc = single_load(loads, strcmp(load_flag, "--p") == 0 ? v : v * BK_THEORY_P_CRIT, err);
    }
    if (rc < 0) return -1;
    double p_last = loads->p[loads->n - 1];
    if (p_last > BK_THEORY_P_MAX)
        return bk_err_set(err, "load p = %g (P/Pc = %g) is beyond the supported p <= %g", p_last,
                          p_last / BK_THEORY_P_CRIT, BK_THEORY_P_MAX);
    return 0;
}

static void write_header(FILE *f)
{
    fputs("p,P_over_Pc,P_N,parity,n,gamma,Gamma_1_per_s,gamma_approx,kappa_plus_L,kappa_minus_L,"
          "kappa_minus_im_L,kappaeff_L,kappaeff_L_sd,kappaeff_L_se,n_inflect,fastest\n",
          f);
}

/* Rows of one load: both parities, opts->modes each. */
static int write_load(FILE *f, bk_theory_workspace *ws, bk_theory_mode *modes, const theory_opts *opts,
                      double p, bk_err *err)
{
    size_t K = (size_t)opts->modes;
    bk_theory_mode *sym = modes, *anti = modes + K;
    if (bk_theory_modes_solve(ws, p, +1, K, sym, err) < 0) return -1;
    if (bk_theory_modes_solve(ws, p, -1, K, anti, err) < 0) return -1;
    /* a tie (degenerate point) marks both: equal up to rounding of the roots */
    double tie = 1e-12 * fmax(1.0, fmax(fabs(sym[0].gamma), p * p / 4.0));
    for (size_t i = 0; i < 2 * K; i++) {
        const bk_theory_mode *m = &modes[i];
        const bk_theory_mode *rival = m->parity > 0 ? anti : sym;
        int fastest = m->n == 1 && m->gamma >= rival->gamma - tie;
        bk_kappa kk;
        if (bk_theory_mode_kappa(ws, m, &kk, err) < 0) return -1;
        double km2 = m->kappa_minus2;
        fprintf(f, "%.17g,%.17g,%.17g,%+d,%u,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%zu,%d\n", p,
                p / BK_THEORY_P_CRIT, bk_theory_load_from_p(p, opts->EI_Nm2, opts->L_m), m->parity, m->n, m->gamma,
                bk_theory_rate_from_gamma(m->gamma, opts->EI_Nm2, opts->c_Pas, opts->L_m),
                bk_theory_gamma_approx(p, m->n), m->kappa_plus, km2 > 0 ? sqrt(km2) : 0.0,
                km2 < 0 ? sqrt(-km2) : 0.0, kk.kappaL, kk.kappaL_sd, kk.kappaL_se, kk.n_inflect, fastest);
    }
    return 0;
}

/* Splits "dir/name" for bk_outfile_open; a bare name goes to ".". */
static int open_output(bk_outfile *o, const char *path, bk_err *err)
{
    char dir[BK_OPT_STRLEN];
    const char *slash = strrchr(path, '/');
    if (!slash) return bk_outfile_open(o, ".", path, err);
    if (!slash[1]) return bk_err_set(err, "-o %s: a file name is needed, not a directory", path);
    size_t n = (size_t)(slash - path);
    snprintf(dir, sizeof dir, "%.*s", (int)(n ? n : 1), n ? path : "/");
    return bk_outfile_open(o, dir, slash + 1, err);
}

static int run(const theory_opts *opts, const load_list *loads, bk_err *err)
{
    double p_max = 0.0;
    for (size_t i = 0; i < loads->n; i++) p_max = fmax(p_max, loads->p[i]);
    bk_theory_workspace *ws = bk_theory_workspace_alloc(bk_theory_inflect_cap(p_max, (size_t)opts->modes));
    bk_theory_mode *modes = malloc(2 * (size_t)opts->modes * sizeof *modes);
    bk_outfile out = {0};
    FILE *f = stdout;
    int rc = -1;
    if (!ws || !modes) {
        bk_err_set(err, "out of memory");
        goto done;
    }
    if (*opts->out && open_output(&out, opts->out, err) < 0) goto done;
    if (out.f) f = out.f;
    write_header(f);
    for (size_t i = 0; i < loads->n; i++)
        if (write_load(f, ws, modes, opts, loads->p[i], err) < 0) goto done;
    if (out.f) rc = bk_outfile_close(&out, err);
    else rc = fflush(stdout) == 0 && !ferror(stdout) ? 0 : bk_err_set(err, "stdout: write failed: %s", strerror(errno));
done:
    if (rc < 0) bk_outfile_discard(&out);
    free(modes);
    bk_theory_workspace_free(ws);
    return rc;
}

int bk_cmd_theory(int argc, char **argv)
{
    theory_opts opts;
    load_list loads = {0, NULL};
    bk_err err = {0};
    int prc = parse_args(argc, argv, &opts, &loads, &err);
    if (prc == 1) {
        usage(stdout);
        free(loads.p);
        return 0;
    }
    if (prc < 0) {
        fprintf(stderr, "buckle theory: %s\n", err.msg);
        free(loads.p);
        return 2;
    }
    int rc = run(&opts, &loads, &err);
    free(loads.p);
    if (rc < 0) {
        fprintf(stderr, "buckle theory: %s\n", err.msg);
        return 1;
    }
    return 0;
}
