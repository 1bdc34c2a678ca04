/* Tests of pictures a referee would accept (issue 11): one colour scale per
 * run, fixed from the whole run, so a frame is the same whether the run
 * renders every frame or only that one (--frames-at); the colour bar's
 * ends numbered; the live force trace's peak that of forces.csv, not of the
 * frames. The truths: the same pixels from two different runs, the run's
 * data file, and the bar's own pixels. */
#include <criterion/criterion.h>
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support_cli.h"
#include "support_files.h"
#include "io/png.h"

static char err_text[16384];

/* Runs cmd with stdout discarded; returns its exit status, stderr in err_text. */
static int sh(const char *cmd)
{
    return support_sh(cmd, err_text, sizeof err_text);
}

static void rm_rf(const char *dir)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    system(cmd);
}

static bk_image png(const char *dir, const char *name)
{
    char path[1400];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    bk_image img;
    bk_err e;
    cr_assert_eq(bk_png_read(path, 1, &img, &e), 0, "%s", e.msg);
    return img;
}

static const uint8_t *px(const bk_image *im, int x, int y) { return im->rgb + 3 * ((size_t)y * (size_t)im->width + (size_t)x); }

/* The bead of a shapes/ file nearest to arc length s_m: x_m, y_m. */
static void shape_point(const char *path, double s_m, double *x_m, double *y_m)
{
    FILE *f = fopen(path, "r");
    cr_assert(f, "%s", path);
    char line[512];
    double best = INFINITY, s, x, y, T;
    fgets(line, sizeof line, f);
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "%lf,%lf,%lf,%lf", &s, &x, &y, &T) >= 3 && fabs(s - s_m) < best) {
            best = fabs(s - s_m);
            *x_m = x;
            *y_m = y;
        }
    fclose(f);
}

/* paper-slow cut to 12 s at 5 outputs/s, N = 60 (the same property as the
 * full run at a tenth of the cost: the largest tension of the run is not at
 * t = 10 s). The movie renders every output; the snapshot only t = 10 s. */
#define SLOW "paper-slow --set filament.N=60 --set protocol.t_end=12s --set output.fps=5 --set output.shapes_at=10 --quiet"

Test(pictures, filament_colour_at_10s_same_in_movie_and_snapshot)
{
    char dir[] = "/tmp/buckle-pcol-XXXXXX", cmd[2048], a[1200], b[1200];
    cr_assert(mkdtemp(dir));
    snprintf(a, sizeof a, "%s/movie", dir);
    snprintf(b, sizeof b, "%s/at10", dir);
    snprintf(cmd, sizeof cmd, "%s run " SLOW " -o %s", bin(), a);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(cmd, sizeof cmd, "%s run " SLOW " --frames-at 10 -o %s", bin(), b);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    char fa[1300], fb[1300];
    snprintf(fa, sizeof fa, "%s/frames", a);
    snprintf(fb, sizeof fb, "%s/frames", b);
    bk_image A = png(fa, "frame_00051.png"), B = png(fb, "frame_00001.png"); /* t = 50/5 s */
    cr_assert_str_eq(bk_image_text(&A, "t_s"), "10");
    cr_assert_str_eq(bk_image_text(&B, "t_s"), "10");
    /* a pixel on the filament at a quarter of its length and at its middle,
     * placed by the camera geometry (0.63 mm/px, clamp point at (62.34, 138.5)) */
    char shp[1300];
    snprintf(shp, sizeof shp, "%s/shapes/shape_t000010.000000000.csv", a);
    const uint8_t bg[3] = {px(&A, 5, 139)[0], px(&A, 5, 139)[1], px(&A, 5, 139)[2]};
    for (int q = 1; q <= 2; q++) {
        double x, y;
        shape_point(shp, 0.29 * q / 4.0, &x, &y);
        int col = (int)lround(62.34 + x * 1e3 / 0.63), row = (int)lround(138.5 - y * 1e3 / 0.63);
        const uint8_t *pa = px(&A, col, row), *pb = px(&B, col, row);
        cr_assert(memcmp(pa, bg, 3) != 0, "(%d,%d) is background, not the filament", col, row);
        cr_assert(pa[0] == pb[0] && pa[1] == pb[1] && pa[2] == pb[2],
                  "filament pixel (%d,%d): movie (%d,%d,%d), snapshot (%d,%d,%d)", col, row, pa[0], pa[1], pa[2],
                  pb[0], pb[1], pb[2]);
    }
    /* and the whole frame: colour bar, labels, everything */
    cr_assert_eq(memcmp(A.rgb, B.rgb, 3 * (size_t)A.width * (size_t)A.height), 0, "the frames differ");
    bk_image_free(&A);
    bk_image_free(&B);
    rm_rf(dir);
}

