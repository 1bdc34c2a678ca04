/* cmd_calibrate: `buckle calibrate`, the command-line face of app/calibrate_job. */
#include <stddef.h>
#include <stdio.h>

#include "app/calibrate_job.h"
#include "cli/commands.h"
#include "cli/flags.h"

#define J ((bk_calibrate_job *)j)
static int calib(void *j, const char *v, bk_err *e) { return bk_calibrate_job_calib(J, v, e); }
static int set(void *j, const char *v, bk_err *e) { return bk_calibrate_job_set(J, v, e); }
static int scale(void *j, const char *v, bk_err *e) { return bk_calibrate_job_scale(J, v, e); }
static int insertion(void *j, const char *v, bk_err *e) { return bk_calibrate_job_insertion(J, v, e); }
static int length(void *j, const char *v, bk_err *e) { return bk_calibrate_job_length(J, v, e); }
static int marks(void *j, const char *v, bk_err *e) { return bk_calibrate_job_marks(J, v, e); }
static int frames(void *j, const char *v, bk_err *e) { return bk_cli_long(v, 1, 1000, &J->n_frames, e); }
static size_t groups(void *j, bk_optgroup *g, size_t cap) { return bk_calibrate_job_groups(J, g, cap); }
static int init(void *j, bk_err *e) { return bk_calibrate_job_init(J, e); }
static int run(void *j, const bk_cli_call *call, bk_err *e) { (void)call; return bk_calibrate_job_run(J, NULL, e); }
#undef J

static const bk_flag flags[] = {
    BK_CLI_RECORDING_FLAGS(bk_calibrate_job, sel, calib.strict),
    {"--scale", NULL, "MM_PER_PX", scale, "image scale in mm/px, when known (else derived from\n"
                                          "--length and --insertion, or the default 0.63)", 0, 0, 0},
    {"--insertion", NULL, "LEN", insertion,
     "how deep the filament's ends sit inside the clamps, from\n"
     "their inner edges (e.g. 2mm); the clamp points are this far\n"
     "inside the edges", 0, 0, 0},
    {"--length", NULL, "LEN", length,
     "the filament's length (e.g. 29cm): with the scale it gives\n"
     "the insertion, with the insertion the scale (from the\n"
     "centre-line's arc length between the clamp edges)", 0, 0, 0},
    {"--marks", NULL, "C,R;C,R=LEN", marks,
     "two points marked in the image (col,row px, e.g. ruler\n"
     "ticks) LEN apart (e.g. 10cm): the scale, when --scale is\n"
     "not given", 0, 0, 0},
    {"--frames", NULL, "K", frames, "average that arc length over the first K frames (default 1)", 0, 0, 0},
    {"--calib", NULL, "FILE", calib, "INI file with what is known already ([camera], [track]);\n"
                                     "read before the other flags, which override it", 1, 0, 0},
    {"--picture", NULL, "FILE", NULL, "the picture of what was found (default: the -o file with\n"
                                      ".png for .ini, calib.png)", 0, 0, offsetof(bk_calibrate_job, picture)},
    {"--out", "-o", "FILE", NULL, "the calibration written (default calib.ini)", 0, 0,
     offsetof(bk_calibrate_job, out)},
};

static const bk_command_spec spec = {
    .name = "calibrate",
    .synopsis = "--camera REC [--scale MM_PER_PX | --marks C,R;C,R=LEN] [--insertion LEN] [--length LEN]\n"
                "                    [--frames K] [--from T0] [--to T1] [--every K] [--calib FILE.ini]\n"
                "                    [--set SECTION.KEY=VALUE] [--picture FILE.png] [-o FILE.ini]",
    .about = "Finds the camera calibration in the recording's first frame: the polarity, the\n"
             "side the rod leaves the image (unless camera.rod_side is given), the\n"
             "clamps and the line where the filament enters each one (its inner edge, to\n"
             "sub-pixel), the axis through the clamps, the clamp points --insertion inside the\n"
             "edges (or the insertion from --length), the scale when not given, and the times.\n"
             "Writes them as the [camera] section that --calib loads, with a comment per value\n"
             "on how it was found, and a picture of them drawn on the first frame. The\n"
             "finder's sizes (track.clamp_*) are lengths, turned into pixels with the scale:\n"
             "given, from --marks, or (from --length) a first pass at camera.mm_per_px and a\n"
             "second at the derived scale when that is 2 % off.",
    BK_CLI_JOB(bk_calibrate_job, init, run, NULL),
    BK_CLI_FLAGS(flags),
    .set = set,
    .groups = groups,
    .tail = "outputs (each written to NAME.tmp, then renamed):\n"
            "  FILE.ini   [camera]: mm_per_px, polarity, rod_side, axis_deg, clamp_edge_fixed_col/row,\n"
            "             clamp_edge_moving_col/row (px), clamp_insertion (mm), clamp_col/row (the fixed\n"
            "             clamp point, px), and times_file or fps when given\n"
            "  FILE.png   the first frame: axis (cyan, dashed), clamp edges (red), clamp points (green),\n"
            "             tracked centre-line (magenta), scale bar with 1 cm ticks (yellow)\n",
};

int bk_cmd_calibrate(int argc, char **argv) { return bk_cli_main(&spec, argc, argv); }
