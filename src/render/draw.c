/* draw: owns the shader programs, the one vertex layout and stream buffer
 * shared by every primitive, the batch being built, and the font texture. */
#include "render/draw.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/gl.h"
#include "render/glfn.h"

/* One vertex: pos(2) p0(4) c0(4) c1(4) prm(4), near(4, ints) and adj(4),
 * see shaders/common.vert.glsl. */
enum { VF = 26, VPQ = 6, V_NEAR = 18, V_ADJ = 22 };  /* floats per vertex, vertices per quad, where near and adj are */

typedef enum { K_NONE, K_SEG, K_DISC, K_RECT, K_IMAGE, K_TEXT, K_COUNT } kind;

typedef struct prog {
    GLuint id;
    GLint u_size, u_outline, u_tex, u_mode, u_near;
} prog;

/* A recorded draw: vertices first..first+count of the frame's one buffer.
 * Recording the whole frame and uploading it once matters on llvmpipe:
 * rewriting a buffer that a queued draw still reads forces the rasteriser
 * to finish the frame so far, which cost about 0.3 ms per batch. */
typedef struct cmd {
    kind k;
    int ribbon;          /* a ribbon: its outline colour goes to the shader */
    GLuint tex;
    bk_rgba outline;
    size_t first, count;
} cmd;

struct bk_draw {
    int width, height;
    prog progs[K_COUNT];
    GLuint vao, vbo;
    float *v;            /* batch vertices */
    size_t nv, cap;      /* vertices in batch, capacity */
    size_t vbo_bytes;    /* storage of the GL buffer */
    float *tv;           /* text quads, drawn after everything else */
    size_t ntv, tcap;
    kind cur;            /* kind of the open command (K_NONE: none open) */
    GLuint cur_tex;
    cmd *cmds;           /* the frame's draw commands, run at flush */
    size_t ncmd, cmd_cap;
    GLuint font_tex;
    const bk_font *font;
    int oom;             /* a batch could not grow: reported at flush */
    float *near;         /* the frame's ribbon neighbour lists: a.xy, b.xy (px) per entry */
    size_t nnear, near_cap;
    size_t near_bytes;   /* storage of the GL buffer behind near_tex */
    GLuint near_buf, near_tex;
    struct near_work *work;   /* ribbon_near_build's scratch */
    size_t work_cap;
    size_t *pairs;       /* scratch: (i, j) pairs of segments within reach of each other */
    size_t npair, pair_cap;
    size_t *start;       /* scratch: per segment, where its list starts in list[] */
    size_t start_cap;
    size_t *list;        /* scratch: the segments' lists, one after another */
    size_t list_cap;
    float *quads;        /* scratch: the ribbon's quads, 8 floats each */
    size_t quads_cap;
    uint8_t *rows;       /* rows (top-down) a primitive since bk_draw_rows_reset may touch */
    int apart;           /* text is kept as glyphs (bk_draw_text_apart), not put in the batch */
    bk_draw_glyph *glyphs;   /* those glyphs, in the order they were recorded */
    size_t nglyph, glyph_cap;
    uint8_t *rows_apart; /* the rows their quads would mark */
};

static const char *const FRAG_OF[K_COUNT] = {
    NULL, "seg.frag.glsl", "disc.frag.glsl", "rect.frag.glsl", "tex.frag.glsl", "tex.frag.glsl"
};

static int progs_build(bk_draw *d, bk_err *err)
{
    for (int k = K_SEG; k < K_COUNT; k++) {
        prog *p = &d->progs[k];
        p->id = bk_gl_program_build("common.vert.glsl", FRAG_OF[k], err);
        if (!p->id)
            return -1;
        p->u_size = glGetUniformLocation(p->id, "u_size");
        p->u_outline = glGetUniformLocation(p->id, "u_outline");
        p->u_tex = glGetUniformLocation(p->id, "u_tex");
        p->u_mode = glGetUniformLocation(p->id, "u_mode");
        p->u_near = glGetUniformLocation(p->id, "u_near");
        glUseProgram(p->id);
        glUniform2f(p->u_size, (float)d->width, (float)d->height);
        if (p->u_tex >= 0)
            glUniform1i(p->u_tex, 0);
        if (p->u_mode >= 0)
            glUniform1i(p->u_mode, k == K_TEXT ? 1 : 0);
        if (p->u_near >= 0)
            glUniform1i(p->u_near, 1);   /* texture unit 1: the neighbour lists */
    }
    return 0;
}

