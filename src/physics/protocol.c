/* protocol: clamp schemes and drives, the state <-> bead map, and the ODE
 * callbacks handed to the integrators (see include/physics/protocol.h).
 *
 * Each bead coordinate c is either mapped to a state index (free or slider)
 * or prescribed. Then, with B the 0/1 map, the dynamics D_q dq/dt = F_q is
 * the Rayleigh-dissipation form of the bead equations: D_q = B^T D B,
 * F_q = -B^T dV/dr, H_q = B^T H B; it stays a gradient flow. */
#include "physics/protocol.h"

#include <math.h>
#include <stddef.h>

#include "physics/theory.h"

#define BK_OPTION_STRUCT bk_protocol_params
const bk_option bk_clamp_option_table[] = {
#include "physics/clamp_options.def"
};
const size_t bk_clamp_option_count = sizeof bk_clamp_option_table / sizeof bk_clamp_option_table[0];

#define BK_OPTION_STRUCT bk_protocol_params
const bk_option bk_protocol_option_table[] = {
#include "physics/protocol_options.def"
};
const size_t bk_protocol_option_count = sizeof bk_protocol_option_table / sizeof bk_protocol_option_table[0];

void bk_protocol_params_resolve(bk_protocol_params *pp, const bk_model *m)
{
    double Pc = BK_THEORY_P_CRIT * m->EI_Nm2 / (m->length_m * m->length_m);
    if (pp->load_ratio > 0.0) pp->load_N = pp->load_ratio * Pc;
}

#include <gsl/gsl_errno.h>
#include <gsl/gsl_interp.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define P1 (BK_MODEL_HALF_BW + 1)

struct bk_protocol {
    bk_model model;
    bk_protocol_params pp;
    size_t nc;          /* 2(N+1) bead coordinates */
    size_t dim;         /* state size */
    long *map;          /* nc: state index, or -1 if prescribed */
    int *moving;        /* nc: 1 for coordinates driven by the speed protocol */
    double *r0;         /* nc: initial beads (prescribed values at t = 0) */
    double *mass;       /* dim */
    double *r, *g, *band, *v; /* workspaces, nc (band: nc*P1) */
    double t_stop;
    /* trajectory: samples (t, D) in the record's clock, the moving part
     * [i_start, i_stop] interpolated by spline; D0 = D(t0) */
    double *traj_t, *traj_d, traj_t0, traj_D0;
    size_t traj_n, i_start, i_stop;
    gsl_interp *spline;   /* NULL when the piston never moves */
    double t_start;       /* simulation time the piston starts (trajectory), else 0 */
    long slider;        /* state index of the slider, or -1 */
    size_t clamp0_last, clampN_first; /* prescribed beads 0..clamp0_last, clampN_first..N */
    /* H_q = B^T H B as a gather: state band slot gather_dst[k] += weight *
     * full band slot gather_src[k]; built once, since the map is fixed */
    size_t n_gather, *gather_src, *gather_dst;
    double *gather_w;
    bk_ode ode;
};

static int proto_force(void *ctx, double t, const double *q, double *F);
static int proto_hessian(void *ctx, double t, const double *q, double *H, double *dFdt);

const bk_model *bk_protocol_model(const bk_protocol *p) { return &p->model; }
size_t bk_protocol_dim(const bk_protocol *p) { return p->dim; }
const bk_ode *bk_protocol_ode(bk_protocol *p) { return &p->ode; }
double bk_protocol_stop_time(const bk_protocol *p) { return p->t_stop; }

void bk_protocol_free(bk_protocol *p)
{
    if (!p) return;
    free(p->map);
    free(p->moving);
    free(p->r0);
    free(p->mass);
    free(p->r);
    free(p->g);
    free(p->band);
    free(p->v);
    free(p->gather_src);
    free(p->gather_dst);
    free(p->gather_w);
    free(p->traj_t);
    free(p->traj_d);
    if (p->spline) gsl_interp_free(p->spline);
    free(p);
}

