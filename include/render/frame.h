/* frame: one figure-quality frame from a bk_snapshot. By default it has the
 * camera's geometry (586 x 278 px, 0.63 mm/px, the filament horizontal and
 * centred, the fixed clamp point at pixel (62.34, 138.5) for L = 29 cm, y
 * up), so a simulated frame lays over a camera frame pixel for pixel.
 *
 * It shows the filament as a ribbon coloured by segment tension on the
 * cool-warm map, a colour bar, the inflection markers with optional
 * brackets over the half-wavelengths and the kappa*L label, the time, the
 * clamp forces and the displacement, scale bars, the clamps and the piston
 * rod. Every option is declared once in bk_render_option_table (INI
 * section "render"). */
#ifndef BK_RENDER_FRAME_H
#define BK_RENDER_FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"
#include "base/option.h"
#include "physics/snapshot.h"
#include "render/gl.h"

typedef struct bk_render_opts {
#define BK_OPTION_MEMBERS
#include "render/frame_options.def"
} bk_render_opts;

extern const bk_option bk_render_option_table[];
extern const size_t bk_render_option_count;

/* Fills o with every default of bk_render_option_table. */
int bk_render_opts_defaults(bk_render_opts *o, bk_err *err);

typedef struct bk_render bk_render;

/* Creates the GL context (backend NULL: as the option render.backend says), the programs and the font
 * on the calling thread, which then owns them. Checks the options. */
bk_render *bk_render_alloc(const bk_render_opts *o, const bk_gl_backend *backend, bk_err *err);
void bk_render_free(bk_render *r);

/* Frame size in pixels after zoom: the readback buffer is 3*w*h bytes. */
int bk_render_width(const bk_render *r);
int bk_render_height(const bk_render *r);

/* The back end and GL vendor and renderer strings (see bk_gl_describe). */
const char *bk_render_gl_describe(const bk_render *r);

/* Binds the context to the calling thread. */
int bk_render_make_current(bk_render *r, bk_err *err);

/* An RGB8 image (rows top-down, e.g. a camera frame) stretched over the
 * whole frame instead of the background colour; rgb NULL removes it. */
int bk_render_background_set(bk_render *r, const uint8_t *rgb, int width_px, int height_px,
                             bk_err *err);

/* Draws one snapshot. run_force_max_N is the |T| the colour bar spans when
 * the option force_max is 0 (auto): the caller passes the run's maximum so
 * colours mean the same in every frame; if it is not positive either, this
 * snapshot's own maximum is used. */
int bk_render_frame(bk_render *r, const bk_snapshot *s, double run_force_max_N, bk_err *err);

/* Draws a frame of a made-up shape of n_beads beads (one sine wave, two
 * inflection points, tensions of both signs, the live trace when it is
 * on), reads nothing back, and then forgets it: the next frame is drawn
 * as the first one, to the byte. What it leaves is llvmpipe's shader
 * variants, compiled (or loaded from Mesa's cache): about 50 ms of the
 * first frame, which a caller can spend while the simulation runs. */
int bk_render_warm(bk_render *r, size_t n_beads, bk_err *err);

/* A frame's ribbon (its beads in px, their colours, the quads and lists of
 * render/ribbon.h) built without GL, on any thread, from the options the
 * renderer was made with: the frames pipeline builds each queued
 * snapshot's ribbon on the thread that queues it, as the render thread is
 * its slowest stage. bk_render_frame_ahead draws with ahead when it was
 * built for this snapshot, run_force_max_N and the renderer's options (the
 * beads' positions and tensions compared whole, the options that place and
 * colour it), and else builds the ribbon as bk_render_frame does; the frame
 * is the same to the byte either way. It returns 0 when it drew ahead, 1
 * when it built the ribbon itself, -1 on an error. */
typedef struct bk_render_ribbon bk_render_ribbon;
bk_render_ribbon *bk_render_ribbon_alloc(const bk_render_opts *o, bk_err *err);
void bk_render_ribbon_free(bk_render_ribbon *fr);
int bk_render_ribbon_build(bk_render_ribbon *fr, const bk_snapshot *s, double run_force_max_N, bk_err *err);
int bk_render_frame_ahead(bk_render *r, const bk_snapshot *s, double run_force_max_N,
                          const bk_render_ribbon *ahead, bk_err *err);

