/* support_svg: owns the minimal reader of cairo's SVG output and the glyph
 * reference used to read text back (see support_svg.h). Not a general SVG
 * parser: it knows cairo 1.16's layout of tags and attributes. */
#include "support_svg.h"

#include <cairo.h>
#include <cairo-svg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = n >= 0 ? malloc((size_t)n + 1) : NULL;
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) { free(buf); buf = NULL; }
    if (buf) buf[n] = 0;
    fclose(f);
    return buf;
}

/* Value of attribute name="..." within the tag [tag, end), malloc'ed. */
static char *attr(const char *tag, const char *end, const char *name)
{
    char key[64];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *p = strstr(tag, key);
    if (!p || p >= end) return NULL;
    p += strlen(key);
    const char *q = strchr(p, '"');
    if (!q || q > end) return NULL;
    char *v = malloc((size_t)(q - p) + 1);
    memcpy(v, p, (size_t)(q - p));
    v[q - p] = 0;
    return v;
}

/* "rgb(0%,44.7%,69.8%)" after key in a style; returns 1 if found. */
static int style_colour(const char *style, const char *key, unsigned *rgb)
{
    char k[32];
    snprintf(k, sizeof k, "%s:rgb(", key);
    const char *p = strstr(style, k);
    if (p && p != style && p[-1] != ';' && p[-1] != ' ') p = NULL;
    if (!p) return 0;
    double c[3];
    if (sscanf(p + strlen(k), "%lf%%,%lf%%,%lf%%", &c[0], &c[1], &c[2]) != 3) return 0;
    *rgb = 0;
    for (int i = 0; i < 3; i++) *rgb = *rgb << 8 | (unsigned)lround(c[i] * 2.55);
    return 1;
}

static void path_push(svg_path *p, char c, double x, double y, size_t *cap)
{
    if (p->n == *cap) {
        *cap = *cap ? 2 * *cap : 64;
        p->xy = realloc(p->xy, 2 * *cap * sizeof *p->xy);
        p->cmd = realloc(p->cmd, *cap);
    }
    p->xy[2 * p->n] = x;
    p->xy[2 * p->n + 1] = y;
    p->cmd[p->n++] = c;
}

static void parse_d(svg_path *p, const char *d)
{
    size_t cap = 0;
    const char *s = d;
    while (*s) {
        while (*s == ' ') s++;
        char c = *s;
        if (!c) break;
        s++;
        int pairs = c == 'C' ? 3 : (c == 'M' || c == 'L') ? 1 : 0;
        if (c == 'Z') p->closed = 1;
        double x = 0, y = 0;
        for (int k = 0; k < pairs; k++) {
            char *e;
            x = strtod(s, &e);
            y = strtod(e, &e);
            s = e;
        }
        if (pairs) path_push(p, c, x, y, &cap);
    }
}

static void add_path(svg_doc *doc, const char *tag, const char *end)
{
    char *d = attr(tag, end, "d"), *style = attr(tag, end, "style");
    if (!d) { free(style); return; }
    doc->paths = realloc(doc->paths, (doc->n_paths + 1) * sizeof *doc->paths);
    svg_path *p = &doc->paths[doc->n_paths++];
    memset(p, 0, sizeof *p);
    if (style) {
        p->has_stroke = style_colour(style, "stroke", &p->stroke);
        p->has_fill = style_colour(style, "fill", &p->fill);
        const char *w = strstr(style, "stroke-width:");
        p->width = w ? strtod(w + 13, NULL) : 1;
        p->dashed = strstr(style, "stroke-dasharray") != NULL;
    }
    parse_d(p, d);
    free(d);
    free(style);
}

static void add_symbol(svg_doc *doc, const char *id, const char *d)
{
    doc->glyph_d = realloc(doc->glyph_d, (doc->n_glyphs + 1) * sizeof *doc->glyph_d);
    doc->glyph_id = realloc(doc->glyph_id, (doc->n_glyphs + 1) * sizeof *doc->glyph_id);
    doc->glyph_d[doc->n_glyphs] = strdup(d ? d : "");
    doc->glyph_id[doc->n_glyphs++] = strdup(id);
}

