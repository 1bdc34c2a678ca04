/* integrate: time stepping of the stiff overdamped system
 *
 *     D dq/dt = F(t, q),   F = -dV/dq + F_ext,   dF/dq = -H,
 *
 * with D diagonal (drag, N s/m) and H symmetric and banded (the Hessian of
 * the potential in the state coordinates). Integrators are chosen by name
 * from a table of function pointers (one file each): the project's own
 * variable-order BDF "bdf" (default, integrate_bdf.c), its Rosenbrock method
 * "rodas4" and GSL's odeiv2 steppers "gsl-msbdf",
 * "gsl-rk8pd", "gsl-rkf45", "gsl-bsimp", "gsl-rk4imp" as references. */
#ifndef BK_PHYSICS_INTEGRATE_H
#define BK_PHYSICS_INTEGRATE_H

#include <signal.h>
#include <stddef.h>

#include "base/error.h"
#include "base/option.h"

typedef struct bk_ode {
    size_t dim;            /* number of state coordinates */
    size_t half_bw;        /* half-bandwidth of H in the state ordering */
    const double *mass;    /* D, dim entries, N s/m */
    /* F(t,q) in N; returns 0, or -1 if q is invalid (non-finite force) */
    int (*force)(void *ctx, double t, const double *q, double *F);
    /* H(t,q) in GSL symmetric band layout (band[i*(half_bw+1)+j] = H(i+j,i)),
     * N/m, and dF/dt at fixed q, N/s (dFdt may be NULL: then skip it) */
    int (*hessian)(void *ctx, double t, const double *q, double *H_band, double *dFdt);
    void *ctx;
} bk_ode;

typedef enum {
    BK_INTEG_OK = 0,
    BK_INTEG_INTERRUPTED,    /* the interrupt flag was raised between steps */
    BK_INTEG_STEP_COLLAPSE,  /* the step fell below h_min */
    BK_INTEG_MAX_STEPS,      /* step budget exhausted */
    BK_INTEG_NONFINITE,      /* NaN or Inf in the state or the force */
    BK_INTEG_TIME_CAP,       /* wall-clock cap reached */
    BK_INTEG_FAILED          /* any other failure; see the message */
} bk_integ_status;

typedef struct bk_integ_stats {
    long steps;          /* accepted steps */
    long rejected;       /* rejected steps (error test or failed factorization) */
    long force_evals;    /* evaluations of F */
    long jac_evals;      /* evaluations of H (and dF/dt) */
    long factorizations; /* matrix factorizations */
    long solves;         /* linear solves with a factorization */
    long indefinite;     /* factorizations that found (D + h g H) not positive definite */
    double h_last_s;     /* last step size */
    double h_min_s;      /* smallest accepted step */
} bk_integ_stats;

typedef struct bk_integ_opts {
#define BK_OPTION_MEMBERS
#include "physics/integrate_options.def"
    double hmax_s;       /* largest step, s (0 = unbounded) */
    double hmin_s;       /* collapse threshold, s */
    volatile sig_atomic_t *interrupt; /* checked between steps; may be NULL */
} bk_integ_opts;

/* The [integrator] options a scene sets: method, atol, rtol, h0, max_steps,
 * wall_cap. The table holds the only default of each. */
extern const bk_option bk_integ_option_table[];
extern const size_t bk_integ_option_count;

/* Every field from the table's defaults (hmax none, hmin 1e-14 s, no
 * interrupt flag). */
void bk_integ_opts_default(bk_integ_opts *o);

typedef struct bk_integrator bk_integrator;

/* The names the table knows, NULL-terminated. */
const char *const *bk_integrator_names(void);

bk_integrator *bk_integrator_alloc(const char *name, const bk_ode *ode, const bk_integ_opts *opts,
                                   bk_err *err);
void bk_integrator_free(bk_integrator *it);

/* Starts (or restarts after a breakpoint) at t0 with state q0. */
int bk_integrator_reset(bk_integrator *it, double t0, const double *q0);

/* Advances until the solution is known at t_out and writes q(t_out).
 * Steps never end beyond t_limit (a breakpoint where F is not smooth);
 * between steps, q is interpolated (dense output), so output times never
 * shorten steps. t_out <= t_limit. */
bk_integ_status bk_integrator_advance(bk_integrator *it, double t_out, double t_limit, double *q_out,
                                      bk_err *err);

const bk_integ_stats *bk_integrator_stats(const bk_integrator *it);
const char *bk_integrator_name(const bk_integrator *it);
const char *bk_integ_status_str(bk_integ_status s);

/* ---- the methods: one file each, behind this table of function pointers.
 * A method takes single accepted steps; bk_integrator_advance owns the loop
 * and its guards (interrupt, step budget, wall-clock cap, step collapse), so
 * a new method writes none of them. Registering one is a row in the
 * registry of integrate.c (its user-visible name and doc). */
/* What every method's state starts with, so that bk_integrator_advance
 * reads the time reached and the counts without asking the method. */
typedef struct bk_integ_head {
    double t;              /* s: the time reached */
    bk_integ_stats stats;
    bk_ode ode;            /* the system and the options, copied at alloc */
    bk_integ_opts opts;
    size_t n, p1;          /* dimension; half-bandwidth + 1 */
} bk_integ_head;

/* A zeroed state of `size` bytes whose head is filled from ode and opts:
 * the start of every method's alloc. NULL (and err) when out of memory. */
void *bk_integ_state_alloc(size_t size, const bk_ode *ode, const bk_integ_opts *opts, bk_err *err);

/* The step a method tries next: h_want cut to opts.hmax_s, and stretched or
 * cut to land exactly on t_limit when that is within 1 % beyond it (*last
 * says it lands there). BK_INTEG_STEP_COLLAPSE (err set) below opts.hmin_s. */
bk_integ_status bk_integ_step_clip(const bk_integ_head *s, double h_want, double t_limit, double *h,
                                   int *last, bk_err *err);

/* A method's state is a struct whose first member is a bk_integ_head. */
typedef struct bk_integrator_type {
    /* name: the registry row's, for methods that serve several names */
    void *(*alloc)(const bk_ode *ode, const bk_integ_opts *opts, const char *name, bk_err *err);
    void (*free)(void *state);
    int (*reset)(void *state, double t0, const double *q0);
    /* one accepted step, never beyond t_limit (methods without dense
     * output also stop at t_out) */
    bk_integ_status (*step)(void *state, double t_out, double t_limit, bk_err *err);
    /* q at t in [previous step, head.t] (dense output) */
    void (*interpolate)(const void *state, double t, double *q_out);
} bk_integrator_type;

/* The doc line of a registered name, or NULL. */
const char *bk_integrator_doc(const char *name);

extern const bk_integrator_type bk_integrator_rodas4;
extern const bk_integrator_type bk_integrator_gsl;
extern const bk_integrator_type bk_integrator_bdf;

#endif
