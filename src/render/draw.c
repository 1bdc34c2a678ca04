/* draw: owns the shader programs, the one vertex layout and stream buffer
 * shared by every primitive, the batch being built, and the font texture. */
#include "render/draw.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "render/gl.h"
#include "render/glfn.h"
#include "render/ribbon.h"

/* One vertex: pos(2) p0(4) c0(4) c1(4) prm(4), near(4, ints) and adj(4),
 * see shaders/common.vert.glsl. */
enum { VF = 26, VPQ = 6, V_PRM = 14, V_NEAR = 18, V_ADJ = 22 };  /* floats per vertex, vertices per quad, where prm, near and adj are */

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
    size_t first2, count2;   /* vertices another batch gave it (bk_draw_absorb) */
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
    bk_ribbon *ribbon;   /* bk_draw_ribbon's, built here */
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
    bk_ribbon_free(d->ribbon);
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
        lo = q[i] < lo ? q[i] : lo;   /* not fminf: a libm call at -O2, and q[1] NaN stays NaN */
        hi = q[i] > hi ? q[i] : hi;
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
    if (c->count2 > 0)
        glDrawArrays(GL_TRIANGLES, (GLint)c->first2, (GLsizei)c->count2);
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
        d->cmds[d->ncmd++] = (cmd){ k, 0, tex, { 0, 0, 0, 0 }, d->nv, 0, 0, 0 };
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
        memcpy(v + V_PRM, prm, 4 * sizeof(float));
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
 * and hw + 1.5 before cost a quarter more of it (BK_SEG_FRINGE_Q). */
