/* compare: owns the comparison frames (see include/render/compare.h): their
 * option table, their own GL context, drawing and font, the camera frame as
 * a texture, the tracked and simulated curves placed through the camera
 * calibration, the markers and the legend. */
#include "render/compare.h"

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/util.h"
#include "render/colormap.h"
#include "render/draw.h"
#include "render/font.h"
#include "render/gl.h"

#define BK_OPTION_STRUCT bk_compare_opts
const bk_option bk_compare_option_table[] = {
#include "render/compare_options.def"
};
const size_t bk_compare_option_count =
    sizeof bk_compare_option_table / sizeof bk_compare_option_table[0];

int bk_compare_opts_defaults(bk_compare_opts *o, bk_err *err)
{
    memset(o, 0, sizeof *o);
    return bk_options_defaults(bk_compare_option_table, bk_compare_option_count, o, err);
}

int bk_compare_opts_set(bk_compare_opts *o, const char *key, const char *value, bk_err *err)
{
    return bk_options_set_key(bk_compare_option_table, bk_compare_option_count, o, key, value, err);
}

struct bk_compare {
    bk_compare_opts o;
    float legend_box[4];     /* where the last legend went (x0, y0, x1, y1), px */
    int legend_drawn;
    float bar[2][3];         /* the scale bar of each panel: x0, x1, y (px) */
    double bar_m;            /* its length, m */
    int cam_w, cam_h, width, height;
    bk_rgba tracked, sim, panel, ink, box, outline;
    bk_gl *gl;
    bk_draw *draw;
    bk_font *font;
    float lut[BK_COLORMAP_N][3];
    uint8_t *rgb;            /* camera frame as RGB8 when it comes as luminance */
    float *xy;               /* polyline work, 2 * cap */
    bk_rgba *col;
    size_t cap;
};

static int cmp_colour(const char *text, const char *key, bk_rgba *out, bk_err *err)
{
    unsigned v[4];
    if (bk_colour_parse(text, 0, v) < 0)
        return bk_err_set(err, "compare.%s: expected #rrggbb, got \"%s\"", key, text);
    *out = (bk_rgba){(float)v[0] / 255.0f, (float)v[1] / 255.0f, (float)v[2] / 255.0f, 1.0f};
    return 0;
}

bk_compare *bk_compare_alloc(const bk_compare_opts *o, int cam_w, int cam_h, bk_err *err)
{
    bk_compare *c = bk_calloc(1, sizeof *c, err, "the comparison renderer");
    if (!c)
        return NULL;
    c->o = *o;
    c->cam_w = cam_w;
    c->cam_h = cam_h;
    c->width = cam_w * (o->layout == BK_COMPARE_SIDE ? 2 : 1);
    c->height = cam_h * (o->layout == BK_COMPARE_STACKED ? 2 : 1);
    c->ink = (bk_rgba){0.1f, 0.1f, 0.1f, 1};
    c->box = (bk_rgba){1, 1, 1, 0.8f};
    c->outline = (bk_rgba){0.1f, 0.1f, 0.1f, 1};
    bk_colormap_table(c->lut);
    if (cmp_colour(o->tracked_colour, "tracked_colour", &c->tracked, err) ||
        cmp_colour(o->sim_colour, "sim_colour", &c->sim, err) ||
        cmp_colour(o->panel_colour, "panel_colour", &c->panel, err))
        goto fail;
    c->rgb = malloc(3 * (size_t)cam_w * (size_t)cam_h);
    if (!c->rgb) {
        bk_err_nomem(err, "the comparison renderer");
        goto fail;
    }
    if (o->legend && !(c->font = bk_font_alloc(o->font, o->font_px, err)))
        goto fail;
    if (!(c->gl = bk_gl_alloc(&bk_gl_backend_osmesa, c->width, c->height, 0, err)) ||
        !(c->draw = bk_draw_alloc(c->width, c->height, err)) ||
        (c->font && bk_draw_font_set(c->draw, c->font, err)))
        goto fail;
    return c;
fail:
    bk_err_prefix(err, "compare");
    bk_compare_free(c);
    return NULL;
}

