/* calibrate_job: `buckle calibrate` below its flags: a recording in, its
 * calibration found on the first frames (camera/calib) out, as calib.ini
 * (the [camera] section `--calib` loads, a comment per value saying how it
 * was found) and calib.png (the first frame with what was found drawn on
 * it: clamp edges, clamp points, axis, tracked centre-line, scale bar). */
#ifndef BK_APP_CALIBRATE_JOB_H
#define BK_APP_CALIBRATE_JOB_H

#include <stddef.h>

#include "base/error.h"
#include "base/option.h"
#include "camera/calib.h"
#include "camera/camera.h"
#include "camera/recording.h"
#include "camera/track.h"

typedef struct bk_calibrate_job {
    const char *camera;     /* a recording: video, TIFF stack, image folder or image */
    bk_camera_select sel;   /* --from, --to, --every */
    const char *out;        /* calib.ini path (default calib.ini) */
    const char *picture;    /* the picture's path (default: out with .png for .ini) */
    bk_camera_calib calib;  /* what is given: --calib, --set, --scale, --insertion */
    bk_track_params par;    /* the tracker's, for the centre-line */
    double length_m;        /* m: --length, the filament's length; 0: not given */
    int scale_given;        /* camera.mm_per_px given (--scale, --set or --calib) */
    int insertion_given;    /* camera.clamp_insertion given */
    int polarity_given;     /* camera.polarity given other than auto */
    int rod_given;          /* camera.rod_side given (--set or --calib); else it is found */
    long n_frames;          /* --frames: first frames averaged for the insertion or scale */
    double marks_px[4];     /* --marks: two points (col,row pairs, px) ... */
    double marks_m;         /* m: ... this far apart; 0: no marks */
} bk_calibrate_job;

/* What a run found (for the tests and the summary line). */
typedef struct bk_calibrate_result {
    bk_calib_found found;   /* on the first frame */
    bk_camera_calib calib;  /* as written to calib.ini */
    double arc_px;          /* px: mean arc length between the edges over the frames used */
    size_t n_used;          /* frames used for arc_px */
    int rod_found;          /* the rod side was found on the first frame, not given */
    double rod_score;       /* with rod_found: how clearly (clamp contrasts between the sides) */
    double sizes_mm_per_px; /* mm/px: the scale the finder's and tracker's lengths (track.clamp_*,
                               track.search, ...) were converted to pixels with */
    double fixed_pt_px[2], moving_pt_px[2]; /* the clamp points on the first frame */
} bk_calibrate_result;

int bk_calibrate_job_init(bk_calibrate_job *a, bk_err *err);
/* [camera] and [track] of an INI file; notes which [camera] keys it gives. */
int bk_calibrate_job_calib(bk_calibrate_job *a, const char *path, bk_err *err);
/* "camera.KEY=VALUE" or "track.KEY=VALUE". */
int bk_calibrate_job_set(bk_calibrate_job *a, const char *assign, bk_err *err);
/* --scale (mm/px), --insertion and --length (lengths with their units). */
int bk_calibrate_job_scale(bk_calibrate_job *a, const char *v, bk_err *err);
int bk_calibrate_job_insertion(bk_calibrate_job *a, const char *v, bk_err *err);
int bk_calibrate_job_length(bk_calibrate_job *a, const char *v, bk_err *err);
/* --marks "COL,ROW;COL,ROW=LEN": two points in the image a known length apart. */
int bk_calibrate_job_marks(bk_calibrate_job *a, const char *v, bk_err *err);
size_t bk_calibrate_job_groups(bk_calibrate_job *a, bk_optgroup *g, size_t cap);
/* Finds, writes calib.ini and calib.png, prints one summary line; res may
 * be NULL. -1 with err classed. */
int bk_calibrate_job_run(bk_calibrate_job *a, bk_calibrate_result *res, bk_err *err);

#endif
