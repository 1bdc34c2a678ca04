/* context_egl: the EGL context back ends, on libEGL.so.1 (Debian libegl1,
 * with Mesa's driver in libegl-mesa0, or a GPU vendor's), loaded with
 * dlopen when the first context is made:
 *   egl-device       EGL_EXT_platform_device: the first device that gives a
 *                    GL 4.5 core context (a GPU; Mesa's software device is
 *                    skipped, being what egl-surfaceless gives anyway);
 *   egl-surfaceless  EGL_MESA_platform_surfaceless.
 * Both make a configless, surfaceless context (EGL_KHR_no_config_context,
 * EGL_KHR_surfaceless_context): all drawing goes to render/gl.c's FBO.
 *
 * An EGL display is one per device and process, shared by every context
 * on it (the ensemble renders on several threads): this file initializes
 * each once, under its lock, and keeps it for the process. */
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/dl.h"
#include "render/gl.h"

typedef struct egl_api {
    __eglMustCastToProperFunctionPointerType (*GetProcAddress)(const char *name);
    const char *(*QueryString)(EGLDisplay d, EGLint name);
    EGLBoolean (*Initialize)(EGLDisplay d, EGLint *major, EGLint *minor);
    EGLBoolean (*BindAPI)(EGLenum api);
    EGLBoolean (*ChooseConfig)(EGLDisplay d, const EGLint *attribs, EGLConfig *configs,
                                EGLint size, EGLint *n);
    EGLContext (*CreateContext)(EGLDisplay d, EGLConfig c, EGLContext share, const EGLint *attribs);
    EGLBoolean (*DestroyContext)(EGLDisplay d, EGLContext c);
    EGLBoolean (*MakeCurrent)(EGLDisplay d, EGLSurface draw, EGLSurface read, EGLContext c);
    EGLContext (*GetCurrentContext)(void);
    EGLint (*GetError)(void);
    /* extensions, NULL when the library lacks them */
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display;
    PFNEGLQUERYDEVICESEXTPROC query_devices;
    PFNEGLQUERYDEVICESTRINGEXTPROC query_device_string;
} egl_api;

static pthread_mutex_t egl_mu = PTHREAD_MUTEX_INITIALIZER;

enum { MAX_DISPLAYS = 16 };
static EGLDisplay egl_displays[MAX_DISPLAYS];   /* initialized so far */

#define EGL_ENTRY(f) BK_DL_ENTRY(egl_api, f, "egl" #f)
static const bk_dl_entry egl_entries[] = {
    EGL_ENTRY(GetProcAddress), EGL_ENTRY(QueryString), EGL_ENTRY(Initialize), EGL_ENTRY(BindAPI),
    EGL_ENTRY(ChooseConfig), EGL_ENTRY(CreateContext), EGL_ENTRY(DestroyContext), EGL_ENTRY(MakeCurrent),
    EGL_ENTRY(GetCurrentContext), EGL_ENTRY(GetError),
};
#undef EGL_ENTRY

/* libEGL's entry points, loaded at the first call, and its extensions'
 * (NULL where it lacks them). Call with egl_mu held. */
static const egl_api *egl_load_locked(bk_err *err)
{
    static egl_api api;
    static bk_dl_library lib = {"BUCKLE_EGL_LIB", "libEGL.so.1", "libegl1 and libegl-mesa0", "EGL 1.4",
                                egl_entries, sizeof egl_entries / sizeof *egl_entries, &api, 0};
    if (bk_dl_load(&lib, err))
        return NULL;
    api.get_platform_display = (PFNEGLGETPLATFORMDISPLAYEXTPROC)api.GetProcAddress("eglGetPlatformDisplayEXT");
    api.query_devices = (PFNEGLQUERYDEVICESEXTPROC)api.GetProcAddress("eglQueryDevicesEXT");
    api.query_device_string = (PFNEGLQUERYDEVICESTRINGEXTPROC)api.GetProcAddress("eglQueryDeviceStringEXT");
    return &api;
}

