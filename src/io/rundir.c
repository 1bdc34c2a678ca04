/* rundir: writing and reading the files of a run folder (see include/io/rundir.h). */
#include "io/rundir.h"
#include "base/util.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/outfile.h"
#include "io/ini.h"

#define NAN_OK BK_CSV_NAN_OK

static const bk_rundir_col forces_cols[BK_FORCES_NCOL] = {
    {BK_COL_T_S, 9, 0},      {BK_COL_DISP_M, 9, 0},     {BK_COL_F0X_N, 9, 0},      {BK_COL_F0Y_N, 9, 0},
    {BK_COL_FNX_N, 9, 0},    {BK_COL_FNY_N, 9, 0},      {BK_COL_P_FIXED_N, 9, 0},  {BK_COL_P_MOVING_N, 9, 0},
    {BK_COL_V_E_J, 9, 0},    {BK_COL_V_B_J, 9, 0},      {BK_COL_YMAX_M, 9, 0},
};
static const bk_rundir_col kappa_cols[BK_KAPPA_NCOL] = {
    {BK_COL_T_S, 9, 0}, {BK_COL_KAPPAL, 9, NAN_OK}, {BK_COL_KAPPAL_SE, 9, NAN_OK}, {BK_COL_KAPPAL_SD, 9, NAN_OK},
    {BK_COL_N_INFLECT, 0, 0},
};
static const bk_rundir_col shape_cols[BK_SHAPE_NCOL] = {
    {BK_COL_S_M, 9, 0}, {BK_COL_X_M, 12, 0}, {BK_COL_Y_M, 12, 0}, {BK_COL_TENSION_N, 9, NAN_OK},
};
/* A member's quantities may be undefined (kappa), and kept so. */
static const bk_rundir_col members_cols[BK_MEMBERS_NCOL] = {
    {BK_COL_MEMBER, 0, BK_CSV_TEXT}, {BK_COL_T_S, 9, 0},
    {BK_COL_KAPPAL, 9, NAN_OK},      {BK_COL_P_FIXED_N, 9, NAN_OK},
    {BK_COL_P_MOVING_N, 9, NAN_OK},  {BK_COL_N_INFLECT, 0, NAN_OK},
};

static const bk_rundir_col compare_cols[BK_COMPARE_NCOL] = {
    {BK_COL_FRAME, 0, 0},          {BK_COL_T_S, 9, 0},
    {BK_COL_RMS_MM, 9, NAN_OK},    {BK_COL_MAX_MM, 9, NAN_OK},
    {BK_COL_KAPPAL_EXP, 9, NAN_OK}, {BK_COL_KAPPAL_EXP_SE, 9, NAN_OK},
    {BK_COL_KAPPAL_SIM, 9, NAN_OK}, {BK_COL_KAPPAL_SIM_SE, 9, NAN_OK},
    {BK_COL_N_INFLECT_EXP, 0, 0},  {BK_COL_N_INFLECT_SIM, 0, 0},
    {BK_COL_N_TRACKED, 0, 0},      {BK_COL_COVERAGE, 6, 0},
};

const bk_rundir_format bk_rundir_forces = {BK_RUNDIR_FORCES, BK_FORCES_NCOL, forces_cols};
const bk_rundir_format bk_rundir_kappa = {BK_RUNDIR_KAPPA, BK_KAPPA_NCOL, kappa_cols};
const bk_rundir_format bk_rundir_shape = {BK_RUNDIR_SHAPES, BK_SHAPE_NCOL, shape_cols};
const bk_rundir_format bk_rundir_members = {BK_RUNDIR_MEMBERS, BK_MEMBERS_NCOL, members_cols};
const bk_rundir_format bk_rundir_compare = {BK_RUNDIR_COMPARE, BK_COMPARE_NCOL, compare_cols};

/* ---- writing ------------------------------------------------------------ */

void bk_rundir_header_write(FILE *f, const bk_rundir_format *fmt)
{
    for (size_t k = 0; k < fmt->ncol; k++) fprintf(f, "%s%s", k ? "," : "", fmt->col[k].name);
    fputc('\n', f);
}

