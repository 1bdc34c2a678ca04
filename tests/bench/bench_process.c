/* bench_process: what a process of buckle costs from exec to exit, the
 * number that matters for sweeps of thousands of short runs (GNU parallel,
 * Slurm): `buckle --version` and `buckle run paper-slow --no-frames` (also
 * its first millisecond, where the fixed costs stand above the load's
 * noise) against the same work in this process (the scene as the command
 * builds it, then bk_run_execute), in wall, CPU and off-CPU time and page
 * faults; and `buckle run paper-slow` with its 2401 frames per GL back end.
 * Variants are interleaved in rotating order and medians reported, so a
 * load drift hits all; the processes write BUCKLE_STAMPS (base/clock.h) so
 * that a process's wall time splits into start-up, scene, run and exit. */
#include "base/clock.h"
#include "bench_process.h"

#include <dirent.h>
#include <fcntl.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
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

/* Spawns argv with BUCKLE_STAMPS set and its stderr into a pipe; 0, or -1
 * when it fails or exits other than 0. A pipe, not a file: a file
 * truncated after the last process wrote it makes ext4 write that out
 * first (auto_da_alloc), which showed as 2 ms more start-up. */
static int time_process_env(char *const argv[], const char *extra, proc_sample *ps);
static int time_process(char *const argv[], proc_sample *ps) { return time_process_env(argv, NULL, ps); }

/* The same, with extra ("NAME=value", or NULL) first in the child's
 * environment, where getenv finds it before any later NAME. */
static int time_process_env(char *const argv[], const char *extra, proc_sample *ps)
{
    static char **env;
    static size_t n_env;
    if (!env) {
        while (environ[n_env]) n_env++;
        if (!(env = calloc(n_env + 3, sizeof *env))) return -1;
        memcpy(env + 1, environ, n_env * sizeof *env);
        env[n_env + 1] = "BUCKLE_STAMPS=1";
    }
    env[0] = (char *)extra;
    char **child_env = extra ? env : env + 1;
    int pp[2];
    if (pipe(pp) < 0) return -1;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, pp[1], 2);
    posix_spawn_file_actions_addclose(&fa, pp[0]);
    posix_spawn_file_actions_addclose(&fa, pp[1]);
    pid_t pid;
    struct rusage ru;
    int st = 0;
    double t0 = bk_clock_s();
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, child_env);
    posix_spawn_file_actions_destroy(&fa);
    close(pp[1]);
    /* drained to its end (the child's exit) before the wait, so that a
     * child with more to say than a pipe holds cannot block */
    char buf[4096], spill[4096];
    size_t n = 0;
    for (ssize_t got; rc == 0 && (got = read(pp[0], n < sizeof buf - 1 ? buf + n : spill,
                                             n < sizeof buf - 1 ? sizeof buf - 1 - n : sizeof spill)) > 0;)
        if (n < sizeof buf - 1) n += (size_t)got;
    buf[n] = 0;
    close(pp[0]);
    if (rc == 0 && wait4(pid, &st, 0, &ru) < 0) rc = -1;
    double t1 = bk_clock_s();
    if (rc != 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0) return -1;
    ps->wall_s = t1 - t0;
    ps->cpu_s = tv_s(ru.ru_utime) + tv_s(ru.ru_stime);
    ps->minflt = (double)ru.ru_minflt;
    for (int k = 0; k < N_ST; k++) ps->stamp_s[k] = -1;
    char name[32];
    double t;
    for (const char *l = buf; (l = strstr(l, "buckle-stamp ")) != NULL; l++)
        if (sscanf(l, "buckle-stamp %31s %lf", name, &t) == 2)
            for (int k = 0; k < N_ST; k++)
                if (!strcmp(name, stamp_names[k])) ps->stamp_s[k] = t - t0;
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

/* The quartiles of v[0..n) into q[0..2] (v is reordered). */
static void quartiles(double *v, int n, double q[3])
{
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    for (int i = 0; i < 3; i++) {
        double x = 0.25 * (i + 1) * (n - 1);
        int lo = (int)x;
        q[i] = lo + 1 < n ? v[lo] + (x - lo) * (v[lo + 1] - v[lo]) : v[lo];
    }
}