static void layout_build(bk_draw *d)
{
    static const int size[7] = { 2, 4, 4, 4, 4, 4, 4 };
    glGenVertexArrays(1, &d->vao);
    glGenBuffers(1, &d->vbo);
    glBindVertexArray(d->vao);
    glBindBuffer(GL_ARRAY_BUFFER, d->vbo);
    size_t off = 0;
    for (GLuint i = 0; i < 7; i++) {
        glEnableVertexAttribArray(i);
        const void *at = (const void *)(off * sizeof(float));
        if (off == V_NEAR)   /* integers, stored bit for bit in the float slots */
            glVertexAttribIPointer(i, size[i], GL_INT, VF * sizeof(float), at);
        else
            glVertexAttribPointer(i, size[i], GL_FLOAT, GL_FALSE, VF * sizeof(float), at);
        off += (size_t)size[i];
    }
    glGenBuffers(1, &d->near_buf);
    glGenTextures(1, &d->near_tex);
}

bk_draw *bk_draw_alloc(int width_px, int height_px, bk_err *err)
{
    bk_draw *d = bk_calloc(1, sizeof *d, err, "the drawing state");
    if (!d)
        return NULL;
    d->width = width_px;
    d->height = height_px;
    if (!(d->rows = bk_calloc((size_t)height_px, 2, err, "the drawing state"))) {
        free(d);
        return NULL;
    }
    d->rows_apart = d->rows + height_px;
    if (progs_build(d, err) != 0) {
        bk_draw_free(d);
        return NULL;
    }
    layout_build(d);
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    if (bk_gl_check("draw setup", err) != 0) {
        bk_draw_free(d);
        return NULL;
    }
    return d;
}

void bk_draw_free(bk_draw *d)
{
    if (!d)
        return;
    for (int k = K_SEG; k < K_COUNT; k++)
        if (d->progs[k].id)
            glDeleteProgram(d->progs[k].id);
    if (d->vbo)
        glDeleteBuffers(1, &d->vbo);
    if (d->vao)
        glDeleteVertexArrays(1, &d->vao);
    if (d->near_buf)
        glDeleteBuffers(1, &d->near_buf);
    if (d->near_tex)
        glDeleteTextures(1, &d->near_tex);
    if (d->font_tex)
        glDeleteTextures(1, &d->font_tex);
    free(d->v);
    free(d->cmds);
    free(d->tv);
    free(d->rows);
    free(d->glyphs);
    free(d->near);
    free(d->work);
    free(d->pairs);
    free(d->start);
    free(d->list);
    free(d->quads);
    free(d);
}

/* ---- callers' point arrays ------------------------------------------------ */

int bk_draw_points_reserve(float **xy_px, bk_rgba **colour, size_t *cap, size_t n)
{
    if (n <= *cap)
        return 0;
    float *xy = realloc(*xy_px, 2 * n * sizeof *xy);
    if (xy)
        *xy_px = xy;
    bk_rgba *col = realloc(*colour, n * sizeof *col);
    if (col)
        *colour = col;
    if (!xy || !col)
        return -1;
    *cap = n;
    return 0;
}

/* ---- rows touched --------------------------------------------------------- */

/* Every primitive's fragments lie inside its quad, so the quad's vertical
 * extent bounds the rows it can change: pixel row i has its centre at
 * y = i and gets fragments only when ymin <= i <= ymax. One row more on
 * each side keeps the bound safe from rounding in the rasterizer. */
static void rows_mark_in(const bk_draw *d, uint8_t *rows, float ymin, float ymax)
{
    int lo = 0, hi = d->height - 1;
    if (isfinite(ymin) && isfinite(ymax)) {   /* else: every row */
        if (ymin > (float)d->height || ymax < -1.0f)
            return;
        lo = ymin < 0.0f ? 0 : (int)floorf(ymin) - 1;
        hi = ymax > (float)d->height ? d->height - 1 : (int)ceilf(ymax) + 1;
        lo = lo < 0 ? 0 : lo;
        hi = hi > d->height - 1 ? d->height - 1 : hi;
    }
    if (lo <= hi)
        memset(rows + lo, 1, (size_t)(hi - lo + 1));
}

