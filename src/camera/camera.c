/* camera: owns the camera calibration (option table, INI loading), the
 * pixel <-> cm mapping and the listing of frame sequences with their times.
 * See include/camera/camera.h for the conventions. */
#include "io/ini.h"
#include "camera/camera.h"
#include "camera/recording.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define BK_OPTION_STRUCT bk_camera_calib
const bk_option bk_camera_option_table[] = {
#include "camera/camera_options.def"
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

/* The file list of a recording of image files (camera/recording does the
 * listing, the natural order and the times, one parser for every reader). */
int bk_camera_seq_open(const char *path, const bk_camera_calib *c, bk_camera_seq *seq,
                       bk_err *err)
{
    memset(seq, 0, sizeof *seq);
    bk_recording *rec = bk_recording_open(path, c, NULL, err);
    if (!rec)
        return -1;
    size_t n = bk_recording_count(rec);
    const char *first = bk_recording_frame_name(rec, 0);
    struct stat st;
    int rc = stat(first, &st) == 0 ? 0
                                   : bk_err_input(err, "%s: a video or TIFF stack; this reads image"
                                                  " files only", path);
    seq->paths = rc ? NULL : calloc(n, sizeof *seq->paths);
    seq->t_s = rc ? NULL : malloc(n * sizeof *seq->t_s);
    if (rc == 0 && (!seq->paths || !seq->t_s))
        rc = bk_err_nomem(err, path);
    for (size_t k = 0; rc == 0 && k < n; k++) {
        seq->t_s[k] = bk_recording_time(rec, k);
        if (!(seq->paths[k] = strdup(bk_recording_frame_name(rec, k))))
            rc = bk_err_nomem(err, path);
        seq->n = k + 1;
    }
    bk_recording_close(rec);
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
