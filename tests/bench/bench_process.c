/* bench_process: what a process of buckle costs from exec to exit, the
 * number that matters for sweeps of thousands of short runs (GNU parallel,
 * Slurm): `buckle --version`, `buckle run paper-slow --no-frames` against
 * the same run's bk_run_execute in this process (the simulation and CSVs
 * alone), and `buckle run paper-slow` with its 2401 frames per GL back end.
 * Variants are interleaved, medians reported, so a load drift hits all;
 * the processes write BUCKLE_STAMPS (base/clock.h) so that the time above
 * the in-process run is split into start-up, scene, run and exit. */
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

/* One spawned process: its wall time (spawn to reaped), its CPU time (user
 * + sys, from wait4), its minor page faults, and the BUCKLE_STAMPS times
 * it wrote to its stderr (seconds after the spawn; -1 when absent). */
enum { ST_MAIN, ST_RUN, ST_RAN, N_ST };
static const char *const stamp_names[N_ST] = {"main", "run", "ran"};

typedef struct proc_sample {
    double wall_s, cpu_s, minflt, stamp_s[N_ST];
} proc_sample;

static double tv_s(struct timeval t) { return (double)t.tv_sec + 1e-6 * (double)t.tv_usec; }

/* Spawns argv with BUCKLE_STAMPS set and its stderr into stamps_path;
 * 0, or -1 when it fails or exits other than 0. */
static int time_process(char *const argv[], const char *stamps_path, proc_sample *ps)
{
    static char **env;
    if (!env) {
        size_t n = 0;
        while (environ[n]) n++;
        if (!(env = calloc(n + 2, sizeof *env))) return -1;
        memcpy(env, environ, n * sizeof *env);
        env[n] = "BUCKLE_STAMPS=1";
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, stamps_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    pid_t pid;
    struct rusage ru;
    int st = 0;
    double t0 = bk_clock_s();
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, env);
    if (rc == 0 && wait4(pid, &st, 0, &ru) < 0) rc = -1;
    double t1 = bk_clock_s();
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) return -1;
    ps->wall_s = t1 - t0;
    ps->cpu_s = tv_s(ru.ru_utime) + tv_s(ru.ru_stime);
    ps->minflt = (double)ru.ru_minflt;
    for (int k = 0; k < N_ST; k++) ps->stamp_s[k] = -1;
    FILE *f = fopen(stamps_path, "r");
    char line[200], name[32];
    double t;
    while (f && fgets(line, sizeof line, f))
        if (sscanf(line, "buckle-stamp %31s %lf", name, &t) == 2)
            for (int k = 0; k < N_ST; k++)
                if (!strcmp(name, stamp_names[k])) ps->stamp_s[k] = t - t0;
    if (f) fclose(f);
    return 0;
}

