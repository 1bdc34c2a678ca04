/* figure: owns the cairo figure (surface per format, temporary file and
 * rename), its options table, the panels with their series, texts, images,
 * legends and insets, and their layout and drawing. Tick arithmetic lives
 * in figure_ticks.c. */
#include "plot/figure.h"

#include "plot/cairo_dl.h"   /* cairo through dlopen: loaded at the first figure */

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BK_OPTION_STRUCT bk_fig_opts
const bk_option bk_fig_option_table[] = {
#include "plot/figure_options.def"
};
const size_t bk_fig_option_count = sizeof bk_fig_option_table / sizeof bk_fig_option_table[0];

const unsigned bk_fig_palette[8] = {BK_FIG_BLACK, BK_FIG_VERMILLION, BK_FIG_GREEN, BK_FIG_PURPLE,
                                    BK_FIG_SKYBLUE, BK_FIG_ORANGE, BK_FIG_GREY, BK_FIG_YELLOW};

int bk_fig_opts_defaults(bk_fig_opts *o, bk_err *err)
{
    return bk_options_defaults(bk_fig_option_table, bk_fig_option_count, o, err);
}

const char *bk_fig_format_ext(int format)
{
    return format == BK_FIG_SVG ? "svg" : format == BK_FIG_PNG ? "png" : "pdf";
}

#define MAX_AXES 32
#define INK 0x1a1a1a

typedef struct series {
    int dots, yaxis;
    double *x, *y, *y2;   /* y2: a band's upper edge, NULL otherwise */
    double opacity;
    size_t n;
    bk_fig_style st;
    char label[128];
} series;

typedef struct note {
    double x, y, size_pt;
    unsigned rgb;
    char anchor[4];
    char markup[128];
} note;

typedef struct axis {
    int used, scale, autoscale;
    double lo, hi;
    char label[128];
    bk_fig_ticks ticks;
} axis;

struct bk_fig_axes {
    bk_fig *fig;
    bk_fig_axes *parent, *inset;
    double box[4];               /* outer box, pt */
    double plot[4];              /* plot area after layout, pt */
    double inset_frac[2];
    double legend[4];            /* w = 0: none */
    axis ax[3];
    series *s;
    size_t ns;
    note *notes;
    size_t nn;
    uint8_t *img;
    int img_w, img_h;
    int bare, frame, want_legend;
    char panel_label[160];
};

struct bk_fig {
    bk_fig_opts o;
    char path[1024], tmp[1040];
    double w_pt, h_pt;
    int w_px, h_px;
    cairo_surface_t *surf;
    cairo_t *cr;
    bk_fig_axes *axes[MAX_AXES];
    size_t n_axes;
    int finished;
};

/* ---- figure ------------------------------------------------------------ */

static cairo_surface_t *surface_create(bk_fig *f)
{
    if (f->o.format == BK_FIG_PDF) return cairo_pdf_surface_create(f->tmp, f->w_pt, f->h_pt);
    if (f->o.format == BK_FIG_SVG) return cairo_svg_surface_create(f->tmp, f->w_pt, f->h_pt);
    return cairo_image_surface_create(CAIRO_FORMAT_RGB24, f->w_px, f->h_px);
}

bk_fig *bk_fig_alloc(const char *path, const bk_fig_opts *o, double height_m, bk_err *err)
{
    if (!(o->width_m > 0) || !(height_m > 0) || o->dpi < 1) {
        bk_err_set(err, "%s: figure size %g x %g m at %ld dpi is not valid", path, o->width_m,
                   height_m, o->dpi);
        return NULL;
    }
    if (bk_cairo_load(err) != 0) {
        bk_err_prefix(err, path);
        return NULL;
    }
    bk_fig *f = bk_calloc(1, sizeof *f, err, NULL);
    if (!f) return NULL;
    f->o = *o;
    if (snprintf(f->path, sizeof f->path, "%s", path) >= (int)sizeof f->path) {
        free(f);
        bk_err_set(err, "%s: path too long", path);
        return NULL;
    }
    snprintf(f->tmp, sizeof f->tmp, "%s.tmp", path);
    f->w_pt = o->width_m * BK_FIG_PT_PER_M;
    f->h_pt = height_m * BK_FIG_PT_PER_M;
    f->w_px = (int)lround(o->width_m / 0.0254 * (double)o->dpi);
    f->h_px = (int)lround(height_m / 0.0254 * (double)o->dpi);
    f->surf = surface_create(f);
    if (cairo_surface_status(f->surf) != CAIRO_STATUS_SUCCESS) {
        bk_err_set(err, "%s: cannot create: %s", f->tmp,
                   cairo_status_to_string(cairo_surface_status(f->surf)));
        bk_fig_free(f);
        return NULL;
    }
    if (o->format == BK_FIG_PDF) {
        cairo_pdf_surface_set_metadata(f->surf, CAIRO_PDF_METADATA_CREATOR, "buckle figures");
    }
    f->cr = cairo_create(f->surf);
    if (o->format == BK_FIG_PNG) {
        /* Everything is laid out in points; pixels only scale it. */
        cairo_scale(f->cr, f->w_px / f->w_pt, f->h_px / f->h_pt);
        cairo_set_source_rgb(f->cr, 1, 1, 1);
        cairo_paint(f->cr);
    }
    return f;
}

