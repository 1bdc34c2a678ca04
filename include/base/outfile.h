/* output: files written whole or not at all: each is written to NAME.tmp
 * and renamed into place when closed without error. */
#ifndef BK_BASE_OUTFILE_H
#define BK_BASE_OUTFILE_H

#include <stdio.h>

#include "base/error.h"

typedef struct bk_outfile {
    FILE *f;
    char path[1024];
    char tmp[1040];
} bk_outfile;

/* Creates dir and its parents (like mkdir -p). */
int bk_mkdir_p(const char *dir, bk_err *err);
int bk_outfile_open(bk_outfile *o, const char *dir, const char *name, bk_err *err);
/* Flushes, checks for write errors, closes and renames; on error removes
 * the temporary file. Safe to call on an unopened (zeroed) bk_outfile. */
int bk_outfile_close(bk_outfile *o, bk_err *err);
/* Abandons the file: closes and removes the temporary. */
void bk_outfile_discard(bk_outfile *o);

#endif
