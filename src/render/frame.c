/* frame: owns the rendering options table, the renderer (context, drawing,
 * font, colour map) and the composition of a figure frame from a snapshot:
 * placement, ribbon colours, clamps and rod, overlays, bars and labels; and
 * a frame's ribbon built without GL on any thread (bk_render_ribbon). */
#include "render/frame.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/util.h"
#include "render/colormap.h"
#include "render/draw.h"
#include "render/font.h"
#include "render/ribbon.h"
#include "render/trace.h"

#define BK_OPTION_STRUCT bk_render_opts
const bk_option bk_render_option_table[] = {
#include "render/frame_options.def"
};

const size_t bk_render_option_count = sizeof bk_render_option_table / sizeof bk_render_option_table[0];

int bk_render_opts_defaults(bk_render_opts *o, bk_err *err)
{
    memset(o, 0, sizeof *o);
    return bk_options_defaults(bk_render_option_table, bk_render_option_count, o, err);
}

/* Colours resolved from the option strings. */
typedef struct palette {
    bk_rgba background, ink, clamp, rod, marker, outline;
} palette;

struct bk_render {
    bk_render_opts o;
    palette pal;
    int width, height;      /* after zoom */
    double z;               /* zoom: px lengths of the options times z */
    bk_gl *gl;
    bk_draw *draw;
    bk_font *font;
    unsigned cmap_tex, bg_tex;
    bk_render_ribbon *ribbon;   /* the frame's ribbon when none was built ahead */
    bk_trace *trace;        /* history of the live force trace, when render.trace */
    const bk_trace *trace_run;  /* or the whole run's, sealed (bk_render_trace_use) */
    int cache;              /* draw the static parts once, into the GL static layer */
    int layer_ok;           /* the layer holds them, drawn for layer_fs */
    bk_force_scale layer_fs;
    const bk_trace *layer_trace;    /* the history the layer was drawn for (trace_layer_source) */
    int layer_trace_fixed;  /* and it holds that history's fixed trace parts */
    int base_ok;            /* the GL base holds the layer's static parts (bk_gl_base_save) */
    size_t curve_n;         /* the layer also holds the trace's curve settled at this many samples */
    float curve_edge;       /* left of this column it is every later frame's (bk_trace_settled) */
    bk_trace_resume curve_from;     /* where drawing right of that column may start */
    int new_recorded;       /* tdraw holds this frame's parts right of it */
    uint8_t *rows_trace;    /* scratch, height bytes each: rows of the trace's parts in a frame */
    uint8_t *rows_new;      /* and of the parts right of curve_edge */
    uint8_t *curve_rows;    /* the rows of the curve in the layer */
    uint8_t *gen_rows;      /* rows the curve changed in the layer since its generation: each frame
                             * draws them, as the copies and encoders know the layer without */
    uint8_t *rows_x;        /* scratch: rows_new or gen_rows */
    float gen_edge;         /* curve_edge when the layer's generation changed */
    bk_draw *tdraw;         /* records the trace's parts apart, their rows known before anything is
                             * drawn; their lines and discs then go into draw's batch (bk_draw_absorb),
                             * the rest has a vertex buffer of its own, as refilling one that a queued
                             * draw reads makes llvmpipe finish first */
    int dirty;              /* only the rows the moving parts reach (render.dirty) */
    uint8_t *rows;          /* those rows of the last frame, height bytes (bk_draw_rows) */
    int rows_ok;            /* the last frame was drawn so: outside rows[] the FBO is the layer */
    uint8_t *layer_rgba;    /* the layer read back, for bk_render_copy_update */
    unsigned long layer_rgba_gen;   /* its generation; 0: not read */
    int text_cpu;           /* a dirty frame's text may be composed on the CPU (text_settle) */
    int levels_ok;          /* levels holds bk_draw_text_levels of the ink over the background */
    uint8_t levels[256][4];
    bk_draw_glyph *text;    /* the last frame's glyphs composed on the CPU, text_n of them */
    size_t text_n, text_cap;
    uint8_t *text_rows;     /* their rows, height bytes */
    uint8_t *layer_plain;   /* rows of the layer that are the background whole, height bytes, */
    unsigned long plain_gen;    /* for this layer_rgba_gen */
};

static int colour_parse(const char *text, const char *key, bk_rgba *out, bk_err *err)
{
    unsigned v[4];
    if (bk_colour_parse(text, 1, v) < 0)
        return bk_err_set(err, "render.%s must be a colour #rrggbb or #rrggbbaa, got \"%s\"",
                          key, text);
    *out = (bk_rgba){ v[0] / 255.0f, v[1] / 255.0f, v[2] / 255.0f, v[3] / 255.0f };
    return 0;
}

static bk_rgba rgba_mix(bk_rgba a, bk_rgba b, float w)
{
    return (bk_rgba){ a.r + w * (b.r - a.r), a.g + w * (b.g - a.g), a.b + w * (b.b - a.b),
                      a.a + w * (b.a - a.a) };
}

static int palette_parse(const bk_render_opts *o, palette *p, bk_err *err)
{
    if (colour_parse(o->background, "background", &p->background, err) ||
        colour_parse(o->ink, "ink", &p->ink, err) ||
        colour_parse(o->clamp_colour, "clamp_colour", &p->clamp, err) ||
        colour_parse(o->marker_colour, "marker_colour", &p->marker, err) ||
        colour_parse(o->outline_colour, "outline_colour", &p->outline, err))
        return -1;
    p->rod = rgba_mix(p->clamp, p->background, 0.35f);
    return 0;
}

static int colormap_texture(bk_render *r, bk_err *err)
{
    uint8_t rgb[3 * BK_COLORMAP_N];
    float lut[BK_COLORMAP_N][3];
    bk_colormap_table(lut);
    for (int i = 0; i < BK_COLORMAP_N; i++)
        for (int k = 0; k < 3; k++)
            rgb[3 * i + k] = (uint8_t)lroundf(255.0f * lut[i][k]);
    r->cmap_tex = bk_draw_texture_rgb(r->draw, rgb, BK_COLORMAP_N, 1, 1, err);
    return r->cmap_tex ? 0 : -1;
}

/* The frame's size in px after zoom, and the zoom. */
static void frame_size(const bk_render_opts *o, int *width, int *height, double *z)
{
    *z = o->zoom;
    *width = (int)lround((double)o->width_px * o->zoom);
    *height = (int)lround((double)o->height_px * o->zoom);
}

bk_render *bk_render_alloc(const bk_render_opts *o, const bk_gl_backend *backend, bk_err *err)
{
    bk_render *r = bk_calloc(1, sizeof *r, err, "the renderer");
    if (!r)
        return NULL;
    r->o = *o;
    frame_size(o, &r->width, &r->height, &r->z);
    if (palette_parse(o, &r->pal, err) != 0)
        goto fail;
    if (o->msaa != 0 && o->msaa != 4) {
        bk_err_set(err, "render.msaa must be 0 or 4, got %ld", o->msaa);
        goto fail;
    }
    r->font = bk_font_alloc(o->font, o->font_px * o->zoom, err);
    if (!r->font)
        goto fail;
    r->gl = backend ? bk_gl_alloc(backend, r->width, r->height, (int)o->msaa, err)
                    : bk_gl_alloc_choice((bk_gl_choice)o->backend, r->width, r->height,
                                         (int)o->msaa, err);
    if (!r->gl)
        goto fail;
    r->draw = bk_draw_alloc(r->width, r->height, err);
    if (!r->draw || bk_draw_font_set(r->draw, r->font, err) != 0 || colormap_texture(r, err) != 0)
        goto fail;
    r->cache = o->msaa == 0;   /* the layer is single-sampled */
    r->dirty = o->dirty;
    if (!(r->rows = bk_calloc((size_t)r->height, 8, err, NULL)))   /* rows, rows_trace, ... rows_x */
        goto fail;
    r->rows_trace = r->rows + r->height;
    r->rows_new = r->rows_trace + r->height;
    r->curve_rows = r->rows_new + r->height;
    r->text_rows = r->curve_rows + r->height;
    r->layer_plain = r->text_rows + r->height;
    r->gen_rows = r->layer_plain + r->height;
    r->rows_x = r->gen_rows + r->height;
    /* Proved byte for byte on llvmpipe only (tests/test_render_text.c, on both back ends): a GPU
     * interpolating the glyphs' constant colour or blending in another order than the levels' once
     * drawn could be off by a level, so there GL draws the text as it always did. */
    r->text_cpu = strstr(bk_gl_describe(r->gl), "llvmpipe") != NULL;
    if (o->trace && !(r->trace = bk_trace_alloc())) {
        bk_err_nomem(err, NULL);
        goto fail;
    }
    return r;
fail:
    bk_err_prefix(err, "render");
    bk_render_free(r);
    return NULL;
}

