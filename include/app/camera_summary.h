/* camera_summary: what the commands that read camera frames (track,
 * compare, fit-drag) print on success: one summary line with the frames
 * read, their time span, the tracking coverage, an RMS residual and the
 * output folder. */
#ifndef BK_APP_CAMERA_SUMMARY_H
#define BK_APP_CAMERA_SUMMARY_H

#include <stddef.h>
#include <stdio.h>

#include "camera/recording.h"
#include "camera/track.h"

/* Running totals over the tracked frames. */
typedef struct bk_track_tally {
    size_t n;                /* frames tracked */
    double t0_s, t1_s;       /* s: first and last frame time */
    double cov_min, cov_sum; /* coverage (fraction): lowest, and the sum for the mean */
    size_t cov_min_frame;    /* frame (0-based, as in the outputs) of the lowest */
    double res2_px2;         /* px^2: sum of (column's own fit - smoothed centre-line)^2 */
    size_t n_res;            /* columns in that sum */
} bk_track_tally;

/* Adds tracked frame k (at t_s). */
void bk_track_tally_add(bk_track_tally *s, const bk_track_frame *f, size_t k, double t_s);

/* "WHO: N frames read (of REC), t = A .. B s, coverage min X % (frame k), mean Y %,
 * RMS residual R px of the centre-line about its smoothed fit[, EXTRA], outputs in DIR".
 * extra may be NULL. */
void bk_track_tally_print(const bk_track_tally *s, const char *who, const char *extra,
                          const char *outdir, FILE *out);

#endif
