/* dl: owns the process-wide table of libraries opened with dlopen (by the
 * name asked for), the conversion of dlsym's object pointer to a function
 * pointer, and the binding of a library's entry points into a caller's
 * table, all or an error naming the one missing. */
#include "base/dl.h"

#include <dlfcn.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_LIBS = 8 };

static pthread_mutex_t dl_mu = PTHREAD_MUTEX_INITIALIZER;
static struct {
    char name[256];
    void *handle;
} dl_libs[MAX_LIBS];

void *bk_dl_open(const char *env, const char *default_name, const char *package, bk_err *err)
{
    const char *v = env ? getenv(env) : NULL;
    const char *name = v && v[0] ? v : default_name;
    void *h = NULL;
    pthread_mutex_lock(&dl_mu);
    int i = 0;
    for (; i < MAX_LIBS && dl_libs[i].handle; i++)
        if (strcmp(dl_libs[i].name, name) == 0) {
            h = dl_libs[i].handle;
            break;
        }
    if (!h) {
        /* RTLD_LOCAL: the library's symbols stay out of the global scope,
         * so two GL libraries (OSMesa's glapi, glvnd's) cannot collide. */
        h = dlopen(name, RTLD_NOW | RTLD_LOCAL);
        if (!h) {
            const char *why = dlerror();
            if (v && v[0])
                bk_err_set(err, "cannot load %s (named by %s): %s", name, env,
                           why ? why : "dlopen failed");
            else
                bk_err_set(err, "cannot load %s (Debian package %s): %s", name,
                           package ? package : "?", why ? why : "dlopen failed");
        } else if (i < MAX_LIBS && strlen(name) < sizeof dl_libs[i].name) {
            strcpy(dl_libs[i].name, name);
            dl_libs[i].handle = h;
        }
    }
    pthread_mutex_unlock(&dl_mu);
    return h;
}

bk_dl_fn bk_dl_sym(void *lib, const char *name)
{
    void *p = lib ? dlsym(lib, name) : NULL;
    bk_dl_fn f = NULL;
    /* ISO C has no conversion from object to function pointer; POSIX
     * guarantees the representation is the same. */
    memcpy(&f, &p, sizeof f);
    return f;
}

/* Fills api with every entry of entries[0..n) from lib, or names the first
 * one missing (the table is then partly filled). */
static int dl_bind(void *lib, const char *lib_name, const bk_dl_entry *entries, size_t n, void *api,
                   const char *needs, bk_err *err)
{
    for (size_t i = 0; i < n; i++) {
        bk_dl_fn f = bk_dl_sym(lib, entries[i].symbol);
        if (!f)
            return bk_err_set(err, "the loaded %s lacks %s%s%s%s", lib_name, entries[i].symbol,
                              needs ? " (needs " : "", needs ? needs : "", needs ? ")" : "");
        /* Every function pointer has the same representation (POSIX), so
         * the field takes f's bytes whatever its exact type. */
        memcpy((char *)api + entries[i].offset, &f, sizeof f);
    }
    return 0;
}

int bk_dl_load(bk_dl_library *l, bk_err *err)
{
    static pthread_mutex_t load_mu = PTHREAD_MUTEX_INITIALIZER;
    pthread_mutex_lock(&load_mu);
    if (!l->loaded) {
        void *h = bk_dl_open(l->env, l->soname, l->package, err);
        l->loaded = h && dl_bind(h, l->soname, l->entries, l->n_entries, l->api, l->needs, err) == 0;
    }
    int rc = l->loaded ? 0 : -1;
    pthread_mutex_unlock(&load_mu);
    return rc;
}
