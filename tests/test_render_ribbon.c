/* The ribbon (render/draw.c bk_draw_ribbon, render/ribbon.c, shaders/seg.frag.glsl) against
 * an independent truth: a CPU reference in double precision that, for
 * every pixel, finds the nearest of all the polyline's segments by brute
 * force (ties to the lower index), evaluates the documented coverage and
 * colour formula of that one segment (coverage hw - d + 0.5 clamped to
 * [0,1], colour interpolated along the segment, the outline inside the
 * edge) and blends it once over the background. The GL ribbon decides the
 * nearest segment per fragment from per-segment neighbour lists, in float,
 * and each segment's quad is cut short at the joins, so a pixel that no
 * quad keeps, or that two segments colour, shows. The polylines are the
 * hard cases: a bend tighter than the half width, segments much shorter
 * than the width (and one of length zero), a loop that crosses itself,
 * turns on either side of the 60 degrees up to which the quads are cut,
 * random walks, outlines, translucent colours (a pixel coloured twice
 * would be darker), and a ribbon of one point. The reference blends as an
 * 8-bit target does; the two-pass ribbon this one replaced (depth and
 * stencil) met the same bound, to the same pixels. The ribbon's geometry
 * alone (its quads and lists) is checked on the CPU at the end. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render/draw.h"
#include "render/gl.h"
#include "render/ribbon.h"
#include "support_render.h"

enum { W = 192, H = 128 };
static const double PI = 3.14159265358979323846;
static const bk_rgba BG = { 242.0f / 255.0f, 230.0f / 255.0f, 204.0f / 255.0f, 1.0f };   /* whole grey levels */
static const bk_rgba OUTLINE = { 0.15f, 0.1f, 0.2f, 1.0f };

typedef struct ribbon {
    size_t n;
    float xy[2 * 400];
    bk_rgba col[400];
    float width_px, outline_px;
} ribbon;

static void colour_along(ribbon *r, float alpha)
{
    for (size_t i = 0; i < r->n; i++) {
        double h = 0.23 * (double)i;
        r->col[i] = (bk_rgba){ (float)(0.5 + 0.45 * cos(h)), (float)(0.5 + 0.45 * cos(h + 2.1)),
                               (float)(0.5 + 0.45 * cos(h + 4.2)), alpha };
    }
}

static void point_add(ribbon *r, double x, double y)
{
    cr_assert_lt(r->n, sizeof r->col / sizeof r->col[0]);
    r->xy[2 * r->n] = (float)x;
    r->xy[2 * r->n + 1] = (float)y;
    r->n++;
}

/* A hairpin, then a circle of radius 2.4 px in 1.1 px steps (the bend is
 * tighter than the half width, so segments far apart along the polyline
 * compete), a repeated point, and a zigzag of 1.5 px segments. */
static ribbon ribbon_tight(float width_px, float outline_px, float alpha)
{
    ribbon r = { .width_px = width_px, .outline_px = outline_px };
    for (int i = 0; i <= 6; i++)
        point_add(&r, 20.3 + 9.0 * i, 30.2 + 0.4 * i);
    for (int i = 0; i <= 6; i++)   /* back, 3 px below: a 180 degree turn */
        point_add(&r, 74.3 - 9.0 * i, 33.6 + 0.3 * i);
    for (int i = 0; i <= 14; i++) {
        double a = 2.0 * PI * i / 14.0;
        point_add(&r, 30.0 + 2.4 * cos(a), 70.0 + 2.4 * sin(a) + 0.1 * i);
    }
    point_add(&r, r.xy[2 * r.n - 2], r.xy[2 * r.n - 1]);   /* a segment of length zero */
    for (int i = 0; i <= 40; i++)
        point_add(&r, 34.0 + 1.4 * i, 80.0 + ((i & 1) ? 0.7 : -0.7) + 0.05 * i);
    colour_along(&r, alpha);
    return r;
}

/* A figure eight that crosses itself, in 2.2 px segments, and ends near
 * its start. */
