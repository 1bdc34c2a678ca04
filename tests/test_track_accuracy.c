/* test_track_accuracy: the tracker's centre-line against the generator's
 * exact one (tests/support_frames.c) where the pixel noise matters: noise
 * sigma 6 grey levels, a small rotation, both polarities, over 20 frames of
 * varied shapes each; the curve fit adds no bias where the curvature is
 * largest (noise-free frames); the same scene at two resolutions tracks to
 * the same curve in cm with the default [track] lengths; and a frame below
 * track.min_coverage names its likely cause. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "camera/track.h"
#include "support_capture.h"
#include "support_frames.h"
#include "support_frames2.h"

/* y = A sin(n pi x / L) sin(pi x / L), L = 29 cm: the paper's mode shapes. */
typedef struct wave_ctx {
    double n, A_cm;
} wave_ctx;

static double wave(double x, const void *ctx)
{
    const wave_ctx *w = ctx;
    return w->A_cm * sin(w->n * M_PI * x / 29.0) * sin(M_PI * x / 29.0);
}

typedef struct acc {
    double s2_curve, s2_col; /* px^2: summed squared errors of y_px and of y_col_px */
    size_t n, n_vis;          /* columns scored; columns the truth calls visible */
    double worst_rms;         /* px: the worst frame's RMS of y_px */
} acc;

/* Renders sp, tracks it with a fresh tracker and adds the errors to a. */
static void track_and_score(const bk_sf_params *sp, const bk_track_params *par, acc *a)
{
    bk_image img;
    double *y = malloc((size_t)sp->width * sizeof *y);
    unsigned char *vis = malloc((size_t)sp->width);
    cr_assert_eq(bk_sf_render(sp, &img, y, vis), 0);
    bk_camera_calib cal;
    bk_sf2_calib(sp, &cal);
    bk_err err;
    bk_tracker *t = bk_tracker_alloc(&cal, par, &err);
    cr_assert_not_null(t, "%s", err.msg);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, (size_t)img.width, &err), 0);
    cr_assert_eq(bk_tracker_step(t, &img, &f, &err), 0, "%s", err.msg);
    double s2 = 0;
    size_t n = 0;
    for (int c = 0; c < sp->width; c++) {
        if (!vis[c])
            continue;
        a->n_vis++;
        if (!f.visible[c])
            continue;
        double d = f.y_px[c] - y[c], dc = f.y_col_px[c] - y[c];
        s2 += d * d;
        a->s2_col += dc * dc;
        n++;
    }
    a->s2_curve += s2;
    a->n += n;
    double rms = n ? sqrt(s2 / (double)n) : INFINITY;
    a->worst_rms = fmax(a->worst_rms, rms);
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_image_free(&img);
    free(y);
    free(vis);
}

/* 20 frames per polarity at noise 6: shapes n = 2..6 half-waves with
 * amplitudes 0.4..1.5 cm, axes turned by -1.5..+1.5 degrees, each with its
 * own noise. The line is 70 grey levels deep in both polarities (as in the
 * shared frames: 0.35 of a background of 200). */
Test(track_accuracy, noise6_rotated_both_polarities_20_frames)
{
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    enum { NFR = 20 };
    for (int bright = 0; bright <= 1; bright++) {
        acc a = {0};
        for (int k = 0; k < NFR; k++) {
            bk_sf_params sp;
            bk_sf2_defaults_small(&sp);
            wave_ctx w = {2 + k % 5, 0.4 + 1.1 * (double)((k * 7) % NFR) / (NFR - 1)};
            sp.curve = wave;
            sp.ctx = &w;
            sp.rot_deg = -1.5 + 3.0 * (double)((k * 3) % NFR) / (NFR - 1);
            sp.noise = 6;
            sp.seed = 1000 + 37 * (unsigned long)k + 500 * (unsigned long)bright;
            if (bright) {
                sp.bright = 1;
                sp.bg = 60;
                sp.contrast = 70.0 / (255 - 60);
            }
            track_and_score(&sp, &par, &a);
        }
        double rms = sqrt(a.s2_curve / (double)a.n), rms_col = sqrt(a.s2_col / (double)a.n);
        double cov = (double)a.n / (double)a.n_vis;
        cr_log_info("%s, noise 6, %d frames: centre-line RMS %.4f px (worst frame %.4f), the "
                    "columns' own fits %.4f px, coverage %.4f",
                    bright ? "bright" : "dark", NFR, rms, a.worst_rms, rms_col, cov);
        cr_expect_leq(rms, 0.1, "%s: RMS %.4f px", bright ? "bright" : "dark", rms);
        cr_expect_leq(a.worst_rms, 0.1, "%s: worst frame %.4f px", bright ? "bright" : "dark",
                      a.worst_rms);
        cr_expect_geq(cov, 0.99, "%s: coverage %.4f", bright ? "bright" : "dark", cov);
        /* The per-column fits are bounded below by Cramer-Rao (0.093 px at
         * this noise and depth): the gain must come from the curve. */
        cr_expect_gt(rms_col, 0.085, "columns' own RMS %.4f px beats Cramer-Rao?", rms_col);
    }
}

