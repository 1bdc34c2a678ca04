/* bench_stress: `buckle-bench stress`, the numerical-stability stress matrix
 * (scenes from stress_check.h, table to stdout and out/bench/stress.csv). */
#ifndef BENCH_STRESS_H
#define BENCH_STRESS_H

int bench_stress_main(int argc, char **argv);

#endif
