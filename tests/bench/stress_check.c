/* stress_check: owns the stress scenes (the matrix) and the checks run on
 * each of them; see stress_check.h.
 *
 * Energy balance: with D q' = F = -dV/dq + F_ext and the clamp beads moved
 * by the protocol,
 *     dV/dt = -F^T D^-1 F + F_ext . q' + dV/dr . (dr/dt at fixed q),
 * so  V(T) - V(0) + int F^T D^-1 F dt = W_clamps + W_load, with
 * W_clamps = int dV/dr . dr/dt|_q dt (the clamps' reactions times their
 * velocities) and W_load = P times the slider's displacement. The integrals
 * use the trapezoidal rule on a graded output grid (fine where each piece of
 * the protocol starts, where the power has sqrt(t) transients) and the
 * coarse-grid rule estimates their error. The integrator's dense output
 * supplies the states, so output times do not shorten its steps. */
#include "stress_check.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_run.h"
#include "physics/shape.h"

const char *const stress_check_names[STRESS_N_CHECKS] = {"finite", "steps", "energy", "segments", "symmetry",
                                                         "halving"};

static const double paper_L_m = 0.29, paper_w_m = 4e-3, paper_th_m = 100e-6, paper_drag_Pa_s = 9.1;
/* the filament model is linear elastic: beyond 50 % strain a run says nothing */
static const double seg_strain_limit = 0.5;
/* floor of the energy check, relative to the largest energy term: below it
 * the velocity quadrature's bias in the first stiff transient (which the
 * stride-2 estimate does not see) is as large as the residual */
static const double energy_rel_floor = 1e-4;

double stress_euler_load_N(double E_Pa)
{
    const double I_m4 = paper_w_m * paper_th_m * paper_th_m * paper_th_m / 12.0;
    return 4.0 * M_PI * M_PI * E_Pa * I_m4 / (paper_L_m * paper_L_m);
}

/* ---- per-output accumulation ---- */

typedef struct acc {
    const stress_spec *sp;
    size_t nb, n;          /* beads; points stored so far */
    double t_stop;
    double *r, *r2, *r3, *g, *F; /* work */
    double *t, *Pd, *Pl, *Pr; /* per point: dissipated power, clamp power from the left and right */
    double V0, V, disp0, disp;
    double seg_min, seg_max, asym;
    int nonfinite, light;  /* light: record only the final beads */
    double *r_final;
    double *q1, *q2;       /* the state one and two outputs back */
    double Dv, Dv2;        /* dissipation from output-to-output velocities, fine and stride 2 */
} acc;

/* Clamp power dV/dr(t) . dr/dt|_q, the velocity by a difference inside the
 * protocol piece [a, b] holding t: the prescribed motion is linear in t there,
 * so it is exact; the gradient is taken at r(t) itself. */
static double clamp_power(acc *A, const bk_protocol *p, double t, const double *q, double a, double b, int left)
{
    const double h = 1e-3 * (b - a);
    double t1 = left ? t - h : t, t2 = left ? t : t + h;
    if (t1 < a) { t1 = t; t2 = t + h; }
    if (t2 > b) { t1 = t - h; t2 = t; }
    bk_protocol_beads(p, t, q, A->r);
    bk_model_gradient(bk_protocol_model(p), A->r, A->g);
    bk_protocol_beads(p, t1, q, A->r2);
    bk_protocol_beads(p, t2, q, A->r3);
    double P = 0.0;
    for (size_t i = 0; i < 2 * A->nb; i++) P += A->g[i] * (A->r3[i] - A->r2[i]) / (t2 - t1);
    return P;
}

static void shape_checks(acc *A, const bk_protocol *p, const double *r)
{
    const bk_model *m = bk_protocol_model(p);
    const size_t N = m->n_seg;
    for (size_t n = 0; n < N; n++) {
        double l = hypot(r[2 * n + 2] - r[2 * n], r[2 * n + 3] - r[2 * n + 1]) / m->dl_m;
        if (!(l >= A->seg_min)) A->seg_min = isnan(l) ? -INFINITY : l;
        if (!(l <= A->seg_max)) A->seg_max = isnan(l) ? INFINITY : l;
    }
    if (A->sp->kind == BK_PROTO_RELAX) {
        const double xm = r[0] + r[2 * N];
        for (size_t n = 0; n <= N; n++) {
            double dx = r[2 * n] + r[2 * (N - n)] - xm, dy = r[2 * n + 1] - r[2 * (N - n) + 1];
            A->asym = fmax(A->asym, hypot(dx, dy));
        }
    }
}

