/* camera: owns the camera calibration (option table, INI loading), the
 * pixel <-> cm mapping and the listing of frame sequences with their times.
 * See include/camera/camera.h for the conventions. */
#include "io/ini.h"
#include "camera/camera.h"
#include "camera/recording.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define CAM_OPT(key, type, unit, def, lo, hi, choices, field, doc)                               \
    {"camera", key, type, unit, def, lo, hi, choices, offsetof(bk_camera_calib, field), doc, 0, 0}

const bk_option bk_camera_option_table[] = {
    CAM_OPT("mm_per_px", BK_OPT_REAL, "mm/px", "0.63", 1e-3, 1e3, NULL, mm_per_px,
            "image scale in mm per pixel (paper: 0.63)"),
    CAM_OPT("clamp_col", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, clamp_col_px,
            "column of the fixed clamp's filament end (curve origin); -1 detects it"),
    CAM_OPT("clamp_row", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, clamp_row_px,
            "row of the fixed clamp's filament end (row 0 at the top); -1 detects it"),
    CAM_OPT("axis_deg", BK_OPT_REAL, "deg", "0", -30, 30, NULL, axis_deg,
            "filament axis direction in degrees, counter-clockwise (y up) from the image x axis"),
    CAM_OPT("fps", BK_OPT_REAL, "1/s", "0", 0, 1e6, NULL, fps,
            "capture frame rate (paper: 60 or 70 fps) when no times file is given; overrides a"
            " video's own timestamps; 0: the video's timestamps"),
    CAM_OPT("times_file", BK_OPT_STRING, "", "", 1, 0, NULL, times_file,
            "CSV of frame times (frame,t_s or t_s); empty: DIR/times.csv if present"),
    CAM_OPT("polarity", BK_OPT_ENUM, "", "dark", 1, 0, "dark|bright", polarity,
            "filament and clamps darker (backlit) or brighter than the background"),
    CAM_OPT("rod_side", BK_OPT_ENUM, "", "right", 1, 0, "right|left", rod_side,
            "side of the image where the moving clamp and its rod are"),
    CAM_OPT("strict", BK_OPT_BOOL, "", "false", 1, 0, NULL, strict,
            "frames a times file does not list are an error, not a warning"),
};
const size_t bk_camera_option_count = sizeof bk_camera_option_table / sizeof bk_camera_option_table[0];

BK_OPTION_STRUCT_FUNCS(bk_camera_calib, bk_camera_calib, bk_camera_option_table, bk_camera_option_count, "camera")

/* The frames' mapping: [x',y'] = R(axis) [x,y] in cm, then
 * col = col0 + x'/s, row = row0 - y'/s with s in cm/px. */
void bk_camera_px_to_cm(const bk_camera_calib *c, double col, double row, double *x_cm,
                        double *y_cm)
{
    double s = c->mm_per_px * 0.1; /* cm/px */
    double m = c->rod_side == BK_ROD_LEFT ? -1.0 : 1.0; /* mirror image setup */
    double xp = m * (col - c->clamp_col_px) * s, yp = (c->clamp_row_px - row) * s;
    double a = c->axis_deg * M_PI / 180.0;
    *x_cm = cos(a) * xp + sin(a) * yp;
    *y_cm = -sin(a) * xp + cos(a) * yp;
}

void bk_camera_cm_to_px(const bk_camera_calib *c, double x_cm, double y_cm, double *col,
                        double *row)
{
    double s = c->mm_per_px * 0.1;
    double a = c->axis_deg * M_PI / 180.0;
    double xp = cos(a) * x_cm - sin(a) * y_cm, yp = sin(a) * x_cm + cos(a) * y_cm;
    *col = c->clamp_col_px + (c->rod_side == BK_ROD_LEFT ? -xp : xp) / s;
    *row = c->clamp_row_px - yp / s;
}

/* ---- sequences ---- */

