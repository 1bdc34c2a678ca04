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

#include <signal.h>
#include <stdio.h>

#include "base/error.h"
#include "base/option.h"

/* Applies a flag's value (NULL for a switch) to the command's job, or to
 * the part of it at the flag's `store` offset (0: the job itself). */
typedef int (*bk_flag_fn)(void *job, const char *value, bk_err *err);

typedef struct bk_flag {
    const char *name;     /* "--camera" */
    const char *alias;    /* "-o", or NULL */
    const char *metavar;  /* the value's name ("DIR"); NULL: a switch */
    bk_flag_fn apply;     /* NULL: store the value (below) instead */
    const char *doc;      /* shown in --help; may hold "\n" and continue indented */
    int early;            /* 1: applied before the other flags */
    int info;             /* 1: prints something and ends the command with exit 0 (--help-markdown) */
    /* the offset in the job of what the flag sets. With apply NULL, a
     * `const char *` for a flag with a value (the argv string itself), an
     * `int` set to 1 for a switch; with apply, what apply is given, so that
     * one flag row (BK_CLI_RECORDING_FLAGS) serves jobs of several types */
    size_t store;
} bk_flag;

struct bk_cli_call;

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
    /* the command's life around the parse, for bk_cli_main: the job is
     * job_size zeroed bytes, init fills its defaults before the flags (NULL:
     * zeros are the defaults), run does the work after them, fini frees what
     * the job holds (NULL: nothing). */
    size_t job_size;
    int (*init)(void *job, bk_err *err);
    int (*run)(void *job, const struct bk_cli_call *call, bk_err *err);
    void (*fini)(void *job);
    int interruptible;  /* 1: the interrupt handlers are installed for run (call->stop) */
} bk_command_spec;

/* What run is given besides its job: the interrupt flag (NULL unless the
 * command is interruptible) and the command line as typed. */
typedef struct bk_cli_call {
    volatile sig_atomic_t *stop;
    int argc;
    char **argv;
} bk_cli_call;

/* The command line as a shell would take it again ("buckle", then each
 * argument, those with other than safe characters in single quotes), for a
 * run record; "" when it does not fit in len. */
void bk_cli_command_line(const bk_cli_call *call, char *buf, size_t len);

/* A spec's job: its type and life (init, run and fini may be NULL but run). */
#define BK_CLI_JOB(type, init_fn, run_fn, fini_fn) \
    .job_size = sizeof(type), .init = (init_fn), .run = (run_fn), .fini = (fini_fn)

/* The flag table of a spec: .flags and .n_flags. */
#define BK_CLI_FLAGS(table) .flags = (table), .n_flags = sizeof(table) / sizeof((table)[0])

/* The flags of every command that reads a recording, declared once: --camera
 * (stored in the job's `camera`, a const char *), --from, --to and --every
 * (into its bk_camera_select `sel`) and --strict (the int `strict`, a path in
 * the job such as calib.strict). */
int bk_cli_select_from(void *sel, const char *value, bk_err *err);
int bk_cli_select_to(void *sel, const char *value, bk_err *err);
int bk_cli_select_every(void *sel, const char *value, bk_err *err);
#define BK_CLI_CAMERA_DOC                                       \
    "a video (AVI, MOV, MKV ...: any codec FFmpeg decodes),\n"   \
    "a TIFF stack, a folder of PNG, TIFF or JPEG images\n"       \
    "(natural order: f2 before f10) or one image (required);\n"  \
    "times from camera.times_file (a folder: DIR/times.csv),\n"  \
    "else camera.fps, else the video's own timestamps"
#define BK_CLI_RECORDING_FLAGS(type, sel, strict)                                                           \
    {"--camera", NULL, "REC", NULL, BK_CLI_CAMERA_DOC, 0, 0, offsetof(type, camera)},                       \
    {"--from", NULL, "T0", bk_cli_select_from, "only the frames at T0 or later (a time with its unit: 1.5s)", \
     0, 0, offsetof(type, sel)},                                                                            \
    {"--to", NULL, "T1", bk_cli_select_to, "only the frames up to T1", 0, 0, offsetof(type, sel)},          \
    {"--every", NULL, "K", bk_cli_select_every, "of those, every K-th frame (read before decoding)", 0, 0,  \
     offsetof(type, sel)},                                                                                  \
    {"--strict", NULL, NULL, NULL, "frames the times file does not list are an error, not a warning", 0, 0, \
     offsetof(type, strict)}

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

/* A whole command: a new job, spec->init, bk_cli_parse, spec->run, spec->fini; returns
 * the process exit status (0; 2 for bad input, 1 for a failed run, 128+N
 * when signal N stopped it), with the message printed as bk_cli_fail does. */
int bk_cli_main(const bk_command_spec *spec, int argc, char **argv);

/* An integer flag value in [lo, hi]; overflow and trailing text are errors. */
int bk_cli_long(const char *v, long lo, long hi, long *out, bk_err *err);

/* The usage text: synopsis, about, flags, option groups, tail. */
void bk_cli_usage(const bk_command_spec *spec, void *job, FILE *f);

/* Prints "buckle NAME: message" for a failed command and returns its exit
 * status from the error's class; interrupted (when not NULL and raised)
 * makes it an interruption whatever the class. */
int bk_cli_fail(const char *name, bk_err *err, int interrupted_signal);

#endif
