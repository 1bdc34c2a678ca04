/* figrun: a finished run folder as the figures and Table I read it (through
 * io/rundir and io/csv, columns by name), the spread of an ensemble's
 * members at a snapshot time (GSL's quantiles), and Table I. Shared by
 * app/figures.c, app/table1.c and app/ens_stats.c. */
#ifndef BK_APP_FIGRUN_H
#define BK_APP_FIGRUN_H

#include <stddef.h>

#include "base/error.h"
#include "base/option.h"
#include "io/csv.h"

#define BK_FIGRUN_PATHLEN 1024

typedef struct bk_figrun {
    char dir[BK_FIGRUN_PATHLEN], name[128];
    double L_m, EI_Nm2, Pc_N, v0_mps;
    char protocol[16];          /* speed, load or relax ("speed" for a record without it) */
    double load_N, load_ratio;  /* of a constant-load run (0 when not given) */
    bk_reals shapes_at;         /* s */
    bk_csv_table forces;        /* t_s, P_fixed_N, P_moving_N, disp_m */
    bk_csv_table kappa;         /* t_s, kappaL, kappaL_se */
    int has_track;
    char track_dir[BK_FIGRUN_PATHLEN];
    bk_csv_table tracked;       /* t_s, kappaL, kappaL_se, frame */
    int is_ensemble;            /* dir is the first member of a `buckle ensemble` folder */
    bk_csv_table members;       /* ensemble_members.csv: t_s, kappaL, P_fixed_N, P_moving_N */
} bk_figrun;

/* Reads dir: a run folder, or an ensemble folder (its first member, and the
 * member table). Errors are bad input naming file:line. */
int bk_figrun_read(bk_figrun *r, const char *dir, bk_err *err);
void bk_figrun_free(bk_figrun *r);
/* The protocol, named: "v_{0} = 5 cm/s" (compression speed), "relaxation",
 * "P = 2 P_{c}" or "P = 3 mN" (constant load); the run's name when it has
 * none of these. */
void bk_figrun_label(const bk_figrun *r, char *buf, size_t len);
/* The named columns of a CSV, bit k of nan_ok allowing NaN in column k;
 * no data rows is an error. */
int bk_figrun_csv_read(const char *path, const char *const *names, size_t nn, unsigned nan_ok, bk_csv_table *t,
                       bk_err *err);

/* Quantiles 5, 25, 50, 75, 95 % over an ensemble's members at one time. */
typedef struct bk_ens_stats {
    size_t n;            /* members with a defined kappa L at that time */
    double kappaL[5];
    double force_N[5];   /* mean clamp force (P_fixed + P_moving) / 2 */
} bk_ens_stats;

/* The members' rows at t_s (within 1e-9 relative), with GSL's
 * gsl_stats_quantile_from_sorted_data as ensemble.csv. -1 on no memory. */
int bk_ens_stats_at(const bk_figrun *r, double t_s, bk_ens_stats *st);

/* table1.csv and table1.md in out: kappa L at every run's shapes_at times. */
int bk_table1_write(const char *out, const bk_figrun *runs, size_t nruns, bk_err *err);

#endif
