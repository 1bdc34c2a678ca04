/* bench_cvode: the SUNDIALS CVODE peer of the benchmark (a bk_ode -> CVODE
 * adapter behind the bench_stepper interface). BDF with Newton iterations,
 * SUNBandMatrix + SUNLinSol_Band, and the analytic banded Jacobian
 * J = -D^-1 H of f = D^-1 F. Benchmark-only: the program never links CVODE.
 *
 * Methods: "cvode-default" (CVODE's own Jacobian and setup frequencies) and
 * "cvode-best" (a Jacobian and a factorization every step, which is cheaper
 * here because the stiff stretching modes make stale Jacobians cost Newton
 * failures and step cuts). Tolerances: the same atol on every coordinate and
 * rtol as in bk_integ_opts, as buckle's integrators weigh them. */
#include "bench_cvode.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cvode/cvode.h>
#include <sundials/sundials_version.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunmatrix/sunmatrix_band.h>

typedef struct cv_wrap {
    const bk_ode *ode;
    bk_integ_opts opts;
    SUNContext sun;
    void *mem;
    N_Vector y, y_stop;
    SUNMatrix A;
    SUNLinearSolver LS;
    double *F, *band, *inv_mass;
    double t, t_stop;        /* current output time; the stop time set (inf if none) */
    int at_stop;             /* the last call returned at the stop time */
    int best;
    bk_integ_stats stats, base; /* base: the counters before the last CVodeReInit */
    char msg[400];
} cv_wrap;

static int cv_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void *ud)
{
    cv_wrap *w = ud;
    const size_t n = w->ode->dim;
    double *f = N_VGetArrayPointer(ydot);
    w->stats.force_evals++;
    if (w->ode->force(w->ode->ctx, t, N_VGetArrayPointer(y), f) < 0) return 1; /* recoverable: CVODE cuts h */
    for (size_t i = 0; i < n; i++) f[i] *= w->inv_mass[i];
    return 0;
}

/* J(i,j) = -H(i,j)/D_i on the band |i-j| <= half_bw; H is stored as its lower band. */
static int cv_jac(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void *ud, N_Vector t1, N_Vector t2,
                  N_Vector t3)
{
    (void)fy; (void)t1; (void)t2; (void)t3;
    cv_wrap *w = ud;
    const size_t n = w->ode->dim, p = w->ode->half_bw, p1 = p + 1;
    w->stats.jac_evals++;
    if (w->ode->hessian(w->ode->ctx, t, N_VGetArrayPointer(y), w->band, NULL) < 0) return 1;
    for (size_t j = 0; j < n; j++) {
        double *col = SUNBandMatrix_Column(J, (sunindextype)j);
        size_t i0 = j > p ? j - p : 0, i1 = j + p < n ? j + p : n - 1;
        for (size_t i = i0; i <= i1; i++) {
            double h = i >= j ? w->band[j * p1 + (i - j)] : w->band[i * p1 + (j - i)];
            col[(long)i - (long)j] = -h * w->inv_mass[i];
        }
    }
    return 0;
}

static void cv_errh(int code, const char *module, const char *fn, char *msg, void *ud)
{
    cv_wrap *w = ud;
    snprintf(w->msg, sizeof w->msg, "%s %s (%d): %s", module, fn, code, msg);
}

static void cv_free(void *s)
{
    cv_wrap *w = s;
    if (!w) return;
    CVodeFree(&w->mem);
    if (w->LS) SUNLinSolFree(w->LS);
    if (w->A) SUNMatDestroy(w->A);
    if (w->y) N_VDestroy(w->y);
    if (w->y_stop) N_VDestroy(w->y_stop);
    if (w->sun) SUNContext_Free(&w->sun);
    free(w->F); free(w->band); free(w->inv_mass);
    free(w);
}

