/* bench_process: what a process of buckle costs from exec to exit, the
 * number that matters for sweeps of thousands of short runs (GNU parallel,
 * Slurm): `buckle --version`, `buckle run paper-slow --no-frames` against
 * the same run's bk_run_execute in this process (the simulation and CSVs
 * alone), and `buckle run paper-slow` with its 2401 frames per GL back end.
 * Variants are interleaved, medians reported, so a load drift hits all. */
#include "base/clock.h"
#include "bench_process.h"

#include <dirent.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "app/run.h"
#include "app/scene.h"

extern char **environ;

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int bench_spawn_wait(char *const argv[], struct rusage *ru)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    pid_t pid;
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) return -1;
    int st;
    struct rusage dummy;
    if (wait4(pid, &st, 0, ru ? ru : &dummy) < 0) return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Wall time of one process from spawn to exit (output to /dev/null), or -1. */
static double time_process(char *const argv[])
{
    double t0 = bk_clock_s();
    int st = bench_spawn_wait(argv, NULL);
    double t = bk_clock_s() - t0;
    return st == 0 ? t : -1;
}

/* The dynamic loader's own account of a process's start (LD_DEBUG=statistics
 * into a file): its startup time in cycles and its relocations; 0 when the
 * loader printed none. Where the time above the simulation goes. */
static int loader_stats(char *const argv[], double *cycles, double *relocs)
{
    char path[] = "/tmp/buckle-bench-ld-XXXXXX";
    int fd = mkstemp(path);
    if (fd < 0) return -1;
    close(fd);
    size_t n = 0;
    while (environ[n]) n++;
    char **env = calloc(n + 3, sizeof *env), dbg[] = "LD_DEBUG=statistics", out[80];
    if (!env) return -1;
    snprintf(out, sizeof out, "LD_DEBUG_OUTPUT=%s", path);
    memcpy(env, environ, n * sizeof *env);
    env[n] = dbg;
    env[n + 1] = out;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    pid_t pid;
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, env), st;
    posix_spawn_file_actions_destroy(&fa);
    free(env);
    if (rc == 0) waitpid(pid, &st, 0);
    *cycles = *relocs = 0;
    /* the loader appends .PID to the file name */
    char name[120];
    snprintf(name, sizeof name, "%s.%d", path, (int)pid);
    FILE *f = fopen(name, "r");
    char line[256];
    while (f && fgets(line, sizeof line, f)) {
        const char *c = strstr(line, "total startup time in dynamic loader:");
        const char *r = strstr(line, " number of relocations:");
        if (c) *cycles = atof(c + strlen("total startup time in dynamic loader:"));
        if (r && !strstr(line, "final") && *relocs == 0) *relocs = atof(r + strlen(" number of relocations:"));
    }
    if (f) fclose(f);
    remove(name);
    remove(path);
    return rc == 0 ? 0 : -1;
}

static size_t count_png(const char *dir)
{
    DIR *d = opendir(dir);
    size_t n = 0;
    for (struct dirent *e; d && (e = readdir(d)) != NULL;)
        n += strstr(e->d_name, ".png") != NULL && !strstr(e->d_name, ".tmp");
    if (d) closedir(d);
    return n;
}

static void rm_rf(const char *dir)
{
    char cmd[400];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) fprintf(stderr, "bench process: cannot remove %s\n", dir);
}

int bench_process_run(const char *bin)
{
    enum { R = 15, RF = 3 };
    static bk_scene off;
    bk_err err;
    if (bk_scene_load(&off, "paper-slow", &err) < 0 || bk_scene_validate(&off, &err) < 0) {
        fprintf(stderr, "bench process: %s\n", err.msg);
        return 1;
    }
    off.frames = 0;
    char dir[] = "/tmp/buckle-bench-proc-XXXXXX", out[300];
    if (!mkdtemp(dir)) return 1;
    snprintf(out, sizeof out, "%s/r", dir);
    char *ver[] = {(char *)bin, "--version", NULL};
    char *run_off[] = {(char *)bin, "run", "paper-slow", "--no-frames", "--quiet", "-o", out, NULL};
    double t_ver[R], t_off[R], t_in[R];
    for (int k = 0; k < R; k++) {
        t_ver[k] = time_process(ver);
        t_off[k] = time_process(run_off);
        bk_run_opts ro = {.out_dir = out, .quiet = 1};
        double t0 = bk_clock_s();
        int rc = bk_run_execute(&off, &ro, &err);
        t_in[k] = rc < 0 ? -1 : bk_clock_s() - t0;
        if (t_ver[k] < 0 || t_off[k] < 0 || t_in[k] < 0) {
            fprintf(stderr, "bench process: %s failed\n", t_in[k] < 0 ? err.msg : bin);
            rm_rf(dir);
            return 1;
        }
    }
    double m_ver = median(t_ver, R), m_off = median(t_off, R), m_in = median(t_in, R);
    printf("\n## Whole process (%s, median of %d, interleaved)\n\n", bin, R);
    printf("| what | wall median (ms) | above the in-process run (ms) |\n|---|---|---|\n");
    printf("| `buckle --version` | %.1f | - |\n", 1e3 * m_ver);
    printf("| `buckle run paper-slow --no-frames` | %.1f | %+.1f |\n", 1e3 * m_off, 1e3 * (m_off - m_in));
    printf("| the same run in-process (bk_run_execute) | %.1f | 0 |\n", 1e3 * m_in);
    double cyc_v, rel_v, cyc_o, rel_o;
    if (loader_stats(ver, &cyc_v, &rel_v) == 0 && loader_stats(run_off, &cyc_o, &rel_o) == 0)
        printf("\nThe dynamic loader (LD_DEBUG=statistics): %.2g cycles and %.0f relocations to start `buckle --version`, "
               "%.2g cycles and %.0f relocations for the frames-off run.\n", cyc_v, rel_v, cyc_o, rel_o);

    /* frames per back end: the whole process, every frame a PNG */
    static const char *const backends[] = {"osmesa", "egl"};
    enum { NB = sizeof backends / sizeof backends[0] };
    double t_fr[NB][RF];
    size_t nframes[NB] = {0};
    int ok[NB] = {1, 1};
    for (int k = 0; k < RF; k++)
        for (int b = 0; b < NB; b++) {
            char set[64], fdir[340];
            snprintf(set, sizeof set, "render.backend=%s", backends[b]);
            char *run_on[] = {(char *)bin, "run", "paper-slow", "--quiet", "--set", set, "-o", out, NULL};
            t_fr[b][k] = ok[b] ? time_process(run_on) : -1;
            snprintf(fdir, sizeof fdir, "%s/frames", out);
            if (t_fr[b][k] < 0) ok[b] = 0;
            else nframes[b] = count_png(fdir);
            rm_rf(out);
        }
    printf("\n| `buckle run paper-slow` (whole process) | frames | wall median (s) | frames/s |\n|---|---|---|---|\n");
    for (int b = 0; b < NB; b++) {
        if (!ok[b]) { printf("| render.backend=%s | - | failed (no such back end here?) | - |\n", backends[b]); continue; }
        double m = median(t_fr[b], RF);
        printf("| render.backend=%s | %zu | %.2f | %.0f |\n", backends[b], nframes[b], m, (double)nframes[b] / m);
    }
    rm_rf(dir);
    return 0;
}