/* Noise-free frames of the most curved shape (9 half-waves of 1 cm: slopes
 * to 47 degrees, the local cubic's error sigma^4 y''''/8 largest): the
 * curve fit must not pull the centre-line away from the truth. */
Test(track_accuracy, curve_fit_adds_no_bias_noise_free)
{
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    const double rots[2] = {0.0, 1.0};
    for (int i = 0; i < 2; i++) {
        bk_sf_params sp;
        bk_sf2_defaults_small(&sp);
        wave_ctx w = {9, 1.0};
        sp.curve = wave;
        sp.ctx = &w;
        sp.noise = 0;
        sp.rot_deg = rots[i];
        acc a = {0};
        track_and_score(&sp, &par, &a);
        double rms = sqrt(a.s2_curve / (double)a.n), rms_col = sqrt(a.s2_col / (double)a.n);
        cr_log_info("noise 0, n = 9, A = 1 cm, %.0f deg: centre-line RMS %.4f px, columns %.4f px",
                    rots[i], rms, rms_col);
        /* 8-bit rounding alone leaves about 0.005 px per column. */
        cr_expect_leq(rms, 0.01, "noise-free RMS %.4f px", rms);
        cr_expect_leq(rms, rms_col + 0.002, "curve %.4f px vs columns %.4f px", rms, rms_col);
    }
}

/* The y (cm) of a tracked frame at x (cm) by linear interpolation between
 * the tracked columns; NaN outside them or across a gap. */
static double y_cm_at(const bk_track_frame *f, const bk_camera_calib *c, double x_cm)
{
    double xp = NAN, yp = NAN;
    for (int col = f->col_first; col <= f->col_last; col++) {
        if (!f->visible[col]) {
            xp = NAN;
            continue;
        }
        double x, y;
        bk_camera_px_to_cm(c, col, f->y_px[col], &x, &y);
        if (isfinite(xp) && xp <= x_cm && x_cm <= x)
            return yp + (y - yp) * (x_cm - xp) / (x - xp);
        xp = x;
        yp = y;
    }
    return NAN;
}

/* One scene (a filament 29 cm long in 3 half-waves of 1.2 cm, the line
 * 0.63 mm wide (sigma), the clamps 8 x 12 mm, noise 3) drawn at 0.63 and at 0.315 mm/px and
 * tracked with the same default [track] options: the two centre-lines in
 * cm agree within 0.05 mm RMS (0.08 px of the coarse camera), and each lies
 * within 0.1 px of its own truth. */
Test(track_accuracy, two_resolutions_track_to_the_same_curve_in_cm)
{
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    wave_ctx w = {3, 1.2};
    bk_track_frame f[2];
    bk_camera_calib cal[2];
    for (int s = 0; s < 2; s++) {
        int k = 1 + s; /* pixels per 0.63 mm */
        bk_sf_params sp;
        bk_sf2_defaults_small(&sp);
        sp.width *= k;
        sp.height *= k;
        sp.mm_per_px /= k;
        sp.origin_col *= k;
        sp.origin_row *= k;
        sp.line_sigma_px *= k;
        sp.clamp_scale = k; /* the same clamps in mm */
        sp.curve = wave;
        sp.ctx = &w;
        sp.rot_deg = 0.5;
        sp.seed = 77 + (unsigned long)s;
        bk_image img;
        double *y = malloc((size_t)sp.width * sizeof *y);
        unsigned char *vis = malloc((size_t)sp.width);
        cr_assert_eq(bk_sf_render(&sp, &img, y, vis), 0);
        bk_sf2_calib(&sp, &cal[s]);
        bk_tracker *t = bk_tracker_alloc(&cal[s], &par, &err);
        cr_assert_not_null(t, "%s", err.msg);
        cr_assert_eq(bk_track_frame_alloc(&f[s], (size_t)img.width, &err), 0);
        cr_assert_eq(bk_tracker_step(t, &img, &f[s], &err), 0, "%s", err.msg);
        double s2 = 0;
        size_t n = 0, nv = 0;
        for (int c = 0; c < sp.width; c++)
            if (vis[c]) {
                nv++;
                if (f[s].visible[c]) {
                    s2 += (f[s].y_px[c] - y[c]) * (f[s].y_px[c] - y[c]);
                    n++;
                }
            }
        double rms = sqrt(s2 / (double)n);
        cr_log_info("%.3f mm/px: RMS %.4f px against the truth, coverage %.4f, moving end %.3f cm",
                    sp.mm_per_px, rms, (double)n / (double)nv, f[s].moving_end_cm);
        cr_expect_leq(rms, 0.1, "%.3f mm/px: RMS %.4f px", sp.mm_per_px, rms);
        cr_expect_geq((double)n / (double)nv, 0.98, "%.3f mm/px: coverage", sp.mm_per_px);
        bk_tracker_free(t);
        bk_image_free(&img);
        free(y);
        free(vis);
    }
    double s2 = 0;
    size_t n = 0;
    for (int col = f[0].col_first; col <= f[0].col_last; col++) {
        if (!f[0].visible[col])
            continue;
        double x, y0;
        bk_camera_px_to_cm(&cal[0], col, f[0].y_px[col], &x, &y0);
        double y1 = y_cm_at(&f[1], &cal[1], x);
        if (!isfinite(y1))
            continue;
        s2 += (y1 - y0) * (y1 - y0);
        n++;
    }
    double rms_mm = 10 * sqrt(s2 / (double)n);
    cr_log_info("0.63 vs 0.315 mm/px: centre-lines differ by %.4f mm RMS over %zu columns", rms_mm, n);
    cr_expect_gt(n, 400, "columns compared: %zu", n);
    cr_expect_leq(rms_mm, 0.05, "RMS difference %.4f mm", rms_mm);
    cr_expect_lt(fabs(f[0].moving_end_cm - f[1].moving_end_cm), 0.02, "moving ends %.4f vs %.4f cm",
                 f[0].moving_end_cm, f[1].moving_end_cm);
    bk_track_frame_free(&f[0]);
    bk_track_frame_free(&f[1]);
}