void bk_fig_release_caches(void)
{
    if (!bk_cairo_loaded()) return;   /* nothing cached without cairo */
    cairo_debug_reset_static_data();
    FcFini();
}

double bk_fig_width_pt(const bk_fig *f) { return f->w_pt; }
double bk_fig_height_pt(const bk_fig *f) { return f->h_pt; }

static void axes_free(bk_fig_axes *a)
{
    if (!a) return;
    for (size_t i = 0; i < a->ns; i++) {
        free(a->s[i].x);
        free(a->s[i].y);
        free(a->s[i].y2);
    }
    free(a->s);
    free(a->notes);
    free(a->img);
    axes_free(a->inset);
    free(a);
}

void bk_fig_free(bk_fig *f)
{
    if (!f) return;
    if (f->cr) cairo_destroy(f->cr);
    if (f->surf) {
        cairo_surface_finish(f->surf);
        cairo_surface_destroy(f->surf);
    }
    if (!f->finished) remove(f->tmp);
    for (size_t i = 0; i < f->n_axes; i++) axes_free(f->axes[i]);
    free(f);
}

/* ---- panels and their contents ------------------------------------------ */

static bk_fig_axes *axes_new(bk_fig *f, double x, double y, double w, double h)
{
    bk_fig_axes *a = calloc(1, sizeof *a);
    if (!a) return NULL;
    a->fig = f;
    a->box[0] = x; a->box[1] = y; a->box[2] = w; a->box[3] = h;
    a->frame = 1;
    for (int i = 0; i < 3; i++) {
        a->ax[i].autoscale = 1;
        a->ax[i].lo = 0;
        a->ax[i].hi = 1;
    }
    a->ax[BK_FIG_X].used = a->ax[BK_FIG_Y].used = 1;
    return a;
}

bk_fig_axes *bk_fig_axes_add(bk_fig *f, double x_pt, double y_pt, double w_pt, double h_pt)
{
    if (f->n_axes >= MAX_AXES) return NULL;
    bk_fig_axes *a = axes_new(f, x_pt, y_pt, w_pt, h_pt);
    if (a) f->axes[f->n_axes++] = a;
    return a;
}

bk_fig_axes *bk_fig_inset_add(bk_fig_axes *parent, double w_frac, double h_frac)
{
    if (parent->inset) return NULL;
    bk_fig_axes *a = axes_new(parent->fig, 0, 0, 0, 0);
    if (!a) return NULL;
    a->parent = parent;
    a->inset_frac[0] = w_frac;
    a->inset_frac[1] = h_frac;
    a->bare = 1;
    parent->inset = a;
    return a;
}

void bk_fig_axis_set(bk_fig_axes *ax, int axis_id, int scale, double lo, double hi, const char *label)
{
    axis *a = &ax->ax[axis_id];
    a->used = 1;
    a->scale = scale;
    a->autoscale = !(lo < hi);
    if (!a->autoscale) { a->lo = lo; a->hi = hi; }
    snprintf(a->label, sizeof a->label, "%s", label ? label : "");
}

void bk_fig_axis_range(bk_fig_axes *ax, int axis_id, double lo, double hi)
{
    axis *a = &ax->ax[axis_id];
    a->used = 1;
    a->autoscale = 0;
    a->lo = lo;
    a->hi = hi;
}

void bk_fig_axes_bare(bk_fig_axes *ax, int frame) { ax->bare = 1; ax->frame = frame; }
void bk_fig_axes_legend(bk_fig_axes *ax, int on) { ax->want_legend = on; }

void bk_fig_axes_panel_label(bk_fig_axes *ax, const char *label)
{
    snprintf(ax->panel_label, sizeof ax->panel_label, "%s", label);
}

static int add_series(bk_fig_axes *ax, int dots, int yaxis, const double *x, const double *y,
                      size_t n, bk_fig_style st, const char *label)
{
    series *grown = realloc(ax->s, (ax->ns + 1) * sizeof *grown);
    if (!grown) return -1;
    ax->s = grown;
    series *s = &ax->s[ax->ns];
    memset(s, 0, sizeof *s);
    s->x = malloc((n ? n : 1) * sizeof *s->x);
    s->y = malloc((n ? n : 1) * sizeof *s->y);
    if (!s->x || !s->y) { free(s->x); free(s->y); return -1; }
    if (n) { memcpy(s->x, x, n * sizeof *x); memcpy(s->y, y, n * sizeof *y); }
    s->n = n;
    s->dots = dots;
    s->yaxis = yaxis == BK_FIG_Y2 ? BK_FIG_Y2 : BK_FIG_Y;
    s->st = st;
    if (label) snprintf(s->label, sizeof s->label, "%s", label);
    ax->ax[s->yaxis].used = 1;
    ax->ns++;
    return 0;
}

int bk_fig_line(bk_fig_axes *ax, int yaxis, const double *x, const double *y, size_t n,
                bk_fig_style st, const char *label)
{
    return add_series(ax, 0, yaxis, x, y, n, st, label);
}

int bk_fig_dots(bk_fig_axes *ax, int yaxis, const double *x, const double *y, size_t n,
                bk_fig_style st, const char *label)
{
    return add_series(ax, 1, yaxis, x, y, n, st, label);
}

