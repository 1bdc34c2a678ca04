/* stress_check: one stress scene run and checked (finite state, no step
 * collapse or hang, energy balance, segment lengths, mirror symmetry,
 * tolerance convergence). Shared by `buckle-bench stress` and, through
 * #include, by tests/test_stress.c, so it needs nothing but the physics core.
 * SI units throughout. */
#ifndef STRESS_CHECK_H
#define STRESS_CHECK_H

#include <stddef.h>

#include "base/error.h"

typedef struct stress_spec {
    char name[96];
    size_t N;
    int kind;              /* bk_protocol_kind */
    int clamp;             /* bk_clamp_scheme */
    double v0_m_s;         /* speed: compression speed */
    double comp_frac;      /* speed: stop displacement / L */
    double load_Pc;        /* load: load in units of P_c = 4 pi^2 EI/L^2 */
    double A0_m;           /* amplitude of the initial mode */
    int mode;              /* 1-based clamped mode of the initial shape */
    unsigned long seed;    /* > 0: add a random perturbation of A0 over 10 modes */
    double E_Pa;
    double c_factor;       /* drag as a multiple of the paper's 9.1 N s/m^2 */
    double t_end_s;
    double atol_m;         /* integrator tolerance (0: the default 1e-7 m) */
} stress_spec;

/* The checks, in table order. Each gives a ratio measured/limit: pass when <= 1. */
enum {
    STRESS_FINITE = 0,     /* no NaN/Inf in the state or the force */
    STRESS_STEPS,          /* no step collapse, step budget or wall cap */
    STRESS_ENERGY,         /* |dV + dissipated - work| / (3 quadrature error + 2 change of the terms at atol/16 + 1e-4 scale) */
    STRESS_SEGMENTS,       /* |l/dl - 1| over all segments and outputs, against 0.5 */
    STRESS_SYMMETRY,       /* mirror asymmetry of a symmetric relaxing scene, against 100 atol */
    STRESS_HALVING,        /* change when atol halves, against 1.5 E with E = |x(atol) - x(atol/16)| */
    STRESS_N_CHECKS
};

extern const char *const stress_check_names[STRESS_N_CHECKS];

typedef struct stress_outcome {
    int refused;           /* the physics core refused the scene (message in msg) */
    int failed;            /* some check failed (worst in worst) */
    double ratio[STRESS_N_CHECKS]; /* NaN: not applicable */
    int worst;             /* index of the largest ratio */
    char msg[512];         /* refusal or integrator message */
    long steps;
    double wall_s;         /* all runs of the scene */
    /* measured values, for the table */
    double dV_J, diss_J, work_J, energy_err_J, quad_err_J;
    double diss_power_J;   /* the same dissipation from F^T D^-1 F at the outputs (noisier) */
    double energy_unc_J;   /* change of dV, dissipated and work in the run 16x tighter */
    double energy_err_tight_J; /* the balance of that tighter run */
    double seg_min, seg_max; /* extreme l/dl */
    double asym_m, half_change_m, err_est_m;
} stress_outcome;

/* P_c of the paper's filament with Young's modulus E_Pa (N). */
double stress_euler_load_N(double E_Pa);

/* Runs the scene (three times: atol, atol/2, atol/16) with rodas4 under a
 * wall cap of cap_s per run and fills out. Returns 0, or -1 on out of memory. */
int stress_run(const stress_spec *sp, double cap_s, stress_outcome *out);

/* Integrator of the runs (default rodas4 from buckle's table). */
#include "bench_run.h"
void stress_set_method(const char *method, bench_stepper_make make);
/* atol of the scenes that set none (default 1e-7 m; make stress sets 1e-11 m, the scene default) */
void stress_set_atol(double atol_m);

/* The matrix: fills up to cap specs, returns how many. */
size_t stress_matrix(stress_spec *specs, size_t cap);

#endif
