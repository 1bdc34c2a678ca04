/* ens_stats: an ensemble's spread at one snapshot time, from its member
 * table, with GSL's quantiles (the same as ensemble.csv's; see
 * include/app/figrun.h). */
#include "app/figrun.h"

#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdlib.h>

#include "base/util.h"
#include "io/rundir.h"

int bk_ens_stats_at(const bk_figrun *r, double t_s, bk_ens_stats *st)
{
    static const double f[5] = {0.05, 0.25, 0.5, 0.75, 0.95};
    const bk_csv_table *m = &r->members;
    double *k = malloc((m->n + 1) * sizeof *k), *p = malloc((m->n + 1) * sizeof *p);
    if (!k || !p) { free(k); free(p); return -1; }
    st->n = 0;
    for (size_t i = 0; i < m->n; i++) {
        if (!bk_time_same(m->col[0][i], t_s) || !isfinite(m->col[1][i])) continue;
        k[st->n] = m->col[1][i];
        p[st->n++] = 0.5 * (m->col[2][i] + m->col[3][i]);
    }
    gsl_sort(k, 1, st->n);
    gsl_sort(p, 1, st->n);
    for (int q = 0; q < 5; q++) {
        st->kappaL[q] = st->n ? gsl_stats_quantile_from_sorted_data(k, 1, st->n, f[q]) : NAN;
        st->force_N[q] = st->n ? gsl_stats_quantile_from_sorted_data(p, 1, st->n, f[q]) : NAN;
    }
    free(k);
    free(p);
    return 0;
}