void bk_compare_free(bk_compare *c)
{
    if (!c)
        return;
    if (c->gl && bk_gl_make_current(c->gl, NULL) == 0 && c->draw)
        bk_draw_free(c->draw);
    bk_gl_free(c->gl);
    bk_font_free(c->font);
    free(c->rgb);
    free(c->xy);
    free(c->col);
    free(c);
}

int bk_compare_width(const bk_compare *c) { return c->width; }
int bk_compare_height(const bk_compare *c) { return c->height; }

void bk_compare_to_px(const bk_compare *c, const bk_camera_calib *calib, int panel, double x_m,
                      double y_m, double *col, double *row)
{
    /* The simulated panel has no filament of its own to keep clear of. */
    double off = panel == 1 && c->o.layout != BK_COMPARE_OVERLAY ? 0.0 : c->o.offset_m;
    bk_camera_cm_to_px(calib, x_m * 1e2, (y_m - off) * 1e2, col, row);
    if (panel == 1 && c->o.layout == BK_COMPARE_SIDE)
        *col += c->cam_w;
    if (panel == 1 && c->o.layout == BK_COMPARE_STACKED)
        *row += c->cam_h;
}

static int cmp_reserve(bk_compare *c, size_t n, bk_err *err)
{
    if (bk_draw_points_reserve(&c->xy, &c->col, &c->cap, n) != 0)
        return bk_err_nomem(err, "the points");
    return 0;
}

/* The camera frame as RGB8: its own colours, or its luminance as grey. */
static const uint8_t *cmp_camera_rgb(bk_compare *c, const bk_image *img)
{
    if (img->rgb)
        return img->rgb;
    for (size_t i = 0; i < (size_t)c->cam_w * (size_t)c->cam_h; i++) {
        float v = img->lum[i] < 0 ? 0 : img->lum[i] > 1 ? 1 : img->lum[i];
        c->rgb[3 * i] = c->rgb[3 * i + 1] = c->rgb[3 * i + 2] = (uint8_t)lrintf(v * 255.0f);
    }
    return c->rgb;
}

double bk_compare_luminance(bk_rgba c)
{
    float v[3] = {c.r, c.g, c.b};
    double l[3];
    for (int i = 0; i < 3; i++) l[i] = v[i] <= 0.04045f ? v[i] / 12.92 : pow((v[i] + 0.055) / 1.055, 2.4);
    return 0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2];
}

bk_rgba bk_compare_casing(bk_rgba c)
{
    /* 0.18: where black and white give a colour the same contrast */
    return bk_compare_luminance(c) < 0.18 ? (bk_rgba){1, 1, 1, 1} : (bk_rgba){0, 0, 0, 1};
}

/* A polyline of filament points through the calibration, in one colour or
 * per-point colours already in c->col, width_px wide with a casing of
 * 1 px in the colour's opposite luminance, so it shows on any grey. */
static void cmp_curve(bk_compare *c, const bk_camera_calib *calib, int panel, const double *xy,
                      size_t n, const bk_rgba *colour, float width_px, bk_rgba casing)
{
    for (size_t i = 0; i < n; i++) {
        double col, row;
        bk_compare_to_px(c, calib, panel, xy[2 * i], xy[2 * i + 1], &col, &row);
        c->xy[2 * i] = (float)col;
        c->xy[2 * i + 1] = (float)row;
        if (colour)
            c->col[i] = *colour;
    }
    bk_draw_ribbon(c->draw, c->xy, c->col, n, width_px + 2.0f, 1.0f, casing);
}

/* Vertex colours from the mean tension of the segments meeting there. */
static void cmp_force_colours(bk_compare *c, const bk_snapshot *s)
{
    double mx = c->o.force_max_N; /* the run's (compare_job sets it); else, alone, this frame's */
    for (size_t k = 0; !(mx > 0) && k + 1 < s->n_beads; k++)
        mx = fmax(mx, fabs(s->tension_N[k]));
    bk_force_scale fs = {BK_FORCE_SYMLOG, mx > 0 ? mx : 1e-3, 3, (mx > 0 ? mx : 1e-3) / 100};
    size_t n = s->n_beads;
    for (size_t i = 0; i < n; i++) {
        double T = i == 0       ? s->tension_N[0]
                   : i == n - 1 ? s->tension_N[n - 2]
                                : 0.5 * (s->tension_N[i - 1] + s->tension_N[i]);
        float rgb[3];
        bk_colormap_lookup((const float(*)[3])c->lut, bk_force_scale_eval(&fs, T), rgb);
        c->col[i] = (bk_rgba){rgb[0], rgb[1], rgb[2], 1.0f};
    }
}