static void seg_put(bk_draw *d, float *v, float ax, float ay, float bx, float by, float hw, float outline,
                    int butt, bk_rgba ca, bk_rgba cb)
{
    float dx = bx - ax, dy = by - ay, len = sqrtf(dx * dx + dy * dy);
    float ux = len > 0.0f ? dx / len : 1.0f, uy = len > 0.0f ? dy / len : 0.0f;
    float r = hw + 0.25f * BK_SEG_FRINGE_Q, nx = -uy * r, ny = ux * r, ex = ux * r, ey = uy * r;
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

/* A triangle of a line's or a disc's quad, clipped to x >= xc (image px):
 * 0, 1 or 2 triangles at out, their count returned. Every attribute but
 * the position is the quad's own (flat), so a new corner is a copy with a
 * new position. An edge is cut from its endpoint of lower x, so the two
 * triangles of a quad cut their shared edge at the same point to the bit
 * and stay watertight; the cut edge lies half-way between pixel centres
 * and covers none, and the quad's outer edges lie in its fringe, where
 * coverage is 0. So the pixels are those of the quad under a scissor. */
static size_t tri_clip(const float *tri, float xc, float *out)
{
    const float *in[3] = { tri, tri + VF, tri + 2 * VF };
    int n_in = (in[0][0] >= xc) + (in[1][0] >= xc) + (in[2][0] >= xc);
    if (n_in == 3) {
        memcpy(out, tri, 3 * VF * sizeof(float));
        return 1;
    }
    if (n_in == 0)
        return 0;
    float poly[4][2];
    int np = 0;
    for (int k = 0; k < 3; k++) {
        const float *a = in[k], *b = in[(k + 1) % 3];
        if (a[0] >= xc) {
            poly[np][0] = a[0];
            poly[np++][1] = a[1];
        }
        if ((a[0] >= xc) != (b[0] >= xc)) {
            const float *lo = a[0] < b[0] ? a : b, *hi = a[0] < b[0] ? b : a;
            float t = (xc - lo[0]) / (hi[0] - lo[0]);
            poly[np][0] = xc;
            poly[np++][1] = lo[1] + t * (hi[1] - lo[1]);
        }
    }
    size_t nt = 0;
    for (int k = 1; k + 1 < np; k++, nt++) {
        const int corner[3] = { 0, k, k + 1 };
        for (int c = 0; c < 3; c++) {
            float *v = out + (3 * nt + (size_t)c) * VF;
            memcpy(v, tri, VF * sizeof(float));
            v[0] = poly[corner[c]][0];
            v[1] = poly[corner[c]][1];
        }
    }
    return nt;
}

/* On llvmpipe each change of program costs about 15 us, some 10 times a
 * small command's primitives (two draw calls in a row with the same
 * program cost no more than one). So a command of another batch goes into
 * this one's next command of its kind, after the one the previous went
 * into, and keeps its order; the rest stay where they are, to be drawn
 * after this batch. Its triangles are clipped as they are copied
 * (tri_clip): a clip in the shaders cost every fragment of the rest as
 * much as the changes of program saved. */
int bk_draw_absorb(bk_draw *d, bk_draw *from, float clip_x_px)
{
    size_t at = 0, j = 0;
    int rc = 0;
    float xc = clip_x_px - 0.5f;   /* the left edge of column clip_x_px */
    for (; j < from->ncmd; j++) {
        const cmd *t = &from->cmds[j];
        if ((t->k != K_SEG && t->k != K_DISC) || t->ribbon)
            break;
        size_t i = at;
        while (i < d->ncmd && (d->cmds[i].k != t->k || d->cmds[i].count2 > 0))
            i++;
        if (i == d->ncmd)
            break;
        /* a clipped triangle gives at most two */
        if (grow((void **)&d->v, &d->cap, d->nv + 2 * t->count, VF * sizeof(float)) != 0) {
            rc = -1;
            break;
        }
        size_t first = d->nv;
        for (size_t k = 0; k + 3 <= t->count; k += 3)
            d->nv += 3 * tri_clip(from->v + (t->first + k) * VF, xc, d->v + d->nv * VF);
        d->cmds[i].first2 = first;
        d->cmds[i].count2 = d->nv - first;
        at = i + 1;
    }
    memmove(from->cmds, from->cmds + j, (from->ncmd - j) * sizeof *from->cmds);
    from->ncmd -= j;
    if (from->ncmd == 0)
        from->cur = K_NONE;
    d->cur = K_NONE;   /* a later primitive must not extend a command over the vertices copied */
    return rc;
}

int bk_draw_pending(const bk_draw *d) { return d->ncmd > 0 || d->ntv > 0; }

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

/* How a ribbon is drawn, and its geometry, are ribbon.c's: here it goes
 * into the batch as a command of its own, its neighbour lists after the
 * frame's others. */
void bk_draw_ribbon_put(bk_draw *d, const bk_ribbon *rb, bk_rgba outline)
{
    size_t nseg, nnear, first = d->nnear;
    const bk_ribbon_seg *seg = bk_ribbon_segments(rb, &nseg);
    const float *near = bk_ribbon_near(rb, &nnear);
    if (nseg == 0)
        return;
    if (first + nnear > INT32_MAX ||
        grow((void **)&d->near, &d->near_cap, first + nnear, 4 * sizeof(float)) != 0) {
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
    if (nnear > 0)   /* a smooth ribbon has none, and maybe no array */
        memcpy(d->near + 4 * first, near, nnear * 4 * sizeof(float));
    d->nnear = first + nnear;
    for (size_t i = 0; i < nseg; i++) {
        const bk_ribbon_seg *g = &seg[i];
        const int32_t at[4] = { g->near[0] + (int32_t)first, g->near[1], g->near[2], g->near[3] };
        quad_put(d, v + i * VPQ * VF, g->q, g->p0, g->c0, g->c1, g->prm, at, g->adj);
    }
}

void bk_draw_ribbon(bk_draw *d, const float *xy, const bk_rgba *colour, size_t n,
                    float width_px, float outline_px, bk_rgba outline)
{
    if (!d->ribbon && !(d->ribbon = bk_ribbon_alloc())) {
        d->oom = 1;
        return;
    }
    if (bk_ribbon_build(d->ribbon, xy, colour, n, width_px, outline_px) != 0) {
        d->oom = 1;
        return;
    }
    bk_draw_ribbon_put(d, d->ribbon, outline);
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
    rows_mark(d, box[1] < box[3] ? box[1] : box[3], box[1] < box[3] ? box[3] : box[1]);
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