static int cv_setup(cv_wrap *w, bk_err *err)
{
    const sunindextype n = (sunindextype)w->ode->dim, p = (sunindextype)w->ode->half_bw;
    if (CVodeSStolerances(w->mem, w->opts.rtol, w->opts.atol_m) != CV_SUCCESS ||
        CVodeSetUserData(w->mem, w) != CV_SUCCESS ||
        CVodeSetErrHandlerFn(w->mem, cv_errh, w) != CV_SUCCESS ||
        CVodeSetMaxNumSteps(w->mem, w->opts.max_steps) != CV_SUCCESS ||
        CVodeSetInitStep(w->mem, w->opts.h0_s) != CV_SUCCESS)
        return bk_err_set(err, "CVODE setup failed: %s", w->msg);
    if (w->opts.hmax_s > 0 && CVodeSetMaxStep(w->mem, w->opts.hmax_s) != CV_SUCCESS)
        return bk_err_set(err, "CVODE max step: %s", w->msg);
    w->A = SUNBandMatrix(n, p, p, w->sun);
    w->LS = w->A ? SUNLinSol_Band(w->y, w->A, w->sun) : NULL;
    if (!w->LS || CVodeSetLinearSolver(w->mem, w->LS, w->A) != CV_SUCCESS || CVodeSetJacFn(w->mem, cv_jac) != CV_SUCCESS)
        return bk_err_set(err, "CVODE band linear solver: %s", w->msg);
    if (w->best && (CVodeSetJacEvalFrequency(w->mem, 1) != CV_SUCCESS || CVodeSetLSetupFrequency(w->mem, 1) != CV_SUCCESS))
        return bk_err_set(err, "CVODE frequencies: %s", w->msg);
    return 0;
}

static void *cv_alloc(const bk_ode *ode, const bk_integ_opts *opts, const char *name, bk_err *err)
{
    cv_wrap *w = calloc(1, sizeof *w);
    if (!w) { bk_err_set(err, "out of memory"); return NULL; }
    w->ode = ode;
    w->opts = *opts;
    w->best = strcmp(name, "cvode-best") == 0;
    const size_t n = ode->dim;
    w->F = calloc(n, sizeof *w->F);
    w->band = calloc(n * (ode->half_bw + 1), sizeof *w->band);
    w->inv_mass = calloc(n, sizeof *w->inv_mass);
    if (!w->F || !w->band || !w->inv_mass || SUNContext_Create(NULL, &w->sun) != 0) {
        cv_free(w);
        bk_err_set(err, "out of memory");
        return NULL;
    }
    for (size_t i = 0; i < n; i++) w->inv_mass[i] = 1.0 / ode->mass[i];
    w->y = N_VNew_Serial((sunindextype)n, w->sun);
    w->y_stop = N_VNew_Serial((sunindextype)n, w->sun);
    w->mem = CVodeCreate(CV_BDF, w->sun);
    if (!w->y || !w->y_stop || !w->mem) { cv_free(w); bk_err_set(err, "CVODE: out of memory"); return NULL; }
    N_VConst(0.0, w->y);
    if (CVodeInit(w->mem, cv_rhs, 0.0, w->y) != CV_SUCCESS || cv_setup(w, err) < 0) {
        if (!err || !err->msg[0]) bk_err_set(err, "CVODE init failed: %s", w->msg);
        cv_free(w);
        return NULL;
    }
    return w;
}

/* Adds CVODE's counters since the last (re)init to base into stats. */
static void cv_collect(cv_wrap *w)
{
    long nst = 0, nje = 0, nsetups = 0, netf = 0, nncf = 0;
    CVodeGetNumSteps(w->mem, &nst);
    CVodeGetNumJacEvals(w->mem, &nje);
    CVodeGetNumLinSolvSetups(w->mem, &nsetups);
    CVodeGetNumErrTestFails(w->mem, &netf);
    CVodeGetNumNonlinSolvConvFails(w->mem, &nncf);
    w->stats.steps = w->base.steps + nst;
    w->stats.factorizations = w->base.factorizations + nsetups;
    w->stats.rejected = w->base.rejected + netf + nncf;
    double h = 0;
    CVodeGetLastStep(w->mem, &h);
    w->stats.h_last_s = h;
}

