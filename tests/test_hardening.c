/* test_hardening: bad input that used to be accepted silently (issue 12):
 * initial-shape CSVs of the wrong length or origin, NaN in a run folder
 * read by `buckle figures`, physically absurd scenes and requests. Each
 * must stop with exit status 2 and a message naming the file (and line) or
 * the key. The binary is BUCKLE_BIN (the sanitized build, set by make test). */
#include <criterion/criterion.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support_cli.h"


static char dir[64];

static void setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/bk_test_hard_XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
}

static void teardown(void)
{
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) cr_log_warn("cannot remove %s", dir);
}

TestSuite(hardening, .init = setup, .fini = teardown);

/* Runs a shell command; returns its exit status and its stderr in err. */
static int sh(const char *cmd, char *err, size_t len)
{
    char full[4096], path[128];
    snprintf(path, sizeof path, "%s/stderr.txt", dir);
    snprintf(full, sizeof full, "%s 2>%s >/dev/null", cmd, path);
    int st = system(full);
    FILE *f = fopen(path, "r");
    size_t n = f ? fread(err, 1, len - 1, f) : 0;
    err[n] = 0;
    if (f) fclose(f);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* A polyline along y = a sin(pi x / X) sampled at n points, from (x0, y0). */
static void write_shape(const char *name, double x0, double y0, double X, double a, int n, int retrace)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f);
    fprintf(f, "x_m,y_m\n");
    for (int i = 0; i < n; i++) {
        double x = X * i / (n - 1);
        fprintf(f, "%.12g,%.12g\n", x0 + x, y0 + a * sin(M_PI * x / X));
    }
    if (retrace) /* back along itself to the middle */
        for (int i = n - 2; i >= 0; i--) fprintf(f, "%.12g,%.12g\n", X * i / (n - 1), 0.0);
    fclose(f);
}

static int run_shape(const char *name, char *err, size_t len)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set initial.shape=csv --set initial.csv=%s/%s --set protocol.t_end=0.01 "
             "--set output.shapes_at= --set filament.N=20 --no-frames -o %s/out --quiet",
             bin(), dir, name, dir);
    return sh(cmd, err, len);
}

Test(hardening, shape_csv_of_the_wrong_length_is_bad_input)
{
    char err[4096], path[256];
    write_shape("short.csv", 0, 0, 0.2, 0, 11, 0); /* a straight 0.2 m line, L = 0.29 m */
    cr_assert_eq(run_shape("short.csv", err, sizeof err), 2, "%s", err);
    cr_assert(strstr(err, "short.csv: the polyline is 0.2 m long, but filament.L = 0.29 m"), "%s", err);
    snprintf(path, sizeof path, "%s/out/forces.csv", dir);
    cr_assert_neq(access(path, F_OK), 0, "nothing was simulated");
    write_shape("long.csv", 0, 0, 5.8, 0, 11, 0);
    cr_assert_eq(run_shape("long.csv", err, sizeof err), 2, "%s", err);
    cr_assert(strstr(err, "long.csv: the polyline is 5.8 m long"), "%s", err);
    /* within 1 %: 0.2915 m */
    write_shape("ok.csv", 0, 0, 0.2915, 0, 11, 0);
    cr_assert_eq(run_shape("ok.csv", err, sizeof err), 0, "%s", err);
}

Test(hardening, shape_csv_must_start_at_the_clamp_and_not_retrace)
{
    char err[4096];
    write_shape("off.csv", 0.1, 0.1, 0.29, 0, 11, 0);
    cr_assert_eq(run_shape("off.csv", err, sizeof err), 2, "%s", err);
    cr_assert(strstr(err, "off.csv: the shape starts at (0.1, 0.1) m, not at the fixed clamp"), "%s", err);
    /* 0.145 m out and 0.145 m back along itself: 0.29 m long, but folded */
    write_shape("back.csv", 0, 0, 0.145, 0, 11, 1);
    cr_assert_eq(run_shape("back.csv", err, sizeof err), 2, "%s", err);
    cr_assert(strstr(err, "back.csv: the polyline turns back on itself at point 11 (0.145, 0) m"), "%s", err);
    char path[256];
    snprintf(path, sizeof path, "%s/nan.csv", dir);
    FILE *f = fopen(path, "w");
    fprintf(f, "x_m,y_m\n0,0\nnan,0\n0.29,0\n");
    fclose(f);
    cr_assert_eq(run_shape("nan.csv", err, sizeof err), 2, "%s", err);
    cr_assert(strstr(err, "nan.csv:3: column x_m (field 1) must be a finite number, got \"nan\""), "%s", err);
}

/* Replaces the first occurrence of `from` after the header of a file;
 * returns the line number of the edit (the line after the \n in from). */
static int edit_after_header(const char *path, const char *from, const char *to)
{
    FILE *f = fopen(path, "r");
    cr_assert_not_null(f, "%s", path);
    static char buf[1 << 20];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    buf[n] = 0;
    fclose(f);
    char *body = strchr(buf, '\n');
    cr_assert_not_null(body);
    char *hit = strstr(body, from);
    cr_assert_not_null(hit, "no \"%s\" in %s", from, path);
    f = fopen(path, "w");
    fwrite(buf, 1, (size_t)(hit - buf), f);
    fputs(to, f);
    fputs(hit + strlen(from), f);
    fclose(f);
    int line = 2;
    for (char *p = buf; p < hit; p++) line += *p == '\n';
    return line;
}

