/* gl: owns the GL context (through a back end), the drawing FBO with its
 * optional MSAA resolve target, the readback, the choice among back ends,
 * and shader program linking. */
#include "render/gl.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "render/glfn.h"
#include "render/shaders.h"

struct bk_gl {
    const bk_gl_backend *backend;
    void *ctx;
    bk_glfn fn;                        /* this context's GL entry points */
    int width, height, samples;
    GLuint fbo, colour_rb;             /* drawing target (maybe multisampled); no depth: nothing tests it */
    GLuint resolve_fbo, resolve_rb;    /* single-sampled copy for readback (MSAA only) */
    GLuint layer_fbo, layer_rb;        /* the static layer (bk_gl_layer_*), 0 until asked for */
    GLuint base_fbo, base_rb;          /* the layer as saved (bk_gl_base_*), 0 until asked for */
    unsigned long layer_gen;           /* times the layer was bound for drawing */
    uint8_t *rgba;                     /* readback buffer, bottom-up RGBA */
    char desc[300];                    /* back end; GL_VENDOR; GL_RENDERER */
};

/* Mesa 22's OSMesa keeps every framebuffer it made in a process-wide list
 * and never frees them (about 200 bytes per context; later Mesa fixed it),
 * and Mesa's EGL driver keeps its screen and driver caches until exit.
 * LeakSanitizer reads this hook in sanitized builds (tests, buckle-san), so
 * those leaks, and only leaks allocated inside these libraries, are not
 * reported. The libraries are dlopened and never closed, so LSan still
 * knows their names at exit. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libOSMesa.so\nleak:libEGL_mesa.so\nleak:swrast_dri.so\nleak:libglapi.so\n"
           "leak:libGLdispatch.so\nleak:libEGL.so\nleak:libLLVM\n";
}

/* ...and without a table of the suppressed leaks after every process. */
const char *__lsan_default_options(void);
const char *__lsan_default_options(void)
{
    return "print_suppressions=0";
}

/* ---- rasterizer threads --------------------------------------------- */

/* llvmpipe's rasterizer threads. The render thread waits while they
 * rasterize, so the serial chain of a frame is its drawing plus their
 * work, and the encoders fill the gaps. On 2 cores the best count has
 * followed how much there is to rasterize: one thread while the ribbon took
 * two passes and zlib encoded; two once the ribbon took one pass and igzip
 * encoded (483 -> 572 frames/s); one again since the label lines' text is
 * composed on the CPU, which left llvmpipe little else than the ribbon: one
 * thread against two, two calls of 5 and 7 interleaved runs of paper-slow,
 * medians: 634 against 593 and 649 against 652 frames/s, always about 5 %
 * less CPU (2.09 against 2.20 ms a frame), with the trace 507 against 485.
 * None since the ribbon's neighbours along it come as vertex inputs, which
 * cut its shading by 0.24 ms a frame: llvmpipe then rasterizes in the
 * render thread at each flush, and the hand-over to a rasterizer thread and
 * back (two wake-ups a frame) cost more than the thread gave. 0 against 1,
 * two calls of 7 and 9 interleaved runs, median pair ratios: wall 0.86 and
 * 0.88, CPU 0.95 and 0.97; with the trace, wall 1.01; and once the frames
 * pipeline woke only the thread a hand-over concerns, 760 against 702
 * frames/s, with the trace 715 against 547 (7 runs each). And the render
 * thread cannot draw the next frame while a rasterizer thread works on this
 * one: reading a target back makes llvmpipe finish every scene submitted,
 * the next frame's too (tried with two targets and a fence each: wall
 * 0.985). So none on up to 2 cores; beyond, all cores but the render
 * thread's, at most 8 (a 586 x 278 frame has 50 of llvmpipe's 64-px
 * tiles). A user's own LP_NUM_THREADS wins. */
void bk_gl_raster_threads_default(void)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int n = cores <= 2 ? 0 : cores - 1 > 8 ? 8 : (int)cores - 1;
    char v[16];
    snprintf(v, sizeof v, "%d", n);
    setenv("LP_NUM_THREADS", v, 0);
}

/* ---- FBO ------------------------------------------------------------- */

int bk_gl_check(const char *where, bk_err *err)
{
    GLenum e = glGetError();
    if (e == GL_NO_ERROR)
        return 0;
    while (glGetError() != GL_NO_ERROR) {
    }
    return bk_err_set(err, "GL error 0x%04x in %s", (unsigned)e, where);
}

/* A single-sampled RGBA8 framebuffer of the frame's size, left bound: the
 * MSAA resolve target and the static layer. */
