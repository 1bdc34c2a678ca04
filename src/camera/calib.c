/* calib: owns the finding of a calibration in the image: polarity, the two
 * clamps (centres, heights, inner edges), the axis through them, the clamp
 * points a given insertion inside the edges, and the arc length between the
 * edges. See include/camera/calib.h.
 *
 * As in camera/track, values become a signal v = -lum (dark filament and
 * clamps) or +lum (bright), so the clamps are maxima of v either way.
 *
 * Sub-pixel edges use the area under the edge profile, not a half-level
 * crossing: with the levels I inside and O outside, the samples b_k at unit
 * steps t_k across the edge give edge = t_0 - 1/2 + sum_k (b_k - O)/(I - O).
 * That is exact for a step blurred by any normalised point-spread function
 * (the optics, the pixel's area, a renderer's supersampling), where a
 * linearly interpolated half-level crossing is off by up to about 0.1 px
 * depending on where in its pixel the edge falls. */
#include "camera/calib.h"
#include "base/util.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The frame as a signal, with its polarity. */
typedef struct cal_img {
    const bk_image *img;
    double pol;          /* -1 dark objects, +1 bright */
} cal_img;

static double cal_px(const cal_img *m, long c, long r)
{
    const bk_image *im = m->img;
    if (c < 0) c = 0;
    if (r < 0) r = 0;
    if (c >= im->width) c = im->width - 1;
    if (r >= im->height) r = im->height - 1;
    return m->pol * im->lum[(size_t)r * (size_t)im->width + (size_t)c];
}

/* Bilinear signal at a sub-pixel point (pixel centres at integers). */
static double cal_sample(const cal_img *m, double x, double y)
{
    double fx = floor(x), fy = floor(y), ax = x - fx, ay = y - fy;
    long c = (long)fx, r = (long)fy;
    return (1 - ay) * ((1 - ax) * cal_px(m, c, r) + ax * cal_px(m, c + 1, r)) +
           ay * ((1 - ax) * cal_px(m, c, r + 1) + ax * cal_px(m, c + 1, r + 1));
}

static int cal_inside(const bk_image *im, double x, double y)
{
    return x >= 0 && y >= 0 && x <= im->width - 1 && y <= im->height - 1;
}


/* ---- sizes ---- */

/* The largest edge half-width and band count the fixed arrays hold. */
#define CAL_MAX_EDGE 64
#define CAL_MAX_BAND 256

static int cal_edge_px(const bk_calib_px *px)
{
    long r = lround(px->edge);
    return (int)(r < 2 ? 2 : r > CAL_MAX_EDGE ? CAL_MAX_EDGE : r);
}

int bk_calib_sizes(const bk_track_params *p, double mm_per_px, bk_calib_px *px, bk_err *err)
{
    if (!(mm_per_px > 0))
        return bk_err_input(err, "camera.mm_per_px (%g) must be positive", mm_per_px);
    px->block = bk_track_len_px(p->clamp_block_m, mm_per_px);
    px->edge = bk_track_len_px(p->clamp_edge_m, mm_per_px);
    px->ground_near = bk_track_len_px(p->clamp_ground_near_m, mm_per_px);
    px->ground_far = bk_track_len_px(p->clamp_ground_far_m, mm_per_px);
    px->ground_half = bk_track_len_px(p->clamp_ground_half_m, mm_per_px);
    px->polarity = bk_track_len_px(p->polarity_reach_m, mm_per_px);
    const double s = mm_per_px;
    if (!(px->block >= 3))
        return bk_err_input(err, "track.clamp_block = %g mm is %.3g px at camera.mm_per_px = %g:"
                            " the clamp finder needs at least 3 px", p->clamp_block_m * 1e3,
                            px->block, s);
    if (!(px->edge >= 1.5 && px->edge <= CAL_MAX_EDGE))
        return bk_err_input(err, "track.clamp_edge = %g mm is %.3g px at camera.mm_per_px = %g:"
                            " it must be 1.5 to %d px", p->clamp_edge_m * 1e3, px->edge, s,
                            CAL_MAX_EDGE);
    if (!(px->ground_far > px->ground_near))
        return bk_err_input(err, "track.clamp_ground_far (%g mm) must exceed"
                            " track.clamp_ground_near (%g mm)", p->clamp_ground_far_m * 1e3,
                            p->clamp_ground_near_m * 1e3);
    if (!(px->polarity >= 1))
        return bk_err_input(err, "track.polarity_reach = %g mm is %.3g px at camera.mm_per_px ="
                            " %g: it needs at least 1 px", p->polarity_reach_m * 1e3, px->polarity,
                            s);
    return 0;
}

