/* Tests of plot/figure and `buckle figures`: tick arithmetic against its
 * definition (1-2-5 steps, whole decades), and figures read back from their
 * SVG: the axis transform is rebuilt from the tick marks and the tick labels
 * decoded from the glyph outlines, independently of the plotting code, and
 * the plotted polyline of a synthetic run must lie where it predicts. */
#include <criterion/criterion.h>
#include <gsl/gsl_sort.h>
#include <gsl/gsl_statistics_double.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli/commands.h"
#include "io/png.h"
#include "plot/figure.h"
#include "support_svg.h"
#include "support_files.h"

#define MINUS "\xe2\x88\x92"
#define INK 0x1a1a1a

/* Font caches live as long as the process; releasing them at the end of
 * each test keeps LeakSanitizer's report to our own allocations. */
static void release_font_caches(void) { bk_fig_release_caches(); }
TestSuite(figure, .fini = release_font_caches);

/* ---- tick arithmetic ------------------------------------------------------ */

/* A label back to its number: U+2212 is a minus. */
static double label_value(const char *label)
{
    char buf[64];
    size_t k = 0;
    for (const char *p = label; *p && k + 1 < sizeof buf;) {
        if (!strncmp(p, MINUS, 3)) { buf[k++] = '-'; p += 3; }
        else buf[k++] = *p++;
    }
    buf[k] = 0;
    char *end;
    double v = strtod(buf, &end);
    return *end ? NAN : v;
}

static int is_125(double step)
{
    double m = step / pow(10.0, floor(log10(step) + 1e-12));
    return fabs(m - 1) < 1e-9 || fabs(m - 2) < 1e-9 || fabs(m - 5) < 1e-9 || fabs(m - 10) < 1e-9;
}

static void check_linear(double lo, double hi, int target)
{
    bk_fig_ticks t;
    bk_fig_ticks_linear(lo, hi, target, &t);
    cr_assert_geq(t.n, 2, "[%g, %g]: %zu ticks", lo, hi, t.n);
    cr_expect_leq(t.n, (size_t)(2 * target + 1));
    double step = t.v[1] - t.v[0];
    cr_expect(is_125(step), "[%g, %g]: step %g is not 1, 2 or 5 x 10^k", lo, hi, step);
    for (size_t i = 0; i < t.n; i++) {
        cr_expect(t.v[i] >= lo - 1e-9 * step && t.v[i] <= hi + 1e-9 * step, "tick %g outside [%g, %g]", t.v[i], lo, hi);
        cr_expect_float_eq(fmod(fabs(t.v[i]) / step + 0.5, 1.0), 0.5, 1e-6, "tick %g not a multiple of %g", t.v[i], step);
        if (i) cr_expect_float_eq(t.v[i] - t.v[i - 1], step, 1e-9 * step);
        cr_expect_float_eq(label_value(t.label[i]), t.v[i], 1e-9 * step, "label \"%s\" for %g", t.label[i], t.v[i]);
        if (t.v[i] < 0) cr_expect(!strncmp(t.label[i], MINUS, 3), "negative label \"%s\" without U+2212", t.label[i]);
    }
    /* No room for another tick at either end. */
    cr_expect_lt(t.v[0] - step, lo);
    cr_expect_gt(t.v[t.n - 1] + step, hi);
}

Test(figure, linear_ticks_are_nice_multiples_inside_the_range)
{
    check_linear(0, 1, 5);
    check_linear(-3.7, 12.2, 5);
    check_linear(0.00123, 0.00456, 4);
    check_linear(-250, -30, 6);
    check_linear(1e5, 3.2e5, 3);
    bk_fig_ticks t;
    bk_fig_ticks_linear(0, 1, 5, &t);
    cr_expect_str_eq(t.label[0], "0.0");
    cr_expect_str_eq(t.label[5], "1.0");
}

Test(figure, log_ticks_are_decades_labelled_as_powers)
{
    bk_fig_ticks t;
    bk_fig_ticks_log(1e-5, 40, 8, &t);
    cr_assert_eq(t.n, 7);
    for (size_t i = 0; i < t.n; i++) {
        int k = (int)i - 5;
        char want[32];
        snprintf(want, sizeof want, k < 0 ? "10^{" MINUS "%d}" : "10^{%d}", abs(k));
        cr_expect_float_eq(t.v[i], pow(10.0, k), 1e-12 * t.v[i]);
        cr_expect_str_eq(t.label[i], want);
    }
    /* minors at 2..9 x 10^k: 8 per decade inside [1e-5, 40] */
    cr_expect_eq(t.n_minor, 6 * 8 + 3, "%zu minor ticks", t.n_minor);
    bk_fig_ticks_log(1e-12, 1e12, 5, &t);
    cr_assert_geq(t.n, 3);
    double dk = log10(t.v[1]) - log10(t.v[0]);
    for (size_t i = 1; i < t.n; i++) cr_expect_float_eq(log10(t.v[i]) - log10(t.v[i - 1]), dk, 1e-9);
    cr_expect_leq(t.n, 6);
    /* under two decades: 1-2-5 values with plain labels */
    bk_fig_ticks_log(2, 9, 5, &t);
    cr_assert_eq(t.n, 2);
    cr_expect_str_eq(t.label[0], "2");
    cr_expect_str_eq(t.label[1], "5");
}

Test(figure, nice_range_covers_the_data_with_nice_ends)
{
    double lo = 0.13, hi = 0.87, step = bk_fig_nice_step(lo, hi, 5);
    bk_fig_nice_range(&lo, &hi, 0, 5);
    cr_expect_leq(lo, 0.13);
    cr_expect_geq(hi, 0.87);
    cr_expect_float_eq(fmod(hi / step + 1e-9, 1.0), 0, 1e-6);
    cr_expect_float_eq(fmod(lo / step + 1e-9, 1.0), 0, 1e-6);
    cr_expect_lt(0.13 - lo, step + 1e-12);
    lo = 3e-4;
    hi = 42;
    bk_fig_nice_range(&lo, &hi, 1, 5);
    cr_expect_float_eq(lo, 1e-4, 1e-16);
    cr_expect_float_eq(hi, 100, 1e-12);
}

/* ---- a synthetic run folder --------------------------------------------- */

#define NGRID 239
#define NROWS (NGRID + 2)

/* Row i's time: 0, then log-spaced from 1e-4 s to 10 s with the snapshot
 * times 0.5 s and 2 s slotted in order. */
