/* figrun: a finished run folder (or an ensemble folder's first member) as
 * the figures and Table I read it, through io/rundir and io/csv: run.txt's
 * parameters, forces.csv, kappa.csv, an optional tracked.csv and the
 * ensemble's member table (see include/app/figrun.h). */
#include "app/figrun.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/rundir.h"
#include "physics/model.h"
#include "physics/theory.h"

#define MAX_COLS 32


/* The named columns of a CSV; a column in nan_ok may hold NaN ("undefined").
 * A table without data rows is an error here: every figure needs some. */
int bk_figrun_csv_read(const char *path, const char *const *names, size_t nn, unsigned nan_ok, bk_csv_table *t, bk_err *err)
{
    bk_csv_col cols[MAX_COLS];
    for (size_t k = 0; k < nn && k < MAX_COLS; k++) cols[k] = (bk_csv_col){names[k], nan_ok >> k & 1 ? BK_CSV_NAN_OK : 0};
    if (bk_csv_read(path, cols, nn, t, err)) return -1;
    if (t->n == 0) { bk_csv_table_free(t); return bk_err_input(err, "%s: no data rows", path); }
    return 0;
}

/* L, v0, shapes_at, EI and the scene's name from run.txt (io/ini). */
static int read_run_txt(bk_figrun *r, bk_err *err)
{
    bk_rundir_info info;
    if (bk_rundir_info_read(r->dir, &info, err)) return -1;
    if (!strncmp(info.scene, "preset ", 7)) snprintf(r->name, sizeof r->name, "%.100s", info.scene + 7);
    r->L_m = info.L_m;
    r->v0_mps = isfinite(info.v0_mps) ? info.v0_mps : 0;
    snprintf(r->protocol, sizeof r->protocol, "%s", info.protocol_kind[0] ? info.protocol_kind : "speed");
    r->load_N = isfinite(info.load_N) ? info.load_N : 0;
    r->load_ratio = isfinite(info.load_ratio) ? info.load_ratio : 0;
    r->shapes_at = info.shapes_at_s;
    r->EI_Nm2 = info.EI_Nm2;
    /* A record from before run.txt had [record]: EI as the model computes it
     * from the stored parameters. */
    if (!isfinite(r->EI_Nm2) && isfinite(info.E_Pa) && isfinite(info.width_m) && isfinite(info.thickness_m)) {
        bk_model m;
        bk_model_init(&m, 1, r->L_m, info.width_m, info.thickness_m, info.E_Pa, 0);
        r->EI_Nm2 = m.EI_Nm2;
    }
    if (!(r->L_m > 0)) return bk_err_input(err, "%s/%s: no positive [filament] L", r->dir, BK_RUNDIR_RECORD);
    if (!(r->EI_Nm2 > 0))
        return bk_err_input(err, "%s/%s: no [record] EI (nor [filament] E, width and thickness)", r->dir,
                            BK_RUNDIR_RECORD);
    r->Pc_N = BK_THEORY_P_CRIT * r->EI_Nm2 / (r->L_m * r->L_m);
    return 0;
}

/* ---- a run folder --------------------------------------------------- */

void bk_figrun_free(bk_figrun *r)
{
    bk_csv_table_free(&r->forces);
    bk_csv_table_free(&r->kappa);
    bk_csv_table_free(&r->tracked);
    bk_csv_table_free(&r->members);
}

/* An ensemble folder (`buckle ensemble`, ensemble_members.csv beside
 * member_NNNN/ runs): its first member stands for the run in the figures
 * and the member table gives the distributions. Returns 1 if dir is one,
 * 0 if not, -1 on a malformed one; member gets the first member's path. */
