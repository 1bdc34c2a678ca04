/* test_track_cli: `buckle track` end to end, in-process through
 * bk_cmd_track: synthetic 16-bit frames with a times file and a moving
 * clamp go in; the per-frame CSVs must hold the generator's centre-line and
 * tracked.csv the clamp positions and piston speed. Bad input exits 2. */
#include <criterion/criterion.h>
#include <criterion/redirect.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli/commands.h"
#include "support_capture.h"
#include "support_frames.h"

static char tmpdir[64];

static void make_tmpdir(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/bk_test_trackcli_XXXXXX");
    cr_assert_not_null(mkdtemp(tmpdir));
}

static void remove_tmpdir(void)
{
    bk_sf_rmtree(tmpdir);
}

static double bump(double x, const void *ctx)
{
    const double *A = ctx;
    return *A * (1 - cos(2 * M_PI * x / 29.0)) / 2;
}

/* What the last run_track printed (captured, so the suite stays quiet). */
static char *last_output;

static int run_track(int n, const char **args)
{
    char *argv[16];
    argv[0] = "track";
    for (int i = 0; i < n; i++)
        argv[i + 1] = (char *)args[i];
    argv[n + 1] = NULL;
    capture cap;
    capture_begin(&cap);
    int rc = bk_cmd_track(n + 1, argv);
    free(last_output);
    last_output = capture_end(&cap);
    return rc;
}

enum { NF = 3 };

Test(track_cli, frames_in_csvs_out, .init = make_tmpdir, .fini = remove_tmpdir)
{
    char frames[128], out[128], path[256];
    snprintf(frames, sizeof frames, "%s/frames", tmpdir);
    snprintf(out, sizeof out, "%s/out", tmpdir);
    cr_assert_eq(mkdir(frames, 0777), 0);
    static double truth[NF][586];
    unsigned char vis[586];
    double A = 1.0, end_col[NF];
    const double dt = 1.0 / 70, v_cm_s = 3.0;
    for (int k = 0; k < NF; k++) {
        bk_sf_params sp;
        bk_sf_defaults(&sp);
        A = 0.5 + 0.25 * k;
        sp.curve = bump;
        sp.ctx = &A;
        sp.x_end_cm = 29.0 - v_cm_s * dt * k;
        sp.seed = 40 + (unsigned long)k;
        bk_image img;
        cr_assert_eq(bk_sf_render(&sp, &img, truth[k], vis), 0);
        double er;
        bk_sf_moving_end(&sp, &end_col[k], &er);
        /* 16-bit grey files: the reader's other depth. */
        uint16_t *g = malloc(586 * 278 * sizeof *g);
        for (int i = 0; i < 586 * 278; i++)
            g[i] = (uint16_t)lround(img.lum[i] * 65535.0);
        snprintf(path, sizeof path, "%s/cam_%02d.png", frames, k);
        bk_err err;
        cr_assert_eq(bk_png_write_grey16(path, g, 586, 278, NULL, NULL, 0, &err), 0, "%s", err.msg);
        free(g);
        bk_image_free(&img);
    }
    snprintf(path, sizeof path, "%s/calib.ini", tmpdir);
    FILE *f = fopen(path, "w");
    fprintf(f, "[camera]\nclamp_col = 62.3413\nclamp_row = 138.5\nfps = 70\n");
    fclose(f);
    const char *args[] = {"--camera", frames, "--calib", path, "-o", out};
    cr_assert_eq(run_track(6, args), 0);

    /* Per-frame shapes against the generator's centre-line. */
    for (int k = 0; k < NF; k++) {
        snprintf(path, sizeof path, "%s/tracked/frame_%05d.csv", out, k);
        f = fopen(path, "r");
        cr_assert_not_null(f, "missing %s", path);
        char line[256];
        cr_assert_not_null(fgets(line, sizeof line, f));
        cr_expect_str_eq(line, "x_px,y_px,x_cm,y_cm,visible,y_smooth_cm,y_col_px\n");
        double s2 = 0;
        int n = 0;
        while (fgets(line, sizeof line, f)) {
            int col, v;
            double y, xc, yc;
            cr_assert_eq(sscanf(line, "%d,%lf,%lf,%lf,%d", &col, &y, &xc, &yc, &v), 5, "%s", line);
            if (!v)
                continue;
            s2 += (y - truth[k][col]) * (y - truth[k][col]);
            /* cm with y up: row 138.5 - y_cm / 0.063 */
            cr_expect_float_eq(yc, (138.5 - y) * 0.063, 1e-6);
            n++;
        }
        fclose(f);
        cr_expect_gt(n, 440, "frame %d: %d tracked columns", k, n);
        cr_expect_leq(sqrt(s2 / n), 0.1, "frame %d: rms %.4f px", k, sqrt(s2 / n));
    }

    /* tracked.csv: clamp positions, times from fps, piston speed. */
    snprintf(path, sizeof path, "%s/tracked.csv", out);
    f = fopen(path, "r");
    cr_assert_not_null(f);
    char line[1024];
    cr_assert_not_null(fgets(line, sizeof line, f));
    cr_expect_eq(strncmp(line, "frame,t_s,clamp_x_px,clamp_y_px,clamp_x_cm,piston_v_cm_s,kappaL", 63), 0,
                 "%s", line);
    for (int k = 0; k < NF; k++) {
        cr_assert_not_null(fgets(line, sizeof line, f));
        int fr;
        double t, cx, cy, cxcm, v, kl;
        cr_assert_eq(sscanf(line, "%d,%lf,%lf,%lf,%lf,%lf,%lf", &fr, &t, &cx, &cy, &cxcm, &v, &kl), 7);
        cr_expect_eq(fr, k);
        cr_expect_float_eq(t, k * dt, 1e-9);
        cr_expect_lt(fabs(cx - end_col[k]), 0.3, "frame %d: clamp %.3f, truth %.3f", k, cx, end_col[k]);
        cr_expect_lt(fabs(v - v_cm_s), 0.15 * v_cm_s, "frame %d: piston %.3f cm/s", k, v);
        /* One bump, two inflections: kappa L = pi L / (L/2) = 2 pi. */
        cr_expect_lt(fabs(kl - 2 * M_PI), 0.06 * 2 * M_PI, "frame %d: kappaL %.3f", k, kl);
    }
    fclose(f);
    snprintf(path, sizeof path, "%s/kappa_smoothing.csv", out);
    f = fopen(path, "r");
    cr_expect_not_null(f);
    if (f)
        fclose(f);
}