static double syn_t(size_t i)
{
    static double t[NROWS];
    if (t[NROWS - 1] == 0) {
        size_t k = 0;
        t[k++] = 0;
        for (size_t j = 0; j + 1 < NGRID; j++) {
            double v = 1e-4 * pow(10.0, 5.0 * (double)j / (NGRID - 2));
            if (v > 0.5 && t[k - 1] < 0.5) t[k++] = 0.5;
            if (v > 2 && t[k - 1] < 2) t[k++] = 2;
            t[k++] = v;
        }
    }
    return t[i];
}
static double syn_Pmov_N(double t) { double u = log10(t); return 1e-3 * (3 + 2 * sin(1.3 * u) + 0.5 * cos(4 * u)); }
static double syn_kappa(double t) { return 10 + 5 * sin(log10(t)); }

static void write_file(const char *dir, const char *name, const char *text)
{
    char path[512];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    support_write(path, text);
}

static void make_run(char *dir, size_t len, int with_track)
{
    snprintf(dir, len, "/tmp/bk_fig_run_XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
    write_file(dir, "run.txt",
               "; buckle 0.1.0 run record: the resolved scene, in SI units\n"
               "; status: ok\n\n"
               "[record]\nscene           = preset synthetic       ; where the scene came from\n"
               "EI              = 8e-07                  ; [N*m^2] bending stiffness\n\n"
               "[filament]\nN               = 150                    ; number of segments\n"
               "L               = 0.3                    ; [m] rest length\n\n"
               "[protocol]\nv0              = 0.01                   ; [m/s] compression speed (speed)\n\n"
               "[output]\nshapes_at       = 0.5,2                  ; [s] times of the shapes/ files\n");
    char path[512];
    snprintf(path, sizeof path, "%s/forces.csv", dir);
    FILE *f = fopen(path, "w");
    snprintf(path, sizeof path, "%s/kappa.csv", dir);
    FILE *k = fopen(path, "w");
    cr_assert(f && k);
    fputs("t_s,disp_m,F0x_N,F0y_N,FNx_N,FNy_N,P_fixed_N,P_moving_N,V_E_J,V_B_J,ymax_m\n", f);
    fputs("t_s,kappaL,kappaL_se,kappaL_sd,n_inflect\n", k);
    for (size_t i = 0; i < NROWS; i++) {
        double t = syn_t(i), P = i ? syn_Pmov_N(t) : 0;
        fprintf(f, "%.17g,0,%.17g,0,%.17g,0,%.17g,%.17g,0,0,0.001\n", t, 0.8 * P, -P, 0.8 * P, P);
        fprintf(k, "%.17g,%.17g,%.17g,1,4\n", t, i ? syn_kappa(t) : 6.28, 0.01 * (double)i);
    }
    fclose(f);
    fclose(k);
    if (with_track)
        write_file(dir, "tracked.csv",
                   "frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,piston_v_cm_s,kappaL,kappaL_se,kappaL_sd,"
                   "n_inflect,smooth_cm,coverage,n_tracked,n_expected,file\n"
                   "30,0.5,1,1,1,1,13.8,0.5,1,5,0.7,1,400,400,f30.png\n"
                   "120,2,1,1,1,1,10.8,1.6,1,5,0.7,1,400,400,f120.png\n");
}

static void remove_tree(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    cr_assert_eq(system(cmd), 0);
}

/* Runs the command with stderr captured into err_text. */
static int run_figures(char **argv, int argc, char *err_text, size_t len)
{
    fflush(stderr);
    int saved = dup(fileno(stderr));
    FILE *cap = tmpfile();
    dup2(fileno(cap), fileno(stderr));
    FILE *devnull = freopen("/dev/null", "w", stdout);
    (void)devnull;
    int rc = bk_cmd_figures(argc, argv);
    fflush(stderr);
    dup2(saved, fileno(stderr));
    close(saved);
    rewind(cap);
    size_t n = fread(err_text, 1, len - 1, cap);
    err_text[n] = 0;
    fclose(cap);
    return rc;
}

/* ---- reading a plot back from its SVG ------------------------------------ */

typedef struct axis_read {
    size_t n;
    double pos[32];     /* tick positions, pt */
    double val[32];     /* decoded label values */
} axis_read;

static const svg_path *find_stroke(const svg_doc *d, unsigned rgb)
{
    const svg_path *found = NULL;
    for (size_t i = 0; i < d->n_paths; i++)
        if (d->paths[i].has_stroke && d->paths[i].stroke == rgb && (!found || d->paths[i].n > found->n))
            found = &d->paths[i];
    return found;
}

/* The largest closed INK rectangle: the plot frame (x, y, w, h). */
static void plot_frame(const svg_doc *d, double box[4])
{
    double best = 0;
    for (size_t i = 0; i < d->n_paths; i++) {
        const svg_path *p = &d->paths[i];
        if (!p->has_stroke || p->stroke != INK || !p->closed || p->n < 4) continue;
        double x0 = p->xy[0], y0 = p->xy[1], x1 = p->xy[4], y1 = p->xy[5];
        double area = fabs((x1 - x0) * (y1 - y0));
        if (area > best) {
            best = area;
            box[0] = fmin(x0, x1); box[1] = fmin(y0, y1);
            box[2] = fabs(x1 - x0); box[3] = fabs(y1 - y0);
        }
    }
    cr_assert_gt(best, 0, "no plot frame in the SVG");
}

/* Major ticks: INK two-point strokes of length 0.35 font starting on an
 * edge; vertical at y = edge (bottom) or horizontal at x = edge (left). */
static size_t major_ticks(const svg_doc *d, int vertical, double edge, double font_pt, double *pos)
{
    size_t n = 0;
    for (size_t i = 0; i < d->n_paths; i++) {
        const svg_path *p = &d->paths[i];
        if (!p->has_stroke || p->stroke != INK || p->n != 2 || p->closed) continue;
        double ax = p->xy[0], ay = p->xy[1], bx = p->xy[2], by = p->xy[3];
        double along = vertical ? fabs(by - ay) : fabs(bx - ax), across = vertical ? fabs(bx - ax) : fabs(by - ay);
        double start = vertical ? ay : ax;
        if (across > 1e-3 || fabs(start - edge) > 0.02 || fabs(along - 0.35 * font_pt) > 0.02) continue;
        pos[n++] = vertical ? ax : ay;
    }
    for (size_t i = 1; i < n; i++)
        for (size_t j = i; j > 0 && pos[j] < pos[j - 1]; j--) { double s = pos[j]; pos[j] = pos[j - 1]; pos[j - 1] = s; }
    return n;
}

/* The bottom axis of a log plot: labels "10" with a raised exponent run. */
static void read_log_x(const svg_doc *d, const double box[4], double font_pt, axis_read *ax)
{
    double ts = font_pt * BK_FIG_TICK_SCALE, bot = box[1] + box[3];
    svg_font_ref base, sup;
    cr_assert_eq(svg_font_ref_make(&base, "0123456789." MINUS, ts), 0);
    cr_assert_eq(svg_font_ref_make(&sup, "0123456789" MINUS, ts * BK_FIG_SCRIPT_SCALE), 0);
    double ticks[64];
    size_t nt = major_ticks(d, 1, bot, font_pt, ticks);
    ax->n = 0;
    for (size_t i = 0; i < d->n_texts; i++) {
        const svg_text *t = &d->texts[i];
        char s[64], e[64];
        double w, we;
        if (t->y[0] < bot || t->y[0] > bot + 2 * font_pt) continue;
        if (svg_text_decode(d, t, &base, s, sizeof s, &w) || strcmp(s, "10")) continue;
        for (size_t j = 0; j < d->n_texts; j++) {
            const svg_text *u = &d->texts[j];
            if (fabs(u->x[0] - (t->x[0] + w)) > 0.05 || !(u->y[0] < t->y[0])) continue;
            cr_assert_eq(svg_text_decode(d, u, &sup, e, sizeof e, &we), 0, "exponent not decoded");
            cr_assert_lt(ax->n, 32);
            ax->val[ax->n] = pow(10.0, label_value(e));
            ax->pos[ax->n++] = t->x[0] + (w + we) / 2;   /* the label's centre */
        }
    }
    cr_assert_eq(ax->n, nt, "%zu decade labels for %zu major ticks", ax->n, nt);
    for (size_t i = 1; i < ax->n; i++)
        for (size_t j = i; j > 0 && ax->pos[j] < ax->pos[j - 1]; j--) {
            double s = ax->pos[j]; ax->pos[j] = ax->pos[j - 1]; ax->pos[j - 1] = s;
            s = ax->val[j]; ax->val[j] = ax->val[j - 1]; ax->val[j - 1] = s;
        }
    for (size_t i = 0; i < nt; i++)
        cr_expect_float_eq(ax->pos[i], ticks[i], 0.05, "label %g centred at %g, tick at %g", ax->val[i], ax->pos[i], ticks[i]);
    for (size_t i = 0; i < nt; i++) ax->pos[i] = ticks[i];
    svg_font_ref_free(&base);
    svg_font_ref_free(&sup);
}

/* The left axis of a linear plot: numeric labels right-aligned beside ticks. */
static void read_linear_y(const svg_doc *d, const double box[4], double font_pt, axis_read *ax)
{
    double ts = font_pt * BK_FIG_TICK_SCALE, left = box[0];
    svg_font_ref ref;
    cr_assert_eq(svg_font_ref_make(&ref, "0123456789." MINUS, ts), 0);
    double ticks[64];
    size_t nt = major_ticks(d, 0, left, font_pt, ticks);
    double lab_y[32], lab_v[32];
    size_t nl = 0;
    for (size_t i = 0; i < d->n_texts; i++) {
        const svg_text *t = &d->texts[i];
        char s[64];
        double w;
        if (svg_text_decode(d, t, &ref, s, sizeof s, &w)) continue;
        double right = t->x[0] + w;
        if (right > left || right < left - font_pt) continue;
        lab_y[nl] = t->y[0];
        lab_v[nl++] = label_value(s);
    }
    cr_assert_eq(nl, nt, "%zu y labels for %zu ticks", nl, nt);
    for (size_t i = 1; i < nl; i++)
        for (size_t j = i; j > 0 && lab_y[j] < lab_y[j - 1]; j--) {
            double s = lab_y[j]; lab_y[j] = lab_y[j - 1]; lab_y[j - 1] = s;
            s = lab_v[j]; lab_v[j] = lab_v[j - 1]; lab_v[j - 1] = s;
        }
    /* bottom (lowest value) first */
    for (size_t i = 0; i < nt / 2; i++) {
        double s = ticks[i]; ticks[i] = ticks[nt - 1 - i]; ticks[nt - 1 - i] = s;
        s = lab_y[i]; lab_y[i] = lab_y[nt - 1 - i]; lab_y[nt - 1 - i] = s;
        s = lab_v[i]; lab_v[i] = lab_v[nt - 1 - i]; lab_v[nt - 1 - i] = s;
    }
    ax->n = nt;
    for (size_t i = 0; i < nt; i++) {
        cr_expect_lt(fabs(lab_y[i] - ts * 0.365 - ticks[i]), 0.3 * ts, "label %g not beside its tick", lab_v[i]);
        ax->pos[i] = ticks[i];
        ax->val[i] = lab_v[i];
    }
    svg_font_ref_free(&ref);
}

/* Least-squares line pos = a + b*u through the ticks; returns the largest residual. */
static double fit_axis(const axis_read *ax, int log_scale, double *a, double *b)
{
    double su = 0, sp = 0, suu = 0, sup = 0, n = (double)ax->n;
    for (size_t i = 0; i < ax->n; i++) {
        double u = log_scale ? log10(ax->val[i]) : ax->val[i];
        su += u; sp += ax->pos[i]; suu += u * u; sup += u * ax->pos[i];
    }
    *b = (n * sup - su * sp) / (n * suu - su * su);
    *a = (sp - *b * su) / n;
    double worst = 0;
    for (size_t i = 0; i < ax->n; i++) {
        double u = log_scale ? log10(ax->val[i]) : ax->val[i];
        worst = fmax(worst, fabs(*a + *b * u - ax->pos[i]));
    }
    return worst;
}

static void render_fig4(char *dir, size_t len, char *out, size_t outlen, svg_doc *doc)
{
    make_run(dir, len, 0);
    snprintf(out, outlen, "%s/figs", dir);
    char *argv[] = {"figures", dir, "--fig", "4", "--format", "svg", "-o", out};
    char err[1024];
    cr_assert_eq(run_figures(argv, 8, err, sizeof err), 0, "%s", err);
    char path[600];
    snprintf(path, sizeof path, "%s/fig4.svg", out);
    cr_assert_eq(svg_load(path, doc), 0, "%s", path);
}

Test(figure, fig4_polyline_lies_where_the_ticks_put_it)
{
    char dir[256], out[300];
    svg_doc d;
    render_fig4(dir, sizeof dir, out, sizeof out, &d);
    bk_fig_opts o;
    cr_assert_eq(bk_fig_opts_defaults(&o, NULL), 0);
    double box[4] = {0, 0, 0, 0};
    plot_frame(&d, box);
    axis_read xa, ya;
    read_log_x(&d, box, o.font_pt, &xa);
    read_linear_y(&d, box, o.font_pt, &ya);
    cr_assert_geq(xa.n, 3);
    cr_assert_geq(ya.n, 3);
    /* whole decades, a constant number apart, evenly spaced */
    double dk = log10(xa.val[1] / xa.val[0]);
    cr_expect_float_eq(dk, round(dk), 1e-9);
    cr_expect_geq(dk, 1);
    for (size_t i = 1; i < xa.n; i++) {
        cr_expect_float_eq(log10(xa.val[i] / xa.val[i - 1]), dk, 1e-9);
        cr_expect_float_eq(xa.pos[i] - xa.pos[i - 1], xa.pos[1] - xa.pos[0], 0.01);
    }
    double ax_, bx, ay, by;
    cr_expect_lt(fit_axis(&xa, 1, &ax_, &bx), 0.01);
    cr_expect_lt(fit_axis(&ya, 0, &ay, &by), 0.01, "linear y ticks not evenly spaced");
    /* tick labels match the axis range: the frame spans the data, ticks inside it */
    double v_bot = (box[1] + box[3] - ay) / by, v_top = (box[1] - ay) / by;
    double t_left = pow(10.0, (box[0] - ax_) / bx), t_right = pow(10.0, (box[0] + box[2] - ax_) / bx);
    /* 0.01 pt of a ~40 pt decade is 2.5e-4 decade */
    cr_expect_leq(t_left, 1e-4 * (1 + 1e-3), "time axis starts at %g s", t_left);
    cr_expect_geq(t_right, 10 * (1 - 1e-3), "time axis ends at %g s", t_right);
    double pmin = INFINITY, pmax = 0;
    for (size_t i = 1; i < NROWS; i++) {
        pmin = fmin(pmin, 0.8e3 * syn_Pmov_N(syn_t(i)));
        pmax = fmax(pmax, 1e3 * syn_Pmov_N(syn_t(i)));
    }
    cr_expect_leq(v_bot, pmin);
    cr_expect_geq(v_top, pmax);
    double step = ya.val[1] - ya.val[0];
    cr_expect_geq(ya.val[0], v_bot - 0.01 * step);
    cr_expect_leq(ya.val[ya.n - 1], v_top + 0.01 * step);
    cr_expect(is_125(step), "y step %g", step);
    cr_expect_lt(v_top - pmax, 1.5 * step, "y range %g..%g much wider than the data", v_bot, v_top);
    /* every data point on the moving-clamp polyline, every vertex a data point */
    const svg_path *pm = find_stroke(&d, BK_FIG_VERMILLION);
    cr_assert_not_null(pm, "no vermillion (moving clamp) path");
    double worst = 0;
    for (size_t i = 1; i < NROWS; i++) {
        double t = syn_t(i), X = ax_ + bx * log10(t), Y = ay + by * 1e3 * syn_Pmov_N(t);
        worst = fmax(worst, svg_path_distance(pm, X, Y));
    }
    cr_expect_lt(worst, 0.02, "data up to %g pt off the plotted line", worst);
    size_t off = 0;
    for (size_t k = 0; k < pm->n; k++) {
        double best = INFINITY;
        for (size_t i = 1; i < NROWS; i++) {
            double t = syn_t(i);
            best = fmin(best, hypot(ax_ + bx * log10(t) - pm->xy[2 * k], ay + by * 1e3 * syn_Pmov_N(t) - pm->xy[2 * k + 1]));
        }
        off += best > 0.02;
    }
    cr_expect_eq(off, 0, "%zu plotted vertices are no data point", off);
    const svg_path *pf = find_stroke(&d, BK_FIG_BLUE);
    cr_assert_not_null(pf);
    cr_expect(pf->dashed, "the fixed clamp is dashed");
    svg_free(&d);
    remove_tree(dir);
}

Test(figure, fig4_legend_covers_no_data)
{
    char dir[256], out[300];
    svg_doc d;
    render_fig4(dir, sizeof dir, out, sizeof out, &d);
    bk_fig_opts o;
    cr_assert_eq(bk_fig_opts_defaults(&o, NULL), 0);
    double ts = o.font_pt * BK_FIG_TICK_SCALE;
    svg_font_ref ref;
    cr_assert_eq(svg_font_ref_make(&ref, "abcdefghijklmnopqrstuvwxyz ", ts), 0);
    const svg_path *data[3] = {find_stroke(&d, BK_FIG_VERMILLION), find_stroke(&d, BK_FIG_BLUE), NULL};
    for (size_t i = 0; i < d.n_paths; i++)
        if (d.paths[i].has_fill && d.paths[i].fill == BK_FIG_BLACK && (!data[2] || d.paths[i].n > data[2]->n))
            data[2] = &d.paths[i];
    cr_assert(data[0] && data[1] && data[2]);
    cr_expect_gt(data[2]->n, 50, "kappa dots");
    size_t found = 0;
    for (size_t i = 0; i < d.n_texts; i++) {
        char s[64];
        double w;
        svg_text_decode(&d, &d.texts[i], &ref, s, sizeof s, &w);
        if (strcmp(s, "moving clamp") && strcmp(s, "fixed clamp")) continue;
        found++;
        /* the text and the line sample left of it (2 tick sizes) */
        double x0 = d.texts[i].x[0] - 3 * ts, x1 = d.texts[i].x[0] + w, y1 = d.texts[i].y[0] + 0.25 * ts,
               y0 = y1 - 1.2 * ts;
        for (int k = 0; k < 3; k++)
            for (size_t q = 0; q < data[k]->n; q++) {
                double X = data[k]->xy[2 * q], Y = data[k]->xy[2 * q + 1];
                cr_expect(!(X > x0 && X < x1 && Y > y0 && Y < y1), "legend \"%s\" covers data at (%g, %g)", s, X, Y);
            }
    }
    cr_expect_eq(found, 2, "legend entries found: %zu", found);
    svg_font_ref_free(&ref);
    svg_free(&d);
    remove_tree(dir);
}

Test(figure, png_has_the_pixel_size_of_its_width_and_dpi)
{
    bk_fig_opts o;
    bk_err e;
    cr_assert_eq(bk_fig_opts_defaults(&o, &e), 0);
    o.format = BK_FIG_PNG;
    o.dpi = 300;
    char path[] = "/tmp/bk_fig_png_XXXXXX";
    int fd = mkstemp(path);
    cr_assert_geq(fd, 0);
    close(fd);
    bk_fig *f = bk_fig_alloc(path, &o, 0.06, &e);
    cr_assert_not_null(f, "%s", e.msg);
    bk_fig_axes *ax = bk_fig_axes_add(f, 0, 0, bk_fig_width_pt(f), bk_fig_height_pt(f));
    double x[3] = {0, 1, 2}, y[3] = {1, 3, 2};
    bk_fig_line(ax, BK_FIG_Y, x, y, 3, (bk_fig_style){BK_FIG_BLUE, 0, 0, 0}, "a line");
    bk_fig_axes_legend(ax, 1);
    cr_assert_eq(bk_fig_finish(f, &e), 0, "%s", e.msg);
    bk_fig_free(f);
    bk_image img;
    cr_assert_eq(bk_png_read(path, 0, &img, &e), 0, "%s", e.msg);
    /* 8.6 cm = 3.3858 in -> 1015.7 px; 6 cm = 2.3622 in -> 708.7 px */
    cr_expect_eq(img.width, 1016);
    cr_expect_eq(img.height, 709);
    bk_image_free(&img);
    remove(path);

    /* through the command: 17.8 cm at 100 dpi = 700.8 px */
    char dir[256], out[300], err[1024], png[600];
    make_run(dir, sizeof dir, 0);
    snprintf(out, sizeof out, "%s/figs", dir);
    char *argv[] = {"figures", dir, "--fig", "5", "--format", "png", "--width", "17.8cm", "--dpi", "100", "-o", out};
    cr_assert_eq(run_figures(argv, 12, err, sizeof err), 0, "%s", err);
    snprintf(png, sizeof png, "%s/fig5.png", out);
    cr_assert_eq(bk_png_read(png, 0, &img, &e), 0, "%s", e.msg);
    cr_expect_eq(img.width, 701);
    bk_image_free(&img);
    remove_tree(dir);
}

Test(figure, table1_takes_kappa_at_the_snapshot_times_and_the_tracked_values)
{
    char dir[256], out[300], err[1024], path[600], line[512];
    make_run(dir, sizeof dir, 1);
    snprintf(out, sizeof out, "%s/figs", dir);
    char *argv[] = {"figures", dir, "--fig", "5", "--format", "svg", "-o", out};
    cr_assert_eq(run_figures(argv, 8, err, sizeof err), 0, "%s", err);
    snprintf(path, sizeof path, "%s/table1.csv", out);
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f);
    cr_assert_not_null(fgets(line, sizeof line, f));
    cr_expect_str_eq(line, "snapshot,run,v0_cm_s,t_s,kappaL_exp,kappaL_exp_se,kappaL_sim,kappaL_sim_se\n");
    size_t i05 = 0, i2 = 0;
    for (size_t i = 0; i < NROWS; i++) {
        if (syn_t(i) == 0.5) i05 = i;
        if (syn_t(i) == 2) i2 = i;
    }
    cr_assert(i05 && i2);
    const double want[2][5] = {{0.5, 13.8, 0.5, syn_kappa(0.5), 0.01 * (double)i05},
                               {2, 10.8, 1.6, syn_kappa(2), 0.01 * (double)i2}};
    for (int r = 0; r < 2; r++) {
        cr_assert_not_null(fgets(line, sizeof line, f));
        char label[8], run[64];
        double v0, g[5];
        cr_assert_eq(sscanf(line, "%7[^,],%63[^,],%lf,%lf,%lf,%lf,%lf,%lf", label, run, &v0, &g[0], &g[1], &g[2], &g[3], &g[4]), 8, "%s", line);
        cr_expect_str_eq(label, r ? "b)" : "a)");
        cr_expect_str_eq(run, "synthetic");
        cr_expect_float_eq(v0, 1.0, 1e-12);
        /* the CSV keeps 9 significant digits */
        for (int k = 0; k < 5; k++) cr_expect_float_eq(g[k], want[r][k], 1e-8 * fabs(want[r][k]), "row %d field %d: %.17g", r, k, g[k]);
    }
    fclose(f);
    snprintf(path, sizeof path, "%s/table1.md", out);
    f = fopen(path, "r");
    cr_assert_not_null(f);
    int seen = 0;
    char row[256];
    snprintf(row, sizeof row, "| a) | synthetic | 1 | 0.5 | 13.8 \xc2\xb1 0.5 | %.1f \xc2\xb1 %.1f |", syn_kappa(0.5), 0.01 * (double)i05);
    while (fgets(line, sizeof line, f)) seen |= strstr(line, row) != NULL;
    fclose(f);
    cr_expect(seen, "table1.md row a)");
    remove_tree(dir);
}

