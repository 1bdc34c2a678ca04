/* output: files written whole: each is written to NAME.tmp, fsynced and
 * renamed into place when closed. After a write error (a full disk) the
 * bytes already written are kept up to their last complete line, and the
 * file is still renamed into place; the error says so. */
#ifndef BK_BASE_OUTFILE_H
#define BK_BASE_OUTFILE_H

#include <stdio.h>

#include "base/error.h"

typedef struct bk_outfile {
    FILE *f;
    void *sink;         /* the descriptor behind f and its good-prefix count */
    char path[1024];
    char tmp[1040];
} bk_outfile;

/* Creates dir and its parents (like mkdir -p). */
int bk_mkdir_p(const char *dir, bk_err *err);
int bk_outfile_open(bk_outfile *o, const char *dir, const char *name, bk_err *err);
/* Flushes, fsyncs, closes and renames. -1 on any failure, with what was
 * kept: after a write error the whole lines written so far (the file is
 * renamed into place unless no line was complete); after a failed rename
 * nothing (the temporary is removed). Safe to call on a zeroed bk_outfile. */
int bk_outfile_close(bk_outfile *o, bk_err *err);
/* Abandons the file: closes and removes the temporary. */
void bk_outfile_discard(bk_outfile *o);

#endif