static void rows_mark(bk_draw *d, float ymin, float ymax) { rows_mark_in(d, d->rows, ymin, ymax); }

static void rows_mark_quad(bk_draw *d, const float q[8])
{
    float lo = q[1], hi = q[1];
    for (int i = 3; i < 8; i += 2) {
        if (isnan(q[i])) {
            rows_mark(d, NAN, NAN);
            return;
        }
        lo = fminf(lo, q[i]);
        hi = fmaxf(hi, q[i]);
    }
    rows_mark(d, lo, hi);
}

const uint8_t *bk_draw_rows(const bk_draw *d) { return d->rows; }

void bk_draw_rows_reset(bk_draw *d) { memset(d->rows, 0, 2 * (size_t)d->height); }

static void batch_drop(bk_draw *d)
{
    d->nv = 0;
    d->ncmd = 0;
    d->ntv = 0;
    d->nnear = 0;
    d->nglyph = 0;
    d->cur = K_NONE;
}

void bk_draw_begin(bk_draw *d)
{
    batch_drop(d);
    bk_draw_rows_reset(d);
}

/* ---- batching --------------------------------------------------------- */

static void cmd_run(bk_draw *d, const cmd *c)
{
    const prog *p = &d->progs[c->k];
    glUseProgram(p->id);
    if (c->k == K_IMAGE || c->k == K_TEXT) {
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, c->tex);
    }
    if (c->ribbon)
        glUniform4f(p->u_outline, c->outline.r, c->outline.g, c->outline.b, c->outline.a);
    glDrawArrays(GL_TRIANGLES, (GLint)c->first, (GLsizei)c->count);
    if (c->ribbon)
        glUniform4f(p->u_outline, 0.0f, 0.0f, 0.0f, 0.0f);
}

/* The neighbour lists go up once per frame, like the vertices, into a
 * buffer whose storage only grows, on texture unit 1 (bound again each
 * time: another drawing state may share the context). */
static void near_upload(bk_draw *d)
{
    size_t bytes = d->nnear * 4 * sizeof(float);
    glBindBuffer(GL_TEXTURE_BUFFER, d->near_buf);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_BUFFER, d->near_tex);
    if (bytes > d->near_bytes) {
        d->near_bytes = 2 * bytes;
        glBufferData(GL_TEXTURE_BUFFER, (GLsizeiptr)d->near_bytes, NULL, GL_DYNAMIC_DRAW);
        glTexBuffer(GL_TEXTURE_BUFFER, GL_RGBA32F, d->near_buf);
    }
    glActiveTexture(GL_TEXTURE0);
    glBufferSubData(GL_TEXTURE_BUFFER, 0, (GLsizeiptr)bytes, d->near);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
}

/* Uploads the recorded vertices once and runs every command. */
static void batch_draw(bk_draw *d)
{
    if (d->nv > 0 && d->ncmd > 0) {
        glBindVertexArray(d->vao);
        glBindBuffer(GL_ARRAY_BUFFER, d->vbo);
        /* Storage is reallocated only when a frame outgrows it: a fresh
         * buffer every frame costs page faults on llvmpipe (~0.5 ms). By
         * the time the next frame uploads, the readback has finished the
         * previous one, so the update does not stall. */
        size_t bytes = d->nv * VF * sizeof(float);
        if (bytes > d->vbo_bytes) {
            d->vbo_bytes = 2 * bytes;
            glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)d->vbo_bytes, NULL, GL_DYNAMIC_DRAW);
        }
        glBufferSubData(GL_ARRAY_BUFFER, 0, (GLsizeiptr)bytes, d->v);
        if (d->nnear > 0)
            near_upload(d);
        for (size_t i = 0; i < d->ncmd; i++)
            cmd_run(d, &d->cmds[i]);
    }
    d->nv = 0;
    d->ncmd = 0;
    d->nnear = 0;
    d->cur = K_NONE;
}

/* The batch's arrays grow by doubling; a failure sets d->oom at the caller. */
static int grow(void **p, size_t *cap, size_t need, size_t elem) { return bk_grow(p, cap, need, elem, NULL, NULL); }

/* Room for nq more quads of kind k, in the open command if it matches or
 * in a new one; returns where to write, or NULL when memory ran out. */