static double med_of(const double *v, int n)
{
    double w[128];
    if (n > 128) n = 128;
    memcpy(w, v, (size_t)n * sizeof *w);
    return median(w, n);
}

enum { SU_MAX_BINS = 4, SU_MAX_REPS = 101, SU_MAX_SETS = 2 };

/* The frames-off runs: the full one (the goal), and its first
 * millisecond, where the simulation is short enough that a loaded
 * machine's noise (which grows with the run) does not hide the fixed costs
 * of a process. */
typedef struct su_case {
    const char *what, *sets[SU_MAX_SETS];
} su_case;
static const su_case su_cases[] = {
    {"`buckle run paper-slow --no-frames`", {NULL}},
    {"the same, 1 ms of it (`--set protocol.t_end=1ms --set output.shapes_at=0.5ms`)",
     {"protocol.t_end=1ms", "output.shapes_at=0.5ms"}},
};
enum { SU_CASES = sizeof su_cases / sizeof su_cases[0] };

/* The command line of case c: bin run paper-slow --no-frames --quiet [--set KEY=V]... -o out */
static void case_argv(const su_case *c, const char *bin, const char *out, char *av[])
{
    int n = 0;
    av[n++] = (char *)bin, av[n++] = "run", av[n++] = "paper-slow", av[n++] = "--no-frames", av[n++] = "--quiet";
    for (int i = 0; i < SU_MAX_SETS && c->sets[i]; i++) av[n++] = "--set", av[n++] = (char *)c->sets[i];
    av[n++] = "-o", av[n++] = (char *)out, av[n] = NULL;
}

/* The scene of case c as the command builds it (preset, the flag's
 * assignment, the --set ones, validation, the run's own check). */
static int case_scene(const su_case *c, bk_scene *sc, bk_err *err)
{
    if (bk_scene_load(sc, "paper-slow", err) < 0 || bk_scene_set(sc, "frames.enabled=false", err) < 0) return -1;
    for (int i = 0; i < SU_MAX_SETS && c->sets[i]; i++)
        if (bk_scene_set(sc, c->sets[i], err) < 0) return -1;
    return bk_scene_validate(sc, err) < 0 || bk_run_check(sc, err) < 0 ? -1 : 0;
}

/* The samples of one start-up bench. */
typedef struct su_data {
    int R, nbins;
    proc_sample ver[SU_MAX_BINS][SU_MAX_REPS], off[SU_CASES][SU_MAX_BINS][SU_MAX_REPS];
    /* in-process: [0] the scene and the run, [1] the run alone (bk_run_execute) */
    double in_wall[SU_CASES][2][SU_MAX_REPS], in_cpu[SU_CASES][2][SU_MAX_REPS], in_flt[SU_CASES][SU_MAX_REPS];
} su_data;

