/* csv: reading tables by column name (see include/io/csv.h). */
#include "io/csv.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Strips blanks and a line end around a cell, in place. */
static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t') s++;
    char *e = s + strlen(s);
    while (e > s && strchr(" \t\r\n", e[-1])) *--e = 0;
    return s;
}

/* Splits line at commas in place into *cells (grown as needed); returns
 * the number of cells or -1 on no memory. */
static long split(char *line, char ***cells, size_t *cap)
{
    size_t n = 0;
    line[strcspn(line, "\r\n")] = 0;
    for (char *p = line;; p++) {
        if (n == *cap) {
            size_t nc = *cap ? 2 * *cap : 32;
            char **g = realloc(*cells, nc * sizeof *g);
            if (!g) return -1;
            *cells = g;
            *cap = nc;
        }
        (*cells)[n++] = p;
        p = strchr(p, ',');
        if (!p) break;
        *p = 0;
    }
    for (size_t i = 0; i < n; i++) (*cells)[i] = trim((*cells)[i]);
    return (long)n;
}

static int skip_line(const char *line)
{
    return line[0] == '#' || line[strspn(line, " \t\r\n")] == 0;
}

void bk_csv_table_free(bk_csv_table *t)
{
    for (size_t k = 0; k < t->ncol; k++) {
        if (t->col) free(t->col[k]);
        if (t->text && t->text[k]) {
            for (size_t i = 0; i < t->n; i++) free(t->text[k][i]);
            free(t->text[k]);
        }
    }
    free(t->col);
    free(t->text);
    free(t->line);
    memset(t, 0, sizeof *t);
}

typedef struct reader {
    const char *path;
    const bk_csv_col *cols;
    bk_csv_table *t;
    int *idx;            /* idx[k]: the header position of requested column k, -1 absent */
    size_t nfield, cap;
    char **cells;
    size_t ncells_cap;
} reader;

static int map_header(reader *r, char *line, long lineno, bk_err *err)
{
    long nf = split(line, &r->cells, &r->ncells_cap);
    if (nf < 0) return bk_err_nomem(err, r->path);
    r->nfield = (size_t)nf;
    for (size_t k = 0; k < r->t->ncol; k++) {
        r->idx[k] = -1;
        for (size_t j = 0; j < r->nfield; j++)
            if (!strcmp(r->cells[j], r->cols[k].name)) { r->idx[k] = (int)j; break; }
        if (r->idx[k] < 0 && !(r->cols[k].flags & BK_CSV_OPTIONAL))
            return bk_err_input(err, "%s:%ld: the header has no column %s", r->path, lineno, r->cols[k].name);
    }
    return 0;
}

static int grow(reader *r, bk_err *err)
{
    bk_csv_table *t = r->t;
    if (t->n < r->cap) return 0;
    size_t nc = r->cap ? 2 * r->cap : 256;
    long *gl = realloc(t->line, nc * sizeof *gl);
    if (!gl) return bk_err_nomem(err, r->path);
    t->line = gl;
    for (size_t k = 0; k < t->ncol; k++) {
        if (r->idx[k] < 0) continue;
        if (r->cols[k].flags & BK_CSV_TEXT) {
            char **g = realloc(t->text[k], nc * sizeof *g);
            if (!g) return bk_err_nomem(err, r->path);
            t->text[k] = g;
        } else {
            double *g = realloc(t->col[k], nc * sizeof *g);
            if (!g) return bk_err_nomem(err, r->path);
            t->col[k] = g;
        }
    }
    r->cap = nc;
    return 0;
}

