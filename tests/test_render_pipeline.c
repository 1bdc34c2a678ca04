/* test_render_pipeline: the threaded frame pipeline. Frame files are
 * checked by reading them back through libpng (bk_png_read): their count,
 * their order (the t_s tEXt chunk of frame k is the k-th pushed time),
 * their pixels against a direct, single-threaded render of the same
 * snapshot, and that every file left behind by a failure is whole. */
#include <criterion/criterion.h>

#include <dirent.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "app/pipeline.h"
#include "io/png.h"
#include "render/frame.h"
#include "render/gl.h"
#include "support_frames.h"

enum { NB = 61 };

/* A back end that counts the contexts it creates. */
static int contexts_created;
static void *count_create(int w, int h, bk_err *e)
{
    contexts_created++;
    return bk_gl_backend_osmesa.create(w, h, e);
}
static bk_gl_backend counting_backend(void)
{
    bk_gl_backend b = bk_gl_backend_osmesa;
    b.name = "counting";
    b.create = count_create;
    return b;
}

static void skip_without_gl(void)
{
    bk_err e = {0};
    bk_gl *g = bk_gl_alloc(&bk_gl_backend_osmesa, 8, 8, 0, &e);
    if (!g)
        cr_skip_test("no GL context: %s", e.msg);
    bk_gl_free(g);
}

