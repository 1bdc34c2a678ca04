/* Tests of the command line: bad input gives file:line and exit status 2,
 * runs are byte-identical, and outputs carry unit headers. The binary is
 * the sanitized build named by BUCKLE_BIN (set by make test). */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support_files.h"
#include "support_cli.h"


/* Runs a shell command; returns its exit status and its stderr in err. */
static int sh(const char *cmd, char *err, size_t len)
{
    char full[4096], path[] = "/tmp/buckle-cli-XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    snprintf(full, sizeof full, "%s 2>%s >/dev/null", cmd, path);
    int st = system(full);
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(err, 1, len - 1, f) : 0;
    err[n] = 0;
    if (f) fclose(f);
    remove(path);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void expect_bad(const char *ini, const char *needle)
{
    char dir[] = "/tmp/buckle-bad-XXXXXX", path[256], cmd[1024], err[4096];
    cr_assert(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/scene.ini", dir);
    support_write(path, ini);
    snprintf(cmd, sizeof cmd, "%s run %s -o %s/out --quiet", bin(), path, dir);
    int st = sh(cmd, err, sizeof err);
    cr_assert_eq(st, 2, "exit status %d for %s (stderr: %s)", st, needle, err);
    cr_assert(strstr(err, needle), "expected \"%s\" in: %s", needle, err);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

Test(cli, bad_input_names_file_and_line)
{
    expect_bad("[filament]\nN = 150\nfoo = 3\n", "scene.ini:3: unknown key \"foo\"");
    expect_bad("[filament]\nN = abc\n", "scene.ini:2: filament.N must be an integer");
    expect_bad("[filament]\n\nN = 3\n", "scene.ini:3: filament.N must be between 4");
    expect_bad("[filament]\nL = -2 cm\n", "scene.ini:2: filament.L must be between");
    expect_bad("[filament]\nE = 2.5 furlongs\n", "scene.ini:2: filament.E: unknown unit \"furlongs\"");
    expect_bad("[filament]\nE = 2.5 cm\n", "scene.ini:2: filament.E: unit \"cm\" measures m");
    expect_bad("[filament]\nc = nan\n", "scene.ini:2: filament.c: number out of range or not finite");
    expect_bad("[integrator]\nmethod = euler\n", "scene.ini:2: unknown integrator \"euler\"");
    expect_bad("[protocol]\nstop_disp = 30 cm\n", "scene.ini:2: stop_disp = 0.3 m is not shorter than the filament");
}

Test(cli, unknown_preset_and_set_errors)
{
    char cmd[1024], err[4096];
    snprintf(cmd, sizeof cmd, "%s run no-such-scene --quiet", bin());
    cr_assert_eq(sh(cmd, err, sizeof err), 2);
    cr_assert(strstr(err, "no-such-scene: cannot open scene file"), "%s", err);
    snprintf(cmd, sizeof cmd, "%s run paper-fast --set filament.Q=1 --quiet", bin());
    cr_assert_eq(sh(cmd, err, sizeof err), 2);
    cr_assert(strstr(err, "unknown key filament.Q"), "%s", err);
}

Test(cli, runs_are_byte_identical_and_have_unit_headers)
{
    char dir[] = "/tmp/buckle-det-XXXXXX", cmd[1024], err[4096];
    cr_assert(mkdtemp(dir));
    for (int k = 0; k < 2; k++) {
        snprintf(cmd, sizeof cmd, "%s run paper-fast --set protocol.t_end=0.1 --set output.shapes_at=0.0625 --set filament.N=60 -o %s/r%d --quiet",
                 bin(), dir, k);
        cr_assert_eq(sh(cmd, err, sizeof err), 0, "%s", err);
    }
    const char *files[] = {"forces.csv", "kappa.csv", "shapes/shape_t000000.062500000.csv"};
    for (int i = 0; i < 3; i++) {
        char a[512], b[512];
        size_t na, nb;
        snprintf(a, sizeof a, "%s/r0/%s", dir, files[i]);
        snprintf(b, sizeof b, "%s/r1/%s", dir, files[i]);
        char *x = support_slurp(a, &na), *y = support_slurp(b, &nb);
        cr_assert(na == nb && memcmp(x, y, na) == 0, "%s differs between runs", files[i]);
        if (i == 0) cr_assert(strstr(x, "t_s,disp_m,F0x_N"), "forces.csv header");
        if (i == 2) cr_assert(strstr(x, "s_m,x_m,y_m,tension_N"), "shape header");
        free(x);
        free(y);
    }
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

Test(cli, failed_run_keeps_whole_outputs_and_exits_1)
{
    char dir[] = "/tmp/buckle-fail-XXXXXX", cmd[1024], err[4096], path[512];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s run paper-fast --no-frames --set integrator.max_steps=40 -o %s", bin(), dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 1, "%s", err);
    cr_assert(strstr(err, "step budget of 40 steps exhausted"), "%s", err);
    snprintf(path, sizeof path, "%s/forces.csv", dir);
    size_t n;
    char *text = support_slurp(path, &n);
    /* whole: a header, at least one row, and every line complete with 11 fields */
    cr_assert_gt(n, 0);
    cr_assert_eq(text[n - 1], '\n', "last line is complete");
    int lines = 0;
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n"), lines++) {
        int commas = 0;
        for (char *c = line; *c; c++) commas += *c == ',';
        cr_assert_eq(commas, 10, "line %d has %d fields", lines + 1, commas + 1);
    }
    cr_assert_gt(lines, 1);
    free(text);
    /* and the summary counts the rows written, not the outputs planned */
    char want[64];
    snprintf(want, sizeof want, "stopped: %d of 161 outputs in", lines - 1);
    cr_expect(strstr(err, want), "expected \"%s\" in: %s", want, err);
    snprintf(path, sizeof path, "%s/run.txt", dir);
    text = support_slurp(path, &n);
    cr_assert(strstr(text, "; status: run failed (step budget exhausted)"), "run.txt records the failure");
    free(text);
    snprintf(path, sizeof path, "%s/forces.csv.tmp", dir);
    cr_assert_neq(access(path, F_OK), 0, "no temporary file left behind");
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

Test(cli, sigint_stops_cleanly_with_whole_files)
{
    char dir[] = "/tmp/buckle-int-XXXXXX", path[512];
    cr_assert(mkdtemp(dir));
    pid_t pid = fork();
    cr_assert_neq(pid, -1);
    if (pid == 0) {
        freopen("/dev/null", "w", stderr);
        execl(bin(), bin(), "run", "paper-slow", "--set", "output.fps=5000", "--set", "frames.max_frames=300000",
              "--set", "filament.N=300", "-o", dir, "--quiet", (char *)NULL);
        _exit(99);
    }
    /* the handler is installed before the run opens forces.csv.tmp: on a
     * loaded machine a fixed delay could land before it, and SIGINT's
     * default action then kills the process (seen under make test) */
    char tmp[600];
    snprintf(tmp, sizeof tmp, "%s/forces.csv.tmp", dir);
    for (int i = 0; i < 3000 && access(tmp, F_OK) != 0; i++) usleep(10000);
    usleep(200000);
    kill(pid, SIGINT);
    int st;
    waitpid(pid, &st, 0);
    cr_assert(WIFEXITED(st), "buckle did not exit by itself");
    cr_assert_eq(WEXITSTATUS(st), 130, "exit status %d", WEXITSTATUS(st));
    snprintf(path, sizeof path, "%s/forces.csv", dir);
    size_t n;
    char *text = support_slurp(path, &n);
    cr_assert_gt(n, 0);
    cr_assert_eq(text[n - 1], '\n', "the last row is complete");
    free(text);
    snprintf(path, sizeof path, "%s/run.txt", dir);
    text = support_slurp(path, &n);
    cr_assert(strstr(text, "interrupted"), "run.txt records the interruption");
    free(text);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

Test(cli, figures_command_writes_fig1)
{
    char dir[] = "/tmp/buckle-fig-XXXXXX", cmd[1024], err[4096], path[512];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s figures --fig 1 --format svg -o %s", bin(), dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 0, "%s", err);
    snprintf(path, sizeof path, "%s/fig1.svg", dir);
    size_t n;
    char *text = support_slurp(path, &n);
    cr_assert(strstr(text, "<svg"), "fig1.svg is an SVG");
    free(text);
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

Test(cli, movie_without_ffmpeg_fails_before_simulating)
{
    char dir[] = "/tmp/buckle-mov-XXXXXX", cmd[1024], err[4096], path[512];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "PATH=/nonexistent %s run paper-fast --movie %s/m.mp4 -o %s/run --quiet", bin(), dir, dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 2, "%s", err);
    cr_assert(strstr(err, "ffmpeg was not found"), "%s", err);
    snprintf(path, sizeof path, "%s/run/forces.csv", dir);
    cr_assert_neq(access(path, F_OK), 0, "nothing was simulated");
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

Test(cli, movie_has_every_frame)
{
    if (system("ffmpeg -version >/dev/null 2>&1 && ffprobe -version >/dev/null 2>&1") != 0)
        cr_skip_test("ffmpeg is not installed");
    char dir[] = "/tmp/buckle-mov-XXXXXX", cmd[1024], err[4096], path[512];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set protocol.t_end=0.1 --set output.shapes_at=0.0625 --set filament.N=40 "
             "--movie %s/m.mp4 --set frames.movie_only=true -o %s/run --quiet", bin(), dir, dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 0, "%s", err);
    /* 0.1 s at 60 frames/s: frames at 0, 1/60, ..., 6/60 */
    snprintf(cmd, sizeof cmd, "ffprobe -v error -count_frames -show_entries stream=nb_read_frames,width,height "
             "-of csv=p=0 %s/m.mp4 > %s/probe.txt", dir, dir);
    cr_assert_eq(system(cmd), 0);
    snprintf(path, sizeof path, "%s/probe.txt", dir);
    size_t n;
    char *text = support_slurp(path, &n);
    cr_assert(strstr(text, "586,278,7"), "probe: %s", text);
    free(text);
    snprintf(path, sizeof path, "%s/run/frames/frame_00001.png", dir);
    cr_assert_neq(access(path, F_OK), 0, "movie_only writes no PNGs");
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}
