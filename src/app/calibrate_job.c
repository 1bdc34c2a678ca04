/* calibrate_job: what `buckle calibrate` does: reads the first frames of a
 * recording, finds the calibration with camera/calib (polarity, axis, clamp
 * edges), tracks the centre-line with camera/track to measure its arc
 * length between the edges, resolves the insertion or the scale from a
 * known filament length, and writes calib.ini (a comment per value on how it
 * was found) and calib.png (what was found, drawn on the first frame). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "app/calibrate_job.h"
#include "base/outfile.h"
#include "base/warn.h"
#include "io/ini.h"
#include "io/png.h"

int bk_calibrate_job_init(bk_calibrate_job *a, bk_err *err)
{
    memset(a, 0, sizeof *a);
    a->out = "calib.ini";
    a->n_frames = 1;
    bk_camera_select_all(&a->sel);
    return bk_camera_calib_defaults(&a->calib, err) || bk_track_params_defaults(&a->par, err) ? -1 : 0;
}

size_t bk_calibrate_job_groups(bk_calibrate_job *a, bk_optgroup *g, size_t cap)
{
    if (cap < 2) return 0;
    g[0] = (bk_optgroup){"camera", bk_camera_option_table, bk_camera_option_count, a ? &a->calib : NULL};
    g[1] = (bk_optgroup){"track", bk_track_option_table, bk_track_option_count, a ? &a->par : NULL};
    return 2;
}

/* Which of the values calibrate can find or derive a user has given. */
static void note_given(bk_calibrate_job *a, const char *section, const char *key)
{
    if (strcmp(section, "camera"))
        return;
    if (!strcmp(key, "mm_per_px"))
        a->scale_given = 1;
    if (!strcmp(key, "clamp_insertion"))
        a->insertion_given = 1;
    if (!strcmp(key, "polarity"))
        a->polarity_given = a->calib.polarity != BK_POLARITY_AUTO;
    if (!strcmp(key, "rod_side"))
        a->rod_given = 1;
}

static int given_key(void *user, const char *section, const char *key, const char *value, bk_err *err)
{
    (void)value;
    (void)err;
    note_given(user, section, key);
    return 0;
}

int bk_calibrate_job_calib(bk_calibrate_job *a, const char *path, bk_err *err)
{
    if (bk_camera_calib_load(path, &a->calib, err) || bk_track_params_load(path, &a->par, err))
        return -1;
    return bk_ini_each_key(path, given_key, a, err);
}

int bk_calibrate_job_set(bk_calibrate_job *a, const char *assign, bk_err *err)
{
    bk_optgroup g[2];
    if (bk_optgroups_set(g, bk_calibrate_job_groups(a, g, 2), assign, err) < 0)
        return -1;
    char sec[64] = "", key[128] = "";
    if (sscanf(assign, "%63[^.].%127[^=]", sec, key) == 2)
        note_given(a, sec, key);
    return 0;
}

int bk_calibrate_job_scale(bk_calibrate_job *a, const char *v, bk_err *err)
{
    if (bk_camera_calib_set(&a->calib, "mm_per_px", v, err))
        return -1;
    a->scale_given = 1;
    return 0;
}

int bk_calibrate_job_insertion(bk_calibrate_job *a, const char *v, bk_err *err)
{
    if (bk_camera_calib_set(&a->calib, "clamp_insertion", v, err))
        return -1;
    a->insertion_given = 1;
    return 0;
}

int bk_calibrate_job_length(bk_calibrate_job *a, const char *v, bk_err *err)
{
    double len;
    if (bk_unit_parse(v, "m", &len, err) < 0)
        return bk_err_input(err, "--length: %s", err->msg);
    if (!(len > 0 && len < 100))
        return bk_err_input(err, "--length must be a length above 0 (e.g. 29cm), got \"%s\"", v);
    a->length_m = len;
    return 0;
}