static int glyph_index(const svg_doc *doc, const char *href)
{
    for (size_t i = 0; i < doc->n_glyphs; i++)
        if (!strcmp(doc->glyph_id[i], href + 1)) return (int)i;
    return -1;
}

static void add_use(svg_doc *doc, svg_text *t, const char *tag, const char *end)
{
    char *href = attr(tag, end, "xlink:href"), *x = attr(tag, end, "x"), *y = attr(tag, end, "y");
    if (href && x && y) {
        t->glyph = realloc(t->glyph, (t->n + 1) * sizeof *t->glyph);
        t->x = realloc(t->x, (t->n + 1) * sizeof *t->x);
        t->y = realloc(t->y, (t->n + 1) * sizeof *t->y);
        t->glyph[t->n] = glyph_index(doc, href);
        t->x[t->n] = strtod(x, NULL);
        t->y[t->n] = strtod(y, NULL);
        t->n++;
    }
    free(href);
    free(x);
    free(y);
}

/* Walks the tags: symbols (glyph outlines), clip paths (skipped), paths,
 * style groups holding <use> glyph runs, images. */
static void walk(svg_doc *doc, const char *text)
{
    char *symbol_id = NULL;
    int in_clip = 0;
    svg_text *group = NULL;
    for (const char *p = strchr(text, '<'); p; p = strchr(p + 1, '<')) {
        const char *end = strchr(p, '>');
        if (!end) break;
        if (!strncmp(p, "<svg ", 5)) {
            char *w = attr(p, end, "width"), *h = attr(p, end, "height");
            doc->width = w ? strtod(w, NULL) : 0;
            doc->height = h ? strtod(h, NULL) : 0;
            free(w);
            free(h);
        } else if (!strncmp(p, "<symbol", 7)) {
            free(symbol_id);
            symbol_id = attr(p, end, "id");
        } else if (!strncmp(p, "</symbol", 8)) {
            free(symbol_id);
            symbol_id = NULL;
        } else if (!strncmp(p, "<clipPath", 9)) in_clip = 1;
        else if (!strncmp(p, "</clipPath", 10)) in_clip = 0;
        else if (!strncmp(p, "<path", 5)) {
            if (symbol_id) {
                char *d = attr(p, end, "d");
                add_symbol(doc, symbol_id, d);
                free(d);
            } else if (!in_clip) add_path(doc, p, end);
        } else if (!strncmp(p, "<image", 6)) doc->n_images++;
        else if (!strncmp(p, "<g style=", 9)) {
            doc->texts = realloc(doc->texts, (doc->n_texts + 1) * sizeof *doc->texts);
            group = &doc->texts[doc->n_texts++];
            memset(group, 0, sizeof *group);
            char *style = attr(p, end, "style");
            if (style) style_colour(style, "fill", &group->fill);
            free(style);
        } else if (!strncmp(p, "<use", 4) && group) add_use(doc, group, p, end);
        else if (!strncmp(p, "</g", 3)) group = NULL;
    }
    free(symbol_id);
}

int svg_load(const char *path, svg_doc *doc)
{
    memset(doc, 0, sizeof *doc);
    char *text = slurp(path);
    if (!text) return -1;
    walk(doc, text);
    free(text);
    /* Empty style groups are clip wrappers or similar, not text. */
    size_t k = 0;
    for (size_t i = 0; i < doc->n_texts; i++) {
        if (doc->texts[i].n) doc->texts[k++] = doc->texts[i];
    }
    doc->n_texts = k;
    return doc->width > 0 ? 0 : -1;
}

void svg_free(svg_doc *doc)
{
    for (size_t i = 0; i < doc->n_paths; i++) { free(doc->paths[i].xy); free(doc->paths[i].cmd); }
    for (size_t i = 0; i < doc->n_texts; i++) {
        free(doc->texts[i].glyph);
        free(doc->texts[i].x);
        free(doc->texts[i].y);
    }
    for (size_t i = 0; i < doc->n_glyphs; i++) { free(doc->glyph_d[i]); free(doc->glyph_id[i]); }
    free(doc->paths);
    free(doc->texts);
    free(doc->glyph_d);
    free(doc->glyph_id);
    memset(doc, 0, sizeof *doc);
}

