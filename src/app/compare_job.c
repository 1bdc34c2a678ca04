/* compare_job: `buckle compare` below its flags: camera frames against the
 * simulation of a scene at exactly the frames' times (dense output): the per-frame measures (distance, kappa of both restricted to the
 * same columns) into compare.csv, and the composed frames
 * compare/frame_NNNNN.png (render/compare). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/compare_job.h"
#include "app/compare.h"
#include "app/movie.h"
#include "base/outfile.h"
#include "app/run.h"
#include "base/util.h"
#include "camera/fit.h"
#include "io/ini.h"
#include "io/png.h"
#include "io/rundir.h"
#include "physics/analysis.h"
#include "physics/sim.h"
#include "render/compare.h"
#include "app/camera_summary.h"
#include "camera/recording.h"

int bk_compare_job_init(bk_compare_job *a, bk_err *err)
{
    memset(a, 0, sizeof *a);
    a->out = "out/compare";
    a->frames = 1;
    bk_camera_select_all(&a->sel);
    return bk_compare_opts_defaults(&a->draw, err);
}

int bk_compare_job_scene(bk_compare_job *a, const char *scene, bk_err *err)
{
    a->scene = scene;
    return bk_camjob_load(&a->cj, scene, err);
}

int bk_compare_job_calib(bk_compare_job *a, const char *path, bk_err *err)
{
    if (bk_camjob_calib_load(&a->cj, path, err)) return -1;
    return bk_ini_load_section(path, "compare", bk_compare_option_table, bk_compare_option_count, &a->draw, err);
}

int bk_compare_job_set(bk_compare_job *a, const char *assign, bk_err *err)
{
    if (strncmp(assign, "compare.", 8) != 0) return bk_camjob_set(&a->cj, assign, err);
    bk_optgroup g = {"compare", bk_compare_option_table, bk_compare_option_count, &a->draw};
    return bk_optgroups_set(&g, 1, assign, err) < 0 ? -1 : 0;
}


/* Per-frame work arrays, allocated once. */
typedef struct cmp_work {
    bk_sim *sim;
    bk_snapshot *snap;
    bk_tracker *tracker;
    bk_track_frame f;
    bk_compare *draw;
    uint8_t *rgb;
    double *pos, *sim_xy, *trk_poly, *trk_xy, *trk_pos;
    size_t nb, width;
    bk_movie *movie;   /* --movie, opened at the first frame (its size) */
} cmp_work;

static void cmp_work_free(cmp_work *w)
{
    bk_sim_free(w->sim);
    if (w->snap)
        bk_snapshot_free(w->snap);
    bk_tracker_free(w->tracker);
    bk_track_frame_free(&w->f);
    bk_compare_free(w->draw);
    free(w->rgb);
    free(w->pos);
    free(w->sim_xy);
    free(w->trk_poly);
    free(w->trk_xy);
    free(w->trk_pos);
}

static int cmp_work_alloc(const bk_compare_job *a, const bk_camjob *j, cmp_work *w, bk_err *err)
{
    memset(w, 0, sizeof *w);
    bk_model m;
    bk_protocol_params pp;
    bk_integ_opts io;
    double *r0;
    if (bk_run_setup(&j->scene, &m, &pp, &r0, &io, err))
        return -1;
    w->sim = bk_sim_alloc(&m, &pp, r0, j->scene.integ.method, &io, err);
    free(r0);
    if (!w->sim)
        return -1;
    w->nb = m.n_seg + 1;
    w->snap = bk_snapshot_alloc(w->nb);
    w->pos = malloc(w->nb * sizeof *w->pos);
    w->sim_xy = malloc(2 * w->nb * sizeof *w->sim_xy);
    w->tracker = bk_tracker_alloc(&j->scene.camera, &j->track, err);
    if (!w->tracker)
        return -1;
    if (!w->snap || !w->pos || !w->sim_xy)
        return bk_err_nomem(err, NULL);
    (void)a;
    return 0;
}

