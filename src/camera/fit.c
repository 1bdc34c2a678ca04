/* fit: owns the drag fit (see include/camera/fit.h): its option table, the
 * tracked frames as filament-frame points, the initial shape from the T0
 * frame, the point-to-curve distance, one relaxation simulation per trial
 * c, and the minimisation over log c with GSL's Brent minimiser. */
#include "io/ini.h"
#include "camera/fit.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_min.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "physics/protocol.h"
#include "physics/sim.h"

#define BK_OPTION_STRUCT bk_fit_params
const bk_option bk_fit_option_table[] = {
#include "camera/fit_options.def"
};
const size_t bk_fit_option_count = sizeof bk_fit_option_table / sizeof bk_fit_option_table[0];

BK_OPTION_STRUCT_FUNCS(bk_fit_params, bk_fit_params, bk_fit_option_table, bk_fit_option_count, "fit")

/* ---- tracked frames as points ---- */

static int fit_cmp_x(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int bk_fit_obs_from_track(const bk_track_frame *f, const bk_camera_calib *c, double t_s,
                          bk_fit_obs *o, bk_err *err)
{
    memset(o, 0, sizeof *o);
    o->t_s = t_s;
    o->xy_m = malloc(2 * (f->n_tracked + 1) * sizeof *o->xy_m);
    if (!o->xy_m)
        return bk_err_nomem(err, "the fit");
    for (size_t col = 0; col < f->width; col++) {
        if (!f->visible[col] || !isfinite(f->y_px[col]))
            continue;
        double x_cm, y_cm;
        bk_camera_px_to_cm(c, (double)col, f->y_px[col], &x_cm, &y_cm);
        o->xy_m[2 * o->n] = x_cm * 1e-2;
        o->xy_m[2 * o->n + 1] = y_cm * 1e-2;
        if (++o->n > f->n_tracked)
            break;
    }
    if (o->n < 2) {
        bk_fit_obs_free(o);
        return bk_err_set(err, "fit: frame at t = %g s has %zu tracked columns", t_s,
                          f->n_tracked);
    }
    /* With the rod on the left x falls with the column: sort by x. */
    qsort(o->xy_m, o->n, 2 * sizeof *o->xy_m, fit_cmp_x);
    return 0;
}

void bk_fit_obs_free(bk_fit_obs *o)
{
    free(o->xy_m);
    o->xy_m = NULL;
    o->n = 0;
}

/* ---- equal-chord resampling ---- */

/* First point beyond parameter *t of segment *seg (of pts) at distance d
 * from q; advances seg and t. Returns 0, or -1 when the polyline ends first. */
static int fit_chord_step(const double *pts, size_t n_pts, size_t *seg, double *t,
                          const double q[2], double d, double out[2])
{
    for (size_t s = *seg; s + 1 < n_pts; s++) {
        const double *a = &pts[2 * s], *b = &pts[2 * s + 2];
        double ex = b[0] - a[0], ey = b[1] - a[1];
        double fx = a[0] - q[0], fy = a[1] - q[1];
        double A = ex * ex + ey * ey, B = 2 * (ex * fx + ey * fy), C = fx * fx + fy * fy - d * d;
        double disc = B * B - 4 * A * C;
        if (A <= 0 || disc < 0)
            continue;
        /* The far root: the circle is left going forward along the segment. */
        double u = (-B + sqrt(disc)) / (2 * A);
        double t0 = s == *seg ? *t : 0.0;
        if (u >= t0 && u <= 1.0) {
            *seg = s;
            *t = u;
            out[0] = a[0] + u * ex;
            out[1] = a[1] + u * ey;
            return 0;
        }
    }
    return -1;
}

/* Walks n_seg chords of length d; returns the distance left from the last
 * point to the end of the polyline along it (>= 0), or -1 if it ran off. */
static double fit_chord_walk(const double *pts, size_t n_pts, size_t n_seg, double d, double *r)
{
    size_t seg = 0;
    double t = 0, q[2] = {pts[0], pts[1]};
    if (r) {
        r[0] = q[0];
        r[1] = q[1];
    }
    for (size_t k = 1; k <= n_seg; k++) {
        double next[2];
        if (fit_chord_step(pts, n_pts, &seg, &t, q, d, next) < 0)
            return -1;
        q[0] = next[0];
        q[1] = next[1];
        if (r) {
            r[2 * k] = q[0];
            r[2 * k + 1] = q[1];
        }
    }
    const double *a = &pts[2 * seg], *b = &pts[2 * seg + 2];
    double left = (1 - t) * hypot(b[0] - a[0], b[1] - a[1]);
    for (size_t s = seg + 1; s + 1 < n_pts; s++)
        left += hypot(pts[2 * s + 2] - pts[2 * s], pts[2 * s + 3] - pts[2 * s + 1]);
    return left;
}

int bk_fit_resample_equal_chords(const double *pts, size_t n_pts, size_t n_seg, double *r,
                                 double *chord_m, bk_err *err)
{
    if (n_pts < 2 || n_seg < 1)
        return bk_err_set(err, "fit: resampling needs 2 points and 1 segment");
    double total = 0;
    for (size_t s = 0; s + 1 < n_pts; s++)
        total += hypot(pts[2 * s + 2] - pts[2 * s], pts[2 * s + 3] - pts[2 * s + 1]);
    if (!(total > 0))
        return bk_err_set(err, "fit: the shape has zero length");
    /* Chords are never longer than the arc they span, so d = total/n_seg
     * runs off (or lands exactly) and a small d stops short: bisect. */
    double lo = 0, hi = total / (double)n_seg;
    if (fit_chord_walk(pts, n_pts, n_seg, hi, NULL) >= 0)
        lo = hi;
    for (int it = 0; it < 200 && hi - lo > 1e-15 * hi; it++) {
        double mid = 0.5 * (lo + hi);
        if (fit_chord_walk(pts, n_pts, n_seg, mid, NULL) < 0)
            hi = mid;
        else
            lo = mid;
    }
    if (!(lo > 0) || fit_chord_walk(pts, n_pts, n_seg, lo, r) < 0)
        return bk_err_set(err, "fit: equal-chord resampling failed (a curve folding back?)");
    /* The last point lands within the bisection's precision of the end. */
    r[2 * n_seg] = pts[2 * n_pts - 2];
    r[2 * n_seg + 1] = pts[2 * n_pts - 1];
    *chord_m = lo;
    return 0;
}

int bk_fit_initial_shape(const bk_track_frame *f, const bk_camera_calib *c, double smooth_m,
                         size_t n_seg, double *r, double *length_m, bk_err *err)
{
    if (!isfinite(f->moving_end_px[0]) || !isfinite(f->moving_end_px[1]))
        return bk_err_set(err, "fit: the T0 frame has no moving clamp");
    bk_fit_obs o;
    if (bk_fit_obs_from_track(f, c, 0.0, &o, err))
        return -1;
    double *x = malloc(o.n * sizeof *x), *y = malloc(o.n * sizeof *y);
    double *ys = malloc(o.n * sizeof *ys), *poly = malloc(2 * (o.n + 2) * sizeof *poly);
    int rc = 0;
    if (!x || !y || !ys || !poly) {
        rc = bk_err_nomem(err, "the fit");
        goto done;
    }
    for (size_t i = 0; i < o.n; i++) {
        x[i] = o.xy_m[2 * i];
        y[i] = o.xy_m[2 * i + 1];
    }
    bk_track_smooth_xy(x, y, o.n, smooth_m, 2, ys);
    double xe_cm, ye_cm;
    bk_camera_px_to_cm(c, f->moving_end_px[0], f->moving_end_px[1], &xe_cm, &ye_cm);
    size_t np = 0;
    poly[2 * np] = 0;
    poly[2 * np++ + 1] = 0;
    for (size_t i = 0; i < o.n; i++)
        if (x[i] > 0 && x[i] < xe_cm * 1e-2) {
            poly[2 * np] = x[i];
            poly[2 * np++ + 1] = ys[i];
        }
    poly[2 * np] = xe_cm * 1e-2;
    poly[2 * np++ + 1] = ye_cm * 1e-2;
    double chord;
    rc = bk_fit_resample_equal_chords(poly, np, n_seg, r, &chord, err);
    if (rc == 0)
        *length_m = chord * (double)n_seg;
done:
    free(x);
    free(y);
    free(ys);
    free(poly);
    bk_fit_obs_free(&o);
    return rc;
}

/* ---- distance ---- */

static double fit_seg_dist2(double px, double py, const double *a, const double *b)
{
    double dx = b[0] - a[0], dy = b[1] - a[1], L2 = dx * dx + dy * dy;
    double t = L2 > 0 ? ((px - a[0]) * dx + (py - a[1]) * dy) / L2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double ex = a[0] + t * dx - px, ey = a[1] + t * dy - py;
    return ex * ex + ey * ey;
}

double bk_fit_curve_distance(const double *xy, size_t n, const double *r, size_t nb,
                             double *max_m)
{
    /* The nearest segment is within a few of the one spanning the point's
     * x, unless the curve is much steeper than these filaments get. */
    enum { REACH = 4 };
    double sum = 0, mx = 0;
    size_t j = 0;
    for (size_t i = 0; i < n; i++) {
        double px = xy[2 * i], py = xy[2 * i + 1];
        while (j + 2 < nb && r[2 * j + 2] < px)
            j++;
        size_t s0 = j > REACH ? j - REACH : 0, s1 = j + REACH + 2 < nb ? j + REACH : nb - 2;
        double best = INFINITY;
        for (size_t s = s0; s <= s1; s++) {
            double d2 = fit_seg_dist2(px, py, &r[2 * s], &r[2 * s + 2]);
            best = d2 < best ? d2 : best;
        }
        sum += best;
        mx = best > mx ? best : mx;
    }
    if (max_m)
        *max_m = sqrt(mx);
    return n ? sqrt(sum / (double)n) : NAN;
}

/* ---- the fit ---- */

struct bk_fit {
    bk_model model;
    bk_protocol_params pp;   /* the drive; its trajectory samples in traj */
    double *traj;            /* 2 traj_n: times, then displacements */
    double *r0;
    double t_offset_s;       /* camera time at the simulation's t = 0 */
    const bk_fit_obs *obs;
    size_t n_obs;
    char integrator[64];
    bk_integ_opts opts;
    long evaluations;
};

bk_fit *bk_fit_alloc_driven(const bk_model *m, const bk_protocol_params *pp, const double *r0,
                            double t_offset_s, const bk_fit_obs *obs, size_t n_obs, const char *integrator,
                            const bk_integ_opts *opts, bk_err *err)
{
    for (size_t k = 0; k < n_obs; k++)
        if (k && obs[k].t_s <= obs[k - 1].t_s) {
            bk_err_set(err, "fit: frame times must increase");
            return NULL;
        }
    if (n_obs == 0) {
        bk_err_set(err, "fit: no frames to fit");
        return NULL;
    }
    size_t nc = 2 * (m->n_seg + 1), nt = pp->kind == BK_PROTO_TRAJECTORY ? pp->traj_n : 0;
    /* one block: the record, the initial shape, the trajectory's times and displacements */
    bk_fit *f = bk_calloc(1, sizeof *f + (nc + 2 * nt) * sizeof(double), err, "the fit");
    if (!f)
        return NULL;
    f->r0 = (double *)(f + 1);
    f->traj = nt ? f->r0 + nc : NULL;
    f->model = *m;
    f->pp = *pp;
    if (nt) {
        memcpy(f->traj, pp->traj_t_s, nt * sizeof *f->traj);
        memcpy(f->traj + nt, pp->traj_d_m, nt * sizeof *f->traj);
        f->pp.traj_t_s = f->traj;
        f->pp.traj_d_m = f->traj + nt;
    }
    memcpy(f->r0, r0, nc * sizeof *r0);
    f->t_offset_s = t_offset_s;
    f->obs = obs;
    f->n_obs = n_obs;
    snprintf(f->integrator, sizeof f->integrator, "%s", integrator);
    f->opts = *opts;
    return f;
}

bk_fit *bk_fit_alloc(const bk_model *m, int clamp, const double *r0, double t0_s,
                     const bk_fit_obs *obs, size_t n_obs, const char *integrator,
                     const bk_integ_opts *opts, bk_err *err)
{
    for (size_t k = 0; k < n_obs; k++)
        if (!(obs[k].t_s > t0_s) || (k && obs[k].t_s <= obs[k - 1].t_s)) {
            bk_err_set(err, "fit: frame times must follow T0 = %g s in increasing order", t0_s);
            return NULL;
        }
    if (n_obs == 0) {
        bk_err_set(err, "fit: no frames after T0 = %g s", t0_s);
        return NULL;
    }
    bk_protocol_params pp = {.kind = BK_PROTO_RELAX, .clamp = clamp};
    return bk_fit_alloc_driven(m, &pp, r0, t0_s, obs, n_obs, integrator, opts, err);
}

void bk_fit_set_offset(bk_fit *f, double t_offset_s) { f->t_offset_s = t_offset_s; }

void bk_fit_free(bk_fit *f) { free(f); }

/* Runs the simulation with drag c and calls back at each frame k with use[k]. */
typedef void (*fit_visit)(void *ctx, size_t k, const double *r, size_t nb);

static int fit_run(bk_fit *f, double c, const unsigned char *use, fit_visit visit, void *ctx,
                   bk_err *err)
{
    if (!(c > 0) || !isfinite(c))
        return bk_err_set(err, "fit: trial c = %g N s/m^2 is not positive", c);
    bk_model m = f->model;
    m.drag_Pa_s = c;
    bk_protocol_params pp = f->pp;
    pp.traj_t0_s = f->t_offset_s;
    bk_sim *s = bk_sim_alloc(&m, &pp, f->r0, f->integrator, &f->opts, err);
    if (!s)
        return bk_err_prefix(err, "fit");
    f->evaluations++;
    int rc = 0;
    for (size_t k = 0; k < f->n_obs && rc == 0; k++) {
        if (use && !use[k])
            continue;
        double t = f->obs[k].t_s - f->t_offset_s;
        if (t <= 0) /* before the simulation starts: the initial shape */
            visit(ctx, k, f->r0, m.n_seg + 1);
        else if (bk_sim_advance(s, t, err) != BK_INTEG_OK)
            rc = bk_err_prefix(err, "fit: simulation");
        else
            visit(ctx, k, bk_sim_beads(s), m.n_seg + 1);
    }
    bk_sim_free(s);
    return rc;
}

typedef struct fit_sum {
    const bk_fit_obs *obs;
    double sum2;
    size_t n;
} fit_sum;

static void fit_visit_sum(void *ctx, size_t k, const double *r, size_t nb)
{
    fit_sum *s = ctx;
    double d = bk_fit_curve_distance(s->obs[k].xy_m, s->obs[k].n, r, nb, NULL);
    s->sum2 += d * d * (double)s->obs[k].n;
    s->n += s->obs[k].n;
}

int bk_fit_distance(bk_fit *f, double drag_Pa_s, const unsigned char *use, double *d_m,
                    bk_err *err)
{
    fit_sum s = {f->obs, 0, 0};
    if (fit_run(f, drag_Pa_s, use, fit_visit_sum, &s, err))
        return -1;
    if (s.n == 0)
        return bk_err_set(err, "fit: no frame selected");
    *d_m = sqrt(s.sum2 / (double)s.n);
    return 0;
}

typedef struct fit_copy {
    double **out;
} fit_copy;

static void fit_visit_copy(void *ctx, size_t k, const double *r, size_t nb)
{
    fit_copy *c = ctx;
    memcpy(c->out[k], r, 2 * nb * sizeof *r);
}

int bk_fit_simulate(bk_fit *f, double drag_Pa_s, double **out, bk_err *err)
{
    fit_copy c = {out};
    return fit_run(f, drag_Pa_s, NULL, fit_visit_copy, &c, err);
}

/* ---- minimisation ---- */

typedef struct fit_fn_ctx {
    bk_fit *f;
    const unsigned char *use;
    int failed;
    bk_err err;
} fit_fn_ctx;

/* D as a function of u = ln c for gsl_function; a failed simulation
 * returns a huge value (and is reported after the iteration). */
static double fit_fn(double u, void *p)
{
    fit_fn_ctx *c = p;
    double d;
    if (c->failed || bk_fit_distance(c->f, exp(u), c->use, &d, &c->err)) {
        c->failed = 1;
        return 1e300;
    }
    return d;
}

static int fit_brent(fit_fn_ctx *ctx, double a, double m, double b, double fa, double fm,
                     double fb, double tol, double *u_opt, double *f_opt, bk_err *err)
{
    gsl_min_fminimizer *mz = gsl_min_fminimizer_alloc(gsl_min_fminimizer_brent);
    if (!mz)
        return bk_err_nomem(err, "the fit");
    gsl_function fn = {fit_fn, ctx};
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    int st = gsl_min_fminimizer_set_with_values(mz, &fn, m, fm, a, fa, b, fb);
    for (int it = 0; st == GSL_SUCCESS && it < 200; it++) {
        st = gsl_min_fminimizer_iterate(mz);
        if (st != GSL_SUCCESS || ctx->failed)
            break;
        st = gsl_min_test_interval(gsl_min_fminimizer_x_lower(mz),
                                   gsl_min_fminimizer_x_upper(mz), tol, 0.0);
        if (st == GSL_SUCCESS)
            break;
        st = st == GSL_CONTINUE ? GSL_SUCCESS : st;
    }
    gsl_set_error_handler(old);
    *u_opt = gsl_min_fminimizer_x_minimum(mz);
    *f_opt = gsl_min_fminimizer_f_minimum(mz);
    gsl_min_fminimizer_free(mz);
    if (ctx->failed)
        return bk_err_set(err, "%s", ctx->err.msg);
    if (st != GSL_SUCCESS)
        return bk_err_set(err, "fit: Brent minimiser: %s", gsl_strerror(st));
    return 0;
}

/* The edge of {u : D(u) <= limit} between u_in (inside) and u_out (outside). */
static int fit_edge(fit_fn_ctx *ctx, double u_in, double u_out, double limit, double tol,
                    double *edge, bk_err *err)
{
    while (fabs(u_out - u_in) > tol) {
        double mid = 0.5 * (u_in + u_out), d = fit_fn(mid, ctx);
        if (ctx->failed)
            return bk_err_set(err, "%s", ctx->err.msg);
        if (d <= limit)
            u_in = mid;
        else
            u_out = mid;
    }
    *edge = 0.5 * (u_in + u_out);
    return 0;
}

int bk_fit_minimise(bk_fit *f, const bk_fit_params *p, const unsigned char *use, double *grid_c,
                    double *grid_d, bk_fit_result *res, bk_err *err)
{
    memset(res, 0, sizeof *res);
    if (!(p->drag_min_Pa_s > 0) || !(p->drag_max_Pa_s > p->drag_min_Pa_s) || p->grid < 3)
        return bk_err_set(err, "fit: bad search range c = %g .. %g N s/m^2", p->drag_min_Pa_s,
                          p->drag_max_Pa_s);
    for (size_t k = 0; k < f->n_obs; k++)
        res->n_frames += !use || use[k];
    size_t n = (size_t)p->grid;
    double *u = malloc(n * sizeof *u), *d = malloc(n * sizeof *d);
    if (!u || !d) {
        free(u);
        free(d);
        return bk_err_nomem(err, "the fit");
    }
    long ev0 = f->evaluations;
    fit_fn_ctx ctx = {f, use, 0, {0}};
    double ua = log(p->drag_min_Pa_s), ub = log(p->drag_max_Pa_s);
    size_t best = 0;
    int rc = 0;
    for (size_t i = 0; i < n && rc == 0; i++) {
        u[i] = ua + (ub - ua) * (double)i / (double)(n - 1);
        d[i] = fit_fn(u[i], &ctx);
        if (ctx.failed)
            rc = bk_err_set(err, "%s", ctx.err.msg);
        best = d[i] < d[best] ? i : best;
        if (grid_c)
            grid_c[i] = exp(u[i]);
        if (grid_d)
            grid_d[i] = d[i];
    }
    if (rc == 0 && (best == 0 || best == n - 1))
        rc = bk_err_set(err, "fit: the distance is smallest at the end of the search range "
                             "(c = %g N s/m^2); widen fit.c_min .. fit.c_max",
                        exp(u[best]));
    double uo = 0, dmin = 0;
    if (rc == 0)
        rc = fit_brent(&ctx, u[best - 1], u[best], u[best + 1], d[best - 1], d[best],
                       d[best + 1], p->tol, &uo, &dmin, err);
    if (rc == 0) {
        double limit = sqrt(dmin * dmin + p->sigma_m * p->sigma_m / (double)res->n_frames);
        res->drag_Pa_s = exp(uo);
        res->d_min_m = dmin;
        res->d_limit_m = limit;
        /* Walk the grid outward from the optimum, on each side, to a point
         * above the limit, then bisect between. */
        size_t lo = u[best] < uo ? best : best - 1;
        while (lo > 0 && d[lo] <= limit)
            lo--;
        size_t hi = u[best] > uo ? best : best + 1;
        while (hi + 1 < n && d[hi] <= limit)
            hi++;
        double e = 0;
        res->lo_open = d[lo] <= limit;
        res->hi_open = d[hi] <= limit;
        res->c_lo_Ns_m2 = p->drag_min_Pa_s;
        res->c_hi_Ns_m2 = p->drag_max_Pa_s;
        if (!res->lo_open && (rc = fit_edge(&ctx, uo, u[lo], limit, p->tol, &e, err)) == 0)
            res->c_lo_Ns_m2 = exp(e);
        if (rc == 0 && !res->hi_open &&
            (rc = fit_edge(&ctx, uo, u[hi], limit, p->tol, &e, err)) == 0)
            res->c_hi_Ns_m2 = exp(e);
    }
    res->evaluations = f->evaluations - ev0;
    free(u);
    free(d);
    return rc;
}

/* ---- the fine fit and the extrapolation in N ---- */

/* The minimum of D near c_start: a bracket of +-1 % in c, walked downhill
 * (the N -> 2N shift is a few tenths of a per cent), then Brent. */
static int fit_refine(bk_fit *f, const bk_fit_params *p, const unsigned char *use, double c_start,
                      double *c_opt, double *d_opt, bk_err *err)
{
    fit_fn_ctx ctx = {f, use, 0, {0}};
    const double h = 0.01;
    double u[3] = {log(c_start) - h, log(c_start), log(c_start) + h}, d[3];
    for (int i = 0; i < 3; i++)
        d[i] = fit_fn(u[i], &ctx);
    for (int it = 0; !ctx.failed && it < 40 && !(d[1] < d[0] && d[1] < d[2]); it++) {
        int down = d[0] < d[2]; /* walk towards the lower end */
        if (down) {
            u[2] = u[1], d[2] = d[1], u[1] = u[0], d[1] = d[0];
            u[0] = u[1] - h, d[0] = fit_fn(u[0], &ctx);
        } else {
            u[0] = u[1], d[0] = d[1], u[1] = u[2], d[1] = d[2];
            u[2] = u[1] + h, d[2] = fit_fn(u[2], &ctx);
        }
    }
    if (ctx.failed)
        return bk_err_set(err, "%s", ctx.err.msg);
    if (!(d[1] < d[0] && d[1] < d[2]))
        return bk_err_set(err, "fit: no minimum of the distance within 40 %% of c = %g N s/m^2 at 2N", c_start);
    double uo, dmin;
    if (fit_brent(&ctx, u[0], u[1], u[2], d[0], d[1], d[2], p->tol, &uo, &dmin, err))
        return -1;
    *c_opt = exp(uo);
    *d_opt = dmin;
    return 0;
}

/* ---- the joint fit of c and the time offset ---- */

/* Signed distance from (px, py) to the polyline r (nb points): positive
 * left of the direction of the nearest segment (above, for x ascending). */
static double fit_signed_distance(double px, double py, const double *r, size_t nb, size_t *j)
{
    enum { REACH = 4 };
    while (*j + 2 < nb && r[2 * *j + 2] < px)
        (*j)++;
    size_t s0 = *j > REACH ? *j - REACH : 0, s1 = *j + REACH + 2 < nb ? *j + REACH : nb - 2;
    double best = INFINITY;
    size_t bs = s0;
    for (size_t s = s0; s <= s1; s++) {
        double d2 = fit_seg_dist2(px, py, &r[2 * s], &r[2 * s + 2]);
        if (d2 < best) {
            best = d2;
            bs = s;
        }
    }
    const double *a = &r[2 * bs], *b = &r[2 * bs + 2];
    double cross = (b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0]);
    return cross >= 0 ? sqrt(best) : -sqrt(best);
}

