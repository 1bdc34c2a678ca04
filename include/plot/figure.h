/* figure: publication plots through cairo (PDF, SVG, PNG): figures sized for
 * a journal column, panels with linear or log axes, "nice" ticks and whole
 * decades, a colour-blind-safe palette (Okabe & Ito), legends and insets
 * placed where they cover no data, panel labels a), b), ..., images (camera
 * or rendered frames) as panel backgrounds, and DejaVu Sans text with simple
 * sub/superscripts ("P_{c}", "10^{-3}").
 *
 * Retained mode: series and texts are copied into the panel as they are
 * added, and everything is laid out and drawn by bk_fig_finish, because
 * autoscaling and legend placement need all the data first.
 *
 * Lengths on the page are in points (pt, 1/72 inch) with y down from the
 * top-left corner of the figure: an SVG's user units, so a test can read
 * the plotted positions back. Each series is drawn as ONE cairo path in its
 * own colour (lines: stroked polyline, broken at NaN; dots: one filled
 * circle sub-path per point, starting at angle 0, skipping a dot that would
 * sit within 0.3 radii of the one drawn before it), with no transform. */
#ifndef BK_PLOT_FIGURE_H
#define BK_PLOT_FIGURE_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"
#include "base/option.h"

#define BK_FIG_PT_PER_M (72.0 / 0.0254)
/* The two journal column widths. */
#define BK_FIG_COLUMN_1_M 0.086
#define BK_FIG_COLUMN_2_M 0.178
/* Tick labels and legend text use font_pt times this; axis labels font_pt;
 * exponents and subscripts BK_FIG_SCRIPT_SCALE times their base size. */
#define BK_FIG_TICK_SCALE 0.875
#define BK_FIG_SCRIPT_SCALE 0.7
#define BK_FIG_FONT "DejaVu Sans"

typedef enum { BK_FIG_PDF = 0, BK_FIG_SVG = 1, BK_FIG_PNG = 2 } bk_fig_format;

typedef struct bk_fig_opts {
#define BK_OPTION_MEMBERS
#include "plot/figure_options.def"
} bk_fig_opts;

extern const bk_option bk_fig_option_table[];
extern const size_t bk_fig_option_count;
int bk_fig_opts_defaults(bk_fig_opts *o, bk_err *err);
/* "pdf", "svg", "png": the file name extension of a format. */
const char *bk_fig_format_ext(int format);

/* Okabe & Ito (2008), distinguishable with every common colour-vision deficiency. */
enum {
    BK_FIG_BLACK = 0x000000, BK_FIG_ORANGE = 0xE69F00, BK_FIG_SKYBLUE = 0x56B4E9,
    BK_FIG_GREEN = 0x009E73, BK_FIG_YELLOW = 0xF0E442, BK_FIG_BLUE = 0x0072B2,
    BK_FIG_VERMILLION = 0xD55E00, BK_FIG_PURPLE = 0xCC79A7, BK_FIG_GREY = 0x999999
};
/* The eight colours in the order a figure's runs take them; blue is left
 * out, for the theory curves drawn beside them. */
extern const unsigned bk_fig_palette[8];

/* ---- ticks (pure functions, exposed for tests) ------------------------- */

#define BK_FIG_MAX_TICKS 48
typedef struct bk_fig_ticks {
    size_t n;                          /* major ticks, ascending */
    double v[BK_FIG_MAX_TICKS];
    char label[BK_FIG_MAX_TICKS][32];  /* markup, e.g. "0.5", "\u22122", "10^{\u22123}" */
    size_t n_minor;
    double minor[4 * BK_FIG_MAX_TICKS];
} bk_fig_ticks;

/* The step of about `target` intervals over [lo, hi]: 1, 2 or 5 times a power of ten. */
double bk_fig_nice_step(double lo, double hi, int target);
/* Linear ticks: multiples of the nice step inside [lo, hi] (with rounding slack). */
void bk_fig_ticks_linear(double lo, double hi, int target, bk_fig_ticks *t);
/* Log ticks, 0 < lo < hi: every decade inside (or every 2nd, 3rd, ... when
 * there are too many), minor ticks at 2..9 x 10^k; a range of under about
 * one decade falls back to linear-style labels at 1, 2, 5 x 10^k. */
void bk_fig_ticks_log(double lo, double hi, int target, bk_fig_ticks *t);
/* Widens [*lo, *hi] to tick multiples (linear) or whole decades (log). */
void bk_fig_nice_range(double *lo, double *hi, int log_scale, int target);

/* ---- figures, panels and series ---------------------------------------- */

typedef struct bk_fig bk_fig;
typedef struct bk_fig_axes bk_fig_axes;