Test(track_cli, bad_input_exits_2, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const char *none[] = {"-o", tmpdir};
    cr_expect_eq(run_track(2, none), 2, "--camera is required");
    cr_expect(strstr(last_output, "--camera REC is required"), "%s", last_output);
    const char *missing[] = {"--camera", "/nonexistent/frames"};
    cr_expect_eq(run_track(2, missing), 2);
    cr_expect(strstr(last_output, "/nonexistent/frames"), "%s", last_output);
    char path[256];
    snprintf(path, sizeof path, "%s/broken.png", tmpdir);
    FILE *f = fopen(path, "wb");
    fputs("\x89PNG\r\n\x1a\n\0\0\0\rIHDR", f);
    fclose(f);
    char out[128];
    snprintf(out, sizeof out, "%s/o", tmpdir);
    const char *broken[] = {"--camera", path, "-o", out};
    cr_expect_eq(run_track(4, broken), 2, "a truncated PNG is bad input");
    const char *badset[] = {"--camera", tmpdir, "--set", "camera.mm_per_px=-1"};
    cr_expect_eq(run_track(4, badset), 2);
    cr_expect(strstr(last_output, "camera.mm_per_px must be between"), "%s", last_output);
    const char *badseed[] = {"--camera", tmpdir, "--seed", "1,2;3"};
    cr_expect_eq(run_track(4, badseed), 2);
    cr_expect(strstr(last_output, "--seed: expected x,y"), "%s", last_output);
    cr_redirect_stdout(); /* keep the usage text out of the test log */
    const char *help[] = {"--help"};
    cr_expect_eq(run_track(1, help), 0);
}