void bk_render_free(bk_render *r)
{
    if (!r)
        return;
    if (r->gl && bk_gl_make_current(r->gl, NULL) == 0 && r->draw) {
        bk_draw_texture_free(r->draw, r->cmap_tex);
        bk_draw_texture_free(r->draw, r->bg_tex);
        bk_draw_free(r->draw);
        bk_draw_free(r->tdraw);
    }
    bk_gl_free(r->gl);
    bk_font_free(r->font);
    bk_trace_free(r->trace);
    bk_render_ribbon_free(r->ribbon);
    free(r->rows);
    free(r->layer_rgba);
    free(r->text);
    free(r);
}

int bk_render_width(const bk_render *r) { return r->width; }

void bk_render_trace_use(bk_render *r, const bk_trace *run) { r->trace_run = run; }
int bk_render_height(const bk_render *r) { return r->height; }

const char *bk_render_gl_describe(const bk_render *r) { return bk_gl_describe(r->gl); }

int bk_render_make_current(bk_render *r, bk_err *err)
{
    return bk_gl_make_current(r->gl, err);
}

int bk_render_background_set(bk_render *r, const uint8_t *rgb, int width_px, int height_px,
                             bk_err *err)
{
    if (r->bg_tex)
        bk_draw_texture_free(r->draw, r->bg_tex);
    r->bg_tex = 0;
    r->layer_ok = 0;
    if (!rgb)
        return 0;
    r->bg_tex = bk_draw_texture_rgb(r->draw, rgb, width_px, height_px, 1, err);
    return r->bg_tex ? 0 : -1;
}

void bk_render_cache_set(bk_render *r, int on)
{
    r->cache = on && r->o.msaa == 0;
    r->layer_ok = 0;
    r->rows_ok = 0;
}

void bk_render_dirty_set(bk_render *r, int on)
{
    r->dirty = on;
    r->rows_ok = 0;
}

void bk_render_text_cpu_set(bk_render *r, int on) { r->text_cpu = on; }

size_t bk_render_text_cpu_glyphs(const bk_render *r) { return r->text_n; }

static void text_paste(const bk_render *r, uint8_t *px, int bpp, int bottom_up);

int bk_render_read_rgba_raw(bk_render *r, uint8_t *rgba, bk_err *err)
{
    if (bk_gl_read_rgba_raw(r->gl, rgba, err) != 0)
        return -1;
    text_paste(r, rgba, 4, 1);
    return 0;
}

int bk_render_read_rgb(bk_render *r, uint8_t *rgb, bk_err *err)
{
    if (bk_gl_read_rgb(r->gl, rgb, err) != 0)
        return -1;
    text_paste(r, rgb, 3, 0);
    return 0;
}

/* ---- placement --------------------------------------------------------- */

typedef struct placement {
    double ox, oy;        /* pixel of the fixed clamp point */
    double px_per_m;
    double exag;
} placement;

static double px_per_m_of(const bk_render_opts *o, double z) { return z / (o->scale_mm_per_px * 1e-3); }

/* The camera centres the rest length L between the clamps; L is where the
 * moving clamp would be without displacement, x_N + disp. */
static placement placement_from(const bk_render_opts *o, int width, int height, double z, const bk_snapshot *s)
{
    placement p;
    p.px_per_m = px_per_m_of(o, z);
    p.exag = o->exaggeration;
    size_t N = s->n_beads - 1;
    double L_m = s->r_m[2 * N] + s->disp_m;
    p.ox = o->origin_x_px >= 0.0 ? (o->origin_x_px + 0.5) * z - 0.5 : 0.5 * (width - 1) - 0.5 * L_m * p.px_per_m;
    p.oy = o->origin_y_px >= 0.0 ? (o->origin_y_px + 0.5) * z - 0.5 : 0.5 * (height - 1);
    return p;
}

static placement placement_of(const bk_render *r, const bk_snapshot *s)
{
    return placement_from(&r->o, r->width, r->height, r->z, s);
}

static void to_px(const placement *p, double x_m, double y_m, double *col, double *row)
{
    *col = p->ox + x_m * p->px_per_m;
    *row = p->oy - p->exag * y_m * p->px_per_m;
}

void bk_render_to_px(const bk_render *r, const bk_snapshot *s, double x_m, double y_m,
                     double *col, double *row)
{
    placement p = placement_of(r, s);
    to_px(&p, x_m, y_m, col, row);
}

/* ---- force scale -------------------------------------------------------- */

static bk_force_scale force_scale_from(const bk_render_opts *o, const bk_snapshot *s, double run_max_N)
{
    bk_force_scale fs;
    fs.map = (bk_force_map)o->force_map;
    fs.max_N = o->force_max_N > 0.0 ? o->force_max_N : run_max_N;
    if (!(fs.max_N > 0.0) || !isfinite(fs.max_N)) {
        fs.max_N = 0.0;
        for (size_t k = 0; k + 1 < s->n_beads; k++)
            fs.max_N = fmax(fs.max_N, fabs(s->tension_N[k]));
        if (!(fs.max_N > 0.0))
            fs.max_N = 1e-3;   /* an unloaded filament: any scale shows it grey */
    }
    fs.decades = o->force_decades;
    fs.linthresh_N = o->force_linthresh_N > 0.0 ? o->force_linthresh_N : fs.max_N / 100.0;
    return fs;
}

static bk_force_scale force_scale_of(const bk_render *r, const bk_snapshot *s, double run_max_N)
{
    return force_scale_from(&r->o, s, run_max_N);
}

/* printf into buf, then typographic minus signs (U+2212) for hyphens that
 * precede digits. */