void bk_calib_sizes_default(bk_calib_px *px)
{
    bk_track_params p;
    bk_err err = {0};
    /* The option table's defaults are valid (a test checks them). */
    if (bk_track_params_defaults(&p, &err) || bk_calib_sizes(&p, 0.63, px, &err))
        abort();
}

/* ---- polarity ---- */

int bk_calib_polarity(const bk_image *img, double reach_px, double *agree, size_t *votes)
{
    /* Line response R(r) = s(r) - (s(r-d) + s(r+d))/2 on the [1 2 1]
     * smoothed column profile s: a linear background gives 0, a narrow line
     * its depth with its sign, and the line's own flanks only half of it
     * with the other sign. Columns of the middle half are clear of the
     * clamps and the rod. d: track.polarity_reach, wider than the line. */
    const long d = reach_px >= 1 ? lround(reach_px) : 1;
    const double min_line = 0.03; /* luminance: 8 grey levels of 255, about 3 noise sigmas */
    long w = img->width, h = img->height;
    size_t dark = 0, bright = 0;
    for (long c = w / 4; c < 3 * w / 4 && h > 2 * d + 4; c += 2) {
        double lo = 0, hi = 0;
        for (long r = d + 1; r < h - d - 1; r++) {
            const float *L = img->lum;
            double s0 = L[(r - 1) * w + c] + 2.0 * L[r * w + c] + L[(r + 1) * w + c];
            double sa = L[(r - d - 1) * w + c] + 2.0 * L[(r - d) * w + c] + L[(r - d + 1) * w + c];
            double sb = L[(r + d - 1) * w + c] + 2.0 * L[(r + d) * w + c] + L[(r + d + 1) * w + c];
            double R = 0.25 * (s0 - 0.5 * (sa + sb));
            lo = R < lo ? R : lo;
            hi = R > hi ? R : hi;
        }
        if (fmax(hi, -lo) < min_line)
            continue;
        if (hi > -lo)
            bright++;
        else
            dark++;
    }
    size_t n = dark + bright;
    if (votes)
        *votes = n;
    if (agree)
        *agree = n ? (double)(dark > bright ? dark : bright) / (double)n : 0.0;
    return bright > dark ? BK_POLARITY_BRIGHT : BK_POLARITY_DARK;
}

/* ---- edges ---- */

/* Mean signal over the offsets o[k] along perp of the point p + t dir. */
static double cal_band(const cal_img *m, const double p[2], const double dir[2],
                       const double perp[2], const double *o, int no, double t)
{
    double s = 0;
    for (int k = 0; k < no; k++)
        s += cal_sample(m, p[0] + t * dir[0] + o[k] * perp[0], p[1] + t * dir[1] + o[k] * perp[1]);
    return s / no;
}

/* The edge met going from p (inside the clamp) along dir, averaged over the
 * band offsets o along perp: a coarse half-level crossing, then the area
 * under the profile between levels measured on either side. r (px, whole,
 * track.clamp_edge) is the profile's half-width: the level inside is taken
 * r to 2r inside the estimate, the one outside 4r/3 to 3r outside, and the
 * area is summed over the 2r samples around it (at 0.63 mm/px: 3 to 6, 4 to
 * 9 and 6 px). Returns the distance t (px) from p, or NaN. */
static double cal_edge(const cal_img *m, const double p[2], const double dir[2],
                       const double perp[2], const double *o, int no, double level, int r)
{
    /* Nothing in the image is further away than its diagonal. */
    const int max_t = m->img->width + m->img->height;
    int tc = 0;
    while (tc < max_t && cal_band(m, p, dir, perp, o, no, tc) > level)
        tc++;
    if (tc == max_t || tc == 0)
        return NAN;
    double est = tc - 0.5;
    int out0 = (int)lround(4.0 * r / 3.0), nin = r + 1, nout = 3 * r - out0 + 1;
    double in[CAL_MAX_EDGE + 1], out[3 * CAL_MAX_EDGE];
    for (int pass = 0; pass < 2; pass++) {
        for (int k = 0; k < nin; k++)
            in[k] = cal_band(m, p, dir, perp, o, no, est - r - k);
        for (int k = 0; k < nout; k++)
            out[k] = cal_band(m, p, dir, perp, o, no, est + out0 + k);
        double I = bk_median_sort(in, (size_t)nin), O = bk_median_sort(out, (size_t)nout);
        if (!(I - O > 0.02))
            return NAN;
        double t0 = floor(est) - (r - 1), sum = 0;
        for (int k = 0; k < 2 * r; k++)
            sum += (cal_band(m, p, dir, perp, o, no, t0 + k) - O) / (I - O);
        est = t0 - 0.5 + sum;
        if (!(fabs(est - (tc - 0.5)) < r))
            return NAN;
    }
    return est;
}

