/* scene_limits: requests that are legal one option at a time but make no
 * physical sense together, or would take hours or gigabytes without being
 * asked for, are bad input (exit 2) before the run (issue 12, finding 10).
 * Each limit is an option or a documented constant:
 *  - a constant load beyond 10 % of the stretching stiffness EA (the model
 *    is a nearly inextensible filament: load_ratio = 1e9 moved the clamp
 *    114 m on a 0.29 m filament, load = -1e9 N stretched it to 290 km);
 *  - more output rows than output.max_rows, more frames than
 *    frames.max_frames, frames larger than frames.max_pixels;
 *  - an explicit GSL stepper (gsl-rk8pd, gsl-rkf45) without
 *    integrator.wall_cap: on this stiff problem it reached 5.6 % of the
 *    default scene in 90 s.
 * run.c adds a run-time backstop: the moving end leaving a box of
 * BK_SCENE_BOX_L lengths around the fixed clamp stops the run. */
#include "app/scene.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "physics/protocol.h"

#define MAX_LOAD_OVER_EA 0.1

int bk_scene_check_limits(const bk_scene *s, bk_err *err)
{
    char msg[600];
    double EA = s->filament.E_Pa * s->filament.width_m * s->filament.thickness_m;
    double EI = s->filament.E_Pa * s->filament.width_m * s->filament.thickness_m * s->filament.thickness_m * s->filament.thickness_m / 12.0;
    double Pc = 4.0 * M_PI * M_PI * EI / (s->filament.L_m * s->filament.L_m);
    if (s->proto.kind == BK_PROTO_LOAD) {
        int by_ratio = s->proto.load_ratio > 0.0;
        double P = by_ratio ? s->proto.load_ratio * Pc : s->proto.load_N;
        if (fabs(P) > MAX_LOAD_OVER_EA * EA) {
            snprintf(msg, sizeof msg,
                     "a load of %.4g N is %.3g EA (EA = %.4g N): beyond 10 %% axial strain this model of a nearly "
                     "inextensible filament means nothing; |load| <= %.4g N = %.4g P_c",
                     P, fabs(P) / EA, EA, MAX_LOAD_OVER_EA * EA, MAX_LOAD_OVER_EA * EA / Pc);
            return bk_scene_fail(s, "protocol", by_ratio ? "load_ratio" : "load", err, msg);
        }
    }
    double nlog = 0;
    if (s->log_per_decade > 0 && s->log_t_min_s < s->proto.t_end_s)
        nlog = ceil(log10(s->proto.t_end_s / s->log_t_min_s) * (double)s->log_per_decade) + 1;
    double rows = floor(s->proto.t_end_s * s->fps) + 1 + nlog;
    if (rows > (double)s->max_rows) {
        snprintf(msg, sizeof msg,
                 "t_end * fps = %.4g s * %.4g/s makes %.4g output rows, over output.max_rows = %ld (about %.3g MB of "
                 "forces.csv); raise output.max_rows to run it",
                 s->proto.t_end_s, s->fps, rows, s->max_rows, rows * 150e-6);
        return bk_scene_fail(s, "output", "fps", err, msg);
    }
    if (s->frames) {
        double frames = s->frames_at_s.n ? (double)s->frames_at_s.n : floor(s->proto.t_end_s * s->fps * s->slowmo) + 1;
        if (frames > (double)s->max_frames) {
            snprintf(msg, sizeof msg,
                     "t_end * fps * slowmo makes %.4g frames, over frames.max_frames = %ld; raise frames.max_frames, "
                     "or use frames.at or --no-frames",
                     frames, s->max_frames);
            return bk_scene_fail(s, s->slowmo != 1.0 ? "frames" : "output", s->slowmo != 1.0 ? "slowmo" : "fps",
                                 err, msg);
        }
        double w = round((double)s->render.width_px * s->render.zoom),
               h = round((double)s->render.height_px * s->render.zoom);
        if (w * h > (double)s->max_pixels) {
            snprintf(msg, sizeof msg,
                     "frames of %.0f x %.0f px (render.width * render.height * zoom^2) are over frames.max_pixels = "
                     "%ld; raise frames.max_pixels to render them",
                     w, h, s->max_pixels);
            return bk_scene_fail(s, "render", "zoom", err, msg);
        }
    }
    if ((!strcmp(s->integ.method, "gsl-rk8pd") || !strcmp(s->integ.method, "gsl-rkf45")) && s->integ.wall_cap_s <= 0.0) {
        snprintf(msg, sizeof msg,
                 "%s is an explicit stepper: on this stiff problem it takes hours (the default scene reached 5.6 %% "
                 "in 90 s); set integrator.wall_cap (s) to run it anyway",
                 s->integ.method);
        return bk_scene_fail(s, "integrator", "method", err, msg);
    }
    return 0;
}