int bk_fig_band(bk_fig_axes *ax, int yaxis, const double *x, const double *lo, const double *hi,
                size_t n, unsigned rgb, double opacity, const char *label)
{
    if (add_series(ax, 0, yaxis, x, lo, n, (bk_fig_style){rgb, 0, 0, 0}, label)) return -1;
    series *s = &ax->s[ax->ns - 1];
    s->y2 = malloc((n ? n : 1) * sizeof *s->y2);
    if (!s->y2) return -1;
    if (n) memcpy(s->y2, hi, n * sizeof *hi);
    s->opacity = opacity;
    return 0;
}

int bk_fig_text(bk_fig_axes *ax, double x, double y, const char *anchor, double size_pt,
                unsigned rgb, const char *markup)
{
    note *grown = realloc(ax->notes, (ax->nn + 1) * sizeof *grown);
    if (!grown) return -1;
    ax->notes = grown;
    note *t = &ax->notes[ax->nn++];
    t->x = x;
    t->y = y;
    t->size_pt = size_pt;
    t->rgb = rgb;
    snprintf(t->anchor, sizeof t->anchor, "%s", anchor ? anchor : "c");
    snprintf(t->markup, sizeof t->markup, "%s", markup);
    return 0;
}

int bk_fig_image(bk_fig_axes *ax, const uint8_t *rgb, int width_px, int height_px, size_t stride)
{
    if (width_px <= 0 || height_px <= 0) return -1;
    uint8_t *img = malloc((size_t)width_px * (size_t)height_px * 3);
    if (!img) return -1;
    for (int r = 0; r < height_px; r++)
        memcpy(img + (size_t)r * (size_t)width_px * 3, rgb + (size_t)r * stride, (size_t)width_px * 3);
    free(ax->img);
    ax->img = img;
    ax->img_w = width_px;
    ax->img_h = height_px;
    return 0;
}

/* ---- coordinates ---------------------------------------------------------- */

static double axis_t(const axis *a, double v)
{
    if (a->scale == BK_FIG_LOG) return v > 0 ? log10(v) : NAN;
    return v;
}

/* Fraction of the axis from lo to hi at v; NaN where the scale has no value. */
static double axis_frac(const axis *a, double v)
{
    double t0 = axis_t(a, a->lo), t1 = axis_t(a, a->hi);
    return (axis_t(a, v) - t0) / (t1 - t0);
}

void bk_fig_axes_map(const bk_fig_axes *ax, int yaxis, double x, double y, double *X, double *Y)
{
    const axis *ay = &ax->ax[yaxis == BK_FIG_Y2 ? BK_FIG_Y2 : BK_FIG_Y];
    *X = ax->plot[0] + axis_frac(&ax->ax[BK_FIG_X], x) * ax->plot[2];
    *Y = ax->plot[1] + ax->plot[3] - axis_frac(ay, y) * ax->plot[3];
}

void bk_fig_axes_plot_box(const bk_fig_axes *ax, double box[4]) { memcpy(box, ax->plot, 4 * sizeof *box); }
void bk_fig_axes_legend_box(const bk_fig_axes *ax, double box[4]) { memcpy(box, ax->legend, 4 * sizeof *box); }
const bk_fig_ticks *bk_fig_axes_ticks(const bk_fig_axes *ax, int axis_id) { return &ax->ax[axis_id].ticks; }

/* ---- text with sub- and superscripts ------------------------------------- */

static void set_rgb(cairo_t *cr, unsigned rgb)
{
    cairo_set_source_rgb(cr, ((rgb >> 16) & 255) / 255.0, ((rgb >> 8) & 255) / 255.0, (rgb & 255) / 255.0);
}

/* Walks markup in runs of plain, _{sub} and ^{sup} text: measures (draw = 0)
 * or shows each run at the baseline (x, y). Returns the advance width. */
static double markup_run(cairo_t *cr, const char *m, double size, double x, double y, int draw)
{
    double adv = 0;
    char buf[128];
    while (*m) {
        double sz = size, dy = 0;
        size_t n;
        if ((m[0] == '_' || m[0] == '^') && m[1] == '{') {
            const char *end = strchr(m + 2, '}');
            if (!end) end = m + strlen(m);
            sz = size * BK_FIG_SCRIPT_SCALE;
            dy = m[0] == '^' ? -0.42 * size : 0.2 * size;
            n = (size_t)(end - (m + 2));
            if (n >= sizeof buf) n = sizeof buf - 1;
            memcpy(buf, m + 2, n);
            m = *end ? end + 1 : end;
        } else {
            n = 0;
            while (m[n] && !((m[n] == '_' || m[n] == '^') && m[n + 1] == '{') && n < sizeof buf - 1) n++;
            memcpy(buf, m, n);
            m += n;
        }
        buf[n] = 0;
        cairo_set_font_size(cr, sz);
        cairo_text_extents_t e;
        cairo_text_extents(cr, buf, &e);
        if (draw) {
            cairo_move_to(cr, x + adv, y + dy);
            cairo_show_text(cr, buf);
        }
        adv += e.x_advance;
    }
    return adv;
}

static double markup_width(cairo_t *cr, const char *m, double size)
{
    return markup_run(cr, m, size, 0, 0, 0);
}

/* Draws markup with the point (x, y) on the anchor's side of its box; the
 * box is the cap height tall (0.73 em in DejaVu Sans). */
