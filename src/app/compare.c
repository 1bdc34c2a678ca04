/* compare: the camera job shared by `buckle compare` and `buckle fit-drag`
 * (see include/app/compare.h): loading order and option routing. */
#include "app/compare.h"

#include <string.h>

int bk_camjob_load(bk_camjob *j, const char *scene, bk_err *err)
{
    memset(j, 0, sizeof *j);
    if (bk_track_params_defaults(&j->track, err) || bk_fit_params_defaults(&j->fit, err))
        return -1;
    return bk_scene_load(&j->scene, scene, err);
}

int bk_camjob_calib_load(bk_camjob *j, const char *path, bk_err *err)
{
    if (bk_camera_calib_load(path, &j->scene.camera, err) ||
        bk_track_params_load(path, &j->track, err) || bk_fit_params_load(path, &j->fit, err))
        return -1;
    return 0;
}

/* [track] and [fit] only: the groups the job adds to its scene's. */
static size_t own_groups(bk_camjob *j, bk_optgroup *g, size_t cap)
{
    if (cap < 2) return 0;
    g[0] = (bk_optgroup){"track", bk_track_option_table, bk_track_option_count, j ? &j->track : NULL};
    g[1] = (bk_optgroup){"fit", bk_fit_option_table, bk_fit_option_count, j ? &j->fit : NULL};
    return 2;
}

size_t bk_camjob_groups(bk_camjob *j, bk_optgroup *g, size_t cap)
{
    size_t n = own_groups(j, g, cap);
    return n + bk_scene_groups(j ? &j->scene : NULL, g + n, cap - n);
}

int bk_camjob_set(bk_camjob *j, const char *assignment, bk_err *err)
{
    bk_optgroup g[2];
    size_t ng = own_groups(j, g, 2);
    for (size_t k = 0; k < ng; k++)
        if (strncmp(assignment, g[k].section, strlen(g[k].section)) == 0 && assignment[strlen(g[k].section)] == '.')
            return bk_optgroups_set(g, ng, assignment, err) < 0 ? -1 : 0;
    return bk_scene_set(&j->scene, assignment, err);
}

void bk_camjob_write(const bk_camjob *j, FILE *f)
{
    bk_scene_write(&j->scene, f);
    bk_optgroup g[2];
    bk_optgroups_write(f, g, own_groups((bk_camjob *)j, g, 2));
}