static int check_params(const bk_model *m, const bk_protocol_params *pp, bk_err *err)
{
    if (m->n_seg < 4) return bk_err_set(err, "N must be >= 4, got %zu", m->n_seg);
    if (pp->clamp == BK_CLAMP_PAPER && m->n_seg < 6)
        return bk_err_set(err, "the paper clamp needs N >= 6, got %zu", m->n_seg);
    if (pp->kind == BK_PROTO_SPEED) {
        if (!(pp->v0_m_s >= 0.0)) return bk_err_set(err, "v0 must be >= 0, got %g m/s", pp->v0_m_s);
        if (!(pp->stop_disp_m >= 0.0 && pp->stop_disp_m < m->length_m))
            return bk_err_set(err, "stop displacement must be in [0, L) = [0, %g) m, got %g m",
                              m->length_m, pp->stop_disp_m);
    }
    if (pp->kind == BK_PROTO_LOAD && !isfinite(pp->load_N))
        return bk_err_set(err, "load must be finite");
    if (pp->kind == BK_PROTO_TRAJECTORY) {
        if (pp->traj_n < 2 || !pp->traj_t_s || !pp->traj_d_m)
            return bk_err_input(err, "a trajectory needs at least 2 samples, got %zu", pp->traj_n);
        if (!isfinite(pp->traj_t0_s)) return bk_err_input(err, "the trajectory's time offset must be finite");
        for (size_t i = 0; i < pp->traj_n; i++) {
            if (!isfinite(pp->traj_t_s[i]) || !isfinite(pp->traj_d_m[i]))
                return bk_err_input(err, "trajectory sample %zu is not finite", i + 1);
            if (i && !(pp->traj_t_s[i] > pp->traj_t_s[i - 1]))
                return bk_err_input(err, "trajectory times must increase: sample %zu at %.9g s follows %.9g s", i + 1,
                                    pp->traj_t_s[i], pp->traj_t_s[i - 1]);
        }
    }
    return 0;
}

static double trajectory_at(const bk_protocol *p, double u, double *vel);

/* Copies the samples, holds the rest phases exactly and fits the moving
 * part. rest_tol classifies: the longest run of samples from the first one
 * within rest_tol of it is the piston before it starts, likewise at the
 * end; a record that never leaves the band has no motion. */
static int trajectory_init(bk_protocol *p, const bk_protocol_params *pp, bk_err *err)
{
    const size_t n = pp->traj_n;
    const double tol = pp->rest_tol_m;
    p->traj_t = malloc(n * sizeof *p->traj_t);
    p->traj_d = malloc(n * sizeof *p->traj_d);
    if (!p->traj_t || !p->traj_d) return bk_err_nomem(err, NULL);
    memcpy(p->traj_t, pp->traj_t_s, n * sizeof *p->traj_t);
    memcpy(p->traj_d, pp->traj_d_m, n * sizeof *p->traj_d);
    p->traj_n = n;
    p->traj_t0 = pp->traj_t0_s;
    double *d = p->traj_d;
    size_t is = 0, ie = n - 1;
    while (is + 1 < n && fabs(d[is + 1] - d[0]) <= tol) is++;
    while (ie > 0 && fabs(d[ie - 1] - d[n - 1]) <= tol) ie--;
    if (is >= ie) { /* never moves: all within the band of both ends */
        for (size_t i = 0; i < n; i++) d[i] = d[0];
        p->i_start = p->i_stop = 0;
    } else {
        for (size_t i = 0; i < is; i++) d[i] = d[0];
        for (size_t i = ie + 1; i < n; i++) d[i] = d[n - 1];
        d[is] = d[0];
        d[ie] = d[n - 1];
        p->i_start = is;
        p->i_stop = ie;
        size_t m = ie - is + 1;
        p->spline = gsl_interp_alloc(m >= 3 ? gsl_interp_steffen : gsl_interp_linear, m);
        if (!p->spline) return bk_err_nomem(err, NULL);
        gsl_error_handler_t *old = gsl_set_error_handler_off();
        int st = gsl_interp_init(p->spline, p->traj_t + is, d + is, m);
        gsl_set_error_handler(old);
        if (st != GSL_SUCCESS) return bk_err_set(err, "trajectory interpolation: %s", gsl_strerror(st));
    }
    const double D0 = trajectory_at(p, p->traj_t0, NULL);
    p->traj_D0 = D0;
    double dmax = 0.0;
    for (size_t i = 0; i < n; i++) dmax = fmax(dmax, d[i] - D0);
    if (!(dmax < p->model.length_m))
        return bk_err_input(err, "the trajectory moves the clamp %g m, not less than the filament (L = %g m)", dmax,
                            p->model.length_m);
    p->t_start = p->spline ? p->traj_t[is] - p->traj_t0 : 0.0;
    p->t_stop = p->spline ? p->traj_t[ie] - p->traj_t0 : INFINITY;
    if (p->t_stop <= 0.0) p->t_stop = INFINITY; /* stopped before the simulation starts */
    return 0;
}

