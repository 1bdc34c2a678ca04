/* test_calibrate: camera/calib and `buckle calibrate` against truths they
 * never see: the shared frames' JSON sidecars (filament ends, clamp
 * rectangles, axis; 0.63 mm/px, ends 2 mm inside each clamp) and this
 * suite's own frames, drawn here from their geometry (other clamp sizes,
 * insertions, positions, rotations, polarity, the rod on either side). */
#include <criterion/criterion.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "app/calibrate_job.h"
#include "base/warn.h"
#include "camera/calib.h"
#include "camera/recording.h"
#include "camera/track.h"
#include "io/png.h"
#include "support_capture.h"
#include "support_cli.h"
#include "support_files.h"
#include "support_frames.h"

/* ---- the shared frames ---- */


/* The sidecar's filament ends (col,row) of both clamps and its axis. */
typedef struct sidecar {
    double fixed[2], moving[2], axis_deg;
} sidecar;

static int json_pair(const char *buf, const char *obj, double v[2])
{
    const char *p = strstr(buf, obj);
    p = p ? strstr(p, "\"filament_end\"") : NULL;
    p = p ? strchr(p, '[') : NULL;
    return p && sscanf(p, "[ %lf , %lf", &v[0], &v[1]) == 2 ? 0 : -1;
}

static void read_sidecar(const char *path, sidecar *s)
{
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f, "cannot open %s", path);
    static char buf[16384];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    cr_assert_eq(json_pair(buf, "\"fixed_clamp_px\"", s->fixed), 0, "%s: fixed end", path);
    cr_assert_eq(json_pair(buf, "\"moving_clamp_px\"", s->moving), 0, "%s: moving end", path);
    const char *p = strstr(buf, "\"clamp_axis_deg\"");
    cr_assert(p && sscanf(strchr(p, ':') + 1, " %lf", &s->axis_deg) == 1, "%s: axis", path);
}

/* The frames of the manifest (first column), in its order. */
static size_t manifest(const char *dir, char names[64][64])
{
    char path[1100];
    snprintf(path, sizeof path, "%s/manifest.csv", dir);
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f, "cannot open %s", path);
    char line[1024];
    size_t n = 0;
    cr_assert_not_null(fgets(line, sizeof line, f));
    while (n < 64 && fgets(line, sizeof line, f)) {
        char *comma = strchr(line, ',');
        if (!comma || comma - line < 5)
            continue;
        *comma = 0;
        snprintf(names[n++], 64, "%.*s", (int)strlen(line) - 4, line); /* without .png */
    }
    fclose(f);
    return n;
}

static double dist2(const double a[2], const double b[2])
{
    return hypot(a[0] - b[0], a[1] - b[1]);
}

/* A calibrate job on the recording cam, writing ini. */
static void cal_job_start(bk_calibrate_job *job, const char *cam, const char *ini)
{
    bk_err err = {0};
    cr_assert_eq(bk_calibrate_job_init(job, &err), 0, "%s", err.msg);
    job->camera = cam;
    job->out = ini;
}

/* With camera.clamp_insertion = 2 mm given: on every frame, both clamp
 * points within 0.5 px of the sidecar's filament ends, and the edges 4.0 mm
 * (within 0.1 mm) closer together than the ends. */
Test(calibrate, shared_frames_points_and_edges)
{
    const char *dir = support_camera_data();
    if (!dir)
        cr_skip_test("camera-frames data not found (set BUCKLE_CAMERA_DATA)");
    static char names[64][64];
    size_t n = manifest(dir, names);
    cr_assert_geq(n, 39);
    const double s = 0.63, ins_px = 2.0 / s;
    double worst_pt = 0, worst_dd = 0, worst_ax = 0;
    for (size_t i = 0; i < n; i++) {
        char path[1200];
        sidecar sc;
        snprintf(path, sizeof path, "%s/%s.json", dir, names[i]);
        read_sidecar(path, &sc);
        snprintf(path, sizeof path, "%s/%s.png", dir, names[i]);
        bk_image img;
        bk_err err = {0};
        cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
        bk_calib_found f;
        cr_assert_eq(bk_calib_find(&img, BK_POLARITY_AUTO, BK_ROD_RIGHT, NULL, &f, &err), 0, "%s: %s",
                     names[i], err.msg);
        bk_image_free(&img);
        cr_expect_eq(f.polarity, BK_POLARITY_DARK, "%s: polarity", names[i]);
        cr_expect_geq(f.polarity_agree, 0.9, "%s: %.2f of the columns agree", names[i],
                      f.polarity_agree);
        double fp[2], mp[2];
        bk_calib_points(&f, ins_px, fp, mp);
        double ef = dist2(fp, sc.fixed), em = dist2(mp, sc.moving);
        cr_expect_lt(ef, 0.5, "%s: fixed clamp point (%.3f, %.3f), truth (%.3f, %.3f)", names[i],
                     fp[0], fp[1], sc.fixed[0], sc.fixed[1]);
        cr_expect_lt(em, 0.5, "%s: moving clamp point (%.3f, %.3f), truth (%.3f, %.3f)", names[i],
                     mp[0], mp[1], sc.moving[0], sc.moving[1]);
        double ends_mm = dist2(sc.fixed, sc.moving) * s, edges_mm = f.edge_dist_px * s;
        double dd = ends_mm - edges_mm - 4.0;
        cr_expect_lt(fabs(dd), 0.1, "%s: edges %.3f mm apart, ends %.3f mm: %.3f mm shorter",
                     names[i], edges_mm, ends_mm, ends_mm - edges_mm);
        cr_expect_lt(fabs(f.axis_deg - sc.axis_deg), 0.05, "%s: axis %.4f deg, truth %.4f",
                     names[i], f.axis_deg, sc.axis_deg);
        worst_pt = fmax(worst_pt, fmax(ef, em));
        worst_dd = fmax(worst_dd, fabs(dd));
        worst_ax = fmax(worst_ax, fabs(f.axis_deg - sc.axis_deg));
    }
    cr_log_info("shared frames (%zu): clamp points within %.3f px of the filament ends; edge-to-edge"
                " distance 4.0 mm shorter than the ends' within %.3f mm; axis within %.4f deg",
                n, worst_pt, worst_dd, worst_ax);
}

