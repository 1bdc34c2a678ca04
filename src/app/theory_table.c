/* theory_table: what `buckle theory` computes, the normal-mode table of
 * physics/theory as CSV: its option table (EI, c, L, modes, output), the
 * list of loads and the CSV layout, one row per (load, parity, mode). */
#include "app/theory_table.h"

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

/* Positive reals: the range is checked in parse_args (a closed range
 * cannot exclude 0). EI default: the paper's acetate strip, E = 2.5 GPa, I = w e^3/12 with
 * w = 4 mm, e = 100 um: 2.5e9 * 4e-3 * 1e-12 / 12. */
#define BK_OPTION_STRUCT bk_theory_job
static const bk_option theory_options[] = {
#include "app/theory_options.def"
};
#define N_OPTIONS (sizeof theory_options / sizeof theory_options[0])

const bk_option *const bk_theory_option_table = theory_options;
const size_t bk_theory_option_count = N_OPTIONS;

static int parse_real(const char *text, const char *what, double *out, bk_err *err)
{
    double v;
    if (bk_unit_parse(text, "1", &v, err) < 0) return bk_err_prefix(err, what);
    if (v < 0) return bk_err_set(err, "%s must be >= 0, got \"%s\"", what, text);
    *out = v;
    return 0;
}

/* "A:B:STEP" in P/Pc into a list of p. */
static int parse_range(const char *text, bk_theory_job *loads, bk_err *err)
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
    if (!loads->p) return bk_err_nomem(err, "the loads");
    for (size_t i = 0; i < loads->n; i++) loads->p[i] = (a + (double)i * step) * BK_THEORY_P_CRIT;
    return 0;
}

static int single_load(bk_theory_job *loads, double p, bk_err *err)
{
    loads->n = 1;
    loads->p = malloc(sizeof *loads->p);
    if (!loads->p) return bk_err_nomem(err, "the loads");
    loads->p[0] = p;
    return 0;
}

int bk_theory_job_init(bk_theory_job *j, bk_err *err)
{
    memset(j, 0, sizeof *j);
    return bk_options_defaults(theory_options, N_OPTIONS, j, err);
}

int bk_theory_job_set_load(bk_theory_job *j, const char *flag, const char *text, bk_err *err)
{
    if (j->load_flag) return bk_err_input(err, "%s and %s are alternatives: give one", j->load_flag, flag);
    j->load_flag = flag;
    j->load_text = text;
    return 0;
}

/* The loads from the load flag, after every flag is in. */
static int resolve_loads(bk_theory_job *j, bk_err *err)
{
    /* the table cannot say "strictly positive", so the physical checks live here */
    const double *pos[] = {&j->EI_Nm2, &j->drag_Pa_s, &j->L_m};
    const char *names[] = {"--EI", "--c", "--L"};
    for (int k = 0; k < 3; k++)
        if (!(*pos[k] > 0)) return bk_err_input(err, "%s must be > 0, got %g", names[k], *pos[k]);
    int rc;
    free(j->p);
    j->p = NULL;
    if (!j->load_flag) rc = parse_range("0:20:0.5", j, err);
    else if (strcmp(j->load_flag, "--ratio-range") == 0) rc = parse_range(j->load_text, j, err);
    else {
        double v;
        if (parse_real(j->load_text, j->load_flag, &v, err) < 0) return bk_err_reclass(err, BK_ERR_INPUT);
        rc = single_load(j, strcmp(j->load_flag, "--p") == 0 ? v : v * BK_THEORY_P_CRIT, err);
    }
    if (rc < 0) return bk_err_reclass(err, err->cls == BK_ERR_NOMEM ? BK_ERR_NOMEM : BK_ERR_INPUT);
    double p_last = j->p[j->n - 1];
    if (p_last > BK_THEORY_P_MAX)
        return bk_err_input(err, "load p = %g (P/Pc = %g) is beyond the supported p <= %g", p_last,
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
static int write_load(FILE *f, bk_theory_workspace *ws, bk_theory_mode *modes, const bk_theory_job *opts,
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
                bk_theory_rate_from_gamma(m->gamma, opts->EI_Nm2, opts->drag_Pa_s, opts->L_m),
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

int bk_theory_table_write(bk_theory_job *opts, bk_err *err)
{
    if (resolve_loads(opts, err) < 0) return -1;
    const bk_theory_job *loads = opts;
    double p_max = 0.0;
    for (size_t i = 0; i < loads->n; i++) p_max = fmax(p_max, loads->p[i]);
    bk_theory_workspace *ws = bk_theory_workspace_alloc(bk_theory_inflect_cap(p_max, (size_t)opts->modes));
    bk_theory_mode *modes = malloc(2 * (size_t)opts->modes * sizeof *modes);
    bk_outfile out = {0};
    FILE *f = stdout;
    int rc = -1;
    if (!ws || !modes) {
        bk_err_nomem(err, "the loads");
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

void bk_theory_job_free(bk_theory_job *j)
{
    free(j->p);
    j->p = NULL;
}
