/* figures: `buckle figures` below its flags: the paper's Figs. 1, 3, 4 and
 * 5 and Table I (table1.csv, table1.md) from finished run folders, each file
 * written whole (tmp + rename). The flags fill a bk_figures_job. */
#ifndef BK_APP_FIGURES_H
#define BK_APP_FIGURES_H

#include <stddef.h>

#include "base/error.h"
#include "plot/figure.h"

#define BK_FIGURES_MAX_RUNS 8

typedef struct bk_figures_job {
    const char *runs[BK_FIGURES_MAX_RUNS];   /* run or ensemble folders */
    size_t n_runs;
    int want[6];            /* want[1], [3], [4], [5]: which figures */
    const char *out;        /* output folder */
    bk_fig_opts o;          /* format, width, dpi, fonts */
    double fig1_max;        /* P/P_c at the right end of Fig. 1 */
} bk_figures_job;

/* Reads the run folders and writes the figures asked for and Table I into
 * job->out, printing each path written. A missing or malformed run folder
 * is bad input (BK_ERR_INPUT), naming file:line. */
int bk_figures_make(const bk_figures_job *job, bk_err *err);

#endif
