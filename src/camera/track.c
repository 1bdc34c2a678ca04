/* track: owns the filament tracker (clamp detection, the column walk and
 * its sub-pixel fits, frame-to-frame guessing), the smoothing of tracked
 * curves and their kappa_exp L. See include/camera/track.h.
 *
 * Image values are turned into a "signal" v = -lum for a dark filament and
 * v = +lum for a bright one, so the filament and the clamps are maxima of v
 * in both polarities. */
#include "io/ini.h"
#include "base/util.h"
#include "base/warn.h"
#include "camera/calib.h"
#include "camera/track.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define BK_OPTION_STRUCT bk_track_params
const bk_option bk_track_option_table[] = {
#include "camera/track_options.def"
};
const size_t bk_track_option_count = sizeof bk_track_option_table / sizeof bk_track_option_table[0];

BK_OPTION_STRUCT_FUNCS(bk_track_params, bk_track_params, bk_track_option_table, bk_track_option_count, "track")

static void trk_smooth_frame(const bk_track_frame *f, const bk_camera_calib *c,
                             const bk_track_params *p, double sigma_px, double *out,
                             double *work);
static void trk_local_poly(const double *x, const double *y, const double *wt, size_t n,
                           double sigma, int degree, double *out);

/* ---- frames ---- */

int bk_track_frame_alloc(bk_track_frame *f, size_t width, bk_err *err)
{
    memset(f, 0, sizeof *f);
    /* One block: the four rows of doubles, then the visible flags (a
     * double's worth of bytes per 8 columns, rounded up), freed as one. */
    double *b = bk_malloc_n(4 * width + (width + 7) / 8, sizeof *b, err, "the columns");
    if (!b)
        return -1;
    f->width = width;
    f->y_px = b;
    f->y_col_px = b + width;
    f->y_smooth_px = b + 2 * width;
    f->depth = b + 3 * width;
    f->visible = (unsigned char *)(b + 4 * width);
    return 0;
}

void bk_track_frame_free(bk_track_frame *f)
{
    if (!f)
        return;
    free(f->y_px);
    memset(f, 0, sizeof *f);
}

/* ---- the tracker ---- */

/* The widest column fit (rows each side of the peak) the tracker handles. */
#define TRK_MAX_HALF 32

/* The params' lengths in pixels of this camera. */
typedef struct trk_px_lengths {
    double search, fit_half, bg_inner, bg_outer, clamp_margin, curve, gap, outlier_window,
        line_sigma_max;
} trk_px_lengths;

struct bk_tracker {
    bk_camera_calib calib;
    bk_track_params p;
    trk_px_lengths px;
    bk_calib_px cpx;     /* the clamp finder's sizes (camera/calib) */
    double pol;          /* -1 dark filament, +1 bright: v = pol * lum */
    size_t width;        /* of the frames seen so far (0 before the first) */
    double *ref;         /* reference shape (row per column, NaN = none): seed or previous frame */
    int have_ref;
    double *seed_xy;     /* seed polyline until the first frame */
    size_t n_seed;
    double *work;        /* column profile and band samples */
    size_t n_work;
    double *kwork;       /* BK_TRACK_WORK_PER_COL * width, for smoothing and kappa */
    float *lum;          /* a bk_frame's grey levels over full scale (bk_tracker_step_frame) */
    size_t n_lum;
    int polarity_checked; /* the first frame's polarity was looked at */
};

/* (see include/camera/track.h) */
double bk_track_len_px(double len_m, double mm_per_px)
{
    double v = len_m / (mm_per_px * 1e-3), r = round(v);
    return fabs(v - r) < 1e-9 ? r : v;
}

bk_tracker *bk_tracker_alloc(const bk_camera_calib *calib, const bk_track_params *p,
                             bk_err *err)
{
    if (!(calib->mm_per_px > 0)) {
        bk_err_set(err, "track: camera.mm_per_px (%g) must be positive", calib->mm_per_px);
        return NULL;
    }
    const double s = calib->mm_per_px;
    trk_px_lengths px = {
        bk_track_len_px(p->search_m, s),         bk_track_len_px(p->fit_half_m, s),
        bk_track_len_px(p->bg_inner_m, s),       bk_track_len_px(p->bg_outer_m, s),
        bk_track_len_px(p->clamp_margin_m, s),   bk_track_len_px(p->curve_m, s),
        bk_track_len_px(p->gap_m, s),            bk_track_len_px(p->outlier_window_m, s),
        bk_track_len_px(p->line_sigma_max_m, s),
    };
    bk_calib_px cpx;
    if (bk_calib_sizes(p, calib->mm_per_px, &cpx, err))
        return NULL;
    if (px.bg_outer <= px.bg_inner) {
        bk_err_set(err, "track: track.bg_outer (%g mm) must exceed track.bg_inner (%g mm)",
                   p->bg_outer_m * 1e3, p->bg_inner_m * 1e3);
        return NULL;
    }
    if (lround(px.fit_half) < 1 || lround(px.fit_half) > TRK_MAX_HALF || px.search < 0.5) {
        bk_err_set(err, "track: track.fit_half = %g mm is %.3g px and track.search = %g mm is %.3g px "
                   "at camera.mm_per_px = %g: the fit needs 1 to %d px, the search at least 0.5 px",
                   p->fit_half_m * 1e3, px.fit_half, p->search_m * 1e3, px.search, calib->mm_per_px,
                   TRK_MAX_HALF);
        return NULL;
    }
    bk_tracker *t = bk_calloc(1, sizeof *t, err, "the tracker");
    if (!t)
        return NULL;
    t->calib = *calib;
    t->p = *p;
    t->px = px;
    t->cpx = cpx;
    /* auto: 0 until the first frame shows it (trk_polarity). */
    t->pol = calib->polarity == BK_POLARITY_AUTO ? 0.0
             : calib->polarity == BK_POLARITY_DARK ? -1.0 : 1.0;
    return t;
}

