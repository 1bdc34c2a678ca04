/* glfn: owns the per-thread pointer to the current GL entry-point table and
 * fills a table through a back end's GetProcAddress. */
#include "render/glfn.h"

#include <stdio.h>
#include <string.h>

_Thread_local const bk_glfn *bk_glfn_current;

int bk_glfn_load(bk_glfn *t, bk_gl_proc (*get)(void *ctx, const char *name), void *ctx,
                 char *missing, size_t missing_len)
{
    memset(t, 0, sizeof *t);
    /* Converting between function pointer types is defined; every call
     * then goes through the field's real type. */
#define BK_GLFN_LOAD(ret, name, params)                                  \
    {                                                                   \
        bk_gl_proc f = get(ctx, "gl" #name);                            \
        if (!f) {                                                       \
            snprintf(missing, missing_len, "gl" #name);                 \
            return -1;                                                  \
        }                                                               \
        t->name = (ret(*) params)f;                                     \
    }
    BK_GLFN_LIST(BK_GLFN_LOAD)
#undef BK_GLFN_LOAD
    return 0;
}
