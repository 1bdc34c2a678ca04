/* gl: the OpenGL context behind a small back-end interface, and the
 * framebuffer object every frame is drawn into and read back from.
 *
 * The drawing code only ever sees a current GL 4.5 core context and a bound
 * FBO of the requested size, so it does not care where the context came
 * from. Back ends (render/context_osmesa.c, render/context_egl.c):
 *   osmesa           libOSMesa.so.8 (Mesa <= 25.0; 25.1 removed it);
 *   egl-device       EGL_EXT_platform_device on a device that renders (a GPU);
 *   egl-surfaceless  Mesa's EGL_MESA_platform_surfaceless (llvmpipe or a GPU).
 * Each loads its library with dlopen when the first context is made, and GL
 * entry points through its GetProcAddress (render/glfn.h): nothing GL is
 * linked, so a process that draws nothing never loads libLLVM, and a
 * missing library is a run-time error naming it. The library names can be
 * changed with BUCKLE_OSMESA_LIB and BUCKLE_EGL_LIB (e.g. to point at a
 * vendor's libEGL, or, in the tests, at a library that does not exist). */
#ifndef BK_RENDER_GL_H
#define BK_RENDER_GL_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"

/* A context back end. create() returns an opaque handle or NULL (with a
 * message); make_current() binds it to the calling thread; destroy() frees
 * it (NULL is a no-op); get_proc() returns a GL entry point by name (as a
 * void(void) function pointer; NULL if absent). width/height are a hint for
 * back ends that need a default surface: drawing always goes to bk_gl's own
 * FBO. */
/* Sets LP_NUM_THREADS (llvmpipe's rasterizer threads) from the online
 * cores unless the user set it: 1 on up to 2 cores, else cores - 1 (at
 * most 8). Call before any thread exists (setenv). */
void bk_gl_raster_threads_default(void);

typedef struct bk_gl_backend {
    const char *name;
    void *(*create)(int width_px, int height_px, bk_err *err);
    int (*make_current)(void *ctx, bk_err *err);
    void (*destroy)(void *ctx);
    void (*(*get_proc)(void *ctx, const char *name))(void);
} bk_gl_backend;

extern const bk_gl_backend bk_gl_backend_osmesa;
extern const bk_gl_backend bk_gl_backend_egl_device;
extern const bk_gl_backend bk_gl_backend_egl_surfaceless;

/* render.backend: which back ends bk_gl_alloc_choice() tries, in order.
 * AUTO: egl-device, egl-surfaceless, osmesa; EGL: egl-device,
 * egl-surfaceless; OSMESA: osmesa. */
typedef enum { BK_GL_AUTO = 0, BK_GL_OSMESA = 1, BK_GL_EGL = 2 } bk_gl_choice;

typedef struct bk_gl bk_gl;

/* Creates a context with the back end, makes it current on the calling
 * thread and builds an FBO of width x height px with an RGBA8 colour and a
 * depth24/stencil8 buffer. msaa_samples 0 or 1: single-sampled; 4: 4x MSAA
 * resolved into a single-sampled FBO by bk_gl_read_rgb(). */
bk_gl *bk_gl_alloc(const bk_gl_backend *backend, int width_px, int height_px,
                   int msaa_samples, bk_err *err);
void bk_gl_free(bk_gl *g);

/* As bk_gl_alloc with the first back end of the choice that gives a
 * context; when none does, the message names each one's reason. */
bk_gl *bk_gl_alloc_choice(bk_gl_choice choice, int width_px, int height_px, int msaa_samples,
                          bk_err *err);

/* The back end's name and the context's GL_VENDOR and GL_RENDERER, for
 * run.txt: "egl-surfaceless; Mesa/X.org; llvmpipe (LLVM 15.0.6, 256 bits)". */
const char *bk_gl_describe(const bk_gl *g);

int bk_gl_width(const bk_gl *g);
int bk_gl_height(const bk_gl *g);
int bk_gl_samples(const bk_gl *g);

