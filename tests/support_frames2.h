/* support_frames2: additions to the synthetic camera-frame generator
 * (tests/support_frames.h) for the drag-fit and comparison tests: a
 * simulated bead polyline as the drawn curve, the calibration that matches
 * a generator setup, and a frame drawn from beads and tracked in one call. */
#ifndef BK_TESTS_SUPPORT_FRAMES2_H
#define BK_TESTS_SUPPORT_FRAMES2_H

#include <stddef.h>

#include "camera/camera.h"
#include "camera/track.h"
#include "support_frames.h"

/* The shared frames' setup (bk_sf_defaults) cropped to 120 rows around
 * the axis (origin row 60): a third of the pixels, so tests stay quick;
 * a filament within +-3.5 cm of the axis still fits. */
void bk_sf2_defaults_small(bk_sf_params *p);

/* Beads (m, interleaved, x ascending) as a curve y(x) in cm for bk_sf_params. */
typedef struct bk_sf2_beads {
    const double *r_m;
    size_t n_beads;
    double shift_cm;   /* added to y (a deliberately shifted curve) */
} bk_sf2_beads;

/* Linear interpolation of the beads in x; ctx is a bk_sf2_beads. */
double bk_sf2_beads_curve(double x_cm, const void *ctx);

/* The calibration a tracker needs for frames of this generator setup. */
void bk_sf2_calib(const bk_sf_params *sp, bk_camera_calib *cal);

/* Draws the beads into a frame with sp's setup (curve, ctx and x_end_cm are
 * set from the beads; sp->seed varies the noise) and tracks it with t into
 * f (allocated here). If img is not NULL the frame is kept there. */
int bk_sf2_track_beads(bk_sf_params *sp, bk_sf2_beads *b, bk_tracker *t, bk_track_frame *f,
                       bk_image *img);

/* A working directory for a test's frames: $BUCKLE_SYNTH_DIR/tag (created,
 * kept afterwards, so the frames can be fed to the commands by hand) if
 * that variable is set, else a fresh /tmp/buckle-tag-XXXXXX. Returns 1 if
 * the directory is to be kept, 0 if the test should remove it, -1 on error. */
int bk_sf2_workdir(char *dir, size_t len, const char *tag);

#endif
