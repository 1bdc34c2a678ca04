/* bench_instructions: what each thread of `buckle run paper-slow` executes,
 * in instructions counted by valgrind's callgrind, with and without the
 * live force trace. Times of whole runs on this shared machine move by
 * 15-50 % from minute to minute, and by some 6 % between two builds from
 * where large buffers land in memory; the counts come out the same on
 * every run (llvmpipe compiling a shader that Mesa's disk cache lacks
 * aside: a few per cent on the render thread, shown by its share of
 * LLVM; under valgrind the CPU has no AVX-512, so these runs need cache
 * entries of their own), so they show a change of 1 % in the work a
 * thread does. They do not see memory stalls or waiting, which is why
 * the timings stay
 * (bench_process.c, bench_frames.c). A run takes some 4 minutes under
 * callgrind; two go at a time. */
#define _GNU_SOURCE
#include "bench_instructions.h"

#include <dirent.h>
#include <fcntl.h>
#include <ftw.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "base/error.h"
#include "base/outfile.h"

extern char **environ;

enum { ROLE_RENDER, ROLE_ENC, ROLE_MAIN, ROLE_OTHER, N_ROLE, MAX_JOBS = 8 };
static const char *const role_name[N_ROLE] = {"render", "encoders", "main: simulation, set-up", "other"};
static const char *const role_key[N_ROLE] = {"render", "encoders", "main", "other"};   /* the CSV's */

typedef struct cg_job {
    const char *bin;
    int trace;
    char dir[64];
    pid_t pid;
    int status;                  /* exit status, -1 when it could not run */
    double ir[N_ROLE];           /* instructions, all of the role's threads */
    double ir_llvm;              /* of them, in libLLVM (compiling shaders) */
    int threads[N_ROLE];
    long frames;
} cg_job;

static int rm_one(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb, (void)flag, (void)ftw;
    return remove(path);
}

