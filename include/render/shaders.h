/* shaders: GLSL sources embedded at build time. The Makefile turns every
 * shaders/NAME.glsl into a string in build/gen/shaders_embedded.c, so the
 * program runs from any directory. */
#ifndef BK_RENDER_SHADERS_H
#define BK_RENDER_SHADERS_H

/* Source of "NAME.glsl" (NUL-terminated), or NULL if there is none. */
const char *bk_shader_find(const char *name);

#endif
