/* cairo_dl: the cairo (and fontconfig) functions the figure code calls,
 * through a table filled by dlopen of libcairo.so.2 and libfontconfig.so.1
 * at the first figure, so that commands that draw no figure (run, theory,
 * --version, ...) never load cairo and the dozen X11, pixman and font
 * libraries it pulls in (about 10 ms of start-up each process).
 *
 * Why dlopen and not a figure shared object: cairo's types still come from
 * its headers at build time, the figure code stays in the static library
 * the tests link, and nothing has to be installed beside the binary. Only
 * plot/figure.c includes this header: after <cairo.h> it renames each
 * cairo_* call it makes to a call through the table. */
#ifndef BK_PLOT_CAIRO_DL_H
#define BK_PLOT_CAIRO_DL_H

#include <cairo.h>
#include <cairo-pdf.h>
#include <cairo-svg.h>

#include "base/error.h"

/* X(return type, name without the cairo_ prefix, parameter list) */
#define BK_CAIRO_LIST(X) \
    X(void, arc, (cairo_t *cr, double xc, double yc, double radius, double angle1, double angle2)) \
    X(void, clip, (cairo_t *cr)) \
    X(void, close_path, (cairo_t *cr)) \
    X(cairo_t *, create, (cairo_surface_t *target)) \
    X(void, debug_reset_static_data, (void)) \
    X(void, destroy, (cairo_t *cr)) \
    X(void, fill, (cairo_t *cr)) \
    X(cairo_pattern_t *, get_source, (cairo_t *cr)) \
    X(cairo_surface_t *, image_surface_create, (cairo_format_t format, int width, int height)) \
    X(unsigned char *, image_surface_get_data, (cairo_surface_t *surface)) \
    X(int, image_surface_get_stride, (cairo_surface_t *surface)) \
    X(void, line_to, (cairo_t *cr, double x, double y)) \
    X(void, move_to, (cairo_t *cr, double x, double y)) \
    X(void, new_path, (cairo_t *cr)) \
    X(void, new_sub_path, (cairo_t *cr)) \
    X(void, paint, (cairo_t *cr)) \
    X(void, pattern_set_filter, (cairo_pattern_t *pattern, cairo_filter_t filter)) \
    X(cairo_surface_t *, pdf_surface_create, (const char *filename, double width_in_points, double height_in_points)) \
    X(void, pdf_surface_set_metadata, (cairo_surface_t *surface, cairo_pdf_metadata_t metadata, const char *utf8)) \
    X(void, rectangle, (cairo_t *cr, double x, double y, double width, double height)) \
    X(void, restore, (cairo_t *cr)) \
    X(void, rotate, (cairo_t *cr, double angle)) \
    X(void, save, (cairo_t *cr)) \
    X(void, scale, (cairo_t *cr, double sx, double sy)) \
    X(void, select_font_face, (cairo_t *cr, const char *family, cairo_font_slant_t slant, cairo_font_weight_t weight)) \
    X(void, set_dash, (cairo_t *cr, const double *dashes, int num_dashes, double offset)) \
    X(void, set_font_size, (cairo_t *cr, double size)) \
    X(void, set_line_cap, (cairo_t *cr, cairo_line_cap_t line_cap)) \
    X(void, set_line_join, (cairo_t *cr, cairo_line_join_t line_join)) \
    X(void, set_line_width, (cairo_t *cr, double width)) \
    X(void, set_source_rgb, (cairo_t *cr, double red, double green, double blue)) \
    X(void, set_source_rgba, (cairo_t *cr, double red, double green, double blue, double alpha)) \
    X(void, set_source_surface, (cairo_t *cr, cairo_surface_t *surface, double x, double y)) \
    X(void, show_text, (cairo_t *cr, const char *utf8)) \
    X(cairo_status_t, status, (cairo_t *cr)) \
    X(const char *, status_to_string, (cairo_status_t status)) \
    X(void, stroke, (cairo_t *cr)) \
    X(void, surface_destroy, (cairo_surface_t *surface)) \
    X(void, surface_finish, (cairo_surface_t *surface)) \
    X(void, surface_flush, (cairo_surface_t *surface)) \
    X(void, surface_mark_dirty, (cairo_surface_t *surface)) \
    X(cairo_status_t, surface_status, (cairo_surface_t *surface)) \
    X(cairo_status_t, surface_write_to_png, (cairo_surface_t *surface, const char *filename)) \
    X(cairo_surface_t *, svg_surface_create, (const char *filename, double width_in_points, double height_in_points)) \
    X(void, text_extents, (cairo_t *cr, const char *utf8, cairo_text_extents_t *extents)) \
    X(void, translate, (cairo_t *cr, double tx, double ty))