static float *batch_reserve(bk_draw *d, kind k, GLuint tex, size_t nq)
{
    size_t need = d->nv + nq * VPQ;
    if (grow((void **)&d->v, &d->cap, need, VF * sizeof(float)) != 0) {
        d->oom = 1;
        return NULL;
    }
    if (d->cur != k || d->cur_tex != tex || d->ncmd == 0) {
        if (grow((void **)&d->cmds, &d->cmd_cap, d->ncmd + 1, sizeof(cmd)) != 0) {
            d->oom = 1;
            return NULL;
        }
        d->cmds[d->ncmd++] = (cmd){ k, 0, tex, { 0, 0, 0, 0 }, d->nv, 0 };
        d->cur = k;
        d->cur_tex = tex;
    }
    float *out = d->v + d->nv * VF;
    d->cmds[d->ncmd - 1].count += nq * VPQ;
    d->nv = need;
    return out;
}

/* Writes the two triangles of a quad with corners q[0..3] (x,y, in order
 * around the quad), all six vertices sharing the same attributes; near:
 * a ribbon segment's neighbour list (first entry, entries of lower index,
 * all entries, neighbours along the ribbon: bit 0 the one before, bit 1
 * the one after) and adj their far ends, NULL for none. */
static void quad_put(bk_draw *d, float *v, const float q[8], const float p0[4], bk_rgba c0,
                     bk_rgba c1, const float prm[4], const int32_t near[4], const float adj[4])
{
    static const int corner[VPQ] = { 0, 1, 2, 0, 2, 3 };
    static const int32_t none[4] = { 0, 0, 0, 0 };
    static const float far_none[4] = { 0, 0, 0, 0 };
    rows_mark_quad(d, q);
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

static void box_quad(float q[8], float x0, float y0, float x1, float y1)
{
    q[0] = x0, q[1] = y0, q[2] = x1, q[3] = y0;
    q[4] = x1, q[5] = y1, q[6] = x0, q[7] = y1;
}

/* A capsule a-b of half width hw: an oriented box with room for the caps
 * and the anti-aliasing fringe. seg.frag discards every pixel farther than
 * hw + 0.5 from the segment (zero coverage), so the box reaches hw + 0.75:
 * a quarter pixel to spare for rounding, and the same pixels as a larger
 * box, whose extra fragments were all discarded. llvmpipe's time for a
 * ribbon grows with the box's area (two passes of ~600 px by its width),
 * and hw + 1.5 before cost a quarter more of it. */
enum { SEG_FRINGE_Q = 3 };   /* the box beyond hw, quarter px */
static void seg_put(bk_draw *d, float *v, float ax, float ay, float bx, float by, float hw, float outline,
                    int butt, bk_rgba ca, bk_rgba cb)
{
    float dx = bx - ax, dy = by - ay, len = sqrtf(dx * dx + dy * dy);
    float ux = len > 0.0f ? dx / len : 1.0f, uy = len > 0.0f ? dy / len : 0.0f;
    float r = hw + 0.25f * SEG_FRINGE_Q, nx = -uy * r, ny = ux * r, ex = ux * r, ey = uy * r;
    float q[8] = { ax - ex + nx, ay - ey + ny, bx + ex + nx, by + ey + ny,
                   bx + ex - nx, by + ey - ny, ax - ex - nx, ay - ey - ny };
    float p0[4] = { ax, ay, bx, by }, prm[4] = { hw, outline, (float)butt, 0.0f };
    quad_put(d, v, q, p0, ca, cb, prm, NULL, NULL);
}

/* Text goes on top of every shape in one command: labels never hide under
 * a later bar, and one draw call replaces one per label. */
static void text_append(bk_draw *d)
{
    if (d->ntv == 0)
        return;
    float *v = batch_reserve(d, K_TEXT, d->font_tex, d->ntv / VPQ);
    if (v)
        memcpy(v, d->tv, d->ntv * VF * sizeof(float));
    d->ntv = 0;
}

int bk_draw_flush(bk_draw *d, bk_err *err)
{
    text_append(d);
    batch_draw(d);
    if (d->oom) {
        d->oom = 0;
        return bk_err_nomem(err, "a batch of primitives");
    }
    return bk_gl_check("draw", err);
}

/* ---- primitives --------------------------------------------------------- */

void bk_draw_clear(bk_draw *d, bk_rgba bg)
{
    batch_drop(d);
    glClearColor(bg.r, bg.g, bg.b, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    memset(d->rows, 1, (size_t)d->height);
}

void bk_draw_line(bk_draw *d, float x0, float y0, float x1, float y1, float width_px,
                  bk_rgba colour, int butt)
{
    float *v = batch_reserve(d, K_SEG, 0, 1);
    if (v)
        seg_put(d, v, x0, y0, x1, y1, 0.5f * width_px, 0.0f, butt, colour, colour);
}

void bk_draw_disc(bk_draw *d, float x, float y, float r_px, float outline_px, bk_rgba fill,
                  bk_rgba outline)
{
    float *v = batch_reserve(d, K_DISC, 0, 1);
    if (!v)
        return;
    float r = r_px + 0.75f, q[8];   /* disc.frag discards beyond r_px + 0.5 */
    box_quad(q, x - r, y - r, x + r, y + r);
    float p0[4] = { x, y, 0.0f, 0.0f }, prm[4] = { r_px, outline_px, 0.0f, 0.0f };
    quad_put(d, v, q, p0, fill, outline, prm, NULL, NULL);
}

void bk_draw_rect(bk_draw *d, float x0, float y0, float x1, float y1, bk_rgba colour)
{
    float *v = batch_reserve(d, K_RECT, 0, 1);
    if (!v)
        return;
    float q[8], p0[4] = { x0, y0, x1, y1 }, prm[4] = { 0 };
    /* Quad corners sit on pixel centres around the rectangle, one pixel out,
     * so every partly covered pixel gets a fragment. */
    box_quad(q, floorf(x0) - 1.0f, floorf(y0) - 1.0f, ceilf(x1) + 1.0f, ceilf(y1) + 1.0f);
    quad_put(d, v, q, p0, colour, colour, prm, NULL, NULL);
}

/* ---- the ribbon ---------------------------------------------------------- */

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
    double a[2], b[2], u[2], r = hw + 0.25 * SEG_FRINGE_Q, reach = hw + 0.5;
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

static int pair_push(bk_draw *d, size_t i, size_t j)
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
 * (d->quads) than the reach. Appends the lists' end points to d->near.
 * Returns the index of the first new entry, or -1 when memory ran out. */
static long ribbon_near_build(bk_draw *d, const float *xy, size_t n, size_t nseg, float reach)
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
            if (!quad_apart(d->quads + 8 * w->i, c, e, r) && pair_push(d, w->i, u->i) != 0)
                return -1;
            if (!quad_apart(d->quads + 8 * u->i, a, b, r) && pair_push(d, u->i, w->i) != 0)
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

void bk_draw_ribbon(bk_draw *d, const float *xy, const bk_rgba *colour, size_t n,
                    float width_px, float outline_px, bk_rgba outline)
{
    if (n == 0)
        return;
    size_t nseg = n > 1 ? n - 1 : 1;
    float hw = 0.5f * width_px;
    if (grow((void **)&d->quads, &d->quads_cap, nseg, 8 * sizeof(float)) != 0) {
        d->oom = 1;
        return;
    }
    for (size_t i = 0; i < nseg; i++)
        ribbon_quad(xy, n, i, hw, d->quads + 8 * i);
    long first = ribbon_near_build(d, xy, n, nseg, hw + 0.5f);
    if (first < 0 || (size_t)first + d->npair > INT32_MAX) {
        d->oom = 1;
        return;
    }
    d->cur = K_NONE;   /* a ribbon is a command of its own */
    float *v = batch_reserve(d, K_SEG, 0, nseg);
    if (!v)
        return;
    cmd *c = &d->cmds[d->ncmd - 1];
    c->ribbon = 1;
    c->outline = outline;
    d->cur = K_NONE;
    for (size_t i = 0; i < nseg; i++) {
        size_t j = n > 1 ? i + 1 : 0, k0 = d->start[i], k1 = d->start[i + 1], lower = 0;
        while (k0 + lower < k1 && d->list[k0 + lower] < i)
            lower++;
        int32_t along = (i > 0 ? 1 : 0) | (i + 1 < nseg ? 2 : 0);
        const int32_t near[4] = { (int32_t)((size_t)first + k0), (int32_t)lower, (int32_t)(k1 - k0), along };
        size_t before = i > 0 ? i - 1 : i, after = i + 1 < nseg ? i + 2 : j;
        float p0[4] = { xy[2 * i], xy[2 * i + 1], xy[2 * j], xy[2 * j + 1] };
        float adj[4] = { xy[2 * before], xy[2 * before + 1], xy[2 * after], xy[2 * after + 1] };
        float prm[4] = { hw, outline_px, 0.0f, 0.0f };
        quad_put(d, v + i * VPQ * VF, d->quads + 8 * i, p0, colour[i], colour[j], prm, near, adj);
    }
}

/* ---- textures and text ------------------------------------------------- */

static GLuint texture_make(const uint8_t *pix, int w, int h, GLenum format, int smooth)
{
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    GLenum internal = format == GL_RED ? GL_R8 : GL_RGB8;
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)internal, w, h, 0, format, GL_UNSIGNED_BYTE, pix);
    GLint filter = smooth ? GL_LINEAR : GL_NEAREST;
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return t;
}