static ribbon ribbon_loop(float width_px, float outline_px, float alpha)
{
    ribbon r = { .width_px = width_px, .outline_px = outline_px };
    for (int i = 0; i <= 180; i++) {
        double t = 1.95 * PI * i / 180.0;
        point_add(&r, 120.0 + 55.0 * sin(t), 64.0 + 40.0 * sin(2.0 * t) + 3.0 * cos(3.0 * t));
    }
    colour_along(&r, alpha);
    return r;
}

/* Turns that grow from 5 to 75 degrees, left and right in turn, on
 * segments of 2.6 to 4.4 px: the quads are cut at the joins up to 60
 * degrees where the next segment is long enough, and kept whole beyond. */
static ribbon ribbon_turns(float width_px, float outline_px, float alpha)
{
    ribbon r = { .width_px = width_px, .outline_px = outline_px };
    double x = 12.0, y = 64.0, heading = 0.0;
    for (int i = 0; i <= 60; i++) {
        point_add(&r, x, y);
        double turn = (5.0 + 70.0 * i / 60.0) * PI / 180.0, len = 2.6 + 1.8 * ((i * 7) % 5) / 4.0;
        heading += (i / 3) % 2 ? -turn : turn;
        x += len * cos(heading), y += len * sin(heading);
        if (x > W - 12 || x < 12 || y > H - 12 || y < 12)
            heading += PI / 2.0;
    }
    colour_along(&r, alpha);
    return r;
}

/* Random walks (a fixed linear congruential sequence): turns up to 80
 * degrees either way, segments of 0.3 to 6 px, widths of 2 to 10 px. */
static unsigned long lcg = 12345;

static double uniform(void)
{
    lcg = lcg * 6364136223846793005ul + 1442695040888963407ul;
    return (double)(lcg >> 11) / 9007199254740992.0;
}

static ribbon ribbon_walk(void)
{
    ribbon r = { .width_px = (float)(2.0 + 8.0 * uniform()) };
    r.outline_px = uniform() < 0.5 ? 0.0f : (float)(0.3 * r.width_px * uniform());
    double x = 30.0 + 130.0 * uniform(), y = 30.0 + 70.0 * uniform(), heading = 2.0 * PI * uniform();
    for (int i = 0; i <= 50; i++) {
        point_add(&r, x, y);
        double len = 0.3 + 5.7 * uniform();
        heading += (uniform() - 0.5) * 160.0 * PI / 180.0;
        x += len * cos(heading), y += len * sin(heading);
        if (x > W - 15 || x < 15 || y > H - 15 || y < 15)
            heading += PI;
    }
    colour_along(&r, uniform() < 0.5 ? 1.0f : 0.6f);
    return r;
}

/* ---- the reference ------------------------------------------------------ */

/* The distance from q to segment a-b and where along it the nearest point
 * lies (t in [0,1]); seg_dist: to segment i of the ribbon. */
static double pt_seg(const double q[2], double ax, double ay, double bx, double by, double *t)
{
    double ux = bx - ax, uy = by - ay, len2 = ux * ux + uy * uy;
    double s = len2 > 0.0 ? ((q[0] - ax) * ux + (q[1] - ay) * uy) / len2 : 0.0;
    s = s < 0.0 ? 0.0 : s > 1.0 ? 1.0 : s;
    double px = s <= 0.0 ? ax : s >= 1.0 ? bx : ax + s * ux;   /* the end points exactly */
    double py = s <= 0.0 ? ay : s >= 1.0 ? by : ay + s * uy;
    *t = s;
    return hypot(q[0] - px, q[1] - py);
}

static double seg_dist(const ribbon *r, size_t i, const double q[2], double *t)
{
    size_t j = r->n > 1 ? i + 1 : i;
    return pt_seg(q, r->xy[2 * i], r->xy[2 * i + 1], r->xy[2 * j], r->xy[2 * j + 1], t);
}

static double clamp01(double v)
{
    return v < 0.0 ? 0.0 : v > 1.0 ? 1.0 : v;
}

/* v to the nearest of the 256 levels of an 8-bit channel. */
static double q8(double v)
{
    return (double)lround(255.0 * v) / 255.0;
}