Test(figure, bad_run_folders_name_the_file_and_line)
{
    char dir[256], err[1024];
    char *missing[] = {"figures", "/nonexistent/run", "--fig", "4"};
    cr_expect_eq(run_figures(missing, 4, err, sizeof err), BK_EXIT_USAGE);
    cr_expect(strstr(err, "/nonexistent/run/run.txt") != NULL, "%s", err);
    make_run(dir, sizeof dir, 0);
    char path[512];
    snprintf(path, sizeof path, "%s/forces.csv", dir);
    FILE *f = fopen(path, "a");
    fputs("1,2,3\n", f);
    fclose(f);
    char *argv[] = {"figures", dir, "--fig", "4", "-o", dir};
    cr_expect_eq(run_figures(argv, 6, err, sizeof err), BK_EXIT_USAGE);
    char want[600];
    snprintf(want, sizeof want, "%s/forces.csv:%d: expected 11 fields, found 3", dir, NROWS + 2);
    cr_expect(strstr(err, want) != NULL, "got \"%s\", want \"%s\"", err, want);
    char *bad_width[] = {"figures", dir, "--width", "3 parsecs"};
    cr_expect_eq(run_figures(bad_width, 4, err, sizeof err), BK_EXIT_USAGE);
    cr_expect(strstr(err, "width") != NULL, "%s", err);
    remove_tree(dir);
}