typedef struct fit_resid_ctx {
    const bk_fit_obs *obs;
    const size_t *start;   /* first residual of frame k */
    double *res;
} fit_resid_ctx;

static void fit_visit_resid(void *ctx, size_t k, const double *r, size_t nb)
{
    fit_resid_ctx *c = ctx;
    size_t j = 0;
    for (size_t i = 0; i < c->obs[k].n; i++)
        c->res[c->start[k] + i] = fit_signed_distance(c->obs[k].xy_m[2 * i], c->obs[k].xy_m[2 * i + 1], r, nb, &j);
}

/* The residuals at (u = ln c, tau). */
static int fit_resid(bk_fit *f, const unsigned char *use, const size_t *start, double u, double tau,
                     double *res, bk_err *err)
{
    double keep = f->t_offset_s;
    f->t_offset_s = tau;
    fit_resid_ctx c = {f->obs, start, res};
    int rc = fit_run(f, exp(u), use, fit_visit_resid, &c, err);
    f->t_offset_s = keep;
    return rc;
}

static double fit_sum2(const double *r, size_t n)
{
    double s = 0;
    for (size_t i = 0; i < n; i++)
        s += r[i] * r[i];
    return s;
}

/* Gauss-Newton with Levenberg damping from x = (u, tau); max_iter
 * iterations at most. On return x the optimum, A = J^T J there (2x2, row
 * major), *s2 the sum of squares and *n_res the residual count. */
