/* support_files: reading whole files in the tests that check outputs, and
 * finding the shared camera frames. */
#ifndef BK_TESTS_SUPPORT_FILES_H
#define BK_TESTS_SUPPORT_FILES_H

#include <stddef.h>

/* The file's bytes, NUL-terminated (malloc'd); its length in *n when n is
 * not NULL. Asserts the file opens. */
char *support_slurp(const char *path, size_t *n);
/* The same, or NULL when the file cannot be opened. */
char *support_slurp_opt(const char *path, size_t *n);
/* Asserts the two files hold the same bytes. */
void support_same_file(const char *a, const char *b);
/* Writes text into path (created or truncated); asserts it can. */
void support_write(const char *path, const char *text);
/* Runs cmd through the shell with stdout discarded; returns its exit
 * status (-1 if it did not exit), its stderr in err (NUL-terminated). */
int support_sh(const char *cmd, char *err, size_t len);
/* The folder of the shared camera frames: $BUCKLE_CAMERA_DATA, else
 * ../shared/data/camera-frames; NULL when it is not a folder (a clean
 * clone has none: the tests that need it skip). */
const char *support_camera_data(void);

#endif