#define BK_CAIRO_FIELD(ret, name, params) ret (*name) params;
typedef struct bk_cairo_api {
    BK_CAIRO_LIST(BK_CAIRO_FIELD)
    void (*fc_fini)(void);   /* FcFini */
} bk_cairo_api;
#undef BK_CAIRO_FIELD

extern bk_cairo_api bk_cairo;

/* Loads cairo and fontconfig once per process (thread-safe). 0, or -1
 * with a message naming the library (Debian package libcairo2). */
int bk_cairo_load(bk_err *err);

/* Whether bk_cairo_load has succeeded. */
int bk_cairo_loaded(void);

#define cairo_arc bk_cairo.arc
#define cairo_clip bk_cairo.clip
#define cairo_close_path bk_cairo.close_path
#define cairo_create bk_cairo.create
#define cairo_debug_reset_static_data bk_cairo.debug_reset_static_data
#define cairo_destroy bk_cairo.destroy
#define cairo_fill bk_cairo.fill
#define cairo_get_source bk_cairo.get_source
#define cairo_image_surface_create bk_cairo.image_surface_create
#define cairo_image_surface_get_data bk_cairo.image_surface_get_data
#define cairo_image_surface_get_stride bk_cairo.image_surface_get_stride
#define cairo_line_to bk_cairo.line_to
#define cairo_move_to bk_cairo.move_to
#define cairo_new_path bk_cairo.new_path
#define cairo_new_sub_path bk_cairo.new_sub_path
#define cairo_paint bk_cairo.paint
#define cairo_pattern_set_filter bk_cairo.pattern_set_filter
#define cairo_pdf_surface_create bk_cairo.pdf_surface_create
#define cairo_pdf_surface_set_metadata bk_cairo.pdf_surface_set_metadata
#define cairo_rectangle bk_cairo.rectangle
#define cairo_restore bk_cairo.restore
#define cairo_rotate bk_cairo.rotate
#define cairo_save bk_cairo.save
#define cairo_scale bk_cairo.scale
#define cairo_select_font_face bk_cairo.select_font_face
#define cairo_set_dash bk_cairo.set_dash
#define cairo_set_font_size bk_cairo.set_font_size
#define cairo_set_line_cap bk_cairo.set_line_cap
#define cairo_set_line_join bk_cairo.set_line_join
#define cairo_set_line_width bk_cairo.set_line_width
#define cairo_set_source_rgb bk_cairo.set_source_rgb
#define cairo_set_source_rgba bk_cairo.set_source_rgba
#define cairo_set_source_surface bk_cairo.set_source_surface
#define cairo_show_text bk_cairo.show_text
#define cairo_status bk_cairo.status
#define cairo_status_to_string bk_cairo.status_to_string
#define cairo_stroke bk_cairo.stroke
#define cairo_surface_destroy bk_cairo.surface_destroy
#define cairo_surface_finish bk_cairo.surface_finish
#define cairo_surface_flush bk_cairo.surface_flush
#define cairo_surface_mark_dirty bk_cairo.surface_mark_dirty
#define cairo_surface_status bk_cairo.surface_status
#define cairo_surface_write_to_png bk_cairo.surface_write_to_png
#define cairo_svg_surface_create bk_cairo.svg_surface_create
#define cairo_text_extents bk_cairo.text_extents
#define cairo_translate bk_cairo.translate
#define FcFini bk_cairo.fc_fini

#endif