int bk_calibrate_job_marks(bk_calibrate_job *a, const char *v, bk_err *err)
{
    double *m = a->marks_px;
    int used = 0;
    const char *eq = strchr(v, '=');
    if (!eq || sscanf(v, "%lf,%lf;%lf,%lf%n", &m[0], &m[1], &m[2], &m[3], &used) != 4 || v + used != eq)
        return bk_err_input(err, "--marks: expected COL,ROW;COL,ROW=LENGTH (px, px; px, px = e.g."
                            " 10cm), got \"%s\"", v);
    double len;
    if (bk_unit_parse(eq + 1, "m", &len, err) < 0)
        return bk_err_input(err, "--marks: %s", err->msg);
    double d = hypot(m[2] - m[0], m[3] - m[1]);
    if (!(len > 0) || !(d >= 10) || !isfinite(d))
        return bk_err_input(err, "--marks: the points must be at least 10 px apart and the length"
                            " above 0, got %.3f px and \"%s\"", d, eq + 1);
    a->marks_m = len;
    return 0;
}

/* ---- the picture ---- */

typedef struct canvas {
    uint8_t *rgb;
    int w, h;
} canvas;

/* Blends colour col with weight alpha into pixel (x,y). */
static void cv_dot(canvas *cv, long x, long y, const uint8_t col[3], double alpha)
{
    if (x < 0 || y < 0 || x >= cv->w || y >= cv->h)
        return;
    uint8_t *p = cv->rgb + 3 * ((size_t)y * (size_t)cv->w + (size_t)x);
    for (int k = 0; k < 3; k++)
        p[k] = (uint8_t)lround((1 - alpha) * p[k] + alpha * col[k]);
}

/* A line of width about 1 px, anti-aliased by splatting points every
 * quarter pixel bilinearly; dash > 0 draws dashes of that length (px). */
static void cv_line(canvas *cv, double x0, double y0, double x1, double y1,
                    const uint8_t col[3], double dash)
{
    double len = hypot(x1 - x0, y1 - y0);
    long n = (long)ceil(len * 4) + 1;
    for (long i = 0; i <= n; i++) {
        double t = (double)i / (double)n, s = t * len;
        if (dash > 0 && fmod(s, 2 * dash) > dash)
            continue;
        double x = x0 + t * (x1 - x0), y = y0 + t * (y1 - y0);
        double fx = floor(x), fy = floor(y), ax = x - fx, ay = y - fy;
        double a = 0.35; /* four quarter-pixel steps per pixel: about full strength */
        cv_dot(cv, (long)fx, (long)fy, col, a * (1 - ax) * (1 - ay));
        cv_dot(cv, (long)fx + 1, (long)fy, col, a * ax * (1 - ay));
        cv_dot(cv, (long)fx, (long)fy + 1, col, a * (1 - ax) * ay);
        cv_dot(cv, (long)fx + 1, (long)fy + 1, col, a * ax * ay);
    }
}

static void cv_cross(canvas *cv, double x, double y, double r, const uint8_t col[3])
{
    cv_line(cv, x - r, y - r, x + r, y + r, col, 0);
    cv_line(cv, x - r, y + r, x + r, y - r, col, 0);
}

/* A 5-row bitmap font for the scale bar's label: digits, '.', 'c', 'm', ' '. */
static const struct glyph {
    char ch;
    int w;
    const char *rows[5];
} glyphs[] = {
    {'0', 3, {"###", "#.#", "#.#", "#.#", "###"}}, {'1', 3, {".#.", "##.", ".#.", ".#.", "###"}},
    {'2', 3, {"###", "..#", "###", "#..", "###"}}, {'3', 3, {"###", "..#", "###", "..#", "###"}},
    {'4', 3, {"#.#", "#.#", "###", "..#", "..#"}}, {'5', 3, {"###", "#..", "###", "..#", "###"}},
    {'6', 3, {"###", "#..", "###", "#.#", "###"}}, {'7', 3, {"###", "..#", "..#", "..#", "..#"}},
    {'8', 3, {"###", "#.#", "###", "#.#", "###"}}, {'9', 3, {"###", "#.#", "###", "..#", "###"}},
    {'.', 1, {".", ".", ".", ".", "#"}},           {'c', 3, {"...", "...", "###", "#..", "###"}},
    {'m', 5, {".....", ".....", "####.", "#.#.#", "#.#.#"}}, {' ', 2, {"..", "..", "..", "..", ".."}},
};

