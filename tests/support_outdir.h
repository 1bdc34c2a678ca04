/* support_outdir: what the fault tests check in a run folder: no *.tmp
 * anywhere, every CSV whole (every line complete, as many fields as the
 * header, every field a number or nan), every PNG decodable by the reader,
 * and a run.txt with a status line, returned in the report. */
#ifndef BK_TESTS_SUPPORT_OUTDIR_H
#define BK_TESTS_SUPPORT_OUTDIR_H

#include <stddef.h>

typedef struct bk_outdir_report {
    int csv, png;          /* files checked */
    char status[600];      /* run.txt's "; status: " */
} bk_outdir_report;

/* 0 when all holds; else -1 and the first defect in why. */
int bk_outdir_check(const char *dir, bk_outdir_report *r, char *why, size_t len);

#endif
