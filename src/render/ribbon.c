/* ribbon: owns a ribbon's geometry, computed on the CPU without GL: each
 * segment's quad cut at the joints, the lists of segments across a
 * self-overlap, and what each quad's vertices carry (see
 * include/render/ribbon.h); draw.c puts it into its batch. */
#include "render/ribbon.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "base/util.h"

struct bk_ribbon {
    size_t n;            /* points of the last build, 0: none (or memory ran out) */
    bk_ribbon_seg *seg;  /* the segments' quads, what they carry */
    size_t seg_cap;
    float *near;         /* the neighbour lists: a.xy, b.xy (px) per entry, from entry 0 */
    size_t nnear, near_cap;
    struct near_work *work;   /* ribbon_near_build's scratch */
    size_t work_cap;
    size_t *pairs;       /* scratch: (i, j) pairs of segments within reach of each other */
    size_t npair, pair_cap;
    size_t *start;       /* scratch: per segment, where its list starts in list[] */
    size_t start_cap;
    size_t *list;        /* scratch: the segments' lists, one after another */
    size_t list_cap;
};

static int grow(void **p, size_t *cap, size_t need, size_t elem) { return bk_grow(p, cap, need, elem, NULL, NULL); }

bk_ribbon *bk_ribbon_alloc(void) { return calloc(1, sizeof(bk_ribbon)); }

void bk_ribbon_free(bk_ribbon *rb)
{
    if (!rb)
        return;
    free(rb->seg);
    free(rb->near);
    free(rb->work);
    free(rb->pairs);
    free(rb->start);
    free(rb->list);
    free(rb);
}

/* A ribbon's capsules overlap at the joins (and wherever the polyline comes
 * back near itself), and each pixel must be coloured once, by its nearest
 * segment. seg.frag decides that per fragment: it is given the segments
 * that can reach the pixel besides its own and drops the fragment when one
 * of them is nearer. Only a segment with pixels within reach hw + 0.5 of
 * both can compete. The two neighbours along the polyline always can: their
 * far ends go with the segment's vertices (adj). Any other segment j is on
 * segment i's list when the two come nearer than twice the reach and j
 * nearer than the reach to i's quad (with a little slack for the shader's
 * float distances): the segments across a self-overlap, none for a smooth
 * polyline. The shader reads the list from a buffer texture, which on
 * llvmpipe cost more than the two neighbours' distances themselves. One
 * pass, no depth or stencil: the ribbon had two, both writing depth, which
 * keeps llvmpipe from testing depth before it shades. */
enum { NEAR_SLACK_Q = 1 };   /* slack on twice the reach, quarter px */

typedef struct near_work {
    float x0, x1;   /* the segment's x range grown by the reach (px) */
    float y0, y1;
    size_t i;
} near_work;

static int near_work_cmp(const void *a, const void *b)
{
    const near_work *p = a, *q = b;
    return (p->x0 > q->x0) - (p->x0 < q->x0);
}

/* Squared distance from p to segment a-b. */
static double pt_seg_dist2(const double p[2], const double a[2], const double b[2])
{
    double ux = b[0] - a[0], uy = b[1] - a[1], len2 = ux * ux + uy * uy;
    double t = len2 > 0.0 ? ((p[0] - a[0]) * ux + (p[1] - a[1]) * uy) / len2 : 0.0;
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    double dx = p[0] - a[0] - t * ux, dy = p[1] - a[1] - t * uy;
    return dx * dx + dy * dy;
}

static double cross3(const double o[2], const double a[2], const double b[2])
{
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

/* Squared distance between segments a-b and c-e: 0 where they cross, else
 * the nearest of an end point to the other segment. */
static double seg_seg_dist2(const double a[2], const double b[2], const double c[2], const double e[2])
{
    double d1 = cross3(a, b, c), d2 = cross3(a, b, e), d3 = cross3(c, e, a), d4 = cross3(c, e, b);
    if (((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0)) &&
        ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0)))
        return 0.0;
    double m = pt_seg_dist2(a, c, e);
    m = fmin(m, pt_seg_dist2(b, c, e));
    m = fmin(m, pt_seg_dist2(c, a, b));
    return fmin(m, pt_seg_dist2(e, a, b));
}

/* End points of segment i of a ribbon of n points (one point: a dot). */
static void ribbon_seg(const float *xy, size_t n, size_t i, double a[2], double b[2])
{
    size_t j = n > 1 ? i + 1 : i;
    a[0] = xy[2 * i], a[1] = xy[2 * i + 1];
    b[0] = xy[2 * j], b[1] = xy[2 * j + 1];
}

