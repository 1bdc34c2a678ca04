/* clock: the one monotonic wall clock (wall caps, progress, benchmarks),
 * and the stamps that say where a whole process's time goes. */
#ifndef BK_BASE_CLOCK_H
#define BK_BASE_CLOCK_H

/* Seconds since an arbitrary fixed point, monotonic, ns resolution. */
double bk_clock_s(void);

/* With BUCKLE_STAMPS set in the environment, writes the line
 * "buckle-stamp WHAT SECONDS" (bk_clock_s: CLOCK_MONOTONIC, the same clock
 * in every process) to stderr; nothing otherwise. buckle-bench process sets
 * it to split a process's wall time into start-up, scene, run and exit.
 * Not thread-safe on the first call: call it first from main. */
void bk_clock_stamp(const char *what);

#endif