/* Places the clamp beads of the paper scheme along the clamp directions. */
static void place_paper_clamps(bk_protocol *p)
{
    const size_t N = p->model.n_seg;
    const double dl = p->model.dl_m;
    for (int a = 0; a < 2; a++) {
        p->r0[2 + a] = p->r0[a] + dl * p->model.t0[a];
        p->r0[2 * (N - 1) + a] = p->r0[2 * N + a] + dl * p->model.tN[a];
    }
}

static void build_map(bk_protocol *p)
{
    const size_t N = p->model.n_seg;
    const int paper = p->pp.clamp == BK_CLAMP_PAPER;
    p->clamp0_last = paper ? 1 : 0;
    p->clampN_first = paper ? N - 1 : N;
    long idx = 0;
    for (size_t c = 0; c < p->nc; c++) p->map[c] = -1;
    for (size_t b = p->clamp0_last + 1; b < p->clampN_first; b++) {
        p->map[2 * b] = idx++;
        p->map[2 * b + 1] = idx++;
    }
    p->slider = -1;
    if (p->pp.kind == BK_PROTO_LOAD) {
        p->slider = idx++;
        for (size_t b = p->clampN_first; b <= N; b++) p->map[2 * b] = p->slider;
    }
    if (p->pp.kind == BK_PROTO_SPEED || p->pp.kind == BK_PROTO_TRAJECTORY)
        for (size_t b = p->clampN_first; b <= N; b++) p->moving[2 * b] = 1;
    p->dim = (size_t)idx;
}

/* Lists, for every pair of mapped coordinates within the band, where its
 * Hessian entry goes in the state band. */
static int build_gather(bk_protocol *p)
{
    const size_t nc = p->nc;
    size_t cap = nc * P1, k = 0;
    p->gather_src = malloc(cap * sizeof *p->gather_src);
    p->gather_dst = malloc(cap * sizeof *p->gather_dst);
    p->gather_w = malloc(cap * sizeof *p->gather_w);
    if (!p->gather_src || !p->gather_dst || !p->gather_w) return -1;
    for (size_t col = 0; col < nc; col++)
        for (size_t j = 0; j < P1 && col + j < nc; j++) {
            size_t row = col + j;
            long qi = p->map[row], qj = p->map[col];
            if (qi < 0 || qj < 0) continue;
            size_t lo = (size_t)(qi < qj ? qi : qj), hi = (size_t)(qi < qj ? qj : qi);
            p->gather_src[k] = col * P1 + j;
            p->gather_dst[k] = lo * P1 + (hi - lo);
            p->gather_w[k] = (qi == qj && row != col) ? 2.0 : 1.0; /* two coordinates tied to one slider */
            k++;
        }
    p->n_gather = k;
    return 0;
}

