/* error: the error record every layer returns its messages in.
 * Functions that can fail return 0 on success or a negative code, and fill
 * an optional bk_err with a one-line, human-readable reason. Nothing in the
 * library prints or exits; the command line decides what to do. */
#ifndef BK_PHYSICS_ERROR_H
#define BK_PHYSICS_ERROR_H

#include <stddef.h>

typedef struct bk_err {
    char msg[512];
} bk_err;

/* Formats into e (if not NULL) and returns -1, so callers can write
 * `return bk_err_set(e, "...");`. */
int bk_err_set(bk_err *e, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Prefixes the existing message with "prefix: ". Returns -1. */
int bk_err_prefix(bk_err *e, const char *prefix);

#endif
