/* support_render: see support_render.h. */
#include "support_render.h"

#include <criterion/criterion.h>

void bk_sr_skip_without(const bk_gl_backend *b)
{
    bk_err e = {0};
    bk_gl *g = bk_gl_alloc(b, 8, 8, 0, &e);
    if (!g)
        cr_skip_test("no %s context: %s", b->name, e.msg);
    bk_gl_free(g);
}

bk_render_opts bk_sr_opts_all(void)
{
    bk_render_opts o;
    bk_err e = {0};
    cr_assert_eq(bk_render_opts_defaults(&o, &e), 0, "%s", e.msg);
    o.brackets = 1;
    o.trace = 1;
    return o;
}