bk_protocol *bk_protocol_alloc(const bk_model *m, const bk_protocol_params *pp, const double *r_init,
                               bk_err *err)
{
    if (check_params(m, pp, err) < 0) return NULL;
    bk_protocol *p = bk_calloc(1, sizeof *p, err, NULL);
    if (!p) return NULL;
    p->model = *m;
    p->pp = *pp;
    p->model.clamp_terms = pp->clamp == BK_CLAMP_GHOST;
    p->nc = 2 * (m->n_seg + 1);
    p->map = calloc(p->nc, sizeof *p->map);
    p->moving = calloc(p->nc, sizeof *p->moving);
    p->r0 = malloc(p->nc * sizeof *p->r0);
    p->mass = calloc(p->nc, sizeof *p->mass);
    p->r = malloc(p->nc * sizeof *p->r);
    p->g = malloc(p->nc * sizeof *p->g);
    p->v = malloc(p->nc * sizeof *p->v);
    p->band = malloc(p->nc * P1 * sizeof *p->band);
    if (!p->map || !p->moving || !p->r0 || !p->mass || !p->r || !p->g || !p->v || !p->band) {
        bk_protocol_free(p);
        bk_err_nomem(err, NULL);
        return NULL;
    }
    memcpy(p->r0, r_init, p->nc * sizeof *p->r0);
    if (pp->clamp == BK_CLAMP_PAPER) place_paper_clamps(p);
    build_map(p);
    if (build_gather(p) < 0) {
        bk_protocol_free(p);
        bk_err_nomem(err, NULL);
        return NULL;
    }
    for (size_t c = 0; c < p->nc; c++)
        if (p->map[c] >= 0) p->mass[p->map[c]] += bk_model_bead_drag(&p->model, c / 2);
    p->t_stop = INFINITY;
    if (pp->kind == BK_PROTO_SPEED && pp->v0_m_s > 0.0) {
        p->t_stop = pp->stop_disp_m / pp->v0_m_s;
        if (pp->stop_time_s > 0.0 && pp->stop_time_s < p->t_stop) p->t_stop = pp->stop_time_s;
    }
    p->pp.traj_t_s = p->pp.traj_d_m = NULL; /* the caller's arrays: copied below, never kept */
    if (pp->kind == BK_PROTO_TRAJECTORY && trajectory_init(p, pp, err) < 0) {
        bk_protocol_free(p);
        return NULL;
    }
    p->ode = (bk_ode){.dim = p->dim, .half_bw = BK_MODEL_HALF_BW, .mass = p->mass,
                      .force = proto_force, .hessian = proto_hessian, .ctx = p};
    return p;
}

void bk_protocol_state_init(const bk_protocol *p, double *q)
{
    for (size_t c = 0; c < p->nc; c++)
        if (p->map[c] >= 0) q[p->map[c]] = p->r0[c];
    if (p->slider >= 0) q[p->slider] = p->r0[2 * p->model.n_seg];
}

/* The record's displacement D at its own time u, and dD/du. */
static double trajectory_at(const bk_protocol *p, double u, double *vel)
{
    const double *t = p->traj_t, *d = p->traj_d;
    if (vel) *vel = 0.0;
    if (!p->spline || u <= t[p->i_start]) return d[0];
    if (u >= t[p->i_stop]) return d[p->traj_n - 1];
    /* strictly inside the knots, so gsl_interp_eval cannot fail; no
     * accelerator (a binary search), so the protocol stays read-only */
    const size_t is = p->i_start;
    if (vel) *vel = gsl_interp_eval_deriv(p->spline, t + is, d + is, u, NULL);
    return gsl_interp_eval(p->spline, t + is, d + is, u, NULL);
}

double bk_protocol_travel(const bk_protocol *p, double t, double *vel)
{
    if (p->pp.kind == BK_PROTO_TRAJECTORY) return trajectory_at(p, t + p->traj_t0, vel) - p->traj_D0;
    if (p->pp.kind != BK_PROTO_SPEED || t <= 0.0) { if (vel) *vel = 0.0; return 0.0; }
    if (t < p->t_stop) { if (vel) *vel = p->pp.v0_m_s; return p->pp.v0_m_s * t; }
    if (vel) *vel = 0.0;
    return p->pp.v0_m_s * p->t_stop;
}

