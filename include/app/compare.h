/* compare: what `buckle compare` and `buckle fit-drag` share: a camera job
 * (the scene, whose [camera] section is the calibration, plus the tracker's
 * and the fit's options), loaded from the scene, a --calib file and --set
 * overrides in that order, and the simulation setup it implies. */
#ifndef BK_APP_COMPARE_H
#define BK_APP_COMPARE_H

#include <stdio.h>

#include "app/scene.h"
#include "camera/fit.h"
#include "camera/track.h"
#include "physics/integrate.h"
#include "physics/model.h"
#include "physics/protocol.h"

typedef struct bk_camjob {
    bk_scene scene;          /* scene.camera is the calibration */
    bk_track_params track;   /* [track] of the --calib file */
    bk_fit_params fit;       /* [fit] of the --calib file */
} bk_camjob;

/* Defaults, then the scene (a preset or a file). */
int bk_camjob_load(bk_camjob *j, const char *scene, bk_err *err);
/* Sections [camera], [track] and [fit] of an INI file over the job. */
int bk_camjob_calib_load(bk_camjob *j, const char *path, bk_err *err);
/* One override "section.key=value": track.* and fit.* here, the rest
 * (camera.* included) through the scene. */
int bk_camjob_set(bk_camjob *j, const char *assignment, bk_err *err);
/* The resolved options, INI style, with units and docs. */
void bk_camjob_write(const bk_camjob *j, FILE *f);
/* [track] and [fit], then the scene's groups ([camera] among them), for
 * --help and suggestions (j may be NULL). */
size_t bk_camjob_groups(bk_camjob *j, bk_optgroup *g, size_t cap);

#endif
