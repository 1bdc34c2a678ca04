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