static int on_output(void *ctx, const bk_protocol *p, size_t k, double t, const double *q)
{
    acc *A = ctx;
    const bk_ode *ode = bk_protocol_ode((bk_protocol *)p);
    if (A->light) {
        bk_protocol_beads(p, t, q, A->r_final);
        return 0;
    }
    (void)k;
    if (A->n == 0) A->t_stop = bk_protocol_stop_time(p);
    bk_protocol_beads(p, t, q, A->r);
    for (size_t i = 0; i < ode->dim; i++)
        if (!isfinite(q[i])) A->nonfinite = 1;
    shape_checks(A, p, A->r);
    memcpy(A->r_final, A->r, 2 * A->nb * sizeof *A->r);
    double VE, VB;
    bk_model_energy(bk_protocol_model(p), A->r, &VE, &VB);
    A->V = VE + VB;
    A->disp = bk_protocol_displacement(p, A->r);
    if (A->n == 0) { A->V0 = A->V; A->disp0 = A->disp; }
    double Pd = 0.0;
    if (ode->force(ode->ctx, t, q, A->F) < 0) A->nonfinite = 1;
    for (size_t i = 0; i < ode->dim; i++) Pd += A->F[i] * A->F[i] / ode->mass[i];
    const size_t j = A->n++;
    A->t[j] = t;
    /* sum D dq^2/dt: noise of the interpolated state in the stiff stretching
     * directions enters squared and divided by the output spacing, where in
     * F^T D^-1 F it enters multiplied by EA/dl */
    if (j >= 1) {
        double s1 = 0.0;
        for (size_t i = 0; i < ode->dim; i++) s1 += ode->mass[i] * (q[i] - A->q1[i]) * (q[i] - A->q1[i]);
        A->Dv += s1 / (t - A->t[j - 1]);
    }
    if (j >= 2 && j % 2 == 0) {
        double s2 = 0.0;
        for (size_t i = 0; i < ode->dim; i++) s2 += ode->mass[i] * (q[i] - A->q2[i]) * (q[i] - A->q2[i]);
        A->Dv2 += s2 / (t - A->t[j - 2]);
    }
    if (j % 2 == 0) memcpy(A->q2, q, ode->dim * sizeof *q);
    memcpy(A->q1, q, ode->dim * sizeof *q);
    A->Pd[j] = Pd;
    const int before = t <= A->t_stop;
    const double a = before ? 0.0 : A->t_stop, b = before ? fmin(A->t_stop, A->sp->t_end_s) : A->sp->t_end_s;
    A->Pl[j] = clamp_power(A, p, t, q, a, b, 1);
    /* at the piston stop the power jumps: the next piece starts from zero clamp speed */
    A->Pr[j] = (t == A->t_stop && t < A->sp->t_end_s) ? clamp_power(A, p, t, q, t, A->sp->t_end_s, 0) : A->Pl[j];
    return 0;
}

/* Trapezoidal integral of a power over points [0, n) with stride s; the
 * right-hand limit at a segment's start, the left-hand one at its end. */
static double trapz(const acc *A, const double *Pl, const double *Pr, size_t s)
{
    double I = 0.0;
    for (size_t j = 0; j + s < A->n; j += s) I += 0.5 * (A->t[j + s] - A->t[j]) * (Pr[j] + Pl[j + s]);
    return I;
}

/* Output times: per protocol piece [a, b], M points graded geometrically
 * from a first spacing tau0; M even so the coarse rule (stride 2) keeps the
 * piece boundaries. */
static size_t graded_times(double a, double b, size_t M, double tau_min, double *t)
{
    const double span = b - a, tau0 = fmin(tau_min, 1e-3 * span);
    /* solve tau0 (rho^M - 1)/(rho - 1) = span for rho by bisection on log rho */
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi), rho = exp(mid);
        double s = tau0 * (pow(rho, (double)M) - 1.0) / (rho - 1.0);
        if (s > span) hi = mid; else lo = mid;
    }
    const double rho = exp(0.5 * (lo + hi));
    double dt = tau0, x = a;
    for (size_t j = 0; j < M; j++) {
        x += dt;
        dt *= rho;
        t[j] = x;
    }
    t[M - 1] = b;
    return M;
}