/* ---- Fig. 3 ----------------------------------------------------------- */

#define NBEADS 61

static double shape_y(double x) { return 0.02 * sin(2 * M_PI * x / 0.3) * sin(M_PI * x / 0.3); }

static void write_shapes(const char *dir)
{
    char path[512];
    snprintf(path, sizeof path, "%s/shapes", dir);
    cr_assert_eq(mkdir(path, 0777), 0);
    static const char *const names[2] = {"shape_t000000.500000.csv", "shape_t000002.000000.csv"};
    for (int k = 0; k < 2; k++) {
        snprintf(path, sizeof path, "%s/shapes/%s", dir, names[k]);
        FILE *f = fopen(path, "w");
        cr_assert_not_null(f);
        fputs("# t_s = x; tension_N is that of the segment from this bead to the next\ns_m,x_m,y_m,tension_N\n", f);
        for (int i = 0; i < NBEADS; i++) {
            double x = 0.3 * i / (NBEADS - 1);
            fprintf(f, "%.12g,%.12g,%.12g,%.9g\n", x, x, shape_y(x), -1e-3);
        }
        fclose(f);
    }
}

/* What `buckle track` writes for frame 30 (t = 0.5 s in tracked.csv): a
 * shape 2 mm above the simulated one, in cm, with an untracked column. */