/* The colour bar's ends carry their values: with render.force_max = 3.7 mN
 * the rightmost label ends where the bar ends (flush right, "3.7"), and the
 * leftmost begins where it begins ("-3.7"). The bar is found by its
 * saturated colours. */
Test(pictures, colour_bar_ends_are_numbered)
{
    char dir[] = "/tmp/buckle-pbar-XXXXXX", cmd[2048];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s run " SLOW " --set render.force_max=3.7mN --set render.force_map=linear "
             "--frames-at 10 -o %s/r", bin(), dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    char fd[1300];
    snprintf(fd, sizeof fd, "%s/r/frames", dir);
    bk_image I = png(fd, "frame_00001.png");
    int W = I.width, H = I.height, x0 = W, x1 = -1, yb = -1;
    for (int y = H - 40; y < H; y++) /* the bottom band: the filament is above it */
        for (int x = W / 2; x < W; x++) {
            const uint8_t *p = px(&I, x, y);
            int sat = abs(p[0] - p[2]) > 120; /* deep red or deep blue: the bar's ends */
            if (sat) { x0 = x < x0 ? x : x0; x1 = x > x1 ? x : x1; yb = y; }
        }
    cr_assert(x1 > x0 + 100, "colour bar not found");
    /* the label row: dark text pixels below the bar */
    int lmin = W, lmax = -1;
    for (int y = yb + 2; y < H; y++)
        for (int x = x0 - 30; x < W; x++) {
            const uint8_t *p = px(&I, x, y);
            if (p[0] < 110 && p[1] < 110 && p[2] < 110) { lmin = x < lmin ? x : lmin; lmax = x > lmax ? x : lmax; }
        }
    cr_assert_geq(lmax, 0, "no labels under the bar");
    cr_expect_leq(abs(lmax - x1), 2, "rightmost label ends at %d, the bar at %d", lmax, x1);
    cr_expect_leq(abs(lmin - x0), 2, "leftmost label starts at %d, the bar at %d", lmin, x0);
    bk_image_free(&I);
    rm_rf(dir);
}

/* paper-fast's clamp loads peak at about 2.5 ms, in the start-up transient
 * that only the log-spaced outputs see; the frames are 1/60 s apart. The
 * trace (made 500 px tall so 1 % is several pixels) must reach the
 * forces.csv maximum of P_moving_N within 1 %. The axis runs to the next
 * 1-2-5 value above the run's peak load (the trace's documented rule). */