static size_t utf8_len(unsigned char c) { return c < 0x80 ? 1 : c < 0xe0 ? 2 : c < 0xf0 ? 3 : 4; }

int svg_font_ref_make(svg_font_ref *ref, const char *chars, double size_pt)
{
    memset(ref, 0, sizeof *ref);
    char path[] = "/tmp/bk_svg_ref_XXXXXX";
    int fd = mkstemp(path);
    if (fd < 0) return -1;
    cairo_surface_t *s = cairo_svg_surface_create(path, 400, 50);
    cairo_t *cr = cairo_create(s);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, size_pt);
    /* One run per character, each measured alone; a space gets an empty
     * outline, which is also what it gets in a figure. */
    double x = 0;
    for (const char *c = chars; *c && ref->n < 64; c += utf8_len((unsigned char)*c)) {
        size_t n = utf8_len((unsigned char)*c);
        memcpy(ref->ch[ref->n], c, n);
        ref->ch[ref->n][n] = 0;
        cairo_text_extents_t e;
        cairo_text_extents(cr, ref->ch[ref->n], &e);
        ref->advance[ref->n] = e.x_advance;
        char run[8];
        snprintf(run, sizeof run, "|%s", ref->ch[ref->n]);
        cairo_move_to(cr, x, 30);
        cairo_show_text(cr, run);
        x += 10;
        ref->n++;
    }
    cairo_destroy(cr);
    cairo_surface_destroy(s);
    svg_doc doc;
    int rc = svg_load(path, &doc);
    remove(path);
    if (rc || doc.n_texts != ref->n) { svg_free(&doc); return -1; }
    for (size_t i = 0; i < ref->n; i++) {
        int g = doc.texts[i].n == 2 ? doc.texts[i].glyph[1] : -1;
        ref->d[i] = strdup(g >= 0 ? doc.glyph_d[g] : "");
    }
    svg_free(&doc);
    return 0;
}

void svg_font_ref_free(svg_font_ref *ref)
{
    for (size_t i = 0; i < ref->n; i++) free(ref->d[i]);
    memset(ref, 0, sizeof *ref);
}

int svg_text_decode(const svg_doc *doc, const svg_text *t, const svg_font_ref *ref, char *out,
                    size_t len, double *width)
{
    size_t k = 0;
    int ok = 1;
    double last_adv = 0;
    out[0] = 0;
    for (size_t i = 0; i < t->n; i++) {
        const char *d = t->glyph[i] >= 0 ? doc->glyph_d[t->glyph[i]] : "";
        const char *ch = "?";
        last_adv = 0;
        for (size_t j = 0; j < ref->n; j++)
            if (!strcmp(ref->d[j], d)) { ch = ref->ch[j]; last_adv = ref->advance[j]; break; }
        if (!strcmp(ch, "?")) ok = 0;
        size_t n = strlen(ch);
        if (k + n + 1 > len) break;
        memcpy(out + k, ch, n + 1);
        k += n;
    }
    if (width) *width = t->n ? t->x[t->n - 1] - t->x[0] + last_adv : 0;
    return ok ? 0 : -1;
}

double svg_path_distance(const svg_path *p, double x, double y)
{
    double best = INFINITY;
    for (size_t i = 0; i < p->n; i++) {
        double ax = p->xy[2 * i], ay = p->xy[2 * i + 1];
        best = fmin(best, hypot(x - ax, y - ay));
        if (i + 1 >= p->n || p->cmd[i + 1] != 'L') continue;
        double bx = p->xy[2 * i + 2], by = p->xy[2 * i + 3], dx = bx - ax, dy = by - ay;
        double L2 = dx * dx + dy * dy, u = L2 > 0 ? ((x - ax) * dx + (y - ay) * dy) / L2 : 0;
        if (u > 0 && u < 1) best = fmin(best, hypot(x - ax - u * dx, y - ay - u * dy));
    }
    return best;
}
