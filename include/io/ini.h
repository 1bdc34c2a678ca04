/* ini: one section of an INI file (libinih) applied to a struct through its
 * option table, with "file:line: reason" messages. The camera calibration,
 * the tracker's and the drag fit's parameters all load this way. */
#ifndef BK_IO_INI_H
#define BK_IO_INI_H

#include <stddef.h>
#include <string.h> /* memset, for BK_OPTION_STRUCT_FUNCS */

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

/* Defines the three functions a module's option struct offers, from its
 * table: PREFIX_defaults (zero, then every default), PREFIX_set (one key)
 * and PREFIX_load (its section of an INI file). One definition, so the
 * camera calibration, the tracker and the fit cannot drift apart. */
#define BK_OPTION_STRUCT_FUNCS(prefix, type, table, count, section)                                       \
    int prefix##_defaults(type *p, bk_err *err)                                                          \
    {                                                                                                    \
        memset(p, 0, sizeof *p);                                                                         \
        return bk_options_defaults(table, count, p, err);                                                \
    }                                                                                                    \
    int prefix##_set(type *p, const char *key, const char *value, bk_err *err)                           \
    {                                                                                                    \
        return bk_options_set_key(table, count, p, key, value, err);                                     \
    }                                                                                                    \
    int prefix##_load(const char *path, type *p, bk_err *err)                                            \
    {                                                                                                    \
        return bk_ini_load_section(path, section, table, count, p, err);                                 \
    }

#endif