static void fmt(char *buf, size_t len, const char *f, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

static void fmt(char *buf, size_t len, const char *f, ...)
{
    char tmp[256];
    va_list ap;
    va_start(ap, f);
    vsnprintf(tmp, sizeof tmp, f, ap);
    va_end(ap);
    size_t j = 0;
    for (const char *p = tmp; *p && j + 4 < len; p++) {
        if (*p == '-' && p[1] >= '0' && p[1] <= '9') {
            memcpy(buf + j, "\xe2\x88\x92", 3);
            j += 3;
        } else {
            buf[j++] = *p;
        }
    }
    buf[j] = 0;
}

/* ---- composition -------------------------------------------------------- */

/* What every part of a frame needs. Lengths in px (zoomed). */
typedef struct scene {
    bk_render *r;
    const bk_snapshot *s;
    placement p;
    bk_force_scale fs;
    double z, m;           /* zoom, margin */
    double asc, desc;      /* font ascent and descent */
    const bk_render_ribbon *fr;   /* the frame's ribbon (ribbon_for) */
} scene;

/* A pixel edge (pixel i spans i-0.5..i+0.5) near v, so bars cover whole pixels. */
static float edge(double v)
{
    return (float)(floor(v) + 0.5);
}

/* ---- the ribbon, built on any thread ----------------------------------- */

/* What a frame's ribbon depends on: the options it is placed and coloured
 * by, the frame's size, the snapshot and the run's force scale. A ribbon
 * built ahead is used only when all of these are the frame's: the key's
 * numbers, and the beads' positions and tensions compared whole. */
enum { KEY_N = 18 };

struct bk_render_ribbon {
    bk_render_opts o;
    int width, height;
    double z;
    float lut[BK_COLORMAP_N][3];
    float *xy;              /* the beads in px */
    bk_rgba *col;           /* their colours */
    size_t cap;
    bk_ribbon *rb;
    int ok;                 /* rb holds the ribbon of key, r_m and tension_N */
    double key[KEY_N];
    double *r_m, *tension_N;   /* the snapshot's, as built from */
    size_t n_beads, snap_cap;
};

static void ribbon_key(const bk_render_opts *o, int width, int height, double z, const bk_snapshot *s,
                       double run_max_N, double key[KEY_N])
{
    const double k[KEY_N] = {
        s->t_s, s->disp_m, (double)s->n_beads, run_max_N, width, height, z, o->scale_mm_per_px, o->origin_x_px,
        o->origin_y_px, o->exaggeration, (double)o->force_map, o->force_decades, o->force_max_N,
        o->force_linthresh_N, o->ribbon_width_px, o->ribbon_outline_px, o->zoom,
    };
    memcpy(key, k, sizeof k);
}

bk_render_ribbon *bk_render_ribbon_alloc(const bk_render_opts *o, bk_err *err)
{
    bk_render_ribbon *fr = bk_calloc(1, sizeof *fr, err, "a frame's ribbon");
    if (!fr)
        return NULL;
    fr->o = *o;
    frame_size(o, &fr->width, &fr->height, &fr->z);
    bk_colormap_table(fr->lut);
    if (!(fr->rb = bk_ribbon_alloc())) {
        free(fr);
        bk_err_nomem(err, "a frame's ribbon");
        return NULL;
    }
    return fr;
}

void bk_render_ribbon_free(bk_render_ribbon *fr)
{
    if (!fr)
        return;
    bk_ribbon_free(fr->rb);
    free(fr->xy);
    free(fr->col);
    free(fr->r_m);
    free(fr->tension_N);
    free(fr);
}

/* Vertex colour from the mean tension of the two segments meeting there,
 * so the colour runs smoothly along the filament. */
int bk_render_ribbon_build(bk_render_ribbon *fr, const bk_snapshot *s, double run_force_max_N, bk_err *err)
{
    fr->ok = 0;
    size_t n = s->n_beads;
    if (n < 2)
        return bk_err_set(err, "render: a snapshot needs at least 2 beads, got %zu", n);
    if (bk_draw_points_reserve(&fr->xy, &fr->col, &fr->cap, n) != 0)
        return bk_err_nomem(err, "the beads' points and colours");
    placement p = placement_from(&fr->o, fr->width, fr->height, fr->z, s);
    bk_force_scale fs = force_scale_from(&fr->o, s, run_force_max_N);
    for (size_t i = 0; i < n; i++) {
        double col, row;
        to_px(&p, s->r_m[2 * i], s->r_m[2 * i + 1], &col, &row);
        fr->xy[2 * i] = (float)col;
        fr->xy[2 * i + 1] = (float)row;
        double T = i == 0 ? s->tension_N[0]
                 : i == n - 1 ? s->tension_N[n - 2]
                              : 0.5 * (s->tension_N[i - 1] + s->tension_N[i]);
        float rgb[3];
        bk_colormap_lookup((const float(*)[3])fr->lut, bk_force_scale_eval(&fs, T), rgb);
        fr->col[i] = (bk_rgba){ rgb[0], rgb[1], rgb[2], 1.0f };
    }
    if (bk_ribbon_build(fr->rb, fr->xy, fr->col, n, (float)(fr->o.ribbon_width_px * fr->z),
                        (float)(fr->o.ribbon_outline_px * fr->z)) != 0)
        return bk_err_nomem(err, "a frame's ribbon");
    if (n > fr->snap_cap) {
        double *r_m = realloc(fr->r_m, 2 * n * sizeof *r_m), *t = r_m ? realloc(fr->tension_N, n * sizeof *t) : NULL;
        if (r_m)
            fr->r_m = r_m;
        if (t)
            fr->tension_N = t;
        if (!r_m || !t)
            return bk_err_nomem(err, "a frame's ribbon");
        fr->snap_cap = n;
    }
    memcpy(fr->r_m, s->r_m, 2 * n * sizeof *s->r_m);
    memcpy(fr->tension_N, s->tension_N, (n - 1) * sizeof *s->tension_N);
    fr->n_beads = n;
    ribbon_key(&fr->o, fr->width, fr->height, fr->z, s, run_force_max_N, fr->key);
    fr->ok = 1;
    return 0;
}

/* Whether fr holds the ribbon of this snapshot and key. */
static int ribbon_is(const bk_render_ribbon *fr, const bk_snapshot *s, const double key[KEY_N])
{
    size_t n = s->n_beads;
    return fr->ok && fr->n_beads == n && memcmp(key, fr->key, KEY_N * sizeof *key) == 0 &&
           memcmp(fr->r_m, s->r_m, 2 * n * sizeof *s->r_m) == 0 &&
           memcmp(fr->tension_N, s->tension_N, (n - 1) * sizeof *s->tension_N) == 0;
}

/* The frame's ribbon: ahead when it was built for this frame, else built
 * here into the renderer's own. NULL with the message when memory ran out. */
static const bk_render_ribbon *ribbon_for(bk_render *r, const bk_snapshot *s, double run_max_N,
                                          const bk_render_ribbon *ahead, int *built, bk_err *err)
{
    double key[KEY_N];
    ribbon_key(&r->o, r->width, r->height, r->z, s, run_max_N, key);
    *built = !(ahead && ribbon_is(ahead, s, key));
    if (!*built)
        return ahead;
    if (!r->ribbon && !(r->ribbon = bk_render_ribbon_alloc(&r->o, err)))
        return NULL;
    return bk_render_ribbon_build(r->ribbon, s, run_max_N, err) == 0 ? r->ribbon : NULL;
}

static void ribbon_draw(const scene *c)
{
    bk_draw_ribbon_put(c->r->draw, c->fr->rb, c->r->pal.outline);
}

/* The experiment's clamps: 8 mm long, 12 mm wide, gripping the last 2 mm of
 * the filament; a 5 mm piston rod runs from the moving clamp to the right
 * edge (as in the camera frames). Drawn at true scale, not exaggerated. */
static void rod_draw(const scene *c)
{
    const bk_snapshot *s = c->s;
    size_t N = s->n_beads - 1;
    double x, y, k = c->p.px_per_m;
    to_px(&c->p, s->r_m[2 * N], s->r_m[2 * N + 1], &x, &y);
    bk_draw_rect(c->r->draw, (float)x, (float)(y - 2.5e-3 * k), (float)c->r->width + 1.0f,
                 (float)(y + 2.5e-3 * k), c->r->pal.rod);
}

static void clamps_draw(const scene *c)
{
    const bk_snapshot *s = c->s;
    size_t N = s->n_beads - 1;
    double x, y, k = c->p.px_per_m;
    to_px(&c->p, s->r_m[0], s->r_m[1], &x, &y);
    bk_draw_rect(c->r->draw, (float)(x - 6e-3 * k), (float)(y - 6e-3 * k), (float)(x + 2e-3 * k),
                 (float)(y + 6e-3 * k), c->r->pal.clamp);
    to_px(&c->p, s->r_m[2 * N], s->r_m[2 * N + 1], &x, &y);
    bk_draw_rect(c->r->draw, (float)(x - 2e-3 * k), (float)(y - 6e-3 * k), (float)(x + 6e-3 * k),
                 (float)(y + 6e-3 * k), c->r->pal.clamp);
}

/* The ribbon's extreme row between two columns on the side it bulges to,
 * judged from the chord between the end points (inflection points need not
 * lie on the axis): the top of an upward lobe (dir = -1) or the bottom of a
 * downward one (dir = +1). */
static double ribbon_extreme(const scene *c, double col0, double row0, double col1, double row1,
                             int *dir)
{
    double top = HUGE_VAL, bottom = -HUGE_VAL, dev = 0.0;
    for (size_t i = 0; i < c->s->n_beads; i++) {
        double x = c->fr->xy[2 * i], y = c->fr->xy[2 * i + 1];
        if (x < col0 || x > col1)
            continue;
        top = fmin(top, y);
        bottom = fmax(bottom, y);
        double d = y - (row0 + (row1 - row0) * (x - col0) / (col1 - col0));
        if (fabs(d) > fabs(dev))
            dev = d;
    }
    *dir = dev > 0.0 ? 1 : -1;
    if (!isfinite(top))
        return 0.5 * (row0 + row1);
    return *dir < 0 ? top : bottom;
}

static void brackets_draw(const scene *c, const double *cols, const double *rows, size_t n)
{
    float lw = (float)c->z, tick = (float)(3.0 * c->z), gap = (float)(1.5 * c->z);
    for (size_t j = 0; j + 1 < n; j++) {
        size_t l = cols[j] <= cols[j + 1] ? j : j + 1, rr = l == j ? j + 1 : j;
        double a = cols[l] + gap, b = cols[rr] - gap;
        if (b <= a)
            continue;
        int dir;
        double y = ribbon_extreme(c, cols[l], rows[l], cols[rr], rows[rr], &dir);
        y += dir * (0.5 * c->r->o.ribbon_width_px * c->z + 5.0 * c->z);
        float yf = (float)y, tk = (float)-dir * tick, hl = (float)dir * 0.5f * lw;
        bk_draw_line(c->r->draw, (float)a, yf, (float)b, yf, lw, c->r->pal.ink, 1);
        bk_draw_line(c->r->draw, (float)a, yf + hl, (float)a, yf + tk, lw, c->r->pal.ink, 1);
        bk_draw_line(c->r->draw, (float)b, yf + hl, (float)b, yf + tk, lw, c->r->pal.ink, 1);
    }
}

enum { MAX_MARKS = 256 };

static void overlay_draw(const scene *c)
{
    const bk_snapshot *s = c->s;
    bk_render *r = c->r;
    if (!s->has_kappa)
        return;
    size_t n = s->n_inflect < MAX_MARKS ? s->n_inflect : MAX_MARKS;
    double cols[MAX_MARKS], rows[MAX_MARKS];
    for (size_t j = 0; j < n; j++)
        to_px(&c->p, s->inflect_m[2 * j], s->inflect_m[2 * j + 1], &cols[j], &rows[j]);
    if (r->o.brackets)
        brackets_draw(c, cols, rows, n);
    for (size_t j = 0; j < n; j++)
        bk_draw_disc(r->draw, (float)cols[j], (float)rows[j], (float)(r->o.marker_radius_px * c->z),
                     (float)(1.2 * c->z), r->pal.marker, r->pal.outline);
    char buf[96];
    if (isfinite(s->kappaL) && isfinite(s->kappaL_se))
        fmt(buf, sizeof buf, "\xce\xba" "L = %.1f \xc2\xb1 %.1f", s->kappaL, s->kappaL_se);
    else if (isfinite(s->kappaL))   /* two inflections: a value, no spread to give */
        fmt(buf, sizeof buf, "\xce\xba" "L = %.1f", s->kappaL);
    else
        fmt(buf, sizeof buf, "\xce\xba" "L: %zu inflection point%s", s->n_inflect,
            s->n_inflect == 1 ? "" : "s");
    bk_draw_text(r->draw, 0.5f * (float)(r->width - 1), (float)(c->m + c->asc), BK_ALIGN_CENTRE,
                 r->pal.ink, buf);
}

/* The L-shaped pair of bars at the bottom left: the horizontal one's true
 * length, the vertical one times the exaggeration (it measures the
 * transverse axis). Edges on pixel boundaries, so bars have crisp ends and
 * exactly their length in ink. */
static void scalebars_draw(const scene *c)
{
    bk_render *r = c->r;
    double k = c->p.px_per_m, t = fmax(1.0, round(2.0 * c->z));
    float x0 = edge(c->m), yb = edge(r->height - 1 - c->m - c->asc - c->desc - 3.0 * c->z);
    float lx = (float)(r->o.scalebar_x_m * k), ly = (float)(r->o.scalebar_y_m * k * c->p.exag);
    float ytop = yb - (float)t;
    bk_draw_rect(r->draw, x0, ytop, x0 + lx, yb, r->pal.ink);
    bk_draw_rect(r->draw, x0, ytop - ly, x0 + (float)t, ytop, r->pal.ink);
    char buf[96];
    fmt(buf, sizeof buf, "%g cm", r->o.scalebar_x_m * 100.0);
    bk_draw_text(r->draw, x0 + 0.5f * lx, yb + (float)(2.0 * c->z + c->asc), BK_ALIGN_CENTRE,
                 r->pal.ink, buf);
    if (c->p.exag != 1.0)
        fmt(buf, sizeof buf, "%g cm  (transverse scale \xc3\x97%g)", r->o.scalebar_y_m * 100.0,
            c->p.exag);
    else
        fmt(buf, sizeof buf, "%g cm", r->o.scalebar_y_m * 100.0);
    bk_draw_text(r->draw, x0 + (float)(t + 4.0 * c->z), ytop - 0.5f * ly + (float)(0.35 * c->asc),
                 BK_ALIGN_LEFT, r->pal.ink, buf);
}

typedef struct tick {
    double T_N;
    int end;     /* one of the bar's two ends, +-force_max: always numbered */
} tick;

enum { MAX_TICKS = 32 };

/* Ticks in the order their labels are placed: zero, then outwards from
 * the ends, so that when labels would collide the inner ones give way. */
static size_t ticks_make(const bk_force_scale *fs, tick *t)
{
    size_t n = 0;
    t[n++] = (tick){ 0.0, 0 };
    /* the ends first after zero: a reader must see what the deepest colours mean */
    t[n++] = (tick){ fs->max_N, 1 };
    t[n++] = (tick){ -fs->max_N, 1 };
    if (fs->map == BK_FORCE_LINEAR) {
        double step = bk_nice_125(0.5 * fs->max_N, BK_NICE_FLOOR);
        int kmax = (int)floor(fs->max_N * (1.0 + 1e-9) / step);
        for (int k = kmax; k >= 1 && n + 2 <= MAX_TICKS; k--) {
            if (fabs(k * step - fs->max_N) <= 1e-9 * fs->max_N) continue;   /* an end already */
            t[n++] = (tick){ k * step, 0 };
            t[n++] = (tick){ -k * step, 0 };
        }
        return n;
    }
    double lo = fs->map == BK_FORCE_LOG ? fs->max_N * pow(10.0, -fs->decades) : fs->linthresh_N;
    int top = (int)floor(log10(fs->max_N) + 1e-9);
    for (int e = top; pow(10.0, e) >= lo * (1.0 - 1e-9) && n + 2 <= MAX_TICKS; e--) {
        if (fabs(pow(10.0, e) - fs->max_N) <= 1e-9 * fs->max_N) continue;
        t[n++] = (tick){ pow(10.0, e), 0 };
        t[n++] = (tick){ -pow(10.0, e), 0 };
    }
    return n;
}

/* Labels zero, then each +-pair from the ends inwards, dropping a pair
 * whose labels would touch one already placed, so the bar stays symmetric. */
static void ticks_label(const scene *c, const tick *t, size_t n, float x0, float x1, float base,
                        double unit)
{
    float placed[MAX_TICKS][2], gap = (float)(4.0 * c->z);
    size_t np = 0;
    for (size_t i = 0; i < n; i += i == 0 ? 1 : 2) {
        size_t m = i == 0 ? 1 : 2, start = np;
        char buf[2][64];
        int clash = 0;
        for (size_t k = 0; k < m && i + k < n; k++) {
            const tick *tk = &t[i + k];
            float x = x0 + (x1 - x0) * (float)bk_force_scale_eval(&c->fs, tk->T_N);
            /* the ends with three significant digits, inside the bar's span */
            fmt(buf[k], sizeof buf[k], tk->end ? "%.3g" : "%g", tk->T_N / unit);
            float tw = (float)bk_font_text_width(c->r->font, buf[k]);
            float a = tk->end ? (tk->T_N > 0 ? x - tw : x) : x - 0.5f * tw;
            for (size_t j = 0; j < np && !clash; j++)
                clash = a + tw + gap > placed[j][0] && a - gap < placed[j][1];
            placed[np][0] = a;
            placed[np++][1] = a + tw;
        }
        if (clash) {
            np = start;
            continue;
        }
        for (size_t k = 0; k < m && i + k < n; k++)
            bk_draw_text(c->r->draw, placed[start + k][0], base, BK_ALIGN_LEFT, c->r->pal.ink, buf[k]);
    }
}

static void colorbar_draw(const scene *c)
{
    bk_render *r = c->r;
    const char *uname;
    double unit = bk_force_unit(c->fs.max_N, &uname);
    float bw = (float)(150.0 * c->z), bh = (float)round(8.0 * c->z), tl = (float)(3.0 * c->z);
    float x1 = edge(r->width - 1 - c->m), x0 = x1 - (float)round(bw);
    float base = (float)(r->height - 1 - c->m - c->desc);
    float y1 = edge(base - c->asc - tl - 2.0 * c->z), y0 = y1 - bh;
    tick t[MAX_TICKS];
    size_t n = ticks_make(&c->fs, t);
    float lw = (float)fmax(1.0, round(c->z));
    for (size_t i = 0; i < n; i++) {
        float x = x0 + (x1 - x0) * (float)bk_force_scale_eval(&c->fs, t[i].T_N);
        bk_draw_rect(r->draw, x - 0.5f * lw, y1, x + 0.5f * lw, y1 + tl, r->pal.ink);
    }
    bk_draw_image(r->draw, r->cmap_tex, x0, y0, x1, y1, 1.0f);
    ticks_label(c, t, n, x0, x1, base, unit);
    static const char *const map_name[] = { "", ", log scale", ", symlog scale" };
    char title[96];
    fmt(title, sizeof title, "tension (%s)%s", uname, map_name[c->fs.map]);
    /* centred over the bar, or flush with its right end when wider */
    int wide = bk_font_text_width(r->font, title) > (double)(x1 - x0);
    bk_draw_text(r->draw, wide ? x1 : 0.5f * (x0 + x1), y0 - (float)(3.0 * c->z + c->desc),
                 wide ? BK_ALIGN_RIGHT : BK_ALIGN_CENTRE, r->pal.ink, title);
}

/* Time and displacement top left; the clamps' compressive loads top right
 * (the x component of each clamp's reaction, positive when it pushes). */
static void labels_draw(const scene *c)
{
    bk_render *r = c->r;
    const bk_snapshot *s = c->s;
    const char *uname;
    double unit = bk_force_unit(c->fs.max_N, &uname);
    float line = (float)(1.25 * (c->asc + c->desc)), y = (float)(c->m + c->asc);
    float xl = (float)c->m, xr = (float)(r->width - 1 - c->m);
    char buf[96];
    fmt(buf, sizeof buf, s->t_s < 1.0 ? "t = %.4f s" : "t = %.2f s", s->t_s);
    bk_draw_text(r->draw, xl, y, BK_ALIGN_LEFT, r->pal.ink, buf);
    fmt(buf, sizeof buf, "displacement %.2f mm", s->disp_m * 1e3);
    bk_draw_text(r->draw, xl, y + line, BK_ALIGN_LEFT, r->pal.ink, buf);
    double P0 = s->force0_N[0] / unit, PN = -s->forceN_N[0] / unit, big = fmax(fabs(P0), fabs(PN));
    int dec = big < 10.0 ? 2 : big < 100.0 ? 1 : 0;   /* three significant digits */
    fmt(buf, sizeof buf, "fixed end P = %.*f %s", dec, P0, uname);
    bk_draw_text(r->draw, xr, y, BK_ALIGN_RIGHT, r->pal.ink, buf);
    fmt(buf, sizeof buf, "moving end P = %.*f %s", dec, PN, uname);
    bk_draw_text(r->draw, xr, y + line, BK_ALIGN_RIGHT, r->pal.ink, buf);
}

/* The live force trace, bottom centre between the scale bars and the
 * colour bar, where the filament rarely goes. */
static bk_trace_style trace_style(const scene *c)
{
    bk_render *r = c->r;
    float w = (float)(r->o.trace_width_px * c->z), h = (float)(r->o.trace_height_px * c->z);
    float x0 = edge(0.5 * (r->width - w)), y1 = edge(r->height - 1 - c->m - c->asc - 2.0 * c->desc);
    bk_trace_style st = {
        .x0 = x0, .y0 = y1 - h, .x1 = x0 + w, .y1 = y1,
        .t_max_s = r->o.trace_t_max_s,
        .kappa = r->o.trace_kappa,
        .line_px = (float)fmax(1.0, 1.2 * c->z),
        .ink = r->pal.ink,
        .moving = {0.835f, 0.369f, 0.0f, 1.0f},  /* Okabe-Ito vermillion */
        .fixed = {0.0f, 0.447f, 0.698f, 1.0f},   /* Okabe-Ito blue */
        .kappa_col = rgba_mix(r->pal.ink, r->pal.background, 0.45f),
        .target_h_px = r->height,
    };
    return st;
}

static const bk_trace *trace_of(const bk_render *r) { return r->trace_run ? r->trace_run : r->trace; }

/* Returns 0 when asked for the fixed parts alone and they are not fixed. */
static int trace_draw(const scene *c, int parts)
{
    bk_render *r = c->r;
    const char *uname;
    double unit = bk_force_unit(c->fs.max_N, &uname);
    bk_trace_style st = trace_style(c);
    const bk_trace *t = trace_of(r);
    if (parts == BK_TRACE_FIXED && !bk_trace_fixed(t, &st))
        return 0;
    bk_trace_draw_parts(t, r->draw, r->font, &st, c->s->t_s, unit, uname, parts);
    return 1;
}

/* The trace's fixed parts go into the static layer when they are fixed for
 * the run (the run's sealed history on its own time axis): the layer
 * remembers the history it drew them for. */
static const bk_trace *trace_layer_source(const bk_render *r)
{
    return r->trace && r->trace_run && bk_trace_sealed(r->trace_run) && !(r->o.trace_t_max_s > 0.0)
               ? r->trace_run
               : NULL;
}

static int force_scale_same(const bk_force_scale *a, const bk_force_scale *b)
{
    return a->map == b->map && a->max_N == b->max_N && a->decades == b->decades &&
           a->linthresh_N == b->linthresh_N;
}

static void background_draw(const scene *c)
{
    bk_render *r = c->r;
    bk_draw_clear(r->draw, r->pal.background);
    if (r->bg_tex)
        bk_draw_image(r->draw, r->bg_tex, -0.5f, -0.5f, r->width - 0.5f, r->height - 0.5f, 1.0f);
}

/* Records every part a frame draws over its start (the layer, or the
 * background when not cached). */
static int moving_record(const scene *c, int cached, int with_trace)
{
    bk_render *r = c->r;
    if (r->o.clamps)
        rod_draw(c);
    ribbon_draw(c);
    /* Rectangles next to each other batch into one draw; text is drawn
     * last, above everything, by bk_draw itself. */
    if (r->o.clamps)
        clamps_draw(c);
    if (r->o.scalebars && !cached)
        scalebars_draw(c);
    if (r->o.colorbar && !cached)
        colorbar_draw(c);
    if (r->o.overlay)
        overlay_draw(c);
    if (r->o.labels)
        labels_draw(c);
    if (r->trace && with_trace) {
        if (!r->trace_run && bk_trace_push(r->trace, c->s) != 0)
            return -1;
        trace_draw(c, cached && r->layer_trace_fixed ? BK_TRACE_MOVING
                                                     : BK_TRACE_FIXED | BK_TRACE_MOVING);
    }
    return 0;
}

/* Calls fn(r, y0, y1) for each run [y0, y1) of rows where a[y] or b[y]
 * (b may be NULL) is set. */
static int rows_each(bk_render *r, const uint8_t *a, const uint8_t *b,
                     int (*fn)(bk_render *, int, int, void *), void *arg)
{
    for (int y = 0; y < r->height;) {
        if (!(a[y] || (b && b[y]))) {
            y++;
            continue;
        }
        int y1 = y;
        while (y1 < r->height && (a[y1] || (b && b[y1])))
            y1++;
        if (fn(r, y, y1, arg) != 0)
            return -1;
        y = y1;
    }
    return 0;
}

static int layer_copy_span(bk_render *r, int y0, int y1, void *arg)
{
    (void)arg;
    bk_gl_layer_copy_rows(r->gl, y0, y1);
    return 0;
}

/* ---- text composed on the CPU ------------------------------------------ */

static int layer_rgba_get(bk_render *r, bk_err *err);

/* A dirty frame's text (the time, forces and displacement, kappa*L) changes
 * every frame; drawn by GL it cost some 0.4 ms a frame on llvmpipe (setting
 * up two triangles a glyph, shading and blending each glyph's pixels, and
 * restoring and reading back its rows) for a few thousand pixels. Where a
 * glyph lies on the layer's plain background and nothing else of the frame
 * reaches its rows, its pixels depend only on the atlas's coverage: the
 * same shader and blending give level k the colour levels[k], which GL
 * itself drew once (bk_draw_text_levels). So the glyphs are composed into
 * the frame's CPU copy from that table instead, and GL never sees them.
 * Elsewhere (over the colour bar or a camera image, a moving part in the
 * same rows, another colour, glyphs whose inked pixels overlap, which GL
 * blends twice) the frame's text is drawn by GL as before. The frames are
 * the same either way, byte for byte (tests/test_render_text.c). */

/* Glyph k's rectangle clipped to the frame: columns [*i0, *i1), rows [*j0, *j1) of its atlas box. */
static void glyph_clip(const bk_render *r, const bk_draw_glyph *k, int *i0, int *i1, int *j0, int *j1)
{
    const bk_glyph *g = k->glyph;
    *j0 = k->y < 0 ? -k->y : 0;
    *j1 = k->y + g->h > r->height ? r->height - k->y : g->h;
    *i0 = k->x < 0 ? -k->x : 0;
    *i1 = k->x + g->w > r->width ? r->width - k->x : g->w;
}

/* The last frame's CPU text into an image of the frame whose other pixels
 * of those rows are the layer's: bpp 4 (RGBA as GL holds it, rows
 * bottom-up) or 3 (RGB, rows top-down). */
static void text_paste(const bk_render *r, uint8_t *px, int bpp, int bottom_up)
{
    int aw, ah;
    const uint8_t *atlas = bk_font_atlas(r->font, &aw, &ah);
    size_t stride = (size_t)bpp * (size_t)r->width;
    for (size_t n = 0; n < r->text_n; n++) {
        const bk_draw_glyph *k = &r->text[n];
        int i0, i1, j0, j1;
        glyph_clip(r, k, &i0, &i1, &j0, &j1);
        for (int j = j0; j < j1; j++) {
            const uint8_t *cov = atlas + (size_t)(k->glyph->y + j) * (size_t)aw + (size_t)k->glyph->x;
            int y = k->y + j;
            uint8_t *row = px + (size_t)(bottom_up ? r->height - 1 - y : y) * stride + (size_t)bpp * (size_t)k->x;
            if (bpp == 4) {   /* a select, not a branch, a pixel: whether a glyph's pixel is inked
                               * is as good as random to a branch predictor */
                for (int i = i0; i < i1; i++) {
                    uint32_t ink, was;
                    memcpy(&ink, r->levels[cov[i]], 4);
                    memcpy(&was, row + 4 * (size_t)i, 4);
                    was = cov[i] ? ink : was;
                    memcpy(row + 4 * (size_t)i, &was, 4);
                }
            } else {
                for (int i = i0; i < i1; i++)
                    if (cov[i])
                        memcpy(row + 3 * (size_t)i, r->levels[cov[i]], 3);
            }
        }
    }
}

static int boxes_meet(const bk_draw_glyph *a, const bk_draw_glyph *b)
{
    return a->x < b->x + b->glyph->w && b->x < a->x + a->glyph->w && a->y < b->y + b->glyph->h &&
           b->y < a->y + a->glyph->h;
}

/* Whether glyph a inks a pixel that glyph b inks too (GL blends it twice). */
static int glyphs_share_ink(const bk_render *r, const bk_draw_glyph *a, const bk_draw_glyph *b)
{
    int x0 = a->x > b->x ? a->x : b->x, y0 = a->y > b->y ? a->y : b->y;
    int x1 = a->x + a->glyph->w < b->x + b->glyph->w ? a->x + a->glyph->w : b->x + b->glyph->w;
    int y1 = a->y + a->glyph->h < b->y + b->glyph->h ? a->y + a->glyph->h : b->y + b->glyph->h;
    int aw, ah;
    const uint8_t *atlas = bk_font_atlas(r->font, &aw, &ah);
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++)
            if (atlas[(size_t)(a->glyph->y + y - a->y) * (size_t)aw + (size_t)(a->glyph->x + x - a->x)] &&
                atlas[(size_t)(b->glyph->y + y - b->y) * (size_t)aw + (size_t)(b->glyph->x + x - b->x)])
                return 1;
    return 0;
}