static void cmp_markers(bk_compare *c, const bk_camera_calib *calib, int panel, const double *xy,
                        size_t n, bk_rgba fill)
{
    for (size_t i = 0; i < n; i++) {
        double col, row;
        bk_compare_to_px(c, calib, panel, xy[2 * i], xy[2 * i + 1], &col, &row);
        bk_draw_disc(c->draw, (float)col, (float)row, 3.5f, 1.0f, fill, c->outline);
    }
}

/* The clamps of the simulated panel, 8 mm long and 12 mm wide as in the
 * experiment, so the panel reads like the camera frame. */
static void cmp_clamps(bk_compare *c, const bk_camera_calib *calib, const bk_snapshot *s)
{
    const bk_rgba grey = {0.25f, 0.25f, 0.25f, 1};
    size_t N = s->n_beads - 1;
    double ends[2][2] = {{s->r_m[0], s->r_m[1]}, {s->r_m[2 * N], s->r_m[2 * N + 1]}};
    double h = 6e-3 / (calib->mm_per_px * 1e-3);
    for (int e = 0; e < 2; e++) {
        double col, row;
        bk_camera_cm_to_px(calib, ends[e][0] * 1e2, ends[e][1] * 1e2, &col, &row);
        if (c->o.layout == BK_COMPARE_SIDE)
            col += c->cam_w;
        else
            row += c->cam_h;
        int outward = (e == 0) == (calib->rod_side == BK_ROD_RIGHT) ? -1 : 1;
        double x0 = col + outward * 6e-3 / (calib->mm_per_px * 1e-3), x1 = col - outward * h / 3;
        bk_draw_rect(c->draw, (float)fmin(x0, x1), (float)(row - h), (float)fmax(x0, x1),
                     (float)(row + h), grey);
    }
}

/* kappa L with its error, or what stands in for it: never "nan". */
static void kappa_text(char *buf, size_t len, const char *who, double k, double se)
{
    if (isfinite(k) && isfinite(se))
        snprintf(buf, len, "%s  \xce\xba" "L = %.1f \xc2\xb1 %.1f", who, k, se);
    else if (isfinite(k))
        snprintf(buf, len, "%s  \xce\xba" "L = %.1f", who, k);
    else
        snprintf(buf, len, "%s  \xce\xba" "L: fewer than 2 inflections", who);
}

void bk_compare_legend_lines(const bk_compare_frame *f, double force_max_N, char lines[3][160])
{
    kappa_text(lines[0], 160, "tracked", f->kappaL_exp, f->kappaL_exp_se);
    kappa_text(lines[1], 160, "simulated", f->kappaL_sim, f->kappaL_sim_se);
    if (force_max_N > 0) {
        size_t n = strlen(lines[1]);
        double u = force_max_N < 1e-3 ? 1e-6 : force_max_N < 1 ? 1e-3 : 1;
        snprintf(lines[1] + n, 160 - n, ", tension \xc2\xb1%.3g %s", force_max_N / u,
                 u == 1e-6 ? "\xc2\xb5N" : u == 1e-3 ? "mN" : "N");
    }
    if (isfinite(f->rms_mm) && isfinite(f->max_mm))
        snprintf(lines[2], 160, "t = %.3f s   RMS %.2f mm, max %.2f mm", f->t_s, f->rms_mm, f->max_mm);
    else
        snprintf(lines[2], 160, "t = %.3f s   no tracked columns to compare", f->t_s);
}

/* ---- placing the legend and the scale bars clear of the data ---- */

typedef struct occupied {
    const float *pts;   /* px of every curve point, both panels */
    size_t n;
    float rect[8][4];   /* clamps and rods */
    size_t nr;
} occupied;

/* How much of what is drawn a box would cover: curve points inside it
 * (each counts as 25 px^2) and the area of clamps and rods under it. */
