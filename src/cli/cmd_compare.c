/* cmd_compare: `buckle compare`, the command-line face of app/compare_job:
 * the camera against the simulation of a scene. */
#include <stddef.h>
#include <stdio.h>

#include "app/compare_job.h"
#include "cli/commands.h"
#include "cli/flags.h"

#define C ((bk_compare_job *)j)
static int c_scene(void *j, const char *v, bk_err *e) { return bk_compare_job_scene(C, v, e); }
static int c_calib(void *j, const char *v, bk_err *e) { return bk_compare_job_calib(C, v, e); }
static int c_set(void *j, const char *v, bk_err *e) { return bk_compare_job_set(C, v, e); }
static int c_noframes(void *j, const char *v, bk_err *e) { (void)v; (void)e; C->frames = 0; return 0; }
static int c_layout(void *j, const char *v, bk_err *e) { return bk_compare_opts_set(&C->draw, "layout", v, e); }
static int c_offset(void *j, const char *v, bk_err *e) { return bk_compare_opts_set(&C->draw, "offset", v, e); }
static size_t c_groups(void *j, bk_optgroup *g, size_t cap)
{
    if (cap < 1) return 0;
    g[0] = (bk_optgroup){"compare", bk_compare_option_table, bk_compare_option_count, j ? &C->draw : NULL};
    return 1 + bk_camjob_groups(j ? &C->cj : NULL, g + 1, cap - 1);
}
static int c_init(void *j, bk_err *e) { return bk_compare_job_init(C, e); }
static int c_run(void *j, const bk_cli_call *call, bk_err *e) { (void)call; return bk_compare_job_run(C, e); }
#undef C

static const bk_flag compare_flags[] = {
    BK_CLI_RECORDING_FLAGS(bk_compare_job, sel, cj.scene.camera.strict),
    {"--calib", NULL, "FILE", c_calib, "INI with [camera], [track] and [compare] sections; read before the\n"
                                       "other flags, which override it", 1, 0, 0},
    {"--layout", NULL, "L", c_layout, "overlay (default): both curves on the camera frame; side or\n"
                                      "stacked: the simulated filament in a panel of its own", 0, 0, 0},
    {"--offset", NULL, "LEN", c_offset, "draw both curves LEN below the filament, e.g. 1cm (paper Fig. 3)", 0, 0, 0},
    {"--no-frames", NULL, NULL, c_noframes, "compare.csv only, no PNGs", 0, 0, 0},
    {"--movie", NULL, "FILE.mp4", NULL, "also the composed frames as a movie (H.264, as buckle run --movie)\n"
                                        "playing at the camera's rate (camera.fps, else the frames' times)", 0, 0,
     offsetof(bk_compare_job, movie)},
    {"--out", "-o", "OUTDIR", NULL, "output directory (default out/compare)", 0, 0, offsetof(bk_compare_job, out)},
};

static const bk_command_spec compare_spec = {
    .name = "compare",
    .synopsis = "SCENE --camera REC [--from T0] [--to T1] [--every K] [--strict] [--calib FILE]\n"
                "                      [--layout overlay|side|stacked] [--offset LEN] [--no-frames] [--movie FILE.mp4]\n"
                "                      [--set SECTION.KEY=VALUE]... [-o OUTDIR]",
    .about = "Simulates SCENE (a scene file or preset) at exactly the camera frames' times (dense\n"
             "output; camera time 0 is simulated time 0), tracks the frames, and compares them:\n"
             "the RMS and maximum perpendicular distance from the tracked columns to the\n"
             "simulated filament, and kappa_exp L against kappa_sim L, the latter counting only\n"
             "inflections inside the tracked columns' x range so both see the same stretch.",
    BK_CLI_JOB(bk_compare_job, c_init, c_run, NULL),
    BK_CLI_FLAGS(compare_flags),
    .positional = "SCENE",
    .max_positional = 1,
    .positional_apply = c_scene,
    .set = c_set,
    .groups = c_groups,
    .tail = "outputs (written whole):\n"
            "  OUTDIR/compare.csv  frame,t_s,rms_mm,max_mm,kappaL_exp,kappaL_exp_se,kappaL_sim,\n"
            "      kappaL_sim_se,n_inflect_exp,n_inflect_sim,n_tracked,coverage\n"
            "  OUTDIR/compare/frame_NNNNN.png  camera frame, tracked (blue band), simulated (orange)\n"
            "  OUTDIR/compare.txt  the resolved options\n",
};

int bk_cmd_compare(int argc, char **argv) { return bk_cli_main(&compare_spec, argc, argv); }