/* Counts the data rows of a CSV and copies the last one into last. */
static int csv_rows(const char *path, char *last, size_t len)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return -1;
    char line[1024];
    int n = -1; /* the header */
    while (fgets(line, sizeof line, f)) {
        n++;
        snprintf(last, len, "%s", line);
    }
    fclose(f);
    return n;
}

/* Four frames, the third one bright (the others dark, as calibrated): the
 * run stops there with exit 1 and the cause, leaving whole outputs for
 * frames 0..2 and the reason in track.txt; with --keep-going it tracks all
 * four, marks the third in tracked.csv and says so in its summary line. */
Test(track_cli, low_coverage_stops_or_is_marked, .init = make_tmpdir, .fini = remove_tmpdir)
{
    char frames[128], out[128], path[256], last[1024];
    snprintf(frames, sizeof frames, "%s/frames", tmpdir);
    cr_assert_eq(mkdir(frames, 0777), 0);
    double A = 0.8;
    for (int k = 0; k < 4; k++) {
        bk_sf_params sp;
        bk_sf_defaults(&sp);
        sp.curve = bump;
        sp.ctx = &A;
        sp.seed = 60 + (unsigned long)k;
        if (k == 2) {
            sp.bright = 1;
            sp.bg = 60;
        }
        snprintf(path, sizeof path, "%s/cam_%02d.png", frames, k);
        char why[300];
        cr_assert_eq(bk_sf_write_png16(&sp, path, why, sizeof why), 0, "%s", why);
    }
    char ini[256];
    snprintf(ini, sizeof ini, "%s/calib.ini", tmpdir);
    FILE *f = fopen(ini, "w");
    fprintf(f, "[camera]\nclamp_col = 62.3413\nclamp_row = 138.5\nfps = 50\n");
    fclose(f);

    snprintf(out, sizeof out, "%s/stop", tmpdir);
    const char *args[] = {"--camera", frames, "--calib", ini, "-o", out};
    cr_expect_eq(run_track(6, args), 1, "a low-coverage frame fails the run: %s", last_output);
    cr_log_info("%s", last_output);
    cr_expect_not_null(strstr(last_output, "frame 2 ("), "names the frame: %s", last_output);
    cr_expect_not_null(strstr(last_output, "cam_02.png"), "names the file: %s", last_output);
    cr_expect_not_null(strstr(last_output, "likely cause: polarity"), "%s", last_output);
    snprintf(path, sizeof path, "%s/tracked.csv", out);
    cr_expect_eq(csv_rows(path, last, sizeof last), 3, "frames 0..2 in tracked.csv");
    cr_expect_not_null(strstr(last, ",low_coverage,"), "frame 2 marked: %s", last);
    snprintf(path, sizeof path, "%s/kappa_smoothing.csv", out);
    cr_expect_gt(csv_rows(path, last, sizeof last), 0, "kappa_smoothing.csv kept whole");
    snprintf(path, sizeof path, "%s/tracked/frame_00002.csv", out);
    struct stat st;
    cr_expect_eq(stat(path, &st), 0, "frame 2's shape written");
    snprintf(path, sizeof path, "%s/tracked/frame_00003.csv", out);
    cr_expect_neq(stat(path, &st), 0, "frame 3 not tracked");
    snprintf(path, sizeof path, "%s/track.txt", out);
    f = fopen(path, "r");
    cr_assert_not_null(f, "track.txt written");
    char text[8192];
    size_t got = fread(text, 1, sizeof text - 1, f);
    text[got] = 0;
    fclose(f);
    cr_expect_not_null(strstr(text, "# stopped: frame 2"), "the reason in track.txt");
    cr_expect_not_null(strstr(text, "polarity"), "the cause in track.txt");

    snprintf(out, sizeof out, "%s/go", tmpdir);
    const char *go[] = {"--camera", frames, "--calib", ini, "--keep-going", "-o", out};
    cr_expect_eq(run_track(7, go), 0, "%s", last_output);
    cr_expect_not_null(strstr(last_output, "1 frame below track.min_coverage"), "%s", last_output);
    cr_expect_not_null(strstr(last_output, "warning"), "a warning per low frame: %s", last_output);
    snprintf(path, sizeof path, "%s/tracked.csv", out);
    cr_expect_eq(csv_rows(path, last, sizeof last), 4);
    cr_expect_not_null(strstr(last, ",ok,"), "frame 3 tracked again: %s", last);
    f = fopen(path, "r");
    int low = 0;
    while (fgets(text, sizeof text, f))
        low += strstr(text, ",low_coverage,") != NULL && strncmp(text, "2,", 2) == 0;
    fclose(f);
    cr_expect_eq(low, 1, "frame 2 marked low_coverage");

    /* compare and fit-drag track the same frames: they stop at frame 2 too,
     * rather than compare or fit against a curve of a few columns, with
     * track's exit status 1 (a tracking failure, not bad input: 2) */
    snprintf(out, sizeof out, "%s/cmp", tmpdir);
    char *cmp[] = {"compare", "paper-slow", "--camera", frames, "--calib", ini, "--no-frames", "-o", out, NULL};
    char *fit[] = {"fit-drag", "paper-slow", "--camera", frames, "--calib", ini, "--from", "0", "-o", out, NULL};
    for (int i = 0; i < 2; i++) {
        capture cap;
        capture_begin(&cap);
        int rc = i == 0 ? bk_cmd_compare(9, cmp) : bk_cmd_fit_drag(10, fit);
        free(last_output);
        last_output = capture_end(&cap);
        cr_expect_eq(rc, 1, "%s exits %d: %s", i ? "fit-drag" : "compare", rc,
                     last_output);
        cr_expect_not_null(strstr(last_output, "frame 2"), "%s", last_output);
        cr_expect_not_null(strstr(last_output, "below track.min_coverage"), "%s", last_output);
        cr_expect_not_null(strstr(last_output, "likely cause: polarity"), "%s", last_output);
    }
}

