/* support_frames: synthetic camera frames with exact ground truth for the
 * tracker tests (see tests/support_frames.h). Written from the geometry of
 * the experiment, not from the tracker: nothing here calls src/camera. */
#define _XOPEN_SOURCE 700 /* nftw */
#include "support_frames.h"

#include <ftw.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

static double straight(double x_cm, const void *ctx)
{
    (void)x_cm;
    (void)ctx;
    return 0.0;
}

void bk_sf_defaults(bk_sf_params *p)
{
    memset(p, 0, sizeof *p);
    p->width = 586;
    p->height = 278;
    p->mm_per_px = 0.63;
    p->origin_col = 62.3413;
    p->origin_row = 138.5;
    p->x_end_cm = 29.0;
    p->curve = straight;
    p->bg = 200;
    p->gradient = 0.1;
    p->gradient_dir_deg = 30;
    p->noise = 3;
    p->line_sigma_px = 1.0;
    p->contrast = 0.35;
    p->clamps = 1;
    p->seed = 12345;
}

/* cm (x along the axis, y up) to pixel coordinates. */
static void sf_cm_to_px(const bk_sf_params *p, double x, double y, double *col, double *row)
{
    double s = p->mm_per_px * 0.1, a = p->rot_deg * M_PI / 180.0;
    *col = p->origin_col + (cos(a) * x - sin(a) * y) / s;
    *row = p->origin_row - (sin(a) * x + cos(a) * y) / s;
}

void bk_sf_moving_end(const bk_sf_params *p, double *col, double *row)
{
    sf_cm_to_px(p, p->x_end_cm, p->curve(p->x_end_cm, p->ctx), col, row);
}

static double sf_seg_dist2(double px, double py, const double *a, const double *b)
{
    double dx = b[0] - a[0], dy = b[1] - a[1];
    double t = ((px - a[0]) * dx + (py - a[1]) * dy) / (dx * dx + dy * dy);
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double ex = a[0] + t * dx - px, ey = a[1] + t * dy - py;
    return ex * ex + ey * ey;
}