void bk_tracker_free(bk_tracker *t)
{
    if (!t)
        return;
    free(t->ref); /* with work and kwork (trk_prepare) */
    free(t->seed_xy);
    free(t->lum);
    free(t);
}

const bk_camera_calib *bk_tracker_calib(const bk_tracker *t)
{
    return &t->calib;
}

int bk_tracker_set_seed(bk_tracker *t, const double *colrow, size_t n, bk_err *err)
{
    if (n < 1)
        return bk_err_set(err, "track: empty seed polyline");
    for (size_t i = 1; i < n; i++)
        if (!(colrow[2 * i] > colrow[2 * i - 2]))
            return bk_err_set(err, "track: seed columns must increase (point %zu)", i + 1);
    double *s = malloc(2 * n * sizeof *s);
    if (!s)
        return bk_err_nomem(err, "the tracker");
    memcpy(s, colrow, 2 * n * sizeof *s);
    free(t->seed_xy);
    t->seed_xy = s;
    t->n_seed = n;
    return 0;
}

/* Allocates the per-width buffers on the first frame; later frames must
 * keep the size, since the previous shape is indexed by column. */
static int trk_prepare(bk_tracker *t, const bk_image *img, bk_err *err)
{
    size_t w = (size_t)img->width;
    if (t->width) {
        if (w != t->width)
            return bk_err_set(err, "track: frame width %zu differs from the first frame's %zu",
                              w, t->width);
        return 0;
    }
    /* A seed point off the frame (in cm, or for another camera) would be
     * cut to the frame's columns, or not used at all, without a word. */
    for (size_t i = 0; i < t->n_seed; i++) {
        double x = t->seed_xy[2 * i], y = t->seed_xy[2 * i + 1];
        if (!(x >= -0.5 && x <= (double)w - 0.5 && y >= -0.5 && y <= (double)img->height - 0.5)) {
            return bk_err_set(err, "track: seed point %zu (%g, %g) px lies outside the first frame, %zu x %d px "
                              "(columns 0..%zu, rows 0..%d)", i + 1, x, y, w, img->height, w - 1, img->height - 1);
        }
    }
    size_t nw = (size_t)(img->width > img->height ? img->width : img->height) + 64;
    /* ref, work and kwork in one block, sized once for the run's width. */
    double *b = bk_malloc_n(w + nw + BK_TRACK_WORK_PER_COL * w, sizeof *b, err, "the tracker");
    if (!b)
        return -1;
    t->ref = b;
    t->work = b + w;
    t->kwork = b + w + nw;
    t->n_work = nw;
    t->width = w;
    for (size_t c = 0; c < w; c++)
        t->ref[c] = NAN;
    /* The seed polyline becomes the first reference shape. */
    for (size_t i = 0; t->n_seed >= 2 && i + 1 < t->n_seed; i++) {
        double x0 = t->seed_xy[2 * i], y0 = t->seed_xy[2 * i + 1];
        double x1 = t->seed_xy[2 * i + 2], y1 = t->seed_xy[2 * i + 3];
        for (long c = (long)ceil(x0); c <= (long)floor(x1); c++)
            if (c >= 0 && (size_t)c < w)
                t->ref[c] = y0 + (y1 - y0) * ((double)c - x0) / (x1 - x0);
    }
    t->have_ref = t->n_seed >= 2;
    return 0;
}

/* Signal at pixel (c,r), clamped to the image. */
static double trk_px(const bk_tracker *t, const bk_image *img, long c, long r)
{
    if (c < 0) c = 0;
    if (r < 0) r = 0;
    if (c >= img->width) c = img->width - 1;
    if (r >= img->height) r = img->height - 1;
    return t->pol * img->lum[(size_t)r * (size_t)img->width + (size_t)c];
}

/* Median of the column's signal over rows [r0, r1] inside the image. */
static double trk_band_median(bk_tracker *t, const bk_image *img, long col, long r0, long r1)
{
    size_t n = 0;
    for (long r = r0; r <= r1 && n < t->n_work; r++)
        if (r >= 0 && r < img->height)
            t->work[n++] = trk_px(t, img, col, r);
    return bk_median_sort(t->work, n);
}

/* Weighted least squares of ln s = a + b d + c d^2 on rows k-h..k+h, weights
 * s^2 (the variance of ln s is sigma_noise^2 / s^2). Returns 0 with the
 * centre offset, width and peak, or -1 if the profile is not a peak. */
static int trk_logparabola(const double *s, int h, double *delta, double *sigma, double *peak)
{
    double m[3][4] = {{0}};
    int used = 0;
    double smax = s[h];
    for (int i = -h; i <= h; i++) {
        double v = s[i + h];
        if (!(v > 0.1 * smax))
            continue;
        double w = v * v, l = log(v), d = i, pw[3] = {1, d, d * d};
        for (int r = 0; r < 3; r++) {
            for (int q = 0; q < 3; q++)
                m[r][q] += w * pw[r] * pw[q];
            m[r][3] += w * pw[r] * l;
        }
        used++;
    }
    if (used < 3)
        return -1;
    /* Gaussian elimination with partial pivoting on the 3x3 normal equations. */
    for (int col = 0; col < 3; col++) {
        int piv = col;
        for (int r = col + 1; r < 3; r++)
            if (fabs(m[r][col]) > fabs(m[piv][col]))
                piv = r;
        if (fabs(m[piv][col]) < 1e-300)
            return -1;
        for (int q = 0; q < 4; q++) {
            double tmp = m[col][q];
            m[col][q] = m[piv][q];
            m[piv][q] = tmp;
        }
        for (int r = col + 1; r < 3; r++) {
            double f = m[r][col] / m[col][col];
            for (int q = col; q < 4; q++)
                m[r][q] -= f * m[col][q];
        }
    }
    double c2 = m[2][3] / m[2][2];
    double c1 = (m[1][3] - m[1][2] * c2) / m[1][1];
    double c0 = (m[0][3] - m[0][1] * c1 - m[0][2] * c2) / m[0][0];
    if (!(c2 < 0))
        return -1;
    *delta = -c1 / (2 * c2);
    *sigma = sqrt(-1.0 / (2 * c2));
    *peak = exp(c0 - c1 * c1 / (4 * c2));
    return 0;
}

