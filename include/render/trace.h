/* trace: the live force trace of a movie frame, an inset plot of the two
 * clamp loads (and kappa L) against time so far, with a cursor at the
 * frame's time. Its history is either the frames it was shown (a frame then
 * depends only on the snapshots before it, in order) or, sealed, every
 * output of a whole run pushed before the first frame: then each frame
 * draws the history up to its own time on axes fixed for the run (the run's
 * peak load and t_end), so the peak is the run's, not the frames', and a
 * frame drawn alone (--frames-at) is the movie's frame of that time. */
#ifndef BK_RENDER_TRACE_H
#define BK_RENDER_TRACE_H

#include <stddef.h>

#include "physics/snapshot.h"
#include "render/draw.h"
#include "render/font.h"

typedef struct bk_trace bk_trace;

typedef struct bk_trace_style {
    float x0, y0, x1, y1;        /* the plot box, px (y down) */
    double t_max_s;              /* right end of the time axis; 0: the next 1-2-5 value above t */
    int kappa;                   /* also kappa L, as dots on a right-hand scale */
    float line_px;               /* data line width */
    bk_rgba ink, moving, fixed, kappa_col;
    int target_h_px;             /* rows of the drawing target (as bk_draw_rows counts them) */
} bk_trace_style;

bk_trace *bk_trace_alloc(void);
void bk_trace_free(bk_trace *t);

/* Appends a snapshot's time, clamp loads and kappa L (times must increase). */
int bk_trace_push(bk_trace *t, const bk_snapshot *s);

/* The history is complete (a whole run): the axes are fixed from it. */
void bk_trace_seal(bk_trace *t);
int bk_trace_sealed(const bk_trace *t);

/* The largest clamp load |P| in the history, N. */
double bk_trace_peak_N(const bk_trace *t);

/* Draws the inset at time now_s: the history up to now_s, a marker at
 * now_s (a tick across the time axis, a dot at each curve's latest point). The decimation to a point per 3 px keeps each bin's smallest and
 * largest load, so no peak is lost. unit_N scales the force labels (1e-3
 * for mN) and unit_name names it. */
void bk_trace_draw(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st, double now_s,
                   double unit_N, const char *unit_name);

/* The inset's parts: the fixed ones (the axes, the time labels below the
 * box and the legend above it) and the moving ones (the curves, the
 * cursor, the kappa dots and the load label inside the box, which the
 * curves may cross). bk_trace_draw draws both. The fixed parts are the
 * same in every frame when bk_trace_fixed says so (a sealed history on
 * the run's own time axis): then they may be drawn once, into the static
 * layer. */
enum { BK_TRACE_FIXED = 1, BK_TRACE_MOVING = 2 };
int bk_trace_fixed(const bk_trace *t, const bk_trace_style *st);
void bk_trace_draw_parts(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st,
                         double now_s, double unit_N, const char *unit_name, int parts);

/* A fixed trace drawn at a later time draws the same over the columns
 * left of some column: each bin closed by a later sample stays as it is.
 * bk_trace_settled gives how many samples are settled at now_s (0 unless
 * bk_trace_fixed), and the first column that a drawing at now_s or later
 * may draw differently from bk_trace_draw_settled of that many (-inf when
 * none are). bk_trace_draw_settled draws the moving parts of those
 * samples that every later drawing draws the same (not the marker, nor the
 * kappa dot forced at the latest sample); bk_trace_draw_moving_from the
 * moving parts of the drawing at now_s. Both draw only the parts that can
 * reach columns x >= x_from_px, in the order of the whole drawing, so
 * over pixels restored to the fixed parts alone and limited to those
 * columns, they give those pixels as the whole drawing does. */

/* Where those walk from (each walks the history from its start otherwise):
 * a sample that starts a bin and the sample after a kappa dot, both in
 * every drawing of the fixed trace, before which nothing reaches columns
 * x >= x_px. NULL or {0, 0}: the start. */
typedef struct bk_trace_resume {
    size_t bin, dot;
} bk_trace_resume;
bk_trace_resume bk_trace_resume_at(const bk_trace *t, const bk_trace_style *st, float x_px);

size_t bk_trace_settled(const bk_trace *t, const bk_trace_style *st, double now_s, const bk_trace_resume *from,
                        float *edge_px);
void bk_trace_draw_settled(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st,
                           size_t n_settled, double unit_N, const char *unit_name, float x_from_px,
                           const bk_trace_resume *from);
void bk_trace_draw_moving_from(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st,
                               double now_s, double unit_N, const char *unit_name, float x_from_px,
                               const bk_trace_resume *from);

#endif
