/* bench_process: whole-process times of the buckle binary (make bench). */
#ifndef BK_BENCH_PROCESS_H
#define BK_BENCH_PROCESS_H

/* `buckle --version` and a frames-off paper-slow run as whole processes,
 * beside the same run in-process; and whole-process frames/s of
 * `buckle run paper-slow` per GL back end. bin: the buckle binary. */
int bench_process_run(const char *bin);

/* The start-up part alone, for up to 4 binaries interleaved (a baseline
 * beside a change, in the same call): wall, CPU and page faults of
 * `--version` and of the frames-off run, the same run in-process, and the
 * stages of the process's wall time from its BUCKLE_STAMPS; reps rounds
 * (3 to 101), medians. */
int bench_startup_run(const char *const *bins, int nbins, int reps);

struct rusage;
/* Spawns argv (output to /dev/null) and waits: its exit status, or -1 when
 * it cannot start or does not exit; its resource use in *ru when not NULL. */
int bench_spawn_wait(char *const argv[], struct rusage *ru);

#endif
