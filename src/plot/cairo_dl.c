/* cairo_dl: owns the process-wide cairo function table and its loading. */
#include "plot/cairo_dl.h"

#include <pthread.h>

#include "base/dl.h"

bk_cairo_api bk_cairo;

#define BK_CAIRO_ENTRY(ret, name, params) BK_DL_ENTRY(bk_cairo_api, name, "cairo_" #name),
static const bk_dl_entry cairo_entries[] = {BK_CAIRO_LIST(BK_CAIRO_ENTRY)};
#undef BK_CAIRO_ENTRY
static const bk_dl_entry fc_entries[] = {BK_DL_ENTRY(bk_cairo_api, fc_fini, "FcFini")};
static bk_dl_library cairo_lib = {"BUCKLE_CAIRO_LIB", "libcairo.so.2", "libcairo2", "cairo >= 1.16", cairo_entries,
                                  sizeof cairo_entries / sizeof *cairo_entries, &bk_cairo, 0};
static bk_dl_library fc_lib = {NULL, "libfontconfig.so.1", "libfontconfig1", NULL, fc_entries, 1, &bk_cairo, 0};

static pthread_mutex_t cairo_mu = PTHREAD_MUTEX_INITIALIZER;
static int cairo_ok;

int bk_cairo_load(bk_err *err)
{
    int ok = bk_dl_load(&cairo_lib, err) == 0 && bk_dl_load(&fc_lib, err) == 0;
    pthread_mutex_lock(&cairo_mu);
    cairo_ok = ok;
    pthread_mutex_unlock(&cairo_mu);
    return ok ? 0 : -1;
}

int bk_cairo_loaded(void)
{
    pthread_mutex_lock(&cairo_mu);
    int ok = cairo_ok;
    pthread_mutex_unlock(&cairo_mu);
    return ok;
}
