/* error: formatting and classifying bk_err records (see include/base/error.h). */
#include "base/error.h"

#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int vset(bk_err *e, bk_err_class cls, const char *fmt, va_list ap)
{
    if (e) {
        vsnprintf(e->msg, sizeof e->msg, fmt, ap);
        e->cls = cls;
        e->signal = 0;
    }
    return -1;
}

#define DEFINE_SETTER(fn, cls)                            \
    int fn(bk_err *e, const char *fmt, ...)               \
    {                                                     \
        va_list ap;                                       \
        va_start(ap, fmt);                                \
        vset(e, cls, fmt, ap);                            \
        va_end(ap);                                       \
        return -1;                                        \
    }
DEFINE_SETTER(bk_err_set, BK_ERR_RUN)
DEFINE_SETTER(bk_err_input, BK_ERR_INPUT)
DEFINE_SETTER(bk_err_io, BK_ERR_IO)

int bk_err_nomem(bk_err *e, const char *what)
{
    bk_err_set(e, "out of memory%s%s", what && *what ? " for " : "", what ? what : "");
    return bk_err_reclass(e, BK_ERR_NOMEM);
}

void *bk_calloc(size_t n, size_t size, bk_err *e, const char *what)
{
    /* The overflow is checked here, not left to calloc: a sanitizer's
     * calloc aborts on it instead of returning NULL. */
    void *p = size && n > SIZE_MAX / size ? NULL : calloc(n ? n : 1, size ? size : 1);
    if (!p) bk_err_nomem(e, what);
    return p;
}

void *bk_malloc_n(size_t n, size_t size, bk_err *e, const char *what)
{
    void *p = size && n > SIZE_MAX / size ? NULL : malloc(n && size ? n * size : 1);
    if (!p) bk_err_nomem(e, what);
    return p;
}

int bk_grow(void **p, size_t *cap, size_t need, size_t size, bk_err *e, const char *what)
{
    if (need <= *cap)
        return 0;
    size_t c = *cap ? *cap : 64;
    while (c < need && c <= SIZE_MAX / 2)
        c *= 2;
    void *q = c >= need && size && c <= SIZE_MAX / size ? realloc(*p, c * size) : NULL;
    if (!q)
        return bk_err_nomem(e, what);
    *p = q;
    *cap = c;
    return 0;
}

int bk_err_reclass(bk_err *e, bk_err_class cls)
{
    if (e) e->cls = cls;
    return -1;
}

int bk_err_prefix(bk_err *e, const char *prefix)
{
    if (e) {
        char tmp[sizeof e->msg];
        int n = snprintf(tmp, sizeof tmp, "%s: ", prefix);
        if (n > 0 && (size_t)n < sizeof tmp) {
            size_t room = sizeof tmp - (size_t)n;
            memcpy(tmp + n, e->msg, strnlen(e->msg, room - 1));
            tmp[(size_t)n + strnlen(e->msg, room - 1)] = 0;
        }
        memcpy(e->msg, tmp, sizeof tmp);
    }
    return -1;
}

int bk_err_exit_status(const bk_err *e)
{
    switch (e->cls) {
    case BK_ERR_INPUT: return BK_EXIT_USAGE;
    case BK_ERR_INTERRUPTED: return e->signal > 0 ? 128 + e->signal : BK_EXIT_INTERRUPTED;
    case BK_ERR_RUN:
    case BK_ERR_IO:
    case BK_ERR_NOMEM: return BK_EXIT_FAILED;
    }
    return BK_EXIT_FAILED;
}

const char *bk_err_class_name(bk_err_class cls)
{
    switch (cls) {
    case BK_ERR_RUN: return "run failed";
    case BK_ERR_INPUT: return "bad input";
    case BK_ERR_IO: return "I/O error";
    case BK_ERR_NOMEM: return "out of memory";
    case BK_ERR_INTERRUPTED: return "interrupted";
    }
    return "error";
}