static void su_print_case(const su_data *d, int c, const char *const *bins)
{
    const int R = d->R;
    double m_w[SU_MAX_BINS], m_c[SU_MAX_BINS], m_iw[2], m_ic[2], v[SU_MAX_REPS], x[SU_MAX_REPS];
    printf("\n### %s\n\n| binary | wall (ms) | CPU user+sys (ms) | off-CPU (ms) | minor faults |\n"
           "|---|---|---|---|---|\n",
           su_cases[c].what);
    for (int b = 0; b < d->nbins; b++) {
        const proc_sample *p = d->off[c][b];
        for (int k = 0; k < R; k++) v[k] = p[k].wall_s, x[k] = p[k].cpu_s;
        m_w[b] = med_of(v, R), m_c[b] = med_of(x, R);
        for (int k = 0; k < R; k++) v[k] = p[k].wall_s - p[k].cpu_s, x[k] = p[k].minflt;
        printf("| %s (whole process) | %.2f | %.2f | %.2f | %.0f |\n", bins[b], 1e3 * m_w[b], 1e3 * m_c[b],
               1e3 * med_of(v, R), med_of(x, R));
    }
    for (int i = 0; i < 2; i++) {
        for (int k = 0; k < R; k++) v[k] = d->in_wall[c][i][k] - d->in_cpu[c][i][k];
        m_iw[i] = med_of(d->in_wall[c][i], R), m_ic[i] = med_of(d->in_cpu[c][i], R);
        char flt[32] = "-";
        if (i == 0) snprintf(flt, sizeof flt, "%.0f", med_of(d->in_flt[c], R));
        printf("| in this process: %s | %.2f | %.2f | %.2f | %s |\n",
               i == 0 ? "the same work (scene: preset, --no-frames, validation, run check; bk_run_execute)"
                      : "the simulation alone (bk_run_execute, the scene built)",
               1e3 * m_iw[i], 1e3 * m_ic[i], 1e3 * med_of(v, R), flt);
    }
    /* paired: each round's process against the same round's in-process run */
    printf("\n| binary | above the same work in-process: wall, CPU (ms) "
           "| above the simulation alone: wall, CPU (ms) |\n|---|---|---|\n");
    for (int b = 0; b < d->nbins; b++) {
        double q[2][2][3];
        for (int i = 0; i < 2; i++) {
            for (int k = 0; k < R; k++) v[k] = d->off[c][b][k].wall_s - d->in_wall[c][i][k];
            quartiles(v, R, q[i][0]);
            for (int k = 0; k < R; k++) v[k] = d->off[c][b][k].cpu_s - d->in_cpu[c][i][k];
            quartiles(v, R, q[i][1]);
        }
        printf("| %s |", bins[b]);
        for (int i = 0; i < 2; i++)
            printf(" %+.2f (%+.2f..%+.2f), %+.2f (%+.2f..%+.2f) |", 1e3 * q[i][0][1], 1e3 * q[i][0][0],
                   1e3 * q[i][0][2], 1e3 * q[i][1][1], 1e3 * q[i][1][0], 1e3 * q[i][1][2]);
        printf("\n");
    }
    printf("\n(Medians of the differences within a round, quartiles in brackets; the medians of the rows above "
           "differ by %+.2f ms of wall time for the first binary.)\n", 1e3 * (m_w[0] - m_iw[1]));
    printf("\nWhere the process's wall time goes (its BUCKLE_STAMPS; the median of each stage, so the stages need not "
           "add up to the median total):\n\n| stage |");
    for (int b = 0; b < d->nbins; b++) printf(" %s (ms) |", bins[b]);
    printf("\n|---|");
    for (int b = 0; b < d->nbins; b++) printf("---|");
    printf("\n");
    static const char *const stage[] = {
        "spawn to main: fork, exec, loading and relocation, libc start",
        "main to the run: options, preset, validation, run check",
        "bk_run_execute",
        "  its excess over the same call in-process (a cold process: page faults, caches, lazy binding)",
        "the run's end to reaped: return, exit, the kernel's teardown, the wait",
    };
    for (int g = 0; g < 5; g++) {
        printf("| %s |", stage[g]);
        for (int b = 0; b < d->nbins; b++) {
            int n = 0;
            for (int k = 0; k < R; k++) {
                const proc_sample *p = &d->off[c][b][k];
                if (p->stamp_s[ST_MAIN] < 0 || p->stamp_s[ST_RUN] < 0 || p->stamp_s[ST_RAN] < 0) continue;
                double run = p->stamp_s[ST_RAN] - p->stamp_s[ST_RUN];
                v[n++] = g == 0 ? p->stamp_s[ST_MAIN]
                         : g == 1 ? p->stamp_s[ST_RUN] - p->stamp_s[ST_MAIN]
                         : g == 2 ? run
                         : g == 3 ? run - d->in_wall[c][1][k]
                                  : p->wall_s - p->stamp_s[ST_RAN];
            }
            if (n) printf(" %+.2f |", 1e3 * med_of(v, n));
            else printf(" no stamps |");
        }
        printf("\n");
    }
}

