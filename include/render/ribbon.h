/* ribbon: a ribbon's geometry, computed on the CPU without GL: each
 * segment's quad cut at the joints, the lists of segments across a
 * self-overlap and what each segment's vertices carry to seg.frag. Any
 * thread may build one (the frames pipeline builds each queued frame's on
 * the thread that queues it: bk_render_ribbon, render/frame.h); draw.c
 * puts it into its batch (bk_draw_ribbon_put, or bk_draw_ribbon, which
 * builds it first). Apart from GL it is checked against brute force
 * (tests/test_render_ribbon.c, ribbon_geometry). */
#ifndef BK_RENDER_RIBBON_H
#define BK_RENDER_RIBBON_H

#include <stddef.h>
#include <stdint.h>

#include "render/draw.h"

typedef struct bk_ribbon bk_ribbon;

/* How far the quad of a capsule (a line, a ribbon segment) reaches beyond
 * its half width, in quarter px: seg.frag gives no coverage beyond hw +
 * 0.5, and a quarter px more keeps rounding from dropping a pixel (see
 * seg_put in render/draw.c). */
enum { BK_SEG_FRINGE_Q = 3 };

/* What one segment's quad carries to seg.frag (see render/ribbon.c): its
 * corners, its end points, colours and half width and outline (prm), its
 * list of nearby segments (first entry, entries of lower index, all
 * entries, counted from the ribbon's entry 0; neighbours along the
 * ribbon: bit 0 the one before, bit 1 the one after) and their far ends.
 * draw.c writes it into the quad's six vertices. */
typedef struct bk_ribbon_seg {
    float q[8], p0[4], prm[4], adj[4];   /* px */
    bk_rgba c0, c1;
    int32_t near[4];
} bk_ribbon_seg;

bk_ribbon *bk_ribbon_alloc(void);   /* NULL when memory ran out */
void bk_ribbon_free(bk_ribbon *rb);

/* The ribbon of a polyline of n points, as bk_draw_ribbon draws it (full
 * width and outline width in px). Returns 0, or -1 when memory ran out,
 * and the ribbon is then empty. */
int bk_ribbon_build(bk_ribbon *rb, const float *xy_px, const bk_rgba *colour, size_t n,
                    float width_px, float outline_px);

/* The last build's segments (*n of them, 0: none) and its neighbour lists
 * (a.xy, b.xy px an entry, *n of them). */
const bk_ribbon_seg *bk_ribbon_segments(const bk_ribbon *rb, size_t *n);
const float *bk_ribbon_near(const bk_ribbon *rb, size_t *n);

#endif