/* ---- the ribbon's quads ---- */

/* The capsule boxes of a polyline overlap by about a box's length at
 * every join, so each pixel got about three fragments, of which one
 * survived. A segment can only be nearest on its side of each join, and
 * there its quad is cut, a quarter pixel beyond:
 * - on the side the polyline turns to (inner), the mitre line, where the
 *   two segments' lines are equally far;
 * - on the other (outer) side, the line through the joint perpendicular to
 *   the other segment: beyond the joint both segments are nearest at the
 *   joint itself, and which one wins that tie is the shader's to decide,
 *   so both quads keep the wedge between them.
 * Beyond these lines, and within reach of the segment, the other segment
 * is strictly nearer, provided the turn is at most 60 degrees and the other
 * segment is at least (reach) sin(turn) long; elsewhere (sharp turns, the
 * ribbon's ends, segments of length zero) the quad keeps its full box.
 * The quad's side edges lie at half a width plus 0.75, beyond every pixel
 * within reach, and the cut runs straight through the corners where the
 * lines meet them: the two lines bend away from the segment at the joint
 * (the mitre turns half as far as the perpendicular), so the straight cut
 * keeps every pixel they keep. */
enum { JOINT_MARGIN_Q = 1 };   /* how far beyond the lines the cut runs, quarter px */

/* How far past joint point v seg's quad reaches along its outward
 * direction e, at its side edges +r n (ext[0]) and -r n (ext[1]); f: the
 * other segment's direction away from v, L_other: its length, reach: the
 * farthest any pixel of the ribbon lies from its segment. Returns 0, or -1
 * when the joint is too sharp to cut. */
static int joint_cut(const double e[2], const double f[2], const double nrm[2], double L_other, double r,
                     double reach, double ext[2])
{
    double cos_t = e[0] * f[0] + e[1] * f[1], sin_t = sqrt(fmax(0.0, 1.0 - cos_t * cos_t));
    double m = 0.25 * JOINT_MARGIN_Q, nf = nrm[0] * f[0] + nrm[1] * f[1];
    if (!(cos_t >= 0.5) || !(L_other >= reach * sin_t + m))
        return -1;
    for (int k = 0; k < 2; k++) {
        double side = k == 0 ? 1.0 : -1.0, g[2] = { f[0], f[1] };
        if (side * nf > 0.0) {   /* the inner side: the mitre line's normal */
            double l = sqrt((e[0] + f[0]) * (e[0] + f[0]) + (e[1] + f[1]) * (e[1] + f[1]));
            g[0] = (e[0] + f[0]) / l, g[1] = (e[1] + f[1]) / l;
        }
        double eg = e[0] * g[0] + e[1] * g[1], ng = nrm[0] * g[0] + nrm[1] * g[1];
        ext[k] = (m - side * r * ng) / eg;
    }
    /* Each corner lies on its line, so the cut between them passes outside
     * the lines' kink at the joint. Past about 40 degrees the outer corner
     * lies beyond the box's end; a cut there that reaches farther than the
     * box on average is no saving. */
    return ext[0] + ext[1] < 2.0 * r ? 0 : -1;
}

static double unit(const double a[2], const double b[2], double u[2])
{
    double dx = b[0] - a[0], dy = b[1] - a[1], len = sqrt(dx * dx + dy * dy);   /* px: no overflow to fear, hypot is slower */
    u[0] = len > 0.0 ? dx / len : 0.0, u[1] = len > 0.0 ? dy / len : 0.0;
    return len;
}

/* The quad of segment i (corners in order, as seg_put's): its capsule box
 * with each end cut at the joint where that is safe. */
