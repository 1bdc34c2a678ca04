/* bench_instructions: the instructions each thread of a frames run
 * executes, counted by valgrind's callgrind (make bench). */
#ifndef BK_BENCH_INSTRUCTIONS_H
#define BK_BENCH_INSTRUCTIONS_H

/* `buckle run SCENE` of the binary bins[k] (up to 4, a baseline beside a
 * change), with and without the live force trace, under callgrind (the
 * runs two at a time): instructions a frame per thread (render, encoders,
 * the rest), and the trace's share. 0, or 1 when a run failed; valgrind
 * missing is said and skipped (0). */
int bench_instructions_run(const char *const *bins, int nbins, const char *scene);

#endif
