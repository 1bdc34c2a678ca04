/* Dirty rows (render.dirty, render/frame.c): a frame that restores, draws
 * and reads back only the rows its moving parts reach must be the frame
 * drawn over a whole copy of the static layer and read back whole
 * (bk_render_dirty_set(r, 0)), byte for byte: the second method is the
 * full path itself. On OSMesa and on EGL surfaceless, over a filament that
 * grows and then shrinks back (rows the last frame drew in must be put
 * back), with every overlay and the trace, with several CPU copies in turn
 * as the pipeline keeps them, and with a colour scale that changes every
 * frame (the layer is redrawn); the drawing target stays the whole frame
 * for callers that read it whole. The PNG encoder, told which rows are the
 * layer's, must write the same pixels as when it compares every row. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/png.h"
#include "physics/snapshot.h"
#include "render/frame.h"
#include "render/gl.h"
#include "support_render.h"
#include "render/trace.h"

enum { NF = 14, NCOPY_MAX = 16 };

/* The CPU copies used in turn (the pipeline has one per frame in flight). */
static int n_copy = 3;

/* Frame k of a filament in three half-waves whose amplitude rises to a
 * peak at k = NF/2 and falls back, so the moving rows grow and shrink;
 * amp_scale 1 takes it down across the trace's legend. */
static double amp_scale = 1.0;

static bk_snapshot *snap_k(int k)
{
    double disp = 0.002 + 0.0005 * k, a = amp_scale * (0.003 + 0.004 * (NF / 2 - abs(k - NF / 2)));
    return bk_sr_snapshot_waves(151, disp, a, -1e-4 * (1 + 0.1 * k), 0.3 * k, k);
}

/* The frames the comparison draws: snap_k's NF, or those of a test. */
static int n_frames = NF;
static bk_snapshot *(*snap_of)(int k) = snap_k;

typedef struct tally {
    size_t differ;       /* bytes that differ from the whole-frame path */
    size_t rows_read;    /* rows the dirty path marked changed, over all frames */
    size_t rows_all;     /* rows of all frames */
    size_t png_differ;   /* pixels the hinted PNG decodes to otherwise */
    size_t rows_part;    /* rows read back in the frames not read whole */
    size_t frames_part;  /* and those frames */
} tally;

/* NF frames through both paths; fmax_N < 0: a colour scale per frame.
 * png: also encode each dirty frame against the layer with the hint.
 * run: the sealed history the trace draws from (NULL: the frames').
 * cache_off: the second path draws every part every frame instead (no
 * layer at all, so the trace's fixed parts too). */
static tally frames_compare_run(const bk_gl_backend *b, const bk_render_opts *o, double fmax_N,
                                int png, const bk_trace *run, int cache_off);

static tally frames_compare(const bk_gl_backend *b, const bk_render_opts *o, double fmax_N,
                            int png)
{
    return frames_compare_run(b, o, fmax_N, png, NULL, 0);
}

