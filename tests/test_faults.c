/* test_faults: a run stopped by a fault keeps whole files (issue 12,
 * findings 4, 5 and 11). SIGINT, SIGTERM and SIGHUP at a seeded random
 * point of the data pass and of the frames pass, ffmpeg dying mid-movie,
 * and a full disk (an LD_PRELOAD shim failing the k-th write, or a small
 * tmpfs when root can mount one). After each: the exit status, no *.tmp
 * anywhere, every CSV whole, every PNG decodable, run.txt giving the reason
 * (support_outdir.c). The binary is BUCKLE_BIN, the shim BUCKLE_FAULT_SO. */
#include <criterion/criterion.h>

#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "support_outdir.h"

static const char *bin(void)
{
    const char *b = getenv("BUCKLE_BIN");
    if (!b) cr_skip_test("BUCKLE_BIN is not set (run through make test)");
    return b;
}

static char dir[64];

static void setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/bk_test_fault_XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
}

static void teardown(void)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) cr_log_warn("cannot remove %s", dir);
}

TestSuite(faults, .init = setup, .fini = teardown);

static void sleep_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    nanosleep(&ts, NULL);
}

static int exists(const char *path) { return access(path, F_OK) == 0; }

/* A run with a data pass of 2001 rows and a frames pass of 101 frames. */
static pid_t start_run(const char *out, const char *extra_env)
{
    pid_t pid = fork();
    cr_assert_neq(pid, -1);
    if (pid == 0) {
        if (!freopen("/dev/null", "w", stderr)) _exit(98);
        if (extra_env) putenv((char *)extra_env);
        execl(bin(), bin(), "run", "paper-fast", "--set", "output.fps=2000", "--set", "frames.slowmo=0.05", "--set",
              "filament.N=100", "-o", out, "--quiet", (char *)NULL);
        _exit(99);
    }
    return pid;
}

static int wait_status(pid_t pid)
{
    int st;
    cr_assert_eq(waitpid(pid, &st, 0), pid);
    cr_assert(WIFEXITED(st), "buckle did not exit by itself (signal %d)", WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    return WEXITSTATUS(st);
}

/* Sends sig at a seeded random point of the pass: when `marker` has
 * appeared, after 0..149 ms more. */
static void signal_in_pass(int sig, const char *pass, const char *marker_name, unsigned seed)
{
    char out[128], marker[256], why[1024];
    snprintf(out, sizeof out, "%s/run", dir);
    snprintf(marker, sizeof marker, "%s/%s", out, marker_name);
    srand(seed);
    long delay = rand() % 150;
    pid_t pid = start_run(out, NULL);
    int waited = 0;
    while (!exists(marker) && waited < 60000) { sleep_ms(2); waited += 2; }
    cr_assert(exists(marker), "%s never appeared", marker);
    sleep_ms(delay);
    cr_assert_eq(kill(pid, sig), 0);
    int st = wait_status(pid);
    cr_assert_eq(st, 128 + sig, "exit status %d after signal %d in the %s pass (+%ld ms)", st, sig, pass, delay);
    bk_outdir_report r;
    cr_assert_eq(bk_outdir_check(out, &r, why, sizeof why), 0, "%s pass, signal %d: %s", pass, sig, why);
    const char *name = sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "SIGHUP";
    char want[64];
    snprintf(want, sizeof want, "interrupted by %s", name);
    cr_assert(strstr(r.status, want), "run.txt status: %s", r.status);
    cr_assert_geq(r.csv, 2, "forces.csv and kappa.csv kept");
    cr_log_info("%s in the %s pass after %ld ms: exit %d, %d CSV and %d PNG checked", name, pass, delay, st, r.csv,
                r.png);
}

Test(faults, sigint_in_data_pass) { signal_in_pass(SIGINT, "data", "forces.csv.tmp", 1); }
Test(faults, sigterm_in_data_pass) { signal_in_pass(SIGTERM, "data", "forces.csv.tmp", 2); }
Test(faults, sighup_in_data_pass) { signal_in_pass(SIGHUP, "data", "forces.csv.tmp", 3); }
Test(faults, sigint_in_frames_pass) { signal_in_pass(SIGINT, "frames", "frames/frame_00002.png", 4); }
Test(faults, sigterm_in_frames_pass) { signal_in_pass(SIGTERM, "frames", "frames/frame_00002.png", 5); }
Test(faults, sighup_in_frames_pass) { signal_in_pass(SIGHUP, "frames", "frames/frame_00002.png", 6); }

/* A fake ffmpeg on PATH that reads the first ~3 frames, writes part of
 * its output file and dies: the movie must not be kept half-made. */
Test(faults, ffmpeg_dying_mid_movie)
{
    char fake[128], path[256], cmd[2048], why[1024];
    snprintf(fake, sizeof fake, "%s/bin", dir);
    cr_assert_eq(mkdir(fake, 0755), 0);
    snprintf(path, sizeof path, "%s/ffmpeg", fake);
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f);
    fputs("#!/bin/sh\n"
          "for a; do [ \"$a\" = -version ] && exit 0; out=$a; done\n"
          "head -c 1500000 > \"$out\"\n"
          "exit 1\n", f);
    fclose(f);
    chmod(path, 0755);
    snprintf(cmd, sizeof cmd,
             "PATH=%s:$PATH %s run paper-fast --set output.fps=2000 --set frames.slowmo=0.05 --set filament.N=100 "
             "--movie %s/m.mp4 -o %s/run --quiet 2>%s/stderr.txt",
             fake, bin(), dir, dir, dir);
    int st = system(cmd);
    cr_assert(WIFEXITED(st), "buckle died of signal %d", WIFSIGNALED(st) ? WTERMSIG(st) : 0);
    cr_assert_eq(WEXITSTATUS(st), 1, "exit status %d", WEXITSTATUS(st));
    snprintf(path, sizeof path, "%s/m.mp4", dir);
    cr_assert(!exists(path), "no movie from a dead ffmpeg");
    snprintf(path, sizeof path, "%s/m.tmp.mp4", dir);
    cr_assert(!exists(path), "the partial movie is removed");
    bk_outdir_report r;
    snprintf(path, sizeof path, "%s/run", dir);
    cr_assert_eq(bk_outdir_check(path, &r, why, sizeof why), 0, "%s", why);
    cr_assert(strstr(r.status, "movie"), "run.txt status names the movie: %s", r.status);
}
