/* Tests of the ensemble: independence of the thread count, and that one
 * unperturbed member is exactly the plain run. */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support_files.h"
#include "app/ensemble.h"
#include "app/run.h"

static void small_scene(bk_scene *s)
{
    bk_err err;
    cr_assert_eq(bk_scene_load(s, "paper-fast", &err), 0, "%s", err.msg);
    cr_assert_eq(bk_scene_set(s, "filament.N=40", &err), 0);
    cr_assert_eq(bk_scene_set(s, "protocol.t_end=0.08", &err), 0);
    cr_assert_eq(bk_scene_set(s, "output.shapes_at=0.0625", &err), 0);
    cr_assert_eq(bk_scene_set(s, "frames.enabled=false", &err), 0);
}

Test(ensemble, same_numbers_whatever_the_thread_count)
{
    static bk_scene s;
    small_scene(&s);
    char d1[] = "/tmp/buckle-ens1-XXXXXX", d2[] = "/tmp/buckle-ens2-XXXXXX", a[256], b[256];
    cr_assert(mkdtemp(d1) && mkdtemp(d2));
    bk_err err;
    bk_ensemble_opts o1 = {.members = 5, .seed = 3, .perturb_m = 2e-4, .perturb_modes = 8, .jobs = 1, .dir = d1, .quiet = 1};
    bk_ensemble_opts o2 = o1;
    o2.jobs = 3;
    o2.dir = d2;
    cr_assert_eq(bk_ensemble_run(&s, &o1, &err), 0, "%s", err.msg);
    cr_assert_eq(bk_ensemble_run(&s, &o2, &err), 0, "%s", err.msg);
    snprintf(a, sizeof a, "%s/ensemble.csv", d1);
    snprintf(b, sizeof b, "%s/ensemble.csv", d2);
    support_same_file(a, b);
    /* and the members really differ from each other: the perturbation acts */
    size_t n;
    snprintf(a, sizeof a, "%s/ensemble_members.csv", d1);
    char *t = support_slurp(a, &n);
    char *l1 = strchr(t, '\n') + 1, *l2 = strchr(l1, '\n') + 1;
    cr_assert(strncmp(strchr(l1, ','), strchr(l2, ','), 40) != 0, "members 0 and 1 are identical");
    free(t);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf %s %s", d1, d2);
    system(cmd);
}

Test(ensemble, one_unperturbed_member_is_the_plain_run)
{
    static bk_scene s;
    small_scene(&s);
    char d1[] = "/tmp/buckle-ens3-XXXXXX", d2[] = "/tmp/buckle-plain-XXXXXX", a[256], b[256];
    cr_assert(mkdtemp(d1) && mkdtemp(d2));
    bk_err err;
    bk_ensemble_opts o = {.members = 1, .seed = 9, .perturb_m = 0.0, .perturb_modes = 8, .jobs = 2, .dir = d1, .quiet = 1};
    cr_assert_eq(bk_ensemble_run(&s, &o, &err), 0, "%s", err.msg);
    bk_run_opts ro = {.out_dir = d2, .quiet = 1};
    cr_assert_eq(bk_run_execute(&s, &ro, &err), 0, "%s", err.msg);
    const char *files[] = {"forces.csv", "kappa.csv", "shapes/shape_t000000.062500000.csv"};
    for (int i = 0; i < 3; i++) {
        snprintf(a, sizeof a, "%s/member_0000/%s", d1, files[i]);
        snprintf(b, sizeof b, "%s/%s", d2, files[i]);
        support_same_file(a, b);
    }
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf %s %s", d1, d2);
    system(cmd);
}