typedef struct fit_gn {
    double x[2], A[4], s2;
    size_t n_res;
} fit_gn;

static int fit_gauss_newton(bk_fit *f, const bk_fit_params *p, const unsigned char *use, fit_gn *g, int max_iter,
                            bk_err *err)
{
    size_t *start = malloc((f->n_obs + 1) * sizeof *start), n = 0;
    if (!start)
        return bk_err_nomem(err, "the fit");
    for (size_t k = 0; k < f->n_obs; k++) { /* only the frames used own residuals */
        start[k] = n;
        if (!use || use[k])
            n += f->obs[k].n;
    }
    double *r = calloc(n ? 6 * n : 1, sizeof *r);
    if (!r) {
        free(start);
        return bk_err_nomem(err, "the fit");
    }
    double *rp = r + n, *jp = r + 2 * n, *jm = r + 3 * n, *J = r + 4 * n; /* J: 2 columns of n */
    double span = f->obs[f->n_obs - 1].t_s - f->obs[0].t_s;
    const double h[2] = {1e-3, 1e-3 * (span > 0 ? span : 1.0)}; /* steps: 0.1 % in c, 0.1 % of the span */
    const double tol[2] = {p->tol, p->tol * (span > 0 ? span : 1.0)};
    double lambda = 1e-3;
    int rc = fit_resid(f, use, start, g->x[0], g->x[1], r, err);
    double s2 = rc ? 0 : fit_sum2(r, n);
    int converged = 0;
    for (int it = 0; rc == 0 && it <= max_iter; it++) {
        /* the Jacobian by central differences */
        for (int a = 0; rc == 0 && a < 2; a++) {
            double xp[2] = {g->x[0], g->x[1]}, xm[2] = {g->x[0], g->x[1]};
            xp[a] += h[a];
            xm[a] -= h[a];
            rc = fit_resid(f, use, start, xp[0], xp[1], jp, err);
            if (rc == 0)
                rc = fit_resid(f, use, start, xm[0], xm[1], jm, err);
            for (size_t i = 0; rc == 0 && i < n; i++)
                J[a * n + i] = (jp[i] - jm[i]) / (2 * h[a]);
        }
        if (rc)
            break;
        double A[4] = {0}, b[2] = {0};
        for (size_t i = 0; i < n; i++) {
            A[0] += J[i] * J[i];
            A[1] += J[i] * J[n + i];
            A[3] += J[n + i] * J[n + i];
            b[0] -= J[i] * r[i];
            b[1] -= J[n + i] * r[i];
        }
        A[2] = A[1];
        memcpy(g->A, A, sizeof A);
        if (converged || it == max_iter)
            break;
        /* damped steps until the sum of squares falls */
        int accepted = 0, small_gain = 0;
        double dx[2] = {0, 0};
        for (int tries = 0; tries < 12 && !accepted; tries++) {
            double a0 = A[0] * (1 + lambda), a3 = A[3] * (1 + lambda), det = a0 * a3 - A[1] * A[2];
            if (!(det > 0) || !isfinite(det)) {
                lambda *= 10;
                continue;
            }
            dx[0] = (a3 * b[0] - A[1] * b[1]) / det;
            dx[1] = (a0 * b[1] - A[2] * b[0]) / det;
            if ((rc = fit_resid(f, use, start, g->x[0] + dx[0], g->x[1] + dx[1], rp, err)))
                break;
            double s2n = fit_sum2(rp, n);
            if (s2n <= s2) {
                accepted = 1;
                small_gain = s2 - s2n <= 1e-10 * s2;
                g->x[0] += dx[0];
                g->x[1] += dx[1];
                memcpy(r, rp, n * sizeof *r);
                s2 = s2n;
                lambda = fmax(lambda / 10, 1e-9);
            } else
                lambda *= 10;
        }
        if (rc)
            break;
        /* converged when the step is below the tolerances (or no step
         * lowers the sum: at the noise floor); then J once more here */
        if (!accepted || small_gain || (fabs(dx[0]) < tol[0] && fabs(dx[1]) < tol[1]))
            converged = 1;
    }
    if (rc == 0 && !converged)
        rc = bk_err_set(err, "fit: the joint fit of c and the time offset did not converge in %d iterations", max_iter);
    g->s2 = s2;
    g->n_res = n;
    free(r);
    free(start);
    return rc;
}