static int colour_fbo_build(bk_gl *g, GLuint *fbo, GLuint *rb, const char *what, bk_err *err)
{
    glGenFramebuffers(1, fbo);
    glGenRenderbuffers(1, rb);
    glBindFramebuffer(GL_FRAMEBUFFER, *fbo);
    glBindRenderbuffer(GL_RENDERBUFFER, *rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, g->width, g->height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, *rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return bk_err_set(err, "gl: %s framebuffer incomplete", what);
    return 0;
}

static int fbo_build(bk_gl *g, bk_err *err)
{
    glGenFramebuffers(1, &g->fbo);
    glGenRenderbuffers(1, &g->colour_rb);
    glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
    glBindRenderbuffer(GL_RENDERBUFFER, g->colour_rb);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, g->samples, GL_RGBA8, g->width, g->height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, g->colour_rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        return bk_err_set(err, "gl: drawing framebuffer %dx%d (%d samples) incomplete",
                          g->width, g->height, g->samples);
    if (g->samples > 0 && colour_fbo_build(g, &g->resolve_fbo, &g->resolve_rb, "resolve", err))
        return -1;
    bk_gl_bind(g);
    return bk_gl_check("framebuffer setup", err);
}

bk_gl *bk_gl_alloc(const bk_gl_backend *backend, int width_px, int height_px,
                   int msaa_samples, bk_err *err)
{
    if (width_px < 1 || height_px < 1 || width_px > 16384 || height_px > 16384) {
        bk_err_set(err, "gl: frame size %dx%d px out of range 1..16384", width_px, height_px);
        return NULL;
    }
    if (msaa_samples != 0 && msaa_samples != 1 && msaa_samples != 4) {
        bk_err_set(err, "gl: msaa must be 0 or 4 samples, not %d (8x is unsupported here)",
                   msaa_samples);
        return NULL;
    }
    bk_gl *g = bk_calloc(1, sizeof *g, err, "the GL context");
    if (!g)
        return NULL;
    g->backend = backend;
    g->width = width_px;
    g->height = height_px;
    g->samples = msaa_samples > 1 ? msaa_samples : 0;
    g->rgba = malloc((size_t)4 * (size_t)width_px * (size_t)height_px);
    if (!g->rgba) {
        bk_err_nomem(err, "the readback");
        free(g);
        return NULL;
    }
    g->ctx = backend->create(width_px, height_px, err);
    if (!g->ctx || bk_gl_make_current(g, err) != 0 || fbo_build(g, err) != 0) {
        bk_err_prefix(err, backend->name);
        bk_gl_free(g);
        return NULL;
    }
    const GLubyte *vendor = glGetString(GL_VENDOR), *renderer = glGetString(GL_RENDERER);
    snprintf(g->desc, sizeof g->desc, "%s; %s; %s", backend->name,
             vendor ? (const char *)vendor : "?", renderer ? (const char *)renderer : "?");
    return g;
}

bk_gl *bk_gl_alloc_choice(bk_gl_choice choice, int width_px, int height_px, int msaa_samples,
                          bk_err *err)
{
    static const bk_gl_backend *const order[] = {
        &bk_gl_backend_egl_device, &bk_gl_backend_egl_surfaceless, &bk_gl_backend_osmesa
    };
    size_t first = choice == BK_GL_OSMESA ? 2 : 0, last = choice == BK_GL_EGL ? 2 : 3;
    char why[3][sizeof ((bk_err *)0)->msg];
    for (size_t i = first; i < last; i++) {
        bk_err e = {0};
        bk_gl *g = bk_gl_alloc(order[i], width_px, height_px, msaa_samples, &e);
        if (g)
            return g;
        snprintf(why[i], sizeof why[i], "%s", e.msg);
    }
    /* Both EGL back ends fail alike when libEGL is missing: say it once. */
    const char *a = strchr(why[0], ':'), *b = strchr(why[1], ':');
    int same = first == 0 && a && b && strcmp(a, b) == 0;
    if (last - first == 1)
        bk_err_set(err, "%s", why[first]);
    else if (last - first == 2)
        bk_err_set(err, "no EGL context: %s%s%s", same ? "egl" : why[0], same ? a : "; ",
                   same ? "" : why[1]);
    else
        bk_err_set(err, "no GL context: %s%s%s; %s", same ? "egl" : why[0], same ? a : "; ",
                   same ? "" : why[1], why[2]);
    return NULL;
}

const char *bk_gl_describe(const bk_gl *g) { return g->desc; }

void bk_gl_free(bk_gl *g)
{
    if (!g)
        return;
    if (g->ctx && bk_gl_make_current(g, NULL) == 0) {
        glDeleteFramebuffers(1, &g->fbo);
        glDeleteFramebuffers(1, &g->resolve_fbo);
        glDeleteRenderbuffers(1, &g->colour_rb);
        glDeleteRenderbuffers(1, &g->resolve_rb);
        glDeleteFramebuffers(1, &g->layer_fbo);
        glDeleteRenderbuffers(1, &g->layer_rb);
        glDeleteFramebuffers(1, &g->base_fbo);
        glDeleteRenderbuffers(1, &g->base_rb);
    }
    if (g->ctx)
        g->backend->destroy(g->ctx);
    if (bk_glfn_current == &g->fn)
        bk_glfn_current = NULL;
    free(g->rgba);
    free(g);
}

int bk_gl_width(const bk_gl *g) { return g->width; }
int bk_gl_height(const bk_gl *g) { return g->height; }
int bk_gl_samples(const bk_gl *g) { return g->samples; }

/* The entry points are looked up at the first make-current, when the
 * back end has a context to answer for. */
int bk_gl_make_current(bk_gl *g, bk_err *err)
{
    if (g->backend->make_current(g->ctx, err) != 0)
        return -1;
    if (!g->fn.Viewport) {
        char missing[64];
        if (bk_glfn_load(&g->fn, g->backend->get_proc, g->ctx, missing, sizeof missing) != 0)
            return bk_err_set(err, "the GL library has no %s (needs GL 4.5)", missing);
    }
    bk_glfn_current = &g->fn;
    return 0;
}

void bk_gl_bind(bk_gl *g)
{
    glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
    glViewport(0, 0, g->width, g->height);
}

static int layer_bind(bk_gl *g, int new_gen, bk_err *err)
{
    if (g->samples > 0)
        return bk_err_set(err, "gl: no static layer with MSAA");
    if (!g->layer_fbo && colour_fbo_build(g, &g->layer_fbo, &g->layer_rb, "static layer", err))
        return -1;
    glBindFramebuffer(GL_FRAMEBUFFER, g->layer_fbo);
    glViewport(0, 0, g->width, g->height);
    if (new_gen || g->layer_gen == 0)
        g->layer_gen++;
    return bk_gl_check("static layer", err);
}

int bk_gl_layer_bind(bk_gl *g, bk_err *err) { return layer_bind(g, 1, err); }
int bk_gl_layer_bind_same(bk_gl *g, bk_err *err) { return layer_bind(g, 0, err); }

unsigned long bk_gl_layer_generation(const bk_gl *g) { return g->layer_fbo ? g->layer_gen : 0; }

int bk_gl_layer_read_rgba_raw(bk_gl *g, uint8_t *rgba, bk_err *err)
{
    if (!g->layer_fbo)
        return bk_err_set(err, "gl: no static layer to read");
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g->layer_fbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, g->width, g->height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
    return bk_gl_check("glReadPixels (static layer)", err);
}

void bk_gl_layer_copy(bk_gl *g) { bk_gl_layer_copy_rows(g, 0, g->height); }

/* Image rows [y0, y1) are GL rows [height - y1, height - y0). */
void bk_gl_layer_copy_rows(bk_gl *g, int y0, int y1)
{
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g->layer_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g->fbo);
    glBlitFramebuffer(0, g->height - y1, g->width, g->height - y0, 0, g->height - y1, g->width,
                      g->height - y0, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    bk_gl_bind(g);
}

int bk_gl_base_save(bk_gl *g, bk_err *err)
{
    if (!g->layer_fbo)
        return bk_err_set(err, "gl: no static layer to save");
    if (!g->base_fbo && colour_fbo_build(g, &g->base_fbo, &g->base_rb, "base layer", err))
        return -1;
    glDisable(GL_SCISSOR_TEST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g->layer_fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g->base_fbo);
    glBlitFramebuffer(0, 0, g->width, g->height, 0, 0, g->width, g->height, GL_COLOR_BUFFER_BIT,
                      GL_NEAREST);
    bk_gl_bind(g);
    return bk_gl_check("base layer", err);
}

void bk_gl_base_copy_rect(bk_gl *g, int into_layer, int x0, int y0, int x1, int y1)
{
    x0 = x0 < 0 ? 0 : x0;
    y0 = y0 < 0 ? 0 : y0;
    x1 = x1 > g->width ? g->width : x1;
    y1 = y1 > g->height ? g->height : y1;
    if (x0 < x1 && y0 < y1) {
        glDisable(GL_SCISSOR_TEST);
        glBindFramebuffer(GL_READ_FRAMEBUFFER, g->base_fbo);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, into_layer ? g->layer_fbo : g->fbo);
        glBlitFramebuffer(x0, g->height - y1, x1, g->height - y0, x0, g->height - y1, x1,
                          g->height - y0, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, into_layer ? g->layer_fbo : g->fbo);
    glViewport(0, 0, g->width, g->height);
}

void bk_gl_scissor(bk_gl *g, int x0, int y0, int x1, int y1)
{
    glEnable(GL_SCISSOR_TEST);
    glScissor(x0, g->height - y1, x1 - x0, y1 - y0);
}

void bk_gl_scissor_off(bk_gl *g)
{
    (void)g;
    glDisable(GL_SCISSOR_TEST);
}

/* GL rows run bottom-up and the renderbuffer is RGBA; images are top-down
 * RGB. Reading RGBA is a straight copy for llvmpipe, where asking GL for
 * RGB made Mesa convert through a temporary buffer it allocates and frees
 * on every call (page faults: 1 to 2 ms a frame); so we read RGBA and
 * pack and flip rows here in one pass. */
void bk_gl_rgba_raw_to_rgb(const uint8_t *rgba, uint8_t *rgb, int width, int height)
{
    for (int row = 0; row < height; row++) {
        const uint8_t *src = rgba + (size_t)(height - 1 - row) * 4 * (size_t)width;
        uint8_t *dst = rgb + (size_t)row * 3 * (size_t)width;
        for (int x = 0; x < width; x++, src += 4, dst += 3) {
            dst[0] = src[0];
            dst[1] = src[1];
            dst[2] = src[2];
        }
    }
}

int bk_gl_read_rgba_raw(bk_gl *g, uint8_t *rgba, bk_err *err)
{
    GLuint src = g->fbo;
    if (g->samples > 0) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, g->fbo);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, g->resolve_fbo);
        glBlitFramebuffer(0, 0, g->width, g->height, 0, 0, g->width, g->height,
                          GL_COLOR_BUFFER_BIT, GL_NEAREST);
        src = g->resolve_fbo;
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, src);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);   /* rows tightly packed whatever the width */
    glReadPixels(0, 0, g->width, g->height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
    return bk_gl_check("glReadPixels", err);
}

