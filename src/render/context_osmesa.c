/* context_osmesa: the OSMesa context back end (libOSMesa.so.8, Debian
 * libosmesa6), loaded with dlopen when the first context is made. No
 * OSMesa header is needed to build: the few constants and entry points are
 * declared here, as Mesa's GL/osmesa.h defines them. */
#include <pthread.h>
#include <stdlib.h>

#include "base/dl.h"
#include "render/gl.h"

enum {
    OSM_RGBA = 0x1908,              /* GL_RGBA */
    OSM_UNSIGNED_BYTE = 0x1401,     /* GL_UNSIGNED_BYTE */
    OSM_FORMAT = 0x22,
    OSM_DEPTH_BITS = 0x30,
    OSM_STENCIL_BITS = 0x31,
    OSM_PROFILE = 0x33,
    OSM_CORE_PROFILE = 0x34,
    OSM_CONTEXT_MAJOR_VERSION = 0x36,
    OSM_CONTEXT_MINOR_VERSION = 0x37,
};

typedef void *osm_context;   /* OSMesaContext */
typedef struct osm_api {
    osm_context (*create_attribs)(const int *attribs, osm_context share);
    unsigned char (*make_current)(osm_context c, void *buffer, unsigned type, int width, int height);
    osm_context (*get_current)(void);
    void (*destroy)(osm_context c);
    bk_dl_fn (*get_proc)(const char *name);
} osm_api;

/* Loads the library and its five entry points, once per process. */
static const osm_api *osm_load(bk_err *err)
{
    static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
    static osm_api api;
    static int loaded;
    pthread_mutex_lock(&mu);
    void *lib = loaded ? NULL : bk_dl_open("BUCKLE_OSMESA_LIB", "libOSMesa.so.8", "libosmesa6", err);
    if (lib) {
        osm_api a = {
            (osm_context(*)(const int *, osm_context))bk_dl_sym(lib, "OSMesaCreateContextAttribs"),
            (unsigned char (*)(osm_context, void *, unsigned, int, int))bk_dl_sym(lib, "OSMesaMakeCurrent"),
            (osm_context(*)(void))bk_dl_sym(lib, "OSMesaGetCurrentContext"),
            (void (*)(osm_context))bk_dl_sym(lib, "OSMesaDestroyContext"),
            (bk_dl_fn(*)(const char *))bk_dl_sym(lib, "OSMesaGetProcAddress"),
        };
        if (a.create_attribs && a.make_current && a.get_current && a.destroy && a.get_proc) {
            api = a;
            loaded = 1;
        } else {
            bk_err_set(err, "the loaded libOSMesa lacks OSMesaCreateContextAttribs or another "
                            "entry point (needs Mesa >= 11)");
        }
    }
    int ok = loaded;
    pthread_mutex_unlock(&mu);
    return ok ? &api : NULL;
}

/* OSMesa insists on a client-memory default framebuffer at make-current;
 * we keep a tiny one per context, since all drawing goes to our FBO. */
enum { OSM_DEFAULT_PX = 4 };

typedef struct osm_ctx {
    const osm_api *api;
    osm_context ctx;
    unsigned char pixels[OSM_DEFAULT_PX * OSM_DEFAULT_PX * 4];
} osm_ctx;

static void *osm_create(int width_px, int height_px, bk_err *err)
{
    (void)width_px;
    (void)height_px;
    const osm_api *api = osm_load(err);
    if (!api)
        return NULL;
    const int attribs[] = {
        OSM_FORMAT, OSM_RGBA,
        OSM_DEPTH_BITS, 0,
        OSM_STENCIL_BITS, 0,
        OSM_PROFILE, OSM_CORE_PROFILE,
        OSM_CONTEXT_MAJOR_VERSION, 4,
        OSM_CONTEXT_MINOR_VERSION, 5,
        0
    };
    osm_ctx *c = calloc(1, sizeof *c);
    if (!c) {
        bk_err_set(err, "out of memory");
        return NULL;
    }
    c->api = api;
    c->ctx = api->create_attribs(attribs, NULL);
    if (!c->ctx) {
        free(c);
        bk_err_set(err, "OSMesaCreateContextAttribs failed for a GL 4.5 core "
                        "context (needs Mesa with llvmpipe, Debian libosmesa6)");
        return NULL;
    }
    return c;
}

static int osm_make_current(void *ctx, bk_err *err)
{
    osm_ctx *c = ctx;
    if (!c->api->make_current(c->ctx, c->pixels, OSM_UNSIGNED_BYTE, OSM_DEFAULT_PX, OSM_DEFAULT_PX))
        return bk_err_set(err, "OSMesaMakeCurrent failed");
    return 0;
}

static void osm_destroy(void *ctx)
{
    osm_ctx *c = ctx;
    if (!c)
        return;
    if (c->api->get_current() == c->ctx)
        c->api->make_current(NULL, NULL, OSM_UNSIGNED_BYTE, 0, 0);
    c->api->destroy(c->ctx);
    free(c);
}

static bk_dl_fn osm_get_proc(void *ctx, const char *name)
{
    osm_ctx *c = ctx;
    return c->api->get_proc(name);
}

const bk_gl_backend bk_gl_backend_osmesa = {
    "osmesa", osm_create, osm_make_current, osm_destroy, osm_get_proc
};
