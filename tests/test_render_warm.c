/* The renderer's warm-up (render/frame.c, bk_render_warm; the frames
 * pipeline calls it while the simulation runs): it draws a made-up frame,
 * so the drawing target holds a coloured ribbon after it, and then forgets
 * that frame: the frames drawn after it are byte-identical to those of a
 * renderer that never warmed up, with every overlay and the live trace, at
 * zoom and exaggeration, with MSAA, and when the warm-up's force scale is
 * the run's own. */
#include <criterion/criterion.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "physics/snapshot.h"
#include "render/frame.h"
#include "support_render.h"

enum { NF = 5, NB = 121 };

static bk_snapshot *snap_k(int k)
{
    return bk_sr_snapshot_waves(NB, 0.002 * (k + 1), 0.002 + 0.0015 * k, -1e-4 * (1 + k), 0.25 * k, k);
}

/* Pixels of the drawing target as GL holds it that are not grey: the
 * ribbon's colours (text, bars and background are all grey). */
static size_t coloured_pixels(bk_render *r)
{
    bk_err e = {0};
    size_t n = (size_t)bk_render_width(r) * bk_render_height(r), coloured = 0;
    uint8_t *px = malloc(4 * n);
    cr_assert_eq(bk_render_read_rgba_raw(r, px, &e), 0, "%s", e.msg);
    for (size_t i = 0; i < n; i++)
        coloured += px[4 * i] != px[4 * i + 1] || px[4 * i + 1] != px[4 * i + 2];
    free(px);
    return coloured;
}

/* NF frames from a renderer that warmed up first (x) and one that did not
 * (y); returns how many bytes differ over all of them. */
static size_t frames_differ(const bk_render_opts *o, double fmax_N)
{
    bk_trace *run = o->trace ? bk_sr_trace_of(snap_k, NF) : NULL;
    bk_render *x, *y;
    bk_sr_render_two(o, NULL, run, &x, &y);
    bk_err e = {0};
    cr_assert_eq(bk_render_make_current(x, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_render_warm(x, NB, &e), 0, "%s", e.msg);
    if (o->msaa == 0)   /* a target with MSAA reads back only whole, through its resolve */
        cr_expect_gt(coloured_pixels(x), 100, "the warm-up drew no ribbon");
    size_t bytes = (size_t)3 * bk_render_width(x) * bk_render_height(x), diff = 0;
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    for (int k = 0; k < NF; k++) {
        bk_snapshot *s = snap_k(k);
        cr_assert_eq(bk_render_make_current(x, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(x, s, fmax_N, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(x, a, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(y, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(y, s, fmax_N, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(y, b, &e), 0, "%s", e.msg);
        for (size_t i = 0; i < bytes; i++)
            diff += a[i] != b[i];
        bk_snapshot_free(s);
    }
    free(a);
    free(b);
    bk_sr_render_two_free(x, y);
    bk_trace_free(run);
    return diff;
}

Test(render_warm, frames_after_a_warm_up_are_a_fresh_renderers)
{
    bk_render_opts o = bk_sr_opts_all();
    cr_expect_eq(frames_differ(&o, 2e-4), 0, "every overlay and the trace");
    /* the warm-up's own scale is 1 N: a run of that scale finds no layer left for it */
    cr_expect_eq(frames_differ(&o, 1.0), 0, "at the warm-up's force scale");
    bk_sr_opt_set(&o, "zoom", "1.5");
    bk_sr_opt_set(&o, "exaggeration", "3");
    cr_expect_eq(frames_differ(&o, 2e-4), 0, "at zoom and exaggeration");
    bk_render_opts m = bk_sr_opts_all();
    bk_sr_opt_set(&m, "msaa", "4");
    cr_expect_eq(frames_differ(&m, 2e-4), 0, "with MSAA (no layer)");
    bk_render_opts plain = bk_sr_opts_all();
    bk_sr_opt_set(&plain, "trace", "false");
    bk_sr_opt_set(&plain, "dirty", "false");
    cr_expect_eq(frames_differ(&plain, 2e-4), 0, "without the trace, whole frames");
}

Test(render_warm, a_filament_of_one_bead_is_refused)
{
    bk_render_opts o = bk_sr_opts_all();
    bk_err e = {0};
    bk_render *r = bk_render_alloc(&o, NULL, &e);
    cr_assert_not_null(r, "%s", e.msg);
    cr_expect_eq(bk_render_warm(r, 1, &e), -1);
    cr_expect(strstr(e.msg, "at least 2 beads") != NULL, "message: %s", e.msg);
    bk_render_free(r);
}