int bk_fit_minimise_offset(bk_fit *f, const bk_fit_params *p, const unsigned char *use, double c_start,
                           double t_start_s, bk_fit_result *res, bk_err *err)
{
    memset(res, 0, sizeof *res);
    if (!(c_start > 0))
        return bk_err_set(err, "fit: starting c = %g N s/m^2 is not positive", c_start);
    for (size_t k = 0; k < f->n_obs; k++)
        res->n_frames += !use || use[k];
    long ev0 = f->evaluations;
    fit_gn g = {{log(c_start), t_start_s}, {0}, 0, 0};
    int rc = fit_gauss_newton(f, p, use, &g, 30, err);
    if (rc == 0) {
        double det = g.A[0] * g.A[3] - g.A[1] * g.A[2];
        if (!(det > 0))
            rc = bk_err_set(err, "fit: c and the time offset cannot be told apart by these frames (singular fit)");
        else {
            double n = (double)g.n_res, delta = p->sigma_m * p->sigma_m / (double)res->n_frames;
            double wu = sqrt(delta * n * g.A[3] / det), wt = sqrt(delta * n * g.A[0] / det);
            res->drag_Pa_s = exp(g.x[0]);
            res->c_lo_Ns_m2 = exp(g.x[0] - wu);
            res->c_hi_Ns_m2 = exp(g.x[0] + wu);
            res->has_offset = 1;
            res->t_offset_s = g.x[1];
            res->t_lo_s = g.x[1] - wt;
            res->t_hi_s = g.x[1] + wt;
            res->d_min_m = sqrt(g.s2 / n);
            res->d_limit_m = sqrt(res->d_min_m * res->d_min_m + delta);
        }
    }
    res->evaluations = f->evaluations - ev0;
    return rc;
}

