/* Text composed on the CPU (render/frame.c, bk_render_text_cpu_set): a
 * dirty frame's labels and kappa*L are taken from what GL makes of each
 * coverage level instead of being drawn by GL. The second method is GL's
 * own drawing of the same text in the same path (the option off): the
 * frames must be the same byte for byte, through the frames pipeline's CPU
 * copy (bk_render_copy_update) and through bk_render_read_rgba_raw and
 * bk_render_read_rgb, on OSMesa and on EGL surfaceless; and the CPU must
 * have composed the text where it may (counted), and left it to GL where it
 * may not (a filament through the labels' rows, a camera image behind
 * them), with the frames still the same. */
#include <criterion/criterion.h>

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "physics/snapshot.h"
#include "render/frame.h"
#include "render/gl.h"
#include "render/trace.h"
#include "support_render.h"

enum { NF = 12, NCOPY = 3 };

static double amp_m = 0.003;   /* the filament's amplitude: 0.003 stays clear of the labels */

/* Frame k: every label changes (time across 1 s and 10 s, forces of either
 * sign and growing digits, the displacement, kappa L). */
static bk_snapshot *frame_k(int k)
{
    static const double t_s[NF] = { 0.0123, 0.5, 0.9999, 1.0, 3.25, 9.99, 10.0, 12.5, 33.3, 99.9, 100.5, 7.0 };
    bk_snapshot *s = bk_sr_snapshot_waves(151, 0.001 + 0.0013 * k, amp_m, -1e-4 * (1 + 0.2 * k), t_s[k], k);
    s->force0_N[0] = (k % 3 == 0 ? -1 : 1) * 1e-5 * (1 + k * k * k);
    s->forceN_N[0] = -(k % 2 ? 1 : -1) * 2e-5 * (1 + k * k);
    s->kappaL = 6.0 + 1.7 * k;
    return s;
}

typedef struct tally {
    size_t differ;        /* bytes (RGB) that differ from GL's text */
    size_t glyphs;        /* glyphs the CPU composed, over all frames */
    int frames_cpu;       /* frames whose text the CPU composed */
    int llvmpipe;         /* the renderer is llvmpipe: only there is the text composed on the CPU */
} tally;

