/* support_sim: see support_sim.h. */
#include "support_sim.h"

#include <criterion/criterion.h>
#include <stdlib.h>

#include "physics/shape.h"

bk_model support_paper_model(size_t N)
{
    bk_model m;
    bk_model_init(&m, N, 0.29, 4e-3, 100e-6, 2.5e9, 9.1);
    return m;
}

bk_sim *support_make_sim(size_t N, const bk_protocol_params *pp, double A0, double perturb, const char *method,
                         double atol)
{
    bk_model m = support_paper_model(N);
    double *r = malloc(2 * (N + 1) * sizeof *r);
    bk_err err;
    cr_assert_eq(bk_shape_modes(N, m.length_m, &A0, 1, r, &err), 0, "%s", err.msg);
    if (perturb > 0) cr_assert_eq(bk_shape_perturb(N, m.length_m, perturb, 8, 7, r, &err), 0);
    bk_integ_opts o;
    bk_integ_opts_default(&o);
    o.atol_m = atol;
    o.rtol = 0;
    bk_sim *s = bk_sim_alloc(&m, pp, r, method, &o, &err);
    cr_assert(s, "%s", err.msg);
    free(r);
    return s;
}