/* Whether the glyphs may be composed on the CPU (see above): each inked
 * pixel on the layer's background (layer_plain: rows that are it whole),
 * inked by no other glyph, in no row of rows or extra (the frame's other
 * parts; extra may be NULL). */
static int text_fits(bk_render *r, const bk_draw_glyph *g, size_t n, const uint8_t *rows,
                     const uint8_t *extra)
{
    if (!r->text_cpu || !r->levels_ok || !r->layer_rgba ||
        r->layer_rgba_gen != bk_gl_layer_generation(r->gl) || r->plain_gen != r->layer_rgba_gen)
        return 0;
    int aw, ah;
    const uint8_t *atlas = bk_font_atlas(r->font, &aw, &ah);
    size_t w = (size_t)r->width;
    for (size_t k = 0; k < n; k++) {
        int i0, i1, j0, j1;
        glyph_clip(r, &g[k], &i0, &i1, &j0, &j1);
        if (memcmp(&g[k].colour, &r->pal.ink, sizeof g[k].colour) != 0)
            return 0;
        for (int j = j0; j < j1; j++) {
            size_t y = (size_t)(g[k].y + j);
            if (rows[y] || (extra && extra[y]))
                return 0;
            if (r->layer_plain[y])
                continue;
            const uint8_t *cov = atlas + (size_t)(g[k].glyph->y + j) * (size_t)aw + (size_t)g[k].glyph->x;
            const uint8_t *lay = r->layer_rgba + 4 * ((size_t)r->height - 1 - y) * w;
            for (int i = i0; i < i1; i++)
                if (cov[i] && memcmp(lay + 4 * (size_t)(g[k].x + i), r->levels[0], 4) != 0)
                    return 0;
        }
        for (size_t m = 0; m < k; m++)
            if (boxes_meet(&g[k], &g[m]) && glyphs_share_ink(r, &g[k], &g[m]))
                return 0;
    }
    return 1;
}