static int job_start(cg_job *j, const char *scene)
{
    snprintf(j->dir, sizeof j->dir, "/tmp/buckle-cg-XXXXXX");
    if (!mkdtemp(j->dir)) return -1;
    char out[128], run[96], set[64];
    snprintf(out, sizeof out, "--callgrind-out-file=%s/cg.%%p", j->dir);
    snprintf(run, sizeof run, "%s/run", j->dir);
    snprintf(set, sizeof set, "render.trace=%s", j->trace ? "true" : "false");
    char *argv[] = {"valgrind", "--tool=callgrind", "--separate-threads=yes", out, (char *)j->bin, "run",
                    (char *)scene, "-q", "-o", run, "--set", set, NULL};
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
    int rc = posix_spawnp(&j->pid, "valgrind", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    return rc == 0 ? 0 : -1;
}

/* A thread's file: its total ("summary:"), its role from the function it
 * started in, and what it spent in libLLVM (the "ob=" of each cost line). */
static void thread_read(cg_job *j, const char *path, int main_thread)
{
    FILE *f = fopen(path, "r");
    if (!f) return;
    char line[4096];
    double total = 0, llvm = 0;
    int role = main_thread ? ROLE_MAIN : ROLE_OTHER, in_llvm = 0, call_line = 0;
    char llvm_id[32] = "";
    while (fgets(line, sizeof line, f)) {
        if (strncmp(line, "summary:", 8) == 0) {
            total = atof(line + 8);
        } else if (strncmp(line, "fn=", 3) == 0 || strncmp(line, "cfn=", 4) == 0) {
            /* a name is spelt out once, where it first comes: called (start_thread's callee) or calling */
            if (strstr(line, " render_main\n")) role = ROLE_RENDER;
            else if (strstr(line, " encoder_main\n")) role = ROLE_ENC;
        } else if (strncmp(line, "cob=", 4) == 0) {
            /* "ob=(id) path" or "cob=(id) path" names an object the first time, "(id)" alone after */
            if (strstr(line, "libLLVM")) sscanf(line + 4, "%31s", llvm_id);
        } else if (strncmp(line, "ob=", 3) == 0) {
            if (strstr(line, "libLLVM")) sscanf(line + 3, "%31s", llvm_id);
            char id[32] = "";
            sscanf(line + 3, "%31s", id);
            in_llvm = llvm_id[0] && strcmp(id, llvm_id) == 0;
        } else if (strncmp(line, "calls=", 6) == 0) {
            call_line = 1;   /* the next cost line is the call's, inclusive: not this function's own */
        } else if (strchr("0123456789+-*", line[0])) {
            char *p = line;   /* "position cost", the position absolute, relative (+n, -n) or the same (*) */
            if (*p == '*') p++;
            else strtod(p, &p);
            double cost = strtod(p, NULL);
            if (in_llvm && !call_line) llvm += cost;
            call_line = 0;
        }
    }
    fclose(f);
    j->ir[role] += total;
    j->threads[role]++;
    if (role == ROLE_RENDER) j->ir_llvm += llvm;
}

static void job_collect(cg_job *j)
{
    char path[300];
    snprintf(path, sizeof path, "%s/run/frames", j->dir);
    DIR *d = opendir(path);
    for (struct dirent *e; d && (e = readdir(d));)
        j->frames += strncmp(e->d_name, "frame_", 6) == 0;
    if (d) closedir(d);
    d = opendir(j->dir);
    for (struct dirent *e; d && (e = readdir(d));) {
        const char *dash = strrchr(e->d_name, '-');
        if (strncmp(e->d_name, "cg.", 3) != 0 || !dash) continue;   /* cg.PID alone is empty */
        snprintf(path, sizeof path, "%s/%s", j->dir, e->d_name);
        thread_read(j, path, atoi(dash + 1) == 1);
    }
    if (d) closedir(d);
    nftw(j->dir, rm_one, 16, FTW_DEPTH | FTW_PHYS);
}

static double per_frame_M(const cg_job *j, double ir) { return j->frames > 0 ? ir / (double)j->frames / 1e6 : 0; }

static double all_of(const cg_job *j)
{
    double s = 0;
    for (int r = 0; r < N_ROLE; r++) s += j->ir[r];
    return s;
}

int bench_instructions_run(const char *const *bins, int nbins, const char *scene)
{
    char *probe[] = {"valgrind", "--version", NULL};
    pid_t pid;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
    int st = -1, ok = posix_spawnp(&pid, "valgrind", &fa, NULL, probe, environ) == 0 &&
                      waitpid(pid, &st, 0) == pid && WIFEXITED(st) && WEXITSTATUS(st) == 0;
    posix_spawn_file_actions_destroy(&fa);
    if (!ok) {
        printf("\n## Instructions a frame (callgrind)\n\nSkipped: valgrind is not installed "
               "(apt-get install valgrind).\n");
        return 0;
    }
    if (nbins > MAX_JOBS / 2) nbins = MAX_JOBS / 2;
    cg_job jobs[MAX_JOBS] = {{0}};
    int n = 0;
    for (int b = 0; b < nbins; b++)
        for (int t = 0; t < 2; t++) jobs[n++] = (cg_job){.bin = bins[b], .trace = t, .status = -1};
    fprintf(stderr, "bench instructions: %d runs of `%s run %s` under callgrind, two at a time "
                    "(some 4 minutes each)\n", n, bins[0], scene);
    for (int i = 0; i < n; i += 2) {
        int m = i + 1 < n ? 2 : 1;
        for (int k = 0; k < m; k++)
            if (job_start(&jobs[i + k], scene) != 0) jobs[i + k].pid = 0;
        for (int k = 0; k < m; k++) {
            cg_job *j = &jobs[i + k];
            if (j->pid > 0 && waitpid(j->pid, &st, 0) == j->pid && WIFEXITED(st)) j->status = WEXITSTATUS(st);
            job_collect(j);
        }
    }
    int rc = 0;
    printf("\n## Instructions a frame (callgrind, `%s`)\n\n"
           "Millions of instructions a frame each thread executed, the start-up (LLVM compiling the shaders,\n"
           "on the render thread) spread over the frames. Unlike times they repeat from run to run, but for\n"
           "the encoders' (1-2 %%: which frames each gets) and a shader that Mesa's cache lacked (the libLLVM\n"
           "line below).\n\n", scene);
    bk_err err;
    bk_outfile o;
    int csv = bk_outfile_open(&o, "out/bench", "instructions.csv", &err) == 0;
    if (csv) fputs("binary,trace,thread,threads,instructions,frames\n", o.f);
    for (int b = 0; b < nbins; b++) {
        cg_job *off = &jobs[2 * b], *on = &jobs[2 * b + 1];
        int failed = 0;   /* this binary's: the others' tables still come */
        for (int t = 0; t < 2; t++) {
            cg_job *j = t ? on : off;
            if (j->status != 0 || j->frames == 0 || all_of(j) <= 0) {
                printf("%s, trace %s: the run failed (exit %d, %ld frames)\n", j->bin, t ? "on" : "off", j->status,
                       j->frames);
                failed = 1;
            }
        }
        rc |= failed;
        if (failed) continue;
        printf("`%s`, %ld frames:\n\n| thread | without the trace | with it | the trace adds |\n|---|---|---|---|\n",
               bins[b], on->frames);
        for (int r = 0; r < N_ROLE; r++) {
            double a = per_frame_M(off, off->ir[r]), c = per_frame_M(on, on->ir[r]);
            if (a < 5e-4 && c < 5e-4) continue;   /* a thread that did next to nothing */
            printf("| %s (%d) | %.3f M | %.3f M | %+.1f %% |\n", role_name[r], on->threads[r], a, c,
                   a > 0 ? 100 * (c / a - 1) : 0.0);
            if (csv)
                for (int t = 0; t < 2; t++) {
                    cg_job *j = t ? on : off;
                    fprintf(o.f, "%s,%d,%s,%d,%.0f,%ld\n", bins[b], t, role_key[r], j->threads[r], j->ir[r], j->frames);
                }
        }
        double a = per_frame_M(off, all_of(off)), c = per_frame_M(on, all_of(on));
        printf("| all | %.3f M | %.3f M | %+.1f %% |\n\nOf the render thread's, in libLLVM (compiling shaders): "
               "%.3f M and %.3f M a frame.\n\n", a, c, 100 * (c / a - 1), per_frame_M(off, off->ir_llvm),
               per_frame_M(on, on->ir_llvm));
    }
    if (csv && bk_outfile_close(&o, &err) != 0) fprintf(stderr, "bench instructions: %s\n", err.msg);
    return rc;
}
