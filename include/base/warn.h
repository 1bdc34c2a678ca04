/* warn: warnings a library cannot return as errors because the work goes on
 * (a value outside its plausible range, frames a times file does not list).
 * The program installs one handler; the default writes
 * "buckle: warning: ..." to stderr. Tests install their own to capture them. */
#ifndef BK_BASE_WARN_H
#define BK_BASE_WARN_H

#include "base/error.h"

typedef void (*bk_warn_fn)(void *ctx, const char *msg);

/* Installs fn (NULL restores the default) and returns the previous one. */
bk_warn_fn bk_warn_set_handler(bk_warn_fn fn, void *ctx);
void bk_warn(const char *fmt, ...) BK_PRINTF(1, 2);
/* Warnings issued so far in this process (for summaries and tests). */
long bk_warn_count(void);

#endif