/* Fits the filament in column col near row guess: extremum of the signal
 * within the search window, local background from the medians of two bands
 * on either side (linear between them), then the log-parabola. Returns 0
 * with the sub-pixel row and the depth, or -1 if no acceptable line. */
static int trk_fit_column(bk_tracker *t, const bk_image *img, long col, double guess,
                          double search, double *row, double *depth)
{
    const bk_track_params *p = &t->p;
    const trk_px_lengths *L = &t->px;
    long r0 = (long)floor(guess - search), r1 = (long)ceil(guess + search);
    if (r0 < 1) r0 = 1;
    if (r1 > img->height - 2) r1 = img->height - 2;
    if (r0 > r1)
        return -1;
    /* A [1 2 1] smoothing keeps single noisy pixels from winning the argmax. */
    long k = -1;
    double best = -INFINITY;
    for (long r = r0; r <= r1; r++) {
        double v = trk_px(t, img, col, r - 1) + 2 * trk_px(t, img, col, r) +
                   trk_px(t, img, col, r + 1);
        if (v > best) {
            best = v;
            k = r;
        }
    }
    int h = (int)lround(L->fit_half);
    for (int pass = 0; pass < 2; pass++) {
        long in = (long)ceil(L->bg_inner), out = (long)floor(L->bg_outer);
        double b_lo = trk_band_median(t, img, col, k - out, k - in);
        double b_hi = trk_band_median(t, img, col, k + in, k + out);
        if (isnan(b_lo)) b_lo = b_hi;
        if (isnan(b_hi)) b_hi = b_lo;
        if (isnan(b_lo))
            return -1;
        double mid = 0.5 * (in + out);
        double s[2 * TRK_MAX_HALF + 1];
        for (int i = -h; i <= h; i++) {
            double bg = b_lo + (b_hi - b_lo) * (i + mid) / (2 * mid);
            s[i + h] = trk_px(t, img, col, k + i) - bg;
        }
        double delta, sigma, peak;
        if (trk_logparabola(s, h, &delta, &sigma, &peak))
            return -1;
        if (fabs(delta) > 0.5 && pass == 0 && fabs(delta) < h) {
            k += lround(delta); /* re-centre the window on the peak and refit */
            continue;
        }
        /* A line narrower than 0.3 px is a noise spike whatever the scale. */
        if (fabs(delta) > 1.0 || sigma < 0.3 || sigma > L->line_sigma_max || peak < p->min_depth)
            return -1;
        *row = (double)k + delta;
        *depth = peak;
        return 0;
    }
    return -1;
}

/* ---- clamps ---- */

/* Unit vectors in image coordinates (col,row) of the axis, pointing from
 * the fixed clamp to the moving one, and of its upward normal (y up means
 * row decreasing). */
static void trk_axis(const bk_camera_calib *c, double e[2], double nrm[2])
{
    double a = c->axis_deg * M_PI / 180.0;
    /* With the rod on the left the setup is the mirror image: x grows
     * leftwards, y stays up (see bk_camera_px_to_cm). */
    double m = c->rod_side == BK_ROD_LEFT ? -1.0 : 1.0;
    e[0] = m * cos(a);
    e[1] = -sin(a);
    nrm[0] = -m * sin(a);
    nrm[1] = -cos(a);
}

/* On the first frame: camera.polarity = auto takes the polarity the image
 * shows (camera/calib); a forced one that the image clearly contradicts is
 * kept, with a warning, since it is the likely cause of a poor track. */
static void trk_polarity(bk_tracker *t, const bk_image *img)
{
    double agree = 0;
    size_t votes = 0;
    int seen = bk_calib_polarity(img, t->cpx.polarity, &agree, &votes);
    if (t->calib.polarity == BK_POLARITY_AUTO) {
        t->calib.polarity = seen;
        if (votes < 10 || agree < 0.75)
            bk_warn("camera.polarity = auto: the first frame does not tell clearly (%.0f %% of %zu"
                    " columns with a line show a %s one); taking %s, set camera.polarity to be sure",
                    100 * agree, votes, seen ? "bright" : "dark", seen ? "bright" : "dark");
    } else if (seen != t->calib.polarity && votes >= 10 && agree >= 0.75) {
        const char *names[2] = {"dark", "bright"};
        bk_warn("camera.polarity = %s, but the first frame shows a %s filament (%.0f %% of %zu"
                " columns across the middle of the frame); set camera.polarity = %s or auto",
                names[t->calib.polarity], names[seen], 100 * agree, votes, names[seen]);
    }
    t->pol = t->calib.polarity == BK_POLARITY_DARK ? -1.0 : 1.0;
}

/* On the first frame: a camera.rod_side that the frame clearly contradicts
 * (camera/calib sees the rod on the other side) is kept, with a warning:
 * the walk, the clamps and the x axis would all be mirrored. */
