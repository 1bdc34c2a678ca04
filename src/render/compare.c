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

#define CMP_OPT(key, type, unit, def, lo, hi, choices, field, doc)                               \
    {"compare", key, type, unit, def, lo, hi, choices, offsetof(bk_compare_opts, field), doc, 0, 0}

const bk_option bk_compare_option_table[] = {
    CMP_OPT("layout", BK_OPT_ENUM, "", "overlay", 1, 0, "overlay|side|stacked", layout,
            "overlay: both curves on the camera frame; side/stacked: a simulated panel beside it"),
    CMP_OPT("offset", BK_OPT_REAL, "m", "0", -1, 1, NULL, offset_m,
            "draw both curves this far below the filament (the paper's Fig. 3: 1 cm)"),
    CMP_OPT("force_colour", BK_OPT_BOOL, "", "false", 1, 0, NULL, force_colour,
            "simulated filament in tension colours (cool-warm) instead of sim_colour"),
    CMP_OPT("inflections", BK_OPT_BOOL, "", "false", 1, 0, NULL, inflections,
            "mark the inflection points of both curves"),
    CMP_OPT("legend", BK_OPT_BOOL, "", "true", 1, 0, NULL, legend,
            "legend with kappa L of both, the time and the distance"),
    CMP_OPT("line_width", BK_OPT_REAL, "px", "2", 0.5, 20, NULL, line_px,
            "width of the tracked and simulated curves"),
    CMP_OPT("tracked_colour", BK_OPT_STRING, "", "#00c000", 1, 0, NULL, tracked_colour,
            "colour of the tracked curve, #rrggbb (paper: green)"),
    CMP_OPT("sim_colour", BK_OPT_STRING, "", "#ffd200", 1, 0, NULL, sim_colour,
            "colour of the simulated filament, #rrggbb (paper: yellow)"),
    CMP_OPT("panel_colour", BK_OPT_STRING, "", "#808080", 1, 0, NULL, panel_colour,
            "background of the simulated panel (side, stacked), #rrggbb"),
    CMP_OPT("force_max", BK_OPT_REAL, "N", "0", 0, 1e6, NULL, force_max_N,
            "|T| at the ends of the tension colours; 0 = each frame's maximum"),
    CMP_OPT("font", BK_OPT_STRING, "", BK_FONT_DEFAULT_PATH, 1, 0, NULL, font,
            "TrueType font of the legend"),
    CMP_OPT("font_size", BK_OPT_REAL, "px", "11", 4, 100, NULL, font_px, "legend text size"),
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
    bk_compare *c = calloc(1, sizeof *c);
    if (!c) {
        bk_err_set(err, "compare: out of memory");
        return NULL;
    }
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
        bk_err_set(err, "compare: out of memory");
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
    if (n <= c->cap)
        return 0;
    float *xy = realloc(c->xy, 2 * n * sizeof *xy);
    if (xy)
        c->xy = xy;
    bk_rgba *col = realloc(c->col, n * sizeof *col);
    if (col)
        c->col = col;
    if (!xy || !col)
        return bk_err_set(err, "compare: out of memory for %zu points", n);
    c->cap = n;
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

/* A polyline of filament points through the calibration, in one colour or
 * per-point colours already in c->col. */
static void cmp_curve(bk_compare *c, const bk_camera_calib *calib, int panel, const double *xy,
                      size_t n, const bk_rgba *colour)
{
    for (size_t i = 0; i < n; i++) {
        double col, row;
        bk_compare_to_px(c, calib, panel, xy[2 * i], xy[2 * i + 1], &col, &row);
        c->xy[2 * i] = (float)col;
        c->xy[2 * i + 1] = (float)row;
        if (colour)
            c->col[i] = *colour;
    }
    bk_draw_ribbon(c->draw, c->xy, c->col, n, (float)c->o.line_px, 0.0f, c->outline);
}

/* Vertex colours from the mean tension of the segments meeting there. */
static void cmp_force_colours(bk_compare *c, const bk_snapshot *s)
{
    double mx = c->o.force_max_N;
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

static void cmp_legend(bk_compare *c, const bk_compare_frame *f)
{
    double asc = bk_font_ascent_px(c->font), line = 1.35 * (asc + bk_font_descent_px(c->font));
    char t[3][160];
    snprintf(t[0], sizeof t[0], "tracked  \xce\xba" "L = %.1f \xc2\xb1 %.1f", f->kappaL_exp,
             f->kappaL_exp_se);
    snprintf(t[1], sizeof t[1], "simulated  \xce\xba" "L = %.1f \xc2\xb1 %.1f", f->kappaL_sim,
             f->kappaL_sim_se);
    snprintf(t[2], sizeof t[2], "t = %.3f s   RMS %.2f mm, max %.2f mm", f->t_s, f->rms_mm,
             f->max_mm);
    double w = 0;
    for (int i = 0; i < 3; i++)
        w = fmax(w, bk_font_text_width(c->font, t[i]));
    float x = 6, y = 6, sw = 18;
    bk_draw_rect(c->draw, x, y, x + (float)(w + sw + 14), y + (float)(3 * line + 6), c->box);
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
        } else if (i < 2)
            bk_draw_line(c->draw, x + 4, yl, x + 4 + sw, yl, lw, *swatch[i], 1);
        bk_draw_text(c->draw, x + sw + 10, base, BK_ALIGN_LEFT, c->ink, t[i]);
    }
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
    if (f->n_track >= 2)
        cmp_curve(c, calib, 0, f->track_xy_m, f->n_track, &c->tracked);
    if (c->o.force_colour)
        cmp_force_colours(c, f->sim);
    cmp_curve(c, calib, sim_panel, f->sim->r_m, f->sim->n_beads,
              c->o.force_colour ? NULL : &c->sim);
    if (c->o.inflections) {
        cmp_markers(c, calib, 0, f->track_inflect_m, f->n_track_inflect, c->tracked);
        cmp_markers(c, calib, sim_panel, f->sim->inflect_m, f->sim->n_inflect, c->sim);
    }
    if (c->o.legend)
        cmp_legend(c, f);
    int rc = bk_draw_flush(c->draw, err);
    bk_draw_texture_free(c->draw, tex);
    return rc ? bk_err_prefix(err, "compare") : 0;
}

int bk_compare_read_rgb(bk_compare *c, uint8_t *rgb, bk_err *err)
{
    return bk_gl_read_rgb(c->gl, rgb, err);
}