/* The strongest block of clamp size (track.clamp_block: 13 x 13 px at
 * 0.63 mm/px, sampled 7 x 7, every 2 px there) with its centre in columns
 * [c_lo, c_hi) and rows [r_lo, r_hi): a clamp's coarse position. */
static void cal_coarse(const cal_img *m, const bk_calib_px *px, long c_lo, long c_hi, long r_lo,
                       long r_hi, double *col, double *row)
{
    const long half = px->block >= 3 ? lround(0.5 * (px->block - 1)) : 1;
    const long step = half >= 3 ? lround(half / 3.0) : 1;
    long h = m->img->height;
    double best = -INFINITY;
    *col = *row = NAN;
    r_lo = r_lo > half ? r_lo : half;
    r_hi = r_hi < h - half ? r_hi : h - half;
    for (long r = r_lo; r < r_hi; r += step)
        for (long c = c_lo + half; c < c_hi - half; c += step) {
            double s = 0;
            for (long i = -half; i <= half; i += step)
                for (long j = -half; j <= half; j += step)
                    s += cal_px(m, c + j, r + i);
            if (s > best) {
                best = s;
                *col = (double)c;
                *row = (double)r;
            }
        }
}

/* Transverse centre and height of a clamp at point p (inside it), d the
 * direction towards the gap between the clamps: the top and bottom edges
 * along +-n, each averaged over axial offsets ax[]. Moves p onto the centre.
 * Returns the height or NaN. */
static double cal_across(const cal_img *m, double p[2], const double d[2], const double *ax,
                         int nax, double level, int r)
{
    double n[2] = {-d[1], d[0]}, mn[2] = {d[1], -d[0]};
    double up = cal_edge(m, p, n, d, ax, nax, level, r);
    double dn = cal_edge(m, p, mn, d, ax, nax, level, r);
    if (!isfinite(up) || !isfinite(dn))
        return NAN;
    double shift = 0.5 * (up - dn);
    p[0] += shift * n[0];
    p[1] += shift * n[1];
    return up + dn;
}

/* Inner edge of the clamp at centre p along d, on bands at 22 to 42 % of
 * the height on both sides of the axis (but at least r px off it), clear of
 * the filament (which runs along the axis) and of the rod (outside the
 * clamp's far end); the bands are sampled every 0.5 px. */
static double cal_along(const cal_img *m, const double p[2], const double d[2], double height,
                        double level, int r)
{
    double n[2] = {-d[1], d[0]}, o[CAL_MAX_BAND];
    int no = 0;
    double v0 = fmax(r, 0.22 * height), v1 = 0.42 * height;
    for (double v = v0; v <= v1 + 1e-9 && no + 2 <= CAL_MAX_BAND; v += 0.5) {
        o[no++] = v;
        o[no++] = -v;
    }
    if (no == 0) {
        o[no++] = v0;
        o[no++] = -v0;
    }
    return cal_edge(m, p, d, n, o, no, level, r);
}

/* Refines one clamp from its coarse position c0 (col,row): levels, centre,
 * height, inner edge along d (the unit vector from this clamp towards the
 * other). */
