/* font: owns the FreeType face, the glyph atlas bitmap and glyph metrics,
 * and the FreeType entry points, loaded with dlopen (libfreetype.so.6) at
 * the first font, so that a process that renders no frame never maps it. */
#include "render/font.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/dl.h"

typedef struct ft_api {
    FT_Error (*Init_FreeType)(FT_Library *lib);
    FT_Error (*New_Face)(FT_Library lib, const char *path, FT_Long index, FT_Face *face);
    FT_Error (*Set_Pixel_Sizes)(FT_Face face, FT_UInt w, FT_UInt h);
    FT_UInt (*Get_Char_Index)(FT_Face face, FT_ULong code);
    FT_Error (*Load_Glyph)(FT_Face face, FT_UInt index, FT_Int32 flags);
    FT_Error (*Get_Kerning)(FT_Face face, FT_UInt left, FT_UInt right, FT_UInt mode, FT_Vector *k);
    FT_Error (*Done_Face)(FT_Face face);
    FT_Error (*Done_FreeType)(FT_Library lib);
} ft_api;
static ft_api ft;

#define FT_ENTRY(f) BK_DL_ENTRY(ft_api, f, "FT_" #f)
static const bk_dl_entry ft_entries[] = {
    FT_ENTRY(Init_FreeType), FT_ENTRY(New_Face), FT_ENTRY(Set_Pixel_Sizes), FT_ENTRY(Get_Char_Index),
    FT_ENTRY(Load_Glyph), FT_ENTRY(Get_Kerning), FT_ENTRY(Done_Face), FT_ENTRY(Done_FreeType),
};
#undef FT_ENTRY

static bk_dl_library ft_lib = {NULL, "libfreetype.so.6", "libfreetype6", NULL, ft_entries,
                               sizeof ft_entries / sizeof *ft_entries, &ft, 0};

#define FT_Init_FreeType ft.Init_FreeType
#define FT_New_Face ft.New_Face
#define FT_Set_Pixel_Sizes ft.Set_Pixel_Sizes
#define FT_Get_Char_Index ft.Get_Char_Index
#define FT_Load_Glyph ft.Load_Glyph
#define FT_Get_Kerning ft.Get_Kerning
#define FT_Done_Face ft.Done_Face
#define FT_Done_FreeType ft.Done_FreeType

enum { ATLAS_W = 512, PAD = 1 };

static const uint32_t EXTRA_CODES[] = {
    0x00B0, 0x00B1, 0x00B5, 0x00B7, 0x00D7, 0x0394, 0x03BA, 0x03BC,
    0x2190, 0x2192, 0x2212
};

struct bk_font {
    FT_Library lib;
    FT_Face face;
    int has_kerning;
    double ascent_px, descent_px;
    size_t n_glyphs;
    bk_glyph glyphs[95 + sizeof EXTRA_CODES / sizeof EXTRA_CODES[0]];
    FT_UInt ft_index[95 + sizeof EXTRA_CODES / sizeof EXTRA_CODES[0]];
    int atlas_w, atlas_h;
    uint8_t *atlas;
    /* kerning of every pair of the atlas's glyphs, px, left major: asked for
     * twice a glyph of every label of every frame, it was FreeType's lookup
     * each time */
    float *kern;
};

uint32_t bk_utf8_next(const char **s)
{
    const unsigned char *p = (const unsigned char *)*s;
    if (!*p)
        return 0;
    int n = *p < 0x80 ? 0 : (*p >> 5) == 6 ? 1 : (*p >> 4) == 14 ? 2 : (*p >> 3) == 30 ? 3 : -1;
    uint32_t c = n == 0 ? *p : n == 1 ? (*p & 0x1Fu) : n == 2 ? (*p & 0x0Fu) : (*p & 0x07u);
    p++;
    if (n < 0) {
        *s = (const char *)p;
        return 0xFFFD;
    }
    for (int i = 0; i < n; i++, p++) {
        if ((*p & 0xC0) != 0x80) {
            *s = (const char *)p;
            return 0xFFFD;
        }
        c = (c << 6) | (*p & 0x3Fu);
    }
    *s = (const char *)p;
    return c;
}

static uint32_t code_of(size_t i)
{
    return i < 95 ? (uint32_t)(32 + i) : EXTRA_CODES[i - 95];
}

/* Rasterises every glyph once to learn the sizes, shelf-packs them into rows
 * of a 512 px wide atlas, then rasterises again into place. Twice is cheap
 * (about a hundred glyphs) and keeps the packing simple. */