/* Whether the space-separated extension list has ext as a whole word. */
static int has_ext(const char *list, const char *ext)
{
    size_t n = strlen(ext);
    for (const char *p = list; p && (p = strstr(p, ext)) != NULL; p += n)
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == 0))
            return 1;
    return 0;
}

typedef struct egl_ctx {
    const egl_api *api;
    EGLDisplay dpy;
    EGLContext ctx;
} egl_ctx;

/* Initializes dpy on its first use. A display is never terminated: its
 * driver then stays loaded for the next context (eglInitialize costs
 * milliseconds), and eglTerminate unloads Mesa's driver with allocations
 * of its own still live, which LeakSanitizer can then only report against
 * an unknown module. egl_mu held. */
static int display_init_locked(const egl_api *api, EGLDisplay dpy, bk_err *err)
{
    int i = 0;
    for (; i < MAX_DISPLAYS && egl_displays[i]; i++)
        if (egl_displays[i] == dpy)
            return 0;
    if (i == MAX_DISPLAYS)
        return bk_err_set(err, "more than %d EGL displays", MAX_DISPLAYS);
    EGLint major = 0, minor = 0;
    if (!api->Initialize(dpy, &major, &minor))
        return bk_err_set(err, "eglInitialize failed (EGL error 0x%04x)", (unsigned)api->GetError());
    egl_displays[i] = dpy;
    return 0;
}

/* A GL 4.5 core context on an initialized display, or EGL_NO_CONTEXT. */
static EGLContext context_make(const egl_api *api, EGLDisplay dpy, bk_err *err)
{
    const char *ext = api->QueryString(dpy, EGL_EXTENSIONS);
    if (!has_ext(ext, "EGL_KHR_surfaceless_context")) {
        bk_err_set(err, "the EGL display lacks EGL_KHR_surfaceless_context");
        return EGL_NO_CONTEXT;
    }
    if (!api->BindAPI(EGL_OPENGL_API)) {
        bk_err_set(err, "eglBindAPI(EGL_OPENGL_API) failed: the EGL driver has no desktop GL");
        return EGL_NO_CONTEXT;
    }
    EGLConfig cfg = EGL_NO_CONFIG_KHR;
    if (!has_ext(ext, "EGL_KHR_no_config_context") && !has_ext(ext, "EGL_MESA_configless_context")) {
        const EGLint want[] = { EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE };
        EGLint n = 0;
        if (!api->ChooseConfig(dpy, want, &cfg, 1, &n) || n < 1) {
            bk_err_set(err, "no EGL config renders desktop OpenGL");
            return EGL_NO_CONTEXT;
        }
    }
    const EGLint attribs[] = {
        EGL_CONTEXT_MAJOR_VERSION, 4,
        EGL_CONTEXT_MINOR_VERSION, 5,
        EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
        EGL_NONE
    };
    EGLContext c = api->CreateContext(dpy, cfg, EGL_NO_CONTEXT, attribs);
    if (c == EGL_NO_CONTEXT)
        bk_err_set(err, "eglCreateContext failed for a GL 4.5 core context (EGL error 0x%04x)",
                   (unsigned)api->GetError());
    return c;
}

/* Makes a context on dpy, counting the display; egl_mu held. */
static egl_ctx *ctx_on_display_locked(const egl_api *api, EGLDisplay dpy, bk_err *err)
{
    if (dpy == EGL_NO_DISPLAY) {
        bk_err_set(err, "eglGetPlatformDisplayEXT gave no display (EGL error 0x%04x)",
                   (unsigned)api->GetError());
        return NULL;
    }
    if (display_init_locked(api, dpy, err) != 0)
        return NULL;
    EGLContext c = context_make(api, dpy, err);
    egl_ctx *e = c != EGL_NO_CONTEXT ? calloc(1, sizeof *e) : NULL;
    if (!e) {
        if (c != EGL_NO_CONTEXT) {
            api->DestroyContext(dpy, c);
            bk_err_nomem(err, "the EGL context");
        }
        return NULL;
    }
    *e = (egl_ctx){ api, dpy, c };
    return e;
}

