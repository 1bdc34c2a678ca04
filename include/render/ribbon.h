/* ribbon: a ribbon's geometry built on the CPU, without GL, so that any
 * thread may build it: each segment's quad cut at the joints, the lists of
 * segments across a self-overlap and what each segment's vertices carry,
 * ready for the batch of the thread that holds the GL context
 * (bk_draw_ribbon_put). The
 * frames pipeline builds the queued frames' ribbons on the simulation's
 * thread, beside the render thread. */
#ifndef BK_RENDER_RIBBON_H
#define BK_RENDER_RIBBON_H

#include <stddef.h>
#include <stdint.h>

#include "render/draw.h"

typedef struct bk_ribbon bk_ribbon;

/* What one segment's quad carries to seg.frag (see render/draw.c): its
 * corners, its end points, colours and half width and outline (prm), its
 * list of nearby segments (first entry, entries of lower index, all
 * entries, counted from the ribbon's entry 0; neighbours along the
 * ribbon: bit 0 the one before, bit 1 the one after) and their far ends.
 * A record, not the quad's six vertices: a fifth of the bytes to hand from
 * the thread that builds it to the one that draws it. */
typedef struct bk_ribbon_seg {
    float q[8], p0[4], prm[4], adj[4];   /* px */
    bk_rgba c0, c1;
    int32_t near[4];
} bk_ribbon_seg;

bk_ribbon *bk_ribbon_alloc(void);   /* NULL when memory ran out */
void bk_ribbon_free(bk_ribbon *rb);

/* Room for n points of the ribbon's caller, *xy_px (2n floats) and
 * *colour (n), kept by the ribbon; -1 when memory ran out. */
int bk_ribbon_points(bk_ribbon *rb, size_t n, float **xy_px, bk_rgba **colour);
const float *bk_ribbon_xy(const bk_ribbon *rb);   /* those points, as the caller left them */

/* The ribbon of a polyline of n points, as bk_draw_ribbon draws it (full
 * width and outline width in px). Returns 0, or -1 when memory ran out,
 * and the ribbon is then empty. Clears the tag. */
int bk_ribbon_build(bk_ribbon *rb, const float *xy_px, const bk_rgba *colour, size_t n,
                    float width_px, float outline_px);

/* The last build's segments (*n of them, 0: none) and its neighbour lists
 * (a.xy, b.xy px an entry, *n of them). */
const bk_ribbon_seg *bk_ribbon_segments(const bk_ribbon *rb, size_t *n);
const float *bk_ribbon_near(const bk_ribbon *rb, size_t *n);

/* What the ribbon was built from, in the builder's terms (bk_render: the
 * snapshot and the force scale), so that the thread that puts it in a
 * frame can check that it belongs there: bk_ribbon_tagged is 1 when the
 * last build was tagged with exactly these values. */
enum { BK_RIBBON_TAG_N = 6 };
void bk_ribbon_tag_set(bk_ribbon *rb, const double tag[BK_RIBBON_TAG_N]);
int bk_ribbon_tagged(const bk_ribbon *rb, const double tag[BK_RIBBON_TAG_N]);

#endif
