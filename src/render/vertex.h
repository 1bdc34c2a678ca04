/* vertex: the one vertex layout every primitive's quads share (see
 * shaders/common.vert.glsl) and the writing of a quad's six vertices.
 * Private to render/: draw.c fills its batch with it, ribbon.c a ribbon's
 * block that draw.c then copies into the batch. */
#ifndef BK_RENDER_VERTEX_H
#define BK_RENDER_VERTEX_H

#include <stdint.h>
#include <string.h>

#include "render/draw.h"

/* One vertex: pos(2) p0(4) c0(4) c1(4) prm(4), near(4, ints) and adj(4). */
enum { VF = 26, VPQ = 6, V_NEAR = 18, V_ADJ = 22 };  /* floats per vertex, vertices per quad, where near and adj are */

/* How far a capsule's box reaches beyond its half width, quarter px (see
 * seg_put in draw.c). */
enum { SEG_FRINGE_Q = 3 };

/* The two triangles of a quad with corners q[0..3] (x,y, in order around
 * the quad), all six vertices sharing the same attributes; near: a ribbon
 * segment's neighbour list (first entry, entries of lower index, all
 * entries, neighbours along the ribbon: bit 0 the one before, bit 1 the
 * one after) and adj their far ends, NULL for none. */
static inline void bk_vertex_quad(float *v, const float q[8], const float p0[4], bk_rgba c0, bk_rgba c1,
                                  const float prm[4], const int32_t near[4], const float adj[4])
{
    static const int corner[VPQ] = { 0, 1, 2, 0, 2, 3 };
    static const int32_t none[4] = { 0, 0, 0, 0 };
    static const float far_none[4] = { 0, 0, 0, 0 };
    for (int i = 0; i < VPQ; i++, v += VF) {
        v[0] = q[2 * corner[i]];
        v[1] = q[2 * corner[i] + 1];
        memcpy(v + 2, p0, 4 * sizeof(float));
        v[6] = c0.r, v[7] = c0.g, v[8] = c0.b, v[9] = c0.a;
        v[10] = c1.r, v[11] = c1.g, v[12] = c1.b, v[13] = c1.a;
        memcpy(v + 14, prm, 4 * sizeof(float));
        memcpy(v + V_NEAR, near ? near : none, 4 * sizeof(int32_t));
        memcpy(v + V_ADJ, adj ? adj : far_none, 4 * sizeof(float));
    }
}

#endif