static void trk_rod_side(const bk_tracker *t, const bk_image *img)
{
    double score = 0;
    int pol = t->pol > 0 ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK;
    int seen = bk_calib_rod_side(img, pol, &t->cpx, &score, NULL);
    if (seen < 0 || seen == t->calib.rod_side)
        return;
    const char *names[2] = {"right", "left"};
    bk_warn("camera.rod_side = %s, but the first frame shows the rod leaving it on the %s (%.2f clamp"
            " contrasts between the sides); set camera.rod_side = %s, or let buckle calibrate find it",
            names[t->calib.rod_side == BK_ROD_LEFT], names[seen == BK_ROD_LEFT], score,
            names[seen == BK_ROD_LEFT]);
}

/* camera.clamp_insertion in pixels. */
static double trk_insertion_px(const bk_tracker *t)
{
    return t->calib.clamp_insertion_m * 1e3 / t->calib.mm_per_px;
}

static double trk_axis_row(const bk_camera_calib *c, double col);

/* The clamp finder's search box (columns [box0, box1), rows [box2, box3))
 * for the fixed clamp (moving = 0) or the moving one: the half of the image
 * on that clamp's side, as buckle calibrate searches it, and, once the
 * fixed clamp point is known, only rows within 3 clamp blocks of the axis
 * there (the clamps sit on the axis). */
static void trk_clamp_box(const bk_tracker *t, const bk_image *img, int moving, double box[4])
{
    long w = img->width;
    int right = t->calib.rod_side != BK_ROD_LEFT, hi = right == moving;
    box[0] = hi ? (double)(w / 2) : 0.0;
    box[1] = hi ? (double)w : (double)(w / 2);
    box[2] = 0;
    box[3] = img->height;
    if (t->calib.clamp_col_px >= 0 && t->calib.clamp_row_px >= 0) {
        double r0 = trk_axis_row(&t->calib, box[0]), r1 = trk_axis_row(&t->calib, box[1]);
        box[2] = fmax(0.0, floor(fmin(r0, r1) - 3 * t->cpx.block));
        box[3] = fmin((double)img->height, ceil(fmax(r0, r1) + 3 * t->cpx.block));
    }
}

/* One clamp's inner edge on this frame with camera/calib's finder (the one
 * buckle calibrate uses), found along the calibrated axis: 0 with its
 * (col,row), or -1. */
static int trk_clamp_edge(const bk_tracker *t, const bk_image *img, int moving, double edge[2])
{
    double e[2], nrm[2], box[4];
    trk_axis(&t->calib, e, nrm);
    double d[2] = {moving ? -e[0] : e[0], moving ? -e[1] : e[1]};
    trk_clamp_box(t, img, moving, box);
    bk_calib_clamp cl;
    int pol = t->pol > 0 ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK;
    if (bk_calib_clamp_find(img, pol, &t->cpx, box, NULL, d, &cl))
        return -1;
    edge[0] = cl.edge_px[0];
    edge[1] = cl.edge_px[1];
    return 0;
}

/* The position along the axis (px from the fixed clamp point) of an edge
 * found by trk_clamp_edge, NaN if none. */
static double trk_edge_u(const bk_tracker *t, const bk_image *img, int moving)
{
    double e[2], nrm[2], edge[2];
    if (trk_clamp_edge(t, img, moving, edge))
        return NAN;
    trk_axis(&t->calib, e, nrm);
    return (edge[0] - t->calib.clamp_col_px) * e[0] + (edge[1] - t->calib.clamp_row_px) * e[1];
}

/* Detects the fixed clamp when the calibration leaves it unset: its inner
 * edge with the finder of buckle calibrate, along the calibrated axis; the
 * clamp point is clamp_insertion inside it. */
static int trk_detect_fixed_clamp(bk_tracker *t, const bk_image *img, bk_err *err)
{
    double e[2], nrm[2], edge[2];
    if (trk_clamp_edge(t, img, 0, edge))
        return bk_err_set(err, "track: no fixed clamp found (its edges are not clear: check"
                          " camera.polarity, camera.rod_side and track.clamp_block)");
    trk_axis(&t->calib, e, nrm);
    t->calib.edge_fixed_col_px = edge[0];
    t->calib.edge_fixed_row_px = edge[1];
    t->calib.clamp_col_px = edge[0] - trk_insertion_px(t) * e[0];
    t->calib.clamp_row_px = edge[1] - trk_insertion_px(t) * e[1];
    return 0;
}

/* ---- the column walk ---- */

/* Least-squares line through the last accepted columns, evaluated at col. */
static double trk_extrapolate(const long *cs, const double *ys, int n, long col)
{
    if (n == 1)
        return ys[0];
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++) {
        double x = (double)(cs[i] - col);
        sx += x;
        sy += ys[i];
        sxx += x * x;
        sxy += x * ys[i];
    }
    double det = n * sxx - sx * sx;
    if (fabs(det) < 1e-12)
        return sy / n;
    return (sxx * sy - sx * sxy) / det; /* intercept at x = 0, i.e. at col */
}

/* Row of the axis line at column col. */
static double trk_axis_row(const bk_camera_calib *c, double col)
{
    double e[2], nrm[2];
    trk_axis(c, e, nrm);
    return c->clamp_row_px + (col - c->clamp_col_px) * e[1] / e[0];
}

