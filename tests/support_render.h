/* support_render: what the renderer's test suites share: skipping a test
 * on a machine without a GL back end, and the default render options with
 * every overlay on. */
#ifndef BK_TESTS_SUPPORT_RENDER_H
#define BK_TESTS_SUPPORT_RENDER_H

#include "physics/snapshot.h"
#include "render/frame.h"
#include "render/gl.h"
#include "render/trace.h"

/* Skips the calling Criterion test when back end b gives no context here
 * (the tests must pass on a machine that lacks one). */
void bk_sr_skip_without(const bk_gl_backend *b);

/* A 0.29 m filament of n beads in three half-waves of amplitude amp_m, its
 * moving end disp_m in, tensions tension_N * cos(2 pi j / (n - 2)), clamp
 * forces 1e-4 k and -0.9e-4 k N, and inflections at its thirds with
 * kappa L = 9 + 0.1 k: a frame whose every overlay has something to draw. */
bk_snapshot *bk_sr_snapshot_waves(size_t n, double disp_m, double amp_m, double tension_N, double t_s, int k);

/* A whole run's history, sealed, as buckle run hands it to the frames: the
 * snapshots sample(0 .. n-1). */
bk_trace *bk_sr_trace_of(bk_snapshot *(*sample)(int), int n);

/* Two renderers of the same options and back end, each given the history
 * run (may be NULL), for suites that compare two paths frame by frame. */
void bk_sr_render_two(const bk_render_opts *o, const bk_gl_backend *b, const bk_trace *run, bk_render **x,
                      bk_render **y);

/* Frees the two of bk_sr_render_two, each on its own context. */
void bk_sr_render_two_free(bk_render *x, bk_render *y);

/* Sets render option key (as in scene files, without "render.") to value;
 * fails the test when the key is unknown or the value refused. */
void bk_sr_opt_set(bk_render_opts *o, const char *key, const char *value);

/* The render defaults with the brackets and the live force trace on. */
bk_render_opts bk_sr_opts_all(void);

#endif