static int cv_restart(cv_wrap *w, double t0, N_Vector y0)
{
    cv_collect(w);
    w->base = w->stats;
    w->at_stop = 0;
    w->t_stop = INFINITY;
    w->t = t0;
    /* a restart forgets the BDF history: needed at the piston stop, where f is
     * only continuous (buckle's one-step methods need nothing) */
    if (CVodeReInit(w->mem, t0, y0) != CV_SUCCESS) return -1;
    /* CVODE 6.4 keeps an old stop time across CVodeReInit and has no
     * CVodeClearStopTime: move it out of reach */
    return CVodeSetStopTime(w->mem, 1e300) == CV_SUCCESS ? 0 : -1;
}

static int cv_reset(void *s, double t0, const double *q0)
{
    cv_wrap *w = s;
    memcpy(N_VGetArrayPointer(w->y), q0, w->ode->dim * sizeof *q0);
    if (w->ode->force(w->ode->ctx, t0, q0, w->F) < 0) return -1;
    return cv_restart(w, t0, w->y);
}

static bk_integ_status cv_advance(void *s, double t_out, double t_limit, double *q_out, bk_err *err)
{
    cv_wrap *w = s;
    if (t_out > t_limit) t_out = t_limit;
    if (w->at_stop && t_out > w->t_stop && cv_restart(w, w->t_stop, w->y_stop) < 0)
        return bk_err_set(err, "CVODE restart failed: %s", w->msg), BK_INTEG_FAILED;
    if (t_limit < 1e299 && t_limit != w->t_stop) {
        w->t_stop = t_limit;
        CVodeSetStopTime(w->mem, t_limit);
    }
    double t_got = w->t;
    int flag = CV_SUCCESS;
    if (t_out > w->t) flag = CVode(w->mem, t_out, w->y, &t_got, CV_NORMAL);
    cv_collect(w);
    if (flag == CV_TSTOP_RETURN || (flag >= 0 && isfinite(w->t_stop) && t_got >= w->t_stop)) {
        w->at_stop = 1;
        N_VScale(1.0, w->y, w->y_stop);
    } else if (flag < 0) {
        bk_err_set(err, "CVODE failed at t = %.9g s: %s", t_got, w->msg);
        return flag == CV_TOO_MUCH_WORK ? BK_INTEG_MAX_STEPS
             : flag == CV_RHSFUNC_FAIL || flag == CV_REPTD_RHSFUNC_ERR ? BK_INTEG_NONFINITE
             : BK_INTEG_FAILED;
    }
    w->t = t_got;
    memcpy(q_out, N_VGetArrayPointer(w->y), w->ode->dim * sizeof *q_out);
    return BK_INTEG_OK;
}

static const bk_integ_stats *cv_stats(const void *s) { return &((const cv_wrap *)s)->stats; }

int bench_stepper_cvode(const char *method, const bk_ode *ode, const bk_integ_opts *o, bench_stepper *s,
                        bk_err *err)
{
    if (strcmp(method, "cvode-default") != 0 && strcmp(method, "cvode-best") != 0)
        return bench_stepper_buckle(method, ode, o, s, err);
    void *w = cv_alloc(ode, o, method, err);
    if (!w) return -1;
    *s = (bench_stepper){w, cv_reset, cv_advance, cv_stats, cv_free};
    return 0;
}

const char *bench_cvode_version(void)
{
#ifndef BENCH_CVODE_BUILD
#define BENCH_CVODE_BUILD "unknown build"
#endif
    static char v[160];
    char num[32];
    if (SUNDIALSGetVersion(num, (int)sizeof num) != 0) snprintf(num, sizeof num, "?");
    snprintf(v, sizeof v, "%s, %s", num, BENCH_CVODE_BUILD);
    return v;
}