static double tracked_y_m(double x) { return shape_y(x) + 0.002; }

static void write_tracked_shape(const char *dir)
{
    char path[512];
    snprintf(path, sizeof path, "%s/tracked", dir);
    cr_assert_eq(mkdir(path, 0777), 0);
    snprintf(path, sizeof path, "%s/tracked/frame_00030.csv", dir);
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f);
    fputs("x_px,y_px,x_cm,y_cm,visible,y_smooth_cm\n", f);
    for (int i = 0; i <= 40; i++) {
        double x = 0.29 * i / 40;
        if (i == 20) fprintf(f, "%d,nan,nan,nan,0,nan\n", i);
        else fprintf(f, "%d,1,%.12g,%.12g,1,0\n", i, 100 * x, 100 * tracked_y_m(x));
    }
    fclose(f);
}

/* The camera's frame: 586 px of 0.63 mm. */
#define FRAME_WIDTH_M (586 * 0.63e-3)

Test(figure, fig3_shape_one_cm_below_and_scale_bars_to_scale)
{
    char dir[256], out[300], err[1024], path[600];
    make_run(dir, sizeof dir, 1);
    write_shapes(dir);
    write_tracked_shape(dir);
    snprintf(out, sizeof out, "%s/figs", dir);
    char *argv[] = {"figures", dir, "--fig", "3", "--format", "svg", "-o", out};
    cr_assert_eq(run_figures(argv, 8, err, sizeof err), 0, "%s", err);
    snprintf(path, sizeof path, "%s/fig3.svg", out);
    svg_doc d;
    cr_assert_eq(svg_load(path, &d), 0);
    cr_expect_eq(d.n_images, 2, "one frame per shapes_at time");
    double box[4] = {0, 0, 0, 0};
    plot_frame(&d, box);   /* the first panel */
    /* the scale bars: one black stroke, 3 cm across then 1 cm up */
    const svg_path *bar = NULL, *yel = NULL;
    for (size_t i = 0; i < d.n_paths; i++) {
        const svg_path *p = &d.paths[i];
        int inside = p->n && p->xy[1] > box[1] && p->xy[1] < box[1] + box[3];
        if (inside && p->has_stroke && p->stroke == BK_FIG_BLACK && p->n == 3) bar = p;
        if (inside && p->has_stroke && p->stroke == BK_FIG_YELLOW) yel = p;
    }
    cr_assert(bar && yel, "scale bar and yellow shape in panel a)");
    for (size_t i = 0; i < d.n_paths; i++) /* the first yellow stroke: panel a)'s */
        if (d.paths[i].has_stroke && d.paths[i].stroke == BK_FIG_YELLOW) { yel = &d.paths[i]; break; }
    double across = bar->xy[0] - bar->xy[2], up = bar->xy[3] - bar->xy[5];
    double s = across / 0.03;   /* pt per metre */
    cr_expect_float_eq(up * 3, across, 0.01, "bars %g and %g pt are not 3 cm and 1 cm", across, up);
    cr_expect_float_eq(across / box[2], 0.03 / FRAME_WIDTH_M, 1e-4, "3 cm bar is %g of the frame", across / box[2]);
    /* the simulated shape, to scale and 1 cm below the filament axis (the frame's middle row) */
    /* (cairo merges segments that are collinear to its 1/256 pt grid) */
    cr_assert_geq(yel->n, NBEADS / 2);
    double Yaxis = box[1] + box[3] / 2, worst = 0;
    for (int k = 0; k < NBEADS; k++) {
        double x = 0.3 * k / (NBEADS - 1);
        worst = fmax(worst, svg_path_distance(yel, yel->xy[0] + x * s, Yaxis - (shape_y(x) - 0.01) * s));
    }
    cr_expect_lt(worst, 0.05, "the yellow shape is up to %g pt off", worst);
    /* the tracked shape in blue, also 1 cm below, broken where untracked */
    const svg_path *green = NULL;
    for (size_t i = 0; i < d.n_paths; i++)
        if (d.paths[i].has_stroke && d.paths[i].stroke == BK_FIG_BLUE) green = green ? green : &d.paths[i];
    cr_assert_not_null(green, "no blue (tracked) shape");
    /* told apart in grey and by colour-blind readers: relative luminance
     * (sRGB, WCAG) at least 0.4 apart; and where they agree both show: the
     * simulated band is wider than the tracked line with its halo, and
     * drawn first */
    double lum[2];
    unsigned rgbs[2] = {yel->stroke, green->stroke};
    for (int k = 0; k < 2; k++) {
        lum[k] = 0;
        for (int c = 0; c < 3; c++) {
            double v = ((rgbs[k] >> (16 - 8 * c)) & 255) / 255.0;
            v = v <= 0.04045 ? v / 12.92 : pow((v + 0.055) / 1.055, 2.4);
            lum[k] += (c == 0 ? 0.2126 : c == 1 ? 0.7152 : 0.0722) * v;
        }
    }
    cr_expect_geq(fabs(lum[0] - lum[1]), 0.4, "luminances %g and %g", lum[0], lum[1]);
    double halo = 0;
    for (size_t i = 0; i < d.n_paths; i++)
        if (&d.paths[i] > yel && d.paths[i].has_stroke && d.paths[i].stroke == 0xffffff && d.paths[i].n == green->n)
            halo = fmax(halo, d.paths[i].width);
    cr_expect_gt(yel->width, fmax(halo, green->width) + 0.5, "band %g pt, tracked line %g pt with halo %g pt",
                 yel->width, green->width, halo);
    cr_expect_lt(yel, green, "the simulated band lies under the tracked line");
    size_t moves = 0;
    for (size_t k = 0; k < green->n; k++) moves += green->cmd[k] == 'M';
    cr_expect_eq(moves, 2, "the NaN column breaks the line");
    worst = 0;
    for (int i = 0; i <= 40; i++) {
        double x = 0.29 * i / 40;
        if (i != 20) worst = fmax(worst, svg_path_distance(green, yel->xy[0] + x * s, Yaxis - (tracked_y_m(x) - 0.01) * s));
    }
    cr_expect_lt(worst, 0.05, "the green shape is up to %g pt off", worst);
    svg_free(&d);
    remove_tree(dir);
}

