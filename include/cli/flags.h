/* flags: the one argument parser of every `buckle` command. A command is a
 * table of flags (name, value name, doc, what it does) plus the option
 * groups its --set reaches; the parser gives every command the same
 * behaviour:
 *   - --help (or -h) anywhere wins before anything is read or checked;
 *   - an unknown flag is named as unknown, with "did you mean" for a typo;
 *   - --set SECTION.KEY=VALUE (and --set=...) without any count limit,
 *     routed by section;
 *   - flags marked `early` (files that other flags override, like --calib)
 *     apply first, then the rest in command-line order;
 *   - the usage text comes from the same tables.
 * Errors come back as bk_err of class BK_ERR_INPUT (exit status 2). */
#ifndef BK_CLI_FLAGS_H
#define BK_CLI_FLAGS_H

#include <stdio.h>

#include "base/error.h"
#include "base/option.h"

/* Applies a flag's value (NULL for a switch) to the command's job. */
typedef int (*bk_flag_fn)(void *job, const char *value, bk_err *err);

typedef struct bk_flag {
    const char *name;     /* "--camera" */
    const char *alias;    /* "-o", or NULL */
    const char *metavar;  /* the value's name ("DIR"); NULL: a switch */
    bk_flag_fn apply;     /* NULL: store (below) instead */
    const char *doc;      /* shown in --help; may hold "\n" and continue indented */
    int early;            /* 1: applied before the other flags */
    int info;             /* 1: prints something and ends the command with exit 0 (--help-markdown) */
    /* with apply NULL: the offset in the job of the field the flag sets, a
     * `const char *` for a flag with a value (the argv string itself), an
     * `int` set to 1 for a switch */
    size_t store;
} bk_flag;

typedef struct bk_command_spec {
    const char *name;        /* "track" */
    const char *synopsis;    /* what follows "usage: buckle NAME " */
    const char *about;       /* paragraphs after the usage line */
    const bk_flag *flags;
    size_t n_flags;
    /* the positional argument (a scene, a run folder ...): its name for the
     * usage, how many are allowed (0, 1, or -1 for any), its default when
     * none is given (NULL: required when max_positional is 1), and what to
     * do with it. It is applied before every flag, since the scene it loads
     * is what the flags then change. */
    const char *positional;
    int max_positional;
    const char *positional_default;
    bk_flag_fn positional_apply;
    /* --set SECTION.KEY=VALUE; NULL: the command has no --set */
    bk_flag_fn set;
    /* the option groups listed in --help (and searched for suggestions) */
    size_t (*groups)(void *job, bk_optgroup *g, size_t cap);
    const char *tail;        /* outputs, exit statuses: printed last */
    void (*usage_more)(FILE *f);  /* optional: lines that come from elsewhere (the integrator registry) */
} bk_command_spec;

/* The scene argument of run and ensemble, for a job whose first member is
 * its bk_scene: a preset or file (default paper-slow), --set into it. */
int bk_cli_scene_load(void *job, const char *value, bk_err *err);
int bk_cli_scene_set(void *job, const char *value, bk_err *err);
size_t bk_cli_scene_groups(void *job, bk_optgroup *g, size_t cap);
#define BK_CLI_SCENE_ARGUMENT                                                                              \
    .positional = "SCENE", .max_positional = 1, .positional_default = "paper-slow",                       \
    .positional_apply = bk_cli_scene_load, .set = bk_cli_scene_set, .groups = bk_cli_scene_groups

/* Parses argv (argv[0] is the command's name) into job. Returns 0 to run,
 * 1 when --help or an info flag was served (exit 0), -1 on bad input. */
int bk_cli_parse(const bk_command_spec *spec, int argc, char **argv, void *job, bk_err *err);

/* An integer flag value in [lo, hi]; overflow and trailing text are errors. */
int bk_cli_long(const char *v, long lo, long hi, long *out, bk_err *err);

/* The usage text: synopsis, about, flags, option groups, tail. */
void bk_cli_usage(const bk_command_spec *spec, void *job, FILE *f);

/* Prints "buckle NAME: message" for a failed command and returns its exit
 * status from the error's class; interrupted (when not NULL and raised)
 * makes it an interruption whatever the class. */
int bk_cli_fail(const char *name, bk_err *err, int interrupted_signal);

#endif