static int atlas_build(bk_font *f, bk_err *err)
{
    int x = PAD, y = PAD, row_h = 0;
    for (size_t i = 0; i < f->n_glyphs; i++) {
        bk_glyph *g = &f->glyphs[i];
        g->code = code_of(i);
        f->ft_index[i] = FT_Get_Char_Index(f->face, g->code);
        if (FT_Load_Glyph(f->face, f->ft_index[i], FT_LOAD_RENDER | FT_LOAD_TARGET_LIGHT))
            return bk_err_set(err, "font: cannot render U+%04X", (unsigned)g->code);
        FT_GlyphSlot s = f->face->glyph;
        g->w = (int)s->bitmap.width;
        g->h = (int)s->bitmap.rows;
        g->bearing_x = s->bitmap_left;
        g->bearing_y = s->bitmap_top;
        g->advance_px = s->advance.x / 64.0;
        if (x + g->w + PAD > ATLAS_W) {
            x = PAD;
            y += row_h + PAD;
            row_h = 0;
        }
        g->x = x;
        g->y = y;
        x += g->w + PAD;
        row_h = g->h > row_h ? g->h : row_h;
    }
    f->atlas_w = ATLAS_W;
    f->atlas_h = y + row_h + PAD;
    f->atlas = calloc((size_t)f->atlas_w * (size_t)f->atlas_h, 1);
    if (!f->atlas)
        return bk_err_nomem(err, "the font's atlas");
    for (size_t i = 0; i < f->n_glyphs; i++) {
        bk_glyph *g = &f->glyphs[i];
        FT_Load_Glyph(f->face, f->ft_index[i], FT_LOAD_RENDER | FT_LOAD_TARGET_LIGHT);
        FT_Bitmap *b = &f->face->glyph->bitmap;
        for (int r = 0; r < g->h; r++)
            memcpy(f->atlas + (size_t)(g->y + r) * ATLAS_W + g->x,
                   b->buffer + (ptrdiff_t)r * b->pitch, (size_t)g->w);
    }
    return 0;
}

/* FreeType's kerning in 26.6 px, held exactly as a float (|k| < 2^18 px). */
static int kerning_build(bk_font *f, bk_err *err)
{
    if (!f->has_kerning)
        return 0;
    size_t n = f->n_glyphs;
    if (!(f->kern = bk_calloc(n * n, sizeof *f->kern, err, "the font's kerning")))
        return -1;
    for (size_t a = 0; a < n; a++)
        for (size_t b = 0; b < n; b++) {
            FT_Vector k;
            if (FT_Get_Kerning(f->face, f->ft_index[a], f->ft_index[b], FT_KERNING_DEFAULT, &k) == 0)
                f->kern[a * n + b] = (float)(k.x / 64.0);
        }
    return 0;
}

bk_font *bk_font_alloc(const char *path, double size_px, bk_err *err)
{
    FILE *probe = fopen(path, "rb");
    if (!probe) {
        bk_err_set(err, "font file %s: %s (DejaVu Sans comes with the Debian package "
                        "fonts-dejavu-core; or set render.font to another TrueType file)",
                   path, strerror(errno));
        return NULL;
    }
    fclose(probe);
    if (!(size_px >= 4.0 && size_px <= 256.0)) {
        bk_err_set(err, "font: size %g px out of range 4..256", size_px);
        return NULL;
    }
    if (bk_dl_load(&ft_lib, err) != 0) {
        bk_err_prefix(err, "font");
        return NULL;
    }
    bk_font *f = bk_calloc(1, sizeof *f, err, "the font");
    if (!f)
        return NULL;
    f->n_glyphs = sizeof f->glyphs / sizeof f->glyphs[0];
    if (FT_Init_FreeType(&f->lib)) {
        bk_err_set(err, "font: FreeType initialisation failed");
        bk_font_free(f);
        return NULL;
    }
    if (FT_New_Face(f->lib, path, 0, &f->face)) {
        bk_err_set(err, "font file %s: FreeType cannot read it as a font", path);
        bk_font_free(f);
        return NULL;
    }
    FT_Set_Pixel_Sizes(f->face, 0, (FT_UInt)lround(size_px));
    f->has_kerning = FT_HAS_KERNING(f->face) ? 1 : 0;
    f->ascent_px = f->face->size->metrics.ascender / 64.0;
    f->descent_px = -f->face->size->metrics.descender / 64.0;
    if (atlas_build(f, err) != 0 || kerning_build(f, err) != 0) {
        bk_err_prefix(err, path);
        bk_font_free(f);
        return NULL;
    }
    return f;
}

void bk_font_free(bk_font *f)
{
    if (!f)
        return;
    if (f->face)
        FT_Done_Face(f->face);
    if (f->lib)
        FT_Done_FreeType(f->lib);
    free(f->atlas);
    free(f->kern);
    free(f);
}

const uint8_t *bk_font_atlas(const bk_font *f, int *width_px, int *height_px)
{
    *width_px = f->atlas_w;
    *height_px = f->atlas_h;
    return f->atlas;
}

static long glyph_slot(const bk_font *f, uint32_t code)
{
    if (code >= 32 && code < 127)
        return (long)(code - 32);
    for (size_t i = 95; i < f->n_glyphs; i++)
        if (f->glyphs[i].code == code)
            return (long)i;
    return -1;
}

const bk_glyph *bk_font_glyph(const bk_font *f, uint32_t code)
{
    long i = glyph_slot(f, code);
    return &f->glyphs[i >= 0 ? i : '?' - 32];
}

double bk_font_kerning(const bk_font *f, uint32_t left, uint32_t right)
{
    if (!f->kern)
        return 0.0;
    long a = glyph_slot(f, left), b = glyph_slot(f, right);
    if (a < 0 || b < 0)
        return 0.0;
    return f->kern[(size_t)a * f->n_glyphs + (size_t)b];
}

double bk_font_ascent_px(const bk_font *f) { return f->ascent_px; }
double bk_font_descent_px(const bk_font *f) { return f->descent_px; }

double bk_font_text_width(const bk_font *f, const char *utf8)
{
    double w = 0.0;
    uint32_t prev = 0, c;
    while ((c = bk_utf8_next(&utf8)) != 0) {
        if (prev)
            w += bk_font_kerning(f, prev, c);
        w += bk_font_glyph(f, c)->advance_px;
        prev = c;
    }
    return w;
}
