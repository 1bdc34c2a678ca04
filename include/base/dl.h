/* dl: shared libraries loaded at run time (dlopen), for the parts of buckle
 * that only some commands use: the GL back ends (libOSMesa, libEGL, both
 * pulling in libLLVM) and cairo for figures. A process that never asks for
 * them never maps them, which keeps `buckle --version` and a frames-off run
 * at the cost of the simulation itself. */
#ifndef BK_BASE_DL_H
#define BK_BASE_DL_H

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

#endif