static void markup_anchored(cairo_t *cr, const char *m, double size, double x, double y,
                            const char *anchor)
{
    double w = markup_width(cr, m, size), h = 0.73 * size;
    double x0 = x - w / 2, yb = y + h / 2;
    if (strchr(anchor, 'w')) x0 = x;
    if (strchr(anchor, 'e')) x0 = x - w;
    if (strchr(anchor, 'n')) yb = y + h;
    if (strchr(anchor, 's')) yb = y;
    markup_run(cr, m, size, x0, yb, 1);
}

/* ---- layout ------------------------------------------------------------- */

static double tick_pt(const bk_fig *f) { return f->o.font_pt * BK_FIG_TICK_SCALE; }
static double pad_pt(const bk_fig *f) { return 0.4 * f->o.font_pt; }

static void data_range(const bk_fig_axes *a, int axis_id, double *lo, double *hi)
{
    int logs = a->ax[axis_id].scale == BK_FIG_LOG;
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t i = 0; i < a->ns; i++) {
        const series *s = &a->s[i];
        if (axis_id != BK_FIG_X && s->yaxis != axis_id) continue;
        for (int edge = 0; edge < (s->y2 ? 2 : 1); edge++) {
            const double *ys = edge ? s->y2 : s->y, *v = axis_id == BK_FIG_X ? s->x : ys;
            for (size_t j = 0; j < s->n; j++) {
                if (!isfinite(v[j]) || (logs && v[j] <= 0)) continue;
                if (!isfinite(s->x[j]) || !isfinite(ys[j])) continue;
                if (v[j] < *lo) *lo = v[j];
                if (v[j] > *hi) *hi = v[j];
            }
        }
    }
    if (*lo > *hi) { *lo = logs ? 0.1 : 0; *hi = 1; }
}

static int tick_target(double len_pt, double per_tick_pt)
{
    int t = (int)(len_pt / per_tick_pt);
    return t < 3 ? 3 : t > 8 ? 8 : t;
}

static void axis_ticks(axis *a, double len_pt, double per_tick_pt)
{
    /* Decade labels are short and evenly spaced: they can sit closer. */
    int target = tick_target(len_pt, a->scale == BK_FIG_LOG ? 0.7 * per_tick_pt : per_tick_pt);
    double lo = a->lo < a->hi ? a->lo : a->hi, hi = a->lo < a->hi ? a->hi : a->lo;
    if (a->scale == BK_FIG_LOG) bk_fig_ticks_log(lo, hi, target, &a->ticks);
    else bk_fig_ticks_linear(lo, hi, target, &a->ticks);
}

static void autoscale(bk_fig_axes *a, int axis_id, double len_pt, double per_tick_pt)
{
    axis *x = &a->ax[axis_id];
    if (!x->used || !x->autoscale) return;
    data_range(a, axis_id, &x->lo, &x->hi);
    /* Keep dots off the frame; a range that starts at about zero starts at zero. */
    if (x->scale == BK_FIG_LINEAR) {
        double span = x->hi - x->lo, lo = x->lo;
        x->lo -= 0.02 * span;
        x->hi += 0.02 * span;
        if (lo >= 0 && x->lo < 0) x->lo = 0;
        if (lo < 0 && lo > -0.01 * span) x->lo = 0;
    }
    bk_fig_nice_range(&x->lo, &x->hi, x->scale == BK_FIG_LOG, tick_target(len_pt, per_tick_pt));
}

static double max_label_width(cairo_t *cr, const axis *a, double size)
{
    double w = 0;
    for (size_t i = 0; i < a->ticks.n; i++) {
        double lw = markup_width(cr, a->ticks.label[i], size);
        if (lw > w) w = lw;
    }
    return w;
}

/* Plot area from the outer box: room for tick labels and axis labels. */
static void layout_plot(bk_fig_axes *a)
{
    bk_fig *f = a->fig;
    cairo_t *cr = f->cr;
    double ts = tick_pt(f), fs = f->o.font_pt, pad = pad_pt(f);
    if (a->bare) {
        memcpy(a->plot, a->box, sizeof a->plot);
        return;
    }
    /* Ticks depend on the plot size and the margins on the tick labels:
     * two passes settle it. */
    double l = 0, r = pad, t = pad + ts * 0.5, b = 0;
    if (a->panel_label[0]) t = fs * 1.9;
    for (int pass = 0; pass < 2; pass++) {
        double pw = a->box[2] - l - r, ph = a->box[3] - t - b;
        axis_ticks(&a->ax[BK_FIG_X], pw, 42);
        axis_ticks(&a->ax[BK_FIG_Y], ph, 26);
        if (a->ax[BK_FIG_Y2].used) axis_ticks(&a->ax[BK_FIG_Y2], ph, 26);
        int xlog = a->ax[BK_FIG_X].scale == BK_FIG_LOG;
        b = pad + ts * (xlog ? 1.5 : 0.8) + pad + (a->ax[BK_FIG_X].label[0] ? fs + pad : 0);
        l = pad + max_label_width(cr, &a->ax[BK_FIG_Y], ts) + pad + (a->ax[BK_FIG_Y].label[0] ? fs + pad : 0);
        if (a->ax[BK_FIG_Y2].used)
            r = pad + max_label_width(cr, &a->ax[BK_FIG_Y2], ts) + pad + (a->ax[BK_FIG_Y2].label[0] ? fs + pad : 0);
        else if (a->ax[BK_FIG_X].ticks.n)
            r = fmax(pad, 0.5 * markup_width(cr, a->ax[BK_FIG_X].ticks.label[a->ax[BK_FIG_X].ticks.n - 1], ts) + 1);
    }
    a->plot[0] = a->box[0] + l;
    a->plot[1] = a->box[1] + t;
    a->plot[2] = a->box[2] - l - r;
    a->plot[3] = a->box[3] - t - b;
}