/* xorshift64* and Box-Muller: reproducible noise without libc's rand. */
static double sf_uniform(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return ((double)((*s * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
}

static double sf_gauss(uint64_t *s)
{
    double u = sf_uniform(s), v = sf_uniform(s);
    return sqrt(-2 * log(u)) * cos(2 * M_PI * v);
}

/* 1 inside the clamps or the rod, in axis coordinates (u along, v across, px);
 * k scales their sizes (clamp_scale). */
static int sf_in_clamp(double u, double v, double u_end, double k)
{
    const double w = 12.698 * k, h = 19.048 * k, rod = 7.937 * k;
    if (fabs(v) <= h / 2 && u >= -0.75 * w && u <= 0.25 * w)
        return 1;
    if (fabs(v) <= h / 2 && u >= u_end - 0.25 * w && u <= u_end + 0.75 * w)
        return 1;
    return fabs(v) <= rod / 2 && u > u_end + 0.75 * w;
}

int bk_sf_render(const bk_sf_params *p, bk_image *img, double *truth_row,
                 unsigned char *truth_vis)
{
    memset(img, 0, sizeof *img);
    const int W = p->width, H = p->height, SS = 3;
    const double s = p->mm_per_px * 0.1, a = p->rot_deg * M_PI / 180.0;
    size_t npts = (size_t)(p->x_end_cm / s * 4) + 2;
    double *poly = malloc(2 * npts * sizeof *poly);
    float *d2 = malloc((size_t)W * SS * H * SS * sizeof *d2);
    img->lum = malloc((size_t)W * H * sizeof *img->lum);
    if (!poly || !d2 || !img->lum) {
        free(poly);
        free(d2);
        free(img->lum);
        img->lum = NULL;
        return -1;
    }
    img->width = W;
    img->height = H;
    for (size_t i = 0; i < npts; i++) {
        double x = p->x_end_cm * (double)i / (double)(npts - 1);
        sf_cm_to_px(p, x, p->curve(x, p->ctx), &poly[2 * i], &poly[2 * i + 1]);
    }
    /* Squared distance to the curve at every subsample near it. */
    for (size_t i = 0; i < (size_t)W * SS * H * SS; i++)
        d2[i] = 1e30f;
    const double reach = 4 * p->line_sigma_px + 1;
    for (size_t i = 0; i + 1 < npts; i++) {
        const double *A = &poly[2 * i], *B = &poly[2 * i + 2];
        long i0 = (long)floor(((A[0] < B[0] ? A[0] : B[0]) - reach + 0.5) * SS);
        long i1 = (long)ceil(((A[0] > B[0] ? A[0] : B[0]) + reach + 0.5) * SS);
        long j0 = (long)floor(((A[1] < B[1] ? A[1] : B[1]) - reach + 0.5) * SS);
        long j1 = (long)ceil(((A[1] > B[1] ? A[1] : B[1]) + reach + 0.5) * SS);
        for (long j = j0 < 0 ? 0 : j0; j <= j1 && j < H * SS; j++)
            for (long k = i0 < 0 ? 0 : i0; k <= i1 && k < W * SS; k++) {
                double px = (k + 0.5) / SS - 0.5, py = (j + 0.5) / SS - 0.5;
                float dd = (float)sf_seg_dist2(px, py, A, B);
                size_t idx = (size_t)j * W * SS + (size_t)k;
                if (dd < d2[idx])
                    d2[idx] = dd;
            }
    }
    double end_col, end_row;
    bk_sf_moving_end(p, &end_col, &end_row);
    double u_end = p->x_end_cm / s; /* along the axis, px */
    double gd = p->gradient_dir_deg * M_PI / 180.0;
    double amp = p->bright ? (255 - p->bg) : p->bg;
    uint64_t rng = p->seed * 2654435761ull + 1;
    const double ck = p->clamp_scale > 0 ? p->clamp_scale : 1;
    for (int r = 0; r < H; r++)
        for (int c = 0; c < W; c++) {
            /* The clamps and the rod by their area in the pixel: 16 x 16
             * samples where the pixel's corners and centre disagree, so
             * their edges sit where the geometry puts them, not on the
             * 3 x 3 grid (which moved them by up to 1/6 px). */
            double cov = 0;
            if (p->clamps) {
                int in[5], k5 = 0;
                const double pc[5][2] = {{-0.5, -0.5}, {0.5, -0.5}, {-0.5, 0.5}, {0.5, 0.5}, {0, 0}};
                for (int q = 0; q < 5; q++) {
                    double xu = c + pc[q][0] - p->origin_col, yu = p->origin_row - (r + pc[q][1]);
                    in[q] = sf_in_clamp(cos(a) * xu + sin(a) * yu, -sin(a) * xu + cos(a) * yu, u_end, ck);
                    k5 += in[q];
                }
                if (k5 == 5) {
                    cov = 1;
                } else if (k5 > 0) {
                    int n_in = 0;
                    for (int j = 0; j < 16; j++)
                        for (int k = 0; k < 16; k++) {
                            double xu = c + (k + 0.5) / 16 - 0.5 - p->origin_col;
                            double yu = p->origin_row - (r + (j + 0.5) / 16 - 0.5);
                            n_in += sf_in_clamp(cos(a) * xu + sin(a) * yu, -sin(a) * xu + cos(a) * yu,
                                                u_end, ck);
                        }
                    cov = n_in / 256.0;
                }
            }
            double sum = 0, sum_clamp = 0;
            for (int j = 0; j < SS; j++)
                for (int k = 0; k < SS; k++) {
                    double px = c + (k + 0.5) / SS - 0.5, py = r + (j + 0.5) / SS - 0.5;
                    double cx = px - W / 2.0, cy = H / 2.0 - py;
                    double bg = p->bg * (1 + p->gradient * (cx * cos(gd) + cy * sin(gd)) / W);
                    bg *= 1 - p->vignette * (cx * cx + cy * cy) / (W * W / 4.0 + H * H / 4.0);
                    double dd = d2[(size_t)(r * SS + j) * W * SS + (size_t)(c * SS + k)];
                    double dark = p->contrast * exp(-0.5 * dd / (p->line_sigma_px * p->line_sigma_px));
                    for (size_t q = 0; q < p->n_dust; q++) {
                        double ex = px - p->dust[q][0], ey = py - p->dust[q][1];
                        double g = p->dust[q][3] *
                                   exp(-0.5 * (ex * ex + ey * ey) / (p->dust[q][2] * p->dust[q][2]));
                        dark = g > dark ? g : dark;
                    }
                    sum += p->bright ? bg + amp * dark : bg * (1 - dark);
                    sum_clamp += p->bright ? bg + amp * 0.9 : bg * (1 - 0.9);
                }
            double v = ((1 - cov) * sum + cov * sum_clamp) / (SS * SS) + p->noise * sf_gauss(&rng);
            v = floor(v + 0.5);
            v = v < 0 ? 0 : v > 255 ? 255 : v;
            img->lum[(size_t)r * W + c] = (float)(v / 255.0);
        }
    /* Truth: the curve's row where it crosses each column. */
    double c_lo = poly[0] < end_col ? poly[0] : end_col, c_hi = poly[0] < end_col ? end_col : poly[0];
    for (int c = 0; c < W; c++) {
        truth_row[c] = NAN;
        truth_vis[c] = 0;
    }
    for (size_t i = 0; i + 1 < npts; i++) {
        const double *A = &poly[2 * i], *B = &poly[2 * i + 2];
        for (long c = (long)ceil(A[0]); c <= (long)floor(B[0]) && B[0] > A[0]; c++) {
            if (c < 0 || c >= W)
                continue;
            truth_row[c] = A[1] + (B[1] - A[1]) * ((double)c - A[0]) / (B[0] - A[0]);
            truth_vis[c] = (double)c - c_lo > 5 && c_hi - (double)c > 5;
        }
    }
    free(poly);
    free(d2);
    return 0;
}

static int sf_rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    (void)st;
    (void)flag;
    (void)ftw;
    return remove(path);
}

int bk_sf_rmtree(const char *dir)
{
    /* Depth first, so directories are empty when removed. */
    return nftw(dir, sf_rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

int bk_sf_write_png16(const bk_sf_params *p, const char *path, char *msg, size_t len)
{
    bk_image img;
    size_t w = p->width > 0 ? (size_t)p->width : 1;
    double *row = malloc(w * sizeof *row); /* the truth, not needed here */
    unsigned char *vis = malloc(w);
    int rc = row && vis ? bk_sf_render(p, &img, row, vis) : -1;
    free(row);
    free(vis);
    if (rc != 0) {
        snprintf(msg, len, "%s: the synthetic frame did not render", path);
        return -1;
    }
    size_t n = (size_t)img.width * (size_t)img.height;
    uint16_t *g = malloc(n * sizeof *g);
    bk_err err = {0};
    rc = g ? 0 : -1;
    for (size_t i = 0; g && i < n; i++)
        g[i] = (uint16_t)lround(img.lum[i] * 65535.0);
    if (rc == 0 && bk_png_write_grey16(path, g, img.width, img.height, NULL, NULL, 0, &err) != 0)
        rc = -1;
    snprintf(msg, len, "%s", rc ? (err.msg[0] ? err.msg : "out of memory") : "");
    free(g);
    bk_image_free(&img);
    return rc;
}
