/* cmd_track: `buckle track`, the command-line face of app/track_job. */
#include <stddef.h>
#include <stdio.h>

#include "app/track_job.h"
#include "cli/commands.h"
#include "cli/flags.h"

#define J ((bk_track_job *)j)
static int calib(void *j, const char *v, bk_err *e) { return bk_track_job_calib(J, v, e); }
static int seed(void *j, const char *v, bk_err *e) { return bk_track_job_seed(J, v, e); }
static int smooth(void *j, const char *v, bk_err *e) { return bk_track_job_smooth(J, v, e); }
static int sweep(void *j, const char *v, bk_err *e) { return bk_track_job_sweep(J, v, e); }
static int set(void *j, const char *v, bk_err *e) { return bk_track_job_set(J, v, e); }
static int keep_going(void *j, const char *v, bk_err *e) { (void)v; (void)e; J->keep_going = 1; return 0; }
static size_t groups(void *j, bk_optgroup *g, size_t cap) { return bk_track_job_groups(J, g, cap); }
static int init(void *j, bk_err *e) { return bk_track_job_init(J, e); }
static int run(void *j, const bk_cli_call *call, bk_err *e) { (void)call; return bk_track_job_run(J, e); }
static void fini(void *j) { bk_track_job_free(J); }
#undef J

static const bk_flag flags[] = {
    BK_CLI_RECORDING_FLAGS(bk_track_job, sel, calib.strict),
    {"--keep-going", NULL, NULL, keep_going,
     "a frame tracked over less than track.min_coverage of its columns (default 90 %) is\n"
     "marked (status low_coverage in tracked.csv, a warning) instead of stopping the run", 0, 0, 0},
    {"--calib", NULL, "FILE", calib, "INI file with sections [camera] and [track] (a scene works);\n"
                                     "read before the other flags, which override it", 1, 0, 0},
    {"--seed", NULL, "x,y;x,y;...", seed, "seed polyline in pixels (col,row) of the first frame, each point on it;\n"
                                          "default: start at the fixed clamp along the axis", 0, 0, 0},
    {"--smooth", NULL, "LEN|auto", smooth,
     "smoothing sigma before the inflection search (e.g. 0.7cm, 0 = none); auto (default):\n"
     "the smallest sigma from 0.3 cm up (x1.25 steps) whose inflection count holds for two more steps", 0, 0, 0},
    {"--smooth-sweep", NULL, "L1,L2,...", sweep, "smoothings for kappa_smoothing.csv, each with its unit\n"
                                                 "(default 0,3mm,5mm,7mm,1cm,1.5cm; bare numbers are metres)", 0, 0, 0},
    {"--out", "-o", "OUTDIR", NULL, "output directory (default out/track)", 0, 0, offsetof(bk_track_job, out)},
};

static const bk_command_spec spec = {
    .name = "track",
    .synopsis = "--camera REC [--from T0] [--to T1] [--every K] [--strict] [--keep-going]\n"
                "                    [--calib FILE.ini] [--seed x,y;x,y;...] [--smooth LEN]\n"
                "                    [--smooth-sweep L1,L2,...]"
                " [--set SECTION.KEY=VALUE] [-o OUTDIR]",
    .about = "Tracks the filament in camera frames (any recording, 8 to 16 bits): per pixel\n"
             "column, the extremum of the transverse intensity profile on a locally linear\n"
             "background, refined by a Gaussian fit (parabola on log-intensity); then the\n"
             "centre-line is a local cubic fitted to all the columns (track.curve); each frame\n"
             "starts from the previous one. Also finds the moving clamp in every frame.\n"
             "Lengths in [track] are on the object (mm), turned into pixels by camera.mm_per_px.\n"
             "A frame below track.min_coverage stops the run with exit status 1 and the likely\n"
             "cause (outputs up to that frame are whole; track.txt says why).",
    BK_CLI_JOB(bk_track_job, init, run, fini),
    BK_CLI_FLAGS(flags),
    .set = set,
    .groups = groups,
    .tail = "outputs (each written to NAME.tmp, then renamed):\n"
            "  OUTDIR/tracked/frame_NNNNN.csv  x_px,y_px,x_cm,y_cm,visible,y_smooth_cm,y_col_px per\n"
            "      column (y_px: the fitted centre-line; y_col_px: the column's own fit)\n"
            "      (y up, origin at the fixed clamp's filament end; NaN where not tracked)\n"
            "  OUTDIR/tracked.csv   frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,piston_v_cm_s,\n"
            "      kappaL,kappaL_se,kappaL_sd,n_inflect,smooth_cm,coverage,n_tracked,n_expected,\n"
            "      edge_x_px,edge_y_px,status,file (clamp_*: the moving clamp POINT,\n"
            "      camera.clamp_insertion inside edge_*, the moving clamp's inner edge; status:\n"
            "      ok | low_coverage)\n"
            "  OUTDIR/trajectory.csv  t_s,disp_m: the moving clamp point's displacement since the first\n"
            "      frame, for protocol.kind = trajectory\n"
            "  OUTDIR/kappa_smoothing.csv  frame,t_s,smooth_cm,kappaL,kappaL_se,n_inflect\n"
            "  OUTDIR/track.txt     the resolved options\n",
};

int bk_cmd_track(int argc, char **argv) { return bk_cli_main(&spec, argc, argv); }
