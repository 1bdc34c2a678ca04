/* compare: composed comparison frames, camera against simulation, as in the
 * paper's Fig. 3: the camera frame as background, the tracked curve (a
 * wide deep-blue band) and the simulated filament (a narrow orange line on
 * top, or in its force colours on the run's fixed scale), each cased in
 * white or black so both show on any grey and to colour-blind readers, and
 * both visible where they agree; each
 * optionally drawn an offset below the filament (1 cm in the paper), with
 * optional inflection markers and a legend. Side-by-side and stacked
 * layouts put the camera frame (with the tracked curve) beside a panel of
 * the simulated filament drawn through the same calibration, so both are at
 * the same scale and position.
 *
 * Geometry: a filament point (x, y) in m, in the filament frame of the
 * camera calibration (x from the fixed clamp to the moving one, y up), goes
 * to the pixel bk_camera_cm_to_px(x, y - offset) of its panel; "below" is
 * perpendicular to the filament axis. Panels are the camera frame's size;
 * the second panel is to the right (side) or below (stacked), and draws the
 * simulated filament without the offset (it has no camera filament to keep
 * clear of).
 *
 * Uses only the public GL, draw and font interfaces, with its own context. */
#ifndef BK_RENDER_COMPARE_H
#define BK_RENDER_COMPARE_H

#include <stddef.h>
#include <stdint.h>

#include "camera/camera.h"
#include "io/png.h"
#include "base/error.h"
#include "base/option.h"
#include "physics/snapshot.h"
#include "render/draw.h"

typedef enum { BK_COMPARE_OVERLAY = 0, BK_COMPARE_SIDE = 1, BK_COMPARE_STACKED = 2 } bk_compare_layout;

typedef struct bk_compare_opts {
#define BK_OPTION_MEMBERS
#include "render/compare_options.def"
} bk_compare_opts;

/* INI section "compare"; offsets into bk_compare_opts. */
extern const bk_option bk_compare_option_table[];
extern const size_t bk_compare_option_count;
int bk_compare_opts_defaults(bk_compare_opts *o, bk_err *err);
int bk_compare_opts_set(bk_compare_opts *o, const char *key, const char *value, bk_err *err);

/* What one composed frame shows. Points in m, filament frame. */
typedef struct bk_compare_frame {
    double t_s;
    const double *track_xy_m;    /* tracked centre-line, x ascending */
    size_t n_track;
    const double *track_inflect_m; /* its inflection points (x,y) */
    size_t n_track_inflect;
    double kappaL_exp, kappaL_exp_se;
    const bk_snapshot *sim;      /* beads, tensions; inflections in inflect_m */
    double kappaL_sim, kappaL_sim_se;
    double rms_mm, max_mm;       /* distance between the two */
} bk_compare_frame;

typedef struct bk_compare bk_compare;

/* A context for camera frames of cam_w x cam_h px. */
bk_compare *bk_compare_alloc(const bk_compare_opts *o, int cam_w, int cam_h, bk_err *err);
void bk_compare_free(bk_compare *c);
int bk_compare_width(const bk_compare *c);
int bk_compare_height(const bk_compare *c);

/* Composes one frame over the camera image (its rgb if present, else its
 * luminance as grey; must be cam_w x cam_h). */
int bk_compare_draw(bk_compare *c, const bk_image *camera, const bk_camera_calib *calib,
                    const bk_compare_frame *f, bk_err *err);

/* The legend's three lines for a frame (no "nan": a missing kappa L or
 * distance is said in words); force_max_N > 0 adds the tension scale. */
void bk_compare_legend_lines(const bk_compare_frame *f, double force_max_N, char lines[3][160]);

/* Where the last frame's legend went, px (x0, y0, x1, y1): of the corners
 * and edge middles, the one covering least of the curves, clamps and rods.
 * -1 when it had none. */
int bk_compare_legend_box(const bk_compare *c, float box[4]);

/* The last frame's scale bar in a panel: its ends and row, px; returns its
 * length, m. */
double bk_compare_scalebar(const bk_compare *c, int panel, float *x0, float *x1, float *y);

/* Relative luminance (WCAG, sRGB) of a colour, and the casing drawn around
 * a curve of that colour: white under dark colours, black under light ones,
 * so a curve has contrast on any grey. */
double bk_compare_luminance(bk_rgba c);
bk_rgba bk_compare_casing(bk_rgba c);

/* Reads the composed frame: 3 * width * height bytes, rows top-down. */
int bk_compare_read_rgb(bk_compare *c, uint8_t *rgb, bk_err *err);

/* Pixel of filament point (x, y) in m as drawn (with the offset where it
 * applies) in panel 0 (camera) or 1 (simulation; the overlay has only 0). */
void bk_compare_to_px(const bk_compare *c, const bk_camera_calib *calib, int panel, double x_m,
                      double y_m, double *col, double *row);

#endif
