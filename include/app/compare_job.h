/* compare_job: `buckle compare` below its flags: the scene simulated at the
 * camera frames' times, tracked frames against it, compare.csv, composed
 * frames and compare.txt. */
#ifndef BK_APP_COMPARE_JOB_H
#define BK_APP_COMPARE_JOB_H

#include "app/compare.h"
#include "camera/recording.h"
#include "render/compare.h"

typedef struct bk_compare_job {
    bk_camjob cj;          /* scene, calibration, tracker and fit options */
    const char *scene, *camera, *out;
    int frames;            /* composed frames (PNG) as well as compare.csv */
    const char *movie;     /* --movie: the composed frames as a movie at the camera's rate, or NULL */
    bk_compare_opts draw;  /* [compare] */
    bk_camera_select sel;  /* --from, --to, --every */
} bk_compare_job;

int bk_compare_job_init(bk_compare_job *a, bk_err *err);
int bk_compare_job_scene(bk_compare_job *a, const char *scene, bk_err *err);
/* [camera], [track], [fit] and [compare] of an INI file. */
int bk_compare_job_calib(bk_compare_job *a, const char *path, bk_err *err);
/* compare.KEY=VALUE here, the rest through the camera job. */
int bk_compare_job_set(bk_compare_job *a, const char *assign, bk_err *err);
int bk_compare_job_run(bk_compare_job *a, bk_err *err);

#endif
