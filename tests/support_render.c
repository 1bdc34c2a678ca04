/* support_render: see support_render.h. */
#include "support_render.h"

#include <criterion/criterion.h>
#include <math.h>
#include <string.h>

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

bk_snapshot *bk_sr_snapshot_waves(size_t n, double disp_m, double amp_m, double tension_N, double t_s, int k)
{
    const double L_m = 0.29, pi = 3.14159265358979323846;
    bk_snapshot *s = bk_snapshot_alloc(n);
    cr_assert_not_null(s);
    for (size_t i = 0; i < n; i++) {
        double x = (L_m - disp_m) * (double)i / (double)(n - 1);
        s->r_m[2 * i] = x;
        s->r_m[2 * i + 1] = amp_m * sin(3.0 * pi * x / (L_m - disp_m));
    }
    for (size_t j = 0; j + 1 < n; j++)
        s->tension_N[j] = tension_N * cos(2.0 * pi * (double)j / (double)(n - 2));
    s->disp_m = disp_m;
    s->t_s = t_s;
    s->force0_N[0] = 1e-4 * k, s->forceN_N[0] = -0.9e-4 * k;
    s->has_kappa = 1, s->n_inflect = 2;
    s->inflect_m[0] = (L_m - disp_m) / 3.0, s->inflect_m[2] = 2.0 * (L_m - disp_m) / 3.0;
    s->kappaL = 9.0 + 0.1 * k, s->kappaL_se = 0.2;
    return s;
}

bk_trace *bk_sr_trace_of(bk_snapshot *(*sample)(int), int n)
{
    bk_trace *t = bk_trace_alloc();
    cr_assert_not_null(t);
    for (int k = 0; k < n; k++) {
        bk_snapshot *s = sample(k);
        cr_assert_eq(bk_trace_push(t, s), 0);
        bk_snapshot_free(s);
    }
    bk_trace_seal(t);
    return t;
}

void bk_sr_render_two(const bk_render_opts *o, const bk_gl_backend *b, const bk_trace *run, bk_render **x,
                      bk_render **y)
{
    bk_err e = {0};
    cr_assert_not_null(*x = bk_render_alloc(o, b, &e), "%s", e.msg);
    cr_assert_not_null(*y = bk_render_alloc(o, b, &e), "%s", e.msg);
    bk_render_trace_use(*x, run);
    bk_render_trace_use(*y, run);
}

void bk_sr_render_two_free(bk_render *x, bk_render *y)
{
    bk_render_make_current(x, NULL);
    bk_render_free(x);
    bk_render_make_current(y, NULL);
    bk_render_free(y);
}

void bk_sr_opt_set(bk_render_opts *o, const char *key, const char *value)
{
    bk_err e = {0};
    for (size_t i = 0; i < bk_render_option_count; i++)
        if (strcmp(bk_render_option_table[i].key, key) == 0) {
            cr_assert_eq(bk_option_set(&bk_render_option_table[i], o, value, &e), 0, "%s", e.msg);
            return;
        }
    cr_assert_fail("no render option %s", key);
}