static char warned[4096];
static void keep_warning(void *ctx, const char *msg)
{
    (void)ctx;
    size_t l = strlen(warned);
    snprintf(warned + l, sizeof warned - l, "%s\n", msg);
}

static void tmpdir(char *dir, size_t len)
{
    snprintf(dir, len, "/tmp/buckle-calib-XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
}

/* Runs the job in-process with its output captured. */
static int run_job(bk_calibrate_job *job, bk_calibrate_result *res, bk_err *err)
{
    capture cap;
    warned[0] = 0;
    bk_warn_fn prev = bk_warn_set_handler(keep_warning, NULL);
    capture_begin(&cap);
    int rc = bk_calibrate_job_run(job, res, err);
    free(capture_end(&cap));
    bk_warn_set_handler(prev, NULL);
    return rc;
}

/* The d_seq recording with --length 29cm: the insertion derived from it is
 * 2.0 mm within 0.1 mm; calib.ini loads back with the calibration loader,
 * and tracking every frame with it holds both clamp points within 0.5 px of
 * the sidecars' filament ends. */
Test(calibrate, d_seq_length_gives_insertion)
{
    const char *dir = support_camera_data();
    if (!dir)
        cr_skip_test("camera-frames data not found (set BUCKLE_CAMERA_DATA)");
    char out[64], ini[128], png[128];
    tmpdir(out, sizeof out);
    /* into folders that do not exist yet, as `-o out/cal/calib.ini` on a fresh clone */
    snprintf(ini, sizeof ini, "%s/cal/sub/calib.ini", out);
    snprintf(png, sizeof png, "%s/cal/sub/calib.png", out);
    bk_calibrate_job job;
    bk_calibrate_result res;
    bk_err err = {0};
    cal_job_start(&job, dir, ini); /* its times.csv times the d_seq_* frames only */
    cr_assert_eq(bk_calibrate_job_scale(&job, "0.63", &err), 0, "%s", err.msg);
    cr_assert_eq(bk_calibrate_job_length(&job, "29cm", &err), 0, "%s", err.msg);
    cr_assert_eq(run_job(&job, &res, &err), 0, "%s", err.msg);
    double ins_mm = res.calib.clamp_insertion_m * 1e3;
    cr_expect_lt(fabs(ins_mm - 2.0), 0.1, "derived insertion %.4f mm, truth 2.0 mm", ins_mm);

    /* calib.ini through the loader that --calib uses. */
    bk_camera_calib c;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    cr_assert_eq(bk_camera_calib_load(ini, &c, &err), 0, "%s", err.msg);
    cr_expect_float_eq(c.clamp_insertion_m, res.calib.clamp_insertion_m, 1e-9);
    cr_expect_float_eq(c.clamp_col_px, res.calib.clamp_col_px, 1e-6);
    cr_expect_float_eq(c.edge_fixed_col_px, res.calib.edge_fixed_col_px, 1e-6);
    cr_expect_float_eq(c.mm_per_px, 0.63, 1e-12);
    cr_expect_eq(c.polarity, BK_POLARITY_DARK);
    bk_image pic;
    cr_assert_eq(bk_png_read(png, 1, &pic, &err), 0, "calib.png: %s", err.msg);
    cr_expect_eq(pic.width, 586);
    cr_expect_eq(pic.height, 278);
    bk_image_free(&pic);

    /* Every frame tracked with it: the fixed point is the calibration's,
     * the moving one the tracker's edge plus the insertion. */
    bk_track_params par;
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    warned[0] = 0;
    bk_warn_fn prev = bk_warn_set_handler(keep_warning, NULL);
    bk_recording *rec = bk_recording_open(dir, &c, NULL, &err);
    bk_warn_set_handler(prev, NULL);
    cr_assert_not_null(rec, "%s", err.msg);
    size_t n = bk_recording_count(rec);
    cr_assert_eq(n, 30);
    bk_tracker *t = bk_tracker_alloc(&c, &par, &err);
    cr_assert_not_null(t);
    bk_track_frame f = {0};
    bk_frame fr = {0};
    double worst = 0;
    for (size_t k = 0; k < n; k++) {
        cr_assert_eq(bk_recording_read(rec, k, &fr, &err), 0, "%s", err.msg);
        if (!f.width)
            cr_assert_eq(bk_track_frame_alloc(&f, (size_t)fr.width, &err), 0);
        cr_assert_eq(bk_tracker_step_frame(t, &fr, &f, &err), 0, "%s", err.msg);
        char path[1200];
        snprintf(path, sizeof path, "%s", bk_recording_frame_name(rec, k));
        snprintf(strrchr(path, '.'), 6, ".json");
        sidecar sc;
        read_sidecar(path, &sc);
        double ef = dist2(f.fixed_end_px, sc.fixed), em = dist2(f.moving_end_px, sc.moving);
        cr_expect_lt(ef, 0.5, "frame %zu: fixed point off by %.3f px", k, ef);
        cr_expect_lt(em, 0.5, "frame %zu: moving point (%.3f, %.3f), truth (%.3f, %.3f)", k,
                     f.moving_end_px[0], f.moving_end_px[1], sc.moving[0], sc.moving[1]);
        /* Edges and points stay apart: the insertion between them. */
        double gap = dist2(f.moving_edge_px, f.moving_end_px) * 0.63;
        cr_expect_lt(fabs(gap - ins_mm), 1e-6, "frame %zu: edge to point %.4f mm", k, gap);
        worst = fmax(worst, fmax(ef, em));
    }
    cr_log_info("d_seq with --length 29cm: derived insertion %.4f mm; tracked clamp points within"
                " %.3f px of the filament ends over %zu frames", ins_mm, worst, n);
    bk_frame_free(&fr);
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_recording_close(rec);
    bk_sf_rmtree(out);
}

/* ---- this suite's own frames ---- */

/* A straight or bumped filament between two clamps of any size, its ends
 * ins_px inside their inner edges, a rod beyond the moving clamp; drawn in
 * axis coordinates (u along the axis from the fixed end, v across, up),
 * supersampled 3 x 3, on a graded background with Gaussian noise. mirror
 * puts the rod on the left (the image flipped left to right). */
typedef struct synth {
    int w, h;
    double mm_per_px;
    double origin[2];      /* px: fixed clamp point (the filament's end) before mirroring */
    double rot_deg;        /* ccw, y up */
    double u_end_px;       /* px along the axis: the moving clamp point */
    double bump_px;        /* amplitude of bump (1 - cos 2 pi u/u_end)/2 */
    double clamp_w_px, clamp_h_px, ins_px, rod_px;
    int bright, mirror;
    double bg, noise;
    uint64_t seed;
    double line_sigma_px;  /* the line's Gaussian sigma; 0 means 1 px */
} synth;

static double sy_uniform(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return ((double)((*s * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
}

static double sy_line_px(const synth *p, double u)
{
    return p->bump_px * 0.5 * (1 - cos(2 * M_PI * u / p->u_end_px));
}

/* 1 inside a clamp or the rod, at axis coordinates (u, v) px. */
static int sy_in_clamp(const synth *p, double u, double v)
{
    double ue = p->u_end_px, cw = p->clamp_w_px, hh = p->clamp_h_px / 2, in = p->ins_px;
    return (fabs(v) <= hh && ((u >= in - cw && u <= in) || (u >= ue - in && u <= ue - in + cw))) ||
           (fabs(v) <= p->rod_px / 2 && u > ue - in + cw);
}

static void sy_axis(const synth *p, double x, double y, double *u, double *v)
{
    double a = p->rot_deg * M_PI / 180, xu = x - p->origin[0], yu = p->origin[1] - y;
    *u = cos(a) * xu + sin(a) * yu;
    *v = -sin(a) * xu + cos(a) * yu;
}

static void sy_render(const synth *p, bk_image *img)
{
    memset(img, 0, sizeof *img);
    img->width = p->w;
    img->height = p->h;
    img->lum = malloc((size_t)p->w * (size_t)p->h * sizeof *img->lum);
    cr_assert_not_null(img->lum);
    double ue = p->u_end_px, hh = p->clamp_h_px / 2;
    uint64_t rng = p->seed * 2654435761ull + 7;
    for (int r = 0; r < p->h; r++)
        for (int c = 0; c < p->w; c++) {
            /* The line, supersampled 3 x 3. */
            double sum = 0, u, v;
            for (int j = 0; j < 3; j++)
                for (int k = 0; k < 3; k++) {
                    sy_axis(p, c + (k + 0.5) / 3 - 0.5, r + (j + 0.5) / 3 - 0.5, &u, &v);
                    double dark = 0;
                    if (u >= 0 && u <= ue) {
                        double slope = p->bump_px * M_PI / ue * sin(2 * M_PI * u / ue);
                        double ls = p->line_sigma_px > 0 ? p->line_sigma_px : 1.0;
                        double d = (v - sy_line_px(p, u)) / sqrt(1 + slope * slope) / ls;
                        dark = 0.35 * exp(-0.5 * d * d);
                    }
                    sum += dark;
                }
            double line = sum / 9;
            /* The clamps and the rod by their area in the pixel (16 x 16
             * samples near them): a coarse grid would move their edges to
             * its sample positions. */
            sy_axis(p, c, r, &u, &v);
            double cov = sy_in_clamp(p, u, v);
            int near = fabs(v) <= hh + 2 && (fabs(u - p->ins_px) <= p->clamp_w_px + 2 ||
                                             u >= ue - p->ins_px - 2);
            if (near) {
                int in = 0;
                for (int j = 0; j < 16; j++)
                    for (int k = 0; k < 16; k++) {
                        sy_axis(p, c + (k + 0.5) / 16 - 0.5, r + (j + 0.5) / 16 - 0.5, &u, &v);
                        in += sy_in_clamp(p, u, v);
                    }
                cov = in / 256.0;
            }
            double dark = (1 - cov) * line + cov * 0.85;
            double bg = p->bg * (1 + 0.08 * (c - p->w / 2.0) / p->w - 0.05 * (r - p->h / 2.0) / p->h);
            double val = p->bright ? bg + (255 - bg) * dark : bg * (1 - dark);
            double g = sqrt(-2 * log(sy_uniform(&rng))) * cos(2 * M_PI * sy_uniform(&rng));
            double q = floor(val + p->noise * g + 0.5);
            q = q < 0 ? 0 : q > 255 ? 255 : q;
            int cc = p->mirror ? p->w - 1 - c : c;
            img->lum[(size_t)r * (size_t)p->w + (size_t)cc] = (float)(q / 255.0);
        }
}

/* The truth: clamp points and edges (px, after mirroring), the axis angle
 * in the calibration's convention, and the arc length between the edges. */
typedef struct sy_truth {
    double fixed_pt[2], moving_pt[2], fixed_edge[2], moving_edge[2], axis_deg, arc_edges_px;
} sy_truth;

static void sy_truth_of(const synth *p, sy_truth *t)
{
    double a = p->rot_deg * M_PI / 180, e[2] = {cos(a), -sin(a)};
    double o[2] = {p->origin[0], p->origin[1]};
    double pts[4][2] = {{o[0], o[1]},
                        {o[0] + p->u_end_px * e[0], o[1] + p->u_end_px * e[1]},
                        {o[0] + p->ins_px * e[0], o[1] + p->ins_px * e[1]},
                        {o[0] + (p->u_end_px - p->ins_px) * e[0], o[1] + (p->u_end_px - p->ins_px) * e[1]}};
    for (int i = 0; i < 4; i++)
        if (p->mirror)
            pts[i][0] = p->w - 1 - pts[i][0];
    memcpy(t->fixed_pt, pts[0], sizeof pts[0]);
    memcpy(t->moving_pt, pts[1], sizeof pts[1]);
    memcpy(t->fixed_edge, pts[2], sizeof pts[2]);
    memcpy(t->moving_edge, pts[3], sizeof pts[3]);
    t->axis_deg = p->rot_deg; /* the mirror image keeps the angle (camera/camera.h) */
    /* Arc length of the bump from edge to edge: Simpson's rule. */
    const int m = 20000;
    double u0 = p->ins_px, u1 = p->u_end_px - p->ins_px, hs = (u1 - u0) / m, sum = 0;
    for (int i = 0; i <= m; i++) {
        double u = u0 + i * hs;
        double sl = p->bump_px * M_PI / p->u_end_px * sin(2 * M_PI * u / p->u_end_px);
        double wgt = i == 0 || i == m ? 1 : i % 2 ? 4 : 2;
        sum += wgt * sqrt(1 + sl * sl);
    }
    t->arc_edges_px = sum * hs / 3;
}

static const synth cases[] = {
    /* small clamps, shallow insertion, off-centre, dark */
    {400, 180, 0.5, {40.3, 90.7}, 0.0, 300.0, 0.0, 10.0, 15.0, 3.0, 6.0, 0, 0, 190, 3, 11, 0},
    /* big clamps, deep insertion, tilted, bright on dark, a bump */
    {520, 240, 0.8, {70.6, 131.2}, -2.0, 380.0, 12.0, 16.0, 24.0, 5.0, 8.0, 1, 0, 50, 3, 12, 0},
    /* the rod on the left, tilted the other way, medium clamps */
    {480, 200, 0.63, {55.2, 95.4}, 1.5, 350.0, 6.0, 12.0, 19.0, 4.2, 7.0, 0, 1, 210, 3, 13, 0},
};
#define N_CASES (sizeof cases / sizeof cases[0])

/* On frames with other clamp sizes, insertions and positions: polarity,
 * axis, edges and points against the geometry they were drawn from. */
Test(calibrate, own_frames_edges_points_axis)
{
    for (size_t i = 0; i < N_CASES; i++) {
        const synth *p = &cases[i];
        bk_image img;
        sy_render(p, &img);
        sy_truth t;
        sy_truth_of(p, &t);
        bk_calib_found f;
        bk_err err = {0};
        cr_assert_eq(bk_calib_find(&img, BK_POLARITY_AUTO, p->mirror ? BK_ROD_LEFT : BK_ROD_RIGHT, NULL,
                                   &f, &err), 0, "case %zu: %s", i, err.msg);
        bk_image_free(&img);
        cr_expect_eq(f.polarity, p->bright ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK, "case %zu", i);
        cr_expect_lt(fabs(f.axis_deg - t.axis_deg), 0.05, "case %zu: axis %.4f, truth %.4f", i,
                     f.axis_deg, t.axis_deg);
        cr_expect_lt(dist2(f.fixed.edge_px, t.fixed_edge), 0.1, "case %zu: fixed edge (%.3f, %.3f),"
                     " truth (%.3f, %.3f)", i, f.fixed.edge_px[0], f.fixed.edge_px[1],
                     t.fixed_edge[0], t.fixed_edge[1]);
        cr_expect_lt(dist2(f.moving.edge_px, t.moving_edge), 0.1, "case %zu: moving edge (%.3f,"
                     " %.3f), truth (%.3f, %.3f)", i, f.moving.edge_px[0], f.moving.edge_px[1],
                     t.moving_edge[0], t.moving_edge[1]);
        double de = p->u_end_px - 2 * p->ins_px;
        cr_expect_lt(fabs(f.edge_dist_px - de) * p->mm_per_px, 0.1, "case %zu: edges %.3f px apart,"
                     " truth %.3f", i, f.edge_dist_px, de);
        cr_expect_lt(fabs(f.fixed.height_px - p->clamp_h_px), 0.3, "case %zu: clamp height %.3f", i,
                     f.fixed.height_px);
        double fp[2], mp[2];
        bk_calib_points(&f, p->ins_px, fp, mp);
        cr_expect_lt(dist2(fp, t.fixed_pt), 0.5, "case %zu: fixed point", i);
        cr_expect_lt(dist2(mp, t.moving_pt), 0.5, "case %zu: moving point", i);
        cr_log_info("own frame %zu: edges off by %.3f and %.3f px, points by %.3f and %.3f px, axis"
                    " by %.4f deg", i, dist2(f.fixed.edge_px, t.fixed_edge),
                    dist2(f.moving.edge_px, t.moving_edge), dist2(fp, t.fixed_pt),
                    dist2(mp, t.moving_pt), fabs(f.axis_deg - t.axis_deg));
    }
}

static void write_frame(const char *path, const bk_image *img)
{
    size_t np = (size_t)img->width * (size_t)img->height;
    uint16_t *g = malloc(np * sizeof *g);
    cr_assert_not_null(g);
    for (size_t i = 0; i < np; i++)
        g[i] = (uint16_t)lround(img->lum[i] * 65535.0);
    bk_err err = {0};
    bk_png_write_opts o = {.zlib_level = 1, .filter_none = 1};
    cr_assert_eq(bk_png_write_grey16(path, g, img->width, img->height, &o, NULL, 0, &err), 0,
                 "%s", err.msg);
    free(g);
}

/* The job on one of these frames: with the scale and a known length it
 * derives the insertion; with the insertion and the length, the scale. */
Test(calibrate, own_frames_length_gives_insertion_or_scale)
{
    char out[64], frame[128], ini[128];
    tmpdir(out, sizeof out);
    snprintf(frame, sizeof frame, "%s/frame.png", out);
    snprintf(ini, sizeof ini, "%s/calib.ini", out);
    for (size_t i = 0; i < N_CASES; i++) {
        const synth *p = &cases[i];
        bk_image img;
        sy_render(p, &img);
        write_frame(frame, &img);
        bk_image_free(&img);
        sy_truth t;
        sy_truth_of(p, &t);
        double s = p->mm_per_px, L_mm = (t.arc_edges_px + 2 * p->ins_px) * s;
        char len[64], scale[64], ins[64];
        snprintf(len, sizeof len, "%.9gmm", L_mm);
        snprintf(scale, sizeof scale, "%.9g", s);
        snprintf(ins, sizeof ins, "%.9gmm", p->ins_px * s);
        for (int mode = 0; mode < 2; mode++) {
            bk_calibrate_job job;
            bk_calibrate_result res;
            bk_err err = {0};
            cal_job_start(&job, frame, ini);
            job.calib.rod_side = p->mirror ? BK_ROD_LEFT : BK_ROD_RIGHT;
            cr_assert_eq(bk_calibrate_job_length(&job, len, &err), 0, "%s", err.msg);
            if (mode == 0)
                cr_assert_eq(bk_calibrate_job_scale(&job, scale, &err), 0, "%s", err.msg);
            else
                cr_assert_eq(bk_calibrate_job_insertion(&job, ins, &err), 0, "%s", err.msg);
            cr_assert_eq(run_job(&job, &res, &err), 0, "case %zu: %s", i, err.msg);
            if (mode == 0)
                cr_expect_lt(fabs(res.calib.clamp_insertion_m * 1e3 - p->ins_px * s), 0.1,
                             "case %zu: insertion %.4f mm, truth %.4f mm", i,
                             res.calib.clamp_insertion_m * 1e3, p->ins_px * s);
            else {
                cr_expect_lt(fabs(res.calib.mm_per_px / s - 1), 1e-3,
                             "case %zu: scale %.6f mm/px, truth %.6f", i, res.calib.mm_per_px, s);
                /* The finder's sizes were converted at the derived scale
                 * (a second pass when the default 0.63 was 2 % off). */
                cr_expect_lt(fabs(res.sizes_mm_per_px / res.calib.mm_per_px - 1), 0.02,
                             "case %zu: sizes at %.4f mm/px", i, res.sizes_mm_per_px);
            }
            cr_expect_lt(dist2(res.fixed_pt_px, t.fixed_pt), 0.5, "case %zu mode %d: fixed point", i, mode);
            cr_expect_lt(dist2(res.moving_pt_px, t.moving_pt), 0.5, "case %zu mode %d: moving point", i, mode);
            /* What --calib reads back is what was found. */
            bk_camera_calib c;
            cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
            cr_assert_eq(bk_camera_calib_load(ini, &c, &err), 0, "%s", err.msg);
            double pt[2] = {c.clamp_col_px, c.clamp_row_px};
            cr_expect_lt(dist2(pt, t.fixed_pt), 0.5, "case %zu: calib.ini clamp point", i);
            cr_expect_eq(c.polarity, p->bright ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK);
            cr_expect_eq(c.rod_side, p->mirror ? BK_ROD_LEFT : BK_ROD_RIGHT);
            cr_log_info("own frame %zu, %s: insertion %.4f mm (truth %.4f), scale %.6f mm/px (truth"
                        " %.6f)", i, mode ? "insertion and length given" : "scale and length given",
                        res.calib.clamp_insertion_m * 1e3, p->ins_px * s, res.calib.mm_per_px, s);
        }
    }
    bk_sf_rmtree(out);
}

/* ---- the rod side ---- */

/* The side the rod leaves the image, found: on the suite's own frames (the
 * rod on either side, both polarities, three clamp sizes) and on every
 * shared frame (rod on the right, their JSON); a frame without a rod is
 * refused rather than guessed; calibrate finds it unless it is given. */
Test(calibrate, rod_side_found)
{
    for (size_t i = 0; i < N_CASES; i++) {
        bk_image img;
        sy_render(&cases[i], &img);
        bk_err err = {0};
        double score = NAN;
        int side = bk_calib_rod_side(&img, BK_POLARITY_AUTO, NULL, &score, &err);
        cr_expect_eq(side, cases[i].mirror ? BK_ROD_LEFT : BK_ROD_RIGHT, "case %zu: %d (%s)", i, side,
                     err.msg);
        cr_log_info("own frame %zu: rod %s, %.2f clamp contrasts between the sides", i,
                    side == BK_ROD_LEFT ? "left" : "right", score);
        bk_image_free(&img);
    }
    synth p = cases[2];
    p.rod_px = 0;
    bk_image img;
    sy_render(&p, &img);
    bk_err err = {0};
    cr_expect_lt(bk_calib_rod_side(&img, BK_POLARITY_AUTO, NULL, NULL, &err), 0, "no rod: refused");
    cr_expect(strstr(err.msg, "camera.rod_side"), "%s", err.msg);
    bk_image_free(&img);
    const char *dir = support_camera_data();
    if (dir) {
        static char names[64][64];
        size_t n = manifest(dir, names), right = 0;
        double worst = INFINITY;
        for (size_t k = 0; k < n; k++) {
            char path[1200];
            snprintf(path, sizeof path, "%s/%s.png", dir, names[k]);
            cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
            double score = NAN;
            right += bk_calib_rod_side(&img, BK_POLARITY_AUTO, NULL, &score, &err) == BK_ROD_RIGHT;
            worst = fmin(worst, score);
            bk_image_free(&img);
        }
        cr_expect_eq(right, n, "%zu of %zu shared frames: rod on the right", right, n);
        cr_log_info("shared frames: rod on the right in %zu of %zu, at least %.2f clamp contrasts"
                    " between the sides", right, n, worst);
    }
    /* calibrate: found unless given */
    char out[64], frame[128], ini[128];
    tmpdir(out, sizeof out);
    snprintf(frame, sizeof frame, "%s/frame.png", out);
    snprintf(ini, sizeof ini, "%s/calib.ini", out);
    sy_render(&cases[2], &img);
    write_frame(frame, &img);
    bk_image_free(&img);
    for (int given = 0; given < 2; given++) {
        bk_calibrate_job job;
        bk_calibrate_result res;
        cal_job_start(&job, frame, ini);
        if (given)
            cr_assert_eq(bk_calibrate_job_set(&job, "camera.rod_side=left", &err), 0, "%s", err.msg);
        cr_assert_eq(run_job(&job, &res, &err), 0, "%s", err.msg);
        cr_expect_eq(res.calib.rod_side, BK_ROD_LEFT);
        cr_expect_eq(res.rod_found, !given);
    }
    bk_sf_rmtree(out);
}

/* ---- other resolutions ---- */

/* One scene in mm, the shared frames' (a 29 cm filament with a 6 mm bump,
 * clamps 8 x 12 mm, the ends 2 mm inside them, a 5 mm rod, the line 0.63 mm
 * wide (sigma)), in a frame 369 mm wide and h_mm tall, drawn at mm_per_px
 * through optics that blur the line by 0.7 px (sigma): at 1.26 mm/px the
 * bare line would be 0.5 px, and a line between two pixels then has only
 * two samples above a tenth of its depth, too few for the tracker's
 * log-parabola (a limit of the sampling, not of the sizes in mm). */
static synth scene_at(double s, double h_mm)
{
    synth p = {0};
    p.w = (int)lround(369.0 / s);
    p.h = (int)lround(h_mm / s);
    p.mm_per_px = s;
    p.origin[0] = 39.27 / s;
    p.origin[1] = 0.5 * h_mm / s + 0.21;
    p.rot_deg = 0;
    p.u_end_px = 290.0 / s;
    p.bump_px = 6.0 / s;
    p.clamp_w_px = 8.0 / s;
    p.clamp_h_px = 12.0 / s;
    p.ins_px = 2.0 / s;
    p.rod_px = 5.0 / s;
    p.bg = 200;
    p.noise = 3;
    p.seed = 21;
    p.line_sigma_px = hypot(0.63 / s, 0.7);
    return p;
}

/* The [track] options with every length that replaced a pixel count set to
 * that count at mm_per_px: the former pixel constants. */
static void former_pixel_sizes(bk_track_params *par, double mm_per_px)
{
    const double k = mm_per_px / 0.63;
    par->clamp_block_m *= k;
    par->clamp_edge_m *= k;
    par->clamp_ground_near_m *= k;
    par->clamp_ground_far_m *= k;
    par->clamp_ground_half_m *= k;
    par->polarity_reach_m *= k;
    par->gap_m *= k;
    par->outlier_window_m *= k;
    par->line_sigma_max_m *= k;
}

/* The proof that the finder's and the tracker's sizes are lengths: the same
 * scene at 0.1575, 0.315 and 1.26 mm/px (a quarter, half and twice the
 * shared frames' scale), with every [track] option at its default.
 * buckle calibrate, given the scale and the length, finds both edges within
 * 0.15 px of the geometry (0.024, 0.047 and 0.19 mm), the insertion within
 * 0.1 mm, and the clamp points within 0.15 px; track, with that calib.ini,
 * puts its clamp points and the moving edge within 0.15 px too and the
 * centre-line within 0.1 px RMS of the drawn curve, over at least 95 % of
 * the columns.
 * At 0.1575 mm/px the former pixel constants fail: the clamp finder finds
 * no clear edge (its ground samples fall inside the clamp, 4 times larger
 * in pixels), and a line 4.06 px wide is refused by the former 4 px limit. */
Test(calibrate, other_resolutions_default_options)
{
    const double BOUND_PX = 0.15;
    char out[64], frame[128], ini[128];
    tmpdir(out, sizeof out);
    snprintf(frame, sizeof frame, "%s/frame.png", out);
    snprintf(ini, sizeof ini, "%s/calib.ini", out);
    const double scales[3] = {0.1575, 0.315, 1.26}, heights_mm[3] = {25.2, 75.6, 75.6};
    for (int i = 0; i < 3; i++) {
        const double s = scales[i];
        synth p = scene_at(s, heights_mm[i]);
        bk_image img;
        sy_render(&p, &img);
        write_frame(frame, &img);
        sy_truth t;
        sy_truth_of(&p, &t);
        char len[64], scale[64];
        snprintf(len, sizeof len, "%.9gmm", (t.arc_edges_px + 2 * p.ins_px) * s);
        snprintf(scale, sizeof scale, "%.9g", s);
        bk_calibrate_job job;
        bk_calibrate_result res;
        bk_err err = {0};
        cal_job_start(&job, frame, ini);
        cr_assert_eq(bk_calibrate_job_scale(&job, scale, &err), 0, "%s", err.msg);
        cr_assert_eq(bk_calibrate_job_length(&job, len, &err), 0, "%s", err.msg);
        cr_assert_eq(run_job(&job, &res, &err), 0, "%.4f mm/px: %s", s, err.msg);
        double ef = dist2(res.found.fixed.edge_px, t.fixed_edge);
        double em = dist2(res.found.moving.edge_px, t.moving_edge);
        double pf = dist2(res.fixed_pt_px, t.fixed_pt), pm = dist2(res.moving_pt_px, t.moving_pt);
        double ins_mm = res.calib.clamp_insertion_m * 1e3;
        cr_expect_lt(ef, BOUND_PX, "%.4f mm/px: fixed edge off by %.3f px", s, ef);
        cr_expect_lt(em, BOUND_PX, "%.4f mm/px: moving edge off by %.3f px", s, em);
        cr_expect_lt(fabs(ins_mm - 2.0), 0.1, "%.4f mm/px: insertion %.4f mm", s, ins_mm);
        cr_expect_lt(pf, BOUND_PX, "%.4f mm/px: fixed point off by %.3f px", s, pf);
        cr_expect_lt(pm, BOUND_PX, "%.4f mm/px: moving point off by %.3f px", s, pm);
        cr_log_info("%.4f mm/px, calibrate: edges off by %.3f and %.3f px (%.4f and %.4f mm),"
                    " insertion %.4f mm (truth 2), points off by %.3f and %.3f px", s, ef, em,
                    ef * s, em * s, ins_mm, pf, pm);
        /* track with what calibrate wrote */
        bk_camera_calib c;
        bk_track_params par;
        cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
        cr_assert_eq(bk_camera_calib_load(ini, &c, &err), 0, "%s", err.msg);
        cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
        double cov_former = NAN;
        for (int former = 0; former < 1 + (i == 0); former++) {
            if (former)
                former_pixel_sizes(&par, s);
            bk_tracker *tr = bk_tracker_alloc(&c, &par, &err);
            cr_assert_not_null(tr, "%s", err.msg);
            bk_track_frame f;
            cr_assert_eq(bk_track_frame_alloc(&f, (size_t)img.width, &err), 0);
            cr_assert_eq(bk_tracker_step(tr, &img, &f, &err), 0, "%s", err.msg);
            double tf = dist2(f.fixed_end_px, t.fixed_pt), tm = dist2(f.moving_end_px, t.moving_pt);
            double te = dist2(f.moving_edge_px, t.moving_edge), s2 = 0;
            size_t n = 0, nv = 0;
            for (int col = 0; col < img.width; col++) {
                double u = col - p.origin[0];
                if (u < 5 / s || u > p.u_end_px - 5 / s)
                    continue; /* 5 mm from the ends, clear of the clamp margins */
                nv++;
                if (!f.visible[col])
                    continue;
                double dy = f.y_px[col] - (p.origin[1] - sy_line_px(&p, u));
                s2 += dy * dy;
                n++;
            }
            double rms = n ? sqrt(s2 / (double)n) : NAN, cov = (double)n / (double)nv;
            bk_track_frame_free(&f);
            bk_tracker_free(tr);
            if (former) {
                cov_former = cov;
                break;
            }
            cr_expect_lt(tf, BOUND_PX, "%.4f mm/px: tracked fixed point off by %.3f px", s, tf);
            cr_expect_lt(tm, BOUND_PX, "%.4f mm/px: tracked moving point off by %.3f px", s, tm);
            cr_expect_lt(te, BOUND_PX, "%.4f mm/px: tracked moving edge off by %.3f px", s, te);
            cr_expect_lt(rms, 0.1, "%.4f mm/px: centre-line RMS %.4f px", s, rms);
            cr_expect_geq(cov, 0.95, "%.4f mm/px: coverage %.4f", s, cov);
            cr_log_info("%.4f mm/px, track: clamp points off by %.3f and %.3f px, moving edge by %.3f"
                        " px (%.4f mm); centre-line RMS %.4f px (%.4f mm) over %.1f %% of the columns",
                        s, tf, tm, te, te * s, rms, rms * s, 100 * cov);
        }
        if (i == 0) {
            /* The former pixel constants at this scale. */
            cr_expect_lt(cov_former, 0.5, "former pixel sizes: coverage %.4f", cov_former);
            bk_calibrate_job_init(&job, &err);
            job.camera = frame;
            job.out = ini;
            former_pixel_sizes(&job.par, s);
            cr_assert_eq(bk_calibrate_job_scale(&job, scale, &err), 0, "%s", err.msg);
            cr_assert_eq(bk_calibrate_job_length(&job, len, &err), 0, "%s", err.msg);
            int rc = run_job(&job, &res, &err);
            cr_expect_neq(rc, 0, "former pixel sizes: calibrate found the clamps");
            cr_log_info("%.4f mm/px with the former pixel constants: track covers %.1f %% of the"
                        " columns; calibrate: %s", s, 100 * cov_former, rc ? err.msg : "ok");
        }
        bk_image_free(&img);
    }
    bk_sf_rmtree(out);
}

/* ---- polarity ---- */

static void track_first(const synth *p, int polarity, bk_camera_calib *got)
{
    bk_image img;
    sy_render(p, &img);
    bk_err err = {0};
    bk_camera_calib c;
    bk_track_params par;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    c.polarity = polarity;
    c.mm_per_px = p->mm_per_px;
    c.clamp_col_px = p->origin[0];
    c.clamp_row_px = p->origin[1];
    c.axis_deg = p->rot_deg;
    bk_tracker *t = bk_tracker_alloc(&c, &par, &err);
    cr_assert_not_null(t);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, (size_t)img.width, &err), 0);
    warned[0] = 0;
    bk_warn_fn prev = bk_warn_set_handler(keep_warning, NULL);
    int rc = bk_tracker_step(t, &img, &f, &err);
    bk_warn_set_handler(prev, NULL);
    (void)rc; /* a wrong polarity may track nothing; the warning is the point */
    *got = *bk_tracker_calib(t);
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_image_free(&img);
}

/* auto takes the polarity the frame shows; a forced one that the frame
 * contradicts is kept and warned about; one it confirms is silent. */
Test(calibrate, polarity_auto_and_contradiction_warning)
{
    synth p = cases[0];
    for (int bright = 0; bright <= 1; bright++) {
        p.bright = bright;
        p.bg = bright ? 50 : 190;
        int truth = bright ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK, wrong = !truth;
        bk_camera_calib got;
        track_first(&p, BK_POLARITY_AUTO, &got);
        cr_expect_eq(got.polarity, truth, "auto on a %s frame", bright ? "bright" : "dark");
        cr_expect_eq(warned[0], 0, "auto: no warning, got %s", warned);
        track_first(&p, truth, &got);
        cr_expect_eq(warned[0], 0, "a right forced polarity: no warning, got %s", warned);
        track_first(&p, wrong, &got);
        cr_expect_eq(got.polarity, wrong, "a forced polarity is kept");
        char want[64];
        snprintf(want, sizeof want, "camera.polarity = %s", wrong ? "bright" : "dark");
        cr_expect_not_null(strstr(warned, want), "warning: %s", warned);
        cr_expect_not_null(strstr(warned, bright ? "shows a bright filament" : "shows a dark filament"),
                           "warning: %s", warned);
    }
}

/* A frame with no line at all does not tell its polarity: auto says so. */
Test(calibrate, polarity_auto_unclear_warns)
{
    synth p = cases[0];
    p.rot_deg = 0;
    bk_image img;
    sy_render(&p, &img);
    /* Paint the line over with the plain ground (and its noise) between the clamps. */
    uint64_t rng = 99;
    for (int r = 0; r < img.height; r++)
        for (int c = (int)p.origin[0] + 20; c < (int)(p.origin[0] + p.u_end_px) - 20; c++) {
            double g = sqrt(-2 * log(sy_uniform(&rng))) * cos(2 * M_PI * sy_uniform(&rng));
            img.lum[(size_t)r * (size_t)img.width + (size_t)c] = (float)((190 + 3 * g) / 255.0);
        }
    double agree;
    size_t votes;
    bk_calib_px sz;
    bk_calib_sizes_default(&sz);
    bk_calib_polarity(&img, sz.polarity, &agree, &votes);
    cr_expect(votes < 10 || agree < 0.75, "%zu votes, %.2f agree on a frame without a line", votes, agree);
    bk_err err = {0};
    bk_camera_calib c;
    bk_track_params par;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    cr_assert_eq(bk_track_params_defaults(&par, &err), 0);
    c.clamp_col_px = p.origin[0];
    c.clamp_row_px = p.origin[1];
    bk_tracker *t = bk_tracker_alloc(&c, &par, &err);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, (size_t)img.width, &err), 0);
    warned[0] = 0;
    bk_warn_fn prev = bk_warn_set_handler(keep_warning, NULL);
    (void)bk_tracker_step(t, &img, &f, &err);
    bk_warn_set_handler(prev, NULL);
    cr_expect_not_null(strstr(warned, "does not tell clearly"), "warning: %s", warned);
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_image_free(&img);
}

