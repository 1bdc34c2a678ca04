/* Tests of the GL context back ends (render/context_osmesa.c,
 * render/context_egl.c): the same scene's frames from OSMesa and from EGL
 * surfaceless (both llvmpipe here) against each other, the EGL device path
 * on Mesa's software device, and what happens when a library is missing
 * (simulated by pointing BUCKLE_EGL_LIB / BUCKLE_OSMESA_LIB at a file that
 * does not exist; Criterion runs each test in its own process, so the
 * variable is seen by the first load). */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "physics/snapshot.h"
#include "render/frame.h"
#include "render/gl.h"
#include "support_render.h"

#define L_M 0.29
static const double PI = 3.14159265358979323846;

/* A buckled filament with every decoration on: three half-waves, tension
 * varying along it, inflection markers, brackets, the trace. */
static bk_snapshot *snap_scene(double t_s)
{
    size_t n = 151;
    bk_snapshot *s = bk_snapshot_alloc(n);
    cr_assert_not_null(s);
    double disp = 0.004 + 0.002 * t_s;
    for (size_t i = 0; i < n; i++) {
        double x = (L_M - disp) * (double)i / (double)(n - 1);
        s->r_m[2 * i] = x;
        s->r_m[2 * i + 1] = (0.008 + 0.001 * t_s) * sin(3.0 * PI * x / (L_M - disp));
    }
    for (size_t k = 0; k + 1 < n; k++)
        s->tension_N[k] = -2e-4 * cos(PI * (double)k / (double)(n - 2)) - 5e-5 * t_s;
    s->disp_m = disp;
    s->t_s = t_s;
    s->force0_N[0] = 1.5e-4, s->forceN_N[0] = -1.4e-4;
    s->has_kappa = 1, s->n_inflect = 2;
    s->inflect_m[0] = (L_M - disp) / 3.0, s->inflect_m[2] = 2.0 * (L_M - disp) / 3.0;
    s->kappaL = 9.4, s->kappaL_se = 0.2;
    return s;
}

enum { NFRAMES = 6 };

/* NFRAMES frames of the scene (a moving one, so the trace grows), one
 * buffer of 3*w*h bytes per frame. */
static uint8_t *frames_of(const bk_gl_backend *b, int *w, int *h)
{
    bk_render_opts o = bk_sr_opts_all();
    bk_err e = {0};
    bk_render *r = bk_render_alloc(&o, b, &e);
    cr_assert_not_null(r, "%s: %s", b->name, e.msg);
    *w = bk_render_width(r);
    *h = bk_render_height(r);
    size_t bytes = (size_t)3 * (size_t)*w * (size_t)*h;
    uint8_t *rgb = malloc(NFRAMES * bytes);
    cr_assert_not_null(rgb);
    for (int k = 0; k < NFRAMES; k++) {
        bk_snapshot *s = snap_scene(0.5 * k);
        cr_assert_eq(bk_render_frame(r, s, 3e-4, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(r, rgb + (size_t)k * bytes, &e), 0, "%s", e.msg);
        bk_snapshot_free(s);
    }
    bk_render_free(r);
    return rgb;
}

/* Largest channel difference and the number of pixels that differ. */
static void compare(const uint8_t *a, const uint8_t *b, size_t npx, int *max_diff, size_t *n_diff)
{
    *max_diff = 0;
    *n_diff = 0;
    for (size_t i = 0; i < npx; i++) {
        int d = 0;
        for (int k = 0; k < 3; k++)
            d = fmax(d, abs(a[3 * i + k] - b[3 * i + k]));
        *max_diff = d > *max_diff ? d : *max_diff;
        *n_diff += d > 0;
    }
}

/* Both are Mesa's llvmpipe with the same GL state, so the bound
 * (at most one grey level on at most 0.1 % of the pixels) is met with
 * room: measured on Debian 12 (Mesa 22.3.6), the frames are identical,
 * and that is what is asserted. */
Test(backend, osmesa_and_egl_surfaceless_frames_agree)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_sr_skip_without(&bk_gl_backend_egl_surfaceless);
    int w1, h1, w2, h2;
    uint8_t *a = frames_of(&bk_gl_backend_osmesa, &w1, &h1);
    uint8_t *b = frames_of(&bk_gl_backend_egl_surfaceless, &w2, &h2);
    cr_assert(w1 == w2 && h1 == h2);
    size_t npx = (size_t)NFRAMES * (size_t)w1 * (size_t)h1;
    int max_diff;
    size_t n_diff;
    compare(a, b, npx, &max_diff, &n_diff);
    cr_log_info("osmesa vs egl-surfaceless: %zu of %zu pixels differ, by at most %d", n_diff, npx,
                max_diff);
    cr_expect_eq(n_diff, 0, "%zu of %zu pixels differ (largest difference %d grey levels)", n_diff,
                 npx, max_diff);
    /* and the frames are not trivially equal: there is a drawing */
    size_t ink = 0;
    for (size_t i = 0; i < npx; i++)
        ink += a[3 * i] < 128;
    cr_expect_gt(ink, npx / 200, "only %zu dark pixels: nothing drawn?", ink);
    free(a);
    free(b);
}