static int ensemble_open(bk_figrun *r, const char *dir, char *member, size_t len, bk_err *err)
{
    static const char *const cols[] = {BK_COL_T_S, BK_COL_KAPPAL, BK_COL_P_FIXED_N, BK_COL_P_MOVING_N};
    char path[BK_FIGRUN_PATHLEN + 32], first[256] = "";
    snprintf(path, sizeof path, "%s/%s", dir, BK_RUNDIR_MEMBERS);
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    fclose(f);
    if (bk_figrun_csv_read(path, cols, 4, 0xe, &r->members, err)) return -1;
    DIR *d = opendir(dir);
    for (struct dirent *e; d && (e = readdir(d));)
        if (!strncmp(e->d_name, "member_", 7) && strlen(e->d_name) < sizeof first &&
            (!first[0] || strcmp(e->d_name, first) < 0))
            snprintf(first, sizeof first, "%s", e->d_name);
    if (d) closedir(d);
    if (!first[0]) return bk_err_input(err, "%s: ensemble_members.csv but no member_* folder", dir);
    if (snprintf(member, len, "%s/%s", dir, first) >= (int)len) return bk_err_input(err, "%s: path too long", dir);
    r->is_ensemble = 1;
    return 1;
}

static int read_tracked(bk_figrun *r, bk_err *err)
{
    static const char *const cols[] = {BK_COL_T_S, BK_COL_KAPPAL, BK_COL_KAPPAL_SE, "frame"};
    const char *subs[2] = {"", "/track"};
    for (int k = 0; k < 2; k++) {
        char path[BK_FIGRUN_PATHLEN + 32];
        snprintf(r->track_dir, sizeof r->track_dir, "%s%s", r->dir, subs[k]);
        snprintf(path, sizeof path, "%s/tracked.csv", r->track_dir);
        FILE *f = fopen(path, "r");
        if (!f) continue;
        fclose(f);
        if (bk_figrun_csv_read(path, cols, 4, 0x6, &r->tracked, err)) return -1;
        r->has_track = 1;
        return 0;
    }
    return 0;
}

int bk_figrun_read(bk_figrun *r, const char *dir, bk_err *err)
{
    static const char *const fcols[] = {BK_COL_T_S, BK_COL_P_FIXED_N, BK_COL_P_MOVING_N, BK_COL_DISP_M};
    static const char *const kcols[] = {BK_COL_T_S, BK_COL_KAPPAL, BK_COL_KAPPAL_SE};
    memset(r, 0, sizeof *r);
    char path[BK_FIGRUN_PATHLEN + 16], member[BK_FIGRUN_PATHLEN];
    snprintf(path, sizeof path, "%s/run.txt", dir);
    FILE *f = fopen(path, "r");
    int ens = 0;
    if (f) fclose(f);
    else if ((ens = ensemble_open(r, dir, member, sizeof member, err)) < 0) return -1;
    if (ens) dir = member;
    snprintf(r->dir, sizeof r->dir, "%s", dir);
    const char *base = strrchr(dir, '/');
    snprintf(r->name, sizeof r->name, "%.100s", base && base[1] ? base + 1 : dir);
    if (read_run_txt(r, err)) return -1;
    if (ens) strncat(r->name, " ensemble", sizeof r->name - strlen(r->name) - 1);
    snprintf(path, sizeof path, "%s/%s", dir, BK_RUNDIR_FORCES);
    if (bk_figrun_csv_read(path, fcols, 4, 0, &r->forces, err)) return -1;
    snprintf(path, sizeof path, "%s/%s", dir, BK_RUNDIR_KAPPA);
    if (bk_figrun_csv_read(path, kcols, 3, 0x6, &r->kappa, err)) return -1;
    return read_tracked(r, err);
}

void bk_figrun_label(const bk_figrun *r, char *buf, size_t len)
{
    if (!strcmp(r->protocol, "relax")) snprintf(buf, len, "relaxation");
    else if (!strcmp(r->protocol, "load") && r->load_ratio > 0) snprintf(buf, len, "P = %.3g P_{c}", r->load_ratio);
    else if (!strcmp(r->protocol, "load")) snprintf(buf, len, "P = %.3g mN", r->load_N * 1e3);
    else if (r->v0_mps > 0) snprintf(buf, len, "v_{0} = %.3g cm/s", r->v0_mps * 100);
    else snprintf(buf, len, "%s", r->name);
}

