/* ini: the one INI reader of buckle. It reads a whole file (or a string)
 * into memory and parses it line by line, so a line of any length is one
 * line and every message names "file:line". The scene, the camera
 * calibration, the tracker's and the drag fit's parameters all load this way.
 *
 * Syntax (libinih's defaults, minus its line limit and continuation lines):
 *   [section]            a section header (nothing but a comment may follow)
 *   key = value          or key : value; spaces around both are trimmed
 *   ; comment, # comment at the start of a line; " ;" starts a comment
 *                        inside a line
 * A UTF-8 byte-order mark at the start is skipped. Refused, with file:line:
 * a NUL byte, a line that is neither of the above, an empty key. A file
 * larger than BK_INI_MAX_BYTES or a directory is refused too. Bytes that are
 * not printable UTF-8 are shown as \xNN in messages, never sent raw to the
 * terminal. */
#ifndef BK_IO_INI_H
#define BK_IO_INI_H

#include <stddef.h>
#include <string.h> /* memset, for BK_OPTION_STRUCT_FUNCS */

#include "base/error.h"
#include "base/option.h"

/* A scene or calibration file is a few kB; this bounds what a wrong path
 * (a device, a huge log) can make us allocate. */
#define BK_INI_MAX_BYTES ((size_t)16 << 20)

/* Called once per key in file order. `line` is 1-based. Returns 0, or -1
 * with a message in err (without the file:line, which the parser adds);
 * the parse stops at the first error. */
typedef int (*bk_ini_handler)(void *user, const char *section, const char *key, const char *value, int line,
                              bk_err *err);

/* Parses the file at path. */
int bk_ini_parse_file(const char *path, bk_ini_handler fn, void *user, bk_err *err);

/* Parses len bytes of text (need not be NUL-terminated); `name` is the
 * file name used in messages. */
int bk_ini_parse_text(const char *name, const char *text, size_t len, bk_ini_handler fn, void *user, bk_err *err);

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

/* Copies src into dst (of size len, NUL-terminated), with control bytes and
 * bytes that are not valid UTF-8 written as \xNN: safe to print. */
void bk_text_escape(char *dst, size_t len, const char *src);

#endif