static void cv_text(canvas *cv, int x, int y, int scale, const char *s, const uint8_t col[3])
{
    for (; *s; s++)
        for (size_t g = 0; g < sizeof glyphs / sizeof glyphs[0]; g++) {
            if (glyphs[g].ch != *s)
                continue;
            for (int r = 0; r < 5; r++)
                for (int c = 0; c < glyphs[g].w; c++)
                    if (glyphs[g].rows[r][c] == '#')
                        for (int i = 0; i < scale; i++)
                            for (int j = 0; j < scale; j++)
                                cv_dot(cv, x + c * scale + j, y + r * scale + i, col, 1.0);
            x += (glyphs[g].w + 1) * scale;
            break;
        }
}

/* The first frame in grey, with: the axis (cyan, dashed), the clamp edges
 * (red, across the clamp), the clamp points (green crosses), the tracked
 * centre-line (magenta), a scale bar with 1 cm ticks (yellow on black)
 * and the --marks, if any (yellow circles). */
static int draw_picture(const char *path, const bk_image *img, const bk_calibrate_result *r,
                        const bk_track_frame *tf, const double *marks, bk_err *err)
{
    canvas cv = {malloc(3 * (size_t)img->width * (size_t)img->height), img->width, img->height};
    if (!cv.rgb)
        return bk_err_nomem(err, "the calibration picture");
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; i++) {
        double v = img->lum[i] * 255.0;
        uint8_t g = (uint8_t)lround(v < 0 ? 0 : v > 255 ? 255 : v);
        cv.rgb[3 * i] = cv.rgb[3 * i + 1] = cv.rgb[3 * i + 2] = g;
    }
    const uint8_t red[3] = {230, 40, 40}, green[3] = {40, 210, 60}, cyan[3] = {30, 190, 230},
                  magenta[3] = {220, 40, 220}, yellow[3] = {255, 220, 30}, black[3] = {0, 0, 0};
    const bk_calib_found *f = &r->found;
    const double *e = f->e, n[2] = {-f->e[1], f->e[0]};
    /* Axis across the whole frame. */
    double L = hypot(img->width, img->height);
    const double *p0 = f->fixed.edge_px;
    cv_line(&cv, p0[0] - L * e[0], p0[1] - L * e[1], p0[0] + L * e[0], p0[1] + L * e[1], cyan, 4);
    /* Centre-line. */
    for (size_t c = 0; c + 1 < tf->width; c++)
        if (tf->visible[c] && tf->visible[c + 1])
            cv_line(&cv, (double)c, tf->y_px[c], (double)c + 1, tf->y_px[c + 1], magenta, 0);
    /* Edges, across each clamp's height and a little beyond. */
    const bk_calib_clamp *cl[2] = {&f->fixed, &f->moving};
    for (int k = 0; k < 2; k++) {
        double hh = 0.5 * cl[k]->height_px + 4, *q = (double *)cl[k]->edge_px;
        cv_line(&cv, q[0] - hh * n[0], q[1] - hh * n[1], q[0] + hh * n[0], q[1] + hh * n[1], red, 0);
    }
    cv_cross(&cv, r->fixed_pt_px[0], r->fixed_pt_px[1], 3, green);
    cv_cross(&cv, r->moving_pt_px[0], r->moving_pt_px[1], 3, green);
    for (int k = 0; k < 2 && marks; k++)
        for (int q = 0; q < 24; q++) {
            double a0 = 2 * M_PI * q / 24, a1 = 2 * M_PI * (q + 1) / 24;
            cv_line(&cv, marks[2 * k] + 4 * cos(a0), marks[2 * k + 1] + 4 * sin(a0),
                    marks[2 * k] + 4 * cos(a1), marks[2 * k + 1] + 4 * sin(a1), yellow, 0);
        }
    /* Scale bar: the largest of 10, 5, 2, 1 cm that fits in a third of the width. */
    double px_per_cm = 10.0 / r->calib.mm_per_px, cm = 10;
    while (cm > 1 && cm * px_per_cm > img->width / 3.0)
        cm = cm > 5 ? 5 : cm > 2 ? 2 : 1;
    int x0 = 10, y0 = img->height - 12, len = (int)lround(cm * px_per_cm);
    for (int x = x0 - 2; x <= x0 + len + 2; x++)
        for (int y = y0 - 3; y <= y0 + 3; y++)
            cv_dot(&cv, x, y, black, 1.0);
    for (int x = x0; x <= x0 + len; x++)
        for (int y = y0 - 1; y <= y0 + 1; y++)
            cv_dot(&cv, x, y, yellow, 1.0);
    for (int c = 0; c <= (int)cm; c++) {
        int x = x0 + (int)lround(c * px_per_cm);
        for (int y = y0 - 3; y <= y0 - 1; y++)
            cv_dot(&cv, x, y, yellow, 1.0);
    }
    char label[32];
    snprintf(label, sizeof label, "%g cm", cm);
    cv_text(&cv, x0 + 1, y0 - 17, 2, label, black);
    cv_text(&cv, x0, y0 - 18, 2, label, yellow);
    char scale[64];
    snprintf(scale, sizeof scale, "%.6g", r->calib.mm_per_px);
    bk_png_text text[] = {
        {"Software", "buckle calibrate"},
        {"Comment", "cyan dashed: axis; red: clamp edges; green crosses: clamp points (clamp_insertion"
                    " inside the edges); magenta: tracked centre-line; yellow: scale bar, 1 cm ticks"},
        {"mm_per_px", scale},
    };
    bk_png_write_opts o = {.zlib_level = 6};
    int rc = bk_png_write_rgb(path, cv.rgb, cv.w, cv.h, 3 * (size_t)cv.w, &o, text,
                              sizeof text / sizeof text[0], err);
    free(cv.rgb);
    return rc;
}

