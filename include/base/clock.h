/* clock: the one monotonic wall clock (wall caps, progress, benchmarks). */
#ifndef BK_BASE_CLOCK_H
#define BK_BASE_CLOCK_H

/* Seconds since an arbitrary fixed point, monotonic, ns resolution. */
double bk_clock_s(void);

#endif
