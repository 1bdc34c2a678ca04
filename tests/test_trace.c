/* Tests of the live force trace: the marker and the curves lie where the
 * axes put them, and the inset leaves the rest of the frame alone. */
#include <criterion/criterion.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/frame.h"
#include "render/trace.h"

static bk_render *make(int trace, bk_err *err)
{
    bk_render_opts o;
    cr_assert_eq(bk_render_opts_defaults(&o, err), 0);
    o.trace = trace;
    o.trace_t_max_s = 4.0;
    o.trace_kappa = 0;
    o.labels = o.colorbar = o.scalebars = o.overlay = 0;
    o.force_max_N = 0.01;
    return bk_render_alloc(&o, NULL, err);
}

static void snap_at(bk_snapshot *s, double t, double P)
{
    size_t n = s->n_beads;
    for (size_t i = 0; i < n; i++) {
        s->r_m[2 * i] = 0.29 * (double)i / (double)(n - 1);
        s->r_m[2 * i + 1] = 0.0;
    }
    for (size_t i = 0; i + 1 < n; i++) s->tension_N[i] = -P;
    s->t_s = t;
    s->force0_N[0] = P;       /* compressive load P at both ends */
    s->forceN_N[0] = -P;
    s->has_kappa = 0;
}

Test(trace, marker_and_curve_where_the_axes_say)
{
    bk_err err;
    bk_render *r = make(1, &err);
    if (!r) cr_skip_test("no GL context: %s", err.msg);
    bk_snapshot *s = bk_snapshot_alloc(30);
    /* a constant load of 4 mN from t = 0 to 2 s: axes 0..4 s and 0..5 mN */
    for (int k = 0; k <= 20; k++) {
        snap_at(s, 0.1 * k, 0.004);
        cr_assert_eq(bk_render_frame(r, s, 0.01, &err), 0, "%s", err.msg);
    }
    int w = bk_render_width(r), h = bk_render_height(r);
    uint8_t *rgb = malloc((size_t)w * (size_t)h * 3);
    cr_assert_eq(bk_render_read_rgb(r, rgb, &err), 0);
    /* Find the box by its ink: the force axis (t = 0) is the only long
     * vertical ink line. */
    int cols[4], nc = 0, row = -1;
    for (int x = 0; x < w && nc < 4; x++) {
        int run = 0, best = 0, end = -1;
        for (int y = 0; y < h; y++) {
            const uint8_t *p = rgb + 3 * ((size_t)y * (size_t)w + (size_t)x);
            /* 1 px lines on a pixel edge cover two columns half each: mid grey */
            int dark = p[0] < 200 && p[1] < 200 && p[2] < 200 && abs(p[0] - p[2]) < 30;
            run = dark ? run + 1 : 0;
            if (run > best) { best = run; end = y; }
        }
        if (best >= 40 && (nc == 0 || x > cols[nc - 1] + 2)) { cols[nc++] = x; row = end - 20; }
    }
    cr_assert_eq(nc, 1, "expected the force axis alone, found %d vertical lines", nc);
    int axis = cols[0];
    /* the bottom axis: the first ink row below `row` at a column inside the box */
    int x = axis + 50, bottom = -1;
    for (int y = row; y < h && bottom < 0; y++) {
        const uint8_t *p = rgb + 3 * ((size_t)y * (size_t)w + (size_t)x);
        if (p[0] < 200 && p[1] < 200 && p[2] < 200 && abs(p[0] - p[2]) < 30) bottom = y;
    }
    cr_assert_geq(bottom, 0, "time axis not found");
    /* The marker's tick below the time axis (the axis, on a pixel edge,
     * covers rows bottom and bottom + 1): at t = 2 s of 4 s, half the
     * 200 px box right of the force axis, and the only ink in that row. */
    int tick = -1, ticks = 0;
    for (int xx = axis - 5; xx < axis + 205 && xx < w; xx++) {
        const uint8_t *p = rgb + 3 * ((size_t)(bottom + 2) * (size_t)w + (size_t)xx);
        int dark = p[0] < 200 && p[1] < 200 && p[2] < 200;
        const uint8_t *q = p - 3;
        if (dark && !(q[0] < 200 && q[1] < 200 && q[2] < 200)) {
            ticks++;
            tick = xx;
        }
    }
    cr_assert_eq(ticks, 1, "expected one tick below the time axis, found %d", ticks);
    cr_assert_float_eq((double)(tick - axis), 100.0, 1.5, "tick %d px right of the axis", tick - axis);
    /* the moving-clamp load, 4 mN on a 0..5 mN axis of 64 px: 51.2 px above the time axis */
    int curve = -1;
    for (int y = bottom - 1; y > bottom - 70 && curve < 0; y--) {
        const uint8_t *p = rgb + 3 * ((size_t)y * (size_t)w + (size_t)x);
        if (p[0] > 150 && p[1] < 140 && p[2] < 80) curve = y; /* vermillion */
    }
    cr_assert_geq(curve, 0, "load curve not found");
    cr_assert_float_eq((double)(bottom - curve), 51.2, 2.0, "curve %d px above the axis", bottom - curve);
    free(rgb);
    bk_snapshot_free(s);
    bk_render_free(r);
}

Test(trace, off_by_default_and_elsewhere_untouched)
{
    bk_err err;
    bk_render *a = make(0, &err);
    if (!a) cr_skip_test("no GL context: %s", err.msg);
    bk_render *b = make(1, &err);
    cr_assert(b, "%s", err.msg);
    bk_snapshot *s = bk_snapshot_alloc(30);
    snap_at(s, 1.0, 0.004);
    int w = bk_render_width(a), h = bk_render_height(a);
    uint8_t *ra = malloc((size_t)w * (size_t)h * 3), *rb = malloc((size_t)w * (size_t)h * 3);
    /* two renderers on one thread: each must be made current before use */
    cr_assert_eq(bk_render_make_current(a, &err), 0);
    cr_assert_eq(bk_render_frame(a, s, 0.01, &err), 0);
    cr_assert_eq(bk_render_read_rgb(a, ra, &err), 0);
    cr_assert_eq(bk_render_make_current(b, &err), 0);
    cr_assert_eq(bk_render_frame(b, s, 0.01, &err), 0);
    cr_assert_eq(bk_render_read_rgb(b, rb, &err), 0);
    /* the top half (filament, clamps) is identical; the inset changes the bottom */
    cr_assert_eq(memcmp(ra, rb, (size_t)w * 3 * (size_t)(h / 2)), 0, "the trace touched the top half");
    cr_assert_neq(memcmp(ra, rb, (size_t)w * (size_t)h * 3), 0, "no trace drawn");
    free(ra);
    free(rb);
    bk_snapshot_free(s);
    bk_render_free(a);
    bk_render_free(b);
}