size_t bk_protocol_breakpoints(const bk_protocol *p, double bp[2])
{
    size_t k = 0;
    if (p->pp.kind == BK_PROTO_TRAJECTORY && p->t_start > 0.0 && p->t_start < p->t_stop) bp[k++] = p->t_start;
    if (isfinite(p->t_stop) && p->t_stop > 0.0) bp[k++] = p->t_stop;
    return k;
}

void bk_protocol_beads(const bk_protocol *p, double t, const double *q, double *r)
{
    const size_t N = p->model.n_seg;
    double travel = bk_protocol_travel(p, t, NULL);
    for (size_t c = 0; c < p->nc; c++) {
        if (p->map[c] >= 0) r[c] = q[p->map[c]];
        else r[c] = p->r0[c] - (p->moving[c] ? travel : 0.0);
    }
    if (p->slider >= 0 && p->pp.clamp == BK_CLAMP_PAPER) /* bead N-1 rides dl ahead of the slider */
        r[2 * (N - 1)] = q[p->slider] + p->model.dl_m * p->model.tN[0];
}

double bk_protocol_displacement(const bk_protocol *p, const double *r)
{
    const size_t N = p->model.n_seg;
    return p->r0[2 * N] - r[2 * N];
}

static int proto_force(void *ctx, double t, const double *q, double *F)
{
    bk_protocol *p = ctx;
    bk_protocol_beads(p, t, q, p->r);
    bk_model_gradient(&p->model, p->r, p->g);
    memset(F, 0, p->dim * sizeof *F);
    int ok = 1;
    for (size_t c = 0; c < p->nc; c++)
        if (p->map[c] >= 0) F[p->map[c]] -= p->g[c];
    if (p->slider >= 0) F[p->slider] -= p->pp.load_N; /* V_ext = P x_slider */
    for (size_t i = 0; i < p->dim; i++) ok &= isfinite(F[i]);
    return ok ? 0 : -1;
}

static int proto_hessian(void *ctx, double t, const double *q, double *H, double *dFdt)
{
    bk_protocol *p = ctx;
    const size_t nc = p->nc;
    bk_protocol_beads(p, t, q, p->r);
    bk_model_hessian(&p->model, p->r, NULL, p->band);
    memset(H, 0, p->dim * P1 * sizeof *H);
    for (size_t k = 0; k < p->n_gather; k++) H[p->gather_dst[k]] += p->gather_w[k] * p->band[p->gather_src[k]];
    if (!dFdt) return 0;
    /* dF_q/dt = -B^T H_r dr_presc/dt, nonzero only while the piston moves */
    memset(dFdt, 0, p->dim * sizeof *dFdt);
    double vel;
    bk_protocol_travel(p, t, &vel);
    if (vel == 0.0) return 0;
    memset(p->v, 0, nc * sizeof *p->v);
    for (size_t col = 0; col < nc; col++)
        for (size_t j = 0; j < P1 && col + j < nc; j++) {
            size_t row = col + j;
            double h = p->band[col * P1 + j];
            double vr = p->moving[row] ? -vel : 0.0, vc = p->moving[col] ? -vel : 0.0;
            p->v[row] += h * vc;
            if (row != col) p->v[col] += h * vr;
        }
    for (size_t c = 0; c < nc; c++)
        if (p->map[c] >= 0) dFdt[p->map[c]] -= p->v[c];
    return 0;
}

void bk_protocol_clamp_forces(const bk_protocol *p, const double *r, double *grad_work,
                              double F0[2], double FN[2])
{
    const size_t N = p->model.n_seg;
    bk_model_gradient(&p->model, r, grad_work);
    F0[0] = F0[1] = FN[0] = FN[1] = 0.0;
    for (size_t b = 0; b <= p->clamp0_last; b++) {
        F0[0] += grad_work[2 * b];
        F0[1] += grad_work[2 * b + 1];
    }
    for (size_t b = p->clampN_first; b <= N; b++) {
        FN[0] += grad_work[2 * b];
        FN[1] += grad_work[2 * b + 1];
    }
}

void bk_protocol_interior(const bk_protocol *p, size_t *first, size_t *last)
{
    *first = p->clamp0_last + 1;
    *last = p->clampN_first - 1;
}
