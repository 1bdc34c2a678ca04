/* dl: shared libraries loaded at run time (dlopen), for the parts of buckle
 * that only some commands use: the GL back ends (libOSMesa, libEGL, both
 * pulling in libLLVM) and cairo for figures. A process that never asks for
 * them never maps them, which keeps `buckle --version` and a frames-off run
 * at the cost of the simulation itself. */
#ifndef BK_BASE_DL_H
#define BK_BASE_DL_H

#include <stddef.h>

#include "base/error.h"

/* Any function, as dlsym finds it; cast to the real type before calling. */
typedef void (*bk_dl_fn)(void);

/* Opens the library named by the environment variable env (when set and
 * not empty) or else default_name, once per process (later calls return
 * the same handle; it is never closed). On failure: NULL and a message
 * naming the library, the variable, the Debian package hint and dlerror(). */
void *bk_dl_open(const char *env, const char *default_name, const char *package, bk_err *err);

/* The function `name` of an open library, or NULL. */
bk_dl_fn bk_dl_sym(void *lib, const char *name);

/* One entry point of a library: its symbol and where its function pointer
 * sits in the caller's table (a struct of function pointers). */
typedef struct bk_dl_entry {
    const char *symbol;
    size_t offset;
} bk_dl_entry;
#define BK_DL_ENTRY(api_type, field, symbol) {symbol, offsetof(api_type, field)}

/* A library and the entry points a module needs from it; the module keeps
 * one, static, per library it loads. */
typedef struct bk_dl_library {
    const char *env;              /* variable that may name another file, or NULL */
    const char *soname;           /* e.g. "libtiff.so.6" */
    const char *package;          /* Debian package, for the message when it is missing */
    const char *needs;            /* version hint when an entry point is missing, or NULL */
    const bk_dl_entry *entries;
    size_t n_entries;
    void *api;                    /* the table the entries fill */
    int loaded;                   /* written by bk_dl_load only, under its lock */
} bk_dl_library;

/* Opens the library and binds every entry point into its table, once per
 * process (thread-safe). 0 when it is loaded, now or before. Otherwise -1
 * and a message naming the library, or the entry point it lacks ("the
 * loaded libtiff.so.6 lacks TIFFOpenExt (needs libtiff >= 4.5)"); the
 * table must not be used then, and a later call tries again. */
int bk_dl_load(bk_dl_library *lib, bk_err *err);

#endif