/* Segment i's colour (straight alpha) and coverage at q, blended over
 * rgb[] as an 8-bit target does: the fragment's colour and alpha in 8
 * bits, each of the two products rounded to 8 bits, then added. */
static void seg_over(const ribbon *r, size_t i, const double q[2], double rgb[3])
{
    size_t j = r->n > 1 ? i + 1 : i;
    double t, hw = 0.5 * r->width_px, d = seg_dist(r, i, q, &t);
    double cov = clamp01(hw - d + 0.5);
    const bk_rgba *ca = &r->col[i], *cb = &r->col[j];
    double c[4] = { ca->r + t * (cb->r - ca->r), ca->g + t * (cb->g - ca->g), ca->b + t * (cb->b - ca->b),
                    ca->a + t * (cb->a - ca->a) };
    if (r->outline_px > 0.0f) {
        double inner = clamp01(hw - r->outline_px - d + 0.5);
        const float o[3] = { OUTLINE.r, OUTLINE.g, OUTLINE.b };
        for (int k = 0; k < 3; k++)
            c[k] = o[k] + inner * (c[k] - o[k]);
    }
    double a = q8(c[3] * cov);
    for (int k = 0; k < 3; k++)
        rgb[k] = q8(q8(c[k]) * a) + q8(q8(rgb[k]) * (1.0 - a));
}

/* once = 1: the nearest segment alone (the ribbon's meaning); 0: every
 * segment within reach in turn (what a ribbon drawn as plain capsules
 * would give), to show that the comparison sees the difference. */
static void reference(const ribbon *r, int once, uint8_t *rgb)
{
    double hw = 0.5 * r->width_px;
    size_t nseg = r->n > 1 ? r->n - 1 : 1;
    for (int row = 0; row < H; row++)
        for (int col = 0; col < W; col++) {
            double q[2] = { col, row }, c[3] = { BG.r, BG.g, BG.b }, best = INFINITY, t;
            size_t win = nseg;
            for (size_t i = 0; i < nseg; i++) {
                double d = seg_dist(r, i, q, &t);
                if (d < hw + 0.5 && !once)
                    seg_over(r, i, q, c);
                if (d < hw + 0.5 && d < best)
                    best = d, win = i;
            }
            if (once && win < nseg)
                seg_over(r, win, q, c);
            for (int k = 0; k < 3; k++)
                rgb[3 * (row * W + col) + k] = (uint8_t)lround(255.0 * c[k]);
        }
}

/* ---- GL against the reference -------------------------------------------- */

typedef struct tally {
    long differ;     /* pixels with any channel off */
    int max_diff;    /* largest channel difference, grey levels */
    long inked;      /* pixels the reference changes from the background */
} tally;

static tally compare(const uint8_t *a, const uint8_t *b)
{
    tally t = { 0, 0, 0 };
    uint8_t bg[3] = { (uint8_t)lround(255.0 * BG.r), (uint8_t)lround(255.0 * BG.g),
                      (uint8_t)lround(255.0 * BG.b) };
    for (long p = 0; p < (long)W * H; p++) {
        int m = 0;
        for (int k = 0; k < 3; k++) {
            int dk = abs((int)a[3 * p + k] - (int)b[3 * p + k]);
            m = dk > m ? dk : m;
        }
        t.differ += m > 0;
        t.max_diff = m > t.max_diff ? m : t.max_diff;
        t.inked += memcmp(b + 3 * p, bg, 3) != 0;
    }
    return t;
}