/* A tenth of the fastest relaxation time, c dl^2 / (4 EA): the stretching of
 * one segment. The paper clamp starts with such a transient (its clamp beads
 * are placed along the clamp, which strains the next segment), and its
 * dissipation is only measured if the outputs and the first step resolve it. */
static double stiff_time_s(const bk_model *m)
{
    return 0.1 * m->drag_Pa_s * m->dl_m * m->dl_m / (4.0 * m->EA_N);
}

static int build_scene(const stress_spec *sp, bench_scene *sc, size_t M, bk_err *err)
{
    memset(sc, 0, sizeof *sc);
    snprintf(sc->name, sizeof sc->name, "%.63s", sp->name);
    bk_model_init(&sc->model, sp->N, paper_L_m, paper_w_m, paper_th_m, sp->E_Pa, paper_drag_Pa_s * sp->c_factor);
    sc->proto.kind = sp->kind;
    sc->proto.clamp = sp->clamp;
    sc->proto.v0_m_s = sp->v0_m_s;
    sc->proto.stop_disp_m = sp->comp_frac * paper_L_m;
    sc->proto.load_N = sp->load_Pc * stress_euler_load_N(sp->E_Pa);
    sc->r_init = malloc(2 * (sp->N + 1) * sizeof *sc->r_init);
    double *amp = calloc((size_t)(sp->mode > 0 ? sp->mode : 1), sizeof *amp);
    double *t = malloc(2 * M * sizeof *t);
    int rc = 0;
    if (!sc->r_init || !amp || !t) rc = bk_err_set(err, "out of memory");
    if (rc == 0) {
        amp[sp->mode - 1] = sp->seed ? 0.0 : sp->A0_m; /* seeded: a straight start, then perturbed */
        rc = bk_shape_modes(sp->N, paper_L_m, amp, (size_t)sp->mode, sc->r_init, err);
        if (rc == 0 && sp->seed)
            rc = bk_shape_perturb(sp->N, paper_L_m, sp->A0_m, 10, sp->seed, sc->r_init, err);
    }
    if (rc == 0) {
        const double t_stop = sp->kind == BK_PROTO_SPEED && sp->v0_m_s > 0 ? sc->proto.stop_disp_m / sp->v0_m_s
                                                                            : INFINITY;
        size_t n = 0;
        const double tau = stiff_time_s(&sc->model);
        if (t_stop < sp->t_end_s) {
            n += graded_times(0.0, t_stop, M, tau, t);
            n += graded_times(t_stop, sp->t_end_s, M, tau, t + n);
        } else {
            n += graded_times(0.0, sp->t_end_s, 2 * M, tau, t);
        }
        rc = bench_scene_set_outputs(sc, t, n, NULL, 0, err);
    }
    free(amp);
    free(t);
    if (rc < 0) bench_scene_free(sc);
    return rc;
}

static int acc_alloc(acc *A, const stress_spec *sp, size_t n_out)
{
    memset(A, 0, sizeof *A);
    A->sp = sp;
    A->nb = sp->N + 1;
    const size_t nc = 2 * A->nb, np = n_out + 1;
    A->r = malloc((8 * nc) * sizeof *A->r);
    A->t = malloc(4 * np * sizeof *A->t);
    if (!A->r || !A->t) return -1;
    A->r2 = A->r + nc;
    A->g = A->r2 + nc;
    A->F = A->g + nc;      /* dim <= nc */
    A->r_final = A->F + nc;
    A->q1 = A->r_final + nc;
    A->q2 = A->q1 + nc;
    A->r3 = A->q2 + nc;
    A->Pd = A->t + np;
    A->Pl = A->Pd + np;
    A->Pr = A->Pl + np;
    A->seg_min = INFINITY;
    A->seg_max = -INFINITY;
    return 0;
}

static void acc_free(acc *A)
{
    free(A->r);
    free(A->t);
}

