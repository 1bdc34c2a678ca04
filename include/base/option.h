/* option: self-describing parameters. Each module declares its parameters
 * in one .def file, which becomes both the struct the options fill and its
 * table of bk_option (below); the scene parser, --help, run.txt and the
 * README's parameter table are all generated from these tables, so a
 * parameter is declared exactly once.
 *
 * Values are read as text: a number with an optional unit suffix from a
 * small table (see bk_unit_parse), converted to the SI unit in `unit`. */
#ifndef BK_BASE_OPTION_H
#define BK_BASE_OPTION_H

#include <stddef.h>

#include <stdio.h>

#include "base/error.h"

typedef enum {
    BK_OPT_REAL,    /* double, SI unit in .unit, optional suffix accepted */
    BK_OPT_INT,     /* long */
    BK_OPT_BOOL,    /* int 0/1: true/false, yes/no, on/off, 1/0 */
    BK_OPT_ENUM,    /* int index into .choices ("a|b|c") */
    BK_OPT_STRING,  /* char[BK_OPT_STRLEN] */
    BK_OPT_REALS    /* bk_reals: comma-separated list of reals in .unit */
} bk_opt_type;

#define BK_OPT_STRLEN 256
/* A list holds up to this many values (a longer one is an error naming the
 * key). Fixed, not grown, because scenes are copied by value (ensemble
 * members, run folders); 4096 doubles are 32 kB. */
#define BK_OPT_MAXREALS 4096

typedef struct bk_reals {
    size_t n;
    double v[BK_OPT_MAXREALS];
} bk_reals;

typedef struct bk_option {
    const char *section;  /* INI section, e.g. "filament" */
    const char *key;      /* key within the section, e.g. "E" */
    bk_opt_type type;
    const char *unit;     /* SI unit of the stored value: "m", "s", "N", "Pa", "Pa*s",
                             "m/s", "N/m", "px", "1" (dimensionless), "" (none) */
    const char *def;      /* default, as text in the same syntax a user writes */
    double min, max;      /* valid closed range for REAL/INT/REALS (ignored if min > max) */
    const char *choices;  /* ENUM: "a|b|c" */
    size_t offset;        /* offsetof() into the struct the table fills */
    const char *doc;      /* one line, shown in --help, run.txt and the README */
    /* plausible closed range (ignored unless lo < hi): a value outside it is
     * accepted with one warning (bk_warn), e.g. filament.L = 29, a 29 m
     * filament, because a bare number is SI */
    double plaus_lo, plaus_hi;
    /* a former name of the key, or NULL: refused with the new name, since a
     * key is renamed when its unit changes (track.max_gap in columns became
     * track.gap in m) and an old value read in the new unit would be wrong */
    const char *was;
} bk_option;

/* Option tables are X-macro files, one a module (include/MODULE/NAME_options.def),
 * whose rows read
 *   BK_OPTION(section, key, field, TYPE, unit, default, min, max, choices, doc)
 *   BK_OPTION_P(section, key, field, TYPE, unit, default, min, max, plaus_lo, plaus_hi, doc)
 *   BK_OPTION_WAS(section, key, field, TYPE, unit, default, min, max, former_key, doc)
 * with TYPE one of REAL INT BOOL ENUM STRING REALS. Each row declares its parameter
 * once: the module's header expands the file into the struct's members (the C type
 * follows from TYPE), the module's .c into the table's rows, so a field, its type
 * and its row cannot disagree. The header writes
 *   typedef struct bk_x { #define BK_OPTION_MEMBERS / #include "m/x_options.def" ... } bk_x;
 * and the .c
 *   #define BK_OPTION_STRUCT bk_x / const bk_option table[] = { #include "m/x_options.def" };
 * The .def file brackets its rows with base/option_rows.h and base/option_rows_end.h,
 * which define and then undefine the row macros for that one expansion. */
#define BK_OPT_MEMBER_REAL(f) double f;
#define BK_OPT_MEMBER_INT(f) long f;
#define BK_OPT_MEMBER_BOOL(f) int f;
#define BK_OPT_MEMBER_ENUM(f) int f;
#define BK_OPT_MEMBER_STRING(f) char f[BK_OPT_STRLEN];
#define BK_OPT_MEMBER_REALS(f) bk_reals f;

/* One option table applied to one struct: a section of a scene or of a
 * command's options. The scene is a list of these, and --set is routed to
 * the group whose section it names. */
typedef struct bk_optgroup {
    const char *section;
    const bk_option *table;
    size_t n;
    void *base;
} bk_optgroup;

/* Parses `text` (a number and an optional unit suffix) into SI `unit`.
 * Suffixes: m cm mm um; s ms us; N mN dyn; Pa kPa MPa GPa; Pa*s, dyn*s/cm^2
 * (= 0.1 Pa*s), and length/time ratios such as cm/s, mm/s, m/s.
 * A suffix of the wrong dimension is an error. */
int bk_unit_parse(const char *text, const char *unit, double *out, bk_err *err);

/* Sets one option in the struct at base from text; checks type and range. */
int bk_option_set(const bk_option *opt, void *base, const char *text, bk_err *err);

/* Writes the option's current value in the struct at base as text (SI,
 * %.9g), for run.txt. */
void bk_option_format(const bk_option *opt, const void *base, char *buf, size_t len);

/* Sets the option named `key` (any section) of a table; an unknown key is
 * an error naming the table's section. */
int bk_options_set_key(const bk_option *table, size_t n, void *base, const char *key, const char *value,
                       bk_err *err);

/* Applies every default of a table. Returns 0, or -1 if a default is invalid
 * (a programming error reported with the option's name). */
int bk_options_defaults(const bk_option *table, size_t n, void *base, bk_err *err);

/* Applies "section.key=value" to the group of that section. Unknown
 * sections and keys are bad input, with a suggestion for a typo. Returns the
 * index of the option in the groups' concatenation, or -1. */
long bk_optgroups_set(const bk_optgroup *g, size_t ng, const char *assignment, bk_err *err);
/* The option named section.key in the groups' concatenation, or -1. */
long bk_optgroups_find(const bk_optgroup *g, size_t ng, const char *section, const char *key);
/* Option i of the concatenation, and the struct it fills. */
const bk_option *bk_optgroups_at(const bk_optgroup *g, size_t ng, size_t i, void **base);
size_t bk_optgroups_count(const bk_optgroup *g, size_t ng);
/* " (did you mean \"section.key\"?)" for a misspelt full name, or "". */
const char *bk_optgroups_suggest(const bk_optgroup *g, size_t ng, const char *full, char *hint, size_t len);
/* Applies every default of every group. */
int bk_optgroups_defaults(const bk_optgroup *g, size_t ng, bk_err *err);
/* --help lines: "  section.key  unit  default  doc". */
void bk_optgroups_usage(FILE *f, const bk_optgroup *g, size_t ng);
/* The README's table: "| `section.key` | unit | `default` | doc |". */
void bk_optgroups_markdown(FILE *f, const bk_optgroup *g, size_t ng);
/* The resolved values, INI style with unit and doc comments, for run
 * records (run.txt, track.txt, ...). */
void bk_optgroups_write(FILE *f, const bk_optgroup *g, size_t ng);

#endif