Test(pictures, trace_peak_is_the_runs_peak)
{
    char dir[] = "/tmp/buckle-ptr-XXXXXX", cmd[2048], path[1300];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s run paper-fast --set filament.N=60 --set protocol.t_end=0.02s "
             "--set output.shapes_at=0.01 --set render.trace=true --set render.trace_kappa=false "
             "--set render.height=700 --set render.origin_y=40 --set render.trace_height=500 --set render.trace_width=400 "
             "--frames-at 0.02 --quiet -o %s/r", bin(), dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    /* the truth: forces.csv */
    snprintf(path, sizeof path, "%s/r/forces.csv", dir);
    FILE *f = fopen(path, "r");
    cr_assert(f);
    char line[1024];
    double Pm = 0, Pany = 0, v[11];
    fgets(line, sizeof line, f);
    while (fgets(line, sizeof line, f))
        if (sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3], &v[4], &v[5], &v[6], &v[7]) == 8) {
            Pm = fmax(Pm, v[7]);
            Pany = fmax(Pany, fmax(fabs(v[6]), fabs(v[7])));
        }
    fclose(f);
    cr_assert_gt(Pm, 0.1, "paper-fast's transient peak is some 400 mN, got %g N", Pm);
    double mN = Pany * 1e3, e = pow(10.0, floor(log10(mN))), P_end = e * (mN <= e ? 1 : mN <= 2 * e ? 2 : mN <= 5 * e ? 5 : 10);
    snprintf(path, sizeof path, "%s/r/frames", dir);
    bk_image I = png(path, "frame_00001.png");
    int W = I.width, H = I.height;
    /* the force axis: the longest vertical run of ink */
    int ax = -1, top = -1, bot = -1, best = 0;
    for (int x = 0; x < W; x++) {
        int run = 0;
        for (int y = 0; y < H; y++) {
            const uint8_t *p = px(&I, x, y);
            /* a 1 px line on a pixel edge covers two columns half each: mid grey */
            int ink = p[0] < 200 && p[1] < 200 && p[2] < 200 && abs(p[0] - p[2]) < 30;
            run = ink ? run + 1 : 0;
            if (run > best) { best = run; ax = x; bot = y; top = y - run + 1; }
        }
    }
    cr_assert_geq(best, 200, "force axis not found (longest ink line %d px)", best);
    /* the curves start on the axis at the bottom: the box's bottom is the
     * time axis, the row of the longest horizontal ink run */
    int hbest = 0, y_run_end = bot;
    for (int y = y_run_end - 5; y < H; y++) {
        int run = 0;
        for (int x = ax + 30; x < W; x++) {
            const uint8_t *p = px(&I, x, y);
            if (!(p[0] < 200 && p[1] < 200 && p[2] < 200 && abs(p[0] - p[2]) < 30)) break;
            run++;
        }
        if (run > hbest) { hbest = run; bot = y; }
    }
    cr_assert_float_eq((double)(bot - top), 500.0, 2.0, "the axis is %d px, not the 500 asked for", bot - top);
    /* the topmost vermillion pixel right of the axis */
    int peak = -1;
    for (int y = top - 3; y <= bot && peak < 0; y++)
        for (int x = ax - 2; x < ax + 400 && peak < 0; x++) {
            const uint8_t *p = px(&I, x, y);
            if (p[0] > 150 && p[2] < 90 && p[0] > p[1] + 50) peak = y;
        }
    cr_assert_geq(peak, 0, "no moving-clamp curve found");
    double plotted_mN = P_end * (double)(bot - peak) / (double)(bot - top);
    cr_expect_float_eq(plotted_mN, Pm * 1e3, 0.01 * Pm * 1e3, "plotted peak %.1f mN, forces.csv %.1f mN", plotted_mN,
                       Pm * 1e3);
    bk_image_free(&I);
    rm_rf(dir);
}

/* An ensemble checks every member's inputs before any member runs: a movie
 * into a missing folder, or one movie for several members (each would
 * overwrite it), used to fail after the first member's physics, exit 1,
 * with member folders left behind. Now: exit 2, the key named, no folder. */
