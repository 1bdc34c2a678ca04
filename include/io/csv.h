/* csv: the one reader of the program's CSV tables. A table is a header row
 * naming its columns, then one row per line of comma-separated cells (no
 * quoting); lines starting with '#' and blank lines are skipped. Columns are
 * found by name, never by position, so a file whose columns are reordered,
 * or which has extra columns, reads the same. Every error names file:line
 * and, for a cell, its column; errors in the file are bad input
 * (bk_err_input), a failed read is an I/O error. */
#ifndef BK_IO_CSV_H
#define BK_IO_CSV_H

#include <stddef.h>

#include "base/error.h"

/* What a requested column may hold. */
enum {
    BK_CSV_NAN_OK = 1,    /* "nan" and "inf" are values (NaN marks "undefined"); else an error */
    BK_CSV_TEXT = 2,      /* kept as text in text[k]; no number parsed */
    BK_CSV_OPTIONAL = 4,  /* a header without it is no error: col[k] and text[k] stay NULL */
};

typedef struct bk_csv_col {
    const char *name;     /* as in the header, e.g. "t_s" */
    int flags;            /* BK_CSV_* */
} bk_csv_col;

typedef struct bk_csv_table {
    size_t n;             /* data rows */
    size_t ncol;          /* requested columns */
    double **col;         /* col[k][i]: requested column k at row i (NULL: text or absent) */
    char ***text;         /* text[k][i] for BK_CSV_TEXT columns, else text[k] = NULL */
    long *line;           /* line[i]: the file's line number of row i, for messages */
    char path[1024];
} bk_csv_table;

/* Reads the requested columns of a whole file. A missing file, a header
 * without a requested (non-optional) column, a row with another number of
 * cells than the header, or a cell that is not a number (or is not finite
 * without BK_CSV_NAN_OK) is an error; zero data rows is not. */
int bk_csv_read(const char *path, const bk_csv_col *cols, size_t ncol, bk_csv_table *t, bk_err *err);
void bk_csv_table_free(bk_csv_table *t);

/* The header's column names, for a caller that chooses among them (e.g. a
 * column "x" or "x_m"): malloc'd, freed with bk_csv_names_free. */
int bk_csv_header(const char *path, char ***names, size_t *n, bk_err *err);
void bk_csv_names_free(char **names, size_t n);

/* Row of column k whose value is nearest to v (column k sorted or not); 0 if empty. */
size_t bk_csv_nearest(const bk_csv_table *t, size_t k, double v);

#endif
