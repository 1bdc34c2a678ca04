/* test_faults: a run stopped by a fault keeps whole files (issue 12,
 * findings 4, 5 and 11). SIGINT, SIGTERM and SIGHUP at a seeded random
 * point of the data pass and of the frames pass, ffmpeg dying mid-movie,
 * and a full disk (an LD_PRELOAD shim failing the k-th write, or a small
 * tmpfs when root can mount one). After each: the exit status, no *.tmp
 * anywhere, every CSV whole, every PNG decodable, run.txt giving the reason
 * (support_outdir.c). The binary is BUCKLE_BIN, the shim BUCKLE_FAULT_SO. */
#include "support_files.h"
#include "support_cli.h"
#include "base/outfile.h"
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
    /* -frames:v is the one-frame trial encode of the checks before the run:
     * it passes, so that the movie dies mid-run */
    fputs("#!/bin/sh\n"
          "for a; do [ \"$a\" = -version ] && exit 0; [ \"$a\" = -frames:v ] && exit 0; out=$a; done\n"
          "head -c 1500000 > \"$out\"\n"
          "exit 1\n", f);
    fclose(f);
    chmod(path, 0755);
    snprintf(cmd, sizeof cmd,
             "PATH=%s:$PATH %s run paper-fast --set output.fps=2000 --set frames.slowmo=0.05 --set filament.N=100 "
             "--movie %s/m.mp4 -o %s/run --quiet 2>%s/stderr.txt",
             fake, bin(), dir, dir, dir);
    /* as from a terminal: SIGPIPE at its default (the test runner ignores
     * it, and an ignored signal is inherited), so a write to the dead
     * encoder must not kill buckle */
    void (*old_pipe)(int) = signal(SIGPIPE, SIG_DFL);
    int st = system(cmd);
    signal(SIGPIPE, old_pipe);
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

/* ---- a full disk -------------------------------------------------------- */

static const char *shim(void)
{
    const char *s = getenv("BUCKLE_FAULT_SO");
    if (!s || access(s, R_OK) != 0) cr_skip_test("BUCKLE_FAULT_SO is not set (run through make test)");
    return s;
}

/* A no-frames run into dir/NAME with an optional environment prefix;
 * returns the exit status and the stderr in err. */
static int data_run(const char *env, const char *name, char *err, size_t len)
{
    char cmd[2048], path[256];
    snprintf(path, sizeof path, "%s/%s.stderr", dir, name);
    snprintf(cmd, sizeof cmd,
             "%s %s run paper-fast --set output.fps=2000 --set filament.N=100 --no-frames -o %s/%s --quiet 2>%s",
             env ? env : "", bin(), dir, name, path);
    int st = system(cmd);
    size_t n;
    char *text = support_slurp_opt(path, &n);
    snprintf(err, len, "%s", text ? text : "");
    free(text);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* `file` of run `name` is a non-empty prefix of the undisturbed run's,
 * ending at a line end: what was written before the disk filled, whole. */
static size_t assert_prefix(const char *name, const char *file)
{
    char a[256], b[256];
    snprintf(a, sizeof a, "%s/ref/%s", dir, file);
    snprintf(b, sizeof b, "%s/%s/%s", dir, name, file);
    size_t na, nb;
    char *ref = support_slurp_opt(a, &na), *got = support_slurp_opt(b, &nb);
    cr_assert_not_null(ref, "%s", a);
    cr_assert_not_null(got, "%s was deleted", b);
    cr_assert_gt(nb, 0, "%s is empty", b);
    cr_assert_leq(nb, na);
    cr_assert_eq(memcmp(ref, got, nb), 0, "%s is not a prefix of the undisturbed run's", b);
    cr_assert_eq(got[nb - 1], '\n', "%s ends in a whole line", b);
    free(ref);
    free(got);
    return nb;
}

static void reference_run(void)
{
    char err[4096];
    cr_assert_eq(data_run(NULL, "ref", err, sizeof err), 0, "%s", err);
}

static void check_folder(const char *name, const char *status_needle)
{
    char path[256], why[1024];
    bk_outdir_report r;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    cr_assert_eq(bk_outdir_check(path, &r, why, sizeof why), 0, "%s", why);
    if (status_needle) cr_assert(strstr(r.status, status_needle), "run.txt status: %s", r.status);
}

Test(faults, full_disk_keeps_forces_written_so_far, .timeout = 120)
{
    char env[1024], err[4096];
    reference_run();
    /* the disk fills at the 5th write to forces.csv and stays full for it */
    snprintf(env, sizeof env,
             "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0 LD_PRELOAD=%s BK_FAULT_MATCH=forces.csv.tmp "
             "BK_FAULT_WRITE_AT=5 BK_FAULT_STICKY=1", shim());
    cr_assert_eq(data_run(env, "full", err, sizeof err), 1, "%s", err);
    cr_assert(strstr(err, "forces.csv: write failed: No space left on device; kept the first"), "%s", err);
    size_t kept = assert_prefix("full", "forces.csv");
    cr_log_info("forces.csv: %zu bytes kept after the 5th write failed", kept);
    check_folder("full", "forces.csv: write failed");
    /* one failed write and then space again: the file must not get a gap */
    snprintf(env, sizeof env,
             "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0 LD_PRELOAD=%s BK_FAULT_MATCH=forces.csv.tmp "
             "BK_FAULT_WRITE_AT=3", shim());
    cr_assert_eq(data_run(env, "once", err, sizeof err), 1, "%s", err);
    assert_prefix("once", "forces.csv");
    check_folder("once", NULL);
}

Test(faults, full_disk_reports_every_file_and_still_writes_run_txt, .timeout = 120)
{
    char env[1024], err[4096], path[256];
    reference_run();
    /* everything fails from the 40th write to any file on: the shapes, both CSVs and run.txt */
    snprintf(env, sizeof env,
             "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0 LD_PRELOAD=%s BK_FAULT_WRITE_AT=40 BK_FAULT_STICKY=1",
             shim());
    cr_assert_eq(data_run(env, "all", err, sizeof err), 1, "%s", err);
    cr_assert(strstr(err, "forces.csv: write failed"), "%s", err);
    cr_assert(strstr(err, "kappa.csv: write failed"), "%s", err);
    cr_assert(strstr(err, "run.txt: write failed"), "run.txt was attempted and its failure reported: %s", err);
    assert_prefix("all", "forces.csv");
    assert_prefix("all", "kappa.csv");
    snprintf(path, sizeof path, "%s/all/run.txt", dir);
    cr_assert(access(path, F_OK) != 0, "no run.txt could be written");
    snprintf(path, sizeof path, "%s/all/run.txt.tmp", dir);
    cr_assert(access(path, F_OK) != 0, "and no run.txt.tmp is left");
    /* an fsync failure (run.txt is closed last) is reported too */
    snprintf(env, sizeof env,
             "ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0 LD_PRELOAD=%s BK_FAULT_MATCH=run.txt.tmp "
             "BK_FAULT_FSYNC_AT=1", shim());
    cr_assert_eq(data_run(env, "fsync", err, sizeof err), 1, "%s", err);
    cr_assert(strstr(err, "run.txt: fsync failed: Input/output error"), "%s", err);
    check_folder("fsync", "ok");
}

Test(faults, failed_rename_leaves_no_tmp)
{
    char path[256], err[4096];
    /* a non-empty directory where the file goes: bk_outfile_close cannot
     * rename over it, says so and leaves no NAME.tmp */
    snprintf(path, sizeof path, "%s/ren/forces.csv/blocker", dir);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "mkdir -p %s", path);
    cr_assert_eq(system(cmd), 0);
    snprintf(path, sizeof path, "%s/ren", dir);
    bk_outfile o;
    bk_err e = {0};
    cr_assert_eq(bk_outfile_open(&o, path, "forces.csv", &e), 0, "%s", e.msg);
    fputs("t_s\n0\n", o.f);
    cr_assert_lt(bk_outfile_close(&o, &e), 0);
    cr_assert(strstr(e.msg, "forces.csv: cannot rename"), "%s", e.msg);
    cr_assert_eq(e.cls, BK_ERR_IO);
    snprintf(path, sizeof path, "%s/ren/forces.csv.tmp", dir);
    cr_assert(access(path, F_OK) != 0, "forces.csv.tmp left behind");
    /* a whole run into that folder: the rerun cleaning leaves a directory
     * alone, so the run's own rename fails, says so, and exits 1 */
    cr_assert_eq(data_run(NULL, "ren", err, sizeof err), 1, "%s", err);
    cr_assert(strstr(err, "forces.csv: cannot rename"), "%s", err);
    cr_assert(access(path, F_OK) != 0, "forces.csv.tmp left behind");
}

