/* The static layer cache (render/frame.c): frames that start from the
 * cached background, scale bars and colour bar must be byte-identical to
 * frames drawn whole (bk_render_cache_set(r, 0), the path before the
 * cache), over moving snapshots, with every overlay, at zoom and
 * exaggeration, over a background image, and when the colour scale changes
 * from frame to frame (the layer is redrawn). */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "physics/snapshot.h"
#include "render/frame.h"
#include "support_render.h"

/* A filament buckling in three half-waves, growing with k. */
static bk_snapshot *snap_k(int k)
{
    return bk_sr_snapshot_waves(121, 0.002 * (k + 1), 0.002 + 0.0015 * k, -1e-4 * (1 + k), 0.25 * k, k);
}

enum { NF = 8 };

/* Renders NF frames with the cache on and off; returns how many pixels
 * differ over all of them. fmax_N < 0: a colour scale that changes every
 * frame. */
static size_t frames_differ(const bk_render_opts *o, double fmax_N, const uint8_t *bg, int bw, int bh)
{
    bk_err e = {0};
    bk_render *on = bk_render_alloc(o, NULL, &e), *off;
    cr_assert_not_null(on, "%s", e.msg);
    off = bk_render_alloc(o, NULL, &e);
    cr_assert_not_null(off, "%s", e.msg);
    bk_render_cache_set(off, 0);
    if (bg) {   /* each renderer's texture goes to its own context */
        cr_assert_eq(bk_render_make_current(on, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_background_set(on, bg, bw, bh, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(off, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_background_set(off, bg, bw, bh, &e), 0, "%s", e.msg);
    }
    size_t bytes = (size_t)3 * bk_render_width(on) * bk_render_height(on), diff = 0, ink = 0;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    for (int k = 0; k < NF; k++) {
        bk_snapshot *s = snap_k(k);
        double f = fmax_N < 0 ? 2e-4 * (1 + k) : fmax_N;
        cr_assert_eq(bk_render_make_current(on, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(on, s, f, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(on, a, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(off, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(off, s, f, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(off, b, &e), 0, "%s", e.msg);
        for (size_t i = 0; i < bytes; i += 3) {
            diff += memcmp(a + i, b + i, 3) != 0;
            ink += b[i] < 100;
        }
        bk_snapshot_free(s);
    }
    cr_expect_gt(ink, (size_t)NF * 200, "only %zu dark pixels: nothing drawn?", ink);
    free(a);
    free(b);
    bk_render_make_current(on, NULL);
    bk_render_free(on);
    bk_render_make_current(off, NULL);
    bk_render_free(off);
    return diff;
}

static bk_render_opts defaults(void)
{
    bk_render_opts o;
    bk_err e = {0};
    cr_assert_eq(bk_render_opts_defaults(&o, &e), 0, "%s", e.msg);
    return o;
}

Test(render_cache, default_frames_identical)
{
    bk_render_opts o = defaults();
    cr_expect_eq(frames_differ(&o, 3e-4, NULL, 0, 0), 0);
}

Test(render_cache, every_overlay_zoom_and_exaggeration_identical)
{
    bk_render_opts o = defaults();
    bk_sr_opt_set(&o, "brackets", "true");
    bk_sr_opt_set(&o, "trace", "true");
    bk_sr_opt_set(&o, "zoom", "1.5");
    bk_sr_opt_set(&o, "exaggeration", "2");
    bk_sr_opt_set(&o, "force_map", "log");
    cr_expect_eq(frames_differ(&o, 3e-4, NULL, 0, 0), 0);
}

Test(render_cache, colour_scale_changing_every_frame_identical)
{
    bk_render_opts o = defaults();
    bk_sr_opt_set(&o, "force_map", "linear");
    cr_expect_eq(frames_differ(&o, -1, NULL, 0, 0), 0);
}

Test(render_cache, over_a_background_image_identical)
{
    bk_render_opts o = defaults();
    int w = 64, h = 32;
    uint8_t *bg = malloc((size_t)3 * w * h);
    for (int i = 0; i < 3 * w * h; i++)
        bg[i] = (uint8_t)(120 + (i * 37) % 100);
    cr_expect_eq(frames_differ(&o, 3e-4, bg, w, h), 0);
    free(bg);
}