/* The device path, run on Mesa's software device (the tests' hook
 * BUCKLE_EGL_DEVICE_SOFTWARE=1; without it that device is skipped, since
 * surfaceless gives the same): same frames as surfaceless. */
Test(backend, egl_device_path_on_the_software_device)
{
    setenv("BUCKLE_EGL_DEVICE_SOFTWARE", "1", 1);
    bk_sr_skip_without(&bk_gl_backend_egl_device);
    int w1, h1, w2, h2;
    uint8_t *a = frames_of(&bk_gl_backend_egl_device, &w1, &h1);
    uint8_t *b = frames_of(&bk_gl_backend_egl_surfaceless, &w2, &h2);
    cr_assert(w1 == w2 && h1 == h2);
    int max_diff;
    size_t n_diff;
    compare(a, b, (size_t)NFRAMES * (size_t)w1 * (size_t)h1, &max_diff, &n_diff);
    cr_expect_eq(n_diff, 0, "%zu pixels differ (by up to %d)", n_diff, max_diff);
    free(a);
    free(b);
}

Test(backend, software_device_is_not_taken_for_a_gpu)
{
    unsetenv("BUCKLE_EGL_DEVICE_SOFTWARE");
    bk_err e = {0};
    bk_gl *g = bk_gl_alloc(&bk_gl_backend_egl_device, 8, 8, 0, &e);
    if (g) {   /* a machine with a GPU: it must not be llvmpipe */
        cr_expect_null(strstr(bk_gl_describe(g), "llvmpipe"), "%s", bk_gl_describe(g));
        bk_gl_free(g);
    } else {
        cr_expect_not_null(strstr(e.msg, "egl-device"), "%s", e.msg);
    }
}

Test(backend, egl_missing_is_a_clear_error_and_auto_falls_back)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);   /* loads OSMesa only: EGL is still unloaded */
    setenv("BUCKLE_EGL_LIB", "/nonexistent/libEGL-missing.so.1", 1);
    bk_err e = {0};
    bk_gl *g = bk_gl_alloc_choice(BK_GL_EGL, 16, 16, 0, &e);
    cr_expect_null(g);
    cr_expect_not_null(strstr(e.msg, "cannot load /nonexistent/libEGL-missing.so.1"), "%s", e.msg);
    cr_expect_not_null(strstr(e.msg, "BUCKLE_EGL_LIB"), "%s", e.msg);
    g = bk_gl_alloc_choice(BK_GL_AUTO, 16, 16, 0, &e);
    cr_assert_not_null(g, "auto did not fall back: %s", e.msg);
    cr_expect_eq(strncmp(bk_gl_describe(g), "osmesa; ", 8), 0, "%s", bk_gl_describe(g));
    bk_gl_free(g);
}

Test(backend, nothing_to_load_names_every_back_end)
{
    setenv("BUCKLE_EGL_LIB", "/nonexistent/libEGL-missing.so.1", 1);
    setenv("BUCKLE_OSMESA_LIB", "/nonexistent/libOSMesa-missing.so.8", 1);
    bk_err e = {0};
    cr_expect_null(bk_gl_alloc_choice(BK_GL_AUTO, 16, 16, 0, &e));
    cr_expect_not_null(strstr(e.msg, "libEGL-missing"), "%s", e.msg);
    cr_expect_not_null(strstr(e.msg, "libOSMesa-missing"), "%s", e.msg);
    cr_expect_null(bk_gl_alloc_choice(BK_GL_OSMESA, 16, 16, 0, &e));
    cr_expect_not_null(strstr(e.msg, "osmesa: cannot load /nonexistent/libOSMesa-missing.so.8"), "%s",
                       e.msg);
}

/* The option reaches the renderer: osmesa asked for is osmesa used. */
Test(backend, render_option_picks_the_back_end)
{
    bk_sr_skip_without(&bk_gl_backend_osmesa);
    bk_render_opts o = bk_sr_opts_all();
    o.backend = BK_GL_OSMESA;
    bk_err e = {0};
    bk_render *r = bk_render_alloc(&o, NULL, &e);
    cr_assert_not_null(r, "%s", e.msg);
    cr_expect_eq(strncmp(bk_render_gl_describe(r), "osmesa; ", 8), 0, "%s", bk_render_gl_describe(r));
    bk_render_free(r);
}