/* ---- calib.ini ---- */

static const char *pol_name(int p)
{
    return p == BK_POLARITY_BRIGHT ? "bright" : "dark";
}

static int write_ini(const char *path, const char *picture, const bk_calibrate_job *a,
                     const bk_recording *rec, const bk_calibrate_result *r, const char *scale_how,
                     const char *ins_how, bk_err *err)
{
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    const char *name = slash ? slash + 1 : path;
    if (slash)
        *slash = 0;
    else
        snprintf(dir, sizeof dir, ".");
    if (!*name)
        return bk_err_input(err, "-o %s: names a folder, not a file", path);
    bk_outfile o;
    if (bk_outfile_open(&o, dir, name, err))
        return -1;
    FILE *fp = o.f;
    const bk_calib_found *f = &r->found;
    const bk_camera_calib *c = &r->calib;
    double s = c->mm_per_px;
    char date[32] = "";
    time_t now = time(NULL);
    struct tm utc;
    if (gmtime_r(&now, &utc))
        strftime(date, sizeof date, "%Y-%m-%dT%H:%M:%SZ", &utc);
    size_t nfr = bk_recording_count(rec);
    fprintf(fp, "; camera calibration by buckle %s calibrate, %s\n", BUCKLE_VERSION, date);
    fprintf(fp, "; recording: %s: %s\n", a->camera, bk_recording_describe(rec));
    fprintf(fp, "; found on its first frame (%s, t = %.9g s); check it on %s\n",
            bk_recording_frame_name(rec, 0), bk_recording_time(rec, 0), picture);
    fprintf(fp, "; load it with --calib FILE (track, compare, fit-drag)\n[camera]\n");
    fprintf(fp, "; mm/px: %s\nmm_per_px = %.9g\n", scale_how, s);
    if (a->polarity_given)
        fprintf(fp, "; given; of the %zu columns across the middle of the frame that show a line,"
                    " %.0f %% show one of this polarity\n", f->polarity_votes, 100 * f->polarity_agree);
    else
        fprintf(fp, "; found: %.0f %% of the %zu columns across the middle of the frame that show a"
                    " line show a %s one\n", 100 * f->polarity_agree, f->polarity_votes,
                pol_name(f->polarity));
    fprintf(fp, "polarity = %s\n", pol_name(c->polarity));
    if (r->rod_found)
        fprintf(fp, "; found: the side the rod leaves the image; beyond that clamp the signal stays"
                    " %.2f clamp contrasts above the other side's\n", r->rod_score);
    else
        fprintf(fp, "; given: the side of the moving clamp and its rod\n");
    fprintf(fp, "rod_side = %s\n", c->rod_side == BK_ROD_LEFT ? "left" : "right");
    fprintf(fp, "; deg, counter-clockwise: found, the line through the clamps' transverse centres"
                " (%.3f, %.3f) and (%.3f, %.3f) px\naxis_deg = %.9g\n", f->fixed.centre_px[0],
            f->fixed.centre_px[1], f->moving.centre_px[0], f->moving.centre_px[1], c->axis_deg);
    fprintf(fp, "; px: found, where the axis crosses the fixed clamp's inner edge, the line where"
                " the filament enters it\n;   (sub-pixel: the area under the edge profile); clamp"
                " %.2f px = %.3f cm across\n", f->fixed.height_px, f->fixed.height_px * s / 10);
    fprintf(fp, "clamp_edge_fixed_col = %.9g\nclamp_edge_fixed_row = %.9g\n", c->edge_fixed_col_px,
            c->edge_fixed_row_px);
    fprintf(fp, "; px: found, the same on the moving clamp in the first frame (track finds it again in"
                " every frame);\n;   clamp %.2f px = %.3f cm across\n", f->moving.height_px,
            f->moving.height_px * s / 10);
    fprintf(fp, "clamp_edge_moving_col = %.9g\nclamp_edge_moving_row = %.9g\n",
            c->edge_moving_col_px, c->edge_moving_row_px);
    fprintf(fp, "; edge to edge: %.4f px = %.4f cm along the axis\n", f->edge_dist_px,
            f->edge_dist_px * s / 10);
    fprintf(fp, "; m (written in mm): %s\nclamp_insertion = %.9gmm\n", ins_how,
            c->clamp_insertion_m * 1e3);
    double dpts = hypot(r->moving_pt_px[0] - r->fixed_pt_px[0], r->moving_pt_px[1] - r->fixed_pt_px[1]);
    fprintf(fp, "; px: the fixed clamp point, the curve origin: clamp_insertion inside the fixed edge"
                " along the axis;\n;   the moving one, as far inside the moving edge, is (%.4f, %.4f)"
                " px; clamp points %.4f px = %.4f cm apart\n", r->moving_pt_px[0], r->moving_pt_px[1],
            dpts, dpts * s / 10);
    fprintf(fp, "clamp_col = %.9g\nclamp_row = %.9g\n", c->clamp_col_px, c->clamp_row_px);
    /* Times: what the recording used, and the rate it shows. */
    double t0 = bk_recording_time(rec, 0), t1 = bk_recording_time(rec, nfr - 1);
    fprintf(fp, "; times: %zu frames, t = %.9g .. %.9g s", nfr, t0, t1);
    if (nfr > 1)
        fprintf(fp, ", mean interval %.9g s (%.6g frames/s)", (t1 - t0) / (double)(nfr - 1),
                (double)(nfr - 1) / (t1 - t0));
    const char *d = bk_recording_describe(rec), *how = strstr(d, "times from");
    fprintf(fp, "; %s\n", how ? how : "times as the recording gives them");
    if (c->times_file[0])
        fprintf(fp, "; given\ntimes_file = %s\n", c->times_file);
    if (c->fps > 0)
        fprintf(fp, "; 1/s: given\nfps = %.9g\n", c->fps);
    return bk_outfile_close(&o, err);
}