/* Page points of every data point and of points every ~2 pt along lines:
 * what a legend or an inset must not cover. */
typedef struct cloud { double *p; size_t n, cap; } cloud;

static void cloud_add(cloud *c, double X, double Y)
{
    if (!isfinite(X) || !isfinite(Y)) return;
    if (c->n == c->cap) {
        size_t cap = c->cap ? 2 * c->cap : 1024;
        double *g = realloc(c->p, 2 * cap * sizeof *g);
        if (!g) return;
        c->p = g;
        c->cap = cap;
    }
    c->p[2 * c->n] = X;
    c->p[2 * c->n + 1] = Y;
    c->n++;
}

static void cloud_series(const bk_fig_axes *a, const series *s, const double *ys, cloud *c)
{
    double pX = NAN, pY = NAN;
    for (size_t j = 0; j < s->n; j++) {
        double X, Y;
        bk_fig_axes_map(a, s->yaxis, s->x[j], ys[j], &X, &Y);
        cloud_add(c, X, Y);
        if (!s->dots && isfinite(pX) && isfinite(X)) {
            double d = hypot(X - pX, Y - pY);
            int k = (int)fmin(d / 2.0, 2000);
            for (int q = 1; q < k; q++) cloud_add(c, pX + (X - pX) * q / k, pY + (Y - pY) * q / k);
        }
        pX = X;
        pY = Y;
    }
}

/* A band counts by its edges and by vertical lines between them. */
static void cloud_band(const bk_fig_axes *a, const series *s, cloud *c)
{
    cloud_series(a, s, s->y, c);
    cloud_series(a, s, s->y2, c);
    for (size_t j = 0; j < s->n; j++) {
        double X, Y0, Y1;
        bk_fig_axes_map(a, s->yaxis, s->x[j], s->y[j], &X, &Y0);
        bk_fig_axes_map(a, s->yaxis, s->x[j], s->y2[j], &X, &Y1);
        int k = (int)fmin(fabs(Y1 - Y0) / 2.0, 2000);
        for (int q = 1; q < k; q++) cloud_add(c, X, Y0 + (Y1 - Y0) * q / k);
    }
}

static void cloud_fill(const bk_fig_axes *a, cloud *c)
{
    c->n = 0;
    for (size_t i = 0; i < a->ns; i++) {
        if (a->s[i].y2) cloud_band(a, &a->s[i], c);
        else cloud_series(a, &a->s[i], a->s[i].y, c);
    }
}

static int rect_hits(const double r[4], const double o[4])
{
    return o[2] > 0 && r[0] < o[0] + o[2] && o[0] < r[0] + r[2] && r[1] < o[1] + o[3] && o[1] < r[1] + r[3];
}

/* Number of cloud points within margin of the rectangle. */
static size_t rect_cover(const cloud *c, const double r[4], double margin)
{
    size_t k = 0;
    for (size_t i = 0; i < c->n; i++) {
        double X = c->p[2 * i], Y = c->p[2 * i + 1];
        if (X > r[0] - margin && X < r[0] + r[2] + margin && Y > r[1] - margin && Y < r[1] + r[3] + margin) k++;
    }
    return k;
}

/* Tries the corners, then the edge middles, of the plot area for a w x h
 * box clear of the data and of avoid; returns the number of points covered
 * by the best one. */
static size_t place_box(const bk_fig_axes *a, const cloud *c, double w, double h,
                        const double avoid[4], double out[4])
{
    static const double fx[8] = {0, 1, 1, 0, 0.5, 0.5, 0, 1}, fy[8] = {0, 0, 1, 1, 0, 1, 0.5, 0.5};
    double m = pad_pt(a->fig), best_cover = INFINITY;
    for (int k = 0; k < 8; k++) {
        double r[4] = {a->plot[0] + m + fx[k] * (a->plot[2] - w - 2 * m),
                       a->plot[1] + m + fy[k] * (a->plot[3] - h - 2 * m), w, h};
        double cover = (double)rect_cover(c, r, 1.5) + (rect_hits(r, avoid) ? 1e9 : 0);
        if (cover < best_cover) {
            best_cover = cover;
            memcpy(out, r, 4 * sizeof *out);
            if (cover == 0) break;
        }
    }
    return (size_t)best_cover;
}

static double legend_row_pt(const bk_fig *f) { return tick_pt(f) * 1.3; }
static double legend_sample_pt(const bk_fig *f) { return tick_pt(f) * 2.0; }

static void legend_size(const bk_fig_axes *a, double *w, double *h)
{
    bk_fig *f = a->fig;
    double ts = tick_pt(f), wmax = 0;
    size_t rows = 0;
    for (size_t i = 0; i < a->ns; i++) {
        if (!a->s[i].label[0]) continue;
        double lw = markup_width(f->cr, a->s[i].label, ts);
        if (lw > wmax) wmax = lw;
        rows++;
    }
    *w = rows ? legend_sample_pt(f) + 0.4 * ts + wmax : 0;
    *h = (double)rows * legend_row_pt(f);
}

