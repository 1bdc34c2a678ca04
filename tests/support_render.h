/* support_render: what the renderer's test suites share: skipping a test
 * on a machine without a GL back end, and the default render options with
 * every overlay on. */
#ifndef BK_TESTS_SUPPORT_RENDER_H
#define BK_TESTS_SUPPORT_RENDER_H

#include "render/frame.h"
#include "render/gl.h"

/* Skips the calling Criterion test when back end b gives no context here
 * (the tests must pass on a machine that lacks one). */
void bk_sr_skip_without(const bk_gl_backend *b);

/* The render defaults with the brackets and the live force trace on. */
bk_render_opts bk_sr_opts_all(void);

#endif