int bk_gl_read_rgba_raw_rows(bk_gl *g, uint8_t *rgba, int y0, int y1, bk_err *err)
{
    if (g->samples > 0 || y0 < 0 || y1 > g->height || y0 >= y1)
        return bk_err_set(err, "gl: rows %d..%d of %d cannot be read alone%s", y0, y1, g->height,
                          g->samples > 0 ? " with MSAA" : "");
    glBindFramebuffer(GL_READ_FRAMEBUFFER, g->fbo);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    int gy = g->height - y1;
    glReadPixels(0, gy, g->width, y1 - y0, GL_RGBA, GL_UNSIGNED_BYTE,
                 rgba + (size_t)gy * 4 * (size_t)g->width);
    glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
    return bk_gl_check("glReadPixels (rows)", err);
}

int bk_gl_read_rgb(bk_gl *g, uint8_t *rgb, bk_err *err)
{
    if (bk_gl_read_rgba_raw(g, g->rgba, err) != 0)
        return -1;
    bk_gl_rgba_raw_to_rgb(g->rgba, rgb, g->width, g->height);
    return 0;
}

/* ---- shader programs ------------------------------------------------- */

/* A shader's compile or a program's link status; on failure its log, after
 * what, into err. GL asks the two the same way through different functions. */
static int gl_object_ok(GLuint obj, GLenum status, void (*get_iv)(GLuint, GLenum, GLint *),
                        void (*get_log)(GLuint, GLsizei, GLsizei *, GLchar *), const char *what, bk_err *err)
{
    GLint ok = 0;
    get_iv(obj, status, &ok);
    if (ok)
        return 1;
    char log[400];
    get_log(obj, sizeof log, NULL, log);
    bk_err_set(err, "%s: %s", what, log);
    return 0;
}