static tally frames_compare_run(const bk_gl_backend *b, const bk_render_opts *o, double fmax_N,
                                int png, const bk_trace *run, int cache_off)
{
    bk_err e = {0};
    bk_render *dirty, *whole;
    bk_sr_render_two(o, b, run, &dirty, &whole);
    bk_render_dirty_set(whole, 0);
    if (cache_off)
        bk_render_cache_set(whole, 0);
    int w = bk_render_width(dirty), h = bk_render_height(dirty);
    size_t bytes = (size_t)4 * (size_t)w * (size_t)h;
    bk_render_copy *copy[NCOPY_MAX];
    for (int i = 0; i < n_copy; i++)
        cr_assert_not_null(copy[i] = bk_render_copy_alloc(w, h));
    uint8_t *ref = malloc(bytes), *full = malloc(bytes);
    cr_assert(ref && full);
    bk_png_write_opts po = {.zlib_level = 1, .filter_none = 1};
    char path[64];
    snprintf(path, sizeof path, "/tmp/buckle-test-dirty-%d.png", (int)getpid());
    tally t = {0};
    for (int k = 0; k < n_frames; k++) {
        bk_snapshot *s = snap_of(k);
        double f = fmax_N < 0 ? 2e-4 * (1 + k) : fmax_N;
        bk_render_copy *c = copy[k % n_copy];
        cr_assert_eq(bk_render_make_current(dirty, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(dirty, s, f, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_copy_update(dirty, c, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(whole, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(whole, s, f, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgba_raw(whole, ref, &e), 0, "%s", e.msg);
        /* and the drawing target itself holds the whole frame, for the
         * callers that read it whole (bk_render_read_rgb) */
        cr_assert_eq(bk_render_make_current(dirty, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgba_raw(dirty, full, &e), 0, "%s", e.msg);
        for (size_t i = 0; i < bytes; i += 4) {   /* the 4th byte is not part of the image */
            t.differ += memcmp(c->rgba + i, ref + i, 3) != 0;
            t.differ += memcmp(full + i, ref + i, 3) != 0;
        }
        size_t read = 0;
        for (int y = 0; y < h; y++)
            read += c->changed[y] != 0;
        t.rows_read += read;
        t.rows_all += (size_t)h;
        if (read < (size_t)h) {
            t.rows_part += read;
            t.frames_part++;
        }
        if (png && c->gen) {
            cr_assert_eq(bk_render_make_current(dirty, &e), 0, "%s", e.msg);
            cr_assert_eq(c->gen, bk_render_layer_generation(dirty));
            const uint8_t *layer = bk_render_layer_rgba(dirty, &e);
            cr_assert_not_null(layer, "%s", e.msg);
            bk_png_ref *pr = bk_png_ref_alloc(layer, w, h, &po, &e);
            cr_assert_not_null(pr, "%s", e.msg);
            cr_assert_eq(bk_png_write_rgbx_flipped_ref_rows(path, c->rgba, w, h, &po, pr, c->changed,
                                                            NULL, 0, &e), 0, "%s", e.msg);
            bk_png_ref_free(pr);
            bk_image img;
            cr_assert_eq(bk_png_read(path, 1, &img, &e), 0, "%s", e.msg);
            for (int y = 0; y < h; y++)
                for (int x = 0; x < w; x++)
                    t.png_differ += memcmp(img.rgb + 3 * ((size_t)y * w + x),
                                           ref + 4 * ((size_t)(h - 1 - y) * w + x), 3) != 0;
            bk_image_free(&img);
        }
        bk_snapshot_free(s);
    }
    remove(path);
    for (int i = 0; i < n_copy; i++)
        bk_render_copy_free(copy[i]);
    free(ref);
    free(full);
    bk_render_make_current(dirty, NULL);
    bk_render_free(dirty);
    bk_render_make_current(whole, NULL);
    bk_render_free(whole);
    return t;
}

static void check(const bk_gl_backend *b, const bk_render_opts *o, double fmax_N, int png,
                  double max_read)
{
    tally t = frames_compare(b, o, fmax_N, png);
    cr_log_info("%s: %zu bytes differ; %zu of %zu rows read back", b->name, t.differ, t.rows_read,
                t.rows_all);
    cr_expect_eq(t.differ, 0, "%s: %zu bytes differ from the whole-frame path", b->name, t.differ);
    cr_expect_eq(t.png_differ, 0, "%s: the hinted PNG has %zu pixels wrong", b->name, t.png_differ);
    /* and the dirty path was taken: fewer rows than whole frames */
    cr_expect_leq((double)t.rows_read, max_read * (double)t.rows_all,
                  "%s: %zu of %zu rows read back: no dirty rows?", b->name, t.rows_read, t.rows_all);
}

Test(render_dirty, osmesa_frames_identical_to_whole_frames)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_render_opts o = bk_sr_opts_all();
    check(&bk_gl_backend_osmesa, &o, 3e-4, 1, 0.8);
}

Test(render_dirty, egl_frames_identical_to_whole_frames)
{
    bk_sr_skip_without(&bk_gl_backend_egl_surfaceless);
    bk_render_opts o = bk_sr_opts_all();
    check(&bk_gl_backend_egl_surfaceless, &o, 3e-4, 1, 0.8);
}

Test(render_dirty, zoom_and_exaggeration_identical)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_render_opts o = bk_sr_opts_all();
    o.zoom = 1.5;
    o.exaggeration = 2;
    check(&bk_gl_backend_osmesa, &o, 3e-4, 0, 0.9);
}

/* A new layer every frame: every frame is read whole, and still right. */
Test(render_dirty, colour_scale_changing_every_frame_identical)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_render_opts o = bk_sr_opts_all();
    o.force_map = 0;   /* linear */
    check(&bk_gl_backend_osmesa, &o, -1, 0, 1.0);
}

/* The run's sealed history: the trace's axes, time labels and legend are
 * drawn once into the layer; the frames are still the ones drawn whole,
 * and the ones drawn with no layer at all while nothing moving crosses
 * those parts (the filament at full amplitude crosses the legend, and is
 * then drawn over it instead of under: 1028 pixels in these frames). */
Test(render_dirty, sealed_trace_fixed_parts_in_the_layer_identical)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_render_opts o = bk_sr_opts_all();
    bk_trace *t = bk_sr_trace_of(snap_k, NF);
    tally a = frames_compare_run(&bk_gl_backend_osmesa, &o, 3e-4, 1, t, 0);
    cr_expect_eq(a.differ, 0, "%zu bytes differ from the whole-frame path", a.differ);
    cr_expect_eq(a.png_differ, 0, "the hinted PNG has %zu pixels wrong", a.png_differ);
    amp_scale = 0.5;
    bk_trace_free(t);
    t = bk_sr_trace_of(snap_k, NF);
    tally c = frames_compare_run(&bk_gl_backend_osmesa, &o, 3e-4, 0, t, 1);
    cr_expect_eq(c.differ, 0, "%zu bytes differ from frames drawn with no layer", c.differ);
    bk_trace_free(t);
}

/* ---- the trace's settled curve in the layer ------------------------------
 * A long sealed history (M samples, many to each of the trace's 3-px bins):
 * clamp loads with a start-up peak, a decay and a slow rise, the moving
 * one above the fixed one and crossing it, kappa L rising; the frames come
 * at every LONG_STEP-th sample time, so each frame adds samples to an open
 * bin and closes bins now and then. The layer keeps the curve as far as it
 * is settled and a frame draws only the newest parts, over the columns right
 * of the layer's edge: the frames must still be the whole-frame path's and
 * the ones drawn with no layer at all, byte for byte. */
enum { LONG_M = 480, LONG_STEP = 8, LONG_NF = LONG_M / LONG_STEP };

static const double long_T_s = 30.0;
static double long_amp_m = 0.002;   /* the filament stays clear of the trace's rows */
static const int *long_order;       /* frame k shows sample long_order[k] (NULL: k * LONG_STEP) */

static double long_t(int j) { return long_T_s * j / (LONG_M - 1); }

static bk_snapshot *long_sample(int j)
{
    double t = long_t(j), u = t / long_T_s;
    bk_snapshot *s = bk_sr_snapshot_waves(151, 0.002 + 0.01 * u, long_amp_m, -1e-4 * (1 + u), t, j % 7);
    double P = 2e-3 * exp(-t / 0.8) + 1e-4 * (1 + 3 * u) + 2e-5 * sin(7 * t);
    s->force0_N[0] = P - 4e-5 * cos(3 * t);
    s->forceN_N[0] = -(P + 3e-5 * sin(2 * t));
    s->kappaL = 6.0 + 8.0 * u + 0.4 * sin(5 * t);
    return s;
}

static bk_snapshot *long_frame(int k)
{
    return long_sample(long_order ? long_order[k] : k * LONG_STEP);
}

static tally long_compare(const bk_render_opts *o, int png, int cache_off)
{
    bk_trace *t = bk_sr_trace_of(long_sample, LONG_M);
    n_frames = LONG_NF;
    snap_of = long_frame;
    tally a = frames_compare_run(&bk_gl_backend_osmesa, o, 3e-4, png, t, cache_off);
    n_frames = NF;
    snap_of = snap_k;
    bk_trace_free(t);
    return a;
}

Test(render_dirty, sealed_trace_curve_in_the_layer_identical)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_render_opts o = bk_sr_opts_all();
    tally a = long_compare(&o, 1, 0);
    cr_expect_eq(a.differ, 0, "%zu bytes differ from the whole-frame path", a.differ);
    cr_expect_eq(a.png_differ, 0, "the hinted PNG has %zu pixels wrong", a.png_differ);
    tally c = long_compare(&o, 0, 1);
    cr_expect_eq(c.differ, 0, "%zu bytes differ from frames drawn with no layer", c.differ);
    /* and the inset's rows are mostly the layer's: the same frames without
     * the trace read back fewer rows, by much less than the box's height
     * (a frame that drew the whole curve read every row of it) */
    o.trace = 0;
    tally n = long_compare(&o, 0, 0);
    cr_assert(a.frames_part > LONG_NF / 2 && n.frames_part > LONG_NF / 2);
    double box_rows = o.trace_height_px * o.zoom,
           extra = (double)a.rows_part / (double)a.frames_part - (double)n.rows_part / (double)n.frames_part;
    cr_log_info("the trace adds %.1f rows a frame (box %.0f rows)", extra, box_rows);
    cr_expect_leq(extra, 0.5 * box_rows, "the trace adds %.1f rows a frame, of a box of %.0f", extra, box_rows);
}

/* As the pipeline keeps them, up to 16 copies in turn: a copy's last frame
 * is then some frames back, across a jump in time that gives the layer a new
 * generation, and over bins the curve closed meanwhile. */
Test(render_dirty, sealed_trace_curve_with_many_copies_in_turn_identical)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    static int order[LONG_NF];
    for (int k = 0; k < LONG_NF; k++)   /* small steps, a jump, small steps */
        order[k] = k < 40 ? 2 * k : 300 + 2 * (k - 40);
    bk_render_opts o = bk_sr_opts_all();
    n_copy = NCOPY_MAX;
    long_order = order;
    tally a = long_compare(&o, 1, 0);
    n_copy = 3;
    long_order = NULL;
    cr_expect_eq(a.differ, 0, "%zu bytes differ from the whole-frame path", a.differ);
    cr_expect_eq(a.png_differ, 0, "the hinted PNG has %zu pixels wrong", a.png_differ);
}