static void trk_walk(bk_tracker *t, const bk_image *img, bk_track_frame *f)
{
    enum { HIST = 4 };
    long hc[HIST];
    double hy[HIST];
    int nh = 0;
    long gap = 0, last_ok = -1;
    double search = t->px.search;
    /* Walk from the fixed clamp, where the filament leaves along the axis. */
    int dir = t->calib.rod_side == BK_ROD_RIGHT ? 1 : -1;
    long c0 = dir > 0 ? f->col_first : f->col_last, c1 = dir > 0 ? f->col_last : f->col_first;
    for (long c = c0; dir * (c1 - c) >= 0; c += dir) {
        double g;
        int have_ref = t->have_ref && isfinite(t->ref[c]);
        if (nh == 0)
            g = have_ref ? t->ref[c] : trk_axis_row(&t->calib, (double)c);
        else if (gap > 0 && have_ref && isfinite(t->ref[last_ok]))
            g = t->ref[c] + (f->y_px[last_ok] - t->ref[last_ok]);
        else
            g = trk_extrapolate(hc, hy, nh, c);
        /* The first column gets a wider search: its guess is the weakest. */
        double s = nh == 0 ? 2 * search : search;
        double row, depth;
        if (trk_fit_column(t, img, c, g, s, &row, &depth) == 0 && fabs(row - g) <= s) {
            f->y_px[c] = f->y_col_px[c] = row;
            f->depth[c] = depth;
            f->visible[c] = 1;
            if (nh == HIST) {
                memmove(hc, hc + 1, (HIST - 1) * sizeof *hc);
                memmove(hy, hy + 1, (HIST - 1) * sizeof *hy);
                nh--;
            }
            hc[nh] = c;
            hy[nh++] = row;
            gap = 0;
            last_ok = c;
        } else if ((double)++gap > t->px.gap && !have_ref) {
            break;
        }
    }
}

/* A blob (dust) on the line changes the profile's depth: columns whose depth
 * is far from the median of their neighbours are dropped as untrustworthy. */
static void trk_reject_outliers(bk_tracker *t, bk_track_frame *f)
{
    const long half = lround(t->px.outlier_window);
    double *d = t->kwork;
    unsigned char *drop = (unsigned char *)(t->kwork + 2 * f->width);
    memset(drop, 0, f->width);
    for (long c = f->col_first; c <= f->col_last; c++) {
        if (!f->visible[c])
            continue;
        size_t n = 0;
        for (long j = c - half; j <= c + half; j++)
            if (j >= f->col_first && j <= f->col_last && j != c && f->visible[j])
                d[n++] = f->depth[j];
        if (n < 5)
            continue;
        double m = bk_median_sort(d, n);
        if (f->depth[c] > 1.4 * m || f->depth[c] < 0.6 * m)
            drop[c] = 1;
    }
    for (long c = f->col_first; c <= f->col_last; c++)
        if (drop[c]) {
            f->visible[c] = 0;
            f->y_px[c] = f->y_col_px[c] = f->depth[c] = NAN;
        }
}

static void trk_ends(bk_tracker *t, const bk_image *img, bk_track_frame *f)
{
    double e[2], nrm[2];
    trk_axis(&t->calib, e, nrm);
    f->fixed_end_px[0] = t->calib.clamp_col_px;
    f->fixed_end_px[1] = t->calib.clamp_row_px;
    /* The filament ends inside the clamps, camera.clamp_insertion inside
     * each edge. Without it, how deep is measured on the fixed clamp
     * (detected inner edge minus calibrated end) and assumed equal on the
     * moving one, so both ends are defined alike. */
    double fixed_edge = trk_edge_u(t, img, 0);
    double depth_in = t->calib.clamp_insertion_m > 0 ? trk_insertion_px(t)
                      : isfinite(fixed_edge) && fixed_edge > 0 ? fixed_edge : 0.0;
    double moving_edge = trk_edge_u(t, img, 1), u = moving_edge + depth_in;
    for (int k = 0; k < 2; k++) {
        double p0 = k ? t->calib.clamp_row_px : t->calib.clamp_col_px;
        f->fixed_edge_px[k] = isfinite(fixed_edge) ? p0 + fixed_edge * e[k] : NAN;
        f->moving_edge_px[k] = p0 + moving_edge * e[k];
    }
    f->moving_end_px[0] = t->calib.clamp_col_px + u * e[0];
    f->moving_end_px[1] = t->calib.clamp_row_px + u * e[1];
    f->moving_end_cm = u * t->calib.mm_per_px * 0.1;
    double m = t->px.clamp_margin;
    int right = t->calib.rod_side == BK_ROD_RIGHT;
    double fixed = f->fixed_end_px[0] + (right ? m : -m);
    double moving = isfinite(u) ? f->moving_end_px[0] + (right ? -m : m)
                                : (right ? img->width - 1 : 0);
    double lo = right ? fixed : moving, hi = right ? moving : fixed;
    /* Strictly more than the margin from either edge. */
    f->col_first = (int)floor(lo) + 1;
    f->col_last = (int)ceil(hi) - 1;
    if (f->col_first < 0) f->col_first = 0;
    if (f->col_last > img->width - 1) f->col_last = img->width - 1;
}

/* ---- the centre-line ---- */

/* Each column's fit alone is limited by the pixel noise (Cramer-Rao: about
 * 0.09 px at noise 6 on the paper's frames); the centre-line is smooth over
 * many pixels, so the curve is fitted to all the columns at once: a local
 * cubic in x with Gaussian weights of sigma px.curve, each column weighted
 * by its precision (depth^2: the Fisher information of a line position
 * grows with the square of its depth). A cubic is exact on cubics; on a
 * smooth curve its error is sigma^4 y^(4) / 8, under 0.01 px on the paper's
 * shapes at the default 2 mm (3.2 px). Columns far off the first fit (a wrong peak, a
 * speck) lose their weight and the fit is repeated; they keep their place
 * on the curve. */