static void su_write_csv(const su_data *d, const char *const *bins, const char *path)
{
    FILE *csv = fopen(path, "w");
    if (!csv) return;
    fprintf(csv, "rep,binary,what,wall_ms,cpu_ms,minor_faults,main_ms,run_ms,ran_ms\n");
    for (int k = 0; k < d->R; k++) {
        for (int b = 0; b < d->nbins; b++)
            for (int c = -1; c < SU_CASES; c++) {
                const proc_sample *p = c < 0 ? &d->ver[b][k] : &d->off[c][b][k];
                fprintf(csv, "%d,%s,%s,%.4f,%.4f,%.0f,%.4f,%.4f,%.4f\n", k, bins[b],
                        c < 0 ? "version" : c ? "run-1ms" : "run", 1e3 * p->wall_s, 1e3 * p->cpu_s, p->minflt,
                        1e3 * p->stamp_s[ST_MAIN], 1e3 * p->stamp_s[ST_RUN], 1e3 * p->stamp_s[ST_RAN]);
            }
        for (int c = 0; c < SU_CASES; c++) {
            const char *w = c ? "run-1ms" : "run";
            fprintf(csv, "%d,in-process,%s scene+run,%.4f,%.4f,%.0f,,,\n", k, w, 1e3 * d->in_wall[c][0][k],
                    1e3 * d->in_cpu[c][0][k], d->in_flt[c][k]);
            fprintf(csv, "%d,in-process,%s run,%.4f,%.4f,,,,\n", k, w, 1e3 * d->in_wall[c][1][k],
                    1e3 * d->in_cpu[c][1][k]);
        }
    }
    fclose(csv);
    printf("\nEvery sample: %s (ms; the stamps counted from the spawn).\n", path);
}

/* Start-up: `buckle --version` and the frames-off runs of each binary as
 * whole processes, and the same runs in this process, all interleaved;
 * then where each process's time above the in-process run goes, from the
 * stamps it wrote (BUCKLE_STAMPS). */
