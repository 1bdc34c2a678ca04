/* option_rows: the row macros of one expansion of an option .def file (see
 * base/option.h). Included, without a guard, at the top of each .def file:
 * with BK_OPTION_MEMBERS defined a row becomes a struct member, otherwise a
 * bk_option row of the struct named by BK_OPTION_STRUCT. */
#include <stddef.h>

#include "base/option.h"

#if defined(BK_OPTION_MEMBERS)
#define BK_OPTION(sec, key, field, T, ...) BK_OPT_MEMBER_##T(field)
#define BK_OPTION_P(sec, key, field, T, ...) BK_OPT_MEMBER_##T(field)
#define BK_OPTION_WAS(sec, key, field, T, ...) BK_OPT_MEMBER_##T(field)
#elif defined(BK_OPTION_STRUCT)
#define BK_OPTION(sec, key, field, T, unit, def, lo, hi, choices, doc)                                  \
    {sec, key, BK_OPT_##T, unit, def, lo, hi, choices, offsetof(BK_OPTION_STRUCT, field), doc, 0, 0, NULL},
#define BK_OPTION_P(sec, key, field, T, unit, def, lo, hi, plo, phi, doc)                               \
    {sec, key, BK_OPT_##T, unit, def, lo, hi, NULL, offsetof(BK_OPTION_STRUCT, field), doc, plo, phi, NULL},
#define BK_OPTION_WAS(sec, key, field, T, unit, def, lo, hi, was, doc)                                  \
    {sec, key, BK_OPT_##T, unit, def, lo, hi, NULL, offsetof(BK_OPTION_STRUCT, field), doc, 0, 0, was},
#else
#error "define BK_OPTION_MEMBERS or BK_OPTION_STRUCT before including an option .def file"
#endif