static double box_cost(const occupied *oc, const float b[4], float pad)
{
    double cost = 0;
    for (size_t i = 0; i < oc->n; i++) {
        float x = oc->pts[2 * i], y = oc->pts[2 * i + 1];
        if (x >= b[0] - pad && x <= b[2] + pad && y >= b[1] - pad && y <= b[3] + pad) cost += 25;
    }
    for (size_t i = 0; i < oc->nr; i++) {
        const float *r = oc->rect[i];
        double w = fmin(b[2] + pad, r[2]) - fmax(b[0] - pad, r[0]), h = fmin(b[3] + pad, r[3]) - fmax(b[1] - pad, r[1]);
        if (w > 0 && h > 0) cost += w * h;
    }
    return cost;
}

/* The clamps (8 mm long, 12 mm wide, as in the experiment) and the rod of
 * a panel, at the simulated ends, in px. */
static void clamp_rects(const bk_compare *c, const bk_camera_calib *calib, const bk_snapshot *s, int panel,
                        occupied *oc)
{
    size_t N = s->n_beads - 1;
    double ends[2][2] = {{s->r_m[0], s->r_m[1]}, {s->r_m[2 * N], s->r_m[2 * N + 1]}};
    double mm = calib->mm_per_px * 1e-3, h = 6e-3 / mm, len = 8e-3 / mm;
    for (int e = 0; e < 2 && oc->nr + 2 <= 8; e++) {
        double col, row;
        bk_camera_cm_to_px(calib, ends[e][0] * 1e2, ends[e][1] * 1e2, &col, &row);
        if (panel == 1 && c->o.layout == BK_COMPARE_SIDE) col += c->cam_w;
        if (panel == 1 && c->o.layout == BK_COMPARE_STACKED) row += c->cam_h;
        int outward = (e == 0) == (calib->rod_side == BK_ROD_RIGHT) ? -1 : 1;
        double x0 = col + outward * len, x1 = col - outward * h / 3;
        oc->rect[oc->nr][0] = (float)fmin(x0, x1);
        oc->rect[oc->nr][1] = (float)(row - h);
        oc->rect[oc->nr][2] = (float)fmax(x0, x1);
        oc->rect[oc->nr++][3] = (float)(row + h);
        if (e == 1) { /* the rod, to the frame's edge */
            float pan0 = panel == 1 && c->o.layout == BK_COMPARE_SIDE ? (float)c->cam_w : 0.0f;
            oc->rect[oc->nr][0] = outward > 0 ? (float)col : pan0;
            oc->rect[oc->nr][1] = (float)(row - h / 3);
            oc->rect[oc->nr][2] = outward > 0 ? pan0 + (float)c->cam_w : (float)col;
            oc->rect[oc->nr++][3] = (float)(row + h / 3);
        }
    }
}

/* Of the corners and edge middles of the area, the box w x h covering
 * least of what is drawn (the first of equals: top left). */
static void box_place(const occupied *oc, float ax0, float ay0, float ax1, float ay1, float w, float h,
                      const float *avoid, int bottom_only, float out[4])
{
    const float m = 6;
    float xs[3] = {ax0 + m, 0.5f * (ax0 + ax1 - w), ax1 - m - w}, ys[2] = {ay0 + m, ay1 - m - h};
    static const int order[6][2] = {{0, 0}, {2, 0}, {0, 1}, {2, 1}, {1, 0}, {1, 1}};
    double best = INFINITY;
    for (int k = 0; k < 6; k++) {
        if (bottom_only && order[k][1] == 0) continue;
        float b[4] = {xs[order[k][0]], ys[order[k][1]], xs[order[k][0]] + w, ys[order[k][1]] + h};
        double cost = box_cost(oc, b, 2);
        if (avoid) {
            double ow = fmin(b[2], avoid[2]) - fmax(b[0], avoid[0]), oh = fmin(b[3], avoid[3]) - fmax(b[1], avoid[1]);
            if (ow > -4 && oh > -4) cost += 1e9;
        }
        if (cost < best) {
            best = cost;
            memcpy(out, b, sizeof b);
        }
    }
}