static int cal_clamp(const cal_img *m, const bk_calib_px *px, const double c0[2],
                     const double d[2], bk_calib_clamp *out)
{
    const int r = cal_edge_px(px);
    double v[9];
    int k = 0;
    for (int i = -1; i <= 1; i++)
        for (int j = -1; j <= 1; j++)
            v[k++] = cal_sample(m, c0[0] + j, c0[1] + i);
    double inside = bk_median_sort(v, 9);
    /* The ground: track.clamp_ground_near to _far into the gap (4 steps),
     * over +-clamp_ground_half across (11 steps); at 0.63 mm/px 25 to 40 px
     * every 5, and +-10 px every 2. */
    double g[44];
    int ng = 0;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 11; j++) {
            double t = px->ground_near + i * (px->ground_far - px->ground_near) / 3.0;
            double s = -px->ground_half + j * px->ground_half / 5.0;
            double x = c0[0] + t * d[0] - s * d[1], y = c0[1] + t * d[1] + s * d[0];
            if (cal_inside(m->img, x, y))
                g[ng++] = cal_sample(m, x, y);
        }
    double ground = bk_median_sort(g, (size_t)ng);
    if (!(inside - ground > 0.05))
        return -1;
    double level = 0.5 * (inside + ground);
    double p[2] = {c0[0], c0[1]};
    /* Across first at +-(r - 1) px along the axis from c0 ... */
    double around[2 * CAL_MAX_EDGE + 1];
    int na = 0;
    for (int i = -(r - 1); i <= r - 1; i++)
        around[na++] = i;
    double h = cal_across(m, p, d, around, na, level, r);
    if (!isfinite(h))
        return -1;
    double ue = cal_along(m, p, d, h, level, r);
    if (!isfinite(ue))
        return -1;
    /* ... then once more at r/2 to 3r/2 inside the inner edge (1.5 to 4.5 px
     * at 0.63 mm/px), where the clamp meets the filament. */
    double q[2] = {p[0] + (ue - r) * d[0], p[1] + (ue - r) * d[1]};
    double near_edge[CAL_MAX_EDGE + 1];
    int nn = 0;
    for (int i = 0; i <= r; i++)
        near_edge[nn++] = -0.5 * r + i;
    h = cal_across(m, q, d, near_edge, nn, level, r);
    if (!isfinite(h))
        return -1;
    ue = cal_along(m, q, d, h, level, r);
    if (!isfinite(ue))
        return -1;
    out->centre_px[0] = q[0];
    out->centre_px[1] = q[1];
    out->edge_px[0] = q[0] + ue * d[0];
    out->edge_px[1] = q[1] + ue * d[1];
    out->height_px = h;
    out->contrast = inside - ground;
    return 0;
}

/* The checks both finders start with: a frame large enough to hold two
 * clamps, and the sizes (NULL: the defaults, filled into *def). */
static int cal_frame_check(const bk_image *img, const bk_calib_px **sizes, bk_calib_px *def, bk_err *err)
{
    if (!*sizes) {
        bk_calib_sizes_default(def);
        *sizes = def;
    }
    if (!img || !img->lum || img->width < 60 || img->height < 30)
        return bk_err_set(err, "calibrate: frame too small or empty");
    return 0;
}

/* Axis direction d from the fixed clamp's centre to the moving one's, then
 * both clamps again along it: the centres measured near the edges lie on
 * the axis, the edges are where the axis crosses them. */