void bk_rundir_row_write(FILE *f, const bk_rundir_format *fmt, const char *text, const double *v)
{
    for (size_t k = 0; k < fmt->ncol; k++) {
        const bk_rundir_col *c = &fmt->col[k];
        if (k) fputc(',', f);
        if (c->flags & BK_CSV_TEXT) fputs(text ? text : "", f);
        else if (c->digits > 0) fprintf(f, "%.*g", c->digits, v[k]);
        else fprintf(f, "%.0f", v[k]);
    }
    fputc('\n', f);
}

void bk_rundir_shape_name(double t_s, char *name, size_t len)
{
    snprintf(name, len, "shape_t%016.9f.csv", t_s);
}

int bk_rundir_shape_write(const char *shapes_dir, double t_s, const double *const v[BK_SHAPE_NCOL], size_t n,
                          bk_err *err)
{
    char name[64];
    bk_rundir_shape_name(t_s, name, sizeof name);
    bk_outfile o;
    if (bk_outfile_open(&o, shapes_dir, name, err) < 0) return -1;
    fprintf(o.f, "# t_s = %.9g; tension_N is that of the segment from this bead to the next\n", t_s);
    bk_rundir_header_write(o.f, &bk_rundir_shape);
    double row[BK_SHAPE_NCOL];
    for (size_t i = 0; i < n; i++) {
        for (size_t k = 0; k < BK_SHAPE_NCOL; k++) row[k] = v[k][i];
        bk_rundir_row_write(o.f, &bk_rundir_shape, NULL, row);
    }
    return bk_outfile_close(&o, err);
}

/* A key line in the layout of bk_scene_write: key, value, [unit] doc. */
static void record_key(FILE *f, const char *key, const char *value, const char *unit, const char *doc)
{
    fprintf(f, "%-15s = %-22s ; %s%s%s%s\n", key, value, *unit ? "[" : "", unit, *unit ? "] " : "", doc);
}

static void record_real(FILE *f, const char *key, double v, const char *unit, const char *doc)
{
    char buf[32];
    snprintf(buf, sizeof buf, "%.9g", v);
    record_key(f, key, buf, unit, doc);
}

const char *const bk_rundir_record_keys[] = {"scene", "EA", "EI", "dl", "P_c", "piston_stop", NULL};

/* A comment of any length as lines the INI reader takes (under 200 characters). */
static void comment_write(FILE *f, const char *label, const char *text)
{
    size_t n = strlen(text), at = 0;
    do {
        size_t take = n - at > 150 ? 150 : n - at;
        fprintf(f, "; %s%.*s\n", at ? "  " : label, (int)take, text + at);
        at += take;
    } while (at < n);
}

void bk_rundir_record_write(FILE *f, const bk_rundir_record *r)
{
    fprintf(f, "; buckle %s run record: the resolved scene, in SI units; `buckle run` takes this file as\n"
               "; its scene and makes the same data files again\n", r->version);
    fprintf(f, "; version: buckle %s\n", r->version);
    if (r->date) fprintf(f, "; date: %s\n", r->date);
    if (r->command) comment_write(f, "command: ", r->command);
    comment_write(f, "status: ", r->status);
    fprintf(f, "\n[%s]\n", BK_RUNDIR_RECORD_SECTION);
    record_key(f, "scene", r->scene, "", "where the scene came from: preset NAME or its file");
    record_real(f, "EA", r->EA_N, "N", "stretching stiffness E a e");
    record_real(f, "EI", r->EI_Nm2, "N*m^2", "bending stiffness E a e^3/12");
    record_real(f, "dl", r->dl_m, "m", "segment rest length L/N");
    record_real(f, "P_c", r->Pc_N, "N", "4 pi^2 EI/L^2, the first buckling load of the clamped filament");
    record_real(f, "piston_stop", r->piston_stop_s, "s", "time the piston stops");
}

/* ---- reading ------------------------------------------------------------ */