static void render(const bk_gl_backend *be, const ribbon *r, uint8_t *rgb)
{
    bk_err e = {0};
    bk_gl *g = bk_gl_alloc(be, W, H, 0, &e);
    cr_assert_not_null(g, "%s", e.msg);
    bk_draw *d = bk_draw_alloc(W, H, &e);
    cr_assert_not_null(d, "%s", e.msg);
    bk_gl_bind(g);
    bk_draw_clear(d, BG);
    bk_draw_ribbon(d, r->xy, r->col, r->n, r->width_px, r->outline_px, OUTLINE);
    cr_assert_eq(bk_draw_flush(d, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_gl_read_rgb(g, rgb, &e), 0, "%s", e.msg);
    bk_draw_free(d);
    bk_gl_free(g);
}

/* The bound asserted: at most one grey level, on at most 1 in 1000 of the
 * frame's pixels. Measured on llvmpipe (OSMesa and EGL alike): at most 1
 * pixel of a frame's 24576 differs, by one level. */
enum { MAX_DIFF = 1, MAX_DIFFER_PER_MILLE = 1 };

static void check(const char *name, const ribbon *r, long min_inked)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    uint8_t *gl = malloc((size_t)3 * W * H), *ref = malloc((size_t)3 * W * H);
    cr_assert(gl && ref);
    render(&bk_gl_backend_osmesa, r, gl);
    reference(r, 1, ref);
    tally t = compare(gl, ref);
    cr_log_info("%s: %ld of %d pixels differ from the reference, by at most %d; %ld inked", name,
                t.differ, W * H, t.max_diff, t.inked);
    cr_expect_geq(t.inked, min_inked, "%s: the reference inks only %ld pixels", name, t.inked);
    cr_expect_leq(t.max_diff, MAX_DIFF, "%s: a pixel is %d grey levels off", name, t.max_diff);
    cr_expect_leq(t.differ * 1000, (long)MAX_DIFFER_PER_MILLE * W * H, "%s: %ld pixels differ", name,
                  t.differ);
    free(gl);
    free(ref);
}

Test(render_ribbon, tight_bends_and_short_segments)
{
    ribbon r = ribbon_tight(7.0f, 0.0f, 1.0f);
    check("tight", &r, 1500);
}

Test(render_ribbon, tight_bends_with_outline)
{
    ribbon r = ribbon_tight(6.0f, 1.3f, 1.0f);
    check("tight, outline", &r, 1300);
}

Test(render_ribbon, self_crossing_loop_with_outline)
{
    ribbon r = ribbon_loop(6.0f, 1.0f, 1.0f);
    check("loop, outline", &r, 2500);
}

Test(render_ribbon, turns_up_to_and_past_the_cut_limit)
{
    ribbon r = ribbon_turns(6.0f, 1.0f, 1.0f);
    check("turns, outline", &r, 1000);
    ribbon s = ribbon_turns(8.0f, 0.0f, 0.6f);
    check("turns, translucent", &s, 1000);
}

Test(render_ribbon, random_walks)
{
    for (int k = 0; k < 8; k++) {
        ribbon r = ribbon_walk();
        char name[32];
        snprintf(name, sizeof name, "walk %d", k);
        check(name, &r, 100);
    }
}

Test(render_ribbon, translucent_pixels_coloured_once)
{
    ribbon r = ribbon_loop(9.0f, 0.0f, 0.5f);
    check("loop, translucent", &r, 4000);
    ribbon s = ribbon_tight(7.0f, 1.0f, 0.6f);
    check("tight, translucent, outline", &s, 1500);
}

Test(render_ribbon, a_ribbon_of_one_point_is_a_dot)
{
    ribbon r = { .n = 1, .xy = { 96.3f, 64.7f }, .width_px = 11.0f };
    colour_along(&r, 0.8f);
    check("dot", &r, 90);
}

/* The comparison can fail: the same translucent loop blended once per
 * segment within reach (plain overlapping capsules) is far from the GL
 * ribbon, at the joins and where the loop crosses itself. */
Test(render_ribbon, coloured_twice_would_be_seen)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    ribbon r = ribbon_loop(9.0f, 0.0f, 0.5f);
    uint8_t *gl = malloc((size_t)3 * W * H), *twice = malloc((size_t)3 * W * H);
    cr_assert(gl && twice);
    render(&bk_gl_backend_osmesa, &r, gl);
    reference(&r, 0, twice);
    tally t = compare(gl, twice);
    cr_log_info("blended per segment: %ld pixels differ, by at most %d", t.differ, t.max_diff);
    cr_expect_gt(t.differ, 1000, "only %ld pixels differ", t.differ);
    cr_expect_gt(t.max_diff, 20, "at most %d grey levels", t.max_diff);
    free(gl);
    free(twice);
}

