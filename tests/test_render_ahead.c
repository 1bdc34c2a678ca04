/* A frame's ribbon built ahead, without GL, on another thread (frame.h,
 * bk_render_ribbon_build; the frames pipeline does so on the thread that
 * queues the snapshots): the frame drawn with it is byte-identical to the
 * frame drawn with the ribbon built by the renderer, with every overlay
 * and the live trace, at zoom and exaggeration; it is used only when it was
 * built for the frame's snapshot (every bead and tension), force scale and
 * options, and otherwise the renderer builds its own and says so. */
#include <criterion/criterion.h>

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "physics/snapshot.h"
#include "render/frame.h"
#include "support_render.h"

enum { NF = 6 };

static bk_snapshot *snap_k(int k)
{
    return bk_sr_snapshot_waves(121, 0.002 * (k + 1), 0.002 + 0.0015 * k, -1e-4 * (1 + k), 0.25 * k, k);
}

/* The ribbons of NF snapshots, built on a thread of their own. */
typedef struct build_job {
    const bk_render_opts *o;
    bk_snapshot **s;
    bk_render_ribbon *fr[NF];
    double fmax_N;
    int rc;
} build_job;

static void *build_main(void *arg)
{
    build_job *j = arg;
    bk_err e = {0};
    j->rc = 0;
    for (int k = 0; k < NF && j->rc == 0; k++)
        if (!(j->fr[k] = bk_render_ribbon_alloc(j->o, &e)) ||
            bk_render_ribbon_build(j->fr[k], j->s[k], j->fmax_N, &e) != 0)
            j->rc = -1;
    return NULL;
}

/* Renders the snapshots with the ribbons built ahead (x) and without (y)
 * and asserts every frame the same; returns how many frames x drew with
 * the ribbon given (bk_render_frame_ahead returned 0). shift: hand frame k
 * the ribbon of frame k + shift (mod NF). */
static int frames_alike(const bk_render_opts *o, const bk_render_opts *built_with, int shift, double fmax_x)
{
    bk_snapshot *s[NF];
    for (int k = 0; k < NF; k++)
        s[k] = snap_k(k);
    bk_trace *run = bk_sr_trace_of(snap_k, NF);
    build_job j = {built_with, s, {0}, 2e-4, 0};
    pthread_t t;
    cr_assert_eq(pthread_create(&t, NULL, build_main, &j), 0);
    pthread_join(t, NULL);
    cr_assert_eq(j.rc, 0, "a ribbon could not be built");
    bk_render *x, *y;
    bk_sr_render_two(o, NULL, run, &x, &y);
    bk_err e = {0};
    size_t bytes = (size_t)3 * bk_render_width(x) * bk_render_height(x);
    uint8_t *a = malloc(bytes), *b = malloc(bytes);
    int used = 0;
    for (int k = 0; k < NF; k++) {
        cr_assert_eq(bk_render_make_current(x, &e), 0, "%s", e.msg);
        int rc = bk_render_frame_ahead(x, s[k], fmax_x, j.fr[(k + shift) % NF], &e);
        cr_assert_geq(rc, 0, "%s", e.msg);
        used += rc == 0;
        cr_assert_eq(bk_render_read_rgb(x, a, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(y, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(y, s[k], fmax_x, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(y, b, &e), 0, "%s", e.msg);
        size_t diff = 0;
        for (size_t i = 0; i < bytes; i++)
            diff += a[i] != b[i];
        cr_expect_eq(diff, 0, "frame %d: %zu bytes differ", k, diff);
    }
    free(a);
    free(b);
    bk_sr_render_two_free(x, y);
    for (int k = 0; k < NF; k++) {
        bk_render_ribbon_free(j.fr[k]);
        bk_snapshot_free(s[k]);
    }
    bk_trace_free(run);
    return used;
}

Test(render_ahead, frames_with_ribbons_built_ahead_identical)
{
    bk_render_opts o = bk_sr_opts_all();
    cr_expect_eq(frames_alike(&o, &o, 0, 2e-4), NF, "every ribbon built ahead is used");
    bk_sr_opt_set(&o, "zoom", "1.5");
    bk_sr_opt_set(&o, "exaggeration", "3");
    cr_expect_eq(frames_alike(&o, &o, 0, 2e-4), NF, "at zoom and exaggeration too");
}

/* A ribbon of another snapshot, of another force scale or of other
 * options is not used: the frames are still the right ones. */
Test(render_ahead, a_ribbon_not_the_frames_is_not_used)
{
    bk_render_opts o = bk_sr_opts_all(), wide = o;
    bk_sr_opt_set(&wide, "ribbon_width", "6");
    cr_expect_eq(frames_alike(&o, &o, 1, 2e-4), 0, "ribbons of other snapshots");
    cr_expect_eq(frames_alike(&o, &o, 0, 3e-4), 0, "ribbons of another force scale");
    cr_expect_eq(frames_alike(&o, &wide, 0, 2e-4), 0, "ribbons of another width");
}

/* Two snapshots at the same time and displacement that differ in one
 * bead's position, or in one segment's tension only: the ribbon of one is
 * not used for the other. */
Test(render_ahead, a_ribbon_of_another_shape_at_the_same_time_is_not_used)
{
    bk_render_opts o = bk_sr_opts_all();
    bk_snapshot *a = snap_k(2), *moved = snap_k(2), *pulled = snap_k(2);
    moved->r_m[2 * 60 + 1] += 1e-3;   /* the middle bead 1 mm up */
    pulled->tension_N[10] *= 2.0;
    bk_err e = {0};
    bk_render_ribbon *fr = bk_render_ribbon_alloc(&o, &e);
    cr_assert_not_null(fr, "%s", e.msg);
    cr_assert_eq(bk_render_ribbon_build(fr, a, 2e-4, &e), 0, "%s", e.msg);
    bk_render *x, *y;
    bk_sr_render_two(&o, NULL, NULL, &x, &y);
    size_t bytes = (size_t)3 * bk_render_width(x) * bk_render_height(x);
    uint8_t *p = malloc(bytes), *q = malloc(bytes);
    const bk_snapshot *const others[2] = {moved, pulled};
    for (int k = 0; k < 2; k++) {
        cr_assert_eq(bk_render_make_current(x, &e), 0, "%s", e.msg);
        cr_expect_eq(bk_render_frame_ahead(x, others[k], 2e-4, fr, &e), 1, "case %d: the ribbon of a was used", k);
        cr_assert_eq(bk_render_read_rgb(x, p, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_make_current(y, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_frame(y, others[k], 2e-4, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(y, q, &e), 0, "%s", e.msg);
        cr_expect_eq(memcmp(p, q, bytes), 0, "case %d: the frame is not its snapshot's", k);
    }
    cr_assert_eq(bk_render_make_current(x, &e), 0, "%s", e.msg);
    cr_expect_eq(bk_render_frame_ahead(x, a, 2e-4, fr, &e), 0, "its own snapshot's frame uses it");
    free(p);
    free(q);
    bk_sr_render_two_free(x, y);
    bk_render_ribbon_free(fr);
    bk_snapshot_free(a);
    bk_snapshot_free(moved);
    bk_snapshot_free(pulled);
}