static void set_fail(stress_outcome *o, int check, double ratio)
{
    if (!(o->ratio[check] >= ratio)) o->ratio[check] = ratio;
}

static const char *run_method = "rodas4"; /* the tests; bench_stress sets the default integrator */
static double run_atol_m = 1e-7; /* scenes without their own atol (bench_stress sets the scene default) */
static bench_stepper_make run_make = bench_stepper_buckle;

void stress_set_atol(double atol_m) { run_atol_m = atol_m; }

void stress_set_method(const char *method, bench_stepper_make make)
{
    run_method = method;
    run_make = make;
}

/* One more run at atol into A: light (final beads only) or full. */
static int rerun(const bench_scene *sc, double atol, double cap_s, acc *A, int light, stress_outcome *o,
                 bk_err *err)
{
    bk_integ_opts opt;
    bk_integ_opts_default(&opt);
    opt.atol_m = atol;
    opt.rtol = 0.0;
    opt.wall_cap_s = cap_s;
    opt.h0_s = stiff_time_s(&sc->model);
    bench_result res;
    A->light = light;
    if (bench_run(sc, run_method, run_make, &opt, on_output, A, &res, err) < 0) return -1;
    o->wall_s += res.wall_s;
    if (res.status != BK_INTEG_OK) {
        snprintf(o->msg, sizeof o->msg, "atol %.3g m: %.480s", atol, res.msg);
        set_fail(o, res.status == BK_INTEG_NONFINITE ? STRESS_FINITE : STRESS_STEPS, INFINITY);
        return -1;
    }
    return 0;
}

static int final_beads(const bench_scene *sc, double atol, double cap_s, acc *A, stress_outcome *o, bk_err *err)
{
    return rerun(sc, atol, cap_s, A, 1, o, err);
}

static int full_run(const bench_scene *sc, double atol, double cap_s, acc *A, stress_outcome *o, bk_err *err)
{
    return rerun(sc, atol, cap_s, A, 0, o, err);
}

typedef struct energy_terms {
    double dV, diss, work, quad, scale;
} energy_terms;

static energy_terms energy_of(const acc *A, const bench_scene *sc)
{
    energy_terms e;
    const double W = trapz(A, A->Pl, A->Pr, 1), W2 = trapz(A, A->Pl, A->Pr, 2);
    const double Wload = sc->proto.kind == BK_PROTO_LOAD ? sc->proto.load_N * (A->disp - A->disp0) : 0.0;
    e.dV = A->V - A->V0;
    e.diss = A->Dv;
    e.work = W + Wload;
    /* Richardson: the trapezoid error is about a third of the fine-coarse difference */
    e.quad = (fabs(A->Dv - A->Dv2) + fabs(W - W2)) / 3.0;
    e.scale = fmax(fmax(fabs(e.dV), e.diss), fmax(fabs(e.work), fmax(A->V0, A->V)));
    return e;
}

/* The balance of the run at atol must hold to within its quadrature error
 * plus the integration error of its energy terms, measured as their change
 * in the run 16x tighter (tight: NULL when that run failed). */
static void finish_energy(const acc *A, const acc *tight, const bench_scene *sc, stress_outcome *o)
{
    const energy_terms e = energy_of(A, sc);
    o->dV_J = e.dV;
    o->diss_J = e.diss;
    o->work_J = e.work;
    o->energy_err_J = e.dV + e.diss - e.work;
    o->quad_err_J = e.quad;
    o->diss_power_J = trapz(A, A->Pd, A->Pd, 1);
    double unc = 0.0;
    if (tight) {
        const energy_terms t = energy_of(tight, sc);
        unc = fabs(e.dV - t.dV) + fabs(e.diss - t.diss) + fabs(e.work - t.work);
        o->energy_err_tight_J = t.dV + t.diss - t.work;
    }
    o->energy_unc_J = unc;
    const double limit = 3.0 * e.quad + 2.0 * unc + energy_rel_floor * e.scale;
    o->ratio[STRESS_ENERGY] = fabs(o->energy_err_J) / limit;
}