static void ribbon_quad(const float *xy, size_t n, size_t i, float hw, float q[8])
{
    size_t nseg = n > 1 ? n - 1 : 1;
    double a[2], b[2], u[2], r = hw + 0.25 * BK_SEG_FRINGE_Q, reach = hw + 0.5;
    ribbon_seg(xy, n, i, a, b);
    double L = unit(a, b, u), nrm[2] = { -u[1], u[0] };
    double ea[2] = { r, r }, eb[2] = { r, r };   /* reach past a and past b at +r n, -r n */
    if (L > 0.0) {
        double back[2] = { -u[0], -u[1] }, c[2], e[2], f[2];
        if (i > 0) {   /* joint a with segment i-1, which runs from c to a */
            ribbon_seg(xy, n, i - 1, c, e);
            double Lo = unit(a, c, f);
            if (Lo > 0.0 && joint_cut(back, f, nrm, Lo, r, reach, ea) != 0)
                ea[0] = ea[1] = r;
        }
        if (i + 1 < nseg) {   /* joint b with segment i+1, from b to e */
            ribbon_seg(xy, n, i + 1, c, e);
            double Lo = unit(b, e, f);
            if (Lo > 0.0 && joint_cut(u, f, nrm, Lo, r, reach, eb) != 0)
                eb[0] = eb[1] = r;
        }
        if (L + ea[0] + eb[0] < 0.0 || L + ea[1] + eb[1] < 0.0)   /* cuts that cross: the box */
            ea[0] = ea[1] = eb[0] = eb[1] = r;
    } else {
        u[0] = 1.0, u[1] = 0.0, nrm[0] = 0.0, nrm[1] = 1.0;
    }
    const double k[4][2] = { { -ea[0], r }, { L + eb[0], r }, { L + eb[1], -r }, { -ea[1], -r } };
    for (int j = 0; j < 4; j++) {
        q[2 * j] = (float)(a[0] + k[j][0] * u[0] + k[j][1] * nrm[0]);
        q[2 * j + 1] = (float)(a[1] + k[j][0] * u[1] + k[j][1] * nrm[1]);
    }
}

/* Whether segment c-e lies at least lim beyond one of the sides of the
 * convex quad q (a separating line): then no pixel of the quad is within
 * lim of the segment. */
static int quad_apart(const float q[8], const double c[2], const double e[2], double lim)
{
    double mx = 0.25 * (q[0] + q[2] + q[4] + q[6]), my = 0.25 * (q[1] + q[3] + q[5] + q[7]);
    for (int k = 0; k < 4; k++) {
        double px = q[2 * k], py = q[2 * k + 1], ex = q[(2 * k + 2) % 8] - px, ey = q[(2 * k + 3) % 8] - py;
        double nx = ey, ny = -ex, len = sqrt(nx * nx + ny * ny);
        if (!(len > 0.0))
            continue;
        if ((mx - px) * nx + (my - py) * ny > 0.0)   /* outward */
            nx = -nx, ny = -ny;
        double dc = ((c[0] - px) * nx + (c[1] - py) * ny) / len, de = ((e[0] - px) * nx + (e[1] - py) * ny) / len;
        if (dc >= lim && de >= lim)
            return 1;
    }
    return 0;
}

static int pair_push(bk_ribbon *d, size_t i, size_t j)
{
    if (grow((void **)&d->pairs, &d->pair_cap, 2 * (d->npair + 1), sizeof(size_t)) != 0)
        return -1;
    d->pairs[2 * d->npair] = i, d->pairs[2 * d->npair + 1] = j;
    d->npair++;
    return 0;
}

/* Fills d->start[0..nseg] and d->list so that segment i's list is
 * list[k] for k in start[i]..start[i+1]-1, in increasing order: the
 * segments nearer to segment i than twice the reach and nearer to its quad
 * (seg[].q) than the reach. Appends the lists' end points to d->near.
 * Returns the index of the first new entry, or -1 when memory ran out. */
