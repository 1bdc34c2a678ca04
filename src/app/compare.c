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

/* KEY of "SECTION.KEY=VALUE" into key[len]; the value after '='. */
static const char *split_key(const char *assign, char *key, size_t len)
{
    const char *dot = strchr(assign, '.'), *eq = strchr(assign, '=');
    if (!dot || !eq || eq < dot || (size_t)(eq - dot - 1) >= len)
        return NULL;
    memcpy(key, dot + 1, (size_t)(eq - dot - 1));
    key[eq - dot - 1] = 0;
    return eq + 1;
}

int bk_camjob_set(bk_camjob *j, const char *assignment, bk_err *err)
{
    char key[128];
    const char *val = split_key(assignment, key, sizeof key);
    if (!val)
        return bk_err_set(err, "--set expects SECTION.KEY=VALUE, got \"%s\"", assignment);
    if (strncmp(assignment, "track.", 6) == 0)
        return bk_track_params_set(&j->track, key, val, err);
    if (strncmp(assignment, "fit.", 4) == 0)
        return bk_fit_params_set(&j->fit, key, val, err);
    return bk_scene_set(&j->scene, assignment, err);
}

static void write_table(FILE *f, const bk_option *t, size_t n, const void *base)
{
    fprintf(f, "\n[%s]\n", t[0].section);
    for (size_t i = 0; i < n; i++) {
        char v[300];
        bk_option_format(&t[i], base, v, sizeof v);
        fprintf(f, "%-15s = %-22s ; [%s] %s\n", t[i].key, v, t[i].unit, t[i].doc);
    }
}

void bk_camjob_write(const bk_camjob *j, FILE *f)
{
    bk_scene_write(&j->scene, f);
    write_table(f, bk_track_option_table, bk_track_option_count, &j->track);
    write_table(f, bk_fit_option_table, bk_fit_option_count, &j->fit);
}

void bk_camjob_usage_options(FILE *f)
{
    const bk_option *tabs[2] = {bk_track_option_table, bk_fit_option_table};
    size_t ns[2] = {bk_track_option_count, bk_fit_option_count};
    for (int t = 0; t < 2; t++)
        for (size_t i = 0; i < ns[t]; i++) {
            const bk_option *o = &tabs[t][i];
            char name[64];
            snprintf(name, sizeof name, "%s.%s", o->section, o->key);
            fprintf(f, "  %-24s %-7s %-14s %s\n", name, *o->unit ? o->unit : "-",
                    *o->def ? o->def : "\"\"", o->doc);
        }
}