/* The live force trace (render.trace) draws from run, a sealed history of
 * every output of the whole run, instead of the frames it is shown; run
 * must outlive the renderer's use of it. NULL: back to the frames. */
struct bk_trace;
void bk_render_trace_use(bk_render *r, const struct bk_trace *run);

/* The static layer cache (on by default, off with MSAA): the background,
 * scale bars and colour bar are drawn once per run and copied into each
 * frame. Off draws every part every frame, as before (the tests compare). */
void bk_render_cache_set(bk_render *r, int on);

/* Dirty rows (render.dirty, on by default; needs the cache): each frame
 * restores from the layer, draws and reads back (bk_render_copy_update)
 * only the rows its moving parts reach. Off: the whole frame every time,
 * the same pixels (tests/test_render_dirty.c). */
void bk_render_dirty_set(bk_render *r, int on);

/* A dirty frame's text over the layer's plain background, in rows nothing
 * else of the frame reaches, is composed on the CPU from what GL makes of
 * each coverage level, not drawn by GL (the same pixels; on by default on
 * llvmpipe, where that is tested, off on any other GL renderer).
 * bk_render_text_cpu_glyphs: the glyphs the last frame composed so. */
void bk_render_text_cpu_set(bk_render *r, int on);
size_t bk_render_text_cpu_glyphs(const bk_render *r);

/* A CPU copy of the drawn frames, kept up to date by
 * bk_render_copy_update: after it, rgba holds the last frame exactly as
 * bk_render_read_rgba_raw gives it, and changed[y] (image rows top-down)
 * is 0 where that row is known to be the static layer's of generation gen
 * (bk_render_layer_generation), so an encoder need not look at it. With
 * dirty rows only the rows the frame drew in are read back, and rows an
 * earlier frame left in the copy are put back from the layer. A copy
 * serves one renderer. */
typedef struct bk_render_copy {
    int width, height;
    uint8_t *rgba;          /* 4*width*height bytes, rows bottom-up */
    uint8_t *changed;       /* height bytes */
    unsigned long gen;      /* 0: no row is known to be the layer's */
} bk_render_copy;

/* For frames of width x height px (bk_render_width, _height); NULL: out of memory. */
bk_render_copy *bk_render_copy_alloc(int width_px, int height_px);
void bk_render_copy_free(bk_render_copy *c);
int bk_render_copy_update(bk_render *r, bk_render_copy *c, bk_err *err);

/* The static layer's pixels as bk_render_layer_read_rgba_raw gives them,
 * read once per generation and kept by the renderer (NULL on error). */
const uint8_t *bk_render_layer_rgba(bk_render *r, bk_err *err);

/* Reads the drawn frame: 3*width*height bytes of RGB, rows top-down. */
int bk_render_read_rgb(bk_render *r, uint8_t *rgb, bk_err *err);

/* The drawn frame as GL holds it: 4*width*height bytes of RGBA, rows
 * bottom-up (see bk_gl_read_rgba_raw; bk_png_write_rgbx_flipped writes it). */
int bk_render_read_rgba_raw(bk_render *r, uint8_t *rgba, bk_err *err);

/* The static layer each frame starts from: its generation, which changes
 * whenever it is redrawn (0: frames do not start from one), and its pixels
 * laid out as bk_render_read_rgba_raw's. Rows of a frame equal to the
 * layer's are the PNG encoder's to reuse (bk_png_ref). */
unsigned long bk_render_layer_generation(const bk_render *r);
int bk_render_layer_read_rgba_raw(bk_render *r, uint8_t *rgba, bk_err *err);

/* Pixel position (zoomed frame, x right, y down) of a filament point in
 * metres, for this snapshot's placement: what the tests and an overlay on
 * camera frames need. */
void bk_render_to_px(const bk_render *r, const bk_snapshot *s, double x_m, double y_m,
                     double *col, double *row);

#endif
