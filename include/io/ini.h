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

#endif