static void trk_curve_fit(bk_tracker *t, bk_track_frame *f)
{
    if (!(t->px.curve > 0))
        return;
    double *x = t->kwork, *y = x + f->width, *w = y + f->width, *out = w + f->width;
    double *r = out + f->width;
    size_t n = 0;
    for (long c = f->col_first; c <= f->col_last; c++)
        if (f->visible[c] && isfinite(f->y_col_px[c])) {
            x[n] = (double)c;
            y[n] = f->y_col_px[c];
            w[n++] = f->depth[c] > 0 ? f->depth[c] * f->depth[c] : 0.0;
        }
    if (n < 8)
        return;
    trk_local_poly(x, y, w, n, t->px.curve, 3, out);
    /* Robust scale of the residuals: 1.4826 x their median absolute value. */
    for (size_t i = 0; i < n; i++)
        r[i] = fabs(y[i] - out[i]);
    double scale = 1.4826 * bk_median_sort(r, n), cut = fmax(5 * scale, 0.25);
    int dropped = 0;
    for (size_t i = 0; i < n; i++)
        if (fabs(y[i] - out[i]) > cut) {
            w[i] = 0;
            dropped = 1;
        }
    if (dropped)
        trk_local_poly(x, y, w, n, t->px.curve, 3, out);
    for (size_t i = 0; i < n; i++)
        f->y_px[(size_t)x[i]] = out[i];
}

/* Why a frame's coverage is low, in words, for the error message: an
 * image of a few grey levels, the clamp point outside the image, the wrong polarity (the walk with the
 * other one tracks much more), the filament leaving the image (the walk
 * ended near its top or bottom edge), else a faint or lost line. */
static void trk_diagnose(bk_tracker *t, const bk_image *img, bk_track_frame *f)
{
    const bk_camera_calib *c = &t->calib;
    long w = img->width, h = img->height;
    /* A thresholded (1- or 2-bit) image has no line profile to fit. */
    float lv[5];
    int nl = 0;
    for (size_t i = 0, np = (size_t)w * (size_t)h; i < np && nl < 5; i++) {
        int k = 0;
        while (k < nl && lv[k] != img->lum[i])
            k++;
        if (k == nl)
            lv[nl++] = img->lum[i];
    }
    if (nl <= 4) {
        snprintf(f->cause, sizeof f->cause,
                 "the image holds only %d grey levels (a 1- or 2-bit or thresholded file?): the "
                 "line's profile cannot be fitted; use the camera's grey-level frames", nl);
        return;
    }
    if (c->clamp_col_px < 0 || c->clamp_col_px > w - 1 || c->clamp_row_px < 0 ||
        c->clamp_row_px > h - 1) {
        snprintf(f->cause, sizeof f->cause,
                 "the fixed clamp point (%.1f, %.1f) px lies outside the %ldx%ld image "
                 "(camera.clamp_col, camera.clamp_row)", c->clamp_col_px, c->clamp_row_px, w, h);
        return;
    }
    /* The same walk with the other polarity, into a scratch frame. */
    bk_track_frame g;
    if (bk_track_frame_alloc(&g, f->width, NULL) == 0) {
        for (size_t k = 0; k < g.width; k++) {
            g.y_px[k] = g.y_col_px[k] = g.depth[k] = NAN;
            g.visible[k] = 0;
        }
        g.col_first = f->col_first;
        g.col_last = f->col_last;
        t->pol = -t->pol;
        trk_walk(t, img, &g);
        t->pol = -t->pol;
        size_t n = 0;
        for (long k = g.col_first; k <= g.col_last; k++)
            n += g.visible[k];
        bk_track_frame_free(&g);
        double cov = (double)n / (double)f->n_expected;
        if (cov >= t->p.min_coverage || (cov > 0.5 && cov > 2 * f->coverage)) {
            const char *other = t->pol < 0 ? "bright" : "dark";
            snprintf(f->cause, sizeof f->cause,
                     "polarity: the filament looks %s, not %s (the other polarity tracks %.1f %% of "
                     "the columns; set camera.polarity = %s)", other, t->pol < 0 ? "dark" : "bright",
                     100 * cov, other);
            return;
        }
    }
    /* The last column tracked in the direction of the walk. */
    int dir = c->rod_side == BK_ROD_RIGHT ? 1 : -1;
    long last = -1;
    for (long k = f->col_first; k <= f->col_last; k++)
        if (f->visible[k] && (last < 0 || dir > 0))
            last = k;
    if (last >= 0) {
        double row = f->y_col_px[last], edge = t->px.search + t->px.fit_half + 1;
        if (row < edge || row > (double)(h - 1) - edge) {
            snprintf(f->cause, sizeof f->cause,
                     "the filament leaves the image at column %ld (row %.1f of %ld)", last, row, h);
            return;
        }
    }
    if (last < 0)
        snprintf(f->cause, sizeof f->cause,
                 "no line found near the fixed clamp at (%.1f, %.1f) px: check camera.clamp_col, "
                 "clamp_row, axis_deg and track.min_depth (%g)", c->clamp_col_px, c->clamp_row_px,
                 t->p.min_depth);
    else
        snprintf(f->cause, sizeof f->cause,
                 "the line is lost after column %ld: too faint or noisy for track.min_depth (%g), "
                 "or a wrong camera.axis_deg", last, t->p.min_depth);
}