/* EGL surfaceless draws the same ribbon as OSMesa, to the same bound. */
Test(render_ribbon, egl_agrees_with_the_reference)
{
    bk_sr_skip_without(&bk_gl_backend_egl_surfaceless);
    ribbon r = ribbon_loop(6.0f, 1.0f, 0.7f);
    uint8_t *gl = malloc((size_t)3 * W * H), *ref = malloc((size_t)3 * W * H);
    cr_assert(gl && ref);
    render(&bk_gl_backend_egl_surfaceless, &r, gl);
    reference(&r, 1, ref);
    tally t = compare(gl, ref);
    cr_log_info("egl loop: %ld pixels differ, by at most %d", t.differ, t.max_diff);
    cr_expect_leq(t.max_diff, MAX_DIFF);
    cr_expect_leq(t.differ * 1000, (long)MAX_DIFFER_PER_MILLE * W * H, "%ld pixels differ", t.differ);
    free(gl);
    free(ref);
}

/* ---- the geometry alone (render/ribbon.c), without GL ------------------- */

/* What the shader relies on, checked on the CPU against brute force over
 * every pixel centre of the frame: for a pixel with coverage (the nearest
 * of all segments within hw + 0.5),
 * - every segment as near as the nearest (within TIE px, where float and
 *   double may pick either) has the pixel inside its quad, by at least
 *   MARGIN px (a rasterizer's edge rule then cannot drop it): a pixel that
 *   no quad keeps would be missing;
 * - every other segment whose quad keeps the pixel within its own reach
 *   can see a nearer segment among the ones its shader checks (its
 *   neighbours along the ribbon and its list): else it would colour the
 *   pixel a second time.
 * The quads' cuts at the joints and the lists are what this asserts. */
enum { GEO_MIN_PIXELS = 80 };   /* the dot has 116 */
static const double TIE = 1e-3, MARGIN = 0.01;

/* How far q lies inside the convex quad (negative: outside). */
static double quad_depth(const float *c, const double q[2])
{
    double area = 0.0, depth = HUGE_VAL;
    for (int k = 0; k < 4; k++)
        area += (double)c[2 * k] * c[(2 * k + 3) % 8] - (double)c[(2 * k + 2) % 8] * c[2 * k + 1];
    for (int k = 0; k < 4; k++) {
        double px = c[2 * k], py = c[2 * k + 1], ex = c[(2 * k + 2) % 8] - px, ey = c[(2 * k + 3) % 8] - py;
        double len = hypot(ex, ey);
        if (!(len > 0.0))
            continue;
        double cr = (ex * (q[1] - py) - ey * (q[0] - px)) / len;
        depth = fmin(depth, area > 0.0 ? cr : -cr);
    }
    return depth;
}

/* Whether a segment the shader of g checks is nearer to q than d - TIE. */
static int sees_nearer(const bk_ribbon_seg *g, const float *near, const double q[2], double d)
{
    double t;
    if ((g->near[3] & 1) && pt_seg(q, g->adj[0], g->adj[1], g->p0[0], g->p0[1], &t) < d - TIE)
        return 1;
    if ((g->near[3] & 2) && pt_seg(q, g->p0[2], g->p0[3], g->adj[2], g->adj[3], &t) < d - TIE)
        return 1;
    for (int32_t k = 0; k < g->near[2]; k++) {
        const float *e = near + 4 * (size_t)(g->near[0] + k);
        if (pt_seg(q, e[0], e[1], e[2], e[3], &t) < d - TIE)
            return 1;
    }
    return 0;
}

typedef struct geo_tally {
    long covered, missing, twice;   /* pixels with coverage; of them, kept by no nearest quad; coloured twice */
    size_t nnear;                   /* the ribbon's list entries */
} geo_tally;

/* The brute-force check over every pixel; no_lists: as if the lists were
 * empty (to show that the check sees it). */
