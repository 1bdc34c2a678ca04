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
    osm_context (*CreateContextAttribs)(const int *attribs, osm_context share);
    unsigned char (*MakeCurrent)(osm_context c, void *buffer, unsigned type, int width, int height);
    osm_context (*GetCurrentContext)(void);
    void (*DestroyContext)(osm_context c);
    bk_dl_fn (*GetProcAddress)(const char *name);
} osm_api;

#define OSM_ENTRY(f) BK_DL_ENTRY(osm_api, f, "OSMesa" #f)
static const bk_dl_entry osm_entries[] = {
    OSM_ENTRY(CreateContextAttribs), OSM_ENTRY(MakeCurrent), OSM_ENTRY(GetCurrentContext),
    OSM_ENTRY(DestroyContext), OSM_ENTRY(GetProcAddress),
};
#undef OSM_ENTRY

static osm_api osm_fn;
static bk_dl_library osm_lib = {"BUCKLE_OSMESA_LIB", "libOSMesa.so.8", "libosmesa6", "Mesa >= 11", osm_entries,
                                sizeof osm_entries / sizeof *osm_entries, &osm_fn, 0};

/* The entry points, loaded at the first call; NULL with a message when not. */
static const osm_api *osm_load(bk_err *err)
{
    return bk_dl_load(&osm_lib, err) == 0 ? &osm_fn : NULL;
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
    osm_ctx *c = bk_calloc(1, sizeof *c, err, "the OSMesa context");
    if (!c)
        return NULL;
    c->api = api;
    c->ctx = api->CreateContextAttribs(attribs, NULL);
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
    if (!c->api->MakeCurrent(c->ctx, c->pixels, OSM_UNSIGNED_BYTE, OSM_DEFAULT_PX, OSM_DEFAULT_PX))
        return bk_err_set(err, "OSMesaMakeCurrent failed");
    return 0;
}

static void osm_destroy(void *ctx)
{
    osm_ctx *c = ctx;
    if (!c)
        return;
    if (c->api->GetCurrentContext() == c->ctx)
        c->api->MakeCurrent(NULL, NULL, OSM_UNSIGNED_BYTE, 0, 0);
    c->api->DestroyContext(c->ctx);
    free(c);
}

static bk_dl_fn osm_get_proc(void *ctx, const char *name)
{
    osm_ctx *c = ctx;
    return c->api->GetProcAddress(name);
}

const bk_gl_backend bk_gl_backend_osmesa = {
    "osmesa", osm_create, osm_make_current, osm_destroy, osm_get_proc
};