unsigned bk_draw_texture_rgb(bk_draw *d, const uint8_t *rgb, int width_px, int height_px,
                             int smooth, bk_err *err)
{
    batch_draw(d);
    GLuint t = texture_make(rgb, width_px, height_px, GL_RGB, smooth);
    if (bk_gl_check("texture upload", err) != 0) {
        glDeleteTextures(1, &t);
        return 0;
    }
    return t;
}

void bk_draw_texture_free(bk_draw *d, unsigned tex)
{
    GLuint t = tex;
    batch_draw(d);
    if (t)
        glDeleteTextures(1, &t);
}

/* A quad with texture coordinates, edges x0..x1, y0..y1 (px). */
static void textured_put(bk_draw *d, float *v, const float box[4], const float uv[4], bk_rgba c)
{
    rows_mark(d, fminf(box[1], box[3]), fmaxf(box[1], box[3]));
    const float corners[4][4] = { { box[0], box[1], uv[0], uv[1] }, { box[2], box[1], uv[2], uv[1] },
                                  { box[2], box[3], uv[2], uv[3] }, { box[0], box[3], uv[0], uv[3] } };
    static const int corner[VPQ] = { 0, 1, 2, 0, 2, 3 };
    for (int i = 0; i < VPQ; i++) {
        const float *k = corners[corner[i]];
        float *o = v + (size_t)i * VF;
        memset(o, 0, VF * sizeof(float));
        o[0] = k[0], o[1] = k[1], o[2] = k[2], o[3] = k[3];
        o[6] = c.r, o[7] = c.g, o[8] = c.b, o[9] = c.a;
    }
}