int stress_run(const stress_spec *sp, double cap_s, stress_outcome *o)
{
    memset(o, 0, sizeof *o);
    for (int i = 0; i < STRESS_N_CHECKS; i++) o->ratio[i] = NAN;
    const double atol = sp->atol_m > 0 ? sp->atol_m : run_atol_m;
    const size_t M = sp->N > 1000 ? 300 : 600;
    bench_scene sc;
    bk_err err = {0};
    if (build_scene(sp, &sc, M, &err) < 0) {
        o->refused = 1;
        snprintf(o->msg, sizeof o->msg, "%s", err.msg);
        return strstr(err.msg, "out of memory") ? -1 : 0;
    }
    acc A;
    if (acc_alloc(&A, sp, sc.n_out) < 0) { acc_free(&A); bench_scene_free(&sc); return -1; }
    bk_integ_opts opt;
    bk_integ_opts_default(&opt);
    opt.atol_m = atol;
    opt.rtol = 0.0;
    opt.wall_cap_s = cap_s;
    opt.h0_s = stiff_time_s(&sc.model);
    bench_result res;
    if (bench_run(&sc, run_method, run_make, &opt, on_output, &A, &res, &err) < 0) {
        o->refused = 1;
        snprintf(o->msg, sizeof o->msg, "%s", err.msg);
        acc_free(&A);
        bench_scene_free(&sc);
        return 0;
    }
    o->steps = res.stats.steps;
    o->wall_s = res.wall_s;
    o->ratio[STRESS_FINITE] = A.nonfinite || res.status == BK_INTEG_NONFINITE ? INFINITY : 0.0;
    o->ratio[STRESS_STEPS] = res.status == BK_INTEG_OK || res.status == BK_INTEG_NONFINITE ? 0.0 : INFINITY;
    if (res.status != BK_INTEG_OK) snprintf(o->msg, sizeof o->msg, "%s", res.msg);
    o->seg_min = A.seg_min;
    o->seg_max = A.seg_max;
    o->ratio[STRESS_SEGMENTS] = fmax(fabs(A.seg_min - 1.0), fabs(A.seg_max - 1.0)) / seg_strain_limit;
    if (!(A.seg_min > 0.0)) o->ratio[STRESS_SEGMENTS] = INFINITY;
    if (res.status == BK_INTEG_OK) {
        if (sp->kind == BK_PROTO_RELAX && sp->seed == 0 && sp->mode % 2 == 1) {
            o->asym_m = A.asym;
            o->ratio[STRESS_SYMMETRY] = A.asym / (100.0 * atol);
        }
        /* the error of the run at atol, estimated by one 16x tighter; halving
         * atol must move the result by less than that */
        const size_t nc = 2 * A.nb;
        double *r1 = malloc(2 * nc * sizeof *r1), *r2 = r1 ? r1 + nc : NULL;
        acc T;
        memset(&T, 0, sizeof T);
        int tight_ok = 0;
        if (r1 && acc_alloc(&T, sp, sc.n_out) == 0) {
            memcpy(r1, A.r_final, nc * sizeof *r1);
            if (final_beads(&sc, atol / 2, cap_s, &A, o, &err) == 0) {
                memcpy(r2, A.r_final, nc * sizeof *r2);
                if (full_run(&sc, atol / 16, cap_s, &T, o, &err) == 0) {
                    tight_ok = 1;
                    o->half_change_m = bench_max_dist_m(r1, r2, A.nb);
                    o->err_est_m = bench_max_dist_m(r1, T.r_final, A.nb);
                    /* |x(atol) - x(atol/2)| <= E(atol) + E(atol/2), and E(atol/2) should be
                     * E(atol)/2 at most; below 1e-12 m both are rounding of positions of order L */
                    o->ratio[STRESS_HALVING] = o->half_change_m / (1.5 * fmax(o->err_est_m, 1e-12));
                }
            }
        }
        finish_energy(&A, tight_ok ? &T : NULL, &sc, o);
        acc_free(&T);
        free(r1);
    }
    o->worst = 0;
    for (int i = 0; i < STRESS_N_CHECKS; i++) {
        if (!(o->ratio[i] <= o->ratio[o->worst]) && !isnan(o->ratio[i])) o->worst = i;
        if (o->ratio[i] > 1.0) o->failed = 1;
    }
    acc_free(&A);
    bench_scene_free(&sc);
    return 0;
}

/* ---- the matrix ---- */

