/* cmd_run: `buckle run [SCENE.ini | PRESET] [--set key=value]... [-o DIR]`. */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "app/run.h"
#include "app/scene.h"
#include "base/clock.h"
#include "cli/commands.h"
#include "cli/flags.h"

typedef struct run_job {
    bk_scene scene;  /* first: the scene flags take the job for its scene */
    const char *out;
    int quiet;
} run_job;

static int no_frames(void *j, const char *v, bk_err *e) { (void)v; return bk_scene_set(j, "frames.enabled=false", e); }

/* A flag that is a named --set: "--movie F" is "--set frames.movie=F". */
static int set_key(void *j, const char *key, const char *v, bk_err *e)
{
    char buf[1200];
    if (snprintf(buf, sizeof buf, "%s=%s", key, v) >= (int)sizeof buf) return bk_err_input(e, "value too long");
    return bk_scene_set(j, buf, e);
}
static int frames_at(void *j, const char *v, bk_err *e) { return set_key(j, "frames.at", v, e); }
static int movie(void *j, const char *v, bk_err *e) { return set_key(j, "frames.movie", v, e); }

/* The parameter table of the README, generated from the option tables. */
static int markdown(void *j, const char *v, bk_err *e)
{
    (void)j; (void)v; (void)e;
    bk_optgroup g[BK_SCENE_MAX_GROUPS];
    bk_optgroups_markdown(stdout, g, bk_scene_groups(NULL, g, BK_SCENE_MAX_GROUPS));
    return 0;
}

/* The registry's rows: every name integrator.method takes, with its doc. */
static void integrators(FILE *f)
{
    fprintf(f, "\nintegrators (integrator.method):\n");
    for (const char *const *n = bk_integrator_names(); *n; n++) fprintf(f, "  %-12s %s\n", *n, bk_integrator_doc(*n));
}

static const bk_flag flags[] = {
    {"--out", "-o", "DIR", NULL, "output folder (default out/<scene name>/)", 0, 0, offsetof(run_job, out)},
    {"--quiet", "-q", NULL, NULL, "no progress on stderr", 0, 0, offsetof(run_job, quiet)},
    {"--no-frames", NULL, NULL, no_frames, "data only: no GL context, font or encoder threads", 0, 0, 0},
    {"--frames-at", NULL, "T1,T2,...", frames_at, "render only at these times, s (figure snapshots)", 0, 0, 0},
    {"--movie", NULL, "FILE.mp4", movie,
     "also pipe the frames to ffmpeg (H.264, yuv420p) into FILE, playing at output.fps;\n"
     "frames.movie_only=true skips the PNGs", 0, 0, 0},
    {"--help-markdown", NULL, NULL, markdown, "print the README's parameter table", 0, 1, 0},
};

/* The checks that need the whole scene are bad input too (exit 2, before
 * anything is written). */
static int run(void *j, const bk_cli_call *call, bk_err *e)
{
    run_job *job = j;
    if (bk_scene_validate(&job->scene, e) < 0 || bk_run_check(&job->scene, e) < 0)
        return bk_err_reclass(e, BK_ERR_INPUT);
    static char cmd[8192];
    bk_cli_command_line(call, cmd, sizeof cmd);
    bk_run_opts ro = {.out_dir = job->out, .quiet = job->quiet, .interrupt = call->stop,
                      .command = cmd[0] ? cmd : NULL};
    bk_clock_stamp("run"); /* BUCKLE_STAMPS: the scene is parsed and checked */
    int rc = bk_run_execute(&job->scene, &ro, e);
    bk_clock_stamp("ran");
    return rc;
}

static const bk_command_spec spec = {
    .name = "run",
    .synopsis = "[SCENE.ini | PRESET] [--set section.key=value]... [-o DIR] [--quiet]\n"
                "                  [--no-frames] [--frames-at T1,T2,...] [--movie FILE.mp4] [--help-markdown]",
    .about = "Simulates the scene and writes into DIR (default out/<scene name>/):\n"
             "  run.txt     the resolved scene (SI units), version and integrator statistics\n"
             "  forces.csv  t_s, disp_m, clamp reactions F0x_N..FNy_N, P_fixed_N, P_moving_N, V_E_J, V_B_J, ymax_m\n"
             "  kappa.csv   t_s, kappaL, kappaL_se, kappaL_sd, n_inflect\n"
             "  shapes/     shape_t<t>.csv with s_m, x_m, y_m, tension_N at output.shapes_at and t_end\n"
             "  frames/     frame_00001.png ... (unless --no-frames): at output.fps * frames.slowmo per\n"
             "              simulated second, or only at --frames-at times (s)\n"
             "Presets: paper-slow (default), paper-fast.",
    BK_CLI_JOB(run_job, NULL, run, NULL),
    BK_CLI_FLAGS(flags),
    BK_CLI_SCENE_ARGUMENT,
    .usage_more = integrators,
    .interruptible = 1,
};

int bk_cmd_run(int argc, char **argv) { return bk_cli_main(&spec, argc, argv); }
