/* calib: finds a camera calibration in the image itself, for `buckle
 * calibrate`, for camera.polarity = auto and for the tracker's clamp edges
 * on every frame (one finder for both):
 *   - the polarity (is the filament darker or brighter than its ground);
 *   - the side the rod leaves the image;
 *   - both clamps: their transverse centres, heights and inner EDGES (the
 *     line where the filament enters each clamp), to sub-pixel;
 *   - the axis, the line through the two clamps' centres;
 *   - the clamp POINTS the simulation holds: a given insertion depth inside
 *     each edge along the axis (camera.clamp_insertion);
 *   - the arc length of a tracked centre-line between the two edges, from
 *     which a known filament length gives the insertion (scale known) or
 *     the scale (insertion known).
 * Edges and points are kept apart on purpose: the filament is held some way
 * inside its clamps, so the edge-to-edge distance is shorter than the
 * distance between the filament's ends by twice the insertion.
 *
 * Coordinates are pixels as in camera/camera.h (centre of pixel (col,row) at
 * integers, row 0 at the top). */
#ifndef BK_CAMERA_CALIB_H
#define BK_CAMERA_CALIB_H

#include "base/error.h"
#include "camera/camera.h"
#include "camera/track.h"
#include "io/png.h"

/* One clamp as found. */
typedef struct bk_calib_clamp {
    double centre_px[2];  /* (col,row): transverse centre, on the axis */
    double edge_px[2];    /* (col,row): where the axis crosses the clamp's inner edge */
    double height_px;     /* px: the clamp's size across the axis */
    double contrast;      /* luminance (full scale 1): clamp signal over the ground's */
} bk_calib_clamp;

/* What bk_calib_find finds on one frame. */
typedef struct bk_calib_found {
    int polarity;          /* bk_polarity: DARK or BRIGHT, as used for the clamps */
    double polarity_agree; /* fraction (0.5..1) of the sampled columns whose line agrees; 0: none seen */
    size_t polarity_votes; /* columns that showed a line at all */
    double axis_deg;       /* degrees, the convention of bk_camera_calib.axis_deg */
    double e[2];           /* unit axis vector in (col,row), from the fixed clamp to the moving one */
    bk_calib_clamp fixed, moving;
    double edge_dist_px;   /* px: edge-to-edge distance along the axis */
} bk_calib_found;

/* The finder's sizes in pixels of one camera: the [track] options
 * clamp_block, clamp_edge, clamp_ground_near/_far/_half and polarity_reach,
 * given on the object (m), over the scale. */
typedef struct bk_calib_px {
    double block;        /* px: side of the block whose summed signal finds a clamp */
    double edge;         /* px: half-width of an edge's profile (levels and area) */
    double ground_near, ground_far, ground_half; /* px: the ground beside a clamp, along and across */
    double polarity;     /* px: the polarity test's row offset */
} bk_calib_px;

/* The sizes at mm_per_px; -1 (bad input, naming the key) when one is
 * unusable in pixels there. */
int bk_calib_sizes(const bk_track_params *p, double mm_per_px, bk_calib_px *px, bk_err *err);
/* The defaults at 0.63 mm/px: 13, 3, 25, 40, 10 and 6 px. */
void bk_calib_sizes_default(bk_calib_px *px);

/* The polarity the image shows: for columns across the middle half of the
 * frame, whether the strongest narrow line in the column's profile is
 * darker or brighter than its surroundings (rows reach_px above and below,
 * bk_calib_px.polarity); the majority wins. agree gets the majority's share
 * of the columns that showed a line (0 when none did; the result is then
 * BK_POLARITY_DARK), votes their number (either may be NULL). */
int bk_calib_polarity(const bk_image *img, double reach_px, double *agree, size_t *votes);

/* Finds both clamps, their edges and the axis on one frame. polarity is
 * BK_POLARITY_DARK, _BRIGHT or _AUTO (found by bk_calib_polarity);
 * rod_side is bk_rod_side; sizes NULL: bk_calib_sizes_default. -1 with a
 * message when no pair of clamps is found. */
int bk_calib_find(const bk_image *img, int polarity, int rod_side, const bk_calib_px *sizes,
                  bk_calib_found *out, bk_err *err);

/* The side the rod leaves the image (bk_rod_side), found on one frame:
 * beyond the clamp on the rod's side the signal stays at the clamp's level
 * out to the image edge, beyond the other it is the ground's (or there is
 * no image). polarity DARK, BRIGHT or AUTO; sizes NULL: the defaults.
 * score (may be NULL) gets the difference between the two sides in clamp
 * contrasts. -1 (bad input) when it cannot tell (below half a contrast). */
int bk_calib_rod_side(const bk_image *img, int polarity, const bk_calib_px *sizes, double *score,
                      bk_err *err);

/* One clamp, as bk_calib_find refines each (the tracker's finder on every
 * frame): from the coarse position c0 (col,row), or, if c0 is NULL, from
 * the strongest clamp-sized block centred in columns [box[0], box[1]) and
 * rows [box[2], box[3]); d is the unit vector (col,row) from this clamp
 * towards the other, along which its inner edge is found. polarity DARK or
 * BRIGHT. 0, or -1 when no clamp with clear edges is there. */
int bk_calib_clamp_find(const bk_image *img, int polarity, const bk_calib_px *sizes,
                        const double box[4], const double c0[2], const double d[2],
                        bk_calib_clamp *out);

/* The clamp points insertion_px inside each edge along the axis: the fixed
 * one towards the fixed clamp, the moving one towards the moving clamp. */
void bk_calib_points(const bk_calib_found *f, double insertion_px, double fixed_px[2],
                     double moving_px[2]);

/* Writes what was found into c: polarity, axis, both edges and the fixed
 * clamp point insertion_m inside the fixed edge (c->mm_per_px must be the
 * scale), and clamp_insertion_m. */
void bk_calib_apply(const bk_calib_found *f, double insertion_m, bk_camera_calib *c);

/* Arc length (px) of the tracked centre-line of tf between the two edges of
 * f: straight from the fixed edge to the first tracked column, along the
 * smoothed centre-line (y_smooth_px, so pixel noise does not lengthen it),
 * straight to the moving edge. NaN with fewer than 10 tracked columns. */
double bk_calib_arc_px(const bk_track_frame *tf, const bk_calib_found *f);

#endif