int bk_tracker_step(bk_tracker *t, const bk_image *img, bk_track_frame *f, bk_err *err)
{
    if (!img || !img->lum || img->width < 40 || img->height < 20)
        return bk_err_set(err, "track: frame too small or empty");
    if (f->width != (size_t)img->width)
        return bk_err_set(err, "track: result has %zu columns, frame %d", f->width, img->width);
    if (trk_prepare(t, img, err))
        return -1;
    if (!t->polarity_checked) {
        trk_polarity(t, img);
        trk_rod_side(t, img);
    }
    t->polarity_checked = 1;
    if ((t->calib.clamp_col_px < 0 || t->calib.clamp_row_px < 0) &&
        t->calib.edge_fixed_col_px >= 0 && t->calib.edge_fixed_row_px >= 0) {
        /* An edge from buckle calibrate: the point is clamp_insertion inside. */
        double e[2], nrm[2];
        trk_axis(&t->calib, e, nrm);
        t->calib.clamp_col_px = t->calib.edge_fixed_col_px - trk_insertion_px(t) * e[0];
        t->calib.clamp_row_px = t->calib.edge_fixed_row_px - trk_insertion_px(t) * e[1];
    }
    if ((t->calib.clamp_col_px < 0 || t->calib.clamp_row_px < 0) &&
        trk_detect_fixed_clamp(t, img, err))
        return -1;
    for (size_t c = 0; c < f->width; c++) {
        f->y_px[c] = f->y_col_px[c] = f->y_smooth_px[c] = f->depth[c] = NAN;
        f->visible[c] = 0;
    }
    trk_ends(t, img, f);
    if (f->col_last < f->col_first)
        return bk_err_set(err, "track: no columns between the clamps");
    trk_walk(t, img, f);
    trk_reject_outliers(t, f);
    trk_curve_fit(t, f);
    f->n_expected = (size_t)(f->col_last - f->col_first + 1);
    f->n_tracked = 0;
    for (long c = f->col_first; c <= f->col_last; c++)
        f->n_tracked += f->visible[c];
    f->coverage = (double)f->n_tracked / (double)f->n_expected;
    f->low_coverage = f->coverage < t->p.min_coverage;
    f->cause[0] = 0;
    if (f->low_coverage)
        trk_diagnose(t, img, f);
    f->smooth_m = bk_track_smooth_choose(f, &t->calib, &t->p, t->kwork);
    trk_smooth_frame(f, &t->calib, &t->p, f->smooth_m / (t->calib.mm_per_px * 1e-3),
                     f->y_smooth_px, t->kwork);
    f->kappa = bk_track_kappa(f, &t->calib, &t->p, -1.0, t->kwork);
    /* This frame is the next one's reference shape. */
    memcpy(t->ref, f->y_px, f->width * sizeof *t->ref);
    t->have_ref = f->n_tracked > 0;
    return 0;
}

int bk_tracker_step_frame(bk_tracker *t, const bk_frame *fr, bk_track_frame *out, bk_err *err)
{
    if (!fr || !fr->px || fr->width <= 0 || fr->height <= 0 || fr->max == 0)
        return bk_err_set(err, "track: empty frame");
    size_t np = (size_t)fr->width * (size_t)fr->height;
    if (bk_grow((void **)&t->lum, &t->n_lum, np, sizeof *t->lum, err, "the tracker") != 0)
        return -1;
    /* The same arithmetic as the PNG reader's, so an 8- or 16-bit grey PNG
     * tracks identically through either path. */
    double full = (double)fr->max;
    for (size_t i = 0; i < np; i++)
        t->lum[i] = (float)((double)fr->px[i] / full);
    bk_image img = {fr->width, fr->height, t->lum, NULL, 0, NULL, NULL};
    return bk_tracker_step(t, &img, out, err);
}

/* ---- smoothing and kappa ---- */

/* Solves the n x n system in the first n columns of m (right-hand side in
 * column n) by Gaussian elimination with partial pivoting. */
static int trk_solve_small(int n, double m[4][5], double *x)
{
    for (int col = 0; col < n; col++) {
        int piv = col;
        for (int r = col + 1; r < n; r++)
            if (fabs(m[r][col]) > fabs(m[piv][col]))
                piv = r;
        if (!(fabs(m[piv][col]) > 1e-12))
            return -1;
        for (int q = 0; q <= n; q++) {
            double tmp = m[col][q];
            m[col][q] = m[piv][q];
            m[piv][q] = tmp;
        }
        for (int r = col + 1; r < n; r++) {
            double f = m[r][col] / m[col][col];
            for (int q = col; q <= n; q++)
                m[r][q] -= f * m[col][q];
        }
    }
    for (int r = n - 1; r >= 0; r--) {
        double acc = m[r][n];
        for (int q = r + 1; q < n; q++)
            acc -= m[r][q] * x[q];
        x[r] = acc / m[r][r];
    }
    return 0;
}

void bk_track_smooth_xy(const double *x, const double *y, size_t n, double sigma,
                        int degree, double *out)
{
    trk_local_poly(x, y, NULL, n, sigma, degree, out);
}

/* bk_track_smooth_xy with a weight per sample (NULL: all 1): each sample's
 * Gaussian kernel weight times wt[j]. A sample of weight 0 is still
 * evaluated, from its neighbours. */
static void trk_local_poly(const double *x, const double *y, const double *wt, size_t n,
                           double sigma, int degree, double *out)
{
    if (!(sigma > 0)) {
        memcpy(out, y, n * sizeof *out);
        return;
    }
    if (degree < 1) degree = 1;
    if (degree > 3) degree = 3;
    const int np = degree + 1;
    /* 5 sigma: a kernel cut at 3 sigma leaks enough high-frequency noise
     * into the second differences to fake inflection points. */
    const double reach = 5 * sigma;
    size_t lo = 0;
    for (size_t i = 0; i < n; i++) {
        while (x[lo] < x[i] - reach)
            lo++;
        /* Weighted moments in t = offset / sigma (well scaled for any sigma). */
        double mom[7] = {0}, ty[4] = {0};
        int cnt = 0;
        for (size_t j = lo; j < n && x[j] <= x[i] + reach; j++) {
            double t = (x[j] - x[i]) / sigma, w = exp(-0.5 * t * t), pw = w;
            if (wt) {
                if (!(wt[j] > 0))
                    continue;
                pw = w *= wt[j];
            }
            for (int k = 0; k <= 2 * degree; k++, pw *= t) {
                mom[k] += pw;
                if (k < np)
                    ty[k] += pw * y[j];
            }
            cnt++;
        }
        double m[4][5], coef[4];
        for (int r = 0; r < np; r++) {
            for (int q = 0; q < np; q++)
                m[r][q] = mom[r + q];
            m[r][np] = ty[r];
        }
        /* Too few points for the polynomial: keep the sample. */
        out[i] = cnt < 2 * np || trk_solve_small(np, m, coef) ? y[i] : coef[0];
    }
}

