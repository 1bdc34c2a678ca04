/* error: formatting of bk_err messages (see include/physics/error.h). */
#include "physics/error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int bk_err_set(bk_err *e, const char *fmt, ...)
{
    if (e) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(e->msg, sizeof e->msg, fmt, ap);
        va_end(ap);
    }
    return -1;
}

int bk_err_prefix(bk_err *e, const char *prefix)
{
    if (e) {
        char tmp[sizeof e->msg];
        snprintf(tmp, sizeof tmp, "%s: %s", prefix, e->msg);
        memcpy(e->msg, tmp, sizeof tmp);
    }
    return -1;
}
