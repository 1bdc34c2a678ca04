/* ini: one section of an INI file (libinih) applied to a struct through its
 * option table, with "file:line: reason" messages. The camera calibration,
 * the tracker's and the drag fit's parameters all load this way. */
#ifndef BK_IO_INI_H
#define BK_IO_INI_H

#include <stddef.h>

#include "base/error.h"
#include "base/option.h"

/* Sets the options of [section] from the file; other sections are ignored. */
int bk_ini_load_section(const char *path, const char *section, const bk_option *table, size_t n, void *base,
                        bk_err *err);

/* Calls fn for every key of the file, in file order, with its section; fn
 * returns 0 to go on, or -1 with a message in its err, which comes back as
 * "path:line: message" with fn's error class. A file that cannot be opened
 * or is not INI is bad input. */
typedef int (*bk_ini_key_fn)(void *user, const char *section, const char *key, const char *value, bk_err *err);
int bk_ini_each_key(const char *path, bk_ini_key_fn fn, void *user, bk_err *err);

#endif