int bk_calib_find(const bk_image *img, int polarity, int rod_side, const bk_calib_px *sizes,
                  bk_calib_found *out, bk_err *err)
{
    memset(out, 0, sizeof *out);
    bk_calib_px def;
    if (cal_frame_check(img, &sizes, &def, err))
        return -1;
    double agree = 0;
    size_t votes = 0;
    int found = bk_calib_polarity(img, sizes->polarity, &agree, &votes);
    out->polarity = polarity == BK_POLARITY_AUTO ? found : polarity;
    out->polarity_agree = found == out->polarity ? agree : 1.0 - agree;
    out->polarity_votes = votes;
    cal_img m = {img, out->polarity == BK_POLARITY_BRIGHT ? 1.0 : -1.0};
    long w = img->width, h = img->height;
    int right = rod_side != BK_ROD_LEFT;
    double cf[2], cm[2];
    cal_coarse(&m, sizes, right ? 0 : w / 2, right ? w / 2 : w, 0, h, &cf[0], &cf[1]);
    cal_coarse(&m, sizes, right ? w / 2 : 0, right ? w : w / 2, 0, h, &cm[0], &cm[1]);
    if (!isfinite(cf[0]) || !isfinite(cm[0]))
        return bk_err_set(err, "calibrate: no clamps found");
    double e[2] = {right ? 1.0 : -1.0, 0.0};
    for (int it = 0; it < 3; it++) {
        double me[2] = {-e[0], -e[1]};
        if (cal_clamp(&m, sizes, cf, e, &out->fixed))
            return bk_err_set(err, "calibrate: the fixed clamp near (%.0f, %.0f) px has no clear"
                              " edges (polarity %s?)", cf[0], cf[1],
                              out->polarity == BK_POLARITY_BRIGHT ? "bright" : "dark");
        if (cal_clamp(&m, sizes, cm, me, &out->moving))
            return bk_err_set(err, "calibrate: the moving clamp near (%.0f, %.0f) px has no clear"
                              " edges (polarity %s?)", cm[0], cm[1],
                              out->polarity == BK_POLARITY_BRIGHT ? "bright" : "dark");
        double dx = out->moving.centre_px[0] - out->fixed.centre_px[0];
        double dy = out->moving.centre_px[1] - out->fixed.centre_px[1], len = hypot(dx, dy);
        /* Sanity bounds in clamp blocks (20 and 10 px at 0.63 mm/px). */
        if (!(len > 1.5 * sizes->block))
            return bk_err_set(err, "calibrate: the clamps found are %.1f px apart", len);
        e[0] = dx / len;
        e[1] = dy / len;
        for (int k = 0; k < 2; k++) {
            cf[k] = out->fixed.centre_px[k];
            cm[k] = out->moving.centre_px[k];
        }
    }
    out->e[0] = e[0];
    out->e[1] = e[1];
    /* axis_deg: e = (m cos a, -sin a) with m = -1 for the rod on the left
     * (the mirror-image setup of camera/camera.h). */
    double mir = right ? 1.0 : -1.0;
    out->axis_deg = atan2(-e[1], mir * e[0]) * 180.0 / M_PI;
    out->edge_dist_px = (out->moving.edge_px[0] - out->fixed.edge_px[0]) * e[0] +
                        (out->moving.edge_px[1] - out->fixed.edge_px[1]) * e[1];
    if (!(out->edge_dist_px > 0.75 * sizes->block))
        return bk_err_set(err, "calibrate: the clamp edges found overlap (%.1f px apart)",
                          out->edge_dist_px);
    return 0;
}

/* The mean signal of rows r-1..r+1 at column c. */
static double cal_col3(const cal_img *m, long c, long r)
{
    return (cal_px(m, c, r - 1) + cal_px(m, c, r) + cal_px(m, c, r + 1)) / 3.0;
}

/* Which side the rod leaves the image: the strongest clamp-sized block in
 * each half of the frame, and beyond each, along its row out to the image
 * edge (from 1.5 blocks past its centre, clear of the clamp), the median
 * signal. The rod carries on from its clamp to the edge; the other side
 * shows the ground, or nothing when the fixed clamp touches the edge. */
int bk_calib_rod_side(const bk_image *img, int polarity, const bk_calib_px *sizes, double *score,
                      bk_err *err)
{
    bk_calib_px def;
    if (cal_frame_check(img, &sizes, &def, err))
        return -1;
    if (polarity == BK_POLARITY_AUTO)
        polarity = bk_calib_polarity(img, sizes->polarity, NULL, NULL);
    cal_img m = {img, polarity == BK_POLARITY_BRIGHT ? 1.0 : -1.0};
    long w = img->width, h = img->height;
    size_t np = (size_t)w * (size_t)h, ng = 0;
    double *buf = malloc((np / 7 + (size_t)w + 2) * sizeof *buf);
    if (!buf)
        return bk_err_nomem(err, "the rod side");
    /* The ground: the frame's median signal (filament and clamps cover
     * little of it); sampled every 7th pixel. */
    for (size_t i = 0; i < np; i += 7)
        buf[ng++] = m.pol * img->lum[i];
    double ground = bk_median_sort(buf, ng);
    double beyond[2], inside[2];
    for (int side = 0; side < 2; side++) {
        double c0, r0;
        cal_coarse(&m, sizes, side ? w / 2 : 0, side ? w : w / 2, 0, h, &c0, &r0);
        beyond[side] = -INFINITY;
        inside[side] = NAN;
        if (!isfinite(c0))
            continue;
        long c = lround(c0), up = lround(r0), dn = up;
        inside[side] = cal_col3(&m, c, up);
        /* The block may sit anywhere across a taller clamp: the rod leaves
         * from the clamp's middle, between its half-level crossings. */
        double level = 0.5 * (inside[side] + ground);
        while (up > 0 && cal_px(&m, c, up - 1) > level)
            up--;
        while (dn < h - 1 && cal_px(&m, c, dn + 1) > level)
            dn++;
        long row = (up + dn) / 2;
        long from = lround(side ? c0 + 1.5 * sizes->block : c0 - 1.5 * sizes->block);
        size_t n = 0;
        for (long cc = from; cc >= 0 && cc < w; cc += side ? 1 : -1)
            buf[n++] = cal_col3(&m, cc, row);
        if (n > 0)
            beyond[side] = bk_median_sort(buf, n);
    }
    free(buf);
    double contrast = fmin(inside[0], inside[1]) - ground;
    if (!(contrast > 0.05))
        return bk_err_input(err, "calibrate: no clamps to tell the rod side by; set camera.rod_side");
    /* How far the rod side's run stands above the other's, in clamp contrasts. */
    double b0 = isfinite(beyond[0]) ? beyond[0] : ground, b1 = isfinite(beyond[1]) ? beyond[1] : ground;
    double sc = (b1 - b0) / contrast;
    if (score)
        *score = fabs(sc);
    if (!(fabs(sc) > 0.5))
        return bk_err_input(err, "calibrate: cannot tell the rod side (the signal beyond the clamps"
                            " differs by %.0f %% of a clamp's contrast); set camera.rod_side",
                            100 * fabs(sc));
    return sc > 0 ? BK_ROD_RIGHT : BK_ROD_LEFT;
}

