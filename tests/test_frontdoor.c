/* Tests of the one front door (cli/flags): --help before anything is read,
 * unknown flags named, --set without a count limit, "did you mean",
 * plausibility warnings, and one exit status per error class. Each runs the
 * sanitized binary (BUCKLE_BIN) and captures what it prints. */
#include <criterion/criterion.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support_cli.h"
#include "base/error.h"
#include "base/suggest.h"


/* Runs cmd; returns its exit status, with stdout and stderr captured. */
static int sh(const char *cmd, char *out, size_t olen, char *err, size_t elen)
{
    char full[16384], po[] = "/tmp/buckle-fd-o-XXXXXX", pe[] = "/tmp/buckle-fd-e-XXXXXX";
    close(mkstemp(po));
    close(mkstemp(pe));
    snprintf(full, sizeof full, "%s >%s 2>%s", cmd, po, pe);
    int st = system(full);
    const char *paths[2] = {po, pe};
    char *bufs[2] = {out, err};
    size_t lens[2] = {olen, elen};
    for (int k = 0; k < 2; k++) {
        FILE *f = fopen(paths[k], "r");
        size_t n = f ? fread(bufs[k], 1, lens[k] - 1, f) : 0;
        bufs[k][n] = 0;
        if (f) fclose(f);
        remove(paths[k]);
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static char out[65536], err[65536];

Test(frontdoor, help_wins_before_any_file_is_read)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s track --calib /nonexistent/missing.ini --help", bin());
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 0, "%s", err);
    cr_assert(strstr(out, "usage: buckle track"), "%s", out);
    cr_assert(strstr(out, "camera.mm_per_px"), "the option groups are listed: %s", out);
    cr_assert_eq(err[0], 0, "nothing on stderr: %s", err);
    snprintf(cmd, sizeof cmd, "%s run /nonexistent/scene.ini --set bogus -h", bin());
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 0, "%s", err);
    cr_assert(strstr(out, "usage: buckle run"));
}

Test(frontdoor, unknown_flags_are_named_as_unknown)
{
    const char *cmds[] = {"track", "calibrate", "compare paper-slow", "fit-drag paper-slow", "run", "ensemble", "figures", "theory"};
    for (size_t i = 0; i < sizeof cmds / sizeof cmds[0]; i++) {
        char cmd[1024];
        snprintf(cmd, sizeof cmd, "%s %s --frobnicate", bin(), cmds[i]);
        cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 2, "%s: %s", cmds[i], err);
        cr_assert(strstr(err, "unknown flag \"--frobnicate\""), "%s: %s", cmds[i], err);
        cr_assert_null(strstr(err, "missing value"), "%s: %s", cmds[i], err);
    }
}

/* 300 --set values, the last of which matter: none may be dropped. */
Test(frontdoor, three_hundred_set_values_all_apply)
{
    char dir[] = "/tmp/buckle-fd-XXXXXX";
    cr_assert(mkdtemp(dir));
    size_t cap = 300 * 40 + 1024;
    char *cmd = malloc(cap);
    int w = snprintf(cmd, cap, "%s run paper-fast -o %s --quiet", bin(), dir);
    for (int i = 0; i < 297; i++) w += snprintf(cmd + w, cap - (size_t)w, " --set output.kappa=true");
    w += snprintf(cmd + w, cap - (size_t)w,
                  " --set filament.N=24 --set protocol.t_end=2ms --set=output.shapes_at= --no-frames");
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 0, "%s", err);
    char path[600];
    snprintf(path, sizeof path, "%s/run.txt", dir);
    FILE *f = fopen(path, "r");
    cr_assert(f, "run.txt written");
    size_t n = fread(out, 1, sizeof out - 1, f);
    out[n] = 0;
    fclose(f);
    cr_assert(strstr(out, "\nN               = 24 "), "the 298th --set applied: %.400s", out);
    cr_assert(strstr(out, "t_end           = 0.002 "), "the 299th --set applied");
    snprintf(path, sizeof path, "%s/frames", dir);
    cr_assert_neq(access(path, F_OK), 0, "--no-frames, the 301st, applied");
    snprintf(cmd, cap, "rm -rf %s", dir);
    system(cmd);
    free(cmd);
}