/* Buffers that depend on the image size, at the first frame. */
static int cmp_work_size(const bk_compare_job *a, cmp_work *w, const bk_image *img, bk_err *err)
{
    w->width = (size_t)img->width;
    if (bk_track_frame_alloc(&w->f, w->width, err))
        return -1;
    w->trk_poly = malloc(2 * w->width * sizeof *w->trk_poly);
    w->trk_xy = malloc(2 * w->width * sizeof *w->trk_xy);
    w->trk_pos = malloc(w->width * sizeof *w->trk_pos);
    if (!w->trk_poly || !w->trk_xy || !w->trk_pos)
        return bk_err_nomem(err, NULL);
    if (!a->frames && !a->movie)
        return 0;
    w->draw = bk_compare_alloc(&a->draw, img->width, img->height, err);
    if (!w->draw)
        return -1;
    w->rgb = malloc(3 * (size_t)bk_compare_width(w->draw) * (size_t)bk_compare_height(w->draw));
    return w->rgb ? 0 : bk_err_nomem(err, NULL);
}

typedef struct cmp_row {
    double rms_mm, max_mm;
    bk_kappa exp, sim;
    size_t n_trk_inflect;
} cmp_row;

/* kappa_sim L from the inflections inside [x_lo, x_hi] only; the
 * snapshot's inflection list is cut to the same ones (for the markers). */
static bk_kappa cmp_kappa_sim(cmp_work *w, const bk_camjob *j, double x_lo, double x_hi)
{
    size_t first, last;
    bk_protocol_interior(bk_sim_protocol(w->sim), &first, &last);
    const double *r = w->snap->r_m;
    size_t n = bk_inflections_find(r, w->nb, first, last, (bk_measure)j->track.measure,
                                   w->sim_xy, w->pos, w->nb);
    n = n > w->nb ? w->nb : n;
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (w->sim_xy[2 * i] >= x_lo && w->sim_xy[2 * i] <= x_hi) {
            w->pos[m] = w->pos[i];
            w->sim_xy[2 * m] = w->sim_xy[2 * i];
            w->sim_xy[2 * m + 1] = w->sim_xy[2 * i + 1];
            m++;
        }
    m = m > w->snap->cap_inflect ? w->snap->cap_inflect : m;
    memcpy(w->snap->inflect_m, w->sim_xy, 2 * m * sizeof *w->sim_xy);
    w->snap->n_inflect = m;
    return bk_kappa_from_positions(w->pos, m, bk_protocol_model(bk_sim_protocol(w->sim))->length_m);
}

/* The tracked curve's inflection points (for the markers): the smoothed
 * curve the tracker measured kappa_exp on, in m. */
static size_t cmp_track_inflections(cmp_work *w, const bk_camera_calib *c, const bk_camjob *j)
{
    size_t n = 0;
    for (size_t col = 0; col < w->width; col++)
        if (w->f.visible[col] && isfinite(w->f.y_smooth_px[col])) {
            double x, y;
            bk_camera_px_to_cm(c, (double)col, w->f.y_smooth_px[col], &x, &y);
            w->trk_poly[2 * n] = x * 1e-2;
            w->trk_poly[2 * n++ + 1] = y * 1e-2;
        }
    if (n < 3)
        return 0;
    size_t k = bk_inflections_find(w->trk_poly, n, 1, n - 2, (bk_measure)j->track.measure,
                                   w->trk_xy, w->trk_pos, w->width);
    return k > w->width ? w->width : k;
}

static int cmp_write_png(const bk_compare_job *a, cmp_work *w, size_t k, double t_s, bk_err *err)
{
    char path[1100], tval[64];
    snprintf(path, sizeof path, "%s/compare/frame_%05zu.png", a->out, k);
    snprintf(tval, sizeof tval, "%.9g", t_s);
    bk_png_text text[2] = {{"t", tval}, {"scene", a->scene}};
    bk_png_write_opts po = {.zlib_level = 1, .filter_none = 1};
    int W = bk_compare_width(w->draw), H = bk_compare_height(w->draw);
    return bk_png_write_rgb(path, w->rgb, W, H, 3 * (size_t)W, &po, text, 2, err);
}

