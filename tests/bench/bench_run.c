/* bench_run: owns the common run loop of the benchmarks (scenes, steppers,
 * recorded traces and their error measures); see bench_run.h. */
#include "base/clock.h"
#include "bench_run.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "physics/analysis.h"
#include "physics/shape.h"

/* ---- buckle's own integrators behind the stepper interface ---- */

static int bk_reset_cb(void *s, double t0, const double *q0) { return bk_integrator_reset(s, t0, q0); }
static bk_integ_status bk_advance_cb(void *s, double t_out, double t_limit, double *q, bk_err *err)
{
    return bk_integrator_advance(s, t_out, t_limit, q, err);
}
static const bk_integ_stats *bk_stats_cb(const void *s) { return bk_integrator_stats(s); }
static void bk_free_cb(void *s) { bk_integrator_free(s); }

int bench_stepper_buckle(const char *method, const bk_ode *ode, const bk_integ_opts *o, bench_stepper *s,
                         bk_err *err)
{
    bk_integrator *it = bk_integrator_alloc(method, ode, o, err);
    if (!it) return -1;
    *s = (bench_stepper){it, bk_reset_cb, bk_advance_cb, bk_stats_cb, bk_free_cb};
    return 0;
}

/* ---- scenes ---- */

void bench_scene_free(bench_scene *sc)
{
    free(sc->r_init);
    free(sc->t_out_s);
    sc->r_init = sc->t_out_s = NULL;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int bench_scene_set_outputs(bench_scene *sc, const double *t, size_t n, const double *snap_s, size_t n_snap,
                            bk_err *err)
{
    if (n == 0 || n_snap > BENCH_MAX_SNAP) return bk_err_set(err, "bad output times");
    double *c = malloc(n * sizeof *c);
    if (!c) return bk_err_set(err, "out of memory");
    memcpy(c, t, n * sizeof *c);
    free(sc->t_out_s);
    sc->t_out_s = c;
    sc->n_out = n;
    sc->t_end_s = c[n - 1];
    sc->n_snap = n_snap;
    for (size_t j = 0; j < n_snap; j++) {
        size_t best = 0;
        for (size_t k = 1; k < n; k++)
            if (fabs(c[k] - snap_s[j]) < fabs(c[best] - snap_s[j])) best = k;
        sc->snap_idx[j] = best;
    }
    return 0;
}

int bench_scene_paper(bench_scene *sc, const char *name, size_t N, double v0_m_s, double stop_disp_m,
                      double t_end_s, const double *snap_s, size_t n_snap, bk_err *err)
{
    memset(sc, 0, sizeof *sc);
    snprintf(sc->name, sizeof sc->name, "%s", name);
    bk_model_init(&sc->model, N, 0.29, 4e-3, 100e-6, 2.5e9, 9.1);
    sc->proto = (bk_protocol_params){.kind = BK_PROTO_SPEED, .v0_m_s = v0_m_s, .stop_disp_m = stop_disp_m};
    sc->r_init = malloc(2 * (N + 1) * sizeof *sc->r_init);
    size_t nf = (size_t)floor(t_end_s * 60.0 + 1e-9);
    double *t = malloc((nf + 1 + n_snap) * sizeof *t);
    if (!sc->r_init || !t) { free(t); bench_scene_free(sc); return bk_err_set(err, "out of memory"); }
    const double A0_m = 1e-3;
    if (bk_shape_modes(N, sc->model.length_m, &A0_m, 1, sc->r_init, err) < 0) {
        free(t);
        bench_scene_free(sc);
        return -1;
    }
    /* frame times as `buckle run` writes them, the snapshots and t_end, sorted and unique */
    size_t n = 0;
    for (size_t k = 1; k <= nf; k++) t[n++] = (double)k / 60.0;
    for (size_t j = 0; j < n_snap; j++) t[n++] = snap_s[j];
    t[n++] = t_end_s;
    qsort(t, n, sizeof *t, cmp_d);
    size_t u = 0;
    for (size_t k = 0; k < n; k++)
        if (t[k] <= t_end_s && (u == 0 || t[k] - t[u - 1] > 1e-12)) t[u++] = t[k];
    t[u - 1] = t_end_s;
    int rc = bench_scene_set_outputs(sc, t, u, snap_s, n_snap, err);
    free(t);
    if (rc < 0) bench_scene_free(sc);
    return rc;
}

/* ---- the run loop ---- */

/* The same loop as bk_sim_advance: land exactly on the piston stop (where
 * dF/dt jumps), then go on without a limit. */
static bk_integ_status advance_to(bench_stepper *s, double t_now, double t_out, double t_stop, double *q,
                                  bk_err *err)
{
    const double far = 1e300;
    if (t_out > t_stop && t_now < t_stop) {
        bk_integ_status st = s->advance(s->state, t_stop, t_stop, q, err);
        if (st != BK_INTEG_OK) return st;
    }
    return s->advance(s->state, t_out, t_out <= t_stop ? t_stop : far, q, err);
}

static int run_loop(const bench_scene *sc, bk_protocol *p, bench_stepper *s, bench_output_fn out, void *ctx,
                    double *q, bench_result *res, bk_err *err)
{
    const double t_stop = bk_protocol_stop_time(p);
    double t = 0.0;
    if (out && out(ctx, p, (size_t)-1, 0.0, q) < 0) return 0;
    for (size_t k = 0; k < sc->n_out; k++) {
        bk_err e2 = {0};
        bk_integ_status st = advance_to(s, t, sc->t_out_s[k], t_stop, q, &e2);
        if (st != BK_INTEG_OK) {
            res->status = st;
            snprintf(res->msg, sizeof res->msg, "%s", e2.msg);
            return 0;
        }
        t = sc->t_out_s[k];
        res->n_done = k + 1;
        res->t_reached_s = t;
        if (out && out(ctx, p, k, t, q) < 0) {
            res->status = BK_INTEG_FAILED;
            snprintf(res->msg, sizeof res->msg, "stopped by the output callback at t = %.9g s", t);
            return 0;
        }
    }
    (void)err;
    return 0;
}

int bench_run(const bench_scene *sc, const char *method, bench_stepper_make make, const bk_integ_opts *o,
              bench_output_fn out, void *ctx, bench_result *res, bk_err *err)
{
    memset(res, 0, sizeof *res);
    double t0 = bk_clock_s();
    bk_protocol *p = bk_protocol_alloc(&sc->model, &sc->proto, sc->r_init, err);
    if (!p) return -1;
    const bk_ode *ode = bk_protocol_ode(p);
    double *q = malloc(ode->dim * sizeof *q);
    bench_stepper s;
    if (!q || make(method, ode, o, &s, err) < 0) {
        if (!q) bk_err_set(err, "out of memory");
        free(q);
        bk_protocol_free(p);
        return -1;
    }
    bk_protocol_state_init(p, q);
    int rc = 0;
    if (s.reset(s.state, 0.0, q) < 0) {
        rc = bk_err_set(err, "the initial shape gives a non-finite force");
    } else {
        run_loop(sc, p, &s, out, ctx, q, res, err);
        res->stats = *s.stats(s.state);
    }
    s.free(s.state);
    res->wall_s = bk_clock_s() - t0;
    free(q);
    bk_protocol_free(p);
    return rc;
}

/* ---- traces ---- */

int bench_trace_alloc(bench_trace *tr, const bench_scene *sc, bk_err *err)
{
    memset(tr, 0, sizeof *tr);
    tr->proto = bk_protocol_alloc(&sc->model, &sc->proto, sc->r_init, err);
    if (!tr->proto) return -1;
    tr->dim = bk_protocol_dim(tr->proto);
    tr->nc = 2 * (sc->model.n_seg + 1);
    tr->n_out = sc->n_out;
    tr->t_s = sc->t_out_s;
    tr->q = malloc(tr->n_out * tr->dim * sizeof *tr->q);
    if (!tr->q) { bench_trace_free(tr); return bk_err_set(err, "out of memory"); }
    return 0;
}

void bench_trace_free(bench_trace *tr)
{
    bk_protocol_free(tr->proto);
    free(tr->q);
    tr->proto = NULL;
    tr->q = NULL;
}

static int record(void *ctx, const bk_protocol *p, size_t k, double t, const double *q)
{
    bench_trace *tr = ctx;
    (void)p; (void)t;
    if (k < tr->n_out) memcpy(tr->q + k * tr->dim, q, tr->dim * sizeof *q);
    return 0;
}

int bench_trace_run(bench_trace *tr, const bench_scene *sc, const char *method, bench_stepper_make make,
                    const bk_integ_opts *o, bk_err *err)
{
    return bench_run(sc, method, make, o, record, tr, &tr->res, err);
}

void bench_trace_beads(const bench_trace *tr, size_t k, double *r)
{
    bk_protocol_beads(tr->proto, tr->t_s[k], tr->q + k * tr->dim, r);
}

double bench_max_dist_m(const double *a, const double *b, size_t n_beads)
{
    double d = 0.0;
    for (size_t n = 0; n < n_beads; n++) d = fmax(d, hypot(a[2 * n] - b[2 * n], a[2 * n + 1] - b[2 * n + 1]));
    return d;
}

static double kappaL_at(const bench_trace *tr, const bench_scene *sc, const double *r, double *pos)
{
    size_t first, last;
    bk_protocol_interior(tr->proto, &first, &last);
    return bk_kappa_of_curve(r, sc->model.n_seg + 1, first, last, BK_MEASURE_X, sc->model.length_m, pos)
        .kappaL;
}

void bench_trace_compare(const bench_trace *tr, const bench_trace *ref, const bench_scene *sc, bench_errors *e)
{
    const size_t nc = tr->nc, nb = nc / 2, n = tr->n_out;
    double *r = malloc(4 * nc * sizeof *r), *rr = r + nc, *g = rr + nc, *pos = g + nc;
    double *fref = malloc(4 * n * sizeof *fref), *f = fref + 2 * n;
    memset(e, 0, sizeof *e);
    if (!r || !fref) { free(r); free(fref); e->pos_final_m = NAN; return; }
    /* clamp forces of both runs at every output; the floor keeps the
     * relative error finite where the reference force passes through zero */
    double fmax_ref = 0.0;
    for (size_t k = 0; k < n; k++) {
        double F0[2], FN[2], G0[2], GN[2];
        bench_trace_beads(ref, k, rr);
        bk_protocol_clamp_forces(ref->proto, rr, g, F0, FN);
        bench_trace_beads(tr, k, r);
        bk_protocol_clamp_forces(tr->proto, r, g, G0, GN);
        fref[2 * k] = hypot(F0[0], F0[1]);
        fref[2 * k + 1] = hypot(FN[0], FN[1]);
        f[2 * k] = hypot(G0[0] - F0[0], G0[1] - F0[1]);
        f[2 * k + 1] = hypot(GN[0] - FN[0], GN[1] - FN[1]);
        fmax_ref = fmax(fmax_ref, fmax(fref[2 * k], fref[2 * k + 1]));
    }
    for (size_t i = 0; i < 2 * n; i++) e->force_rel = fmax(e->force_rel, f[i] / fmax(fref[i], 1e-3 * fmax_ref));
    bench_trace_beads(ref, n - 1, rr);
    bench_trace_beads(tr, n - 1, r);
    e->pos_final_m = bench_max_dist_m(r, rr, nb);
    e->pos_snap_m = e->pos_final_m;
    e->kappaL_abs = fabs(kappaL_at(tr, sc, r, pos) - kappaL_at(ref, sc, rr, pos));
    for (size_t j = 0; j < sc->n_snap; j++) {
        size_t k = sc->snap_idx[j];
        bench_trace_beads(ref, k, rr);
        bench_trace_beads(tr, k, r);
        e->pos_snap_m = fmax(e->pos_snap_m, bench_max_dist_m(r, rr, nb));
        e->kappaL_abs = fmax(e->kappaL_abs, fabs(kappaL_at(tr, sc, r, pos) - kappaL_at(ref, sc, rr, pos)));
    }
    free(r);
    free(fref);
}