static char dir[128];
static void tmpdir_make(void)
{
    snprintf(dir, sizeof dir, "/tmp/bk_test_pipe_XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
}

/* Small frames keep the test fast under the sanitizers. */
static bk_render_opts small_opts(void)
{
    bk_render_opts o;
    bk_err e = {0};
    cr_assert_eq(bk_render_opts_defaults(&o, &e), 0, "%s", e.msg);
    o.width_px = 160;
    o.height_px = 80;
    o.scale_mm_per_px = 2.0;
    return o;
}

/* Snapshot k: a sine whose amplitude grows with k, so frames differ. */
static void snap_fill(bk_snapshot *s, int k)
{
    for (size_t i = 0; i < NB; i++) {
        double u = (double)i / (NB - 1);
        s->r_m[2 * i] = 0.28 * u;
        s->r_m[2 * i + 1] = 0.002 * k * sin(3.14159265358979 * 3.0 * u);
    }
    for (size_t i = 0; i + 1 < NB; i++)
        s->tension_N[i] = -1e-4 * (k + 1);
    s->t_s = 0.25 * k;
    s->disp_m = 0.01;
    s->index = k;
}

static bk_pipeline_opts popts(const bk_render_opts *ro, const char *frames_dir)
{
    bk_pipeline_opts o;
    memset(&o, 0, sizeof o);
    o.frames = 1;
    o.frames_dir = frames_dir;
    o.n_beads = NB;
    o.render = ro;
    o.force_max_N = 2e-3;
    o.png = (bk_png_write_opts){ .zlib_level = 1, .filter_none = 1 };
    o.scene_name = "test-scene";
    o.encoders = 3;
    o.queue_len = 2;
    return o;
}

static void frame_path(char *buf, size_t len, const char *d, int k)
{
    snprintf(buf, len, "%s/frame_%05d.png", d, k);
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

Test(pipeline, no_frames_no_context_no_files)
{
    tmpdir_make();
    char frames[256];
    snprintf(frames, sizeof frames, "%s/frames", dir);
    bk_render_opts ro = small_opts();
    bk_gl_backend b = counting_backend();
    bk_pipeline_opts o = popts(&ro, frames);
    o.frames = 0;
    o.backend = &b;
    contexts_created = 0;
    bk_err e = {0};
    bk_pipeline *p = bk_pipeline_start(&o, &e);
    cr_assert_not_null(p, "%s", e.msg);
    bk_snapshot *s = bk_snapshot_alloc(NB);
    for (int k = 0; k < 5; k++) {
        snap_fill(s, k);
        cr_assert_eq(bk_pipeline_push(p, s, &e), 0, "%s", e.msg);
    }
    cr_expect_eq(bk_pipeline_finish(p, &e), 0, "%s", e.msg);
    cr_expect_eq(contexts_created, 0, "a GL context was created with frames off");
    cr_expect(!exists(frames), "frames directory created with frames off");
    cr_expect_eq(bk_pipeline_frames_written(p), 0);
    bk_pipeline_free(p);
    bk_snapshot_free(s);
    bk_sf_rmtree(dir);
}

Test(pipeline, frames_in_order_and_identical_to_a_direct_render)
{
    skip_without_gl();
    tmpdir_make();
    bk_render_opts ro = small_opts();
    bk_gl_backend b = counting_backend();
    bk_pipeline_opts o = popts(&ro, dir);
    o.backend = &b;
    contexts_created = 0;
    bk_err e = {0};
    bk_pipeline *p = bk_pipeline_start(&o, &e);
    cr_assert_not_null(p, "%s", e.msg);
    enum { NF = 12 };
    bk_snapshot *s = bk_snapshot_alloc(NB);
    for (int k = 0; k < NF; k++) {
        snap_fill(s, k);
        cr_assert_eq(bk_pipeline_push(p, s, &e), 0, "%s", e.msg);
    }
    cr_assert_eq(bk_pipeline_finish(p, &e), 0, "%s", e.msg);
    cr_expect_eq(bk_pipeline_frames_written(p), NF);
    cr_expect_eq(contexts_created, 1);
    bk_pipeline_free(p);

    /* the reference: the same snapshots drawn on this thread */
    bk_render *r = bk_render_alloc(&ro, NULL, &e);
    cr_assert_not_null(r, "%s", e.msg);
    int w = bk_render_width(r), h = bk_render_height(r);
    uint8_t *ref = malloc((size_t)3 * w * h);
    char path[256];
    for (int k = 0; k < NF; k++) {
        frame_path(path, sizeof path, dir, k + 1);
        bk_image img;
        cr_assert_eq(bk_png_read(path, 1, &img, &e), 0, "%s", e.msg);
        cr_expect_eq(img.width, w);
        cr_expect_eq(img.height, h);
        const char *t = bk_image_text(&img, "t_s");
        cr_assert_not_null(t, "frame %d has no t_s", k + 1);
        cr_expect_float_eq(strtod(t, NULL), 0.25 * k, 1e-12, "frame %d holds t = %s", k + 1, t);
        cr_expect_str_eq(bk_image_text(&img, "scene"), "test-scene");
        snap_fill(s, k);
        cr_assert_eq(bk_render_frame(r, s, o.force_max_N, &e), 0, "%s", e.msg);
        cr_assert_eq(bk_render_read_rgb(r, ref, &e), 0, "%s", e.msg);
        cr_expect_eq(memcmp(img.rgb, ref, (size_t)3 * w * h), 0, "frame %d differs", k + 1);
        bk_image_free(&img);
    }
    frame_path(path, sizeof path, dir, NF + 1);
    cr_expect(!exists(path), "one frame too many");
    free(ref);
    bk_render_free(r);
    bk_snapshot_free(s);
    bk_sf_rmtree(dir);
}

/* Runs of fewer frames than an encoder is woken for (the frames pipeline
 * wakes a sleeping one only once several wait), and a few more, with one
 * encoder, three, and as many as needed, with the default snapshot ring
 * and a ring of two: every frame is written, and no more. */
static int frames_whole(const char *d);

Test(pipeline, every_frame_of_a_short_run_is_written, .timeout = 120)
{
    skip_without_gl();
    static const int n_frames[] = { 1, 2, 3, 4, 7 };
    static const int encoders[] = { 1, 3, 0 };
    static const size_t queues[] = { 0, 2 };
    bk_render_opts ro = small_opts();
    bk_snapshot *s = bk_snapshot_alloc(NB);
    for (size_t a = 0; a < sizeof n_frames / sizeof n_frames[0]; a++)
        for (size_t b = 0; b < sizeof encoders / sizeof encoders[0]; b++)
            for (size_t c = 0; c < sizeof queues / sizeof queues[0]; c++) {
                tmpdir_make();
                bk_pipeline_opts o = popts(&ro, dir);
                o.encoders = encoders[b];
                o.queue_len = queues[c];
                bk_err e = {0};
                bk_pipeline *p = bk_pipeline_start(&o, &e);
                cr_assert_not_null(p, "%s", e.msg);
                for (int k = 0; k < n_frames[a]; k++) {
                    snap_fill(s, k);
                    cr_assert_eq(bk_pipeline_push(p, s, &e), 0, "%s", e.msg);
                }
                cr_assert_eq(bk_pipeline_finish(p, &e), 0, "%s", e.msg);
                cr_expect_eq(bk_pipeline_frames_written(p), (size_t)n_frames[a],
                             "%d frames, %d encoders, ring %zu: %zu written", n_frames[a], encoders[b], queues[c],
                             bk_pipeline_frames_written(p));
                bk_pipeline_free(p);
                cr_expect_eq(frames_whole(dir), n_frames[a], "%d frames, %d encoders, ring %zu: files",
                             n_frames[a], encoders[b], queues[c]);
                bk_sf_rmtree(dir);
            }
    bk_snapshot_free(s);
}

/* Every frame_*.png left in d reads back whole; returns how many. */
static int frames_whole(const char *d)
{
    DIR *dp = opendir(d);
    cr_assert_not_null(dp);
    struct dirent *ent;
    int n = 0;
    while ((ent = readdir(dp)) != NULL) {
        char path[512];
        snprintf(path, sizeof path, "%s/%s", d, ent->d_name);
        struct stat st;
        if (strncmp(ent->d_name, "frame_", 6) != 0 || stat(path, &st) != 0 || !S_ISREG(st.st_mode))
            continue;
        cr_expect(strstr(ent->d_name, ".tmp") == NULL, "temporary file %s left", ent->d_name);
        bk_image img;
        bk_err e = {0};
        cr_expect_eq(bk_png_read(path, 0, &img, &e), 0, "not whole: %s", e.msg);
        bk_image_free(&img);
        n++;
    }
    closedir(dp);
    return n;
}

Test(pipeline, encoder_failure_stops_everything_with_its_message)
{
    skip_without_gl();
    tmpdir_make();
    /* Frame 4 cannot be written: a non-empty directory holds its name. */
    char blocker[256], inside[300];
    frame_path(blocker, sizeof blocker, dir, 4);
    cr_assert_eq(mkdir(blocker, 0777), 0);
    snprintf(inside, sizeof inside, "%s/keep", blocker);
    FILE *f = fopen(inside, "w");
    cr_assert_not_null(f);
    fclose(f);

    bk_render_opts ro = small_opts();
    bk_pipeline_opts o = popts(&ro, dir);
    bk_err e = {0};
    bk_pipeline *p = bk_pipeline_start(&o, &e);
    cr_assert_not_null(p, "%s", e.msg);
    bk_snapshot *s = bk_snapshot_alloc(NB);
    int stopped_at = -1;
    for (int k = 0; k < 200 && stopped_at < 0; k++) {
        snap_fill(s, k % 20);
        if (bk_pipeline_push(p, s, &e) != 0)
            stopped_at = k;
    }
    cr_expect_geq(stopped_at, 3, "push failed before frame 4 was even drawn");
    cr_expect_not_null(strstr(e.msg, "frame_00004.png"), "push message: %s", e.msg);
    bk_err e2 = {0};
    cr_expect_eq(bk_pipeline_finish(p, &e2), -1);
    cr_expect_not_null(strstr(e2.msg, "frame_00004.png"), "finish message: %s", e2.msg);
    int n = frames_whole(dir);
    cr_expect_eq((size_t)n, bk_pipeline_frames_written(p));
    cr_expect_lt(n, 200);
    bk_pipeline_free(p);
    bk_snapshot_free(s);
    bk_sf_rmtree(dir);
}

Test(pipeline, interrupt_finishes_the_frames_in_hand)
{
    skip_without_gl();
    tmpdir_make();
    bk_render_opts ro = small_opts();
    static volatile sig_atomic_t flag;
    flag = 0;
    bk_pipeline_opts o = popts(&ro, dir);
    o.interrupt = &flag;
    bk_err e = {0};
    bk_pipeline *p = bk_pipeline_start(&o, &e);
    cr_assert_not_null(p, "%s", e.msg);
    bk_snapshot *s = bk_snapshot_alloc(NB);
    for (int k = 0; k < 6; k++) {
        snap_fill(s, k);
        cr_assert_eq(bk_pipeline_push(p, s, &e), 0, "%s", e.msg);
    }
    flag = 1;   /* what the caller's SIGINT handler does */
    snap_fill(s, 6);
    cr_expect_eq(bk_pipeline_push(p, s, &e), -1, "push went on after the interrupt");
    cr_expect_not_null(strstr(e.msg, "interrupted"), "%s", e.msg);
    cr_expect_eq(bk_pipeline_finish(p, &e), -1);
    cr_expect_not_null(strstr(e.msg, "interrupted"), "%s", e.msg);
    size_t n = bk_pipeline_frames_written(p);
    cr_expect_leq(n, 6);
    cr_expect_eq(frames_whole(dir), (int)n);
    char path[256];
    for (size_t k = 1; k <= n; k++) {   /* the frames written are the first n, in order */
        frame_path(path, sizeof path, dir, (int)k);
        cr_expect(exists(path), "frame %zu missing among the first %zu", k, n);
    }
    bk_pipeline_free(p);
    bk_snapshot_free(s);
    bk_sf_rmtree(dir);
}

Test(pipeline, setup_errors_come_back_from_start)
{
    tmpdir_make();
    bk_render_opts ro = small_opts();
    snprintf(ro.font, sizeof ro.font, "/nonexistent/font.ttf");
    bk_pipeline_opts o = popts(&ro, dir);
    bk_err e = {0};
    bk_pipeline *p = bk_pipeline_start(&o, &e);
    cr_expect_null(p);
    cr_expect_not_null(strstr(e.msg, "/nonexistent/font.ttf"), "%s", e.msg);
    bk_pipeline_free(p);
    bk_sf_rmtree(dir);
}

/* A back end that takes 150 ms to find it has no context. */
static void *slow_fail_create(int w, int h, bk_err *e)
{
    (void)w, (void)h;
    usleep(150000);
    bk_err_set(e, "slow-failing back end: no context here");
    return NULL;
}

/* With start_async, start returns while the render thread still makes its
 * context: ready says 0 then, and once it has given up, -1 with the back
 * end's message, as do the first push and finish; no frame file appears.
 * A working back end started so writes every frame, and the render thread
 * warms up before the buffers exist (the start's rest runs at ready). */
Test(pipeline, an_async_start_reports_the_context_at_ready, .timeout = 60)
{
    tmpdir_make();
    bk_render_opts ro = small_opts();
    bk_gl_backend b = counting_backend();
    b.create = slow_fail_create;
    bk_pipeline_opts o = popts(&ro, dir);
    o.backend = &b;
    o.start_async = 1;
    bk_err e = {0};
    bk_pipeline *p = bk_pipeline_start(&o, &e);
    cr_assert_not_null(p, "%s", e.msg);
    cr_expect_eq(bk_pipeline_ready(p, 0, &e), 0, "ready before the back end answered");
    cr_expect_eq(bk_pipeline_ready(p, 1, &e), -1);
    cr_expect_not_null(strstr(e.msg, "slow-failing back end"), "%s", e.msg);
    bk_err e2 = {0};
    cr_expect_eq(bk_pipeline_ready(p, 0, &e2), -1, "a failed start stays failed");
    cr_expect_str_eq(e2.msg, e.msg);
    bk_snapshot *s = bk_snapshot_alloc(NB);
    snap_fill(s, 0);
    cr_expect_eq(bk_pipeline_push(p, s, &e2), -1);
    cr_expect_eq(bk_pipeline_finish(p, &e2), -1);
    bk_pipeline_free(p);
    cr_expect_eq(frames_whole(dir), 0);
    bk_sf_rmtree(dir);

    skip_without_gl();
    tmpdir_make();
    o = popts(&ro, dir);
    o.start_async = 1;
    cr_assert_not_null(p = bk_pipeline_start(&o, &e), "%s", e.msg);
    for (int k = 0; k < 5; k++) {
        snap_fill(s, k);
        cr_assert_eq(bk_pipeline_push(p, s, &e), 0, "%s", e.msg);
    }
    cr_assert_eq(bk_pipeline_finish(p, &e), 0, "%s", e.msg);
    cr_expect_eq(bk_pipeline_frames_written(p), 5);
    cr_expect_neq(bk_pipeline_gl_describe(p)[0], '\0');
    bk_pipeline_free(p);
    cr_expect_eq(frames_whole(dir), 5);
    bk_sf_rmtree(dir);
    bk_snapshot_free(s);
}

/* The movie stream carries every frame's RGB in order: the k-th block of
 * bytes equals the pixels of frame_0000k.png. */
Test(pipeline, movie_stream_in_frame_order)
{
    skip_without_gl();
    tmpdir_make();
    char movie_path[256];
    snprintf(movie_path, sizeof movie_path, "%s/movie.rgb", dir);
    FILE *movie = fopen(movie_path, "wb");
    cr_assert_not_null(movie);
    bk_render_opts ro = small_opts();
    bk_pipeline_opts o = popts(&ro, dir);
    o.movie = movie;
    bk_err e = {0};
    bk_pipeline *p = bk_pipeline_start(&o, &e);
    cr_assert_not_null(p, "%s", e.msg);
    bk_snapshot *s = bk_snapshot_alloc(NB);
    enum { NF = 6 };
    for (int k = 0; k < NF; k++) {
        snap_fill(s, k);
        cr_assert_eq(bk_pipeline_push(p, s, &e), 0, "%s", e.msg);
    }
    cr_assert_eq(bk_pipeline_finish(p, &e), 0, "%s", e.msg);
    bk_pipeline_free(p);
    fclose(movie);
    movie = fopen(movie_path, "rb");
    cr_assert_not_null(movie);
    char path[256];
    for (int k = 1; k <= NF; k++) {
        bk_image img;
        frame_path(path, sizeof path, dir, k);
        cr_assert_eq(bk_png_read(path, 1, &img, &e), 0, "%s", e.msg);
        size_t bytes = (size_t)3 * img.width * img.height;
        uint8_t *block = malloc(bytes);
        cr_assert_eq(fread(block, 1, bytes, movie), bytes, "movie shorter than %d frames", NF);
        cr_expect_eq(memcmp(block, img.rgb, bytes), 0, "movie frame %d differs from its PNG", k);
        free(block);
        bk_image_free(&img);
    }
    cr_expect_eq(fgetc(movie), EOF, "movie longer than %d frames", NF);
    fclose(movie);
    bk_snapshot_free(s);
    bk_sf_rmtree(dir);
}
