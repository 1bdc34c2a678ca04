/* theory_table: the normal-mode table `buckle theory` writes: growth rates
 * and wavenumbers of the clamped-clamped filament under constant loads, one
 * CSV row per (load, parity, mode). */
#ifndef BK_APP_THEORY_TABLE_H
#define BK_APP_THEORY_TABLE_H

#include <stddef.h>

#include "base/error.h"
#include "base/option.h"

typedef struct bk_theory_job {
#define BK_OPTION_MEMBERS
#include "app/theory_options.def"
    const char *load_flag, *load_text;  /* --p, --ratio or --ratio-range and its value */
    size_t n;           /* the loads, as dimensionless p = L^2 P / EI */
    double *p;
} bk_theory_job;

/* [theory] EI, c, L, modes, o: each a flag of `buckle theory`. */
extern const bk_option *const bk_theory_option_table;
extern const size_t bk_theory_option_count;

int bk_theory_job_init(bk_theory_job *j, bk_err *err);
/* flag: "--p", "--ratio" or "--ratio-range" (alternatives); checked later. */
int bk_theory_job_set_load(bk_theory_job *j, const char *flag, const char *text, bk_err *err);
/* Checks the values, makes the loads and writes the table. */
int bk_theory_table_write(bk_theory_job *j, bk_err *err);
void bk_theory_job_free(bk_theory_job *j);

#endif
