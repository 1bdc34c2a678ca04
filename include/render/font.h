/* font: text through FreeType. One face at one pixel size is rasterised
 * once into a glyph atlas (8-bit coverage, CPU memory); draw.c uploads it
 * as a texture and lays out quads from the metrics here. No GL.
 *
 * Characters: printable ASCII and the few a figure of this project needs:
 * plus-minus, micro sign, multiplication sign, middle dot, degree, Greek
 * kappa, Delta and mu, the minus sign U+2212, and the arrows U+2190/U+2192.
 * Others render as '?'. Text is UTF-8. */
#ifndef BK_RENDER_FONT_H
#define BK_RENDER_FONT_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"

#define BK_FONT_DEFAULT_PATH "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"

typedef struct bk_glyph {
    uint32_t code;          /* Unicode code point */
    int x, y, w, h;         /* rectangle in the atlas, px */
    int bearing_x;          /* pen to left edge, px */
    int bearing_y;          /* baseline to top edge (up positive), px */
    double advance_px;      /* pen advance */
} bk_glyph;

typedef struct bk_font bk_font;

/* Loads the face at path and rasterises the character set at size_px (the
 * em height in pixels). A missing file is reported with its path and the
 * Debian package that ships DejaVu Sans. */
bk_font *bk_font_alloc(const char *path, double size_px, bk_err *err);
void bk_font_free(bk_font *f);

/* The atlas: width x height bytes of coverage, rows top-down. */
const uint8_t *bk_font_atlas(const bk_font *f, int *width_px, int *height_px);

/* Glyph of a code point, or of '?' when the set lacks it. */
const bk_glyph *bk_font_glyph(const bk_font *f, uint32_t code);

/* Kerning between two glyphs, px (0 if the face has none). */
double bk_font_kerning(const bk_font *f, uint32_t left, uint32_t right);

double bk_font_ascent_px(const bk_font *f);   /* baseline to top of caps/ascenders */
double bk_font_descent_px(const bk_font *f);  /* baseline to bottom of descenders, positive */

/* Advance width of a UTF-8 string, px. */
double bk_font_text_width(const bk_font *f, const char *utf8);

/* Decodes one UTF-8 code point at *s and advances *s; invalid bytes give
 * U+FFFD. Returns 0 at the terminating NUL. */
uint32_t bk_utf8_next(const char **s);

#endif
