/* test_render: the renderer against independent truths. Pixel positions
 * come from the camera frames' convention (col = 62.34 + x/0.063 cm,
 * row = 138.5 - y/0.063 cm, README of data/camera-frames), colours from
 * Moreland's published cool-warm end points and table, lengths from the
 * pixels per cm. Tests that need GL skip when no context can be created. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/png.h"
#include "physics/snapshot.h"
#include "render/colormap.h"
#include "render/draw.h"
#include "render/font.h"
#include "render/frame.h"
#include "render/gl.h"
#include "support_files.h"
#include "support_render.h"

#define CM_PER_PX 0.063
#define ORIGIN_COL 62.34
#define ORIGIN_ROW 138.5
#define L_M 0.29
static const double PI = 3.14159265358979323846;

/* ---- helpers ------------------------------------------------------------ */

static void skip_without_gl(void)
{
    bk_err e = {0};
    bk_gl *g = bk_gl_alloc(&bk_gl_backend_osmesa, 8, 8, 0, &e);
    if (!g)
        cr_skip_test("no GL context: %s", e.msg);
    bk_gl_free(g);
}

/* Options with every decoration off, unless `kv` ("key", "value", ...,
 * NULL) turns it back on. */
static bk_render_opts opts_bare(const char *const *kv)
{
    bk_render_opts o;
    bk_err e = {0};
    cr_assert_eq(bk_render_opts_defaults(&o, &e), 0, "%s", e.msg);
    static const char *const off[] = { "overlay", "labels", "colorbar", "scalebars", "clamps" };
    for (size_t i = 0; i < sizeof off / sizeof off[0]; i++)
        bk_sr_opt_set(&o, off[i], "false");
    for (; kv && kv[0]; kv += 2)
        bk_sr_opt_set(&o, kv[0], kv[1]);
    return o;
}

typedef double (*shape_fn)(double x_m);

/* n beads along x from 0 to L - disp with y = f(x) and uniform tension. */
static bk_snapshot *snap_shape(size_t n, double disp_m, shape_fn f, double T_N)
{
    bk_snapshot *s = bk_snapshot_alloc(n);
    cr_assert_not_null(s);
    for (size_t i = 0; i < n; i++) {
        double x = (L_M - disp_m) * (double)i / (double)(n - 1);
        s->r_m[2 * i] = x;
        s->r_m[2 * i + 1] = f ? f(x) : 0.0;
    }
    for (size_t k = 0; k + 1 < n; k++)
        s->tension_N[k] = T_N;
    s->disp_m = disp_m;
    return s;
}

typedef struct frame {
    int w, h;
    uint8_t *rgb;
} frame;

