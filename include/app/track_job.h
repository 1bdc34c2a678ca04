/* track_job: `buckle track` below its flags: camera frames in, tracked
 * centre-lines, clamp positions, kappa_exp and the resolved options out. */
#ifndef BK_APP_TRACK_JOB_H
#define BK_APP_TRACK_JOB_H

#include <stddef.h>

#include "base/error.h"
#include "base/option.h"
#include "camera/camera.h"
#include "camera/recording.h"
#include "camera/track.h"

#define BK_TRACK_MAX_SWEEP 32

typedef struct bk_track_job {
    const char *camera;  /* a recording: video, TIFF stack, image folder or image */
    bk_camera_select sel; /* --from, --to, --every */
    const char *out;     /* output folder */
    bk_camera_calib calib;
    bk_track_params par;
    double *seed;        /* col,row pairs, px */
    size_t n_seed;
    double sweep_m[BK_TRACK_MAX_SWEEP];  /* smoothings of kappa_smoothing.csv, m */
    size_t n_sweep;
    int keep_going;      /* bool: a frame below track.min_coverage is marked, not an error */
} bk_track_job;

int bk_track_job_init(bk_track_job *a, bk_err *err);
/* [camera] and [track] of an INI file. */
int bk_track_job_calib(bk_track_job *a, const char *path, bk_err *err);
/* "camera.KEY=VALUE" or "track.KEY=VALUE". */
int bk_track_job_set(bk_track_job *a, const char *assign, bk_err *err);
/* "x,y;x,y;..." seed polyline, px. */
int bk_track_job_seed(bk_track_job *a, const char *text, bk_err *err);
/* A length with its unit, or "auto". */
int bk_track_job_smooth(bk_track_job *a, const char *val, bk_err *err);
/* "L1,L2,..." lengths with their units. */
int bk_track_job_sweep(bk_track_job *a, const char *text, bk_err *err);
/* [camera] and [track] as option groups (a may be NULL for --help). */
size_t bk_track_job_groups(bk_track_job *a, bk_optgroup *g, size_t cap);
/* Tracks every frame; -1 with err classed (bad frames are bad input). A
 * frame below track.min_coverage stops the run (class BK_ERR_RUN, exit 1)
 * after writing whole outputs up to it, unless keep_going. */
int bk_track_job_run(bk_track_job *a, bk_err *err);
void bk_track_job_free(bk_track_job *a);

#endif