/* Extends the automatic y axes upward, giving free space at the top. */
static int grow_headroom(bk_fig_axes *a)
{
    int grown = 0;
    for (int k = BK_FIG_Y; k <= BK_FIG_Y2; k++) {
        axis *y = &a->ax[k];
        if (!y->used || !y->autoscale) continue;
        if (y->scale == BK_FIG_LOG) y->hi *= 10;
        else {
            double hi = y->hi + 0.3 * (y->hi - y->lo);
            bk_fig_nice_range(&y->lo, &hi, 0, 5);
            y->hi = hi;
        }
        grown = 1;
    }
    return grown;
}

/* The inset, then the legend, each clear of the data, growing the y range
 * when no corner is free. */
static void place_overlays(bk_fig_axes *a)
{
    double lw = 0, lh = 0, none[4] = {0, 0, 0, 0};
    if (a->want_legend) legend_size(a, &lw, &lh);
    if (!a->inset && !(lw > 0)) return;
    cloud c = {0};
    for (int attempt = 0; attempt < 6; attempt++) {
        layout_plot(a);
        cloud_fill(a, &c);
        size_t bad = 0;
        if (a->inset) {
            bk_fig_axes *in = a->inset;
            bad += place_box(a, &c, in->inset_frac[0] * a->plot[2], in->inset_frac[1] * a->plot[3], none, in->box);
        }
        if (lw > 0) bad += place_box(a, &c, lw, lh, a->inset ? a->inset->box : none, a->legend);
        if (bad == 0 || !grow_headroom(a)) break;
    }
    free(c.p);
}

static void layout(bk_fig_axes *a)
{
    layout_plot(a);
    autoscale(a, BK_FIG_X, a->plot[2], 42);
    autoscale(a, BK_FIG_Y, a->plot[3], 26);
    autoscale(a, BK_FIG_Y2, a->plot[3], 26);
    layout_plot(a);
    place_overlays(a);
    if (a->inset) {
        bk_fig_axes *in = a->inset;
        autoscale(in, BK_FIG_X, in->box[2], 42);
        autoscale(in, BK_FIG_Y, in->box[3], 26);
        layout_plot(in);
    }
}

/* ---- drawing --------------------------------------------------------- */

static void set_style(cairo_t *cr, const bk_fig *f, const bk_fig_style *st)
{
    double w = st->width_pt > 0 ? st->width_pt : f->o.line_pt;
    set_rgb(cr, st->rgb);
    cairo_set_line_width(cr, w);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr, st->dash == BK_FIG_DOTTED ? CAIRO_LINE_CAP_ROUND : CAIRO_LINE_CAP_BUTT);
    double dashed[2] = {3.5 * w + 1.5, 2.0 * w + 1.0}, dotted[2] = {0.01, 2.2 * w};
    if (st->dash == BK_FIG_DASHED) cairo_set_dash(cr, dashed, 2, 0);
    else if (st->dash == BK_FIG_DOTTED) cairo_set_dash(cr, dotted, 2, 0);
    else cairo_set_dash(cr, NULL, 0, 0);
}

static void draw_series(const bk_fig_axes *a, const series *s)
{
    cairo_t *cr = a->fig->cr;
    set_style(cr, a->fig, &s->st);
    cairo_new_path(cr);
    int pen = 0;
    double r = s->st.dot_pt > 0 ? s->st.dot_pt : 1.1, lastX = NAN, lastY = NAN;
    for (size_t j = 0; j < s->n; j++) {
        double X, Y;
        bk_fig_axes_map(a, s->yaxis, s->x[j], s->y[j], &X, &Y);
        if (!isfinite(X) || !isfinite(Y)) { pen = 0; continue; }
        if (s->dots) {
            /* A dot on top of the last one adds bytes, not ink. */
            if (hypot(X - lastX, Y - lastY) < 0.3 * r) continue;
            lastX = X;
            lastY = Y;
            cairo_new_sub_path(cr);
            cairo_arc(cr, X, Y, r, 0, 2 * M_PI);
            cairo_close_path(cr);
        } else if (pen) cairo_line_to(cr, X, Y);
        else { cairo_move_to(cr, X, Y); pen = 1; }
    }
    if (s->dots) cairo_fill(cr);
    else cairo_stroke(cr);
}

static void draw_band(const bk_fig_axes *a, const series *s)
{
    cairo_t *cr = a->fig->cr;
    unsigned c = s->st.rgb;
    cairo_set_source_rgba(cr, ((c >> 16) & 255) / 255.0, ((c >> 8) & 255) / 255.0, (c & 255) / 255.0, s->opacity);
    cairo_new_path(cr);
    int started = 0;
    for (int back = 0; back < 2; back++)
        for (size_t k = 0; k < s->n; k++) {
            size_t j = back ? s->n - 1 - k : k;
            double X, Y;
            bk_fig_axes_map(a, s->yaxis, s->x[j], back ? s->y[j] : s->y2[j], &X, &Y);
            if (!isfinite(X) || !isfinite(Y)) continue;
            if (started) cairo_line_to(cr, X, Y);
            else { cairo_move_to(cr, X, Y); started = 1; }
        }
    cairo_close_path(cr);
    cairo_fill(cr);
}

