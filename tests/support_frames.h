/* support_frames: a synthetic camera-frame generator for the tracker tests.
 * It draws a filament given as y(x) in cm through the same cm -> pixel
 * mapping as the camera calibration, as a Gaussian line (sigma in px) of
 * the perpendicular distance to the curve, supersampled 3 x 3, on a
 * background with a linear gradient and a vignette, with clamps, the rod,
 * dust and Gaussian pixel noise quantised to 8 bits. It returns the exact
 * centre-line row of every column, independent of the tracker. */
#ifndef BK_TESTS_SUPPORT_FRAMES_H
#define BK_TESTS_SUPPORT_FRAMES_H

#include <stddef.h>

#include "io/png.h"

typedef double (*bk_sf_curve)(double x_cm, const void *ctx);

typedef struct bk_sf_params {
    int width, height;          /* px */
    double mm_per_px;           /* mm/px */
    double origin_col, origin_row; /* px: fixed clamp's filament end */
    double rot_deg;             /* degrees ccw (y up): axis direction */
    double x_end_cm;            /* cm: x of the moving clamp's filament end */
    bk_sf_curve curve;          /* y (cm, up) at x (cm), 0 <= x <= x_end_cm */
    const void *ctx;
    int bright;                 /* 0: dark line on bright ground; 1: bright on dark */
    double bg;                  /* grey levels (0..255) at the image centre */
    double gradient;            /* relative change of the background across the image */
    double gradient_dir_deg;    /* its direction */
    double vignette;            /* relative darkening at the corners */
    double noise;               /* grey levels: pixel noise sigma */
    double line_sigma_px;       /* px */
    double contrast;            /* line depth as a fraction of bg (dark) or of 255 - bg (bright) */
    int clamps;                 /* draw clamps and the rod */
    double clamp_scale;         /* the clamps' and the rod's size over the shared frames' (12.7 x
                                   19.0 px, rod 7.9 px at 0.63 mm/px); 0 means 1 */
    size_t n_dust;
    double dust[8][4];          /* col, row (px), sigma (px), depth (fraction) */
    unsigned long seed;
} bk_sf_params;

/* The shared frames' setup: 586 x 278 px, 0.63 mm/px, origin (62.34, 138.5),
 * straight 29 cm, dark, bg 200, noise 3, sigma 1 px, contrast 0.35. */
void bk_sf_defaults(bk_sf_params *p);

/* Renders into img (lum allocated here, rgb NULL; free with bk_image_free).
 * truth_row[width]: centre-line row per column (NaN where absent);
 * truth_vis[width]: 1 where the filament is more than 5 px from its ends. */
int bk_sf_render(const bk_sf_params *p, bk_image *img, double *truth_row,
                 unsigned char *truth_vis);

/* Renders the frame and writes it as a 16-bit grey PNG (a camera frame on
 * disk for the command tests); 0, or -1 with the reason in msg. */
int bk_sf_write_png16(const bk_sf_params *p, const char *path, char *msg, size_t len);

/* Moving clamp's filament end in pixels. */
void bk_sf_moving_end(const bk_sf_params *p, double *col, double *row);

/* Removes a test's temporary directory and everything in it. */
int bk_sf_rmtree(const char *dir);

#endif