int bk_rundir_table_read(const char *path, const bk_rundir_format *fmt, bk_csv_table *t, bk_err *err)
{
    bk_csv_col cols[32];
    if (fmt->ncol > sizeof cols / sizeof cols[0]) return bk_err_set(err, "%s: too many columns", path);
    for (size_t k = 0; k < fmt->ncol; k++) cols[k] = (bk_csv_col){fmt->col[k].name, fmt->col[k].flags};
    return bk_csv_read(path, cols, fmt->ncol, t, err);
}

typedef struct info_key {
    const char *section, *key, *unit;
    size_t offset;
} info_key;

#define KEY(sec, key, unit, field) {sec, key, unit, offsetof(bk_rundir_info, field)}
static const info_key info_keys[] = {
    KEY("record", "EI", "N*m^2", EI_Nm2),      KEY("record", "P_c", "N", Pc_N),
    KEY("filament", "L", "m", L_m),            KEY("filament", "E", "Pa", E_Pa),
    KEY("filament", "width", "m", width_m),    KEY("filament", "thickness", "m", thickness_m),
    KEY("protocol", "v0", "m/s", v0_mps),      KEY("protocol", "load", "N", load_N),
    KEY("protocol", "load_ratio", "1", load_ratio),
};

static int info_key_set(void *user, const char *section, const char *key, const char *value, bk_err *err)
{
    bk_rundir_info *info = user;
    if (!strcmp(section, "record") && !strcmp(key, "scene")) {
        snprintf(info->scene, sizeof info->scene, "%s", value);
        return 0;
    }
    if (!strcmp(section, "protocol") && !strcmp(key, "kind")) {
        snprintf(info->protocol_kind, sizeof info->protocol_kind, "%s", value);
        return 0;
    }
    if (!strcmp(section, "output") && !strcmp(key, "shapes_at")) {
        static const bk_option opt = {"output", "shapes_at", BK_OPT_REALS, "s", "", 0, 1e12, NULL, 0, "", 0, 0, NULL};
        if (bk_option_set(&opt, &info->shapes_at_s, value, err) < 0) return bk_err_reclass(err, BK_ERR_INPUT);
        return 0;
    }
    for (size_t i = 0; i < sizeof info_keys / sizeof info_keys[0]; i++) {
        const info_key *k = &info_keys[i];
        if (strcmp(section, k->section) || strcmp(key, k->key)) continue;
        double v;
        if (bk_unit_parse(value, k->unit, &v, err) < 0) {
            char name[64];
            snprintf(name, sizeof name, "%s.%s", section, key);
            bk_err_prefix(err, name);
            return bk_err_reclass(err, BK_ERR_INPUT);
        }
        memcpy((char *)info + k->offset, &v, sizeof v);
    }
    return 0;
}

int bk_rundir_info_read(const char *dir, bk_rundir_info *info, bk_err *err)
{
    char path[1100];
    if (snprintf(path, sizeof path, "%s/%s", dir, BK_RUNDIR_RECORD) >= (int)sizeof path)
        return bk_err_input(err, "%s: path too long", dir);
    memset(info, 0, sizeof *info);
    for (size_t i = 0; i < sizeof info_keys / sizeof info_keys[0]; i++) {
        double nan = NAN;
        memcpy((char *)info + info_keys[i].offset, &nan, sizeof nan);
    }
    FILE *f = fopen(path, "r");
    if (!f) return bk_err_input(err, "%s: %s (not a finished `buckle run` folder?)", path, strerror(errno));
    fclose(f);
    return bk_ini_each_key(path, info_key_set, info, err);
}