static void cmp_legend(bk_compare *c, const bk_compare_frame *f, const occupied *oc)
{
    double asc = bk_font_ascent_px(c->font), line = 1.35 * (asc + bk_font_descent_px(c->font));
    char t[3][160];
    bk_compare_legend_lines(f, c->o.force_colour ? c->o.force_max_N : 0, t);
    double w = 0;
    for (int i = 0; i < 3; i++)
        w = fmax(w, bk_font_text_width(c->font, t[i]));
    float sw = 18, bw = (float)(w + sw + 14), bh = (float)(3 * line + 6);
    float *b = c->legend_box;
    box_place(oc, 0, 0, (float)c->width, (float)c->height, bw, bh, NULL, 0, b);
    c->legend_drawn = 1;
    float x = b[0], y = b[1];
    bk_draw_rect(c->draw, b[0], b[1], b[2], b[3], c->box);
    const bk_rgba *swatch[2] = {&c->tracked, &c->sim};
    for (int i = 0; i < 3; i++) {
        float base = y + 4 + (float)(asc + i * line);
        float yl = base - (float)asc / 3, lw = (float)c->o.line_px + 1;
        if (i == 1 && c->o.force_colour) {
            /* compression, zero, tension: the ends and middle of the map */
            for (int q = 0; q < 3; q++) {
                float rgb[3];
                bk_colormap_lookup((const float(*)[3])c->lut, 0.5 * q, rgb);
                bk_draw_line(c->draw, x + 4 + q * sw / 3, yl, x + 4 + (q + 1) * sw / 3, yl, lw,
                             (bk_rgba){rgb[0], rgb[1], rgb[2], 1}, 1);
            }
        } else if (i < 2) {
            float wl = i == 0 ? 3.0f * (float)c->o.line_px : (float)c->o.line_px;
            bk_draw_line(c->draw, x + 3, yl, x + 5 + sw, yl, wl + 2, bk_compare_casing(*swatch[i]), 1);
            bk_draw_line(c->draw, x + 4, yl, x + 4 + sw, yl, wl, *swatch[i], 1);
        }
        bk_draw_text(c->draw, x + sw + 10, base, BK_ALIGN_LEFT, c->ink, t[i]);
    }
}

/* A scale bar in each panel, a 1-2-5 length of about a fifth of the
 * panel, on a light box in the bottom corner that covers least. */
static void cmp_scalebars(bk_compare *c, const bk_camera_calib *calib, const occupied *oc)
{
    double m_per_px = calib->mm_per_px * 1e-3, len_m = bk_nice_125(0.2 * c->cam_w * m_per_px, BK_NICE_FLOOR);
    float lpx = (float)(len_m / m_per_px);
    c->bar_m = len_m;
    char label[32];
    if (len_m >= 0.01) snprintf(label, sizeof label, "%g cm", len_m * 100);
    else snprintf(label, sizeof label, "%g mm", len_m * 1000);
    double asc = c->font ? bk_font_ascent_px(c->font) : 0;
    float tw = c->font ? (float)bk_font_text_width(c->font, label) : 0;
    float bw = fmaxf(lpx, tw) + 8, bh = (float)(asc + 14);
    int panels = c->o.layout == BK_COMPARE_OVERLAY ? 1 : 2;
    for (int p = 0; p < panels; p++) {
        float ax0 = p == 1 && c->o.layout == BK_COMPARE_SIDE ? (float)c->cam_w : 0;
        float ay0 = p == 1 && c->o.layout == BK_COMPARE_STACKED ? (float)c->cam_h : 0;
        float best[4];
        box_place(oc, ax0, ay0, ax0 + (float)c->cam_w, ay0 + (float)c->cam_h, bw, bh,
                  c->legend_drawn ? c->legend_box : NULL, 1, best);
        bk_draw_rect(c->draw, best[0], best[1], best[2], best[3], c->box);
        float x0 = best[0] + 4, y = best[3] - 5;
        c->bar[p][0] = x0;
        c->bar[p][1] = x0 + lpx;
        c->bar[p][2] = y;
        bk_draw_rect(c->draw, x0, y - 1.5f, x0 + lpx, y + 1.5f, c->ink);
        if (c->font) bk_draw_text(c->draw, x0, y - 5, BK_ALIGN_LEFT, c->ink, label);
    }
}

int bk_compare_legend_box(const bk_compare *c, float box[4])
{
    if (!c->legend_drawn) return -1;
    memcpy(box, c->legend_box, sizeof c->legend_box);
    return 0;
}

