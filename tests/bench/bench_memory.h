/* bench_memory: peak resident memory of whole buckle processes (make bench). */
#ifndef BK_BENCH_MEMORY_H
#define BK_BENCH_MEMORY_H

/* Peak RSS of paper-slow with 601, 2401 and 4801 frames and without, of
 * `track` over the shared camera frames (frames_dir, NULL: skipped), and of
 * an N = 4000 run. bin: the buckle binary. Non-zero if a process fails. */
int bench_memory_run(const char *bin, const char *frames_dir);

#endif