Test(frontdoor, misspellings_get_a_suggestion)
{
    struct { const char *args, *hint; } cases[] = {
        {"rn", "did you mean \"run\"?"},
        {"track --camear x", "did you mean \"--camera\"?"},
        {"run paper-fast --set camera.fsp=70", "did you mean \"camera.fps\"?"},
        {"run paper-fast --set protocol.stop_dsp=1cm", "did you mean \"protocol.stop_disp\"?"},
        {"run paper-fats", "did you mean \"paper-fast\"?"},
        {"run paper-fast --no-frame", "did you mean \"--no-frames\"?"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char cmd[1024];
        snprintf(cmd, sizeof cmd, "%s %s", bin(), cases[i].args);
        cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 2, "%s: %s", cases[i].args, err);
        cr_assert(strstr(err, cases[i].hint), "%s: %s", cases[i].args, err);
    }
    /* the distance itself: one swap, one insertion, one deletion, far apart */
    cr_assert_eq(bk_edit_distance("fsp", "fps"), 1);
    cr_assert_eq(bk_edit_distance("--camear", "--camera"), 1);
    cr_assert_eq(bk_edit_distance("rn", "run"), 1);
    cr_assert_eq(bk_edit_distance("kitten", "sitting"), 3);
    const char *c[] = {"run", "theory", "track"};
    cr_assert_null(bk_suggest("xyzzy", c, 3), "no suggestion for a word near nothing");
}

Test(frontdoor, implausible_value_warns_once_and_runs)
{
    char dir[] = "/tmp/buckle-fd-XXXXXX", cmd[1024];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set filament.L=29 --set filament.N=12 --set protocol.t_end=1ms "
             "--set output.shapes_at= --no-frames -o %s --quiet",
             bin(), dir);
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 0, "%s", err);
    const char *w = strstr(err, "warning: filament.L = 29 m is outside its plausible range [1e-06, 10] m");
    cr_assert(w, "%s", err);
    cr_assert_null(strstr(w + 1, "warning:"), "one warning line: %s", err);
    /* a plausible value says nothing */
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set filament.L=29cm --set filament.N=12 --set protocol.t_end=1ms "
             "--set output.shapes_at= --no-frames -o %s --quiet",
             bin(), dir);
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 0, "%s", err);
    cr_assert_null(strstr(err, "warning"), "%s", err);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