static void draw_image(const bk_fig_axes *a)
{
    cairo_t *cr = a->fig->cr;
    cairo_surface_t *img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, a->img_w, a->img_h);
    if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) { cairo_surface_destroy(img); return; }
    cairo_surface_flush(img);
    unsigned char *dst = cairo_image_surface_get_data(img);
    int stride = cairo_image_surface_get_stride(img);
    for (int r = 0; r < a->img_h; r++)
        for (int c = 0; c < a->img_w; c++) {
            const uint8_t *p = a->img + ((size_t)r * (size_t)a->img_w + (size_t)c) * 3;
            uint32_t v = (uint32_t)p[0] << 16 | (uint32_t)p[1] << 8 | p[2];
            memcpy(dst + (size_t)r * (size_t)stride + 4 * (size_t)c, &v, 4);
        }
    cairo_surface_mark_dirty(img);
    cairo_save(cr);
    cairo_rectangle(cr, a->plot[0], a->plot[1], a->plot[2], a->plot[3]);
    cairo_clip(cr);
    cairo_translate(cr, a->plot[0], a->plot[1]);
    cairo_scale(cr, a->plot[2] / a->img_w, a->plot[3] / a->img_h);
    cairo_set_source_surface(cr, img, 0, 0);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
    cairo_paint(cr);
    cairo_restore(cr);
    cairo_surface_destroy(img);
}

static void draw_tick(cairo_t *cr, double X0, double Y0, double dX, double dY)
{
    cairo_move_to(cr, X0, Y0);
    cairo_line_to(cr, X0 + dX, Y0 + dY);
    cairo_stroke(cr);
}

/* Inward ticks on all four sides (mirrored where there is no second axis),
 * labels on the bottom, left and, with Y2, right. */
static void draw_x_axis(const bk_fig_axes *a)
{
    bk_fig *f = a->fig;
    cairo_t *cr = f->cr;
    const axis *x = &a->ax[BK_FIG_X];
    double ts = tick_pt(f), pad = pad_pt(f), len = 0.35 * f->o.font_pt;
    double top = a->plot[1], bot = a->plot[1] + a->plot[3];
    for (size_t i = 0; i < x->ticks.n; i++) {
        double X = a->plot[0] + axis_frac(x, x->ticks.v[i]) * a->plot[2];
        draw_tick(cr, X, bot, 0, -len);
        draw_tick(cr, X, top, 0, len);
        /* Exponents rise above the cap height: log labels sit lower, clear of
         * the end labels of the y axes. */
        markup_anchored(cr, x->ticks.label[i], ts, X, bot + pad + (x->scale == BK_FIG_LOG ? 0.35 * ts : 0), "n");
    }
    for (size_t i = 0; i < x->ticks.n_minor; i++) {
        double X = a->plot[0] + axis_frac(x, x->ticks.minor[i]) * a->plot[2];
        draw_tick(cr, X, bot, 0, -0.55 * len);
        draw_tick(cr, X, top, 0, 0.55 * len);
    }
    if (x->label[0]) {
        double yb = a->box[1] + a->box[3] - pad;
        double w = markup_width(cr, x->label, f->o.font_pt);
        markup_run(cr, x->label, f->o.font_pt, a->plot[0] + a->plot[2] / 2 - w / 2, yb - 0.2 * f->o.font_pt, 1);
    }
}

static void draw_y_axis(const bk_fig_axes *a, int id)
{
    bk_fig *f = a->fig;
    cairo_t *cr = f->cr;
    const axis *y = &a->ax[id];
    int right = id == BK_FIG_Y2, mirror = !a->ax[BK_FIG_Y2].used;
    double ts = tick_pt(f), pad = pad_pt(f), len = 0.35 * f->o.font_pt;
    double left = a->plot[0], rgt = a->plot[0] + a->plot[2], edge = right ? rgt : left, dir = right ? -1 : 1;
    for (int minor = 0; minor < 2; minor++) {
        size_t n = minor ? y->ticks.n_minor : y->ticks.n;
        for (size_t i = 0; i < n; i++) {
            double v = minor ? y->ticks.minor[i] : y->ticks.v[i], l = minor ? 0.55 * len : len;
            double Y = a->plot[1] + a->plot[3] - axis_frac(y, v) * a->plot[3];
            draw_tick(cr, edge, Y, dir * l, 0);
            if (mirror) draw_tick(cr, rgt, Y, -l, 0);
            if (!minor) markup_anchored(cr, y->ticks.label[i], ts, edge - dir * pad, Y, right ? "w" : "e");
        }
    }
    if (!y->label[0]) return;
    double w = markup_width(cr, y->label, f->o.font_pt);
    double Xb = right ? a->box[0] + a->box[2] - pad - 0.8 * f->o.font_pt : a->box[0] + pad + 0.8 * f->o.font_pt;
    cairo_save(cr);
    cairo_translate(cr, Xb, a->plot[1] + a->plot[3] / 2);
    cairo_rotate(cr, right ? M_PI / 2 : -M_PI / 2);
    markup_run(cr, y->label, f->o.font_pt, -w / 2, 0, 1);
    cairo_restore(cr);
}

