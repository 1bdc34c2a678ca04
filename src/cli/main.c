/* main: the `buckle` command line: dispatches subcommands by name. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_errno.h>

#include "base/clock.h"
#include "base/error.h"
#include "base/suggest.h"
#include "cli/commands.h"
#include "render/gl.h"

typedef struct command {
    const char *name;
    int (*fn)(int argc, char **argv);
    const char *doc;
} command;

static const command commands[] = {
    {"run", bk_cmd_run, "simulate a scene or preset and write its data"},
    {"theory", bk_cmd_theory, "normal-mode theory of the clamped filament under a constant load (CSV)"},
    {"calibrate", bk_cmd_calibrate, "find a camera calibration (clamp edges and points, axis, scale) in a recording"},
    {"track", bk_cmd_track, "track the filament in camera frames (CSV)"},
    {"compare", bk_cmd_compare, "camera frames against the simulation: distances, kappa, composed frames"},
    {"fit-drag", bk_cmd_fit_drag, "fit the drag coefficient c to tracked relaxation frames"},
    {"figures", bk_cmd_figures, "the paper's figures and Table I from run folders (PDF, SVG, PNG)"},
    {"ensemble", bk_cmd_ensemble, "many runs over seeded random initial shapes, and their kappa/force spread"},
};
#define N_COMMANDS (sizeof commands / sizeof commands[0])

static void usage(FILE *f)
{
    fprintf(f, "buckle %s: a thin elastic filament buckling in a very viscous fluid\n\n"
               "usage: buckle COMMAND [options]    (buckle COMMAND --help for each)\n\ncommands:\n",
            BUCKLE_VERSION);
    for (size_t i = 0; i < N_COMMANDS; i++) fprintf(f, "  %-9s %s\n", commands[i].name, commands[i].doc);
    fprintf(f, "\nExample: buckle run paper-slow --set protocol.v0=0.1cm/s -o out/slow2\n");
}

int main(int argc, char **argv)
{
    bk_clock_stamp("main"); /* BUCKLE_STAMPS: the end of exec, loading and relocation */
    /* the answers that need nothing else come first: no sysconf, no GSL */
    if (argc < 2) { usage(stderr); return BK_EXIT_USAGE; }
    if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) { usage(stdout); return 0; }
    if (!strcmp(argv[1], "--version")) { printf("buckle %s\n", BUCKLE_VERSION); return 0; }
    /* llvmpipe's rasterizer threads from the cores (render/gl.c says why);
     * set before any thread exists; a user's own LP_NUM_THREADS wins. */
    bk_gl_raster_threads_default();
    /* GSL's default handler aborts the process; every GSL call here checks
     * its status instead. Set once, by the program, not by library code. */
    gsl_set_error_handler_off();
    const char *names[N_COMMANDS];
    for (size_t i = 0; i < N_COMMANDS; i++) {
        if (!strcmp(argv[1], commands[i].name)) return commands[i].fn(argc - 1, argv + 1);
        names[i] = commands[i].name;
    }
    char hint[160];
    fprintf(stderr, "buckle: unknown command \"%s\"%s (see buckle --help)\n", argv[1],
            bk_suggest_phrase(hint, sizeof hint, argv[1], names, N_COMMANDS));
    return BK_EXIT_USAGE;
}