typedef enum { BK_FIG_X = 0, BK_FIG_Y = 1, BK_FIG_Y2 = 2 } bk_fig_axis_id;
typedef enum { BK_FIG_LINEAR = 0, BK_FIG_LOG = 1 } bk_fig_scale;
typedef enum { BK_FIG_SOLID = 0, BK_FIG_DASHED = 1, BK_FIG_DOTTED = 2 } bk_fig_dash;

typedef struct bk_fig_style {
    unsigned rgb;       /* 0xRRGGBB */
    double width_pt;    /* line width; 0: the figure's line_pt */
    int dash;           /* bk_fig_dash */
    double dot_pt;      /* dots: radius; 0: 1.1 pt */
} bk_fig_style;

/* Opens path.tmp (written whole by bk_fig_finish, then renamed to path) for a
 * figure of the options' width and the given height on paper. */
bk_fig *bk_fig_alloc(const char *path, const bk_fig_opts *o, double height_m, bk_err *err);
/* Lays out and draws every panel, writes the file and renames it into place. */
int bk_fig_finish(bk_fig *f, bk_err *err);
/* Frees; an unfinished figure's temporary file is removed. */
void bk_fig_free(bk_fig *f);
/* Releases cairo's and fontconfig's process-wide font caches, so a leak
 * checker sees only real leaks. Only when no figure (nor any other cairo
 * object) is alive, e.g. at the end of a command; later figures still work. */
void bk_fig_release_caches(void);
double bk_fig_width_pt(const bk_fig *f);
double bk_fig_height_pt(const bk_fig *f);

/* A panel occupying the box (x, y, w, h) in pt from the figure's top-left;
 * tick labels and axis labels are drawn inside the box. NULL on no memory. */
bk_fig_axes *bk_fig_axes_add(bk_fig *f, double x_pt, double y_pt, double w_pt, double h_pt);
/* An inset of w x h (fractions of the parent's plot area), placed at finish
 * where it covers neither data nor the legend; drawn with a thin frame and
 * no ticks. */
bk_fig_axes *bk_fig_inset_add(bk_fig_axes *parent, double w_frac, double h_frac);

/* An axis: scale, range (lo >= hi: automatic from the data, widened to nice
 * values; an explicit range may be reversed, lo > hi with auto = 0) and a
 * label in markup, with its unit, e.g. "t (s)". */
void bk_fig_axis_set(bk_fig_axes *ax, int axis, int scale, double lo, double hi, const char *label);
/* Fixed range, also reversed (lo > hi), no automatic widening. */
void bk_fig_axis_range(bk_fig_axes *ax, int axis, double lo, double hi);
/* No ticks and labels on any axis (images, insets); the frame is kept if frame. */
void bk_fig_axes_bare(bk_fig_axes *ax, int frame);
void bk_fig_axes_panel_label(bk_fig_axes *ax, const char *label);
void bk_fig_axes_legend(bk_fig_axes *ax, int on);

/* Series against X and Y or Y2 (yaxis). NaN (and, on log axes, values <= 0)
 * break a line and skip a dot. label NULL: not in the legend. */
int bk_fig_line(bk_fig_axes *ax, int yaxis, const double *x, const double *y, size_t n,
                bk_fig_style st, const char *label);
int bk_fig_dots(bk_fig_axes *ax, int yaxis, const double *x, const double *y, size_t n,
                bk_fig_style st, const char *label);
/* A band between lo[i] and hi[i] over x[i] (e.g. an ensemble's quantiles),
 * filled in rgb at the given opacity (0..1) under the lines and dots: one
 * closed path along hi then back along lo. Points with a NaN are skipped. */
int bk_fig_band(bk_fig_axes *ax, int yaxis, const double *x, const double *lo, const double *hi,
                size_t n, unsigned rgb, double opacity, const char *label);
/* Text at data point (x, y) of X/Y, anchor one of "c n s e w ne nw se sw"
 * (the side of the text the point is on), size 0: tick size. */
int bk_fig_text(bk_fig_axes *ax, double x, double y, const char *anchor, double size_pt,
                unsigned rgb, const char *markup);
/* An RGB8 image (rows top-down, stride bytes apart) filling the plot area,
 * under the data. Copied. */
int bk_fig_image(bk_fig_axes *ax, const uint8_t *rgb, int width_px, int height_px, size_t stride);

/* After bk_fig_finish: page position (pt) of a data point, and the plot
 * area and legend box (x, y, w, h in pt; legend w = 0 when none). */
void bk_fig_axes_map(const bk_fig_axes *ax, int yaxis, double x, double y, double *X, double *Y);
void bk_fig_axes_plot_box(const bk_fig_axes *ax, double box[4]);
void bk_fig_axes_legend_box(const bk_fig_axes *ax, double box[4]);
const bk_fig_ticks *bk_fig_axes_ticks(const bk_fig_axes *ax, int axis);

#endif