void bk_track_smooth(const double *y, size_t n, double sigma_px, int degree, double *out)
{
    /* Gaps (NaN) are skipped: pack the finite samples with their columns. */
    double *x = calloc(3 * n + 1, sizeof *x);
    if (!x) {
        memcpy(out, y, n * sizeof *out);
        return;
    }
    double *yy = x + n, *ss = x + 2 * n;
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(y[i])) {
            x[m] = (double)i;
            yy[m++] = y[i];
        }
    bk_track_smooth_xy(x, yy, m, sigma_px, degree, ss);
    for (size_t i = 0, k = 0; i < n; i++)
        out[i] = isfinite(y[i]) ? ss[k++] : NAN;
    free(x);
}

typedef struct trk_pt {
    double x, y;
    long col;  /* column of a real sample, -1 for a mirrored one */
} trk_pt;

static int cmp_pt(const void *a, const void *b)
{
    double x = ((const trk_pt *)a)->x, y = ((const trk_pt *)b)->x;
    return (x > y) - (x < y);
}

/* Smooths the tracked columns of f into out[col] (NaN elsewhere). With
 * mirroring, the clamps' boundary conditions (y = y' = 0 at each filament
 * end) are used by continuing the curve evenly across each end, relative
 * to the axis, so the smoothing window is never one-sided there. */
static void trk_smooth_frame(const bk_track_frame *f, const bk_camera_calib *c,
                             const bk_track_params *p, double sigma_px, double *out,
                             double *work)
{
    size_t w = f->width, n = 0;
    trk_pt *pt = (trk_pt *)(void *)work; /* 3 w points = 9 w doubles */
    double *xs = work + 9 * w, *ys = work + 12 * w, *ss = work + 15 * w;
    double ends[2] = {f->fixed_end_px[0], f->moving_end_px[0]};
    double reach = 5 * sigma_px;
    for (size_t col = 0; col < w; col++) {
        out[col] = NAN;
        if (!f->visible[col] || !isfinite(f->y_px[col]))
            continue;
        pt[n++] = (trk_pt){(double)col, f->y_px[col], (long)col};
        for (int e = 0; e < 2 && p->mirror_ends; e++) {
            if (!isfinite(ends[e]) || fabs((double)col - ends[e]) > reach)
                continue;
            double xm = 2 * ends[e] - (double)col;
            double rel = f->y_px[col] - trk_axis_row(c, (double)col);
            pt[n++] = (trk_pt){xm, trk_axis_row(c, xm) + rel, -1};
        }
    }
    qsort(pt, n, sizeof *pt, cmp_pt);
    for (size_t i = 0; i < n; i++) {
        xs[i] = pt[i].x;
        ys[i] = pt[i].y;
    }
    bk_track_smooth_xy(xs, ys, n, sigma_px, (int)p->smooth_degree, ss);
    for (size_t i = 0; i < n; i++)
        if (pt[i].col >= 0)
            out[pt[i].col] = ss[i];
}

bk_kappa bk_track_kappa(const bk_track_frame *f, const bk_camera_calib *c,
                        const bk_track_params *p, double smooth_m, double *work)
{
    size_t w = f->width;
    double *ys = work, *r = work + w, *pos = work + 3 * w;
    const double *src = f->y_px;
    if (smooth_m < 0) {
        src = f->y_smooth_px;
    } else if (smooth_m > 0) {
        trk_smooth_frame(f, c, p, smooth_m / (c->mm_per_px * 1e-3), ys, work + 4 * w);
        src = ys;
    }
    size_t n = 0;
    for (size_t col = 0; col < w; col++) {
        if (!f->visible[col] || !isfinite(src[col]))
            continue;
        double x_cm, y_cm;
        bk_camera_px_to_cm(c, (double)col, src[col], &x_cm, &y_cm);
        r[2 * n] = x_cm * 1e-2;
        r[2 * n + 1] = y_cm * 1e-2;
        n++;
    }
    bk_kappa none = {0, NAN, NAN, NAN};
    if (n < 4)
        return none;
    /* Tracking noise on a straight filament changes sign at random: below
     * this height above its chord the curve has no inflections to count. */
    double dx = r[2 * n - 2] - r[0], dy = r[2 * n - 1] - r[1], len = hypot(dx, dy), dev = 0.0;
    for (size_t i = 0; i < n && len > 0; i++)
        dev = fmax(dev, fabs((r[2 * i] - r[0]) * dy - (r[2 * i + 1] - r[1]) * dx) / len);
    if (dev < p->straight_m)
        return none;
    return bk_kappa_of_curve(r, n, 1, n - 2, (bk_measure)p->measure, p->length, pos);
}

double bk_track_smooth_choose(const bk_track_frame *f, const bk_camera_calib *c,
                              const bk_track_params *p, double *work)
{
    if (p->smooth_mode == BK_SMOOTH_FIXED || !(p->smooth_max > p->smooth_min))
        return p->smooth;
    enum { MAXK = 64 };
    size_t n[MAXK];
    double sig[MAXK];
    int k = 0;
    for (double s = p->smooth_min; s <= p->smooth_max * (1 + 1e-9) && k < MAXK; s *= 1.25) {
        sig[k] = s;
        n[k++] = bk_track_kappa(f, c, p, s, work).n_inflect;
    }
    for (int i = 0; i + 2 < k; i++)
        if (n[i] == n[i + 1] && n[i] == n[i + 2])
            return sig[i];
    return p->smooth;
}