/* This thread's CPU time, s, and this process's minor faults so far. */
static double thread_cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double self_minflt(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_minflt;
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

/* The scene of `buckle run paper-slow --no-frames` as the command builds
 * it (preset, the flag's assignment, validation, the run's own check). */
static int scene_off(bk_scene *sc, bk_err *err)
{
    if (bk_scene_load(sc, "paper-slow", err) < 0 || bk_scene_set(sc, "frames.enabled=false", err) < 0 ||
        bk_scene_validate(sc, err) < 0 || bk_run_check(sc, err) < 0)
        return -1;
    return 0;
}

static double med_of(const double *v, int n)
{
    double w[64];
    if (n > 64) n = 64;
    memcpy(w, v, (size_t)n * sizeof *w);
    return median(w, n);
}

enum { SU_MAX_BINS = 4, SU_REPS = 21 };

/* Start-up: `buckle --version` and `buckle run paper-slow --no-frames` of
 * each binary as whole processes, and the same run in this process, all
 * interleaved; then where the whole process's time above the in-process
 * run goes, from the stamps the processes wrote (BUCKLE_STAMPS). */
int bench_startup_run(const char *const *bins, int nbins)
{
    enum { R = SU_REPS };
    if (nbins > SU_MAX_BINS) nbins = SU_MAX_BINS;
    static bk_scene sc;
    bk_err err;
    char dir[] = "/tmp/buckle-bench-proc-XXXXXX", out[300], stamps[340];
    if (!mkdtemp(dir)) return 1;
    snprintf(out, sizeof out, "%s/r", dir);
    snprintf(stamps, sizeof stamps, "%s/stamps", dir);
    static proc_sample ver[SU_MAX_BINS][R], off[SU_MAX_BINS][R];
    /* in-process: [0] the scene and the run, [1] the run alone (bk_run_execute) */
    double in_wall[2][R], in_cpu[2][R], in_flt[R];
    for (int k = 0; k < R; k++) {
        for (int b = 0; b < nbins; b++) {
            char *av_ver[] = {(char *)bins[b], "--version", NULL};
            char *av_off[] = {(char *)bins[b], "run", "paper-slow", "--no-frames", "--quiet", "-o", out, NULL};
            if (time_process(av_ver, stamps, &ver[b][k]) < 0 || time_process(av_off, stamps, &off[b][k]) < 0) {
                fprintf(stderr, "bench process: %s failed\n", bins[b]);
                rm_rf(dir);
                return 1;
            }
        }
        /* the same work in this process: the scene as the command builds it, then the run */
        bk_run_opts ro = {.out_dir = out, .quiet = 1};
        double f0 = self_minflt(), t0 = bk_clock_s(), c0 = thread_cpu_s();
        int rc = scene_off(&sc, &err);
        double t1 = bk_clock_s(), c1 = thread_cpu_s();
        if (rc == 0) rc = bk_run_execute(&sc, &ro, &err);
        double t2 = bk_clock_s(), c2 = thread_cpu_s();
        in_flt[k] = self_minflt() - f0;
        in_wall[0][k] = t2 - t0, in_cpu[0][k] = c2 - c0;
        in_wall[1][k] = t2 - t1, in_cpu[1][k] = c2 - c1;
        if (rc < 0) {
            fprintf(stderr, "bench process: in-process run: %s\n", err.msg);
            rm_rf(dir);
            return 1;
        }
    }
    double la[3] = {0};
    FILE *lf = fopen("/proc/loadavg", "r");
    if (!lf || fscanf(lf, "%lf %lf %lf", &la[0], &la[1], &la[2]) != 3) la[0] = -1;
    if (lf) fclose(lf);
    printf("\n## Whole process against in-process (median of %d, interleaved; load average %.2f %.2f %.2f)\n\n",
           R, la[0], la[1], la[2]);
    printf("Off-CPU is wall minus CPU: waiting for the disk (the run's 6 fsyncs, the same in both) and, on a loaded "
           "machine, for a core.\n\n");
    printf("| binary | what | wall (ms) | CPU user+sys (ms) | off-CPU (ms) | minor faults |\n|---|---|---|---|---|---|\n");
    double m_w[SU_MAX_BINS], m_c[SU_MAX_BINS];
    for (int b = 0; b < nbins; b++) {
        double w[R], c[R], f[R], o[R], oc[R], of[R], vo[R], oo[R];
        for (int k = 0; k < R; k++) {
            w[k] = ver[b][k].wall_s, c[k] = ver[b][k].cpu_s, f[k] = ver[b][k].minflt, vo[k] = w[k] - c[k];
            o[k] = off[b][k].wall_s, oc[k] = off[b][k].cpu_s, of[k] = off[b][k].minflt, oo[k] = o[k] - oc[k];
        }
        m_w[b] = med_of(o, R), m_c[b] = med_of(oc, R);
        printf("| %s | `buckle --version` | %.2f | %.2f | %.2f | %.0f |\n", bins[b], 1e3 * med_of(w, R),
               1e3 * med_of(c, R), 1e3 * med_of(vo, R), med_of(f, R));
        printf("| %s | `buckle run paper-slow --no-frames --quiet` | %.1f | %.1f | %.1f | %.0f |\n", bins[b],
               1e3 * m_w[b], 1e3 * m_c[b], 1e3 * med_of(oo, R), med_of(of, R));
    }
    double m_iw[2], m_ic[2];
    for (int i = 0; i < 2; i++) {
        double oo[R];
        for (int k = 0; k < R; k++) oo[k] = in_wall[i][k] - in_cpu[i][k];
        m_iw[i] = med_of(in_wall[i], R), m_ic[i] = med_of(in_cpu[i], R);
        char flt[32] = "-";
        if (i == 0) snprintf(flt, sizeof flt, "%.0f", med_of(in_flt, R));
        printf("| this process | %s | %.1f | %.1f | %.1f | %s |\n",
               i == 0 ? "the same work: scene (preset, --no-frames, validation, run check) and bk_run_execute"
                      : "the simulation alone: bk_run_execute (the scene built)",
               1e3 * m_iw[i], 1e3 * m_ic[i], 1e3 * med_of(oo, R), flt);
    }
    printf("\n| binary | whole process above the same work in-process: wall, CPU (ms) | above the simulation alone: "
           "wall, CPU (ms) |\n|---|---|---|\n");
    for (int b = 0; b < nbins; b++)
        printf("| %s | %+.1f, %+.1f | %+.1f, %+.1f |\n", bins[b], 1e3 * (m_w[b] - m_iw[0]), 1e3 * (m_c[b] - m_ic[0]),
               1e3 * (m_w[b] - m_iw[1]), 1e3 * (m_c[b] - m_ic[1]));
    /* where it goes: the stamps split each process's wall time */
    printf("\nWhere a frames-off process's wall time goes (BUCKLE_STAMPS; medians of each stage over the %d runs, so "
           "they need not add up to the median total):\n\n| stage |", R);
    for (int b = 0; b < nbins; b++) printf(" %s (ms) |", bins[b]);
    printf("\n|---|");
    for (int b = 0; b < nbins; b++) printf("---|");
    printf("\n");
    static const char *const stage[] = {
        "spawn to main: fork, exec, loading and relocation, constructors",
        "main to the run: options, preset, validation, run check",
        "bk_run_execute in the process",
        "  of which above the same call in-process (cold process: page faults, caches, lazy binding)",
        "the run's end to reaped: return, exit handlers, the kernel's teardown, wait",
    };
    for (int g = 0; g < 5; g++) {
        printf("| %s |", stage[g]);
        for (int b = 0; b < nbins; b++) {
            double v[R];
            int n = 0;
            for (int k = 0; k < R; k++) {
                const proc_sample *p = &off[b][k];
                if (p->stamp_s[ST_MAIN] < 0 || p->stamp_s[ST_RUN] < 0 || p->stamp_s[ST_RAN] < 0) continue;
                v[n++] = g == 0 ? p->stamp_s[ST_MAIN]
                         : g == 1 ? p->stamp_s[ST_RUN] - p->stamp_s[ST_MAIN]
                         : g == 2 ? p->stamp_s[ST_RAN] - p->stamp_s[ST_RUN]
                         : g == 3 ? p->stamp_s[ST_RAN] - p->stamp_s[ST_RUN] - in_wall[1][k]
                                  : p->wall_s - p->stamp_s[ST_RAN];
            }
            if (n) printf(" %+.2f |", 1e3 * med_of(v, n));
            else printf(" no stamps |");
        }
        printf("\n");
    }
    for (int b = 0; b < nbins; b++) {
        char *av_ver[] = {(char *)bins[b], "--version", NULL};
        char *av_off[] = {(char *)bins[b], "run", "paper-slow", "--no-frames", "--quiet", "-o", out, NULL};
        double cyc_v, rel_v, cyc_o, rel_o;
        if (loader_stats(av_ver, &cyc_v, &rel_v) == 0 && loader_stats(av_off, &cyc_o, &rel_o) == 0)
            printf("\n%s: the dynamic loader (LD_DEBUG=statistics) took %.2g cycles and %.0f relocations to start "
                   "`buckle --version`, %.2g cycles and %.0f relocations for the frames-off run.\n",
                   bins[b], cyc_v, rel_v, cyc_o, rel_o);
    }
    rm_rf(dir);
    return 0;
}

int bench_process_run(const char *bin)
{
    enum { RF = 3 };
    if (bench_startup_run(&bin, 1) != 0) return 1;
    char dir[] = "/tmp/buckle-bench-proc-XXXXXX", out[300];
    if (!mkdtemp(dir)) return 1;
    snprintf(out, sizeof out, "%s/r", dir);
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
            t_fr[b][k] = -1;
            proc_sample ps;
            if (ok[b] && time_process(run_on, "/dev/null", &ps) == 0) t_fr[b][k] = ps.wall_s;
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