Test(pictures, ensemble_checks_every_member_before_any_runs)
{
    char dir[] = "/tmp/buckle-pens-XXXXXX", cmd[2048], out[1200];
    cr_assert(mkdtemp(dir));
    snprintf(out, sizeof out, "%s/ens", dir);
    const char *cases[][2] = {
        {"--members 1 --set frames.movie=/nonexistent/dir/m.mp4", "does not exist"},
        {"--members 2 --set frames.movie=%s/m.mp4", "every member of an ensemble would write this one movie"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char extra[600];
        snprintf(extra, sizeof extra, cases[i][0], dir);
        snprintf(cmd, sizeof cmd, "%s ensemble paper-fast --set filament.N=20 --set protocol.t_end=0.1 "
                 "--set output.shapes_at=0.05 --frames --jobs 1 --quiet %s -o %s", bin(), extra, out);
        int st = sh(cmd);
        cr_assert_eq(st, 2, "case %zu: exit %d: %s", i, st, err_text);
        cr_assert(strstr(err_text, cases[i][1]), "case %zu: %s", i, err_text);
        cr_assert_neq(access(out, F_OK), 0, "case %zu: nothing run, no ensemble folder", i);
    }
    rm_rf(dir);
}

/* ---- compare images ---- */

#include "camera/camera.h"
#include "render/compare.h"

static double contrast(double la, double lb) { return (fmax(la, lb) + 0.05) / (fmin(la, lb) + 0.05); }

static double grey_luminance(int g)
{
    double c = g / 255.0;
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

static bk_rgba opt_colour(const char *hex)
{
    unsigned r, g, b;
    cr_assert_eq(sscanf(hex, "#%2x%2x%2x", &r, &g, &b), 3, "%s", hex);
    return (bk_rgba){r / 255.0f, g / 255.0f, b / 255.0f, 1};
}

/* The default pair, camera (tracked) and simulation: each curve, with its
 * casing, has a WCAG contrast of at least 3:1 (the graphics minimum)
 * against every grey 0..255; and the two differ in luminance by 3:1, which
 * every kind of colour blindness keeps (they change hue, not lightness). */
Test(pictures, compare_colour_pair_shows_on_any_grey)
{
    bk_compare_opts o;
    bk_err err;
    cr_assert_eq(bk_compare_opts_defaults(&o, &err), 0);
    bk_rgba pair[2] = {opt_colour(o.tracked_colour), opt_colour(o.sim_colour)};
    for (int k = 0; k < 2; k++) {
        bk_rgba cs = bk_compare_casing(pair[k]);
        double lc = bk_compare_luminance(pair[k]), ls = bk_compare_luminance(cs), worst = INFINITY;
        for (int g = 0; g <= 255; g++) {
            double lg = grey_luminance(g);
            worst = fmin(worst, fmax(contrast(lc, lg), contrast(ls, lg)));
        }
        cr_expect_geq(worst, 3.0, "%s: worst contrast on grey %.2f:1", k ? "simulated" : "tracked", worst);
    }
    double pair_c = contrast(bk_compare_luminance(pair[0]), bk_compare_luminance(pair[1]));
    cr_expect_geq(pair_c, 3.0, "the pair's own luminance contrast %.2f:1", pair_c);
}

/* A compare frame of camera w x h at mm_per_px with the clamp point at
 * (col, row): a wave through the calibration, tracked and simulated. */
typedef struct cmp_case {
    bk_camera_calib cal;
    bk_image cam;
    double trk[2 * 300];
    bk_snapshot *s;
    bk_compare_frame f;
} cmp_case;

static void cmp_case_make(cmp_case *k, int W, int H, double mm_per_px, double col, double row, float grey,
                          double sim_dy_m)
{
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&k->cal, &err), 0);
    k->cal.mm_per_px = mm_per_px;
    k->cal.clamp_col_px = col;
    k->cal.clamp_row_px = row;
    k->cam = (bk_image){W, H, malloc((size_t)W * H * sizeof(float)), NULL, 0, NULL, NULL};
    for (size_t i = 0; i < (size_t)W * H; i++) k->cam.lum[i] = grey;
    for (int i = 0; i < 300; i++) {
        k->trk[2 * i] = 0.29 * i / 299;
        k->trk[2 * i + 1] = 0.01 * sin(2 * M_PI * k->trk[2 * i] / 0.29);
    }
    k->s = bk_snapshot_alloc(151);
    for (int n = 0; n <= 150; n++) {
        k->s->r_m[2 * n] = 0.29 * n / 150;
        k->s->r_m[2 * n + 1] = 0.01 * sin(2 * M_PI * k->s->r_m[2 * n] / 0.29) + sim_dy_m;
    }
    for (int n = 0; n < 150; n++) k->s->tension_N[n] = -1e-3;
    /* t = 0: no inflections, no distance yet */
    k->f = (bk_compare_frame){0.0, k->trk, 300, NULL, 0, NAN, NAN, k->s, NAN, NAN, NAN, NAN};
}

static void cmp_case_free(cmp_case *k)
{
    bk_snapshot_free(k->s);
    free(k->cam.lum);
}

/* No "nan" in any text drawn: the legend of a t = 0 frame (no kappa L, no
 * distance) and of an ordinary one; the scale bar's label is a length. */
Test(pictures, compare_legend_has_no_nan)
{
    cmp_case k;
    cmp_case_make(&k, 586, 278, 0.63, 62.34, 138.5, 0.5f, 0);
    char lines[3][160];
    for (int finite = 0; finite < 2; finite++) {
        if (finite) k.f = (bk_compare_frame){0.5, k.trk, 300, NULL, 0, 11.2, 0.4, k.s, 12.0, 0.3, 0.5, 1.1};
        for (int force = 0; force < 2; force++) {
            bk_compare_legend_lines(&k.f, force ? 2.5e-3 : 0, lines);
            for (int i = 0; i < 3; i++) /* "nan" or "inf" as a word of its own ("inflections" is fine) */
                for (const char *q = lines[i]; *q; q++) {
                    int word = q == lines[i] || !isalpha((unsigned char)q[-1]);
                    int bad = !strncasecmp(q, "nan", 3) || (!strncasecmp(q, "inf", 3) && !isalpha((unsigned char)q[3]));
                    cr_expect(!(word && bad), "legend line %d: %s", i, lines[i]);
                }
        }
    }
    cmp_case_free(&k);
}

/* A small frame (420 x 200 px) with the filament near its top: the legend
 * (which used to sit top left, over the fixed clamp) covers no point of
 * either curve and neither clamp, and stays inside the frame; the scale
 * bar is as long in px as its length over the calibration's scale, and
 * drawn there. The truth for the curves and clamps: the calibration's own
 * mapping and the experiment's clamp size (8 mm x 12 mm). */
