/* cmd_run: `buckle run [SCENE.ini | PRESET] [--set key=value]... [-o DIR]`. */
#include <signal.h>
#include <stdio.h>
#include <string.h>

#include "app/commands.h"
#include "app/interrupt.h"
#include "app/run.h"
#include "app/scene.h"

/* The parameter table of the README, generated from the option tables. */
static void usage_markdown(FILE *f)
{
    fprintf(f, "| key | SI unit | default | meaning |\n|---|---|---|---|\n");
    size_t n = bk_scene_option_count();
    for (size_t i = 0; i < n; i++) {
        const bk_option *t = bk_scene_option(i);
        fprintf(f, "| `%s.%s` | %s | `%s` | %s", t->section, t->key, *t->unit ? t->unit : "-", t->def, t->doc);
        if (t->choices) fprintf(f, " (%s)", t->choices);
        fprintf(f, " |\n");
    }
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: buckle run [SCENE.ini | PRESET] [--set section.key=value]... [-o DIR] [--quiet]\n"
            "                  [--no-frames] [--frames-at T1,T2,...] [--movie FILE.mp4] [--help-markdown]\n"
            "\n"
            "Simulates the scene and writes into DIR (default out/<scene name>/):\n"
            "  run.txt     the resolved scene (SI units), version and integrator statistics\n"
            "  forces.csv  t_s, disp_m, clamp reactions F0x_N..FNy_N, P_fixed_N, P_moving_N, V_E_J, V_B_J, ymax_m\n"
            "  kappa.csv   t_s, kappaL, kappaL_se, kappaL_sd, n_inflect\n"
            "  shapes/     shape_t<t>.csv with s_m, x_m, y_m, tension_N at output.shapes_at and t_end\n"
            "  frames/     frame_00001.png ... (unless --no-frames): at output.fps * frames.slowmo per\n"
            "              simulated second, or only at --frames-at times (s)\n"
            "  --movie F   also pipe the frames to ffmpeg (H.264, yuv420p) into F, playing at output.fps;\n"
            "              frames.movie_only=true skips the PNGs\n"
            "\n"
            "Presets: paper-slow (default), paper-fast. Values take unit suffixes:\n"
            "m cm mm um, s ms, N mN dyn, Pa kPa MPa GPa, Pa*s dyn*s/cm^2, m/s cm/s mm/s.\n"
            "\n"
            "Parameters (section.key  [SI unit]  default  meaning):\n");
    size_t n = bk_scene_option_count();
    for (size_t i = 0; i < n; i++) {
        const bk_option *t = bk_scene_option(i);
        char name[64];
        snprintf(name, sizeof name, "%s.%s", t->section, t->key);
        fprintf(f, "  %-24s %-7s %-14s %s\n", name, *t->unit ? t->unit : "-", *t->def ? t->def : "\"\"", t->doc);
    }
    fprintf(f, "\nExit status: 0 ok, 1 the run failed part-way (outputs so far are kept), 2 bad input,\n"
               "130 interrupted (SIGINT; outputs so far are kept).\n");
}

int bk_cmd_run(int argc, char **argv)
{
    const char *scene_arg = "paper-slow", *out = NULL;
    int quiet = 0, have_scene = 0;
    const char *sets[256];
    int nsets = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) { usage(stdout); return BK_EXIT_OK; }
        if (!strcmp(argv[i], "--help-markdown")) { usage_markdown(stdout); return BK_EXIT_OK; }
        if (!strcmp(argv[i], "--quiet") || !strcmp(argv[i], "-q")) { quiet = 1; continue; }
        if (!strcmp(argv[i], "--set") || !strcmp(argv[i], "-o")) {
            if (i + 1 >= argc) { fprintf(stderr, "buckle run: %s needs a value\n", argv[i]); return BK_EXIT_USAGE; }
            if (argv[i][1] == 'o') out = argv[++i];
            else if (nsets < 256) sets[nsets++] = argv[++i];
            continue;
        }
        if (!strncmp(argv[i], "--set=", 6)) { if (nsets < 256) sets[nsets++] = argv[i] + 6; continue; }
        if (!strcmp(argv[i], "--no-frames")) { if (nsets < 256) sets[nsets++] = "frames.enabled=false"; continue; }
        if (!strcmp(argv[i], "--movie")) {
            if (i + 1 >= argc) { fprintf(stderr, "buckle run: --movie needs a file name\n"); return BK_EXIT_USAGE; }
            static char mbuf[1024];
            snprintf(mbuf, sizeof mbuf, "frames.movie=%s", argv[++i]);
            if (nsets < 256) sets[nsets++] = mbuf;
            continue;
        }
        if (!strcmp(argv[i], "--frames-at")) {
            if (i + 1 >= argc) { fprintf(stderr, "buckle run: --frames-at needs a list of times\n"); return BK_EXIT_USAGE; }
            static char buf[1024];
            snprintf(buf, sizeof buf, "frames.at=%s", argv[++i]);
            if (nsets < 256) sets[nsets++] = buf;
            continue;
        }
        if (argv[i][0] == '-') {
            fprintf(stderr, "buckle run: unknown option %s (see buckle run --help)\n", argv[i]);
            return BK_EXIT_USAGE;
        }
        if (have_scene) { fprintf(stderr, "buckle run: more than one scene given\n"); return BK_EXIT_USAGE; }
        scene_arg = argv[i];
        have_scene = 1;
    }
    static bk_scene scene;
    bk_err err;
    if (bk_scene_load(&scene, scene_arg, &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
    for (int i = 0; i < nsets; i++)
        if (bk_scene_set(&scene, sets[i], &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
    if (bk_scene_validate(&scene, &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
    if (bk_run_movie_check(&scene, &err) < 0) { fprintf(stderr, "buckle: %s\n", err.msg); return BK_EXIT_USAGE; }
    volatile sig_atomic_t *interrupted = bk_interrupt_install();
    bk_run_opts ro = {out, quiet, interrupted};
    if (bk_run_execute(&scene, &ro, &err) < 0) {
        fprintf(stderr, "buckle: %s\n", err.msg);
        return *interrupted ? BK_EXIT_INTERRUPTED : BK_EXIT_FAILED;
    }
    return BK_EXIT_OK;
}
