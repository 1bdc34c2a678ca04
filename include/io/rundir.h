/* rundir: the format of a run folder, owned here and only here. `buckle run`
 * writes one (run.txt, forces.csv, kappa.csv, shapes/shape_t<t>.csv) and
 * `buckle ensemble` a folder of them (member_NNNN/ beside
 * ensemble_members.csv and ensemble.csv); `figures`, `ensemble --collect`
 * and initial.shape = csv read them back through the functions below.
 *
 * The column names are the constants of this header: writers write them and
 * readers find the columns by these names (io/csv), never by position.
 * run.txt is INI, read with io/ini: the scene's sections as
 * `bk_scene_write` prints them, plus a [record] section of what the run
 * derived (EI, P_c, ...). Depends on base/ only: rows are plain doubles. */
#ifndef BK_IO_RUNDIR_H
#define BK_IO_RUNDIR_H

#include <stddef.h>
#include <stdio.h>

#include "base/error.h"
#include "base/option.h"
#include "io/csv.h"

#define BK_RUNDIR_RECORD "run.txt"
#define BK_RUNDIR_FORCES "forces.csv"
#define BK_RUNDIR_KAPPA "kappa.csv"
#define BK_RUNDIR_SHAPES "shapes"
#define BK_RUNDIR_MEMBERS "ensemble_members.csv"
#define BK_RUNDIR_ENSEMBLE "ensemble.csv"
#define BK_RUNDIR_COMPARE "compare.csv"  /* buckle compare's folder */

/* Column names; the suffix is the unit (kappaL and n_inflect are pure numbers). */
#define BK_COL_T_S "t_s"
#define BK_COL_DISP_M "disp_m"
#define BK_COL_F0X_N "F0x_N"
#define BK_COL_F0Y_N "F0y_N"
#define BK_COL_FNX_N "FNx_N"
#define BK_COL_FNY_N "FNy_N"
#define BK_COL_P_FIXED_N "P_fixed_N"
#define BK_COL_P_MOVING_N "P_moving_N"
#define BK_COL_V_E_J "V_E_J"
#define BK_COL_V_B_J "V_B_J"
#define BK_COL_YMAX_M "ymax_m"
#define BK_COL_KAPPAL "kappaL"
#define BK_COL_KAPPAL_SE "kappaL_se"
#define BK_COL_KAPPAL_SD "kappaL_sd"
#define BK_COL_N_INFLECT "n_inflect"
#define BK_COL_S_M "s_m"
#define BK_COL_X_M "x_m"
#define BK_COL_Y_M "y_m"
#define BK_COL_TENSION_N "tension_N"
#define BK_COL_MEMBER "member"
#define BK_COL_FRAME "frame"            /* a camera frame's index in the recording, from 0 */
#define BK_COL_RMS_MM "rms_mm"
#define BK_COL_MAX_MM "max_mm"
#define BK_COL_KAPPAL_EXP "kappaL_exp"
#define BK_COL_KAPPAL_EXP_SE "kappaL_exp_se"
#define BK_COL_KAPPAL_SIM "kappaL_sim"
#define BK_COL_KAPPAL_SIM_SE "kappaL_sim_se"
#define BK_COL_N_INFLECT_EXP "n_inflect_exp"
#define BK_COL_N_INFLECT_SIM "n_inflect_sim"
#define BK_COL_N_TRACKED "n_tracked"
#define BK_COL_COVERAGE "coverage"      /* the fraction of the frame's columns tracked */

/* One column of a file: its name, the significant digits it is written with
 * (0: an integer), and what a reader accepts in it (BK_CSV_*). */
typedef struct bk_rundir_col {
    const char *name;
    int digits;
    int flags;
} bk_rundir_col;

typedef struct bk_rundir_format {
    const char *file;          /* file name in the run folder (shapes: the folder) */
    size_t ncol;
    const bk_rundir_col *col;
} bk_rundir_format;

/* The columns of each file, in the order they are written. */
enum { BK_FORCES_T_S, BK_FORCES_DISP_M, BK_FORCES_F0X_N, BK_FORCES_F0Y_N, BK_FORCES_FNX_N, BK_FORCES_FNY_N,
       BK_FORCES_P_FIXED_N, BK_FORCES_P_MOVING_N, BK_FORCES_V_E_J, BK_FORCES_V_B_J, BK_FORCES_YMAX_M,
       BK_FORCES_NCOL };
enum { BK_KAPPA_T_S, BK_KAPPA_KAPPAL, BK_KAPPA_KAPPAL_SE, BK_KAPPA_KAPPAL_SD, BK_KAPPA_N_INFLECT, BK_KAPPA_NCOL };
enum { BK_SHAPE_S_M, BK_SHAPE_X_M, BK_SHAPE_Y_M, BK_SHAPE_TENSION_N, BK_SHAPE_NCOL };
enum { BK_MEMBERS_MEMBER, BK_MEMBERS_T_S, BK_MEMBERS_KAPPAL, BK_MEMBERS_P_FIXED_N, BK_MEMBERS_P_MOVING_N,
       BK_MEMBERS_N_INFLECT, BK_MEMBERS_NCOL };
