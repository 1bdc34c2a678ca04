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

static const char *bin(void)
{
    const char *b = getenv("BUCKLE_BIN");
    if (!b) cr_skip_test("BUCKLE_BIN is not set (run through make test)");
    return b;
}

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
