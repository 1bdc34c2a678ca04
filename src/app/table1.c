/* table1: the paper's Table I from run folders: kappa L at the snapshot
 * times with standard errors, the tracked experiment beside the simulation
 * and, for an ensemble, its median and 5-95 % range; as table1.csv and
 * table1.md (see include/app/figrun.h). */
#include "app/figrun.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "base/outfile.h"

typedef struct table1_row {
    char label;
    const bk_figrun *run;
    double t_s, exp, exp_se, sim, sim_se;
    bk_ens_stats ens;       /* n = 0 unless the run is an ensemble */
} table1_row;

static size_t table1_rows(const bk_figrun *runs, size_t nruns, table1_row *rows, size_t cap)
{
    size_t n = 0;
    for (size_t k = 0; k < nruns; k++)
        for (size_t j = 0; j < runs[k].shapes_at.n && n < cap; j++) {
            const bk_figrun *r = &runs[k];
            table1_row *row = &rows[n];
            size_t i = bk_csv_nearest(&r->kappa, 0, r->shapes_at.v[j]);
            row->label = (char)('a' + n % 26);
            row->run = r;
            row->t_s = r->kappa.col[0][i];
            row->sim = r->kappa.col[1][i];
            row->sim_se = r->kappa.col[2][i];
            row->exp = row->exp_se = NAN;
            row->ens.n = 0;
            if (r->is_ensemble && bk_ens_stats_at(r, r->shapes_at.v[j], &row->ens)) row->ens.n = 0;
            if (r->has_track) {
                size_t q = bk_csv_nearest(&r->tracked, 0, row->t_s);
                if (fabs(r->tracked.col[0][q] - row->t_s) <= 0.02 * fmax(row->t_s, 0.05)) {
                    row->exp = r->tracked.col[1][q];
                    row->exp_se = r->tracked.col[2][q];
                }
            }
            n++;
        }
    return n;
}

static void fmt_pm(char *buf, size_t len, double v, double se)
{
    if (!isfinite(v)) snprintf(buf, len, "\xe2\x80\x94");
    else snprintf(buf, len, "%.1f \xc2\xb1 %.1f", v, se);
}

static void fmt_num(char *buf, size_t len, double v)
{
    if (isfinite(v)) snprintf(buf, len, "%.9g", v);
    else buf[0] = 0;
}

int bk_table1_write(const char *out, const bk_figrun *runs, size_t nruns, bk_err *err)
{
    size_t cap = 0;
    for (size_t k = 0; k < nruns; k++) cap += runs[k].shapes_at.n;
    table1_row *rows = malloc((cap ? cap : 1) * sizeof *rows); /* every run's every snapshot: none dropped */
    if (!rows) return bk_err_nomem(err, "Table I");
    size_t n = table1_rows(runs, nruns, rows, cap);
    bk_outfile c, m;
    if (bk_outfile_open(&c, out, "table1.csv", err)) { free(rows); return -1; }
    if (bk_outfile_open(&m, out, "table1.md", err)) { bk_outfile_discard(&c); free(rows); return -1; }
    int ens = 0;
    for (size_t i = 0; i < n; i++) ens |= rows[i].ens.n > 0;
    fputs("snapshot,run,v0_cm_s,t_s,kappaL_exp,kappaL_exp_se,kappaL_sim,kappaL_sim_se", c.f);
    fputs(ens ? ",ens_members,kappaL_ens_q05,kappaL_ens_median,kappaL_ens_q95\n" : "\n", c.f);
    fputs("| snapshot | run | v0 (cm/s) | t (s) | \xce\xba_exp L | \xce\xba_sim L |", m.f);
    fputs(ens ? " \xce\xba_ens L: median [5\xe2\x80\x93" "95 %] (members) |\n|---|---|---|---|---|---|---|\n"
              : "\n|---|---|---|---|---|---|\n", m.f);
    for (size_t i = 0; i < n; i++) {
        const table1_row *r = &rows[i];
        char e[32], es[32], pe[48], ps[48];
        fmt_num(e, sizeof e, r->exp);
        fmt_num(es, sizeof es, r->exp_se);
        fmt_pm(pe, sizeof pe, r->exp, r->exp_se);
        fmt_pm(ps, sizeof ps, r->sim, r->sim_se);
        fprintf(c.f, "%c),%s,%.9g,%.9g,%s,%s,%.9g,%.9g", r->label, r->run->name, r->run->v0_mps * 100,
                r->t_s, e, es, r->sim, r->sim_se);
        fprintf(m.f, "| %c) | %s | %.3g | %.4g | %s | %s |", r->label, r->run->name, r->run->v0_mps * 100,
                r->t_s, pe, ps);
        if (ens && r->ens.n)
            fprintf(c.f, ",%zu,%.9g,%.9g,%.9g", r->ens.n, r->ens.kappaL[0], r->ens.kappaL[2], r->ens.kappaL[4]);
        else if (ens) fputs(",0,,,", c.f);
        if (ens && r->ens.n)
            fprintf(m.f, " %.1f [%.1f, %.1f] (%zu) |", r->ens.kappaL[2], r->ens.kappaL[0], r->ens.kappaL[4], r->ens.n);
        else if (ens) fputs(" \xe2\x80\x94 |", m.f);
        fputc('\n', c.f);
        fputc('\n', m.f);
    }
    fputs("\n\xce\xba L: the inflection-point wavenumber times L, \xc2\xb1 its standard error; "
          "\xe2\x80\x94: no tracked.csv in the run folder.\n", m.f);
    free(rows);
    int rc = bk_outfile_close(&c, err);
    if (rc) { bk_outfile_discard(&m); return rc; }
    return bk_outfile_close(&m, err);
}