/* ---- the command ---- */

/* Bad input exits 2 with the reason and writes nothing: a length shorter
 * than the edges are apart, a missing --camera. */
Test(calibrate, cli_bad_input_exit_2)
{
    const char *b = bin();
    char out[64], frame[128], cmd[1024], ini[128];
    tmpdir(out, sizeof out);
    snprintf(frame, sizeof frame, "%s/frame.png", out);
    snprintf(ini, sizeof ini, "%s/calib.ini", out);
    bk_image img;
    sy_render(&cases[0], &img);
    write_frame(frame, &img);
    bk_image_free(&img);
    snprintf(cmd, sizeof cmd, "%s calibrate --camera %s --scale 0.5 --length 10cm -o %s 2>%s/err.txt",
             b, frame, ini, out);
    int rc = system(cmd);
    cr_expect(WIFEXITED(rc) && WEXITSTATUS(rc) == 2, "exit %d", WEXITSTATUS(rc));
    cr_expect_neq(access(ini, F_OK), 0, "calib.ini written after an error");
    snprintf(cmd, sizeof cmd, "%s/err.txt", out);
    FILE *f = fopen(cmd, "r");
    char line[1024] = "";
    cr_assert_not_null(f);
    cr_expect_not_null(fgets(line, sizeof line, f));
    fclose(f);
    cr_expect_not_null(strstr(line, "clamp insertion"), "%s", line);
    /* nor does it leave the folders -o (and the picture beside it) would have gone in */
    char deep[160];
    snprintf(cmd, sizeof cmd, "%s calibrate --camera %s --scale 0.5 --length 10cm -o %s/new/deeper/calib.ini "
             "2>/dev/null", b, frame, out);
    rc = system(cmd);
    cr_expect(WIFEXITED(rc) && WEXITSTATUS(rc) == 2, "exit %d", WEXITSTATUS(rc));
    snprintf(deep, sizeof deep, "%s/new", out);
    cr_expect_neq(access(deep, F_OK), 0, "%s was made and left", deep);
    snprintf(cmd, sizeof cmd, "%s calibrate -o %s 2>/dev/null", b, ini);
    rc = system(cmd);
    cr_expect(WIFEXITED(rc) && WEXITSTATUS(rc) == 2, "no --camera: exit %d", WEXITSTATUS(rc));
    /* A good run: exit 0, both files, and the summary line. */
    snprintf(cmd, sizeof cmd, "%s calibrate --camera %s --scale 0.5 --insertion 1.5mm -o %s > %s/out.txt",
             b, frame, ini, out);
    rc = system(cmd);
    cr_expect(WIFEXITED(rc) && WEXITSTATUS(rc) == 0, "exit %d", WEXITSTATUS(rc));
    cr_expect_eq(access(ini, F_OK), 0);
    snprintf(cmd, sizeof cmd, "%s/calib.png", out);
    cr_expect_eq(access(cmd, F_OK), 0);
    /* A second calibration into the same folder has a picture of its own,
     * named after it, and leaves calib.png as it was (the same file). */
    struct stat first, after;
    cr_assert_eq(stat(cmd, &first), 0);
    snprintf(cmd, sizeof cmd, "%s calibrate --camera %s --scale 0.5 --insertion 1.5mm -o %s/two.ini > /dev/null",
             b, frame, out);
    rc = system(cmd);
    cr_expect(WIFEXITED(rc) && WEXITSTATUS(rc) == 0, "second calibration: exit %d", WEXITSTATUS(rc));
    snprintf(cmd, sizeof cmd, "%s/two.png", out);
    cr_expect_eq(access(cmd, F_OK), 0, "%s not written", cmd);
    snprintf(cmd, sizeof cmd, "%s/calib.png", out);
    cr_assert_eq(stat(cmd, &after), 0);
    cr_expect(after.st_ino == first.st_ino && after.st_mtime == first.st_mtime,
              "calib.png was written again by the calibration into two.ini");
    /* The scale from two marked points: the clamp points' truth, 150 mm apart
     * at 0.5 mm/px (300 px); with --length the insertion follows from it. */
    sy_truth tr;
    sy_truth_of(&cases[0], &tr);
    double L_mm = (tr.arc_edges_px + 2 * cases[0].ins_px) * 0.5;
    snprintf(cmd, sizeof cmd, "%s calibrate --camera %s --marks '%.6f,%.6f;%.6f,%.6f=150mm' --length"
             " %.9gmm -o %s > /dev/null", b, frame, tr.fixed_pt[0], tr.fixed_pt[1], tr.moving_pt[0],
             tr.moving_pt[1], L_mm, ini);
    rc = system(cmd);
    cr_expect(WIFEXITED(rc) && WEXITSTATUS(rc) == 0, "--marks: exit %d", WEXITSTATUS(rc));
    bk_camera_calib c;
    bk_err err = {0};
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    cr_assert_eq(bk_camera_calib_load(ini, &c, &err), 0, "%s", err.msg);
    cr_expect_lt(fabs(c.mm_per_px - 0.5), 1e-6, "scale from the marks %.9f mm/px", c.mm_per_px);
    cr_expect_lt(fabs(c.clamp_insertion_m * 1e3 - 1.5), 0.1, "insertion %.4f mm, truth 1.5 mm",
                 c.clamp_insertion_m * 1e3);
    bk_sf_rmtree(out);
}