/* Tracks sp with calibration cal into f (allocated here). */
static void track_with(const bk_sf_params *sp, const bk_camera_calib *cal, bk_track_frame *f,
                       int binary)
{
    bk_track_params par;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    bk_image img;
    double *y = malloc((size_t)sp->width * sizeof *y);
    unsigned char *vis = malloc((size_t)sp->width);
    cr_assert_eq(bk_sf_render(sp, &img, y, vis), 0);
    /* Thresholded half-way between the line (0.51) and the ground (0.78),
     * as a 1-bit file is read: 0 or 1. */
    for (size_t i = 0; binary && i < (size_t)img.width * (size_t)img.height; i++)
        img.lum[i] = img.lum[i] < 0.65f ? 0.0f : 1.0f;
    bk_tracker *t = bk_tracker_alloc(cal, &par, &err);
    cr_assert_not_null(t, "%s", err.msg);
    cr_assert_eq(bk_track_frame_alloc(f, (size_t)img.width, &err), 0);
    cr_assert_eq(bk_tracker_step(t, &img, f, &err), 0, "%s", err.msg);
    bk_tracker_free(t);
    bk_image_free(&img);
    free(y);
    free(vis);
}

/* Tracks the frame sp draws with cal (as a 1-bit image when onebit) and
 * expects it marked low with a cause naming needle (and needle2 when not
 * NULL). */
static void expect_low(const bk_sf_params *sp, const bk_camera_calib *cal, int onebit, const char *what,
                       const char *needle, const char *needle2)
{
    bk_track_frame f;
    track_with(sp, cal, &f, onebit);
    cr_log_info("%s: coverage %.4f: %s", what, f.coverage, f.cause);
    cr_expect_eq(f.low_coverage, 1, "%s: coverage %.4f", what, f.coverage);
    cr_expect_not_null(strstr(f.cause, needle), "%s: %s", what, f.cause);
    if (needle2)
        cr_expect_not_null(strstr(f.cause, needle2), "%s: %s", what, f.cause);
    bk_track_frame_free(&f);
}

/* A bright filament tracked as dark, a filament that leaves the image, and
 * a clamp point below the image, a 1-bit image: each frame is marked low
 * and its cause named; a good frame is not marked. */
Test(track_accuracy, low_coverage_names_the_cause)
{
    bk_sf_params sp;
    bk_camera_calib cal;
    bk_track_frame f;
    wave_ctx w = {3, 0.8};

    bk_sf2_defaults_small(&sp);
    sp.curve = wave;
    sp.ctx = &w;
    bk_sf2_calib(&sp, &cal);
    track_with(&sp, &cal, &f, 0);
    cr_expect_eq(f.low_coverage, 0, "a good frame: coverage %.4f", f.coverage);
    bk_track_frame_free(&f);

    sp.bright = 1;
    sp.bg = 60;
    bk_sf2_calib(&sp, &cal);
    cal.polarity = BK_POLARITY_DARK; /* wrong: warned about once, and the frame marked */
    warnings_begin();
    expect_low(&sp, &cal, 0, "bright tracked as dark", "polarity", "camera.polarity = bright");
    const char *warned = warnings_end();
    cr_expect_not_null(strstr(warned, "camera.polarity = dark, but the first frame shows a bright filament"), "%s",
                       warned);

    bk_sf2_defaults_small(&sp);
    wave_ctx big = {1, 6.0}; /* a 6 cm arch in a frame 7.6 cm tall */
    sp.curve = wave;
    sp.ctx = &big;
    bk_sf2_calib(&sp, &cal);
    expect_low(&sp, &cal, 0, "6 cm arch in a 120-row frame", "leaves the image", NULL);

    bk_sf2_defaults_small(&sp);
    sp.curve = wave;
    sp.ctx = &w;
    bk_sf2_calib(&sp, &cal);
    cal.clamp_row_px = 400; /* below the 120-row image */
    expect_low(&sp, &cal, 0, "clamp row 400 of 120", "outside the 586x120 image", NULL);

    bk_sf2_calib(&sp, &cal);
    expect_low(&sp, &cal, 1, "a 1-bit frame", "only 2 grey levels", NULL);
}