static frame render_one(const bk_render_opts *o, const bk_snapshot *s, double force_max_N)
{
    bk_err e = {0};
    bk_render *r = bk_render_alloc(o, NULL, &e);
    cr_assert_not_null(r, "%s", e.msg);
    frame f = { bk_render_width(r), bk_render_height(r), NULL };
    f.rgb = malloc((size_t)3 * (size_t)f.w * (size_t)f.h);
    cr_assert_not_null(f.rgb);
    cr_assert_eq(bk_render_frame(r, s, force_max_N, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_render_read_rgb(r, f.rgb, &e), 0, "%s", e.msg);
    bk_render_free(r);
    return f;
}

static const uint8_t *px(const frame *f, int col, int row)
{
    return f->rgb + 3 * ((size_t)row * (size_t)f->w + (size_t)col);
}

static void assert_rgb(const uint8_t *p, int r, int g, int b, int tol, const char *what)
{
    cr_expect(abs(p[0] - r) <= tol && abs(p[1] - g) <= tol && abs(p[2] - b) <= tol,
              "%s: got (%d,%d,%d), expected (%d,%d,%d) +- %d", what, p[0], p[1], p[2], r, g, b, tol);
}

static double col_of(double x_m) { return ORIGIN_COL + x_m * 100.0 / CM_PER_PX; }
static double row_of(double y_m) { return ORIGIN_ROW - y_m * 100.0 / CM_PER_PX; }

static double sine_1cm(double x) { return 0.01 * sin(2.0 * PI * x / L_M); }
static double sine_3half(double x) { return 0.012 * sin(3.0 * PI * x / L_M); }

/* ---- geometry ----------------------------------------------------------- */

Test(render, default_geometry_is_the_camera)
{
    bk_render_opts o;
    bk_err e = {0};
    cr_assert_eq(bk_render_opts_defaults(&o, &e), 0, "%s", e.msg);
    cr_expect_eq(o.width_px, 586);
    cr_expect_eq(o.height_px, 278);
    cr_expect_float_eq(o.scale_mm_per_px, 0.63, 1e-12);
    cr_expect_float_eq(o.scalebar_x_m, 0.03, 1e-12);
    cr_expect_float_eq(o.scalebar_y_m, 0.01, 1e-12);
    for (size_t i = 0; i < bk_render_option_count; i++) {
        const bk_option *opt = &bk_render_option_table[i];
        cr_expect_str_eq(opt->section, "render");
        cr_expect(opt->doc && strlen(opt->doc) > 10, "render.%s needs a doc line", opt->key);
        cr_expect_not_null(opt->unit, "render.%s needs a unit", opt->key);
    }
}

Test(render, ribbon_on_the_rows_of_a_known_curve)
{
    skip_without_gl();
    /* Blue ribbon (uniform compression at the bar's end) on white. */
    static const char *const kv[] = { "ribbon_width", "3", "ribbon_outline", "0", NULL };
    bk_render_opts o = opts_bare(kv);
    bk_snapshot *s = snap_shape(301, 0.0, sine_1cm, -1.0);
    frame f = render_one(&o, s, 1.0);
    double worst = 0.0;
    for (int col = 80; col <= 505; col++) {
        double sw = 0.0, swr = 0.0;
        for (int row = 0; row < f.h; row++) {
            double ink = 255.0 - px(&f, col, row)[0];   /* red channel: blue ink is dark */
            sw += ink;
            swr += ink * row;
        }
        cr_assert_gt(sw, 0.0, "no ribbon in column %d", col);
        double truth = row_of(sine_1cm((col - ORIGIN_COL) * CM_PER_PX / 100.0));
        worst = fmax(worst, fabs(swr / sw - truth));
    }
    cr_log_info("ribbon centre: worst deviation %.3f px over columns 80..505", worst);
    cr_expect_leq(worst, 1.0, "ribbon centre off the curve by %.3f px", worst);
    cr_expect_leq(worst, 0.25, "ribbon centre off the curve by %.3f px (sub-pixel expected)", worst);
    free(f.rgb);
    bk_snapshot_free(s);
}

Test(render, background_elsewhere)
{
    skip_without_gl();
    static const char *const kv[] = { "background", "#204060", NULL };
    bk_render_opts o = opts_bare(kv);
    bk_snapshot *s = snap_shape(151, 0.01, sine_1cm, 0.0);
    frame f = render_one(&o, s, 1.0);
    static const int probe[][2] = { { 0, 0 }, { 585, 277 }, { 292, 30 }, { 292, 250 }, { 10, 138 },
                                    { 575, 138 }, { 150, 60 } };
    for (size_t i = 0; i < sizeof probe / sizeof probe[0]; i++)
        assert_rgb(px(&f, probe[i][0], probe[i][1]), 0x20, 0x40, 0x60, 0, "background");
    free(f.rgb);
    bk_snapshot_free(s);
}

/* ---- colour ------------------------------------------------------------- */

Test(render, colour_map_published_values)
{
    /* Moreland (2009): end points and the neutral midpoint, and his table
     * at s = 0.25 and 0.75. */
    static const struct { double s; int rgb[3]; int tol; } ref[] = {
        { 0.0, { 59, 76, 192 }, 0 }, { 0.5, { 221, 221, 221 }, 0 }, { 1.0, { 180, 4, 38 }, 0 },
        { 0.25, { 141, 176, 254 }, 1 }, { 0.75, { 244, 154, 123 }, 1 },
    };
    for (size_t i = 0; i < sizeof ref / sizeof ref[0]; i++) {
        float c[3];
        bk_colormap_coolwarm(ref[i].s, c);
        for (int k = 0; k < 3; k++)
            cr_expect(abs((int)lroundf(255.0f * c[k]) - ref[i].rgb[k]) <= ref[i].tol,
                      "s=%g channel %d: %d vs %d", ref[i].s, k, (int)lroundf(255.0f * c[k]),
                      ref[i].rgb[k]);
    }
}

/* CIE L* of an sRGB colour, computed here from the standard formulas. */
static double lightness(const float c[3])
{
    double lin[3];
    for (int k = 0; k < 3; k++)
        lin[k] = c[k] <= 0.04045 ? c[k] / 12.92 : pow((c[k] + 0.055) / 1.055, 2.4);
    double Y = 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2];
    return Y > 0.008856 ? 116.0 * cbrt(Y) - 16.0 : 903.3 * Y;
}

Test(render, colour_map_lightness_diverges_symmetrically)
{
    double prev = -1.0;
    for (int i = 0; i <= 50; i++) {
        float a[3], b[3];
        bk_colormap_coolwarm(0.01 * i, a);
        bk_colormap_coolwarm(1.0 - 0.01 * i, b);
        double La = lightness(a), Lb = lightness(b);
        cr_expect_gt(La, prev, "lightness must rise towards zero force (s=%g)", 0.01 * i);
        cr_expect_leq(fabs(La - Lb), 3.0, "blue and red sides differ in L* at %g: %g vs %g",
                      0.01 * i, La, Lb);
        prev = La;
    }
}

