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
/* The same, and *made how much of dir (its length) it made: the folders
 * from the first that was missing on, 0 when every one was there. A command
 * that fails before it writes anything gives that to bk_mkdir_undo, which
 * removes those folders, innermost first, each only if it is empty (rmdir):
 * so a failed start leaves no folder behind, and never removes anything
 * that holds a file. */
int bk_mkdir_p_made(const char *dir, size_t *made, bk_err *err);
void bk_mkdir_undo(const char *dir, size_t made);
int bk_outfile_open(bk_outfile *o, const char *dir, const char *name, bk_err *err);
/* Flushes, fsyncs, closes and renames. -1 on any failure, with what was
 * kept: after a write error the whole lines written so far (the file is
 * renamed into place unless no line was complete); after a failed rename
 * nothing (the temporary is removed). Safe to call on a zeroed bk_outfile. */
int bk_outfile_close(bk_outfile *o, bk_err *err);
/* Abandons the file: closes and removes the temporary. */
void bk_outfile_discard(bk_outfile *o);

/* A binary file (an image) that appears whole or not at all: no partial
 * file is ever kept. open makes the file, put writes to it (its first
 * failure is kept and refuses the rest), publish puts it at path
 * (replacing one there) or fails and leaves path as it was, discard drops
 * it. Where the file system allows (Linux O_TMPFILE), the file has no name
 * until published, so nothing is left behind by a process killed
 * mid-write, and publishing is one directory update (a link) instead of a
 * temporary's creation and its rename; otherwise it is written to path.tmp
 * and renamed. The caller hands over the whole image in one put: a frame
 * costs one write(2), where a stdio stream took three and a stat. */
typedef struct bk_outblob {
    int fd;
    int unnamed;        /* fd's file has no name yet (O_TMPFILE) */
    int error;          /* errno of the first failed write, or 0 */
    char path[4096];
    char tmp[4100];
} bk_outblob;
int bk_outblob_open(bk_outblob *o, const char *path, bk_err *err);
/* Writes n bytes; -1 after a failure (the error comes at publish). */
int bk_outblob_put(bk_outblob *o, const void *data, size_t n);
int bk_outblob_publish(bk_outblob *o, bk_err *err);
void bk_outblob_discard(bk_outblob *o);

#endif