static stress_spec base_spec(void)
{
    stress_spec s;
    memset(&s, 0, sizeof s);
    s.N = 150;
    s.kind = BK_PROTO_SPEED;
    s.v0_m_s = 0.05;
    s.comp_frac = 0.05;
    s.A0_m = 1e-3;
    s.mode = 1;
    s.E_Pa = 2.5e9;
    s.c_factor = 1.0;
    return s;
}

/* Rate scale EI/(c L^4) of the scene (1/s): the clamped modes relax at about
 * 500 times it, and under a load p = P L^2/EI they grow at up to p^2/4 times it. */
static double rate_scale(const stress_spec *s)
{
    const double I_m4 = paper_w_m * paper_th_m * paper_th_m * paper_th_m / 12.0;
    return s->E_Pa * I_m4 / (paper_drag_Pa_s * s->c_factor * pow(paper_L_m, 4));
}

static void finish_spec(stress_spec *s)
{
    if (s->kind == BK_PROTO_SPEED) {
        s->t_end_s = 1.5 * s->comp_frac * paper_L_m / fabs(s->v0_m_s);
    } else if (s->kind == BK_PROTO_RELAX) {
        s->t_end_s = 8.0 / (500.0 * rate_scale(s));
    } else {
        const double p = 4.0 * M_PI * M_PI * s->load_Pc;
        double g = s->load_Pc > 1.0 ? 0.25 * p * p * pow(1.0 - 1.0 / s->load_Pc, 2) : 500.0;
        s->t_end_s = fmin(6.0 / (g * rate_scale(s)), 60.0);
    }
}

static size_t push(stress_spec *specs, size_t n, size_t cap, stress_spec s, const char *fmt, double a, double b)
{
    if (n >= cap) return n;
    snprintf(s.name, sizeof s.name, fmt, a, b);
    finish_spec(&s);
    specs[n] = s;
    return n + 1;
}