/* One frame: track, simulate to its time, measure, draw. */
static int cmp_frame(const bk_compare_job *a, const bk_camjob *j, cmp_work *w, const bk_image *img,
                     double t_s, size_t k, cmp_row *row, bk_err *err)
{
    if (bk_tracker_step(w->tracker, img, &w->f, err))
        return -1;
    if (w->f.low_coverage) /* a comparison with a curve tracked over a few columns means nothing */
        return bk_err_set(err, "frame %zu: coverage %.2f %% is below track.min_coverage = %.2f %%; likely "
                          "cause: %s", k, 100 * w->f.coverage, 100 * j->track.min_coverage, w->f.cause);
    const double t_sim = t_s - j->scene.camera.t_offset_s; /* camera.t_offset: camera time at sim t = 0 */
    if (t_sim < bk_sim_time(w->sim))
        return bk_err_input(err, "frame time %g s is before the simulation's %g s (camera.t_offset = %g s)", t_s,
                            bk_sim_time(w->sim) + j->scene.camera.t_offset_s, j->scene.camera.t_offset_s);
    if (bk_sim_advance(w->sim, t_sim, err) != BK_INTEG_OK)
        return bk_err_prefix(err, "simulation");
    bk_sim_snapshot(w->sim, w->snap, 0, (bk_measure)j->track.measure);
    const bk_camera_calib *c = bk_tracker_calib(w->tracker);
    bk_fit_obs o;
    memset(row, 0, sizeof *row);
    row->exp = w->f.kappa;
    row->rms_mm = row->max_mm = NAN;
    row->sim = (bk_kappa){0, NAN, NAN, NAN};
    if (bk_fit_obs_from_track(&w->f, c, t_s, &o, NULL) == 0) {
        double mx;
        row->rms_mm = bk_fit_curve_distance(o.xy_m, o.n, w->snap->r_m, w->nb, &mx) * 1e3;
        row->max_mm = mx * 1e3;
        row->sim = cmp_kappa_sim(w, j, o.xy_m[0], o.xy_m[2 * o.n - 2]);
    }
    row->n_trk_inflect = cmp_track_inflections(w, c, j);
    int rc = 0;
    if (w->draw) {
        bk_compare_frame cf = {t_s, o.xy_m, o.n, w->trk_xy, row->n_trk_inflect,
                               row->exp.kappaL, row->exp.kappaL_se, w->snap, row->sim.kappaL,
                               row->sim.kappaL_se, row->rms_mm, row->max_mm};
        rc = bk_compare_draw(w->draw, img, c, &cf, err);
        if (rc == 0)
            rc = bk_compare_read_rgb(w->draw, w->rgb, err);
        if (rc == 0 && a->frames)
            rc = cmp_write_png(a, w, k, t_s, err);
        if (rc == 0 && w->movie && w->movie->pipe)
            rc = bk_movie_write_rgb(w->movie, w->rgb,
                                    3 * (size_t)bk_compare_width(w->draw) * (size_t)bk_compare_height(w->draw), err);
    }
    bk_fit_obs_free(&o);
    return rc;
}

/* The camera's rate, for the movie: camera.fps when given, else from the
 * frames' own times (the median interval, so a dropped frame does not
 * change it); a single frame plays at 1 frame/s. */
static double cmp_camera_rate(const bk_recording *rec, const bk_camera_calib *cal)
{
    if (cal->fps > 0) return cal->fps;
    size_t n = bk_recording_count(rec);
    if (n < 2) return 1;
    double *dt = malloc((n - 1) * sizeof *dt);
    if (!dt) return 1;
    for (size_t k = 0; k + 1 < n; k++) dt[k] = bk_recording_time(rec, k + 1) - bk_recording_time(rec, k);
    bk_sort_doubles(dt, n - 1);
    double med = dt[(n - 1) / 2];
    free(dt);
    return med > 0 ? 1.0 / med : 1;
}