/* Binds the context to the calling thread (e.g. a render thread that did
 * not create it). */
int bk_gl_make_current(bk_gl *g, bk_err *err);

/* Binds the drawing FBO and sets the viewport; call before drawing. */
void bk_gl_bind(bk_gl *g);

/* The static layer: a second colour target of the frame's size (no depth,
 * no MSAA) for what every frame of a run has in common. layer_bind makes
 * it the drawing target (creating it the first time; -1 with MSAA);
 * layer_copy copies it exactly over the drawing FBO's colour and binds
 * the drawing FBO again. */
int bk_gl_layer_bind(bk_gl *g, bk_err *err);
/* The same, for a change whose rows the caller keeps track of itself: the
 * generation (below) stays, unless the layer has none yet. */
int bk_gl_layer_bind_same(bk_gl *g, bk_err *err);
void bk_gl_layer_copy(bk_gl *g);
/* The same for image rows [y0, y1) only (top-down, as bk_draw counts). */
void bk_gl_layer_copy_rows(bk_gl *g, int y0, int y1);
/* How often the layer was bound for drawing by bk_gl_layer_bind (0:
 * never), so a user of its pixels can tell it changed; and its pixels as
 * bk_gl_read_rgba_raw gives a frame's (RGBA, rows bottom-up). */
unsigned long bk_gl_layer_generation(const bk_gl *g);
int bk_gl_layer_read_rgba_raw(bk_gl *g, uint8_t *rgba, bk_err *err);

/* The base: a copy of the layer as it was when saved (the static parts
 * alone), kept while more is added to the layer over the frames (the
 * trace's finished curve). base_save copies the layer into it (creating it
 * the first time); base_copy_rect copies its image columns [x0, x1) and
 * rows [y0, y1) (top-down) exactly over the layer (into_layer) or over the
 * drawing FBO, and leaves that target bound for drawing. */
int bk_gl_base_save(bk_gl *g, bk_err *err);
void bk_gl_base_copy_rect(bk_gl *g, int into_layer, int x0, int y0, int x1, int y1);

/* Limits what is drawn to image columns [x0, x1) and rows [y0, y1)
 * (top-down), until bk_gl_scissor_off. Copies between targets ignore it
 * here: the copies above turn it off. */
void bk_gl_scissor(bk_gl *g, int x0, int y0, int x1, int y1);
void bk_gl_scissor_off(bk_gl *g);

/* Resolves MSAA if any and reads the frame as 8-bit RGB, rows top-down,
 * 3*width bytes per row, into rgb (3*width*height bytes). */
int bk_gl_read_rgb(bk_gl *g, uint8_t *rgb, bk_err *err);

/* The frame as GL holds it, for callers that convert it elsewhere (the
 * frames pipeline's encoder threads): RGBA8, rows bottom-up, 4*width bytes
 * a row, into rgba (4*width*height bytes); MSAA resolved first. */
int bk_gl_read_rgba_raw(bk_gl *g, uint8_t *rgba, bk_err *err);
/* Only image rows [y0, y1) (top-down) of it, each into its place in rgba
 * (laid out as above); the rest of rgba is left as it was. No MSAA. */
int bk_gl_read_rgba_raw_rows(bk_gl *g, uint8_t *rgba, int y0, int y1, bk_err *err);

/* Such a buffer as 8-bit RGB, rows top-down (what bk_gl_read_rgb gives). */
void bk_gl_rgba_raw_to_rgb(const uint8_t *rgba, uint8_t *rgb, int width_px, int height_px);

/* Compiles and links a program from two embedded shaders (names as in
 * shaders/, e.g. "ribbon.vert.glsl"). Returns the GL name or 0 with the
 * compiler's log in err. */
unsigned bk_gl_program_build(const char *vert_name, const char *frag_name, bk_err *err);

/* Reports a pending GL error as a message naming `where`; 0 if none. */
int bk_gl_check(const char *where, bk_err *err);

#endif