/* ---- the run ---- */

/* The folder a file will be written in, made first (as -o of the other
 * commands), so that a missing one costs nothing of the work; and what of
 * it was made, so that a run that fails leaves none of it (parent_undo). */
typedef struct parent_dir {
    char dir[1100];
    size_t made;
} parent_dir;

static int parent_make(const char *path, parent_dir *p, bk_err *err)
{
    const char *slash = strrchr(path, '/');
    p->dir[0] = '\0';
    p->made = 0;
    if (!slash || slash == path)
        return 0;
    snprintf(p->dir, sizeof p->dir, "%.*s", (int)(slash - path), path);
    return bk_mkdir_p_made(p->dir, &p->made, err);
}

static void parent_undo(const parent_dir *p) { bk_mkdir_undo(p->dir, p->made); }

/* One pass of finding and tracking with the finder's and the tracker's
 * lengths converted at scale s (mm/px): the clamps on the first frame
 * (r->found), and the centre-line's mean arc length between the edges over
 * the first `use` frames (r->arc_px, r->n_used); tf0 gets the first frame's
 * track. img0 is the first frame. */
static int find_pass(bk_calibrate_job *a, bk_recording *rec, size_t use, double s,
                     const bk_image *img0, bk_calibrate_result *r, bk_track_frame *tf0,
                     bk_err *err)
{
    bk_calib_px sizes;
    bk_camera_calib c = a->calib;
    c.mm_per_px = s;
    if (bk_calib_sizes(&a->par, s, &sizes, err))
        return -1;
    if (!a->rod_given) {
        int side = bk_calib_rod_side(img0, a->calib.polarity, &sizes, &r->rod_score, err);
        if (side < 0) {
            bk_err_prefix(err, bk_recording_frame_name(rec, 0));
            return bk_err_reclass(err, BK_ERR_INPUT);
        }
        a->calib.rod_side = c.rod_side = side;
        r->rod_found = 1;
    }
    if (bk_calib_find(img0, a->calib.polarity, a->calib.rod_side, &sizes, &r->found, err)) {
        double agree;
        size_t votes;
        int seen = bk_calib_polarity(img0, sizes.polarity, &agree, &votes);
        if (a->calib.polarity != BK_POLARITY_AUTO && seen != a->calib.polarity && votes >= 10)
            bk_err_set(err, "%s; the frame shows a %s filament (%.0f %% of %zu columns) but"
                       " camera.polarity = %s", err->msg, pol_name(seen), 100 * agree, votes,
                       pol_name(a->calib.polarity));
        bk_err_prefix(err, bk_recording_frame_name(rec, 0));
        return bk_err_reclass(err, BK_ERR_INPUT);
    }
    bk_calib_found *f = &r->found;
    /* (A forced polarity that the frame contradicts is warned about by the
     * tracker, on the same first frame.) The points at the edges: the
     * tracker follows the centre-line over the frames used, for its arc
     * length between the edges. */
    bk_calib_apply(f, 0.0, &c);
    bk_frame fr = {0};
    bk_image img = {0};
    bk_track_frame tf = {0};
    bk_tracker *t = bk_tracker_alloc(&c, &a->par, err);
    int status = 0;
    bk_track_frame_free(tf0);
    if (!t || bk_track_frame_alloc(tf0, (size_t)img0->width, err) ||
        bk_track_frame_alloc(&tf, (size_t)img0->width, err))
        status = -1;
    double arc_sum = 0;
    size_t n_arc = 0;
    for (size_t k = 0; status == 0 && k < use; k++) {
        bk_calib_found fk;
        const bk_image *im = img0;
        if (k > 0) {
            bk_image_free(&img);
            if (bk_recording_read(rec, k, &fr, err) || bk_frame_to_image(&fr, &img, err)) {
                status = -1;
                break;
            }
            im = &img;
        }
        if (bk_tracker_step(t, im, k ? &tf : tf0, err) ||
            bk_calib_find(im, f->polarity, a->calib.rod_side, &sizes, &fk, err)) {
            bk_err_prefix(err, bk_recording_frame_name(rec, k));
            status = bk_err_reclass(err, BK_ERR_INPUT);
            break;
        }
        double arc = bk_calib_arc_px(k ? &tf : tf0, &fk);
        if (isfinite(arc)) {
            arc_sum += arc;
            n_arc++;
        }
    }
    r->arc_px = n_arc ? arc_sum / (double)n_arc : NAN;
    r->n_used = n_arc;
    r->sizes_mm_per_px = s;
    bk_tracker_free(t);
    bk_track_frame_free(&tf);
    bk_image_free(&img);
    bk_frame_free(&fr);
    return status;
}