/* A seed the first frame cannot hold (pixels of another camera, or lengths
 * in cm) used to be cut to the frame's columns, or dropped, without a word;
 * it is bad input now. Neither it nor a seed whose columns do not increase
 * leaves the folder -o named. */
Test(track_cli, a_seed_off_the_frame_is_refused_and_leaves_no_folder, .init = make_tmpdir,
     .fini = remove_tmpdir)
{
    char frames[128], out[128], path[256], ini[256];
    snprintf(frames, sizeof frames, "%s/frames", tmpdir);
    cr_assert_eq(mkdir(frames, 0777), 0);
    double A = 0.8;
    bk_sf_params sp;
    bk_sf_defaults(&sp);
    sp.curve = bump;
    sp.ctx = &A;
    snprintf(path, sizeof path, "%s/cam_00.png", frames);
    char why[300];
    cr_assert_eq(bk_sf_write_png16(&sp, path, why, sizeof why), 0, "%s", why);
    snprintf(ini, sizeof ini, "%s/calib.ini", tmpdir);
    FILE *f = fopen(ini, "w");
    fprintf(f, "[camera]\nclamp_col = 62.3413\nclamp_row = 138.5\nfps = 50\n");
    fclose(f);
    snprintf(out, sizeof out, "%s/new/deeper", tmpdir);
    struct {
        const char *seed, *needle;
    } cases[] = {
        {"100,139;586,139", "seed point 2 (586, 139) px lies outside the first frame, 586 x 278 px"},
        {"-1,139;300,139", "seed point 1 (-1, 139) px"},
        {"100,139;300,278", "seed point 2 (300, 278) px"},
        {"300,139;100,139", "seed columns must increase (point 2)"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        const char *args[] = {"--camera", frames, "--calib", ini, "--seed", cases[i].seed, "-o", out};
        cr_expect_eq(run_track(8, args), 2, "case %zu: %s", i, last_output);
        cr_expect(strstr(last_output, cases[i].needle), "case %zu: expected \"%s\" in: %s", i, cases[i].needle,
                  last_output);
        snprintf(path, sizeof path, "%s/new", tmpdir);
        cr_expect_neq(access(path, F_OK), 0, "case %zu: %s was made and left", i, path);
    }
    /* the frame's own corners are on it */
    const char *edge[] = {"--camera", frames, "--calib", ini, "--seed", "0,139;585,139", "-o", out};
    cr_expect_eq(run_track(8, edge), 0, "%s", last_output);
}
