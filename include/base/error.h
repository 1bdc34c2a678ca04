/* error: the error record every layer returns its messages in.
 * Functions that can fail return 0 on success or a negative code, and fill
 * an optional bk_err with a one-line, human-readable reason and a class.
 * Nothing in the library prints or exits; the command line maps the class to
 * the process exit status, once (bk_err_exit_status). The allocators here
 * (bk_calloc, bk_malloc_n) report their failure as such a record, so every
 * "out of memory" has the same class and wording. */
#ifndef BK_BASE_ERROR_H
#define BK_BASE_ERROR_H

#include <stddef.h>

/* What kind of failure: it decides the exit status, not the message. */
typedef enum bk_err_class {
    BK_ERR_RUN = 0,       /* a run that failed part-way (divergence, budget, ...): exit 1 */
    BK_ERR_INPUT,         /* bad input: a file, a flag, a value; found before the work: exit 2 */
    BK_ERR_IO,            /* reading or writing failed (disk full, permission): exit 1 */
    BK_ERR_NOMEM,         /* out of memory: exit 1 */
    BK_ERR_INTERRUPTED,   /* a signal asked the run to stop: exit 128 + signal (130 for SIGINT) */
} bk_err_class;

typedef struct bk_err {
    bk_err_class cls;
    int signal;           /* with BK_ERR_INTERRUPTED: the signal number, 0 = SIGINT */
    char msg[512];
} bk_err;

#if defined(__GNUC__)
#define BK_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define BK_PRINTF(a, b)
#endif

/* Formats into e (if not NULL) with class BK_ERR_RUN and returns -1, so
 * callers can write `return bk_err_set(e, "...");`. */
int bk_err_set(bk_err *e, const char *fmt, ...) BK_PRINTF(2, 3);
/* The same with a class: bad input, I/O. */
int bk_err_input(bk_err *e, const char *fmt, ...) BK_PRINTF(2, 3);
int bk_err_io(bk_err *e, const char *fmt, ...) BK_PRINTF(2, 3);
/* "out of memory" (with what), class BK_ERR_NOMEM. */
int bk_err_nomem(bk_err *e, const char *what);
/* calloc(n, size) (at least one byte) that, when it fails, sets e as
 * bk_err_nomem(e, what) does and returns NULL: an allocation and its
 * classed error in one line, `if (!(p = bk_calloc(1, sizeof *p, err, "the
 * tracker"))) return NULL;`. */
void *bk_calloc(size_t n, size_t size, bk_err *e, const char *what);
/* malloc of n elements of size bytes, the same way; n * size overflowing is
 * out of memory too. */
void *bk_malloc_n(size_t n, size_t size, bk_err *e, const char *what);
/* Makes the array *p of capacity *cap hold at least need elements of size
 * bytes: its capacity doubles (from 64) as it grows, so a push costs O(1)
 * over a run. Fails the same way (e may be NULL), leaving *p and *cap as
 * they were. Returns 0 or -1. */
int bk_grow(void **p, size_t *cap, size_t need, size_t size, bk_err *e, const char *what);
/* Sets the class of an error already formatted; returns -1. */
int bk_err_reclass(bk_err *e, bk_err_class cls);

/* Prefixes the existing message with "prefix: ". Returns -1. */
int bk_err_prefix(bk_err *e, const char *prefix);

/* Process exit statuses, one mapping for every command. */
enum { BK_EXIT_OK = 0, BK_EXIT_FAILED = 1, BK_EXIT_USAGE = 2, BK_EXIT_INTERRUPTED = 130 };
int bk_err_exit_status(const bk_err *e);
/* "bad input", "I/O error", ... for messages and run records. */
const char *bk_err_class_name(bk_err_class cls);

#endif
