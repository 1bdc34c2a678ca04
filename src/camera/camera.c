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

#define CAM_OPT(key, type, unit, def, lo, hi, choices, field, doc)                               \
    {"camera", key, type, unit, def, lo, hi, choices, offsetof(bk_camera_calib, field), doc, 0, 0, NULL}

const bk_option bk_camera_option_table[] = {
    CAM_OPT("mm_per_px", BK_OPT_REAL, "mm/px", "0.63", 1e-3, 1e3, NULL, mm_per_px,
            "image scale in mm per pixel (paper: 0.63)"),
    CAM_OPT("clamp_col", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, clamp_col_px,
            "column of the fixed clamp point: the filament's end, clamp_insertion inside the"
            " clamp's edge (curve origin); -1: the detected edge moved by clamp_insertion"),
    CAM_OPT("clamp_row", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, clamp_row_px,
            "row of the fixed clamp point (row 0 at the top); -1 detects it"),
    CAM_OPT("clamp_insertion", BK_OPT_REAL, "m", "0", 0, 0.1, NULL, clamp_insertion_m,
            "depth of the filament's end inside each clamp, from the clamp's inner edge (e.g. 2mm);"
            " the clamp points sit this far inside the edges"),
    CAM_OPT("clamp_edge_fixed_col", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, edge_fixed_col_px,
            "column where the axis crosses the fixed clamp's inner edge (buckle calibrate); -1: unknown"),
    CAM_OPT("clamp_edge_fixed_row", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, edge_fixed_row_px,
            "row of the same edge point; -1: unknown"),
    CAM_OPT("clamp_edge_moving_col", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, edge_moving_col_px,
            "column of the moving clamp's inner edge on the axis in the first frame (found again"
            " in every frame); -1: unknown"),
    CAM_OPT("clamp_edge_moving_row", BK_OPT_REAL, "px", "-1", -1, 1e5, NULL, edge_moving_row_px,
            "row of the same edge point; -1: unknown"),
    CAM_OPT("axis_deg", BK_OPT_REAL, "deg", "0", -30, 30, NULL, axis_deg,
            "filament axis direction in degrees, counter-clockwise (y up) from the image x axis"),
    CAM_OPT("fps", BK_OPT_REAL, "1/s", "0", 0, 1e6, NULL, fps,
            "capture frame rate (paper: 60 or 70 fps) when no times file is given; overrides a"
            " video's own timestamps; 0: the video's timestamps"),
    CAM_OPT("times_file", BK_OPT_STRING, "", "", 1, 0, NULL, times_file,
            "CSV of frame times (frame,t_s or t_s); empty: DIR/times.csv if present"),
    CAM_OPT("polarity", BK_OPT_ENUM, "", "auto", 1, 0, "dark|bright|auto", polarity,
            "filament and clamps darker (backlit) or brighter than the background; auto: found"
            " on the first frame (a forced value the image contradicts is warned about)"),
    CAM_OPT("rod_side", BK_OPT_ENUM, "", "right", 1, 0, "right|left", rod_side,
            "side of the image where the moving clamp and its rod are"),
    CAM_OPT("strict", BK_OPT_BOOL, "", "false", 1, 0, NULL, strict,
            "frames a times file does not list are an error, not a warning"),
    CAM_OPT("max_pixels", BK_OPT_INT, "px", "64000000", 1, 268435456, NULL, max_pixels,
            "refuse recordings whose frames have more pixels than this (width * height; each costs"
            " about 10 bytes while tracking); raise it for larger cameras"),
    CAM_OPT("t_offset", BK_OPT_REAL, "s", "0", -1e9, 1e9, NULL, t_offset_s,
            "the camera's time at the simulation's t = 0 (compare, fit-drag; fit-drag --fit-offset fits it)"),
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