/* The rows of the layer that are the background whole, once per layer. */
static void layer_plain_find(bk_render *r)
{
    size_t w = (size_t)r->width;
    for (int y = 0; y < r->height; y++) {
        const uint8_t *lay = r->layer_rgba + 4 * (size_t)(r->height - 1 - y) * w;
        size_t x = 0;
        while (x < w && memcmp(lay + 4 * x, r->levels[0], 4) == 0)
            x++;
        r->layer_plain[y] = x == w;
    }
    r->plain_gen = r->layer_rgba_gen;
}

/* The glyphs the frame kept apart: composed on the CPU when they fit, else
 * put in the batch in their order. */
static int text_settle(const scene *c, const uint8_t *extra, bk_err *err)
{
    bk_render *r = c->r;
    size_t n;
    const bk_draw_glyph *g = bk_draw_glyphs(r->draw, &n);
    if (n == 0)
        return 0;
    if (r->text_cpu && r->levels_ok) {   /* what text_fits looks at, up to date */
        if (layer_rgba_get(r, err) != 0)
            return -1;
        if (r->plain_gen != r->layer_rgba_gen)
            layer_plain_find(r);
    }
    if (!text_fits(r, g, n, bk_draw_rows(r->draw), extra)) {
        bk_draw_glyphs_draw(r->draw);
        return 0;
    }
    if (bk_grow((void **)&r->text, &r->text_cap, n, sizeof *r->text, err, "render: the frame's text") != 0)
        return -1;
    memcpy(r->text, g, n * sizeof *g);
    r->text_n = n;
    for (size_t k = 0; k < n; k++)
        for (int y = g[k].y; y < g[k].y + g[k].glyph->h; y++)
            if (y >= 0 && y < r->height)
                r->text_rows[y] = 1;
    return 0;   /* the kept glyphs are dropped at the next bk_draw_begin */
}