int bk_fit_extrapolate(bk_fit *fine, const bk_fit_params *p, const unsigned char *use, bk_fit_result *res,
                       bk_err *err)
{
    if (res->extrapolated)
        return bk_err_set(err, "fit: already extrapolated");
    long ev0 = fine->evaluations;
    const double q = pow(2.0, BK_FIT_ORDER) - 1;
    double cN = res->drag_Pa_s, c2N = cN, tN = res->t_offset_s, t2N = tN, d2N = res->d_min_m;
    if (res->has_offset) {
        fit_gn g = {{log(cN), tN}, {0}, 0, 0};
        if (fit_gauss_newton(fine, p, use, &g, 30, err))
            return bk_err_prefix(err, "at 2N");
        c2N = exp(g.x[0]);
        t2N = g.x[1];
        d2N = sqrt(g.s2 / (double)g.n_res);
    } else if (fit_refine(fine, p, use, cN, &c2N, &d2N, err))
        return -1;
    /* the finer model's distance; the limit keeps its noise term */
    res->d_limit_m = sqrt(fmax(res->d_limit_m * res->d_limit_m - res->d_min_m * res->d_min_m, 0) + d2N * d2N);
    res->d_min_m = d2N;
    double cR = c2N + (c2N - cN) / q, corr = fabs(cR - c2N);
    /* the noise interval's relative widths, about the new optimum, widened */
    res->c_lo_Ns_m2 = cR * (res->c_lo_Ns_m2 / cN) - corr;
    res->c_hi_Ns_m2 = cR * (res->c_hi_Ns_m2 / cN) + corr;
    res->drag_N_Pa_s = cN;
    res->drag_2N_Pa_s = c2N;
    res->drag_Pa_s = cR;
    if (res->has_offset) {
        double tR = t2N + (t2N - tN) / q, tc = fabs(tR - t2N);
        res->t_lo_s = tR - (tN - res->t_lo_s) - tc;
        res->t_hi_s = tR + (res->t_hi_s - tN) + tc;
        res->t_offset_N_s = tN;
        res->t_offset_2N_s = t2N;
        res->t_offset_s = tR;
    }
    res->extrapolated = 1;
    res->evaluations += fine->evaluations - ev0;
    return 0;
}