/* ---- bands, and a legend that must make room --------------------------- */

Test(figure, legend_makes_room_above_a_band_that_fills_the_plot)
{
    bk_fig_opts o;
    bk_err e;
    cr_assert_eq(bk_fig_opts_defaults(&o, &e), 0);
    o.format = BK_FIG_SVG;
    char path[] = "/tmp/bk_fig_band_XXXXXX";
    int fd = mkstemp(path);
    cr_assert_geq(fd, 0);
    close(fd);
    bk_fig *f = bk_fig_alloc(path, &o, 0.06, &e);
    cr_assert_not_null(f, "%s", e.msg);
    bk_fig_axes *ax = bk_fig_axes_add(f, 0, 0, bk_fig_width_pt(f), bk_fig_height_pt(f));
    enum { N = 50 };
    double x[N], lo[N], hi[N], mid[N];
    for (int i = 0; i < N; i++) {
        x[i] = 10.0 * i / (N - 1);
        lo[i] = 0;
        hi[i] = 1;
        mid[i] = 0.5 + 0.3 * sin(x[i]);
    }
    bk_fig_axis_set(ax, BK_FIG_X, BK_FIG_LINEAR, 0, 0, "x (m)");
    bk_fig_axis_set(ax, BK_FIG_Y, BK_FIG_LINEAR, 0, 0, "y (m)");
    cr_assert_eq(bk_fig_band(ax, BK_FIG_Y, x, lo, hi, N, BK_FIG_SKYBLUE, 0.4, "band"), 0);
    cr_assert_eq(bk_fig_line(ax, BK_FIG_Y, x, mid, N, (bk_fig_style){BK_FIG_BLUE, 0, 0, 0}, "line"), 0);
    bk_fig_axes_legend(ax, 1);
    cr_assert_eq(bk_fig_finish(f, &e), 0, "%s", e.msg);
    bk_fig_free(f);
    svg_doc d;
    cr_assert_eq(svg_load(path, &d), 0);
    double box[4] = {0, 0, 0, 0};
    plot_frame(&d, box);
    axis_read ya;
    read_linear_y(&d, box, o.font_pt, &ya);
    double a, b;
    cr_expect_lt(fit_axis(&ya, 0, &a, &b), 0.01);
    /* the band: one filled sky-blue path along hi and back along lo */
    const svg_path *band = NULL;
    for (size_t i = 0; i < d.n_paths; i++)
        if (d.paths[i].has_fill && d.paths[i].fill == BK_FIG_SKYBLUE && (!band || d.paths[i].n > band->n)) band = &d.paths[i];
    cr_assert_not_null(band);
    cr_expect(band->closed);
    double ymin = INFINITY, ymax = -INFINITY;
    for (size_t k = 0; k < band->n; k++) {
        ymin = fmin(ymin, band->xy[2 * k + 1]);
        ymax = fmax(ymax, band->xy[2 * k + 1]);
    }
    cr_expect_float_eq(ymin, a + b * 1.0, 0.02, "band top at %g, y = 1 at %g", ymin, a + b);
    cr_expect_float_eq(ymax, a + b * 0.0, 0.02);
    /* the legend text sits above the band's top edge */
    double ts = o.font_pt * BK_FIG_TICK_SCALE;
    svg_font_ref ref;
    cr_assert_eq(svg_font_ref_make(&ref, "abdeilnt", ts), 0);
    size_t found = 0;
    for (size_t i = 0; i < d.n_texts; i++) {
        char s[32];
        double w;
        if (svg_text_decode(&d, &d.texts[i], &ref, s, sizeof s, &w) || (strcmp(s, "band") && strcmp(s, "line"))) continue;
        found++;
        cr_expect_lt(d.texts[i].y[0] + 0.25 * ts, ymin, "legend \"%s\" at %g reaches into the band (top %g)", s, d.texts[i].y[0], ymin);
    }
    cr_expect_eq(found, 2);
    svg_font_ref_free(&ref);
    svg_free(&d);
    remove(path);
}