Test(hardening, figures_refuse_nan_in_forces)
{
    char cmd[1024], err[4096], path[256];
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set protocol.t_end=0.05 --set filament.N=20 --set output.shapes_at=0.05 --no-frames "
             "-o %s/run --quiet", bin(), dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 0, "%s", err);
    snprintf(cmd, sizeof cmd, "%s figures %s/run --fig 4 --format svg -o %s/fig", bin(), dir, dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 0, "the untouched run draws: %s", err);
    snprintf(path, sizeof path, "%s/run/forces.csv", dir);
    int line = edit_after_header(path, "\n0.0166666667,", "\nnan,"); /* the time of frame 1 */
    cr_assert_eq(sh(cmd, err, sizeof err), 2, "%s", err);
    char want[128];
    snprintf(want, sizeof want, "forces.csv:%d: column t_s (field 1) must be a finite number, got \"nan\"", line);
    cr_assert(strstr(err, want), "expected %s in: %s", want, err);
}

/* Runs `buckle ARGS` and expects exit status `want` with `needle` in stderr. */
static void expect(const char *args, int want, const char *needle)
{
    char cmd[2048], err[4096];
    snprintf(cmd, sizeof cmd, "%s %s -o %s/lim --quiet", bin(), args, dir);
    int st = sh(cmd, err, sizeof err);
    cr_assert_eq(st, want, "exit status %d for %s (stderr: %s)", st, args, err);
    cr_assert(strstr(err, needle), "expected \"%s\" for %s in: %s", needle, args, err);
}

Test(hardening, absurd_loads_are_refused_before_the_run)
{
    /* EA = 2.5 GPa * 4 mm * 100 um = 1000 N; P_c = 4 pi^2 EI / L^2 = 3.912e-4 N */
    expect("run paper-fast --set protocol.kind=load --set protocol.load_ratio=1e9", 2,
           "--set protocol.load_ratio: a load of 3.912e+05 N is 391 EA (EA = 1000 N)");
    expect("run paper-fast --set protocol.kind=load --set protocol.load=-1e9N", 2,
           "--set protocol.load: a load of -1e+09 N is 1e+06 EA");
    /* within 10 % EA but far beyond buckling: the filament folds through the clamp; the run stops */
    expect("run paper-fast --set protocol.kind=load --set protocol.load_ratio=1e4 --set filament.N=40 "
           "--set output.shapes_at= --set protocol.t_end=0.2 --no-frames", 1,
           "the moving end reached the fixed clamp at t = ");
}

Test(hardening, requests_over_the_documented_limits_are_refused)
{
    expect("run paper-slow --set output.fps=1e5 --no-frames", 2,
           "--set output.fps: t_end * fps = 40 s * 1e+05/s makes 4e+06 output rows, over output.max_rows = 1000000");
    expect("run paper-fast --set frames.slowmo=1e6", 2,
           "--set frames.slowmo: t_end * fps * slowmo makes 6e+07 frames, over frames.max_frames = 100000");
    expect("run paper-fast --set render.zoom=8 --set render.width=2048 --set render.height=2048", 2,
           "--set render.zoom: frames of 16384 x 16384 px (render.width * render.height * zoom^2) are over "
           "frames.max_pixels = 64000000");
    expect("run paper-fast --set integrator.method=gsl-rk8pd --no-frames", 2,
           "--set integrator.method: gsl-rk8pd is an explicit stepper");
    expect("run paper-fast --set integrator.method=gsl-rkf45 --no-frames", 2, "set integrator.wall_cap");
    expect("ensemble paper-fast --members 99999999999999999999", 2, "must be an integer from 1 to 1000000");
    expect("ensemble paper-fast --members 1000001", 2, "must be an integer from 1 to 1000000");
}

Test(hardening, limits_can_be_raised)
{
    /* the same requests, told: 2 frames of 2048 x 2048 px are rendered, gsl-rk8pd runs under a cap */
    expect("run paper-fast --set render.zoom=2 --set render.width=1024 --set render.height=1024 "
           "--set frames.max_pixels=4194303 --frames-at 0,0.01 --set protocol.t_end=0.01 --set output.shapes_at=",
           2, "over frames.max_pixels = 4194303");
    char cmd[2048], err[4096];
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set render.zoom=2 --set render.width=1024 --set render.height=1024 "
             "--set frames.max_pixels=4194304 --frames-at 0,0.01 --set protocol.t_end=0.01 --set output.shapes_at= "
             "--set filament.N=20 -o %s/big --quiet", bin(), dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 0, "%s", err);
    snprintf(cmd, sizeof cmd,
             "%s run paper-fast --set integrator.method=gsl-rk8pd --set integrator.wall_cap=60 --set filament.N=20 "
             "--set protocol.t_end=0.001 --set output.shapes_at= --no-frames -o %s/rk8 --quiet", bin(), dir);
    cr_assert_eq(sh(cmd, err, sizeof err), 0, "%s", err);
}