size_t stress_matrix(stress_spec *sp, size_t cap)
{
    size_t n = 0;
    const double v_cm_s[] = {0.01, 0.03, 0.1, 0.3, 1, 3, 10, 30, 100}, comp[] = {0.01, 0.05, 0.2};
    for (size_t i = 0; i < 9; i++)
        for (size_t j = 0; j < 3; j++) {
            stress_spec s = base_spec();
            s.v0_m_s = 0.01 * v_cm_s[i];
            s.comp_frac = comp[j];
            n = push(sp, n, cap, s, "speed v0=%g cm/s comp=%g%%", v_cm_s[i], 100 * comp[j]);
        }
    const size_t Ns[] = {20, 30, 50, 100, 150, 300, 600, 1200, 2400, 4000};
    for (size_t i = 0; i < 10; i++)
        for (size_t j = 0; j < 2; j++) {
            stress_spec s = base_spec();
            s.N = Ns[i];
            s.v0_m_s = j ? 0.005 : 0.05;
            n = push(sp, n, cap, s, "N=%g v0=%g cm/s", (double)Ns[i], 100 * s.v0_m_s);
        }
    const double A0[] = {1e-6, 3e-6, 1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2};
    for (size_t i = 0; i < 8; i++)
        for (int mode = 1; mode <= 2; mode++)
            for (size_t j = 0; j < 2; j++) {
                stress_spec s = base_spec();
                s.A0_m = A0[i];
                s.mode = mode;
                s.v0_m_s = j ? 0.05 : 0.001;
                n = push(sp, n, cap, s, mode == 1 ? "A0=%g mm mode 1 v0=%g cm/s" : "A0=%g mm mode 2 v0=%g cm/s",
                         1e3 * A0[i], 100 * s.v0_m_s);
            }
    const double E_GPa[] = {0.1, 0.3, 1, 2.5, 10, 50, 200}, cf[] = {0.1, 1, 10};
    for (size_t i = 0; i < 7; i++)
        for (size_t j = 0; j < 3; j++) {
            stress_spec s = base_spec();
            s.E_Pa = 1e9 * E_GPa[i];
            s.c_factor = cf[j];
            n = push(sp, n, cap, s, "E=%g GPa c=%gx", E_GPa[i], cf[j]);
        }
    for (size_t i = 0; i < 5; i++)
        for (size_t j = 0; j < 2; j++) {
            stress_spec s = base_spec();
            s.clamp = BK_CLAMP_PAPER;
            s.v0_m_s = 0.01 * v_cm_s[2 * i];
            s.comp_frac = j ? 0.2 : 0.05;
            n = push(sp, n, cap, s, "paper clamp v0=%g cm/s comp=%g%%", v_cm_s[2 * i], 100 * s.comp_frac);
        }
    /* relaxations with both ends held: small symmetric bumps straighten (minutes for
     * soft, viscous filaments), large ones settle on the Euler shape */
    const double rA0[] = {1e-6, 1e-5, 3e-5, 1e-3, 1e-2, 3e-2};
    const double rE[] = {2.5e9, 0.3e9, 0.1e9}, rc[] = {1, 3, 10};
    for (size_t i = 0; i < 6; i++)
        for (size_t j = 0; j < 3; j++)
            for (int clamp = 0; clamp < 2; clamp++) {
                stress_spec s = base_spec();
                s.kind = BK_PROTO_RELAX;
                s.clamp = clamp;
                s.A0_m = rA0[i];
                s.mode = (i % 2) ? 3 : 1;
                s.E_Pa = rE[j];
                s.c_factor = rc[j];
                n = push(sp, n, cap, s, clamp ? "relax paper clamp A0=%g mm E=%g GPa" : "relax A0=%g mm E=%g GPa",
                         1e3 * rA0[i], 1e-9 * rE[j]);
            }
    for (unsigned long seed = 1; seed <= 30; seed++) {
        stress_spec s = base_spec();
        s.seed = seed;
        s.v0_m_s = seed % 2 ? 0.05 : 0.005;
        n = push(sp, n, cap, s, "random seed %g v0=%g cm/s", (double)seed, 100 * s.v0_m_s);
    }
    const double P[] = {0.5, 0.9, 1.1, 2, 5, 10, 30, 100, 300, 1000}, lA0[] = {1e-6, 1e-3};
    for (size_t i = 0; i < 10; i++)
        for (size_t j = 0; j < 2; j++) {
            stress_spec s = base_spec();
            s.kind = BK_PROTO_LOAD;
            s.load_Pc = P[i];
            s.A0_m = lA0[j];
            n = push(sp, n, cap, s, "load %g Pc A0=%g mm", P[i], 1e3 * lA0[j]);
        }
    /* corners: extremes combined */
    const double cv[] = {0.0001, 1.0};
    for (size_t i = 0; i < 2; i++)
        for (size_t j = 0; j < 2; j++) {
            stress_spec s = base_spec();
            s.N = i ? 4000 : 20;
            s.v0_m_s = cv[j];
            s.comp_frac = 0.2;
            n = push(sp, n, cap, s, "corner N=%g v0=%g cm/s comp=20%%", (double)s.N, 100 * cv[j]);
        }
    for (size_t i = 0; i < 2; i++)
        for (size_t j = 0; j < 2; j++)
            for (size_t k = 0; k < 2; k++) {
                stress_spec s = base_spec();
                s.E_Pa = i ? 200e9 : 0.1e9;
                s.v0_m_s = cv[j];
                s.c_factor = k ? 10 : 0.1;
                s.comp_frac = 0.2;
                n = push(sp, n, cap, s, k ? "corner E=%g GPa v0=%g cm/s c=10x" : "corner E=%g GPa v0=%g cm/s c=0.1x",
                         1e-9 * s.E_Pa, 100 * cv[j]);
            }
    /* scenes the physics core must refuse, with the message the user sees */
    stress_spec s = base_spec();
    s.N = 3;
    n = push(sp, n, cap, s, "invalid: N=%g", 3.0, 0.0);
    s = base_spec();
    s.comp_frac = 1.0;
    n = push(sp, n, cap, s, "invalid: compression %g%% of L", 100.0, 0.0);
    s = base_spec();
    s.v0_m_s = -0.05;
    n = push(sp, n, cap, s, "invalid: v0=%g cm/s", -5.0, 0.0);
    s = base_spec();
    s.N = 5;
    s.clamp = BK_CLAMP_PAPER;
    n = push(sp, n, cap, s, "invalid: paper clamp N=%g", 5.0, 0.0);
    return n;
}