static geo_tally geometry_count(const char *name, const ribbon *r, int no_lists)
{
    bk_ribbon *rb = bk_ribbon_alloc();
    cr_assert(rb);
    cr_assert_eq(bk_ribbon_build(rb, r->xy, r->col, r->n, r->width_px, r->outline_px), 0);
    size_t nseg;
    geo_tally n = {0};
    const bk_ribbon_seg *seg = bk_ribbon_segments(rb, &nseg);
    const float *near = bk_ribbon_near(rb, &n.nnear);
    cr_assert_eq(nseg, r->n > 1 ? r->n - 1 : 1, "%s: %zu segments", name, nseg);
    double reach = 0.5 * r->width_px + 0.5, *d = malloc(nseg * sizeof *d);
    cr_assert(d);
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            double q[2] = { x, y }, dmin = HUGE_VAL, t;
            for (size_t i = 0; i < nseg; i++)
                dmin = fmin(dmin, d[i] = seg_dist(r, i, q, &t));
            if (!(dmin < reach))
                continue;
            n.covered++;
            for (size_t i = 0; i < nseg; i++) {
                bk_ribbon_seg g = seg[i];
                if (no_lists)
                    g.near[2] = 0;
                double in = quad_depth(g.q, q);
                if (d[i] <= dmin + TIE && in < MARGIN && n.missing++ < 5 && !no_lists)
                    cr_log_error("%s: pixel (%d,%d) at %.4f px from segment %zu, %.4f px inside its quad",
                                 name, x, y, d[i], i, in);
                if (d[i] > dmin + TIE && d[i] < reach && in >= 0.0 && !sees_nearer(&g, near, q, d[i]) &&
                    n.twice++ < 5 && !no_lists)
                    cr_log_error("%s: segment %zu keeps pixel (%d,%d) and sees none nearer than %.4f px",
                                 name, i, x, y, d[i]);
            }
        }
    free(d);
    bk_ribbon_free(rb);
    return n;
}

static void geometry_check(const char *name, const ribbon *r)
{
    geo_tally n = geometry_count(name, r, 0);
    cr_log_info("%s: %ld pixels with coverage, %zu list entries", name, n.covered, n.nnear);
    cr_expect_gt(n.covered, GEO_MIN_PIXELS, "%s: %ld pixels", name, n.covered);
    cr_expect_eq(n.missing, 0, "%s: %ld pixels no nearest segment's quad keeps", name, n.missing);
    cr_expect_eq(n.twice, 0, "%s: %ld pixels a farther segment would colour", name, n.twice);
}

Test(ribbon_geometry, every_pixel_in_its_nearest_quad_and_coloured_once)
{
    ribbon a = ribbon_tight(7.0f, 0.0f, 1.0f), b = ribbon_loop(6.0f, 1.0f, 1.0f);
    ribbon c = ribbon_turns(6.0f, 1.0f, 1.0f), e = ribbon_turns(8.0f, 0.0f, 0.6f);
    geometry_check("tight", &a);
    geometry_check("loop", &b);
    geometry_check("turns", &c);
    geometry_check("turns, wide", &e);
    for (int k = 0; k < 8; k++) {
        ribbon w = ribbon_walk();
        geometry_check("walk", &w);
    }
    ribbon dot = { .n = 1, .xy = { 96.3f, 64.7f }, .width_px = 11.0f };
    colour_along(&dot, 0.8f);
    geometry_check("dot", &dot);
}

/* The check can fail: the loop's lists emptied (the segments across the
 * crossing no longer see each other) leave pixels coloured twice. */
Test(ribbon_geometry, the_check_sees_a_missing_list)
{
    ribbon r = ribbon_loop(6.0f, 1.0f, 1.0f);
    geo_tally n = geometry_count("loop without lists", &r, 1);
    cr_assert_gt(n.nnear, 0, "the crossing gives list entries");
    cr_log_info("without the lists: %ld pixels a farther segment would colour", n.twice);
    cr_expect_geq(n.twice, 10, "only %ld", n.twice);   /* 20 here */
    cr_expect_eq(n.missing, 0, "the quads are the same: %ld pixels lost", n.missing);
}
