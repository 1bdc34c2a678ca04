/* trace: the live force trace of a movie frame, an inset plot of the two
 * clamp loads (and kappa L) against time so far, with a cursor at the
 * frame's time. It keeps the history of the frames it was shown, so a
 * frame depends only on the snapshots before it, in order. */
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
} bk_trace_style;

bk_trace *bk_trace_alloc(void);
void bk_trace_free(bk_trace *t);

/* Appends a snapshot's time, clamp loads and kappa L (times must increase). */
int bk_trace_push(bk_trace *t, const bk_snapshot *s);

/* Draws the inset for the latest pushed snapshot. unit_N scales the force
 * labels (1e-3 for mN) and unit_name names it. */
void bk_trace_draw(bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st, double unit_N,
                   const char *unit_name);

#endif
