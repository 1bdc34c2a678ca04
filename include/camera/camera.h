/* camera: what a camera frame means. The calibration (scale, clamp origin,
 * axis direction, timing, polarity), its option table and INI loader, the
 * pixel <-> cm mapping, and frame sequences as file lists (camera/recording
 * reads every kind of recording).
 *
 * Pixel convention (as in the shared test frames): the centre of pixel
 * (col,row) sits at integer coordinates, col 0 is the left edge, row 0 the
 * top, rows grow downward. Physical coordinates: x along the filament axis
 * from the fixed clamp towards the moving one, y perpendicular to it and up
 * (towards row 0), origin at the fixed clamp's filament end. With the rod on
 * the left the setup is the mirror image of the usual one: x grows
 * leftwards and axis_deg turns clockwise in the image. */
#ifndef BK_CAMERA_CAMERA_H
#define BK_CAMERA_CAMERA_H

#include <stddef.h>

#include "base/error.h"
#include "base/option.h"

/* AUTO: found from each recording's first frame (camera/calib). */
typedef enum { BK_POLARITY_DARK = 0, BK_POLARITY_BRIGHT = 1, BK_POLARITY_AUTO = 2 } bk_polarity;
typedef enum { BK_ROD_RIGHT = 0, BK_ROD_LEFT = 1 } bk_rod_side;

typedef struct bk_camera_calib {
#define BK_OPTION_MEMBERS
#include "camera/camera_options.def"
} bk_camera_calib;

/* INI section "camera"; offsets into bk_camera_calib. */
extern const bk_option bk_camera_option_table[];
extern const size_t bk_camera_option_count;

/* Fills every field with its documented default. */
int bk_camera_calib_defaults(bk_camera_calib *c, bk_err *err);

/* Reads section [camera] of an INI file over c (call _defaults first). Other
 * sections are ignored (so a scene file can carry it); unknown keys inside
 * [camera] are errors naming the file and line. */
int bk_camera_calib_load(const char *path, bk_camera_calib *c, bk_err *err);

/* Sets one key of section "camera" from text (for --set style overrides). */
int bk_camera_calib_set(bk_camera_calib *c, const char *key, const char *value, bk_err *err);

/* Pixel (col,row) to physical (x,y) in cm about the fixed clamp, and back.
 * Needs clamp_col_px/clamp_row_px to be set (>= 0). */
void bk_camera_px_to_cm(const bk_camera_calib *c, double col, double row, double *x_cm,
                        double *y_cm);
void bk_camera_cm_to_px(const bk_camera_calib *c, double x_cm, double y_cm, double *col,
                        double *row);

/* A frame sequence: file paths in order and their times (s). */
typedef struct bk_camera_seq {
    size_t n;
    char **paths;
    double *t_s;
} bk_camera_seq;

/* The file paths and times of a recording of image files: a single image
 * or a folder (see camera/recording.h for the order and the times rules;
 * its warnings are not passed on). A video or TIFF stack is an error. */
int bk_camera_seq_open(const char *path, const bk_camera_calib *c, bk_camera_seq *seq,
                       bk_err *err);
void bk_camera_seq_free(bk_camera_seq *seq);

#endif