static tally compare(const bk_gl_backend *b, const bk_render_opts *o, const uint8_t *bg, int bw, int bh,
                     const bk_trace *run)
{
    bk_err e = {0};
    bk_render *cpu, *gl;
    bk_sr_render_two(o, b, run, &cpu, &gl);
    bk_render_text_cpu_set(gl, 0);
    tally t = {0};
    t.llvmpipe = strstr(bk_render_gl_describe(cpu), "llvmpipe") != NULL;
    if (bg) {
        cr_assert_eq(bk_render_make_current(cpu, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_background_set(cpu, bg, bw, bh, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(gl, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_background_set(gl, bg, bw, bh, &e), 0, "%s", e.msg);
    }
    int w = bk_render_width(cpu), h = bk_render_height(cpu);
    size_t px = (size_t)w * (size_t)h;
    bk_render_copy *copy[NCOPY], *gcopy = bk_render_copy_alloc(w, h);
    for (int i = 0; i < NCOPY; i++)
        cr_assert_not_null(copy[i] = bk_render_copy_alloc(w, h));
    uint8_t *ref = malloc(4 * px), *full = malloc(4 * px), *rgb_ref = malloc(3 * px), *rgb = malloc(3 * px);
    cr_assert(gcopy && ref && full && rgb_ref && rgb);
    for (int k = 0; k < NF; k++) {
        bk_snapshot *s = frame_k(k);
        bk_render_copy *c = copy[k % NCOPY];
        cr_assert_eq(bk_render_make_current(gl, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(gl, s, 3e-4, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_text_cpu_glyphs(gl), 0);
        cr_assert_eq(bk_render_read_rgba_raw(gl, ref, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(gl, rgb_ref, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_copy_update(gl, gcopy, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(cpu, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(cpu, s, 3e-4, &e), 0, "%s", e.msg);
        size_t n = bk_render_text_cpu_glyphs(cpu);
        t.glyphs += n;
        t.frames_cpu += n > 0;
        cr_assert_eq(bk_render_copy_update(cpu, c, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgba_raw(cpu, full, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(cpu, rgb, &e), 0, "%s", e.msg);
        for (size_t i = 0; i < px; i++) {   /* the 4th byte is not part of the image */
            t.differ += memcmp(c->rgba + 4 * i, ref + 4 * i, 3) != 0;
            t.differ += memcmp(full + 4 * i, ref + 4 * i, 3) != 0;
            t.differ += memcmp(gcopy->rgba + 4 * i, ref + 4 * i, 3) != 0;
            t.differ += memcmp(rgb + 3 * i, rgb_ref + 3 * i, 3) != 0;
        }
        /* the rows an encoder is told are the layer's hold no text */
        if (c->gen)
            for (int y = 0; y < h; y++)
                if (!c->changed[y])
                    t.differ += memcmp(c->rgba + (size_t)(h - 1 - y) * 4 * w,
                                       bk_render_layer_rgba(cpu, &e) + (size_t)(h - 1 - y) * 4 * w, 4 * (size_t)w) != 0;
        bk_snapshot_free(s);
    }
    for (int i = 0; i < NCOPY; i++)
        bk_render_copy_free(copy[i]);
    bk_render_copy_free(gcopy);
    free(ref), free(full), free(rgb_ref), free(rgb);
    bk_render_make_current(cpu, NULL);
    bk_render_free(cpu);
    bk_render_make_current(gl, NULL);
    bk_render_free(gl);
    return t;
}

static bk_render_opts opts(void)
{
    bk_render_opts o = bk_sr_opts_all();
    o.trace = 0;   /* the frames' own history: its curves share rows with its text (see below) */
    return o;
}

static void check_cpu(const bk_gl_backend *b, const bk_render_opts *o)
{
    bk_sr_skip_without(b);
    tally t = compare(b, o, NULL, 0, 0, NULL);
    cr_log_info("%s: %zu bytes differ; %zu glyphs composed in %d of %d frames", b->name, t.differ, t.glyphs,
                t.frames_cpu, NF);
    cr_expect_eq(t.differ, 0, "%s: %zu bytes differ from GL's text", b->name, t.differ);
    if (!t.llvmpipe) {   /* a GPU: GL draws the text (bk_render_text_cpu_set) */
        cr_expect_eq(t.frames_cpu, 0, "%s: not llvmpipe, yet the CPU composed text", b->name);
        return;
    }
    /* every frame's text by the CPU: four labels and kappa L, 40 glyphs at the least */
    cr_expect_eq(t.frames_cpu, NF, "%s: the CPU composed the text of %d of %d frames", b->name, t.frames_cpu, NF);
    cr_expect_geq(t.glyphs, 40 * NF, "%s: %zu glyphs composed", b->name, t.glyphs);
}

Test(render_text, osmesa_cpu_text_is_gl_text)
{
    bk_render_opts o = opts();
    check_cpu(&bk_gl_backend_osmesa, &o);
}

Test(render_text, egl_cpu_text_is_gl_text)
{
    bk_render_opts o = opts();
    check_cpu(&bk_gl_backend_egl_surfaceless, &o);
}

/* Other glyph sizes, a translucent ink on a dark background. */
Test(render_text, zoom_translucent_ink_dark_background)
{
    bk_render_opts o = opts();
    o.zoom = 1.5;
    snprintf(o.ink, sizeof o.ink, "#f0e0a0c0");
    snprintf(o.background, sizeof o.background, "#102030");
    check_cpu(&bk_gl_backend_osmesa, &o);
    o.zoom = 0.75;
    o.font_px = 17;
    check_cpu(&bk_gl_backend_osmesa, &o);
}

/* The run's sealed history (what buckle run draws): the trace's newest
 * parts go to GL in rows of their own, the labels to the CPU. */
Test(render_text, sealed_trace_cpu_text_is_gl_text)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_trace *run = bk_sr_trace_of(frame_k, NF);
    bk_render_opts o = bk_sr_opts_all();
    tally t = compare(&bk_gl_backend_osmesa, &o, NULL, 0, 0, run);
    bk_trace_free(run);
    cr_expect_eq(t.differ, 0, "%zu bytes differ from GL's text", t.differ);
    /* the first frame draws the whole trace in one pass with the text (the
     * layer has none of the curve yet); the others leave the text to the CPU */
    cr_expect_eq(t.frames_cpu, t.llvmpipe ? NF - 1 : 0, "the CPU composed the text of %d of %d frames", t.frames_cpu, NF);
}

/* Where the CPU may not compose the text, GL draws it: the same frames. */
Test(render_text, filament_through_the_labels_left_to_gl)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    amp_m = 0.08;   /* 127 px: the ribbon reaches the top rows */
    bk_render_opts o = opts();
    tally t = compare(&bk_gl_backend_osmesa, &o, NULL, 0, 0, NULL);
    amp_m = 0.003;
    cr_expect_eq(t.differ, 0, "%zu bytes differ from GL's text", t.differ);
    cr_expect_lt(t.frames_cpu, NF, "the CPU composed text in rows the ribbon reaches");
}

Test(render_text, camera_image_behind_the_labels_left_to_gl)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    enum { BW = 64, BH = 32 };
    static uint8_t bg[3 * BW * BH];
    for (int i = 0; i < 3 * BW * BH; i++)
        bg[i] = (uint8_t)(90 + (i * 37) % 120);
    bk_render_opts o = opts();
    tally t = compare(&bk_gl_backend_osmesa, &o, bg, BW, BH, NULL);
    cr_expect_eq(t.differ, 0, "%zu bytes differ from GL's text", t.differ);
    cr_expect_eq(t.frames_cpu, 0, "the CPU composed text over a camera image in %d frames", t.frames_cpu);
}