static long ribbon_near_build(bk_ribbon *d, const float *xy, size_t n, size_t nseg, float reach)
{
    if (grow((void **)&d->work, &d->work_cap, nseg, sizeof(near_work)) != 0 ||
        grow((void **)&d->start, &d->start_cap, nseg + 1, sizeof(size_t)) != 0)
        return -1;
    float r = reach + 0.125f * NEAR_SLACK_Q;
    double lim = 2.0 * (double)r;
    for (size_t i = 0; i < nseg; i++) {
        double a[2], b[2];
        ribbon_seg(xy, n, i, a, b);
        d->work[i] = (near_work){ (float)fmin(a[0], b[0]) - r, (float)fmax(a[0], b[0]) + r,
                                  (float)fmin(a[1], b[1]) - r, (float)fmax(a[1], b[1]) + r, i };
    }
    qsort(d->work, nseg, sizeof *d->work, near_work_cmp);
    d->npair = 0;
    for (size_t k = 0; k < nseg; k++) {
        const near_work *w = &d->work[k];
        for (size_t m = k + 1; m < nseg && d->work[m].x0 <= w->x1; m++) {
            const near_work *u = &d->work[m];
            if (u->y0 > w->y1 || u->y1 < w->y0)
                continue;
            double a[2], b[2], c[2], e[2];
            ribbon_seg(xy, n, w->i, a, b);
            ribbon_seg(xy, n, u->i, c, e);
            /* Neighbours along the polyline share a point: the shader
             * always checks them, from the segment's own vertices. */
            if (w->i + 1 == u->i || u->i + 1 == w->i || !(seg_seg_dist2(a, b, c, e) < lim * lim))
                continue;
            if (!quad_apart(d->seg[w->i].q, c, e, r) && pair_push(d, w->i, u->i) != 0)
                return -1;
            if (!quad_apart(d->seg[u->i].q, a, b, r) && pair_push(d, u->i, w->i) != 0)
                return -1;
        }
    }
    /* Counting sort by the first segment of a pair, into start[]. */
    memset(d->start, 0, (nseg + 1) * sizeof(size_t));
    for (size_t k = 0; k < d->npair; k++)
        d->start[d->pairs[2 * k] + 1]++;
    for (size_t i = 0; i < nseg; i++)
        d->start[i + 1] += d->start[i];
    size_t first = d->nnear;
    if (grow((void **)&d->near, &d->near_cap, first + d->npair, 4 * sizeof(float)) != 0 ||
        grow((void **)&d->list, &d->list_cap, d->npair + nseg, sizeof(size_t)) != 0)
        return -1;
    size_t *list = d->list, *slot = d->list + d->npair;   /* slot: where segment i's next goes */
    memcpy(slot, d->start, nseg * sizeof(size_t));
    for (size_t k = 0; k < d->npair; k++)
        list[slot[d->pairs[2 * k]]++] = d->pairs[2 * k + 1];
    for (size_t i = 0; i < nseg; i++)   /* each list in increasing order: a few entries */
        for (size_t k = d->start[i] + 1; k < d->start[i + 1]; k++)
            for (size_t m = k; m > d->start[i] && list[m - 1] > list[m]; m--) {
                size_t t = list[m];
                list[m] = list[m - 1];
                list[m - 1] = t;
            }
    for (size_t k = 0; k < d->npair; k++) {
        size_t j = list[k], jb = n > 1 ? j + 1 : j;
        float *o = d->near + 4 * (first + k);
        o[0] = xy[2 * j], o[1] = xy[2 * j + 1], o[2] = xy[2 * jb], o[3] = xy[2 * jb + 1];
    }
    d->nnear = first + d->npair;
    return (long)first;
}

/* Each segment's quad, its end points and colours, its list of nearby
 * segments and its neighbours along it (seg.frag). */
int bk_ribbon_build(bk_ribbon *rb, const float *xy, const bk_rgba *colour, size_t n, float width_px,
                    float outline_px)
{
    rb->n = 0;
    rb->nnear = 0;
    if (n == 0)
        return 0;
    size_t nseg = n > 1 ? n - 1 : 1;
    float hw = 0.5f * width_px;
    if (grow((void **)&rb->seg, &rb->seg_cap, nseg, sizeof *rb->seg) != 0)
        return -1;
    for (size_t i = 0; i < nseg; i++)
        ribbon_quad(xy, n, i, hw, rb->seg[i].q);
    if (ribbon_near_build(rb, xy, n, nseg, hw + 0.5f) < 0 || rb->npair > INT32_MAX)
        return -1;
    for (size_t i = 0; i < nseg; i++) {
        size_t j = n > 1 ? i + 1 : 0, k0 = rb->start[i], k1 = rb->start[i + 1], lower = 0;
        while (k0 + lower < k1 && rb->list[k0 + lower] < i)
            lower++;
        int32_t along = (i > 0 ? 1 : 0) | (i + 1 < nseg ? 2 : 0);
        size_t before = i > 0 ? i - 1 : i, after = i + 1 < nseg ? i + 2 : j;
        bk_ribbon_seg g = {
            .p0 = { xy[2 * i], xy[2 * i + 1], xy[2 * j], xy[2 * j + 1] },
            .prm = { hw, outline_px, 0.0f, 0.0f },
            .adj = { xy[2 * before], xy[2 * before + 1], xy[2 * after], xy[2 * after + 1] },
            .c0 = colour[i],
            .c1 = colour[j],
            .near = { (int32_t)k0, (int32_t)lower, (int32_t)(k1 - k0), along },
        };
        memcpy(g.q, rb->seg[i].q, sizeof g.q);   /* the quad, from above */
        rb->seg[i] = g;
    }
    rb->n = n;
    return 0;
}

const bk_ribbon_seg *bk_ribbon_segments(const bk_ribbon *rb, size_t *n)
{
    *n = rb->n == 0 ? 0 : rb->n > 1 ? rb->n - 1 : 1;
    return rb->seg;
}

const float *bk_ribbon_near(const bk_ribbon *rb, size_t *n)
{
    *n = rb->nnear;
    return rb->near;
}