Test(pictures, compare_legend_clear_of_clamps_and_curves_and_scale_bar_true)
{
    const int W = 420, H = 200;
    cmp_case k;
    cmp_case_make(&k, W, H, 0.9, 49, 40, 0.5f, 0.004);
    bk_compare_opts o;
    bk_err err;
    cr_assert_eq(bk_compare_opts_defaults(&o, &err), 0);
    bk_compare *c = bk_compare_alloc(&o, W, H, &err);
    if (!c) cr_skip_test("no GL context: %s", err.msg);
    cr_assert_eq(bk_compare_draw(c, &k.cam, &k.cal, &k.f, &err), 0, "%s", err.msg);
    float b[4];
    cr_assert_eq(bk_compare_legend_box(c, b), 0);
    cr_expect(b[0] >= 0 && b[1] >= 0 && b[2] <= W && b[3] <= H, "legend %.0f,%.0f..%.0f,%.0f outside the frame", b[0],
              b[1], b[2], b[3]);
    int hits = 0;
    for (int i = 0; i < 300; i++) {
        double col, row;
        bk_camera_cm_to_px(&k.cal, k.trk[2 * i] * 1e2, k.trk[2 * i + 1] * 1e2, &col, &row);
        hits += col >= b[0] - 3 && col <= b[2] + 3 && row >= b[1] - 3 && row <= b[3] + 3;
        bk_camera_cm_to_px(&k.cal, k.s->r_m[2 * (i / 2)] * 1e2, k.s->r_m[2 * (i / 2) + 1] * 1e2, &col, &row);
        hits += col >= b[0] - 3 && col <= b[2] + 3 && row >= b[1] - 3 && row <= b[3] + 3;
    }
    cr_expect_eq(hits, 0, "the legend covers %d curve points", hits);
    double h_px = 6.0 / 0.9, l_px = 8.0 / 0.9;
    for (int e = 0; e < 2; e++) {
        double col, row, x = e ? k.s->r_m[300] : 0;
        bk_camera_cm_to_px(&k.cal, x * 1e2, e ? k.s->r_m[301] * 1e2 : 0, &col, &row);
        double x0 = e ? col - h_px / 3 : col - l_px, x1 = e ? col + l_px : col + h_px / 3;
        int overlap = b[0] < x1 && b[2] > x0 && b[1] < row + h_px && b[3] > row - h_px;
        cr_expect(!overlap, "the legend covers the %s clamp", e ? "moving" : "fixed");
    }
    float x0, x1, y;
    double len_m = bk_compare_scalebar(c, 0, &x0, &x1, &y);
    cr_expect_float_eq((double)(x1 - x0), len_m / 0.9e-3, 1e-3, "bar %g px for %g m", (double)(x1 - x0), len_m);
    cr_expect(len_m >= 0.2 * W * 0.9e-3 / 2.5 && len_m <= 0.2 * W * 0.9e-3, "bar %g m", len_m);
    uint8_t *rgb = malloc(3 * (size_t)W * H);
    cr_assert_eq(bk_compare_read_rgb(c, rgb, &err), 0, "%s", err.msg);
    int yr = (int)lround(y), dark = 0;
    for (int x = (int)ceil(x0) + 1; x <= (int)floor(x1) - 1; x++) dark += rgb[3 * ((size_t)yr * W + x)] < 60;
    cr_expect_eq(dark, (int)floor(x1) - (int)ceil(x0) - 1, "the bar is drawn along its length");
    cr_expect_gt(rgb[3 * ((size_t)yr * W + (int)floor(x1) + 3)], 120, "and ends where it says");
    free(rgb);
    bk_compare_free(c);
    cmp_case_free(&k);
}

/* Where the two curves agree (the same shape), both colours show across
 * the curve, on a black, a mid-grey and a white camera frame. */