static int run(const bk_compare_job *a, const bk_camjob *j, bk_err *err)
{
    bk_recording *rec = bk_recording_open(a->camera, &j->scene.camera, &a->sel, err);
    if (!rec)
        return -1;
    cmp_work w;
    int status = -1;
    char dir[1100];
    snprintf(dir, sizeof dir, "%s/compare", a->out);
    bk_outfile csv = {0};
    bk_frame fr = {0};
    bk_track_tally tally = {0};
    double rms2_sum = 0;
    size_t n_rms = 0;
    bk_movie mv = {0};
    size_t made = 0;
    if (cmp_work_alloc(a, j, &w, err) || bk_mkdir_p_made(a->frames ? dir : a->out, &made, err) ||
        bk_outfile_open(&csv, a->out, BK_RUNDIR_COMPARE, err))
        goto done;
    bk_rundir_header_write(csv.f, &bk_rundir_compare);
    for (size_t k = 0; k < bk_recording_count(rec); k++) {
        bk_image img;
        double t_s = bk_recording_time(rec, k);
        if (bk_recording_read(rec, k, &fr, err) || bk_frame_to_image(&fr, &img, err))
            goto done;
        cmp_row r;
        int rc = !w.width && cmp_work_size(a, &w, &img, err) ? -1 : 0;
        if (rc == 0 && a->movie && !w.movie) {
            rc = bk_movie_open(&mv, a->movie, bk_compare_width(w.draw), bk_compare_height(w.draw),
                               cmp_camera_rate(rec, &j->scene.camera), err);
            w.movie = &mv;
        }
        if (rc == 0 && img.width != (int)w.width)
            rc = bk_err_set(err, "%d px wide, the first frame %zu", img.width, w.width);
        if (rc == 0)
            rc = cmp_frame(a, j, &w, &img, t_s, k, &r, err);
        bk_image_free(&img);
        if (rc) {
            bk_err_prefix(err, bk_recording_frame_name(rec, k));
            goto done;
        }
        bk_track_tally_add(&tally, &w.f, k, t_s);
        if (isfinite(r.rms_mm)) {
            rms2_sum += r.rms_mm * r.rms_mm;
            n_rms++;
        }
        const double row[BK_COMPARE_NCOL] = {
            (double)k,           t_s,           r.rms_mm,      r.max_mm,
            r.exp.kappaL,        r.exp.kappaL_se, r.sim.kappaL, r.sim.kappaL_se,
            (double)r.exp.n_inflect, (double)r.sim.n_inflect, (double)w.f.n_tracked, w.f.coverage};
        bk_rundir_row_write(csv.f, &bk_rundir_compare, NULL, row);
    }
    if (bk_outfile_close(&csv, err))
        goto done;
    bk_outfile opt;
    if (bk_outfile_open(&opt, a->out, "compare.txt", err))
        goto done;
    fprintf(opt.f, "# buckle %s compare %s --camera %s\n", BUCKLE_VERSION, a->scene, a->camera);
    bk_camjob_write(j, opt.f);
    fprintf(opt.f, "\n[compare]\n");
    for (size_t i = 0; i < bk_compare_option_count; i++) {
        char v[300];
        bk_option_format(&bk_compare_option_table[i], &a->draw, v, sizeof v);
        fprintf(opt.f, "%-15s = %-22s ; %s\n", bk_compare_option_table[i].key, v,
                bk_compare_option_table[i].doc);
    }
    if (bk_outfile_close(&opt, err))
        goto done;
    status = 0;
    char extra[128];
    snprintf(extra, sizeof extra, "tracked to simulated RMS distance %.4g mm",
             n_rms ? sqrt(rms2_sum / (double)n_rms) : NAN);
    bk_track_tally_print(&tally, "buckle compare", extra, a->out, stdout);
done:
    {
        bk_err e2;
        if (bk_movie_close(&mv, status == 0, &e2) < 0 && status == 0) {
            *err = e2;
            status = -1;
        }
    }
    if (status == 0 && a->movie)
        printf("buckle compare: movie %s\n", a->movie);
    bk_outfile_discard(&csv);
    if (status != 0)   /* stopped before its first frame's outputs: no folder it made is left */
        bk_mkdir_undo(a->frames ? dir : a->out, made);
    cmp_work_free(&w);
    bk_frame_free(&fr);
    bk_recording_close(rec);
    return status;
}

int bk_compare_job_run(bk_compare_job *a, bk_err *err)
{
    if (!a->camera) return bk_err_input(err, "--camera REC is required");
    if (bk_scene_validate(&a->cj.scene, err)) return -1;
    if (a->movie) { /* before any frame is read: exit 2 in under a second */
        char msg[1400];
        if (bk_movie_check(a->movie, 25, msg, sizeof msg) < 0) return bk_err_input(err, "--movie %s", msg);
    }
    /* one tension scale for every frame, the run's (as `buckle run` colours
     * its frames): the scene's render.force_max, else the largest |T| over
     * the run's outputs, from a physics-only pass before the first frame */
    if (a->draw.force_colour && !(a->draw.force_max_N > 0)) {
        if (a->cj.scene.render.force_max_N > 0) a->draw.force_max_N = a->cj.scene.render.force_max_N;
        else if (bk_run_tension_max(&a->cj.scene, &a->draw.force_max_N, err) < 0) return -1;
    }
    return run(a, &a->cj, err);
}