enum { BK_COMPARE_FRAME, BK_COMPARE_T_S, BK_COMPARE_RMS_MM, BK_COMPARE_MAX_MM, BK_COMPARE_KAPPAL_EXP,
       BK_COMPARE_KAPPAL_EXP_SE, BK_COMPARE_KAPPAL_SIM, BK_COMPARE_KAPPAL_SIM_SE, BK_COMPARE_N_INFLECT_EXP,
       BK_COMPARE_N_INFLECT_SIM, BK_COMPARE_N_TRACKED, BK_COMPARE_COVERAGE, BK_COMPARE_NCOL };

extern const bk_rundir_format bk_rundir_forces;   /* forces.csv */
extern const bk_rundir_format bk_rundir_kappa;    /* kappa.csv: kappaL NaN with < 2 inflection points */
extern const bk_rundir_format bk_rundir_shape;    /* shapes/shape_t<t>.csv: tension_N NaN at the last bead */
extern const bk_rundir_format bk_rundir_members;  /* ensemble_members.csv: member (text), one row per member and time */
extern const bk_rundir_format bk_rundir_compare;  /* compare.csv: one row per camera frame; distances NaN where
                                                     nothing was tracked, kappa NaN with < 2 inflections */

/* ---- writing ------------------------------------------------------------ */

void bk_rundir_header_write(FILE *f, const bk_rundir_format *fmt);
/* One row: v[k] for column k in its digits; a text column (member) takes text. */
void bk_rundir_row_write(FILE *f, const bk_rundir_format *fmt, const char *text, const double *v);

/* "shape_t%016.9f.csv": names that sort by time, to 1 ns
 * (BK_RUNDIR_SHAPE_RES_S); the planner refuses two shape times closer. */
#define BK_RUNDIR_SHAPE_RES_S 1e-9
void bk_rundir_shape_name(double t_s, char *name, size_t len);
/* Writes shapes/<name> whole (tmp + rename): v[k][i] for column k of bead i,
 * n beads. */
int bk_rundir_shape_write(const char *shapes_dir, double t_s, const double *const v[BK_SHAPE_NCOL], size_t n,
                          bk_err *err);

/* What a run derived from its scene, recorded in run.txt's [record] section. */
typedef struct bk_rundir_record {
    const char *version;       /* buckle's */
    const char *scene;         /* "preset NAME" or the scene file */
    const char *status;        /* "ok" or why the run stopped */
    double EA_N, EI_Nm2, dl_m, Pc_N, piston_stop_s;
    const char *command;       /* the command line, or NULL */
    const char *date;          /* when the run started (ISO 8601 UTC) and its wall time, or NULL */
} bk_rundir_record;

/* The [record] section's name and keys, NULL-terminated: a scene reader
 * reads past them, so that run.txt runs again as a scene. */
#define BK_RUNDIR_RECORD_SECTION "record"
extern const char *const bk_rundir_record_keys[];

/* The head of run.txt: comment lines for the reader and the [record]
 * section; the scene's sections follow it (bk_scene_write). */
void bk_rundir_record_write(FILE *f, const bk_rundir_record *r);

/* ---- reading ------------------------------------------------------------ */

/* Reads a file of the format with every column found by name. */
int bk_rundir_table_read(const char *path, const bk_rundir_format *fmt, bk_csv_table *t, bk_err *err);

/* What the readers need of run.txt; a quantity the file does not hold is NaN
 * (shapes_at_s empty, scene ""). */
typedef struct bk_rundir_info {
    char scene[BK_OPT_STRLEN];   /* [record] scene */
    double EI_Nm2, Pc_N;         /* [record] */
    double L_m, E_Pa, width_m, thickness_m;   /* [filament] */
    double v0_mps;               /* [protocol] v0 */
    char protocol_kind[16];      /* [protocol] kind: speed, load, relax ("" if absent) */
    double load_N, load_ratio;   /* [protocol] load, load_ratio */
    bk_reals shapes_at_s;        /* [output] shapes_at */
} bk_rundir_info;

/* Reads dir/run.txt; a malformed value is an error naming run.txt:line. */
int bk_rundir_info_read(const char *dir, bk_rundir_info *info, bk_err *err);

/* The shapes/ file of dir at time t_s (same to the names' 1 ns): its path
 * and time. None there is an input error naming the nearest one. */
int bk_rundir_shape_find(const char *dir, double t_s, char *path, size_t len, double *found_t_s, bk_err *err);

/* An x, y polyline in metres from a CSV whose header names an x and a y
 * column: "x", "y" (metres) or x_UNIT, y_UNIT with a length unit (x_m, x_cm,
 * ...: converted), the first such of each; a shapes/ file qualifies.
 * xy is malloc'd, 2n values x0 y0 x1 y1 ... */
int bk_rundir_polyline_read(const char *path, double **xy, size_t *n, bk_err *err);

/* The member_* folders of an ensemble folder, sorted by name (member_0000,
 * ...): malloc'd names, freed with bk_csv_names_free. */
int bk_rundir_members_list(const char *dir, char ***names, size_t *n, bk_err *err);

#endif