Test(pictures, compare_both_curves_show_where_they_agree)
{
    const int W = 586, H = 278;
    const float greys[3] = {0.0f, 0.5f, 1.0f};
    for (int g = 0; g < 3; g++) {
        cmp_case k;
        cmp_case_make(&k, W, H, 0.63, 62.34, 138.5, greys[g], 0);
        bk_compare_opts o;
        bk_err err;
        cr_assert_eq(bk_compare_opts_defaults(&o, &err), 0);
        o.legend = 0;
        bk_compare *c = bk_compare_alloc(&o, W, H, &err);
        if (!c) cr_skip_test("no GL context: %s", err.msg);
        cr_assert_eq(bk_compare_draw(c, &k.cam, &k.cal, &k.f, &err), 0, "%s", err.msg);
        uint8_t *rgb = malloc(3 * (size_t)W * H);
        cr_assert_eq(bk_compare_read_rgb(c, rgb, &err), 0, "%s", err.msg);
        for (double xm = 0.05; xm < 0.26; xm += 0.05) {
            double col, row;
            bk_camera_cm_to_px(&k.cal, xm * 1e2, 1.0 * sin(2 * M_PI * xm / 0.29), &col, &row);
            int blue = 0, orange = 0;
            for (int r = (int)row - 8; r <= (int)row + 8; r++) {
                const uint8_t *p = &rgb[3 * ((size_t)r * W + (int)lround(col))];
                blue |= p[2] > 100 && p[2] > p[0] + 60;
                orange |= p[0] > 180 && p[0] > p[2] + 120;
            }
            cr_expect(blue && orange, "grey %.1f, x = %.2f m: tracked %s, simulated %s", greys[g], xm,
                      blue ? "seen" : "hidden", orange ? "seen" : "hidden");
        }
        free(rgb);
        bk_compare_free(c);
        cmp_case_free(&k);
    }
}

/* ---- compare --movie ---- */

#include "support_frames.h"

/* buckle compare --movie: the composed frames as a movie at the camera's
 * rate. Four synthetic frames 0.05 s apart (times.csv): ffprobe must count
 * 4 frames at 20 frames/s, of the composed frame's size; and a movie into
 * a missing folder stops before any frame, exit 2, with no outputs. */
Test(pictures, compare_movie_at_the_camera_rate)
{
    if (system("ffmpeg -version >/dev/null 2>&1 && ffprobe -version >/dev/null 2>&1") != 0)
        cr_skip_test("ffmpeg is not installed");
    char dir[] = "/tmp/buckle-pcmv-XXXXXX", path[1300], cmd[3000];
    cr_assert(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/cam", dir);
    cr_assert_eq(mkdir(path, 0777), 0);
    snprintf(path, sizeof path, "%s/cam/times.csv", dir);
    FILE *times = fopen(path, "w");
    fputs("frame,t_s\n", times);
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    for (int k = 0; k < 4; k++) {
        sp.seed = 7 + (unsigned long)k;
        snprintf(path, sizeof path, "%s/cam/f%02d.png", dir, k);
        char why[300];
        cr_assert_eq(bk_sf_write_png16(&sp, path, why, sizeof why), 0, "%s", why);
        fprintf(times, "f%02d,%.3f\n", k, 0.05 * k);
    }
    fclose(times);
    const char *args = "--set filament.N=40 --set protocol.t_end=0.2 --set output.shapes_at=0.1 "
                       "--set camera.clamp_col=62.34 --set camera.clamp_row=138.5 --layout side --no-frames";
    snprintf(cmd, sizeof cmd, "%s compare paper-slow --camera %s/cam %s --movie %s/cmp.mp4 -o %s/out", bin(), dir,
             args, dir, dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(cmd, sizeof cmd, "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
             "stream=nb_read_frames,r_frame_rate,width,height -of csv=p=0 %s/cmp.mp4", dir);
    FILE *p = popen(cmd, "r");
    int w = 0, h = 0, num = 0, den = 0, n = 0;
    cr_assert_eq(fscanf(p, "%d,%d,%d/%d,%d", &w, &h, &num, &den, &n), 5);
    pclose(p);
    cr_expect_eq(n, 4, "%d frames in the movie", n);
    cr_expect(den > 0 && fabs((double)num / den - 20.0) < 1e-9, "%d/%d frames/s, the camera's is 20", num, den);
    cr_expect(w == 2 * 586 && h == 278, "%dx%d, the side-by-side frame is 1172x278", w, h);
    snprintf(cmd, sizeof cmd, "%s compare paper-slow --camera %s/cam %s --movie /nonexistent/dir/m.mp4 -o %s/out2",
             bin(), dir, args, dir);
    cr_assert_eq(sh(cmd), 2, "%s", err_text);
    cr_assert(strstr(err_text, "--movie") && strstr(err_text, "does not exist"), "%s", err_text);
    snprintf(path, sizeof path, "%s/out2", dir);
    cr_assert_neq(access(path, F_OK), 0, "nothing written");
    rm_rf(dir);
}
