/* bench_cvode: SUNDIALS CVODE (BDF, band Newton with the analytic banded
 * Jacobian) as a bench stepper; benchmark-only, see bench_cvode.c. */
#ifndef BENCH_CVODE_H
#define BENCH_CVODE_H

#include "bench_run.h"

/* "cvode-default" and "cvode-best"; any other name goes to buckle's table. */
int bench_stepper_cvode(const char *method, const bk_ode *ode, const bk_integ_opts *o, bench_stepper *s,
                        bk_err *err);

/* SUNDIALS version string of the linked library. */
const char *bench_cvode_version(void);

#endif