static const egl_api *client_check_locked(const char *platform_ext, bk_err *err)
{
    const egl_api *api = egl_load_locked(err);
    if (!api)
        return NULL;
    const char *client = api->QueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!api->get_platform_display || !has_ext(client, "EGL_EXT_platform_base")) {
        bk_err_set(err, "libEGL lacks EGL_EXT_platform_base");
        return NULL;
    }
    if (!has_ext(client, platform_ext)) {
        bk_err_set(err, "libEGL lacks %s", platform_ext);
        return NULL;
    }
    return api;
}

static void *surfaceless_create(int width_px, int height_px, bk_err *err)
{
    (void)width_px;
    (void)height_px;
    pthread_mutex_lock(&egl_mu);
    egl_ctx *e = NULL;
    const egl_api *api = client_check_locked("EGL_MESA_platform_surfaceless", err);
    if (api)
        e = ctx_on_display_locked(
            api, api->get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL), err);
    pthread_mutex_unlock(&egl_mu);
    return e;
}

enum { MAX_DEVICES = 16 };

/* The first device that gives a context. Mesa's software device
 * (EGL_MESA_device_software) is skipped unless BUCKLE_EGL_DEVICE_SOFTWARE=1,
 * which the tests set to run this path on a machine without a GPU. */
static void *device_create(int width_px, int height_px, bk_err *err)
{
    (void)width_px;
    (void)height_px;
    const char *sw = getenv("BUCKLE_EGL_DEVICE_SOFTWARE");
    int allow_software = sw && strcmp(sw, "1") == 0;
    pthread_mutex_lock(&egl_mu);
    egl_ctx *e = NULL;
    const egl_api *api = client_check_locked("EGL_EXT_platform_device", err);
    EGLDeviceEXT dev[MAX_DEVICES];
    EGLint n = 0;
    if (api && (!api->query_devices || !api->query_device_string ||
                !api->query_devices(MAX_DEVICES, dev, &n))) {
        bk_err_set(err, "libEGL cannot enumerate devices (EGL_EXT_device_enumeration)");
        api = NULL;
    }
    int tried = 0;
    for (EGLint i = 0; api && !e && i < n; i++) {
        const char *ext = api->query_device_string(dev[i], EGL_EXTENSIONS);
        if (has_ext(ext, "EGL_MESA_device_software") && !allow_software)
            continue;
        tried++;
        bk_err e1 = {0};
        e = ctx_on_display_locked(api, api->get_platform_display(EGL_PLATFORM_DEVICE_EXT, dev[i], NULL),
                                  &e1);
        if (!e)
            bk_err_set(err, "device %d of %d: %s", (int)i + 1, (int)n, e1.msg);
    }
    if (api && !tried)
        bk_err_set(err, "no EGL device other than Mesa's software one (%d device%s)", (int)n,
                   n == 1 ? "" : "s");
    pthread_mutex_unlock(&egl_mu);
    return e;
}

static int egl_make_current(void *ctx, bk_err *err)
{
    egl_ctx *e = ctx;
    /* the bound API is per thread: a render thread that did not create the
     * context has not bound it */
    if (!e->api->BindAPI(EGL_OPENGL_API) ||
        !e->api->MakeCurrent(e->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, e->ctx))
        return bk_err_set(err, "eglMakeCurrent failed (EGL error 0x%04x)",
                          (unsigned)e->api->GetError());
    return 0;
}

static void egl_destroy(void *ctx)
{
    egl_ctx *e = ctx;
    if (!e)
        return;
    pthread_mutex_lock(&egl_mu);
    if (e->api->GetCurrentContext() == e->ctx)
        e->api->MakeCurrent(e->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    e->api->DestroyContext(e->dpy, e->ctx);
    pthread_mutex_unlock(&egl_mu);
    free(e);
}

static void (*egl_get_proc(void *ctx, const char *name))(void)
{
    egl_ctx *e = ctx;
    return (void (*)(void))e->api->GetProcAddress(name);
}

const bk_gl_backend bk_gl_backend_egl_device = {
    "egl-device", device_create, egl_make_current, egl_destroy, egl_get_proc
};

const bk_gl_backend bk_gl_backend_egl_surfaceless = {
    "egl-surfaceless", surfaceless_create, egl_make_current, egl_destroy, egl_get_proc
};
