/* warn: the process-wide warning channel (see include/base/warn.h). */
#include "base/warn.h"

#include <stdarg.h>
#include <stdio.h>

static void to_stderr(void *ctx, const char *msg)
{
    (void)ctx;
    fprintf(stderr, "buckle: warning: %s\n", msg);
}

static bk_warn_fn handler = to_stderr;
static void *handler_ctx;
static long count;

bk_warn_fn bk_warn_set_handler(bk_warn_fn fn, void *ctx)
{
    bk_warn_fn old = handler;
    handler = fn ? fn : to_stderr;
    handler_ctx = ctx;
    return old;
}

void bk_warn(const char *fmt, ...)
{
    char msg[600];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    count++;
    handler(handler_ctx, msg);
}

long bk_warn_count(void) { return count; }
