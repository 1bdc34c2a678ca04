/* support_capture: in-process command calls print their messages to stdout
 * and stderr; the tests capture them (to assert on, and so that a green
 * `make test` prints nothing but its summary). */
#ifndef BK_TESTS_SUPPORT_CAPTURE_H
#define BK_TESTS_SUPPORT_CAPTURE_H

typedef struct capture {
    int saved_out, saved_err;
    char path[64];
} capture;

/* Sends fds 1 and 2 to a temporary file until capture_end. */
void capture_begin(capture *c);
/* Restores them and returns what was printed (malloc'd, NUL-terminated). */
char *capture_end(capture *c);

/* Collects bk_warn's messages, one a line, instead of printing them, until
 * warnings_end; returns what was collected (a static buffer, valid until the
 * next warnings_begin). A test that provokes a warning asserts on it here. */
void warnings_begin(void);
const char *warnings_end(void);

#endif
