/* bench_memory: what a buckle process holds at its peak, from the kernel's
 * own count (wait4's ru_maxrss of the child). Memory must not grow with the
 * number of frames: frames stream through a fixed pool of buffers, so
 * paper-slow at 601, 2401 and 4801 frames should peak within a few MB of
 * each other, and the ratio to the 601-frame run is printed to show it.
 * Peaks barely vary run to run (the same allocations happen), so one run of
 * each is enough; the frames-off run is the baseline of the renderer's cost. */
#include "bench_memory.h"
#include "bench_process.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>

/* Peak RSS in MB of one process (output to /dev/null), or -1 if it fails. */
static double peak_process_mb(char *const argv[])
{
    struct rusage ru;
    if (bench_spawn_wait(argv, &ru) != 0) return -1;
    return (double)ru.ru_maxrss / 1024.0; /* Linux: kB */
}

int bench_memory_run(const char *bin, const char *frames_dir)
{
    char dir[] = "/tmp/bk_bench_mem_XXXXXX";
    if (!mkdtemp(dir)) {
        perror("bench memory: mkdtemp");
        return 1;
    }
    char out[64];
    snprintf(out, sizeof out, "%s/run", dir);
    char *b = (char *)bin;
    typedef struct { const char *what; char *argv[12]; } mem_case;
    mem_case cases[] = {
        {"paper-slow, frames off", {b, "run", "paper-slow", "--no-frames", "-o", out, NULL}},
        {"paper-slow, 601 frames (slowmo 0.25)",
         {b, "run", "paper-slow", "--set", "frames.slowmo=0.25", "-o", out, NULL}},
        {"paper-slow, 2401 frames", {b, "run", "paper-slow", "-o", out, NULL}},
        {"paper-slow, 4801 frames (slowmo 2)",
         {b, "run", "paper-slow", "--set", "frames.slowmo=2", "-o", out, NULL}},
        {"paper-slow, N = 4000, frames off",
         {b, "run", "paper-slow", "--no-frames", "--set", "filament.N=4000", "-o", out, NULL}},
        {"track, the shared camera frames", {b, "track", "--camera", (char *)frames_dir, "-o", out, NULL}},
    };
    size_t n = sizeof cases / sizeof cases[0];
    struct stat st;
    int have_frames = frames_dir && stat(frames_dir, &st) == 0 && S_ISDIR(st.st_mode);
    printf("\n## Peak resident memory (%s, one run each; wait4 ru_maxrss)\n\n", bin);
    printf("| process | peak RSS (MB) | / 601-frame run |\n|---|---|---|\n");
    double base = 0;
    int failed = 0;
    for (size_t i = 0; i < n; i++) {
        if (i == n - 1 && !have_frames) {
            printf("| %s | not run: no folder %s | |\n", cases[i].what, frames_dir ? frames_dir : "");
            continue;
        }
        double mb = peak_process_mb(cases[i].argv);
        if (mb < 0) {
            printf("| %s | failed | |\n", cases[i].what);
            failed = 1;
            continue;
        }
        if (i == 1) base = mb;
        if (i >= 1 && i <= 3 && base > 0)
            printf("| %s | %.1f | %.3f |\n", cases[i].what, mb, mb / base);
        else
            printf("| %s | %.1f | |\n", cases[i].what, mb);
        fflush(stdout);
    }
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) fprintf(stderr, "bench memory: cannot remove %s\n", dir);
    return failed;
}