/* ---- an ensemble folder --------------------------------------------------- */

Test(figure, ensemble_folder_gives_table1_quantiles_as_gsl_does)
{
    char dir[256], ens[300], member[320], out[320], err[1024], path[600], line[512];
    make_run(dir, sizeof dir, 0);
    snprintf(ens, sizeof ens, "%s/ens", dir);
    snprintf(member, sizeof member, "%s/member_0000", ens);
    cr_assert_eq(mkdir(ens, 0777), 0);
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "mkdir -p '%s' && cp '%s/run.txt' '%s/forces.csv' '%s/kappa.csv' '%s/'", member, dir, dir, dir, member);
    cr_assert_eq(system(cmd), 0);
    /* 7 members; kappa L at 0.5 s and 2 s, one member undefined at 2 s */
    static const double k05[7] = {12.1, 9.7, 14.4, 11.0, 10.2, 13.3, 12.8}, k2[7] = {8.0, 7.5, NAN, 9.9, 8.8, 7.1, 10.4};
    snprintf(path, sizeof path, "%s/ensemble_members.csv", ens);
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f);
    fputs("member,t_s,kappaL,P_fixed_N,P_moving_N,n_inflect\n", f);
    for (int m = 0; m < 7; m++) {
        fprintf(f, "%04d,0.5,%.9g,0.001,0.002,5\n", m, k05[m]);
        fprintf(f, "%04d,2,%.9g,0.001,0.002,5\n", m, k2[m]);
    }
    fclose(f);
    snprintf(out, sizeof out, "%s/figs", dir);
    char *argv[] = {"figures", ens, "--fig", "5", "--format", "svg", "-o", out};
    cr_assert_eq(run_figures(argv, 8, err, sizeof err), 0, "%s", err);
    snprintf(path, sizeof path, "%s/table1.csv", out);
    f = fopen(path, "r");
    cr_assert_not_null(f);
    cr_assert_not_null(fgets(line, sizeof line, f));
    cr_expect(strstr(line, ",ens_members,kappaL_ens_q05,kappaL_ens_median,kappaL_ens_q95\n") != NULL, "%s", line);
    for (int r = 0; r < 2; r++) {
        double v[7];
        size_t n = 0;
        for (int m = 0; m < 7; m++)
            if (isfinite(r ? k2[m] : k05[m])) v[n++] = r ? k2[m] : k05[m];
        gsl_sort(v, 1, n);
        cr_assert_not_null(fgets(line, sizeof line, f));
        const char *p = line;
        for (int comma = 0; comma < 8; comma++) p = strchr(p, ',') + 1;
        size_t members;
        double q05, med, q95;
        cr_assert_eq(sscanf(p, "%zu,%lf,%lf,%lf", &members, &q05, &med, &q95), 4, "%s", line);
        cr_expect_eq(members, n);
        cr_expect_float_eq(q05, gsl_stats_quantile_from_sorted_data(v, 1, n, 0.05), 1e-7);
        cr_expect_float_eq(med, gsl_stats_median_from_sorted_data(v, 1, n), 1e-7);
        cr_expect_float_eq(q95, gsl_stats_quantile_from_sorted_data(v, 1, n, 0.95), 1e-7);
        cr_expect(strstr(line, "synthetic ensemble") != NULL, "%s", line);
    }
    fclose(f);
    remove_tree(dir);
}

