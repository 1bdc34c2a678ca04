/* support_svg: a reader for the SVG that cairo 1.16 writes, enough for the
 * figure tests: the drawn paths (stroke and fill colour, width, dash, the
 * end point of every M/L/C command) and the text runs (one <g> of glyph
 * <use>s per cairo_show_text), with glyphs decoded back to characters by
 * matching their outlines against a reference SVG that the test draws
 * itself with the same font and size. */
#ifndef BK_TESTS_SUPPORT_SVG_H
#define BK_TESTS_SUPPORT_SVG_H

#include <stddef.h>

typedef struct svg_path {
    int has_stroke, has_fill, dashed;
    unsigned stroke, fill;     /* 0xRRGGBB */
    double width;              /* stroke width, pt */
    size_t n;                  /* points: the end point of each M, L, C */
    double *xy;                /* 2n */
    char *cmd;                 /* n command letters */
    int closed;                /* a Z occurred */
} svg_path;

typedef struct svg_text {
    unsigned fill;
    size_t n;
    int *glyph;                /* index into svg_doc.glyph_d */
    double *x, *y;             /* glyph origins, pt */
} svg_text;

typedef struct svg_doc {
    double width, height;      /* pt */
    size_t n_paths, n_texts, n_glyphs, n_images;
    svg_path *paths;
    svg_text *texts;
    char **glyph_d;            /* outline of each glyph symbol */
    char **glyph_id;
} svg_doc;

/* Parses a file; returns 0 or -1 (unreadable or not cairo's layout). */
int svg_load(const char *path, svg_doc *doc);
void svg_free(svg_doc *doc);

/* Glyph outlines of the characters of chars (UTF-8) in DejaVu Sans at
 * size_pt, with their advances, drawn through a cairo SVG surface. */
typedef struct svg_font_ref {
    size_t n;
    char ch[64][5];            /* UTF-8 of each character */
    char *d[64];
    double advance[64];
} svg_font_ref;

int svg_font_ref_make(svg_font_ref *ref, const char *chars, double size_pt);
void svg_font_ref_free(svg_font_ref *ref);

/* The text of a run, by outline lookup in ref (unknown glyphs become '?');
 * *width gets the run's advance width. Returns 0 if every glyph was known. */
int svg_text_decode(const svg_doc *doc, const svg_text *t, const svg_font_ref *ref, char *out,
                    size_t len, double *width);

/* Distance from (x, y) to the nearest segment of a path's polyline. */
double svg_path_distance(const svg_path *p, double x, double y);

#endif