/* Frames out of time order (a frame before the layer's curve puts the base
 * back), and at a zoom; still the whole-frame path's. */
Test(render_dirty, sealed_trace_frames_back_in_time_identical)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    static int order[LONG_NF];
    for (int k = 0; k < LONG_NF; k++)   /* forwards, back to the start, forwards again */
        order[k] = (k < LONG_NF / 2 ? 2 * k : k < 3 * LONG_NF / 4 ? (LONG_NF - 1 - k) : k) * LONG_STEP;
    long_order = order;
    bk_render_opts o = bk_sr_opts_all();
    o.zoom = 1.5;
    tally a = long_compare(&o, 1, 0);
    long_order = NULL;
    cr_expect_eq(a.differ, 0, "%zu bytes differ from the whole-frame path", a.differ);
    cr_expect_eq(a.png_differ, 0, "the hinted PNG has %zu pixels wrong", a.png_differ);
}

/* A filament that reaches the trace's rows: the frame draws the whole trace
 * again over the base, in one pass with the rest, as the whole-frame path
 * does. */
Test(render_dirty, sealed_trace_crossed_by_the_filament_identical)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    long_amp_m = 0.03;
    bk_render_opts o = bk_sr_opts_all();
    tally a = long_compare(&o, 1, 0);
    long_amp_m = 0.002;
    cr_expect_eq(a.differ, 0, "%zu bytes differ from the whole-frame path", a.differ);
    cr_expect_eq(a.png_differ, 0, "the hinted PNG has %zu pixels wrong", a.png_differ);
}