Test(render, force_scales)
{
    bk_force_scale lin = { BK_FORCE_LINEAR, 2.0, 3.0, 0.02 };
    cr_expect_float_eq(bk_force_scale_eval(&lin, -2.0), 0.0, 1e-12);
    cr_expect_float_eq(bk_force_scale_eval(&lin, 0.0), 0.5, 1e-12);
    cr_expect_float_eq(bk_force_scale_eval(&lin, 1.0), 0.75, 1e-12);
    cr_expect_float_eq(bk_force_scale_eval(&lin, 7.0), 1.0, 1e-12);
    bk_force_scale lg = { BK_FORCE_LOG, 2.0, 4.0, 0.0 };
    cr_expect_float_eq(bk_force_scale_eval(&lg, -2e-4), 0.5, 1e-12);
    cr_expect_float_eq(bk_force_scale_eval(&lg, -2e-2), 0.25, 1e-12);
    cr_expect_float_eq(bk_force_scale_eval(&lg, 2e-3), 0.625, 1e-12);
    /* symlog: linear through zero with slope 1/(2 ln10 T_lin log10(1+max/T_lin)) */
    bk_force_scale sl = { BK_FORCE_SYMLOG, 2.0, 0.0, 0.02 };
    double h = 1e-7, slope = (bk_force_scale_eval(&sl, h) - bk_force_scale_eval(&sl, -h)) / (2 * h);
    double want = 1.0 / (2.0 * log(10.0) * 0.02 * log10(1.0 + 100.0));
    cr_expect_float_eq(slope, want, 1e-4 * want, "symlog slope at zero %g vs %g", slope, want);
    cr_expect_float_eq(bk_force_scale_eval(&sl, 2.0), 1.0, 1e-12);
    cr_expect_float_eq(bk_force_scale_eval(&sl, -0.3) + bk_force_scale_eval(&sl, 0.3), 1.0, 1e-12);
}

/* Middle third compressed at the bar's end, the rest unloaded: blue there,
 * the map's neutral grey elsewhere; tension red; half compression on a log
 * scale at half the decades sits at s = 0.25. */
static double T_middle;
static bk_snapshot *snap_middle(double T_N)
{
    bk_snapshot *s = snap_shape(151, 0.0, NULL, 0.0);
    for (size_t k = 50; k < 100; k++)
        s->tension_N[k] = T_N;
    T_middle = T_N;
    return s;
}

Test(render, segment_colour_follows_its_tension)
{
    skip_without_gl();
    static const char *const kv[] = { "ribbon_width", "9", "force_max", "2mN", "force_map", "linear",
                                      NULL };
    bk_render_opts o = opts_bare(kv);
    bk_snapshot *s = snap_middle(-2e-3);
    frame f = render_one(&o, s, 0.0);
    int mid = (int)lround(col_of(0.5 * L_M)), side = (int)lround(col_of(L_M / 6.0));
    assert_rgb(px(&f, mid, 138), 59, 76, 192, 1, "compressed segment");
    assert_rgb(px(&f, mid, 139), 59, 76, 192, 1, "compressed segment");
    assert_rgb(px(&f, side, 138), 221, 221, 221, 1, "unloaded segment");
    free(f.rgb);
    bk_snapshot_free(s);

    s = snap_middle(+2e-3);
    f = render_one(&o, s, 0.0);
    assert_rgb(px(&f, mid, 139), 180, 4, 38, 1, "stretched segment");
    free(f.rgb);
    bk_snapshot_free(s);
    (void)T_middle;

    static const char *const kvlog[] = { "ribbon_width", "9", "force_map", "log",
                                         "force_decades", "4", NULL };
    bk_render_opts ol = opts_bare(kvlog);
    s = snap_middle(-2e-5);   /* 2 mN x 10^-2: half of the 4 decades */
    f = render_one(&ol, s, 2e-3);   /* the run's maximum, passed by the caller */
    assert_rgb(px(&f, mid, 139), 141, 176, 254, 2, "log scale, half the decades");
    free(f.rgb);
    bk_snapshot_free(s);
}

/* ---- overlay ------------------------------------------------------------ */