/* The one mapping from class to exit status, and each class end to end. */
Test(frontdoor, exit_status_follows_the_error_class)
{
    bk_err e = {0};
    bk_err_input(&e, "x");
    cr_assert_eq(bk_err_exit_status(&e), 2);
    bk_err_io(&e, "x");
    cr_assert_eq(bk_err_exit_status(&e), 1);
    bk_err_nomem(&e, "x");
    cr_assert_eq(bk_err_exit_status(&e), 1);
    bk_err_set(&e, "x");
    cr_assert_eq(bk_err_exit_status(&e), 1);
    /* The allocators' failure is out of memory, by class and by wording. */
    cr_assert_null(bk_calloc(SIZE_MAX / 2, 4, &e, "the test's beads"));
    cr_assert_eq(e.cls, BK_ERR_NOMEM);
    cr_assert_str_eq(e.msg, "out of memory for the test's beads");
    bk_err_set(&e, "x");
    cr_assert_null(bk_malloc_n(4, SIZE_MAX / 2, &e, "a table"));
    cr_assert_eq(e.cls, BK_ERR_NOMEM);
    cr_assert_eq(bk_err_exit_status(&e), 1);
    double *z = bk_calloc(3, sizeof *z, &e, "x");
    cr_assert(z && z[0] == 0.0 && z[2] == 0.0);
    /* bk_grow: capacity doubling from 64, the contents kept; a size that
     * overflows fails as out of memory and leaves the array as it was. */
    size_t cap = 3;
    z[2] = 7.5;
    cr_assert_eq(bk_grow((void **)&z, &cap, 2, sizeof *z, &e, "x"), 0);
    cr_assert_eq(cap, 3, "no growth when it holds enough");
    cr_assert_eq(bk_grow((void **)&z, &cap, 4, sizeof *z, &e, "x"), 0);
    cr_assert_eq(cap, 6);
    cr_assert_eq(bk_grow((void **)&z, &cap, 100, sizeof *z, &e, "x"), 0);
    cr_assert_eq(cap, 192);
    cr_assert(z[2] == 7.5, "contents kept");
    z[191] = 1.0;
    double *before = z;
    bk_err_set(&e, "x");
    cr_assert_eq(bk_grow((void **)&z, &cap, SIZE_MAX / 4, sizeof *z, &e, "the samples"), -1);
    cr_assert(z == before && cap == 192 && z[2] == 7.5);
    cr_assert_eq(e.cls, BK_ERR_NOMEM);
    cr_assert_str_eq(e.msg, "out of memory for the samples");
    size_t cap0 = 0;
    double *fresh = NULL;
    cr_assert_eq(bk_grow((void **)&fresh, &cap0, 1, sizeof *fresh, &e, "x"), 0);
    cr_assert(fresh && cap0 == 64, "an empty array starts at 64");
    free(fresh);
    free(z);
    e.cls = BK_ERR_INTERRUPTED;
    e.signal = 0;
    cr_assert_eq(bk_err_exit_status(&e), 130);
    e.signal = SIGTERM;
    cr_assert_eq(bk_err_exit_status(&e), 128 + SIGTERM);

    char dir[] = "/tmp/buckle-fd-XXXXXX", cmd[1024];
    cr_assert(mkdtemp(dir));
    /* input */
    snprintf(cmd, sizeof cmd, "%s theory --ratio 2 --p 3", bin());
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 2, "%s", err);
    cr_assert(strstr(err, "alternatives"), "%s", err);
    /* a run that fails part-way */
    snprintf(cmd, sizeof cmd, "%s run paper-fast --set integrator.max_steps=30 --no-frames -o %s/a --quiet", bin(),
             dir);
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 1, "%s", err);
    cr_assert(strstr(err, "step budget"), "%s", err);
    /* I/O: the output folder cannot be made */
    snprintf(cmd, sizeof cmd, "touch %s/file && %s run paper-fast --no-frames -o %s/file/sub --quiet", dir, bin(),
             dir);
    cr_assert_eq(sh(cmd, out, sizeof out, err, sizeof err), 1, "%s", err);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

/* SIGTERM (a scheduler's stop) and SIGHUP stop a run like SIGINT does, with
 * exit status 128 + the signal and run.txt naming the interruption. */
static void stop_with(int sig)
{
    char dir[] = "/tmp/buckle-fd-XXXXXX", path[600];
    cr_assert(mkdtemp(dir));
    pid_t pid = fork();
    cr_assert_neq(pid, -1);
    if (pid == 0) {
        freopen("/dev/null", "w", stderr);
        execl(bin(), bin(), "run", "paper-slow", "--set", "output.fps=5000", "--set", "filament.N=300", "--no-frames",
              "-o", dir, "--quiet", (char *)NULL);
        _exit(99);
    }
    usleep(700000);
    kill(pid, sig);
    int st;
    waitpid(pid, &st, 0);
    cr_assert(WIFEXITED(st), "buckle did not exit by itself on signal %d", sig);
    cr_assert_eq(WEXITSTATUS(st), 128 + sig, "exit status %d", WEXITSTATUS(st));
    snprintf(path, sizeof path, "%s/run.txt", dir);
    FILE *f = fopen(path, "r");
    cr_assert(f);
    size_t n = fread(out, 1, sizeof out - 1, f);
    out[n] = 0;
    fclose(f);
    cr_assert(strstr(out, "interrupted"), "run.txt records it");
    char cmd[700];
    snprintf(cmd, sizeof cmd, "test -z \"$(find %s -name '*.tmp')\"", dir);
    cr_assert_eq(system(cmd), 0, "no .tmp left behind");
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

Test(frontdoor, sigterm_and_sighup_stop_cleanly)
{
    stop_with(SIGTERM);
    stop_with(SIGHUP);
}