int bk_rundir_shape_find(const char *dir, double t_s, char *path, size_t len, double *found_t_s, bk_err *err)
{
    char shapes[1100], best[512] = "";
    snprintf(shapes, sizeof shapes, "%s/%s", dir, BK_RUNDIR_SHAPES);
    DIR *d = opendir(shapes);
    if (!d) return bk_err_input(err, "%s: %s", shapes, strerror(errno));
    double best_dt = INFINITY;
    for (struct dirent *e; (e = readdir(d));) {
        double t;
        size_t n = strlen(e->d_name);
        if (n < 5 || strcmp(e->d_name + n - 4, ".csv") || sscanf(e->d_name, "shape_t%lf", &t) != 1) continue;
        if (fabs(t - t_s) < best_dt && n < sizeof best) {
            best_dt = fabs(t - t_s);
            snprintf(best, sizeof best, "%s", e->d_name);
            *found_t_s = t;
        }
    }
    closedir(d);
    if (!best[0]) return bk_err_input(err, "%s: no shape_t*.csv files", shapes);
    /* Names carry the time to 1 ns: anything farther is another snapshot,
     * which a figure would label with the wrong time. */
    if (!bk_time_same(*found_t_s, t_s) && fabs(*found_t_s - t_s) > 0.5e-9 * (1 + 1e-6))
        return bk_err_input(err, "%s: no shape at t = %.10g s (output.shapes_at of run.txt); the"
                            " nearest is %s, at t = %.10g s", shapes, t_s, best, *found_t_s);
    if (snprintf(path, len, "%s/%s", shapes, best) >= (int)len) return bk_err_input(err, "%s: path too long", shapes);
    return 0;
}

/* The factor to metres of a column "x" (1) or "x_UNIT"; 0 if not one. */
static double length_column(const char *name, char axis)
{
    if (name[0] != axis) return 0;
    if (name[1] == 0) return 1;
    if (name[1] != '_' || !name[2]) return 0;
    char text[64];
    double v;
    snprintf(text, sizeof text, "1 %s", name + 2);
    return bk_unit_parse(text, "m", &v, NULL) == 0 ? v : 0;
}

int bk_rundir_polyline_read(const char *path, double **xy, size_t *n, bk_err *err)
{
    char **names;
    size_t nn;
    *xy = NULL;
    *n = 0;
    if (bk_csv_header(path, &names, &nn, err) < 0) return -1;
    const char *pick[2] = {NULL, NULL};
    double scale[2] = {0, 0};
    for (int a = 0; a < 2; a++)
        for (size_t j = 0; j < nn && !pick[a]; j++)
            if ((scale[a] = length_column(names[j], "xy"[a])) > 0) pick[a] = names[j];
    if (!pick[0] || !pick[1]) {
        bk_csv_names_free(names, nn);
        return bk_err_input(err, "%s: the header must name an x and a y column in a length unit "
                                 "(x, y in m, or x_m, y_m, x_cm, ...)", path);
    }
    bk_csv_col cols[2] = {{pick[0], 0}, {pick[1], 0}};
    bk_csv_table t;
    int rc = bk_csv_read(path, cols, 2, &t, err);
    bk_csv_names_free(names, nn);
    if (rc < 0) return -1;
    *xy = malloc(2 * (t.n ? t.n : 1) * sizeof **xy);
    if (!*xy) { bk_csv_table_free(&t); return bk_err_nomem(err, path); }
    for (size_t i = 0; i < t.n; i++) {
        (*xy)[2 * i] = t.col[0][i] * scale[0];
        (*xy)[2 * i + 1] = t.col[1][i] * scale[1];
    }
    *n = t.n;
    bk_csv_table_free(&t);
    return 0;
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int bk_rundir_members_list(const char *dir, char ***names, size_t *n, bk_err *err)
{
    *names = NULL;
    *n = 0;
    DIR *d = opendir(dir);
    if (!d) return bk_err_input(err, "%s: %s", dir, strerror(errno));
    size_t cap = 0;
    int rc = 0;
    for (struct dirent *e; rc == 0 && (e = readdir(d));) {
        if (strncmp(e->d_name, "member_", 7) != 0) continue;
        if (*n == cap) {
            size_t nc = cap ? 2 * cap : 16;
            char **g = realloc(*names, nc * sizeof *g);
            if (!g) { rc = bk_err_nomem(err, dir); break; }
            *names = g;
            cap = nc;
        }
        if (!((*names)[*n] = strdup(e->d_name))) rc = bk_err_nomem(err, dir);
        else (*n)++;
    }
    closedir(d);
    if (rc) { bk_csv_names_free(*names, *n); *names = NULL; *n = 0; return -1; }
    if (*n) qsort(*names, *n, sizeof **names, cmp_name);
    return 0;
}