Test(render, markers_at_the_inflection_points_of_a_sine)
{
    skip_without_gl();
    static const char *const kv[] = { "overlay", "true", "marker_colour", "#ff00ff",
                                      "marker_radius", "4", NULL };
    bk_render_opts o = opts_bare(kv);
    bk_snapshot *s = snap_shape(301, 0.0, sine_3half, -1e-3);
    /* y = A sin(3 pi x/L): y'' = 0 inside at x = L/3 and 2L/3. */
    s->has_kappa = 1;
    s->n_inflect = 2;
    s->inflect_m[0] = L_M / 3.0, s->inflect_m[1] = 0.0;
    s->inflect_m[2] = 2.0 * L_M / 3.0, s->inflect_m[3] = 0.0;
    s->kappaL = 3.0 * PI, s->kappaL_se = 0.0;
    frame f = render_one(&o, s, 1e-3);
    for (int j = 1; j <= 2; j++) {
        double c = col_of(j * L_M / 3.0), r = row_of(0.0);
        double sw = 0.0, sx = 0.0, sy = 0.0;
        for (int row = (int)r - 12; row <= (int)r + 12; row++)
            for (int col = (int)c - 12; col <= (int)c + 12; col++) {
                const uint8_t *p = px(&f, col, row);
                /* magenta fill: red and blue high, green low */
                double w = (p[0] > 200 && p[2] > 200 && p[1] < 60) ? 1.0 : 0.0;
                sw += w, sx += w * col, sy += w * row;
            }
        cr_assert_gt(sw, 10.0, "no marker at inflection point %d", j);
        cr_expect_leq(fabs(sx / sw - c), 0.5, "marker %d column %.2f vs %.2f", j, sx / sw, c);
        cr_expect_leq(fabs(sy / sw - r), 0.5, "marker %d row %.2f vs %.2f", j, sy / sw, r);
    }
    /* At a crest (x = L/6) there is ribbon but no marker. */
    const uint8_t *crest = px(&f, (int)lround(col_of(L_M / 6.0)), (int)lround(row_of(0.012)));
    cr_expect(!(crest[0] > 200 && crest[2] > 200 && crest[1] < 60), "marker colour at a crest");
    free(f.rgb);
    bk_snapshot_free(s);
}

/* ---- scale bars --------------------------------------------------------- */

/* Ink per pixel from a black-on-white frame. */
static double ink(const frame *f, int col, int row)
{
    return (255.0 - px(f, col, row)[0]) / 255.0;
}

static void check_scalebars(const char *zoom, const char *exag, double z, double e)
{
    static const char *kv[] = { "scalebars", "true", "ink", "#000000", "zoom", NULL,
                                "exaggeration", NULL, NULL };
    kv[5] = zoom;
    kv[7] = exag;
    bk_render_opts o = opts_bare(kv);
    bk_snapshot *s = snap_shape(51, 0.0, NULL, 0.0);
    frame f = render_one(&o, s, 1.0);
    /* Horizontal bar: the row, below the filament's axis, with the longest
     * run of fully inked pixels; its length is the run plus the partial
     * coverage of the pixels at either end. */
    int bar_row = -1, best_run = 0, best_a = 0;
    for (int row = (int)(0.6 * f.h); row < f.h; row++)
        for (int col = 0, run = 0; col < f.w / 2; col++) {
            run = ink(&f, col, row) > 0.999 ? run + 1 : 0;
            if (run > best_run)
                best_run = run, bar_row = row, best_a = col - run + 1;
        }
    cr_assert_gt(best_run, 10, "no horizontal scale bar");
    double len_x = best_run + ink(&f, best_a - 1, bar_row) + ink(&f, best_a + best_run, bar_row);
    double want_x = z * 3.0 / CM_PER_PX;
    cr_expect_float_eq(len_x, want_x, 0.02, "3 cm bar: %.3f px, want %.3f", len_x, want_x);
    /* the bar's top row */
    int top = bar_row;
    while (ink(&f, best_a + best_run / 2, top - 1) > 0.999)
        top--;
    /* Vertical bar: the longest column run ending on the horizontal bar,
     * left of the fixed clamp; minus the horizontal bar's thickness. */
    double vbest = 0.0;
    for (int col = 0; col < (int)(40.0 * z); col++) {
        if (ink(&f, col, top) < 0.999)
            continue;
        int row = top;
        while (row > 0 && ink(&f, col, row - 1) > 0.999)
            row--;
        double len = (top - row) + ink(&f, col, row - 1);
        vbest = fmax(vbest, len);
    }
    double want_y = z * e * 1.0 / CM_PER_PX;
    cr_log_info("zoom %g exaggeration %g: bars %.4f px (want %.4f), %.4f px (want %.4f)", z, e,
                len_x, want_x, vbest, want_y);
    cr_expect_float_eq(vbest, want_y, 0.02, "1 cm bar: %.3f px, want %.3f", vbest, want_y);
    free(f.rgb);
    bk_snapshot_free(s);
}

Test(render, scale_bars_as_long_as_the_pixels_per_cm_say)
{
    skip_without_gl();
    check_scalebars("1", "1", 1.0, 1.0);
    check_scalebars("2", "1", 2.0, 1.0);
    check_scalebars("1", "3", 1.0, 3.0);
}

/* ---- text, font, context ------------------------------------------------ */

Test(render, font_missing_names_path_and_package)
{
    bk_err e = {0};
    bk_font *f = bk_font_alloc("/nonexistent/fonts/DejaVuSans.ttf", 12.0, &e);
    cr_assert_null(f);
    cr_expect_not_null(strstr(e.msg, "/nonexistent/fonts/DejaVuSans.ttf"), "%s", e.msg);
    cr_expect_not_null(strstr(e.msg, "fonts-dejavu-core"), "%s", e.msg);
}

