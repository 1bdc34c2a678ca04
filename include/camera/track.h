/* track: follows the filament through camera frames, as in the paper: for
 * each pixel column between the clamps, the transverse (vertical) intensity
 * profile after removing a locally linear background, its extremum, and a
 * sub-pixel Gaussian fit (a parabola fitted to the log of the background-
 * subtracted intensity). Columns are walked outward from the fixed clamp,
 * each guess extrapolated from the columns already found; the previous
 * frame's shape (or a seed polyline on the first frame) bridges columns that
 * were lost. Also detects the clamps' inner edges per frame (the moving one
 * gives the piston position; the clamp points sit camera.clamp_insertion
 * inside the edges), and measures kappa_exp L with the physics
 * layer's inflection criterion after a documented smoothing. */
#ifndef BK_CAMERA_TRACK_H
#define BK_CAMERA_TRACK_H

#include <stddef.h>

#include "camera/camera.h"
#include "camera/recording.h"
#include "io/png.h"
#include "physics/analysis.h"
#include "base/error.h"
#include "base/option.h"

/* How the smoothing before the inflection search is chosen. FIXED uses
 * params.smooth. PLATEAU tries sigma = smooth_min * 1.25^k up to smooth_max
 * and takes the smallest whose inflection count is the same at the next two
 * steps: spurious inflections from pixel noise vanish quickly as sigma
 * grows, real ones persist over a range. If no plateau, params.smooth. */
enum { BK_SMOOTH_PLATEAU = 0, BK_SMOOTH_FIXED = 1 };

typedef struct bk_track_params {
    /* Lengths in the image are given in m on the object and converted to
     * pixels with camera.mm_per_px when the tracker is made, so a camera of
     * another resolution needs no retuning. Defaults: the pixel values the
     * tracker was tuned with at 0.63 mm/px. */
#define BK_OPTION_MEMBERS
#include "camera/track_options.def"
} bk_track_params;

/* A length on the object (m) in pixels at mm_per_px; within 1e-9 px of a
 * whole number it is that number (the defaults are whole pixels at
 * 0.63 mm/px, and floor/ceil must not see 5.0000000001). */
double bk_track_len_px(double len_m, double mm_per_px);

/* INI section "track"; offsets into bk_track_params. */
extern const bk_option bk_track_option_table[];
extern const size_t bk_track_option_count;
int bk_track_params_defaults(bk_track_params *p, bk_err *err);
int bk_track_params_set(bk_track_params *p, const char *key, const char *value, bk_err *err);
/* Reads section [track] of an INI file (other sections ignored). */
int bk_track_params_load(const char *path, bk_track_params *p, bk_err *err);

/* One tracked frame; one slot per image column. */
typedef struct bk_track_frame {
    size_t width;
    double *y_px;            /* centre-line row (the curve fitted to y_col_px), NaN where
                                not tracked */
    double *y_col_px;        /* row from the column's own profile fit, NaN where not tracked */
    double *y_smooth_px;     /* the same after the smoothing of params.smooth */
    double *depth;           /* fitted line depth (luminance), NaN where not tracked */
    unsigned char *visible;  /* 1 where tracked */
    int col_first, col_last; /* columns expected visible: between the clamp margins */
    size_t n_expected, n_tracked;
    double coverage;         /* n_tracked / n_expected */
    int low_coverage;        /* coverage < params.min_coverage */
    char cause[200];         /* with low_coverage: the most likely cause, in words */
    double fixed_end_px[2];  /* (col,row) of the fixed clamp's filament end */
    double moving_end_px[2]; /* (col,row) of the moving clamp's filament end; NaN if none */
    double moving_end_cm;    /* x (cm) of the moving clamp's filament end */
    /* (col,row) where the axis crosses each clamp's inner edge (NaN if not
     * found): the clamp points above sit camera.clamp_insertion inside them */
    double fixed_edge_px[2], moving_edge_px[2];
    double smooth_m;         /* m: smoothing sigma used for y_smooth_px and kappa */
    bk_kappa kappa;          /* from y_smooth_px, in units of the filament length */
} bk_track_frame;

int bk_track_frame_alloc(bk_track_frame *f, size_t width, bk_err *err);
void bk_track_frame_free(bk_track_frame *f);

typedef struct bk_tracker bk_tracker;

/* The calibration is copied; if its clamp position is unset (< 0) it is
 * camera.clamp_insertion inside the fixed clamp's edge: the calibration's
 * clamp_edge_fixed_*, or the edge found on the first frame by camera/calib's
 * finder (which finds both clamps' edges on every frame). The lengths of p
 * and the finder's sizes are turned into pixels here; -1 with the key named
 * when one is unusable at camera.mm_per_px. */
bk_tracker *bk_tracker_alloc(const bk_camera_calib *calib, const bk_track_params *p,
                             bk_err *err);
void bk_tracker_free(bk_tracker *t);

/* A seed polyline (col,row pairs, px, at increasing columns) for the first
 * frame; replaces automatic seeding from the clamp. */
int bk_tracker_set_seed(bk_tracker *t, const double *colrow, size_t n, bk_err *err);

/* Tracks one frame into out (allocated for the image width). Frames must
 * come in time order: each one is the next frame's guess. */
int bk_tracker_step(bk_tracker *t, const bk_image *img, bk_track_frame *out, bk_err *err);

/* The same on a recording's frame (any bit depth): its grey levels over
 * its full scale are the luminance the tracker's parameters refer to. */
int bk_tracker_step_frame(bk_tracker *t, const bk_frame *fr, bk_track_frame *out, bk_err *err);

/* The calibration in use (with the detected clamp position after a step). */
const bk_camera_calib *bk_tracker_calib(const bk_tracker *t);

/* Local polynomial regression (degree 1..3) with Gaussian weights of
 * sigma (units of x), evaluated at each of the n samples (x ascending),
 * using the samples within 5 sigma. sigma <= 0 copies. */
void bk_track_smooth_xy(const double *x, const double *y, size_t n, double sigma, int degree,
                        double *out);

/* The same on a column-indexed y (sigma in columns); NaN samples are gaps
 * and stay NaN. */
void bk_track_smooth(const double *y, size_t n, double sigma_px, int degree, double *out);

/* Doubles of workspace per image column that bk_track_kappa needs. */
#define BK_TRACK_WORK_PER_COL 22

/* kappa L of the tracked columns of f after the smoothing of p with sigma
 * smooth_m (m): 0 uses the raw y_px, < 0 the frame's own y_smooth_px.
 * work: BK_TRACK_WORK_PER_COL * f->width doubles. */
bk_kappa bk_track_kappa(const bk_track_frame *f, const bk_camera_calib *c,
                        const bk_track_params *p, double smooth_m, double *work);

/* The smoothing sigma (m) that params selects for the tracked frame f
 * (see BK_SMOOTH_PLATEAU); work as for bk_track_kappa. */
double bk_track_smooth_choose(const bk_track_frame *f, const bk_camera_calib *c,
                              const bk_track_params *p, double *work);

#endif