static char *str_join(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *p = malloc(n);
    if (p)
        snprintf(p, n, "%s/%s", dir, name);
    return p;
}

static int has_png_suffix(const char *name)
{
    size_t n = strlen(name);
    return n > 4 && (strcmp(name + n - 4, ".png") == 0 || strcmp(name + n - 4, ".PNG") == 0);
}

static int cmp_str(const void *a, const void *b)
{
    return bk_natural_cmp(*(char *const *)a, *(char *const *)b);
}

static int seq_grow(bk_camera_seq *seq, size_t *cap)
{
    if (seq->n < *cap)
        return 0;
    size_t nc = *cap ? 2 * *cap : 64;
    char **p = realloc(seq->paths, nc * sizeof *p);
    if (!p)
        return -1;
    seq->paths = p;
    double *t = realloc(seq->t_s, nc * sizeof *t);
    if (!t)
        return -1;
    seq->t_s = t;
    *cap = nc;
    return 0;
}

/* All PNG names in dir, sorted; stored as full paths. */
static int seq_list_dir(const char *dir, bk_camera_seq *seq, bk_err *err)
{
    DIR *d = opendir(dir);
    if (!d)
        return bk_err_set(err, "%s: cannot open directory: %s", dir, strerror(errno));
    size_t cap = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL) {
        if (!has_png_suffix(e->d_name))
            continue;
        if (seq_grow(seq, &cap) || !(seq->paths[seq->n] = str_join(dir, e->d_name))) {
            closedir(d);
            return bk_err_set(err, "%s: out of memory", dir);
        }
        seq->n++;
    }
    closedir(d);
    if (seq->n > 1) /* qsort(NULL, 0, ...) is undefined */
        qsort(seq->paths, seq->n, sizeof *seq->paths, cmp_str);
    return 0;
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = 0;
    return s;
}

/* Parses one times-file row into an optional name and a time; returns 1 for
 * a data row, 0 for a header or blank row, -1 for a bad row. */
static int times_row(char *line, char **name, double *t)
{
    char *s = trim(line);
    if (!*s || *s == '#')
        return 0;
    char *comma = strrchr(s, ',');
    char *num = s;
    *name = NULL;
    if (comma) {
        *comma = 0;
        *name = trim(s);
        num = trim(comma + 1);
    }
    char *end;
    *t = strtod(num, &end);
    if (end == num || *trim(end))
        return (*name && isdigit((unsigned char)num[0])) ? -1 : 0;
    return isfinite(*t) ? 1 : -1;
}

static int seq_add_named(const char *dir, const char *name, double t, bk_camera_seq *seq,
                         size_t *cap, const char *tpath, int line, bk_err *err)
{
    char file[512];
    snprintf(file, sizeof file, "%s%s", name, has_png_suffix(name) ? "" : ".png");
    char *p = str_join(dir, file);
    struct stat st;
    if (!p || seq_grow(seq, cap)) {
        free(p);
        return bk_err_set(err, "%s: out of memory", tpath);
    }
    if (stat(p, &st) != 0) {
        bk_err_set(err, "%s:%d: frame %s not found", tpath, line, p);
        free(p);
        return -1;
    }
    seq->paths[seq->n] = p;
    seq->t_s[seq->n++] = t;
    return 0;
}

/* Reads the times file: named rows define the sequence; bare times are
 * matched by index to the sorted PNGs already listed in seq. */