Test(render, font_has_the_special_characters)
{
    bk_err e = {0};
    bk_font *f = bk_font_alloc(BK_FONT_DEFAULT_PATH, 12.0, &e);
    if (!f)
        cr_skip_test("%s", e.msg);
    static const uint32_t need[] = { 'A', 'z', '0', 0x03BA, 0x00B1, 0x00B5, 0x2212, 0x00D7 };
    for (size_t i = 0; i < sizeof need / sizeof need[0]; i++) {
        const bk_glyph *g = bk_font_glyph(f, need[i]);
        cr_expect_eq(g->code, need[i], "U+%04X falls back to '?'", (unsigned)need[i]);
        cr_expect_gt(g->w * g->h, 0, "U+%04X has no pixels", (unsigned)need[i]);
    }
    const char *s = "\xce\xba\xc2\xb1\xe2\x88\x92";
    cr_expect_eq(bk_utf8_next(&s), 0x03BAu);
    cr_expect_eq(bk_utf8_next(&s), 0x00B1u);
    cr_expect_eq(bk_utf8_next(&s), 0x2212u);
    cr_expect_eq(bk_utf8_next(&s), 0u);
    bk_font_free(f);
}

Test(render, text_inside_its_box)
{
    skip_without_gl();
    bk_err e = {0};
    int W = 200, H = 60;
    bk_gl *g = bk_gl_alloc(&bk_gl_backend_osmesa, W, H, 0, &e);
    cr_assert_not_null(g, "%s", e.msg);
    bk_draw *d = bk_draw_alloc(W, H, &e);
    cr_assert_not_null(d, "%s", e.msg);
    bk_font *font = bk_font_alloc(BK_FONT_DEFAULT_PATH, 14.0, &e);
    cr_assert_not_null(font, "%s", e.msg);
    cr_assert_eq(bk_draw_font_set(d, font, &e), 0, "%s", e.msg);
    const char *text = "\xce\xba" "L = 12.6 \xc2\xb1 1.3";
    bk_gl_bind(g);
    bk_draw_clear(d, (bk_rgba){ 1, 1, 1, 1 });
    double w = bk_draw_text(d, 20.0f, 35.0f, BK_ALIGN_LEFT, (bk_rgba){ 0, 0, 0, 1 }, text);
    cr_assert_eq(bk_draw_flush(d, &e), 0, "%s", e.msg);
    uint8_t *rgb = malloc((size_t)3 * W * H);
    cr_assert_eq(bk_gl_read_rgb(g, rgb, &e), 0, "%s", e.msg);
    double x0 = 20.0 - 2.0, x1 = 20.0 + w + 2.0;
    double y0 = 35.0 - bk_font_ascent_px(font) - 1.0, y1 = 35.0 + bk_font_descent_px(font) + 1.0;
    long inside = 0, outside = 0;
    for (int row = 0; row < H; row++)
        for (int col = 0; col < W; col++) {
            int inked = rgb[3 * (row * W + col)] < 250;
            int in_box = col >= x0 && col <= x1 && row >= y0 && row <= y1;
            inside += inked && in_box;
            outside += inked && !in_box;
        }
    cr_expect_gt(w, 60.0, "advance width %.1f px too small for %zu bytes", w, strlen(text));
    cr_expect_gt(inside, 80, "only %ld inked pixels inside the text box", inside);
    cr_expect_eq(outside, 0, "%ld inked pixels outside the text box", outside);
    free(rgb);
    bk_font_free(font);
    bk_draw_free(d);
    bk_gl_free(g);
}

/* Row 0 of the readback is the top of the frame, with and without MSAA;
 * a rectangle on whole pixels covers exactly its pixels. */
static void check_readback(int samples)
{
    bk_err e = {0};
    int W = 37, H = 23;   /* odd sizes: RGB rows of 111 bytes need GL_PACK_ALIGNMENT 1 */
    bk_gl *g = bk_gl_alloc(&bk_gl_backend_osmesa, W, H, samples, &e);
    cr_assert_not_null(g, "%s", e.msg);
    bk_draw *d = bk_draw_alloc(W, H, &e);
    cr_assert_not_null(d, "%s", e.msg);
    bk_gl_bind(g);
    bk_draw_clear(d, (bk_rgba){ 1, 1, 1, 1 });
    bk_draw_rect(d, -0.5f, -0.5f, 9.5f, 4.5f, (bk_rgba){ 1, 0, 0, 1 });   /* cols 0..9, rows 0..4 */
    cr_assert_eq(bk_draw_flush(d, &e), 0, "%s", e.msg);
    uint8_t *rgb = malloc((size_t)3 * W * H);
    cr_assert_eq(bk_gl_read_rgb(g, rgb, &e), 0, "%s", e.msg);
    for (int row = 0; row < H; row++)
        for (int col = 0; col < W; col++) {
            const uint8_t *p = rgb + 3 * (row * W + col);
            int red = col <= 9 && row <= 4;
            cr_expect(red ? (p[0] == 255 && p[1] == 0 && p[2] == 0)
                          : (p[0] == 255 && p[1] == 255 && p[2] == 255),
                      "samples %d pixel (%d,%d) = (%d,%d,%d)", samples, col, row, p[0], p[1], p[2]);
        }
    free(rgb);
    bk_draw_free(d);
    bk_gl_free(g);
}