/* ---- the trace's settled curve in the layer ---------------------------- */

/* With the run's sealed history on its own axes (the trace's fixed parts in
 * the layer), what a frame draws of the curves left of a column is what
 * every later frame draws there (bk_trace_settled): the layer keeps it, so a
 * frame changes only the rows of the newest stretch, the marker and the
 * dots there. The base (bk_gl_base_save) keeps the layer without it. Right
 * of the layer's edge a frame restores the rows its trace parts reach from
 * the base and draws every trace part that reaches there, in the order of
 * the whole drawing, limited to those columns (a scissor): the pixels are
 * the ones the whole drawing gives. Left of the edge the layer has them.
 * The rest of the frame does not reach the trace's rows (else the frame
 * draws every trace part over the base, in one pass with the rest, as the
 * whole-frame path does).
 *
 * The layer takes the curve at every closed bin, so a frame draws only the
 * newest parts. A new generation of the layer makes every frame copy read
 * it whole and the frames pipeline compress it again: with a generation at
 * each closed bin (66 in paper-slow) that cost more than the parts it
 * saved. So the generation changes more rarely, and until it does every
 * frame draws the rows the curve changed in the layer (gen_rows). */
enum {
    CURVE_ADVANCE_PX = 24,    /* a new generation once the edge is this far past the last one's */
    CURVE_ADVANCE_ROWS = 40,  /* or once those rows and the newest parts' come to more than this */
};

static int rows_count(const uint8_t *rows, int h)
{
    int n = 0;
    for (int y = 0; y < h; y++)
        n += rows[y] != 0;
    return n;
}

static int rows_meet(const uint8_t *a, const uint8_t *b, int h)
{
    for (int y = 0; y < h; y++)
        if (a[y] && b[y])
            return 1;
    return 0;
}

/* The rows of the trace a frame with the curve in the layer draws, into rows_x. */
static const uint8_t *trace_rows(bk_render *r)
{
    for (int y = 0; y < r->height; y++)
        r->rows_x[y] = r->rows_new[y] | r->gen_rows[y];
    return r->rows_x;
}

static int col_of(float x, int w) { return x < 0.0f ? 0 : x > (float)w ? w : (int)x; }

typedef struct base_rect {
    int to_layer, x0;
} base_rect;

static int base_copy_span(bk_render *r, int y0, int y1, void *arg)
{
    const base_rect *b = arg;
    bk_gl_base_copy_rect(r->gl, b->to_layer, b->x0, y0, r->width, y1);
    return 0;
}

/* The layer takes the curve settled at n samples, edge its new edge: right
 * of the old edge it is restored from the base and the settled parts drawn
 * again there. n below what the layer has (a frame before the layer's)
 * puts the base back whole. With new_gen the layer's generation changes
 * (every copy of a frame and the encoders' reference take the layer again);
 * else the rows changed join gen_rows, which every frame draws until then. */
static int curve_settle(const scene *c, const bk_trace_style *st, size_t n, float edge, int new_gen, bk_err *err)
{
    bk_render *r = c->r;
    const char *uname;
    double unit = bk_force_unit(c->fs.max_N, &uname);
    int back = n < r->curve_n;
    new_gen |= back;
    float from = r->curve_n && !back ? r->curve_edge : -INFINITY;
    bk_draw_begin(r->tdraw);
    if (back) {
        memset(r->rows_new, 1, (size_t)r->height);
        memset(r->curve_rows, 0, (size_t)r->height);
    } else {
        bk_trace_draw_settled(trace_of(r), r->tdraw, r->font, st, n, unit, uname, from,
                              back ? NULL : &r->curve_from);
        memcpy(r->rows_new, bk_draw_rows(r->tdraw), (size_t)r->height);
        for (int y = 0; y < r->height; y++)
            r->curve_rows[y] |= r->rows_new[y];
    }
    if ((new_gen ? bk_gl_layer_bind(r->gl, err) : bk_gl_layer_bind_same(r->gl, err)) != 0)
        return bk_err_prefix(err, "render: static layer");
    base_rect b = { 1, col_of(from, r->width) };
    rows_each(r, r->rows_new, NULL, base_copy_span, &b);
    bk_gl_scissor(r->gl, b.x0, 0, r->width, r->height);
    int rc = bk_draw_flush(r->tdraw, err);
    bk_gl_scissor_off(r->gl);
    bk_gl_bind(r->gl);
    r->curve_n = back ? 0 : n;
    r->curve_edge = back ? -INFINITY : edge;
    r->curve_from = bk_trace_resume_at(trace_of(r), st, r->curve_edge);
    r->new_recorded = 0;
    if (new_gen) {
        r->rows_ok = 0;   /* the drawing FBO has the old layer in its rows */
        memset(r->gen_rows, 0, (size_t)r->height);
        r->gen_edge = r->curve_edge;
    } else {   /* and in these, which this frame takes from the layer */
        for (int y = 0; y < r->height; y++)
            r->gen_rows[y] |= r->rows_new[y];
    }
    return rc != 0 ? bk_err_prefix(err, "render: static layer") : 0;
}