double bk_compare_scalebar(const bk_compare *c, int panel, float *x0, float *x1, float *y)
{
    *x0 = c->bar[panel][0];
    *x1 = c->bar[panel][1];
    *y = c->bar[panel][2];
    return c->bar_m;
}

int bk_compare_draw(bk_compare *c, const bk_image *camera, const bk_camera_calib *calib,
                    const bk_compare_frame *f, bk_err *err)
{
    if (camera->width != c->cam_w || camera->height != c->cam_h)
        return bk_err_set(err, "compare: camera frame is %dx%d px, expected %dx%d", camera->width,
                          camera->height, c->cam_w, c->cam_h);
    size_t need = f->n_track > f->sim->n_beads ? f->n_track : f->sim->n_beads;
    if (cmp_reserve(c, need, err) || bk_gl_make_current(c->gl, err))
        return -1;
    bk_gl_bind(c->gl);
    bk_draw_clear(c->draw, c->panel);
    unsigned tex = bk_draw_texture_rgb(c->draw, cmp_camera_rgb(c, camera), c->cam_w, c->cam_h, 0,
                                       err);
    if (!tex)
        return bk_err_prefix(err, "compare");
    bk_draw_image(c->draw, tex, -0.5f, -0.5f, (float)c->cam_w - 0.5f, (float)c->cam_h - 0.5f,
                  1.0f);
    int sim_panel = c->o.layout == BK_COMPARE_OVERLAY ? 0 : 1;
    if (sim_panel)
        cmp_clamps(c, calib, f->sim);
    /* what the legend and the bars must keep clear of: both curves' points, clamps and rods */
    occupied oc = {0};
    float *pts = malloc(2 * (f->n_track + f->sim->n_beads + 1) * sizeof *pts);
    if (!pts)
        return bk_err_nomem(err, "the comparison renderer");
    for (size_t i = 0; i < f->n_track; i++) {
        double col, row;
        bk_compare_to_px(c, calib, 0, f->track_xy_m[2 * i], f->track_xy_m[2 * i + 1], &col, &row);
        pts[2 * oc.n] = (float)col;
        pts[2 * oc.n++ + 1] = (float)row;
    }
    for (size_t i = 0; i < f->sim->n_beads; i++) {
        double col, row;
        bk_compare_to_px(c, calib, sim_panel, f->sim->r_m[2 * i], f->sim->r_m[2 * i + 1], &col, &row);
        pts[2 * oc.n] = (float)col;
        pts[2 * oc.n++ + 1] = (float)row;
    }
    oc.pts = pts;
    clamp_rects(c, calib, f->sim, 0, &oc);
    if (sim_panel)
        clamp_rects(c, calib, f->sim, 1, &oc);
    /* the tracked curve is a wide band below, the simulated one a narrow
     * line on top: where they agree, the band shows on both sides of it */
    float lw = (float)c->o.line_px;
    if (f->n_track >= 2)
        cmp_curve(c, calib, 0, f->track_xy_m, f->n_track, &c->tracked, 3.0f * lw, bk_compare_casing(c->tracked));
    if (c->o.force_colour)
        cmp_force_colours(c, f->sim);
    cmp_curve(c, calib, sim_panel, f->sim->r_m, f->sim->n_beads, c->o.force_colour ? NULL : &c->sim, lw,
              c->o.force_colour ? (bk_rgba){0, 0, 0, 1} : bk_compare_casing(c->sim));
    if (c->o.inflections) {
        cmp_markers(c, calib, 0, f->track_inflect_m, f->n_track_inflect, c->tracked);
        cmp_markers(c, calib, sim_panel, f->sim->inflect_m, f->sim->n_inflect, c->sim);
    }
    c->legend_drawn = 0;
    if (c->o.legend)
        cmp_legend(c, f, &oc);
    cmp_scalebars(c, calib, &oc);
    free(pts);
    int rc = bk_draw_flush(c->draw, err);
    bk_draw_texture_free(c->draw, tex);
    return rc ? bk_err_prefix(err, "compare") : 0;
}

int bk_compare_read_rgb(bk_compare *c, uint8_t *rgb, bk_err *err)
{
    return bk_gl_read_rgb(c->gl, rgb, err);
}
