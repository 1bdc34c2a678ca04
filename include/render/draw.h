/* draw: 2-D primitives through GLSL programs (the shaders/ directory): an
 * anti-aliased ribbon with per-vertex colour and round joins and caps,
 * lines, discs with outline, filled rectangles, textured quads and text.
 *
 * Coordinates are image pixels: x to the right, y down, the centre of pixel
 * (col,row) at integer (col,row), as in the camera frames. Every primitive
 * computes its own coverage from an exact distance, so edges are smooth
 * without MSAA. Primitives are batched; a batch goes to GL when the kind of
 * primitive changes or at bk_draw_flush(). Needs a current GL context (see
 * render/gl.h) with the target framebuffer bound. */
#ifndef BK_RENDER_DRAW_H
#define BK_RENDER_DRAW_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"
#include "render/font.h"

typedef struct bk_rgba {
    float r, g, b, a;   /* sRGB components in [0,1], straight alpha */
} bk_rgba;

typedef enum { BK_ALIGN_LEFT = 0, BK_ALIGN_CENTRE = 1, BK_ALIGN_RIGHT = 2 } bk_align;

typedef struct bk_draw bk_draw;

/* Builds the programs and buffers for a width x height px target. */
bk_draw *bk_draw_alloc(int width_px, int height_px, bk_err *err);
void bk_draw_free(bk_draw *d);

/* Fills the whole target with an opaque colour (drops any pending batch). */
void bk_draw_clear(bk_draw *d, bk_rgba background);

/* Drops any pending batch and forgets the rows marked so far, without a
 * GL call: a frame recorded first and drawn after its rows are known, or
 * one that starts from a copy of a cached layer. */
void bk_draw_begin(bk_draw *d);

/* Rows (top-down, one byte each, height of them) that the primitives
 * recorded since bk_draw_begin or bk_draw_rows_reset may change: 1 where
 * a primitive's quad reaches (with a row of margin), else 0. A clear marks
 * every row. Valid until the next call that records or resets. */
const uint8_t *bk_draw_rows(const bk_draw *d);
void bk_draw_rows_reset(bk_draw *d);

/* A polyline of n points (xy_px interleaved) as one ribbon of the given
 * full width, colour per point interpolated along each segment, with an
 * outline of outline_px (0: none) inside the edge. Overlaps at the joins
 * and where the polyline comes back over itself are resolved per pixel
 * (the nearest segment colours it, once; ties to the lower index), so
 * translucency and anti-aliasing stay exact through sharp bends. Needs
 * no depth or stencil buffer. */
void bk_draw_ribbon(bk_draw *d, const float *xy_px, const bk_rgba *colour, size_t n,
                    float width_px, float outline_px, bk_rgba outline);
/* A ribbon built already (render/ribbon.h, on any thread), drawn as
 * bk_draw_ribbon draws the polyline it was built from. */
struct bk_ribbon;
void bk_draw_ribbon_put(bk_draw *d, const struct bk_ribbon *rb, bk_rgba outline);

/* Room for n points of a ribbon: *xy_px (2n floats) and *colour (n), grown
 * together when n is over *cap (the arrays keep what they held; on failure
 * -1, with *cap unchanged and the arrays still valid). */
int bk_draw_points_reserve(float **xy_px, bk_rgba **colour, size_t *cap, size_t n);

/* A straight line of full width width_px; butt = 1 ends it flat at the end
 * points, 0 gives round caps. */
void bk_draw_line(bk_draw *d, float x0, float y0, float x1, float y1, float width_px,
                  bk_rgba colour, int butt);

/* A disc of outer radius r_px with an outline ring of outline_px. */
void bk_draw_disc(bk_draw *d, float x, float y, float r_px, float outline_px,
                  bk_rgba fill, bk_rgba outline);

/* The rectangle between edges x0 < x1, y0 < y1 (px: pixel i spans
 * i-0.5..i+0.5), with exact area coverage at fractional edges. */
void bk_draw_rect(bk_draw *d, float x0, float y0, float x1, float y1, bk_rgba colour);

/* An RGB8 texture (rows top-down) for bk_draw_image(); returns its GL
 * name, or 0 with a message. smooth: bilinear filtering. Free with
 * bk_draw_texture_free(). */
unsigned bk_draw_texture_rgb(bk_draw *d, const uint8_t *rgb, int width_px, int height_px,
                             int smooth, bk_err *err);
void bk_draw_texture_free(bk_draw *d, unsigned tex);

/* The texture stretched over the rectangle x0,y0..x1,y1 (edges, px). */
void bk_draw_image(bk_draw *d, unsigned tex, float x0, float y0, float x1, float y1,
                   float opacity);

/* Uploads a font's atlas; text needs one. The font must outlive its use. */
int bk_draw_font_set(bk_draw *d, const bk_font *font, bk_err *err);

/* Text with its baseline at y_px, aligned at x_px; glyphs snap to whole
 * pixels so they stay crisp. All text of a frame is drawn at the flush,
 * above every shape. Returns the advance width, px. */
double bk_draw_text(bk_draw *d, float x_px, float y_px, bk_align align, bk_rgba colour,
                    const char *utf8);

/* Text kept apart: while on, bk_draw_text keeps each glyph (with the quad
 * it would draw) in a list instead of the batch, and marks its rows in
 * bk_draw_rows_apart instead of bk_draw_rows; bk_draw_begin empties both.
 * The caller then either composes the glyphs itself (render/frame.c does,
 * from bk_draw_text_levels) or puts them in the batch, in order, with
 * bk_draw_glyphs_draw, as if they had never been kept apart. */
typedef struct bk_draw_glyph {
    const bk_glyph *glyph;
    int x, y;           /* the pixel (image rows top-down) of its top-left atlas texel */
    bk_rgba colour;
} bk_draw_glyph;

void bk_draw_text_apart(bk_draw *d, int on);
const bk_draw_glyph *bk_draw_glyphs(const bk_draw *d, size_t *n);
const uint8_t *bk_draw_rows_apart(const bk_draw *d);
void bk_draw_glyphs_draw(bk_draw *d);

/* What text of this colour makes of a pixel of the opaque background for
 * each of the 256 coverage levels of the atlas, as GL draws and blends it
 * (RGBA as read back): drawn with the text program into the bound target
 * (at least 16 x 16 px, cleared: it must be drawn again) and read back.
 * level 0 is the background itself. */
int bk_draw_text_levels(bk_draw *d, bk_rgba colour, bk_rgba background, uint8_t levels[256][4],
                        bk_err *err);

/* Moves the lines and discs of from's pending batch into d's, as far as
 * they keep their order there: each command goes into d's next command of
 * its kind (so d draws them without a change of program), clipped to the
 * columns x >= clip_x_px (a whole number): the pixels a scissor leaves.
 * What cannot move (text, rectangles, ribbons, and every command after
 * one) stays in from, to be flushed after d. For parts of the two that
 * share no pixel; d's rows (bk_draw_rows) stay d's own. Returns 0, or -1
 * when memory ran out (from then keeps the commands from the one that did
 * not fit on). */
int bk_draw_absorb(bk_draw *d, bk_draw *from, float clip_x_px);

/* Whether d has a batch to flush. */
int bk_draw_pending(const bk_draw *d);

/* Sends any pending batch to GL. Returns 0, or -1 on a GL error. */
int bk_draw_flush(bk_draw *d, bk_err *err);

#endif