static int seq_read_times(const char *dir, const char *tpath, bk_camera_seq *seq, bk_err *err)
{
    FILE *fp = fopen(tpath, "r");
    if (!fp)
        return bk_err_set(err, "%s: cannot open times file: %s", tpath, strerror(errno));
    char buf[1024];
    size_t n_bare = 0, cap = 0;
    bk_camera_seq named = {0, NULL, NULL};
    int line = 0, rc = 0;
    while (rc == 0 && fgets(buf, sizeof buf, fp)) {
        line++;
        char *name;
        double t;
        int k = times_row(buf, &name, &t);
        if (k < 0)
            rc = bk_err_set(err, "%s:%d: expected frame,t_s or t_s", tpath, line);
        else if (k > 0 && name)
            rc = seq_add_named(dir, name, t, &named, &cap, tpath, line, err);
        else if (k > 0) {
            if (n_bare < seq->n)
                seq->t_s[n_bare] = t;
            n_bare++;
        }
    }
    fclose(fp);
    if (rc == 0 && named.n > 0 && n_bare > 0)
        rc = bk_err_set(err, "%s: mixes named and unnamed rows", tpath);
    if (rc == 0 && named.n == 0 && n_bare != seq->n)
        rc = bk_err_set(err, "%s: %zu times for %zu PNG frames", tpath, n_bare, seq->n);
    if (rc == 0 && named.n > 0) {
        bk_camera_seq_free(seq);
        *seq = named;
    } else {
        bk_camera_seq_free(&named);
    }
    return rc;
}

static int seq_times_increase(const bk_camera_seq *seq, bk_err *err)
{
    for (size_t i = 1; i < seq->n; i++)
        if (!(seq->t_s[i] > seq->t_s[i - 1]))
            return bk_err_set(err, "%s: frame time %g s does not follow %g s", seq->paths[i],
                              seq->t_s[i], seq->t_s[i - 1]);
    return 0;
}

int bk_camera_seq_open(const char *path, const bk_camera_calib *c, bk_camera_seq *seq,
                       bk_err *err)
{
    memset(seq, 0, sizeof *seq);
    struct stat st;
    if (stat(path, &st) != 0)
        return bk_err_set(err, "%s: %s", path, strerror(errno));
    if (!S_ISDIR(st.st_mode)) {
        seq->paths = malloc(sizeof *seq->paths);
        seq->t_s = malloc(sizeof *seq->t_s);
        if (!seq->paths || !seq->t_s || !(seq->paths[0] = strdup(path))) {
            bk_camera_seq_free(seq);
            return bk_err_set(err, "%s: out of memory", path);
        }
        seq->t_s[0] = 0.0;
        seq->n = 1;
        return 0;
    }
    if (seq_list_dir(path, seq, err))
        return -1;
    if (seq->n > 0) {
        double *t = realloc(seq->t_s, seq->n * sizeof *t);
        if (!t) {
            bk_camera_seq_free(seq);
            return bk_err_set(err, "%s: out of memory", path);
        }
        seq->t_s = t;
    }
    char *tpath = NULL;
    if (c->times_file[0])
        tpath = c->times_file[0] == '/' ? strdup(c->times_file) : str_join(path, c->times_file);
    else {
        tpath = str_join(path, "times.csv");
        if (tpath && stat(tpath, &st) != 0) {
            free(tpath);
            tpath = NULL;
        }
    }
    int rc = 0;
    if (tpath)
        rc = seq_read_times(path, tpath, seq, err);
    else if (c->fps > 0 || seq->n < 2)
        for (size_t i = 0; i < seq->n; i++)
            seq->t_s[i] = c->fps > 0 ? (double)i / c->fps : 0.0;
    else
        rc = bk_err_set(err, "%s: no frame times: give times.csv or camera.fps", path);
    free(tpath);
    if (rc == 0 && seq->n == 0)
        rc = bk_err_set(err, "%s: no PNG frames", path);
    if (rc == 0)
        rc = seq_times_increase(seq, err);
    if (rc)
        bk_camera_seq_free(seq);
    return rc;
}

void bk_camera_seq_free(bk_camera_seq *seq)
{
    if (!seq)
        return;
    for (size_t i = 0; i < seq->n; i++)
        free(seq->paths[i]);
    free(seq->paths);
    free(seq->t_s);
    memset(seq, 0, sizeof *seq);
}
