/* support_frames2: frames drawn from simulated beads (see
 * tests/support_frames2.h). The drawing itself is support_frames.c's. */
#include "support_frames2.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

void bk_sf2_defaults_small(bk_sf_params *p)
{
    bk_sf_defaults(p);
    p->height = 120;
    p->origin_row = 60;
}

double bk_sf2_beads_curve(double x_cm, const void *ctx)
{
    const bk_sf2_beads *b = ctx;
    double x = x_cm * 1e-2;
    size_t j = 0;
    while (j + 2 < b->n_beads && b->r_m[2 * j + 2] < x)
        j++;
    const double *p = &b->r_m[2 * j], *q = &b->r_m[2 * j + 2];
    double w = q[0] > p[0] ? (x - p[0]) / (q[0] - p[0]) : 0;
    return (p[1] + w * (q[1] - p[1])) * 1e2 + b->shift_cm;
}

void bk_sf2_calib(const bk_sf_params *sp, bk_camera_calib *cal)
{
    bk_camera_calib_defaults(cal, NULL);
    cal->mm_per_px = sp->mm_per_px;
    cal->clamp_col_px = sp->origin_col;
    cal->clamp_row_px = sp->origin_row;
    cal->axis_deg = sp->rot_deg;
    cal->polarity = sp->bright ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK;
}

int bk_sf2_track_beads(bk_sf_params *sp, bk_sf2_beads *b, bk_tracker *t, bk_track_frame *f,
                       bk_image *img)
{
    sp->curve = bk_sf2_beads_curve;
    sp->ctx = b;
    sp->x_end_cm = b->r_m[2 * (b->n_beads - 1)] * 1e2;
    bk_image local;
    bk_image *im = img ? img : &local;
    double *row = malloc((size_t)sp->width * sizeof *row);
    unsigned char *vis = malloc((size_t)sp->width);
    int rc = row && vis ? bk_sf_render(sp, im, row, vis) : -1;
    free(row);
    free(vis);
    if (rc)
        return -1;
    rc = bk_track_frame_alloc(f, (size_t)im->width, NULL);
    if (rc == 0)
        rc = bk_tracker_step(t, im, f, NULL);
    if (!img)
        bk_image_free(&local);
    return rc;
}

int bk_sf2_workdir(char *dir, size_t len, const char *tag)
{
    const char *keep = getenv("BUCKLE_SYNTH_DIR");
    if (keep && *keep) {
        if (mkdir(keep, 0777) != 0 && errno != EEXIST)
            return -1;
        snprintf(dir, len, "%s/%s", keep, tag);
        return mkdir(dir, 0777) == 0 || errno == EEXIST ? 1 : -1;
    }
    snprintf(dir, len, "/tmp/buckle-%s-XXXXXX", tag);
    return mkdtemp(dir) ? 0 : -1;
}
