/* fit_job: `buckle fit-drag` below its flags: the drag coefficient c fitted
 * to tracked relaxation frames, with its interval and the odd/even check. */
#ifndef BK_APP_FIT_JOB_H
#define BK_APP_FIT_JOB_H

#include "app/compare.h"

typedef struct bk_fit_job {
    bk_camjob cj;
    const char *scene, *camera, *out, *calib;
    double t0_s, t1_s;     /* the initial frame's time and the last frame used, s */
    int have_t0;
    long every;            /* track every K-th frame (1: all) */
    int fit_offset;        /* --fit-offset: fit camera.t_offset jointly with c */
} bk_fit_job;

int bk_fit_job_init(bk_fit_job *a);
int bk_fit_job_scene(bk_fit_job *a, const char *scene, bk_err *err);
int bk_fit_job_calib(bk_fit_job *a, const char *path, bk_err *err);
int bk_fit_job_run(bk_fit_job *a, bk_err *err);

#endif