/* A real full disk: a small tmpfs (root only; skipped otherwise), with
 * frames: 256 kB fill up in the data pass, 1 MB in the frames pass, so
 * that PNG writes fail too. */
static void tmpfs_full_disk(const char *size, int min_png)
{
    char mnt[128], opt[64], err[4096], cmd[2048], why[1024];
    snprintf(mnt, sizeof mnt, "%s/mnt", dir);
    cr_assert_eq(mkdir(mnt, 0755), 0);
    snprintf(opt, sizeof opt, "size=%s", size);
    if (mount("tmpfs", mnt, "tmpfs", 0, opt) != 0) cr_skip_test("cannot mount a tmpfs: %s", strerror(errno));
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set output.fps=2000 --set frames.slowmo=0.05 --set filament.N=100 -o %s/run "
             "--quiet 2>%s/tmpfs.stderr", bin(), mnt, dir);
    int st = system(cmd);
    snprintf(cmd, sizeof cmd, "%s/tmpfs.stderr", dir);
    size_t n;
    char *text = support_slurp_opt(cmd, &n);
    snprintf(err, sizeof err, "%s", text ? text : "");
    free(text);
    snprintf(cmd, sizeof cmd, "%s/run", mnt);
    bk_outdir_report r;
    int rc = bk_outdir_check(cmd, &r, why, sizeof why);
    int has_run_txt = rc == 0 || !strstr(why, "run.txt");
    umount2(mnt, MNT_DETACH);
    cr_assert(WIFEXITED(st) && WEXITSTATUS(st) == 1, "exit status %d: %s", WEXITSTATUS(st), err);
    cr_assert(strstr(err, "No space left on device"), "%s", err);
    cr_assert(rc == 0 || strstr(why, "run.txt: missing"), "%s", why);
    cr_assert_geq(r.csv, 2, "forces.csv and kappa.csv kept");
    cr_assert_geq(r.png, min_png);
    cr_log_info("tmpfs %s: exit 1, %d CSV and %d PNG whole, run.txt %s", size, r.csv, r.png,
                has_run_txt ? "written" : "not written (reported)");
    if (!has_run_txt) cr_assert(strstr(err, "run.txt: write failed"), "%s", err);
}

Test(faults, tmpfs_full_in_data_pass, .timeout = 120) { tmpfs_full_disk("256k", 0); }
Test(faults, tmpfs_full_in_frames_pass, .timeout = 120) { tmpfs_full_disk("1m", 1); }