int bench_startup_run(const char *const *bins, int nbins, int reps)
{
    static su_data d;
    d.R = reps < 3 ? 3 : reps > SU_MAX_REPS ? SU_MAX_REPS : reps;
    d.nbins = nbins > SU_MAX_BINS ? SU_MAX_BINS : nbins;
    static bk_scene sc;
    bk_err err;
    char dir[] = "/tmp/buckle-bench-proc-XXXXXX", out[300];
    if (!mkdtemp(dir)) return 1;
    snprintf(out, sizeof out, "%s/r", dir);
    char *av[16];
    /* each round rotates the order (the binaries, then this process), so
     * that none always follows the same one (the disk's state after the
     * last run's fsyncs, the caches) */
    for (int k = 0; k < d.R; k++)
        for (int c = 0; c < SU_CASES; c++)
            for (int j = 0; j <= d.nbins; j++) {
                int b = (j + k) % (d.nbins + 1);
                if (b < d.nbins) {
                    char *av_ver[] = {(char *)bins[b], "--version", NULL};
                    case_argv(&su_cases[c], bins[b], out, av);
                    if ((c == 0 && time_process(av_ver, &d.ver[b][k]) < 0) || time_process(av, &d.off[c][b][k]) < 0) {
                        fprintf(stderr, "bench process: %s failed\n", bins[b]);
                        rm_rf(dir);
                        return 1;
                    }
                    continue;
                }
                /* the same work in this process: the scene as the command builds it, then the run */
                bk_run_opts ro = {.out_dir = out, .quiet = 1};
                double f0 = self_minflt(), t0 = bk_clock_s(), c0 = thread_cpu_s();
                int rc = case_scene(&su_cases[c], &sc, &err);
                double t1 = bk_clock_s(), c1 = thread_cpu_s();
                if (rc == 0) rc = bk_run_execute(&sc, &ro, &err);
                double t2 = bk_clock_s(), c2 = thread_cpu_s();
                d.in_flt[c][k] = self_minflt() - f0;
                d.in_wall[c][0][k] = t2 - t0, d.in_cpu[c][0][k] = c2 - c0;
                d.in_wall[c][1][k] = t2 - t1, d.in_cpu[c][1][k] = c2 - c1;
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
    printf("\n## Whole process against in-process (median of %d, interleaved; load average %.2f %.2f %.2f)\n\n"
           "Off-CPU is wall minus CPU: the disk (a run's 6 fsyncs, paid in-process too) and, on a loaded machine, "
           "the wait for a core.\n\n| binary | `buckle --version`: wall (ms) | CPU (ms) | minor faults |\n"
           "|---|---|---|---|\n",
           d.R, la[0], la[1], la[2]);
    for (int b = 0; b < d.nbins; b++) {
        double w[SU_MAX_REPS], c[SU_MAX_REPS], f[SU_MAX_REPS];
        for (int k = 0; k < d.R; k++) w[k] = d.ver[b][k].wall_s, c[k] = d.ver[b][k].cpu_s, f[k] = d.ver[b][k].minflt;
        printf("| %s | %.2f | %.2f | %.0f |\n", bins[b], 1e3 * med_of(w, d.R), 1e3 * med_of(c, d.R), med_of(f, d.R));
    }
    for (int c = 0; c < SU_CASES; c++) su_print_case(&d, c, bins);
    su_write_csv(&d, bins, "out/bench/startup.csv");
    for (int b = 0; b < d.nbins; b++) {
        char *av_ver[] = {(char *)bins[b], "--version", NULL};
        case_argv(&su_cases[0], bins[b], out, av);
        double cyc_v, rel_v, cyc_o, rel_o;
        if (loader_stats(av_ver, &cyc_v, &rel_v) == 0 && loader_stats(av, &cyc_o, &rel_o) == 0)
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
    if (bench_startup_run(&bin, 1, 21) != 0) return 1;
    char dir[] = "/tmp/buckle-bench-proc-XXXXXX", out[300];
    if (!mkdtemp(dir)) return 1;
    snprintf(out, sizeof out, "%s/r", dir);
    /* frames per back end: the whole process, every frame a PNG; and auto
     * with Mesa's shader cache empty (MESA_SHADER_CACHE_DIR a new folder
     * each run), as on a fresh machine, container or node whose cache
     * folder is not kept: llvmpipe then compiles every shader with LLVM */
    static const struct { const char *backend, *label; int cold; } cases[] = {
        {"osmesa", "render.backend=osmesa", 0},
        {"egl", "render.backend=egl", 0},
        {"auto", "render.backend=auto", 0},
        {"auto", "render.backend=auto, shader cache empty", 1},
    };
    enum { NB = sizeof cases / sizeof cases[0] };
    double t_fr[NB][RF], c_fr[NB][RF];
    size_t nframes[NB] = {0};
    int ok[NB] = {1, 1, 1, 1};
    for (int k = 0; k < RF; k++)
        for (int b = 0; b < NB; b++) {
            char set[64], fdir[340], cache[340], cache_env[400];
            snprintf(set, sizeof set, "render.backend=%s", cases[b].backend);
            snprintf(cache, sizeof cache, "%s/shader-cache", dir);
            snprintf(cache_env, sizeof cache_env, "MESA_SHADER_CACHE_DIR=%s", cache);
            char *run_on[] = {(char *)bin, "run", "paper-slow", "--quiet", "--set", set, "-o", out, NULL};
            t_fr[b][k] = c_fr[b][k] = -1;
            proc_sample ps;
            if (cases[b].cold && mkdir(cache, 0700) != 0) ok[b] = 0;
            if (ok[b] && time_process_env(run_on, cases[b].cold ? cache_env : NULL, &ps) == 0) {
                t_fr[b][k] = ps.wall_s;
                c_fr[b][k] = ps.cpu_s;
            }
            if (cases[b].cold) rm_rf(cache);
            snprintf(fdir, sizeof fdir, "%s/frames", out);
            if (t_fr[b][k] < 0) ok[b] = 0;
            else nframes[b] = count_png(fdir);
            rm_rf(out);
        }
    printf("\n| `buckle run paper-slow` (whole process) | frames | wall median (s) | frames/s | CPU median (s) |\n"
           "|---|---|---|---|---|\n");
    for (int b = 0; b < NB; b++) {
        if (!ok[b]) { printf("| %s | - | failed (no such back end here?) | - | - |\n", cases[b].label); continue; }
        double m = median(t_fr[b], RF), c = median(c_fr[b], RF);
        printf("| %s | %zu | %.2f | %.0f | %.2f |\n", cases[b].label, nframes[b], m, (double)nframes[b] / m, c);
    }
    if (ok[2] && ok[3]) {
        double extra = median(c_fr[3], RF) - median(c_fr[2], RF);
        if (extra > 0.05)
            printf("\nAn empty shader cache costs each process %.2f s more CPU (medians): keep MESA_SHADER_CACHE_DIR "
                   "(default ~/.cache/mesa_shader_cache) on a disk that outlives the job.\n", extra);
        else   /* a GPU driver keeps its own cache, or this Mesa does not read the variable */
            printf("\nAn empty Mesa shader cache made no difference here (%+.2f s of CPU, medians): this back end "
                   "does not compile through it.\n", extra);
    }
    rm_rf(dir);
    return 0;
}