/* Every path of the vector output is something drawn on purpose: a path with
 * arcs is a set of dots (data or legend markers), each subpath a circle of
 * at most a few points across, with no straight segment. A marker drawn
 * after a text run once began with a line from the text's end (a stray
 * hairline through the axis label in the PDF and SVG). */
Test(figure, svg_has_no_stray_strokes_from_markers)
{
    char dir[256], out[300];
    svg_doc d;
    render_fig4(dir, sizeof dir, out, sizeof out, &d);
    size_t dotted = 0;
    for (size_t i = 0; i < d.n_paths; i++) {
        const svg_path *p = &d.paths[i];
        if (!memchr(p->cmd, 'C', p->n)) continue;
        dotted++;
        double x0 = 0, x1 = 0, y0 = 0, y1 = 0;
        for (size_t q = 0; q <= p->n; q++) {
            if (q == p->n || p->cmd[q] == 'M') {
                if (q) cr_expect_leq(fmax(x1 - x0, y1 - y0), 6.0, "path %zu: a subpath %g x %g pt is no dot", i,
                                     x1 - x0, y1 - y0);
                if (q == p->n) break;
                x0 = x1 = p->xy[2 * q];
                y0 = y1 = p->xy[2 * q + 1];
            }
            cr_expect_neq(p->cmd[q], 'L', "path %zu (fill #%06x): a straight segment among arcs", i, p->fill);
            x0 = fmin(x0, p->xy[2 * q]);
            x1 = fmax(x1, p->xy[2 * q]);
            y0 = fmin(y0, p->xy[2 * q + 1]);
            y1 = fmax(y1, p->xy[2 * q + 1]);
        }
    }
    cr_expect_geq(dotted, 2, "the kappa dots and their legend marker");
    svg_free(&d);
    remove_tree(dir);
}

/* A relaxation run is named so, not by the compression speed its record
 * still holds (v0 = 1 cm/s in the synthetic run). */
Test(figure, relaxation_run_is_not_labelled_with_a_speed)
{
    char dir[256], out[300], path[600];
    make_run(dir, sizeof dir, 0);
    snprintf(path, sizeof path, "%s/run.txt", dir);
    FILE *f = fopen(path, "a");
    fputs("\n[protocol]\nkind            = relax                  ; protocol\n", f);
    fclose(f);
    snprintf(out, sizeof out, "%s/figs", dir);
    char *argv[] = {"figures", dir, "--fig", "4", "--format", "svg", "-o", out};
    char err[1024];
    cr_assert_eq(run_figures(argv, 8, err, sizeof err), 0, "%s", err);
    snprintf(path, sizeof path, "%s/fig4.svg", out);
    svg_doc d;
    cr_assert_eq(svg_load(path, &d), 0, "%s", path);
    bk_fig_opts o;
    cr_assert_eq(bk_fig_opts_defaults(&o, NULL), 0);
    svg_font_ref ref;
    cr_assert_eq(svg_font_ref_make(&ref, "abcdefghijklmnopqrstuvwxyz =./0123456789", o.font_pt), 0);
    int relax = 0;
    for (size_t i = 0; i < d.n_texts; i++) {
        char s[64];
        double w;
        svg_text_decode(&d, &d.texts[i], &ref, s, sizeof s, &w);
        relax += strcmp(s, "relaxation") == 0;
        cr_expect_null(strstr(s, "cm/s"), "a speed in the label: %s", s);
    }
    cr_expect_eq(relax, 1, "the panel names the protocol");
    svg_font_ref_free(&ref);
    svg_free(&d);
    remove_tree(dir);
}

/* A snapshot time of run.txt without its shapes/ file is an error naming
 * the time and the nearest file, not a panel of another time. */
Test(figure, fig3_refuses_a_snapshot_time_without_its_shape_file)
{
    char dir[256], out[300], err[1024], path[600];
    make_run(dir, sizeof dir, 0);
    write_shapes(dir);
    snprintf(path, sizeof path, "%s/shapes/shape_t000002.000000.csv", dir);
    cr_assert_eq(remove(path), 0);
    snprintf(out, sizeof out, "%s/figs", dir);
    char *argv[] = {"figures", dir, "--fig", "3", "--format", "svg", "-o", out};
    cr_expect_eq(run_figures(argv, 8, err, sizeof err), BK_EXIT_USAGE);
    cr_expect(strstr(err, "no shape at t = 2 s") && strstr(err, "the nearest is shape_t000000.500000.csv"),
              "%s", err);
    snprintf(path, sizeof path, "%s/fig3.svg", out);
    cr_expect_neq(access(path, F_OK), 0, "no figure written");
    remove_tree(dir);
}