int bk_calibrate_job_run(bk_calibrate_job *a, bk_calibrate_result *res, bk_err *err)
{
    if (!a->camera) return bk_err_input(err, "--camera REC is required");
    bk_calibrate_result rr;
    bk_calibrate_result *r = res ? res : &rr;
    memset(r, 0, sizeof *r);
    /* The picture is named after the calibration (calib.ini: calib.png), so
     * that a second calibration into the same folder keeps the first's. */
    char pic[1100];
    size_t n_out = strlen(a->out), stem = n_out > 4 && !strcmp(a->out + n_out - 4, ".ini") ? n_out - 4 : n_out;
    snprintf(pic, sizeof pic, "%.*s.png", (int)stem, a->out);
    const char *picture = a->picture ? a->picture : pic;
    parent_dir made[2] = {{"", 0}, {"", 0}};
    if (parent_make(a->out, &made[0], err) || parent_make(picture, &made[1], err)) {
        parent_undo(&made[0]);
        return -1;
    }
    bk_recording *rec = bk_recording_open(a->camera, &a->calib, &a->sel, err);
    if (!rec) {
        parent_undo(&made[1]);
        parent_undo(&made[0]);
        return -1;
    }
    int status = 0;
    bk_frame fr = {0};
    bk_image img0 = {0};
    bk_track_frame tf0 = {0};
    bk_calib_found *f = &r->found;
    size_t n = bk_recording_count(rec);
    size_t use = a->n_frames < 1 ? 1 : (size_t)a->n_frames;
    if (use > n)
        use = n;
    if (bk_recording_read(rec, 0, &fr, err) || bk_frame_to_image(&fr, &img0, err)) {
        status = -1;
        goto done;
    }
    /* The finder's and the tracker's lengths are on the object: they need
     * the scale. Given, or from --marks, it is known before anything is
     * found. To be derived from --length and --insertion it is not: the
     * first pass uses camera.mm_per_px as it stands (the default 0.63, or
     * a --calib file's), and if the scale derived from it is more than 2 %
     * off, a second pass runs at the derived scale. */
    double s_pass = a->calib.mm_per_px;
    if (!a->scale_given && a->marks_m > 0)
        s_pass = a->marks_m * 1e3 / hypot(a->marks_px[2] - a->marks_px[0],
                                          a->marks_px[3] - a->marks_px[1]);
    int derive_scale = !a->scale_given && !(a->marks_m > 0) && a->length_m > 0 &&
                       a->insertion_given;
    for (int pass = 0; pass < 2; pass++) {
        if ((status = find_pass(a, rec, use, s_pass, &img0, r, &tf0, err)))
            goto done;
        if (!derive_scale || !isfinite(r->arc_px))
            break;
        double s_new = (a->length_m - 2 * a->calib.clamp_insertion_m) * 1e3 / r->arc_px;
        if (!(s_new > 0) || fabs(s_new / s_pass - 1) <= 0.02)
            break;
        s_pass = s_new;
    }
    /* Scale and insertion: given, derived from the known length, or left. */
    char scale_how[400], ins_how[400];
    double s = a->calib.mm_per_px, ins_m = a->calib.clamp_insertion_m, L = a->length_m;
    int have_arc = isfinite(r->arc_px);
    if (a->scale_given) {
        snprintf(scale_how, sizeof scale_how, "given");
    } else if (a->marks_m > 0) {
        const double *m = a->marks_px;
        s = a->marks_m * 1e3 / hypot(m[2] - m[0], m[3] - m[1]);
        snprintf(scale_how, sizeof scale_how, "derived from two marked points, (%.3f, %.3f) and"
                 " (%.3f, %.3f) px, %.6g cm apart (--marks)", m[0], m[1], m[2], m[3],
                 a->marks_m * 100);
    } else if (L > 0 && a->insertion_given && have_arc) {
        s = (L - 2 * ins_m) * 1e3 / r->arc_px;
        snprintf(scale_how, sizeof scale_how,
                 "derived: (length %.6g cm - 2 x clamp_insertion) / the centre-line's arc length"
                 " between the edges, %.4f px (mean of %zu frames; the finder's and tracker's"
                 " lengths in pixels at %.6g mm/px)", L * 100, r->arc_px, r->n_used,
                 r->sizes_mm_per_px);
    } else {
        snprintf(scale_how, sizeof scale_how, "the default: not given, and not derivable (that"
                 " needs --length and --insertion)");
        bk_warn("calibrate: camera.mm_per_px is not given; the default %.6g mm/px is written (give"
                " --scale, or --length with --insertion)", s);
    }
    if (a->insertion_given) {
        snprintf(ins_how, sizeof ins_how, "given");
        if (L > 0 && a->scale_given && have_arc)
            snprintf(ins_how, sizeof ins_how, "given; the length %.6g cm would give %.4f mm",
                     L * 100, 0.5 * (L * 1e3 - s * r->arc_px));
    } else if (L > 0 && have_arc) {
        ins_m = 0.5 * (L - s * 1e-3 * r->arc_px);
        snprintf(ins_how, sizeof ins_how,
                 "derived: (length %.6g cm - the centre-line's arc length between the edges,"
                 " %.4f px x mm_per_px) / 2 (mean of %zu frames)", L * 100, r->arc_px, r->n_used);
        if (!(ins_m >= 0 && ins_m <= 0.1)) {
            status = bk_err_input(err, "%s: --length %.6g cm gives a clamp insertion of %.3f mm"
                                  " (arc length between the clamp edges %.3f cm): is the length or"
                                  " the scale wrong?", a->camera, L * 100, ins_m * 1e3,
                                  s * r->arc_px / 10);
            goto done;
        }
    } else {
        ins_m = 0;
        snprintf(ins_how, sizeof ins_how, "not given: 0, the clamp points are the edges (give"
                 " --insertion, or --length)");
        bk_warn("calibrate: no --insertion or --length: the clamp points are taken at the clamp"
                " edges (camera.clamp_insertion = 0)");
    }
    r->calib = a->calib;
    r->calib.mm_per_px = s;
    bk_calib_apply(f, ins_m, &r->calib);
    bk_calib_points(f, ins_m * 1e3 / s, r->fixed_pt_px, r->moving_pt_px);
    if (draw_picture(picture, &img0, r, &tf0, a->marks_m > 0 ? a->marks_px : NULL, err) ||
        write_ini(a->out, picture, a, rec, r, scale_how, ins_how, err)) {
        status = -1;
        goto done;
    }
    double dpts = hypot(r->moving_pt_px[0] - r->fixed_pt_px[0], r->moving_pt_px[1] - r->fixed_pt_px[1]);
    printf("buckle calibrate: polarity %s, axis %.4f deg, clamp edges %.3f px = %.4f cm apart,"
           " clamp points %.4f mm inside them, %.4f cm apart, %.6g mm/px; wrote %s and %s\n",
           pol_name(r->calib.polarity), f->axis_deg, f->edge_dist_px, f->edge_dist_px * s / 10,
           ins_m * 1e3, dpts * s / 10, s, a->out, picture);
done:
    bk_track_frame_free(&tf0);
    bk_image_free(&img0);
    bk_frame_free(&fr);
    bk_recording_close(rec);
    if (status != 0) {   /* what was written stays, and so do its folders */
        parent_undo(&made[1]);
        parent_undo(&made[0]);
    }
    return status;
}
