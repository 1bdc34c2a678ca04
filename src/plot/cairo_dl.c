/* cairo_dl: owns the process-wide cairo function table and its loading. */
#include "plot/cairo_dl.h"

#include <pthread.h>

#include "base/dl.h"

bk_cairo_api bk_cairo;

static pthread_mutex_t cairo_mu = PTHREAD_MUTEX_INITIALIZER;
static int cairo_ok;

int bk_cairo_load(bk_err *err)
{
    pthread_mutex_lock(&cairo_mu);
    int rc = 0;
    if (!cairo_ok) {
        void *lib = bk_dl_open("BUCKLE_CAIRO_LIB", "libcairo.so.2", "libcairo2", err);
        void *fc = lib ? bk_dl_open(NULL, "libfontconfig.so.1", "libfontconfig1", err) : NULL;
        bk_cairo_api t;
        const char *missing = NULL;
#define BK_CAIRO_LOAD(ret, name, params)                                   \
        if (!missing && !(t.name = (ret(*) params)bk_dl_sym(lib, "cairo_" #name))) \
            missing = "cairo_" #name;
        if (!fc)
            rc = -1;
        else {
            BK_CAIRO_LIST(BK_CAIRO_LOAD)
            if (!missing && !(t.fc_fini = (void (*)(void))bk_dl_sym(fc, "FcFini")))
                missing = "FcFini";
            if (missing)
                rc = bk_err_set(err, "the loaded cairo or fontconfig has no %s (needs cairo >= 1.16)",
                                missing);
        }
#undef BK_CAIRO_LOAD
        if (rc == 0) {
            bk_cairo = t;
            cairo_ok = 1;
        }
    }
    pthread_mutex_unlock(&cairo_mu);
    return rc;
}

int bk_cairo_loaded(void)
{
    pthread_mutex_lock(&cairo_mu);
    int ok = cairo_ok;
    pthread_mutex_unlock(&cairo_mu);
    return ok;
}