void bk_draw_image(bk_draw *d, unsigned tex, float x0, float y0, float x1, float y1,
                   float opacity)
{
    float *v = batch_reserve(d, K_IMAGE, tex, 1);
    if (!v)
        return;
    const float box[4] = { x0, y0, x1, y1 }, uv[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    textured_put(d, v, box, uv, (bk_rgba){ 1.0f, 1.0f, 1.0f, opacity });
}

int bk_draw_font_set(bk_draw *d, const bk_font *font, bk_err *err)
{
    int w, h;
    const uint8_t *atlas = bk_font_atlas(font, &w, &h);
    batch_draw(d);
    if (d->font_tex)
        glDeleteTextures(1, &d->font_tex);
    d->font_tex = texture_make(atlas, w, h, GL_RED, 0);
    d->font = font;
    return bk_gl_check("font atlas upload", err);
}

/* One glyph quad; texel centres land on pixel centres, so NEAREST sampling
 * copies the rasterised coverage exactly: the glyph's top-left texel on
 * pixel (x, y). */
static void glyph_quad(bk_draw *d, const bk_draw_glyph *k)
{
    const bk_glyph *g = k->glyph;
    int aw, ah;
    bk_font_atlas(d->font, &aw, &ah);
    if (grow((void **)&d->tv, &d->tcap, d->ntv + VPQ, VF * sizeof(float)) != 0) {
        d->oom = 1;
        return;
    }
    float *v = d->tv + d->ntv * VF;
    d->ntv += VPQ;
    float x0 = (float)k->x - 0.5f, y0 = (float)k->y - 0.5f;
    const float box[4] = { x0, y0, x0 + (float)g->w, y0 + (float)g->h };
    const float uv[4] = { (float)g->x / (float)aw, (float)g->y / (float)ah,
                          (float)(g->x + g->w) / (float)aw, (float)(g->y + g->h) / (float)ah };
    textured_put(d, v, box, uv, k->colour);
}

/* A glyph with its pen at whole pixel pen_x on baseline row base_y: a quad
 * in the batch, or kept apart. */
static void glyph_put(bk_draw *d, const bk_glyph *g, int pen_x, int base_y, bk_rgba c)
{
    if (g->w == 0 || g->h == 0)
        return;
    bk_draw_glyph k = { g, pen_x + g->bearing_x, base_y - g->bearing_y, c };
    if (!d->apart) {
        glyph_quad(d, &k);
        return;
    }
    if (grow((void **)&d->glyphs, &d->glyph_cap, d->nglyph + 1, sizeof *d->glyphs) != 0) {
        d->oom = 1;
        return;
    }
    d->glyphs[d->nglyph++] = k;
    rows_mark_in(d, d->rows_apart, (float)k.y - 0.5f, (float)(k.y + g->h) - 0.5f);
}

void bk_draw_text_apart(bk_draw *d, int on) { d->apart = on; }

const bk_draw_glyph *bk_draw_glyphs(const bk_draw *d, size_t *n)
{
    *n = d->nglyph;
    return d->glyphs;
}

const uint8_t *bk_draw_rows_apart(const bk_draw *d) { return d->rows_apart; }

void bk_draw_glyphs_draw(bk_draw *d)
{
    for (size_t i = 0; i < d->nglyph; i++)
        glyph_quad(d, &d->glyphs[i]);   /* marks its rows in d->rows */
    d->nglyph = 0;
    memset(d->rows_apart, 0, (size_t)d->height);
}

/* A 16 x 16 texture holding the 256 coverage levels, drawn as text over
 * the background and read back: what the text shader and the blending make
 * of each level, byte for byte, on this GL. */
int bk_draw_text_levels(bk_draw *d, bk_rgba colour, bk_rgba background, uint8_t levels[256][4],
                        bk_err *err)
{
    enum { S = 16 };
    if (d->width < S || d->height < S)
        return bk_err_set(err, "draw: text levels need a %dx%d px target", S, S);
    batch_draw(d);
    uint8_t ramp[S * S], px[4 * S * S];
    for (int i = 0; i < S * S; i++)
        ramp[i] = (uint8_t)i;
    GLuint t = texture_make(ramp, S, S, GL_RED, 0);
    bk_draw_clear(d, background);
    float *v = batch_reserve(d, K_TEXT, t, 1);
    if (v) {
        const float box[4] = { -0.5f, -0.5f, S - 0.5f, S - 0.5f }, uv[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
        textured_put(d, v, box, uv, colour);
    }
    batch_draw(d);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, d->height - S, S, S, GL_RGBA, GL_UNSIGNED_BYTE, px);
    glDeleteTextures(1, &t);
    bk_draw_begin(d);
    if (!v)
        return bk_err_nomem(err, "draw: text levels");
    for (int j = 0; j < S; j++)   /* image row j is GL row height-1-j */
        for (int i = 0; i < S; i++)
            memcpy(levels[S * j + i], px + 4 * (S * (S - 1 - j) + i), 4);
    return bk_gl_check("text levels", err);
}

double bk_draw_text(bk_draw *d, float x_px, float y_px, bk_align align, bk_rgba colour,
                    const char *utf8)
{
    if (!d->font)
        return 0.0;
    double w = bk_font_text_width(d->font, utf8);
    double x = x_px - (align == BK_ALIGN_CENTRE ? 0.5 * w : align == BK_ALIGN_RIGHT ? w : 0.0);
    int base = (int)lroundf(y_px);
    uint32_t prev = 0, c;
    const char *s = utf8;
    while ((c = bk_utf8_next(&s)) != 0) {
        if (prev)
            x += bk_font_kerning(d->font, prev, c);
        const bk_glyph *g = bk_font_glyph(d->font, c);
        glyph_put(d, g, (int)lround(x), base, colour);
        x += g->advance_px;
        prev = c;
    }
    return w;
}
