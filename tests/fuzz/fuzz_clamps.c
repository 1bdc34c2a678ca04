/* fuzz_clamps: the clamp finder of calibrate and track (camera/calib) on
 * frames made from the input: the first three bytes choose the frame size
 * (60..315 x 30..285 px), the polarity, the rod side and the scale the
 * finder's sizes are converted at (0.16 to 4.1 mm/px); the rest are the
 * pixels, repeated to fill the frame. Every result must be finite and
 * inside the frame, or an error with a message. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include "camera/calib.h"
#include "camera/track.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void inside(const bk_image *img, double col, double row)
{
    if (!(isfinite(col) && isfinite(row) && col >= -1 && row >= -1 && col <= img->width && row <= img->height))
        abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 4) return 0;
    bk_image img = {0};
    img.width = 60 + data[0];
    img.height = 30 + data[1];
    size_t n = (size_t)img.width * (size_t)img.height, np = size - 3;
    img.lum = malloc(n * sizeof *img.lum);
    if (!img.lum) return 0;
    for (size_t i = 0; i < n; i++) img.lum[i] = (float)data[3 + i % np] / 255.0f;
    int polarity = data[2] % 3, rod = (data[2] >> 2) & 1;
    double mm_per_px = 0.16 + (double)(data[2] >> 3) / 32.0 * 3.94;
    bk_track_params p;
    bk_calib_px px;
    bk_err err = {0};
    if (bk_track_params_defaults(&p, &err) < 0) abort();
    int sized = bk_calib_sizes(&p, mm_per_px, &px, &err) == 0;
    if (!sized && !err.msg[0]) abort();
    const bk_calib_px *sz = sized ? &px : NULL;
    bk_calib_found f;
    err.msg[0] = 0;
    if (bk_calib_find(&img, polarity, rod, sz, &f, &err) == 0) {
        inside(&img, f.fixed.edge_px[0], f.fixed.edge_px[1]);
        inside(&img, f.moving.edge_px[0], f.moving.edge_px[1]);
        if (!(isfinite(f.axis_deg) && f.edge_dist_px > 0)) abort();
    } else if (!err.msg[0]) {
        abort();
    }
    double score;
    err.msg[0] = 0;
    if (bk_calib_rod_side(&img, polarity, sz, &score, &err) < 0 && !err.msg[0]) abort();
    free(img.lum);
    return 0;
}