/* Records the trace parts that reach columns right of the layer's edge,
 * into r->rows_new their rows. */
static void curve_new_record(const scene *c, const bk_trace_style *st)
{
    bk_render *r = c->r;
    const char *uname;
    double unit = bk_force_unit(c->fs.max_N, &uname);
    bk_draw_begin(r->tdraw);
    bk_trace_draw_moving_from(trace_of(r), r->tdraw, r->font, st, c->s->t_s, unit, uname, r->curve_edge,
                              &r->curve_from);
    memcpy(r->rows_new, bk_draw_rows(r->tdraw), (size_t)r->height);
    r->new_recorded = 1;
}

/* The frame with the curve in the layer: the trace's new parts (in tdraw)
 * and the rest (in draw) are recorded first; the rows of both and the last
 * frame's come from the layer, the new parts' rows right of the edge from
 * the base; then the new parts are drawn, limited to those columns, and the
 * rest: the new parts' lines and discs with the rest's own (bk_draw_absorb,
 * which saves two changes of program a frame), what is left of them (the
 * label) after the rest, under a scissor. The two share no row, so their
 * order does not matter. Should the rest reach the trace's rows, the whole
 * trace is drawn with the rest in one pass over the base instead. */
static int curve_frame_draw(const scene *c, bk_err *err)
{
    bk_render *r = c->r;
    bk_draw *d = r->draw;
    int h = r->height;
    bk_trace_style st = trace_style(c);
    float edge;
    r->new_recorded = 0;
    size_t n = bk_trace_settled(trace_of(r), &st, c->s->t_s, &r->curve_from, &edge);
    if (n < r->curve_n && curve_settle(c, &st, n, edge, 1, err) != 0)
        return -1;
    if (n > r->curve_n) {
        int new_gen = r->curve_n == 0 || edge - r->gen_edge >= (float)(CURVE_ADVANCE_PX * c->z);
        if (!new_gen) {
            curve_new_record(c, &st);
            new_gen = rows_count(trace_rows(r), h) > CURVE_ADVANCE_ROWS;
        }
        if (curve_settle(c, &st, n, edge, new_gen, err) != 0)
            return -1;
    }
    int apart = r->curve_n > 0;
    if (apart && !r->new_recorded)
        curve_new_record(c, &st);
    bk_draw_begin(d);
    bk_draw_text_apart(d, r->text_cpu);
    int rc = moving_record(c, 1, 0);
    bk_draw_text_apart(d, 0);
    if (rc != 0)
        return bk_err_nomem(err, "the force trace");
    const uint8_t *rows = bk_draw_rows(d), *trows = bk_draw_rows_apart(d);
    if (apart && (rows_meet(rows, r->curve_rows, h) || rows_meet(rows, r->rows_new, h) ||
                  rows_meet(trows, r->curve_rows, h) || rows_meet(trows, r->rows_new, h)))
        apart = 0;
    if (!apart) {   /* one pass, all of the trace over the base, the text in GL before the trace's */
        bk_draw_glyphs_draw(d);
        trace_draw(c, BK_TRACE_MOVING);
    } else if (text_settle(c, trace_rows(r), err) != 0) {
        return -1;
    }
    rows = bk_draw_rows(d);
    uint8_t *mark = r->rows_trace;   /* the frame's rows */
    for (int y = 0; y < h; y++)
        mark[y] = rows[y] || (apart && r->rows_new[y]) || r->gen_rows[y];
    if (r->rows_ok)
        rows_each(r, mark, r->rows, layer_copy_span, NULL);
    else
        bk_gl_layer_copy(r->gl);
    r->rows_ok = 0;
    base_rect b = { 0, apart ? col_of(r->curve_edge, r->width) : 0 };
    if (apart) {
        rows_each(r, r->rows_new, NULL, base_copy_span, &b);
        if (bk_draw_absorb(d, r->tdraw, (float)b.x0) != 0)
            return bk_err_nomem(err, "the force trace");
    } else if (r->curve_n > 0) {
        rows_each(r, rows, NULL, base_copy_span, &b);
    }
    if (bk_draw_flush(d, err) != 0)
        return bk_err_prefix(err, "render");
    if (apart && bk_draw_pending(r->tdraw)) {   /* what the rest's commands could not take */
        bk_gl_scissor(r->gl, b.x0, 0, r->width, h);
        rc = bk_draw_flush(r->tdraw, err);
        bk_gl_scissor_off(r->gl);
        if (rc != 0)
            return bk_err_prefix(err, "render");
    }
    memcpy(r->rows, mark, (size_t)h);
    r->rows_ok = 1;
    return 0;
}

/* The dirty-rows frame: the moving parts are recorded first, so the rows
 * they reach are known before GL draws anything; only those rows, and the
 * rows the last frame drew in, are restored from the layer. Every
 * primitive's fragments lie in its rows, so
 * the other rows already hold the layer, and the frame is the full-copy
 * frame's pixel for pixel (tests/test_render_dirty.c compares the two). */
static int frame_dirty_draw(const scene *c, bk_err *err)
{
    bk_render *r = c->r;
    if (r->trace && r->layer_trace_fixed && r->base_ok)
        return curve_frame_draw(c, err);
    bk_draw_begin(r->draw);
    bk_draw_text_apart(r->draw, r->text_cpu);
    int rc = moving_record(c, 1, 1);
    bk_draw_text_apart(r->draw, 0);
    if (rc != 0)
        return bk_err_nomem(err, "the force trace");
    if (text_settle(c, NULL, err) != 0)
        return -1;
    const uint8_t *rows = bk_draw_rows(r->draw);
    if (r->rows_ok)
        rows_each(r, rows, r->rows, layer_copy_span, NULL);
    else
        bk_gl_layer_copy(r->gl);
    r->rows_ok = 0;
    if (bk_draw_flush(r->draw, err) != 0)
        return bk_err_prefix(err, "render");
    memcpy(r->rows, rows, (size_t)r->height);
    r->rows_ok = 1;
    return 0;
}

int bk_render_frame(bk_render *r, const bk_snapshot *s, double run_force_max_N, bk_err *err)
{
    return bk_render_frame_ahead(r, s, run_force_max_N, NULL, err) < 0 ? -1 : 0;
}

int bk_render_frame_ahead(bk_render *r, const bk_snapshot *s, double run_force_max_N,
                          const bk_render_ribbon *ahead, bk_err *err)
{
    if (s->n_beads < 2)
        return bk_err_set(err, "render: a snapshot needs at least 2 beads, got %zu", s->n_beads);
    int built;
    const bk_render_ribbon *fr = ribbon_for(r, s, run_force_max_N, ahead, &built, err);
    if (!fr)
        return -1;
    scene c = { r, s, placement_of(r, s), force_scale_of(r, s, run_force_max_N), r->z,
                r->o.margin_px * r->z, bk_font_ascent_px(r->font), bk_font_descent_px(r->font), fr };
    if (r->text_n > 0) {   /* the last frame's CPU text is gone with it */
        r->text_n = 0;
        memset(r->text_rows, 0, (size_t)r->height);
    }
    /* What no snapshot changes (the background, the scale bars, the colour
     * bar with its ticks and labels) is drawn once into the static layer,
     * and again only when the colour scale changes; each frame starts from
     * a copy of it. The copy is exact, and those parts are drawn onto the
     * background either way, so a frame is the same to the byte as one
     * drawn whole, except where a moving part overlaps a static one: there
     * the moving part is now on top (it was below the bars before). */
    int cached = r->cache && (r->o.scalebars || r->o.colorbar);
    const bk_trace *lt = cached ? trace_layer_source(r) : NULL;
    if (cached && !(r->layer_ok && force_scale_same(&r->layer_fs, &c.fs) && r->layer_trace == lt)) {
        r->layer_ok = 0;
        if (bk_gl_layer_bind(r->gl, err) != 0)
            return bk_err_prefix(err, "render");
        background_draw(&c);
        if (r->o.scalebars)
            scalebars_draw(&c);
        if (r->o.colorbar)
            colorbar_draw(&c);
        r->layer_trace = lt;
        r->layer_trace_fixed = lt && trace_draw(&c, BK_TRACE_FIXED);
        if (bk_draw_flush(r->draw, err) != 0)
            return bk_err_prefix(err, "render: static layer");
        /* the base keeps it so while the trace's curve is added to it */
        r->base_ok = r->layer_trace_fixed && bk_gl_base_save(r->gl, err) == 0;
        if (r->base_ok && !r->tdraw &&
            (!(r->tdraw = bk_draw_alloc(r->width, r->height, err)) ||
             bk_draw_font_set(r->tdraw, r->font, err) != 0))
            r->base_ok = 0;
        if (r->layer_trace_fixed && !r->base_ok)
            return bk_err_prefix(err, "render: static layer");
        r->curve_n = 0;
        r->curve_edge = -INFINITY;
        r->curve_from = (bk_trace_resume){ 0, 0 };
        memset(r->curve_rows, 0, (size_t)r->height);
        memset(r->gen_rows, 0, (size_t)r->height);
        r->gen_edge = -INFINITY;
        r->layer_fs = c.fs;
        r->layer_ok = 1;
        r->rows_ok = 0;   /* the drawing FBO has the old layer in its rows */
    }
    bk_gl_bind(r->gl);
    if (cached && r->dirty && r->text_cpu && !r->levels_ok) {
        /* drawn in the drawing target, which the frame then takes whole from the layer */
        if (bk_draw_text_levels(r->draw, r->pal.ink, r->pal.background, r->levels, err) != 0)
            return bk_err_prefix(err, "render");
        r->levels_ok = 1;
        r->rows_ok = 0;
    }
    if (cached && r->dirty)
        return frame_dirty_draw(&c, err) < 0 ? -1 : built;
    r->rows_ok = 0;
    if (cached) {
        if (r->curve_n > 0)   /* the layer has the trace's curve too: start without it */
            bk_gl_base_copy_rect(r->gl, 0, 0, 0, r->width, r->height);
        else
            bk_gl_layer_copy(r->gl);
        bk_draw_begin(r->draw);
    } else {
        background_draw(&c);
    }
    if (moving_record(&c, cached, 1) != 0)
        return bk_err_nomem(err, "the force trace");
    if (bk_draw_flush(r->draw, err) != 0)
        return bk_err_prefix(err, "render");
    return built;
}