static int read_row(reader *r, char *line, long lineno, bk_err *err)
{
    bk_csv_table *t = r->t;
    long nf = split(line, &r->cells, &r->ncells_cap);
    if (nf < 0) return bk_err_nomem(err, r->path);
    if ((size_t)nf != r->nfield)
        return bk_err_input(err, "%s:%ld: expected %zu fields, found %ld", r->path, lineno, r->nfield, nf);
    if (grow(r, err)) return -1;
    /* Text cells are copied after the numbers parse, so a bad row leaves nothing to free. */
    for (size_t k = 0; k < t->ncol; k++) {
        if (r->idx[k] < 0 || (r->cols[k].flags & BK_CSV_TEXT)) continue;
        const char *cell = r->cells[r->idx[k]];
        char *end;
        errno = 0;
        double v = strtod(cell, &end);
        if (end == cell || *end)
            return bk_err_input(err, "%s:%ld: column %s (field %d) is not a number: \"%s\"", r->path, lineno,
                                r->cols[k].name, r->idx[k] + 1, cell);
        if (!isfinite(v) && !(r->cols[k].flags & BK_CSV_NAN_OK))
            return bk_err_input(err, "%s:%ld: column %s (field %d) must be a finite number, got \"%s\"", r->path,
                                lineno, r->cols[k].name, r->idx[k] + 1, cell);
        t->col[k][t->n] = v;
    }
    for (size_t k = 0; k < t->ncol; k++) {
        if (r->idx[k] < 0 || !(r->cols[k].flags & BK_CSV_TEXT)) continue;
        char *s = strdup(r->cells[r->idx[k]]);
        if (!s) {
            for (size_t q = 0; q < k; q++)
                if (r->idx[q] >= 0 && (r->cols[q].flags & BK_CSV_TEXT)) free(t->text[q][t->n]);
            return bk_err_nomem(err, r->path);
        }
        t->text[k][t->n] = s;
    }
    t->line[t->n++] = lineno;
    return 0;
}

int bk_csv_read(const char *path, const bk_csv_col *cols, size_t ncol, bk_csv_table *t, bk_err *err)
{
    memset(t, 0, sizeof *t);
    snprintf(t->path, sizeof t->path, "%s", path);
    t->ncol = ncol;
    reader r = {.path = path, .cols = cols, .t = t};
    t->col = calloc(ncol ? ncol : 1, sizeof *t->col);
    t->text = calloc(ncol ? ncol : 1, sizeof *t->text);
    r.idx = calloc(ncol ? ncol : 1, sizeof *r.idx);
    if (!t->col || !t->text || !r.idx) {
        free(r.idx);
        bk_csv_table_free(t);
        return bk_err_nomem(err, path);
    }
    FILE *f = fopen(path, "r");
    if (!f) {
        free(r.idx);
        bk_csv_table_free(t);
        return bk_err_input(err, "%s: %s", path, strerror(errno));
    }
    char *line = NULL;
    size_t cap = 0;
    long lineno = 0;
    int have_header = 0, rc = 0;
    while (rc == 0 && getline(&line, &cap, f) >= 0) {
        lineno++;
        if (skip_line(line)) continue;
        if (!have_header) {
            rc = map_header(&r, line, lineno, err);
            have_header = 1;
        } else rc = read_row(&r, line, lineno, err);
    }
    if (rc == 0 && ferror(f)) rc = bk_err_io(err, "%s: read error: %s", path, strerror(errno));
    if (rc == 0 && !have_header) rc = bk_err_input(err, "%s: empty file (no header row)", path);
    fclose(f);
    free(line);
    free(r.cells);
    free(r.idx);
    if (rc) bk_csv_table_free(t);
    return rc;
}

int bk_csv_header(const char *path, char ***names, size_t *n, bk_err *err)
{
    *names = NULL;
    *n = 0;
    FILE *f = fopen(path, "r");
    if (!f) return bk_err_input(err, "%s: %s", path, strerror(errno));
    char *line = NULL, **cells = NULL;
    size_t cap = 0, ncap = 0;
    int rc = 1;
    while (rc == 1 && getline(&line, &cap, f) >= 0) {
        if (skip_line(line)) continue;
        long nf = split(line, &cells, &ncap);
        *names = nf < 0 ? NULL : calloc((size_t)nf, sizeof **names);
        rc = *names ? 0 : bk_err_nomem(err, path);
        for (long j = 0; rc == 0 && j < nf; j++) {
            (*names)[j] = strdup(cells[j]);
            if (!(*names)[j]) rc = bk_err_nomem(err, path);
            else *n = (size_t)j + 1;
        }
    }
    if (rc == 1) rc = ferror(f) ? bk_err_io(err, "%s: read error", path) : bk_err_input(err, "%s: empty file (no header row)", path);
    fclose(f);
    free(line);
    free(cells);
    if (rc) {
        bk_csv_names_free(*names, *n);
        *names = NULL;
        *n = 0;
    }
    return rc;
}

void bk_csv_names_free(char **names, size_t n)
{
    if (!names) return;
    for (size_t i = 0; i < n; i++) free(names[i]);
    free(names);
}

size_t bk_csv_nearest(const bk_csv_table *t, size_t k, double v)
{
    size_t best = 0;
    const double *c = t->col[k];
    for (size_t i = 1; c && i < t->n; i++)
        if (fabs(c[i] - v) < fabs(c[best] - v)) best = i;
    return best;
}