int bk_calib_clamp_find(const bk_image *img, int polarity, const bk_calib_px *sizes,
                        const double box[4], const double c0[2], const double d[2],
                        bk_calib_clamp *out)
{
    cal_img m = {img, polarity == BK_POLARITY_BRIGHT ? 1.0 : -1.0};
    double c[2] = {c0 ? c0[0] : NAN, c0 ? c0[1] : NAN};
    if (!c0)
        cal_coarse(&m, sizes, (long)box[0], (long)box[1], (long)box[2], (long)box[3], &c[0], &c[1]);
    if (!isfinite(c[0]) || !isfinite(c[1]))
        return -1;
    return cal_clamp(&m, sizes, c, d, out);
}

void bk_calib_points(const bk_calib_found *f, double insertion_px, double fixed_px[2],
                     double moving_px[2])
{
    for (int k = 0; k < 2; k++) {
        fixed_px[k] = f->fixed.edge_px[k] - insertion_px * f->e[k];
        moving_px[k] = f->moving.edge_px[k] + insertion_px * f->e[k];
    }
}

void bk_calib_apply(const bk_calib_found *f, double insertion_m, bk_camera_calib *c)
{
    double ins_px = insertion_m * 1e3 / c->mm_per_px, fp[2], mp[2];
    bk_calib_points(f, ins_px, fp, mp);
    c->polarity = f->polarity;
    c->axis_deg = f->axis_deg;
    c->clamp_insertion_m = insertion_m;
    c->clamp_col_px = fp[0];
    c->clamp_row_px = fp[1];
    c->edge_fixed_col_px = f->fixed.edge_px[0];
    c->edge_fixed_row_px = f->fixed.edge_px[1];
    c->edge_moving_col_px = f->moving.edge_px[0];
    c->edge_moving_row_px = f->moving.edge_px[1];
}

double bk_calib_arc_px(const bk_track_frame *tf, const bk_calib_found *f)
{
    const double *e = f->e, *a = f->fixed.edge_px, *b = f->moving.edge_px;
    double px = a[0], py = a[1], len = 0;
    size_t n = 0;
    /* Columns in the order the walk goes, from the fixed clamp. */
    int dir = e[0] >= 0 ? 1 : -1;
    long w = (long)tf->width;
    for (long i = 0; i < w; i++) {
        long c = dir > 0 ? i : w - 1 - i;
        double y = tf->y_smooth_px[c];
        if (!tf->visible[c] || !isfinite(y))
            continue;
        double u = ((double)c - a[0]) * e[0] + (y - a[1]) * e[1];
        if (!(u > 0 && u < f->edge_dist_px))
            continue;
        len += hypot((double)c - px, y - py);
        px = (double)c;
        py = y;
        n++;
    }
    if (n < 10)
        return NAN;
    return len + hypot(b[0] - px, b[1] - py);
}