static void draw_frame(const bk_fig_axes *a, unsigned rgb, double width)
{
    cairo_t *cr = a->fig->cr;
    set_rgb(cr, rgb);
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_set_line_width(cr, width);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_MITER);
    cairo_rectangle(cr, a->plot[0], a->plot[1], a->plot[2], a->plot[3]);
    cairo_stroke(cr);
}

static void draw_legend(const bk_fig_axes *a)
{
    bk_fig *f = a->fig;
    cairo_t *cr = f->cr;
    double ts = tick_pt(f), row = legend_row_pt(f), sw = legend_sample_pt(f);
    double X = a->legend[0], Y = a->legend[1] + row / 2;
    for (size_t i = 0; i < a->ns; i++) {
        const series *s = &a->s[i];
        if (!s->label[0]) continue;
        set_style(cr, f, &s->st);
        if (s->y2) {
            unsigned c = s->st.rgb;
            cairo_set_source_rgba(cr, ((c >> 16) & 255) / 255.0, ((c >> 8) & 255) / 255.0, (c & 255) / 255.0, s->opacity);
            cairo_rectangle(cr, X, Y - 0.35 * ts, sw, 0.7 * ts);
            cairo_fill(cr);
        } else if (s->dots) {
            /* the text before leaves a current point: without a new path the
             * arc would begin with a line from it (a stray hairline) */
            cairo_new_path(cr);
            cairo_arc(cr, X + sw / 2, Y, s->st.dot_pt > 0 ? s->st.dot_pt : 1.1, 0, 2 * M_PI);
            cairo_fill(cr);
        } else draw_tick(cr, X, Y, sw, 0);
        set_rgb(cr, INK);
        markup_anchored(cr, s->label, ts, X + sw + 0.4 * ts, Y, "w");
        Y += row;
    }
}

static void draw_notes(const bk_fig_axes *a)
{
    cairo_t *cr = a->fig->cr;
    for (size_t i = 0; i < a->nn; i++) {
        const note *t = &a->notes[i];
        double X, Y;
        bk_fig_axes_map(a, BK_FIG_Y, t->x, t->y, &X, &Y);
        set_rgb(cr, t->rgb);
        markup_anchored(cr, t->markup, t->size_pt > 0 ? t->size_pt : tick_pt(a->fig), X, Y, t->anchor);
    }
}

static void draw_panel_label(const bk_fig_axes *a)
{
    if (!a->panel_label[0]) return;
    cairo_t *cr = a->fig->cr;
    set_rgb(cr, INK);
    double fs = a->fig->o.font_pt;
    if (a->bare) markup_run(cr, a->panel_label, fs, a->plot[0] + 0.4 * fs, a->plot[1] + 1.1 * fs, 1);
    else markup_run(cr, a->panel_label, fs, a->box[0], a->box[1] + 0.9 * fs, 1);
}

static void draw_axes(const bk_fig_axes *a)
{
    bk_fig *f = a->fig;
    cairo_t *cr = f->cr;
    cairo_select_font_face(cr, BK_FIG_FONT, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    if (a->parent) {
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_rectangle(cr, a->plot[0], a->plot[1], a->plot[2], a->plot[3]);
        cairo_fill(cr);
    }
    if (a->img) draw_image(a);
    cairo_save(cr);
    cairo_rectangle(cr, a->plot[0], a->plot[1], a->plot[2], a->plot[3]);
    cairo_clip(cr);
    for (size_t i = 0; i < a->ns; i++)
        if (a->s[i].y2) draw_band(a, &a->s[i]);
    for (size_t i = 0; i < a->ns; i++)
        if (!a->s[i].y2) draw_series(a, &a->s[i]);
    cairo_restore(cr);
    draw_notes(a);
    if (a->frame) draw_frame(a, a->parent ? 0x777777 : INK, a->parent ? 0.4 : 0.6);
    if (!a->bare) {
        set_rgb(cr, INK);
        cairo_set_line_width(cr, 0.5);
        cairo_set_dash(cr, NULL, 0, 0);
        draw_x_axis(a);
        draw_y_axis(a, BK_FIG_Y);
        if (a->ax[BK_FIG_Y2].used) draw_y_axis(a, BK_FIG_Y2);
    }
    if (a->legend[2] > 0) draw_legend(a);
    draw_panel_label(a);
    if (a->inset) draw_axes(a->inset);
}

int bk_fig_finish(bk_fig *f, bk_err *err)
{
    cairo_select_font_face(f->cr, BK_FIG_FONT, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    for (size_t i = 0; i < f->n_axes; i++) {
        layout(f->axes[i]);
        draw_axes(f->axes[i]);
    }
    cairo_status_t st = cairo_status(f->cr);
    if (st == CAIRO_STATUS_SUCCESS && f->o.format == BK_FIG_PNG) st = cairo_surface_write_to_png(f->surf, f->tmp);
    cairo_destroy(f->cr);
    f->cr = NULL;
    cairo_surface_finish(f->surf);
    if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(f->surf);
    cairo_surface_destroy(f->surf);
    f->surf = NULL;
    if (st != CAIRO_STATUS_SUCCESS) {
        remove(f->tmp);
        return bk_err_set(err, "%s: %s", f->path, cairo_status_to_string(st));
    }
    if (rename(f->tmp, f->path) < 0) return bk_err_set(err, "%s: %s", f->path, strerror(errno));
    f->finished = 1;
    return 0;
}