/* A quad a pixel, each its own colour: 4096 of them in one frame (the
 * batch and the vertex buffer grow to hold them), split into two commands
 * by a disc drawn off the frame between them, then a frame of a few again.
 * Every pixel must be its own quad's: a command that started at the wrong
 * vertex, or quads left out of the upload, show in the colours. */
static bk_rgba pixel_colour(int col, int row, int k)
{
    return (bk_rgba){ (float)(4 * col) / 255.0f, (float)(4 * row) / 255.0f, (float)(100 * k) / 255.0f, 1.0f };
}

Test(render, every_quad_of_a_growing_batch_in_its_place)
{
    skip_without_gl();
    bk_err e = {0};
    enum { W = 64, H = 64 };
    bk_gl *g = bk_gl_alloc(&bk_gl_backend_osmesa, W, H, 0, &e);
    cr_assert_not_null(g, "%s", e.msg);
    bk_draw *d = bk_draw_alloc(W, H, &e);
    cr_assert_not_null(d, "%s", e.msg);
    uint8_t *rgb = malloc((size_t)3 * W * H);
    for (int k = 0; k < 3; k++) {
        int rows = k == 1 ? H : 2;   /* 128, 4096, 128 quads */
        bk_gl_bind(g);
        bk_draw_clear(d, (bk_rgba){ 1, 1, 1, 1 });
        for (int row = 0; row < rows; row++) {
            if (row == rows / 2)
                bk_draw_disc(d, -50.0f, -50.0f, 3.0f, 1.0f, (bk_rgba){ 0, 0, 0, 1 }, (bk_rgba){ 0, 0, 0, 1 });
            for (int col = 0; col < W; col++)
                bk_draw_rect(d, col - 0.5f, row - 0.5f, col + 0.5f, row + 0.5f, pixel_colour(col, row, k));
        }
        cr_assert_eq(bk_draw_flush(d, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_gl_read_rgb(g, rgb, &e), 0, "%s", e.msg);
        long wrong = 0;
        for (int row = 0; row < H; row++)
            for (int col = 0; col < W; col++) {
                const uint8_t *p = rgb + 3 * (row * W + col);
                bk_rgba c = row < rows ? pixel_colour(col, row, k) : (bk_rgba){ 1, 1, 1, 1 };
                wrong += p[0] != (uint8_t)(c.r * 255.0f + 0.5f) || p[1] != (uint8_t)(c.g * 255.0f + 0.5f) ||
                         p[2] != (uint8_t)(c.b * 255.0f + 0.5f);
            }
        cr_expect_eq(wrong, 0, "frame %d: %ld of %d pixels not their quad's colour", k, wrong, W * H);
    }
    free(rgb);
    bk_draw_free(d);
    bk_gl_free(g);
}

/* ---- one batch's lines and discs in another's commands ----------------- */

enum { AB_W = 96, AB_H = 64, AB_CLIP = 41 };

/* The rest of a frame: a line, a disc and a line, in the top rows. */
static void absorb_rest(bk_draw *d)
{
    bk_draw_line(d, 5.0f, 6.0f, 90.0f, 20.0f, 3.0f, (bk_rgba){ 0.8f, 0.1f, 0.1f, 1 }, 0);
    bk_draw_disc(d, 30.0f, 14.0f, 6.0f, 1.5f, (bk_rgba){ 0.2f, 0.6f, 0.9f, 0.8f }, (bk_rgba){ 0, 0, 0, 1 });
    bk_draw_line(d, 10.0f, 24.0f, 85.0f, 4.0f, 2.0f, (bk_rgba){ 0.1f, 0.5f, 0.1f, 0.7f }, 1);
}

/* Overlapping lines (some vertical, some ending on the clip column's left
 * edge), then discs, across the clip column in the bottom rows; with
 * extra, a rectangle and a line after them, which no command of the rest
 * can take in order. */
static void absorb_parts(bk_draw *d, int extra)
{
    uint32_t x = 12345u;
#define RND() ((x = x * 1664525u + 1013904223u) >> 8) / 16777216.0f
    for (int k = 0; k < 40; k++) {
        float ax = 20.0f + 45.0f * RND(), ay = 34.0f + 28.0f * RND();
        float bx = k % 7 == 0 ? ax : k % 5 == 0 ? AB_CLIP - 0.5f : 20.0f + 45.0f * RND(), by = 34.0f + 28.0f * RND();
        bk_rgba c = { RND(), RND(), RND(), 0.5f + 0.5f * RND() };
        bk_draw_line(d, ax, ay, bx, by, 0.8f + 3.0f * RND(), c, k % 3 == 0);
    }
    for (int k = 0; k < 12; k++) {
        float cx = AB_CLIP - 6.0f + 12.0f * RND(), cy = 36.0f + 24.0f * RND();
        bk_rgba c = { RND(), RND(), RND(), 0.6f };
        bk_draw_disc(d, cx, cy, 1.0f + 4.0f * RND(), k % 2 ? 1.0f : 0.0f, c, (bk_rgba){ 0, 0, 0, 1 });
    }
#undef RND
    if (extra) {
        bk_draw_rect(d, 35.2f, 40.3f, 52.7f, 47.9f, (bk_rgba){ 0.9f, 0.8f, 0.1f, 0.5f });
        bk_draw_line(d, 30.0f, 58.0f, 60.0f, 38.0f, 2.5f, (bk_rgba){ 0.3f, 0.0f, 0.5f, 0.9f }, 0);
    }
}

/* The truth is GL's scissor: the parts drawn after the rest with only the
 * columns x >= AB_CLIP open. Absorbed, they must give the same bytes, and
 * the parts must reach left of the clip column (else nothing is tested). */
static void check_absorb(int extra)
{
    bk_err e = {0};
    bk_gl *g = bk_gl_alloc(&bk_gl_backend_osmesa, AB_W, AB_H, 0, &e);
    cr_assert_not_null(g, "%s", e.msg);
    bk_draw *d = bk_draw_alloc(AB_W, AB_H, &e), *t = bk_draw_alloc(AB_W, AB_H, &e);
    cr_assert(d && t, "%s", e.msg);
    size_t n = (size_t)3 * AB_W * AB_H;
    uint8_t *truth = malloc(n), *got = malloc(n), *whole = malloc(n);
    bk_rgba white = { 1, 1, 1, 1 };
    for (int pass = 0; pass < 3; pass++) {   /* the truth, the parts unclipped, absorbed */
        bk_gl_bind(g);
        bk_draw_clear(d, white);
        absorb_rest(d);
        bk_draw_begin(t);
        absorb_parts(t, extra);
        if (pass == 2) {
            cr_assert_eq(bk_draw_absorb(d, t, (float)AB_CLIP), 0);
            cr_expect_eq(bk_draw_pending(t), extra, "what is left of the parts: %d, expected %d",
                         bk_draw_pending(t), extra);
        }
        cr_assert_eq(bk_draw_flush(d, &e), 0, "%s", e.msg);
        if (pass != 1)
            bk_gl_scissor(g, AB_CLIP, 0, AB_W, AB_H);
        cr_assert_eq(bk_draw_flush(t, &e), 0, "%s", e.msg);
        bk_gl_scissor_off(g);
        cr_assert_eq(bk_gl_read_rgb(g, pass == 0 ? truth : pass == 1 ? whole : got, &e), 0, "%s", e.msg);
    }
    long left = 0, right = 0, differ = 0;
    for (int row = 30; row < AB_H; row++)
        for (int col = 0; col < AB_W; col++) {
            const uint8_t *p = truth + 3 * (row * AB_W + col), *q = whole + 3 * (row * AB_W + col);
            int ink = p[0] != 255 || p[1] != 255 || p[2] != 255, ink_whole = q[0] != 255 || q[1] != 255 || q[2] != 255;
            right += col >= AB_CLIP && ink;
            left += col < AB_CLIP && ink_whole;
            cr_expect(!(col < AB_CLIP && ink), "the truth has ink left of the clip at %d,%d", col, row);
        }
    for (size_t i = 0; i < n; i++)
        differ += truth[i] != got[i];
    cr_expect_gt(left, 100, "the parts reach %ld px left of the clip column", left);
    cr_expect_gt(right, 300, "the parts leave %ld px right of it", right);
    cr_expect_eq(differ, 0, "absorbed: %ld of %zu bytes differ from the scissor's", differ, n);
    free(truth);
    free(got);
    free(whole);
    bk_draw_free(t);
    bk_draw_free(d);
    bk_gl_free(g);
}

Test(render, lines_and_discs_absorbed_give_the_scissors_pixels)
{
    skip_without_gl();
    check_absorb(0);
    check_absorb(1);
}

Test(render, readback_top_down_with_and_without_msaa)
{
    skip_without_gl();
    check_readback(0);
    check_readback(4);
}

Test(render, same_snapshot_same_bytes)
{
    skip_without_gl();
    bk_render_opts o;
    bk_err e = {0};
    cr_assert_eq(bk_render_opts_defaults(&o, &e), 0, "%s", e.msg);
    bk_sr_opt_set(&o, "brackets", "true");
    bk_snapshot *s = snap_shape(151, 0.01, sine_3half, -1e-4);
    s->has_kappa = 1, s->n_inflect = 2;
    s->inflect_m[0] = L_M / 3.0, s->inflect_m[2] = 2.0 * L_M / 3.0;
    s->kappaL = 9.4, s->kappaL_se = 0.2, s->t_s = 10.0;
    frame a = render_one(&o, s, 2e-4), b = render_one(&o, s, 2e-4);
    cr_expect_eq(memcmp(a.rgb, b.rgb, (size_t)3 * a.w * a.h), 0, "two renders differ");
    free(a.rgb);
    free(b.rgb);
    bk_snapshot_free(s);
}

Test(render, bad_options_are_reported)
{
    bk_render_opts o = opts_bare(NULL);
    bk_err e = {0};
    snprintf(o.background, sizeof o.background, "blue");
    cr_expect_null(bk_render_alloc(&o, NULL, &e));
    cr_expect_not_null(strstr(e.msg, "render.background"), "%s", e.msg);
}

/* ---- over a camera frame ------------------------------------------------ */

static int camera_file(char *buf, size_t len, const char *name)
{
    const char *dir = support_camera_data();
    if (!dir)
        return -1;
    snprintf(buf, len, "%s/%s", dir, name);
    FILE *f = fopen(buf, "r");
    if (!f)
        return -1;
    fclose(f);
    return 0;
}

/* The shared frame c_wave_n5_A120: its curve (cm, y up) drawn with the
 * default geometry lands on the rows of its truth file, and the camera
 * image behind it keeps its pixels: the two lay over pixel for pixel. */
Test(render, over_a_camera_frame_pixel_for_pixel)
{
    skip_without_gl();
    char curve_path[512], truth_path[512], png_path[512];
    if (camera_file(curve_path, sizeof curve_path, "c_wave_n5_A120_curve.csv") ||
        camera_file(truth_path, sizeof truth_path, "c_wave_n5_A120_truth.csv") ||
        camera_file(png_path, sizeof png_path, "c_wave_n5_A120.png"))
        cr_skip_test("camera-frames data not found (set BUCKLE_CAMERA_DATA)");
    /* the curve as a snapshot: x along the clamp axis, end to end 29 cm */
    FILE *f = fopen(curve_path, "r");
    char line[128];
    cr_assert_not_null(fgets(line, sizeof line, f));
    double xy[2 * 1024];
    size_t n = 0;
    while (n < 1024 && fscanf(f, "%lf,%lf", &xy[2 * n], &xy[2 * n + 1]) == 2)
        n++;
    fclose(f);
    cr_assert_gt(n, 100);
    bk_snapshot *s = bk_snapshot_alloc(n);
    for (size_t i = 0; i < n; i++) {
        s->r_m[2 * i] = xy[2 * i] / 100.0;
        s->r_m[2 * i + 1] = xy[2 * i + 1] / 100.0;
    }
    for (size_t k = 0; k + 1 < n; k++)
        s->tension_N[k] = -1.0;
    s->disp_m = L_M - s->r_m[2 * (n - 1)];   /* the moving clamp at 29 cm: no displacement */

    static const char *const kv[] = { "ribbon_width", "3", "ribbon_outline", "0", NULL };
    bk_render_opts o = opts_bare(kv);
    frame fr = render_one(&o, s, 1.0);
    f = fopen(truth_path, "r");
    cr_assert_not_null(fgets(line, sizeof line, f));
    int col, vis, checked = 0;
    double row, slope, worst = 0.0;
    while (fscanf(f, "%d,%lf,%lf,%d", &col, &row, &slope, &vis) == 4) {
        if (!vis || col < 75 || col > 510 || fabs(slope) > 1.0)
            continue;
        double sw = 0.0, swr = 0.0;
        for (int r = 0; r < fr.h; r++) {
            double ink = 255.0 - px(&fr, col, r)[0];
            sw += ink, swr += ink * r;
        }
        worst = fmax(worst, fabs(swr / sw - row));
        checked++;
    }
    fclose(f);
    cr_log_info("camera truth rows: worst %.3f px over %d columns", worst, checked);
    cr_expect_gt(checked, 300);
    cr_expect_leq(worst, 0.5, "ribbon off the camera truth by %.3f px", worst);
    free(fr.rgb);

    /* the camera frame as background: untouched away from the drawing */
    bk_image cam;
    bk_err e = {0};
    cr_assert_eq(bk_png_read(png_path, 1, &cam, &e), 0, "%s", e.msg);
    bk_render *r = bk_render_alloc(&o, NULL, &e);
    cr_assert_not_null(r, "%s", e.msg);
    cr_assert_eq(bk_render_background_set(r, cam.rgb, cam.width, cam.height, &e), 0, "%s", e.msg);
    frame bg = { bk_render_width(r), bk_render_height(r), malloc((size_t)3 * 586 * 278) };
    cr_assert_eq(bk_render_frame(r, s, 1.0, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_render_read_rgb(r, bg.rgb, &e), 0, "%s", e.msg);
    int differ = 0;
    for (int y = 0; y < 40; y++)        /* top band: far from the filament */
        for (int x = 0; x < 586; x++)
            for (int k = 0; k < 3; k++)
                differ += abs(px(&bg, x, y)[k] - cam.rgb[3 * (y * 586 + x) + k]) > 1;
    cr_expect_eq(differ, 0, "%d background values changed", differ);
    free(bg.rgb);
    bk_render_free(r);
    bk_image_free(&cam);
    bk_snapshot_free(s);
}