static GLuint shader_compile(GLenum kind, const char *name, bk_err *err)
{
    const char *src = bk_shader_find(name);
    if (!src) {
        bk_err_set(err, "shader %s is not embedded (no shaders/%s)", name, name);
        return 0;
    }
    GLuint s = glCreateShader(kind);
    glShaderSource(s, 1, &src, NULL);
    glCompileShader(s);
    char what[200];
    snprintf(what, sizeof what, "shader %s", name);
    if (!gl_object_ok(s, GL_COMPILE_STATUS, glGetShaderiv, glGetShaderInfoLog, what, err)) {
        glDeleteShader(s);
        return 0;
    }
    return s;
}

unsigned bk_gl_program_build(const char *vert_name, const char *frag_name, bk_err *err)
{
    GLuint vs = shader_compile(GL_VERTEX_SHADER, vert_name, err);
    if (!vs)
        return 0;
    GLuint fs = shader_compile(GL_FRAGMENT_SHADER, frag_name, err);
    if (!fs) {
        glDeleteShader(vs);
        return 0;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, vs);
    glAttachShader(p, fs);
    glLinkProgram(p);
    glDeleteShader(vs);
    glDeleteShader(fs);
    char what[200];
    snprintf(what, sizeof what, "program %s + %s", vert_name, frag_name);
    if (!gl_object_ok(p, GL_LINK_STATUS, glGetProgramiv, glGetProgramInfoLog, what, err)) {
        glDeleteProgram(p);
        return 0;
    }
    return p;
}