/* Everything the renderer keeps from one frame for the next, dropped: the
 * layer is drawn again (a new generation), the drawing target taken whole
 * from it, the text levels measured again. The next frame's own checks
 * would mostly redraw what the warm-up left (its force scale and history
 * are its own), but the layer's history is known by its address, which a
 * later one may reuse once the warm-up's is freed. */
static void render_forget(bk_render *r)
{
    r->layer_ok = 0;
    r->layer_trace = NULL;
    r->layer_trace_fixed = 0;
    r->base_ok = 0;
    r->curve_n = 0;
    r->new_recorded = 0;
    r->rows_ok = 0;
    r->levels_ok = 0;
    r->text_n = 0;
    memset(r->text_rows, 0, (size_t)r->height);
}

/* The shape fills 60 % of the frame's width whatever the scale, bends by a
 * tenth of its length, and its tensions run from -1 to 1 of the scale: the
 * ribbon then has pixels of every kind the shaders tell apart (edges,
 * joints, outline). */
int bk_render_warm(bk_render *r, size_t n_beads, bk_err *err)
{
    if (n_beads < 2)
        return bk_err_set(err, "render: a warm-up needs at least 2 beads, got %zu", n_beads);
    bk_snapshot *s = bk_snapshot_alloc(n_beads);
    bk_trace *tr = r->trace ? bk_trace_alloc() : NULL;
    if (!s || (r->trace && !tr)) {
        bk_snapshot_free(s);
        bk_trace_free(tr);
        return bk_err_nomem(err, "render: the warm-up");
    }
    double L_m = 0.6 * r->width / px_per_m_of(&r->o, r->z), fmax_N = 1.0;
    size_t N = n_beads - 1;
    for (size_t i = 0; i <= N; i++) {
        double u = (double)i / (double)N;
        s->r_m[2 * i] = u * L_m;
        s->r_m[2 * i + 1] = 0.1 * L_m * sin(2.0 * M_PI * u) / r->o.exaggeration;
        if (i < N)
            s->tension_N[i] = fmax_N * cos(M_PI * u);
    }
    s->t_s = 1.0;
    s->force0_N[0] = s->forceN_N[0] = 0.5 * fmax_N;
    s->has_kappa = 1;
    s->n_inflect = 2;
    s->inflect_m[0] = 0.25 * L_m, s->inflect_m[1] = s->r_m[2 * (N / 4) + 1];
    s->inflect_m[2] = 0.75 * L_m, s->inflect_m[3] = s->r_m[2 * (3 * N / 4) + 1];
    s->kappaL = 6.0;
    s->kappaL_se = 0.1;
    const bk_trace *run = r->trace_run;
    int rc = 0;
    if (tr) {   /* a sealed history of two samples, as the pipeline's runs have */
        s->t_s = 0.0;
        rc = bk_trace_push(tr, s);
        s->t_s = 1.0;
        if (rc == 0)
            rc = bk_trace_push(tr, s);
        bk_trace_seal(tr);
        r->trace_run = tr;
    }
    if (rc != 0)
        rc = bk_err_nomem(err, "render: the warm-up's trace");
    else
        rc = bk_render_frame(r, s, fmax_N, err);
    if (rc == 0)
        rc = bk_gl_check("render warm-up", err);
    r->trace_run = run;
    render_forget(r);
    bk_snapshot_free(s);
    bk_trace_free(tr);
    return rc;
}

/* The static layer for encoders that reuse its rows (see bk_png_ref). */
unsigned long bk_render_layer_generation(const bk_render *r)
{
    return r->cache && r->layer_ok ? bk_gl_layer_generation(r->gl) : 0;
}

int bk_render_layer_read_rgba_raw(bk_render *r, uint8_t *rgba, bk_err *err)
{
    return bk_gl_layer_read_rgba_raw(r->gl, rgba, err);
}

/* ---- the CPU copy of the frames --------------------------------------- */

bk_render_copy *bk_render_copy_alloc(int width_px, int height_px)
{
    if (width_px < 1 || height_px < 1)
        return NULL;
    /* one block: the record, then its pixels and its row flags */
    size_t px = (size_t)4 * (size_t)width_px * (size_t)height_px;
    bk_render_copy *c = malloc(sizeof *c + px + (size_t)height_px);
    if (!c)
        return NULL;
    *c = (bk_render_copy){.width = width_px, .height = height_px, .rgba = (uint8_t *)(c + 1)};
    c->changed = c->rgba + px;
    return c;
}

void bk_render_copy_free(bk_render_copy *c) { free(c); }

typedef struct span_read {
    bk_render_copy *c;
    bk_err *err;
} span_read;

static int read_span(bk_render *r, int y0, int y1, void *arg)
{
    span_read *a = arg;
    return bk_gl_read_rgba_raw_rows(r->gl, a->c->rgba, y0, y1, a->err);
}

static int layer_rgba_get(bk_render *r, bk_err *err)
{
    unsigned long gen = bk_gl_layer_generation(r->gl);
    if (r->layer_rgba_gen == gen)
        return 0;
    if (!r->layer_rgba &&
        !(r->layer_rgba = bk_malloc_n((size_t)r->width * (size_t)r->height, 4, err, "render: static layer")))
        return -1;
    if (bk_gl_layer_read_rgba_raw(r->gl, r->layer_rgba, err) != 0)
        return -1;
    r->layer_rgba_gen = gen;
    return 0;
}

/* A row the copy holds from an earlier frame but the last frame left as
 * the layer comes from the layer's own copy (a memcpy, not a read back). */
int bk_render_copy_update(bk_render *r, bk_render_copy *c, bk_err *err)
{
    if (c->width != r->width || c->height != r->height)
        return bk_err_set(err, "render: a %dx%d frame copy for %dx%d frames", c->width, c->height,
                          r->width, r->height);
    unsigned long gen = r->rows_ok ? bk_render_layer_generation(r) : 0;
    size_t h = (size_t)r->height, row4 = (size_t)4 * (size_t)r->width;
    if (gen == 0 || c->gen != gen) {
        if (bk_render_read_rgba_raw(r, c->rgba, err) != 0)
            return -1;
        for (size_t y = 0; y < h; y++)
            c->changed[y] = gen == 0 || r->rows[y] || r->text_rows[y];
        c->gen = gen;
        return 0;
    }
    if (layer_rgba_get(r, err) != 0)
        return -1;
    span_read a = { c, err };
    if (rows_each(r, r->rows, NULL, read_span, &a) != 0)
        return -1;
    /* rows GL did not draw are the layer's, with the CPU text over them */
    for (size_t y = 0; y < h; y++)
        if ((c->changed[y] || r->text_rows[y]) && !r->rows[y])
            memcpy(c->rgba + (h - 1 - y) * row4, r->layer_rgba + (h - 1 - y) * row4, row4);
    text_paste(r, c->rgba, 4, 1);
    for (size_t y = 0; y < h; y++)
        c->changed[y] = r->rows[y] || r->text_rows[y];
    return 0;
}

const uint8_t *bk_render_layer_rgba(bk_render *r, bk_err *err)
{
    return layer_rgba_get(r, err) == 0 ? r->layer_rgba : NULL;
}
