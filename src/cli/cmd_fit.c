/* cmd_fit: `buckle fit-drag`, the command-line face of app/fit_job: the
 * drag coefficient fitted to tracked relaxation frames. */
#include <stddef.h>
#include <stdio.h>

#include "app/fit_job.h"
#include "cli/commands.h"
#include "cli/flags.h"

#define F ((bk_fit_job *)j)
static int f_scene(void *j, const char *v, bk_err *e) { return bk_fit_job_scene(F, v, e); }
static int f_calib(void *j, const char *v, bk_err *e) { return bk_fit_job_calib(F, v, e); }
static int f_set(void *j, const char *v, bk_err *e) { return bk_camjob_set(&F->cj, v, e); }
static int f_from(void *j, const char *v, bk_err *e) { F->have_t0 = 1; return bk_unit_parse(v, "s", &F->t0_s, e); }
static int f_to(void *j, const char *v, bk_err *e) { return bk_unit_parse(v, "s", &F->t1_s, e); }
static int f_every(void *j, const char *v, bk_err *e) { return bk_cli_long(v, 1, 1000000, &F->every, e); }
static int f_offset(void *j, const char *v, bk_err *e) { (void)v; (void)e; F->fit_offset = 1; return 0; }
static size_t f_groups(void *j, bk_optgroup *g, size_t cap) { return bk_camjob_groups(j ? &F->cj : NULL, g, cap); }
static int f_init(void *j, bk_err *e) { (void)e; bk_fit_job_init(F); return 0; }
static int f_run(void *j, const bk_cli_call *call, bk_err *e) { (void)call; return bk_fit_job_run(F, e); }
#undef F

static const bk_flag fit_flags[] = {
    {"--camera", NULL, "REC", NULL, BK_CLI_CAMERA_DOC, 0, 0, offsetof(bk_fit_job, camera)},
    {"--from", NULL, "T0", f_from, "time of the initial frame (the piston has stopped), e.g. 2s (required); with a\n"
                                   "driven scene, the first frame used", 0, 0, 0},
    {"--to", NULL, "T1", f_to, "last frame time used (default: all); later frames are not read", 0, 0, 0},
    {"--every", NULL, "K", f_every, "track every K-th frame only", 0, 0, 0},
    {"--fit-offset", NULL, NULL, f_offset, "fit camera.t_offset (the camera time at the simulation's t = 0)\n"
                                            "jointly with c; the scene drives the simulation", 0, 0, 0},
    {"--strict", NULL, NULL, NULL, "frames the times file does not list are an error", 0, 0,
     offsetof(bk_fit_job, cj.scene.camera.strict)},
    {"--calib", NULL, "FILE", f_calib, "INI with [camera], [track] and [fit] sections; read before the\n"
                                       "other flags, which override it", 1, 0, 0},
    {"--out", "-o", "OUTDIR", NULL, "output directory (default out/fit-drag)", 0, 0, offsetof(bk_fit_job, out)},
};

static const bk_command_spec fit_spec = {
    .name = "fit-drag",
    .synopsis = "SCENE --camera REC --from T0 [--to T1] [--every K] [--fit-offset] [--strict] [--calib FILE]\n"
                "                       [--set SECTION.KEY=VALUE]... [-o OUTDIR]",
    .about = "Fits the drag coefficient c to the relaxation seen in camera frames, as in the\n"
             "paper: tracks the frames, takes the tracked shape at T0 (the frame nearest it) as\n"
             "the initial shape, relaxes it with both ends held for trial c, and minimises over\n"
             "log c (GSL Brent) the RMS perpendicular distance from the tracked columns of the\n"
             "frames after T0 (up to T1) to the simulated filament at the same times. The\n"
             "filament (N, width, thickness, E), the clamp scheme and the integrator come from\n"
             "SCENE (a scene file or preset); the rest length is the T0 shape's own length.\n"
             "\n"
             "Uncertainty interval: the c where D(c)^2 <= D_min^2 + fit.sigma^2 / n_frames (a frame\n"
             "is one measurement with the tracking error fit.sigma). The fit is repeated on the\n"
             "odd and the even frames after T0, which should agree within their intervals.\n"
             "\n"
             "Driven fit: with protocol.kind = trajectory, or with --fit-offset, the scene itself\n"
             "is simulated (its initial shape, e.g. initial.shape = tracked, and its protocol, e.g.\n"
             "the measured piston trajectory) from camera time camera.t_offset, and every frame in\n"
             "[T0, T1] is compared, compression and relaxation alike. --fit-offset fits the offset\n"
             "with c (Gauss-Newton, starting at camera.t_offset and the scene's c).\n"
             "\n"
             "Discretisation (fit.richardson, on by default): the fit is repeated with 2N segments\n"
             "and extrapolated in N (order 2); the interval widens by the extrapolation's correction.",
    BK_CLI_JOB(bk_fit_job, f_init, f_run, NULL),
    BK_CLI_FLAGS(fit_flags),
    .positional = "SCENE",
    .max_positional = 1,
    .positional_apply = f_scene,
    .set = f_set,
    .groups = f_groups,
    .tail = "outputs (written whole):\n"
            "  OUTDIR/fit.txt         c in N s/m^2 and dyn s/cm^2, interval, frames, subsets, options\n"
            "  OUTDIR/distance.csv    c_Ns_m2,c_dyn_s_cm2,D_all_mm,D_odd_mm,D_even_mm (the grid)\n"
            "  OUTDIR/fit_frames.csv  frame,t_s,subset,rms_mm,max_mm at the optimum\n",
};

int bk_cmd_fit_drag(int argc, char **argv) { return bk_cli_main(&fit_spec, argc, argv); }
