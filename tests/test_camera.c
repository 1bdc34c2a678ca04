/* test_camera: calibration defaults and INI loading, the pixel <-> cm
 * mapping against the shared frames' published clamp positions, and frame
 * sequences with and without a times file. */
#include <criterion/criterion.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "camera/camera.h"
#include "io/png.h"
#include "support_capture.h"
#include "support_files.h"
#include "support_frames.h"

static char tmpdir[64];

static void make_tmpdir(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/bk_test_camera_XXXXXX");
    cr_assert_not_null(mkdtemp(tmpdir));
}

static void remove_tmpdir(void)
{
    bk_sf_rmtree(tmpdir);
}

static void write_text(const char *name, const char *text)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    support_write(path, text);
}

Test(camera, defaults_are_the_papers)
{
    bk_camera_calib c;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0, "%s", err.msg);
    cr_expect_float_eq(c.mm_per_px, 0.63, 1e-12);
    cr_expect_float_eq(c.fps, 0.0, 1e-12, "unset: times come from a times file or the video");
    cr_expect_eq(c.polarity, BK_POLARITY_AUTO, "found on each recording's first frame");
    cr_expect_lt(c.clamp_col_px, 0, "clamp unset by default: detected");
    cr_expect_eq((size_t)c.max_pixels, bk_png_max_pixels(), "the same frame limit as io/png's");
    cr_expect_float_eq(c.clamp_insertion_m, 0.0, 1e-15, "clamp points at the edges by default");
    cr_expect_lt(c.edge_fixed_col_px, 0, "edges unknown by default");
}

Test(camera, ini_section_with_units_and_errors, .init = make_tmpdir, .fini = remove_tmpdir)
{
    write_text("calib.ini", "[filament]\nE = 3 GPa\n\n[camera]\nmm_per_px = 0.5 mm/px\n"
                            "clamp_col = 70.25 px\nclamp_row = 140\naxis_deg = 1.5\n"
                            "fps = 70 fps\npolarity = bright\nrod_side = left\n");
    bk_camera_calib c;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    char path[256];
    snprintf(path, sizeof path, "%s/calib.ini", tmpdir);
    cr_assert_eq(bk_camera_calib_load(path, &c, &err), 0, "%s", err.msg);
    cr_expect_float_eq(c.mm_per_px, 0.5, 1e-12);
    cr_expect_float_eq(c.clamp_col_px, 70.25, 1e-12);
    cr_expect_float_eq(c.axis_deg, 1.5, 1e-12);
    cr_expect_float_eq(c.fps, 70.0, 1e-12);
    cr_expect_eq(c.polarity, BK_POLARITY_BRIGHT);
    cr_expect_eq(c.rod_side, BK_ROD_LEFT);

    write_text("bad.ini", "[camera]\nmm_per_px = 0.63\nzoom = 2\n");
    snprintf(path, sizeof path, "%s/bad.ini", tmpdir);
    cr_expect_eq(bk_camera_calib_load(path, &c, &err), -1);
    cr_expect_not_null(strstr(err.msg, "bad.ini:3"), "names file and line: %s", err.msg);
    cr_expect_not_null(strstr(err.msg, "zoom"), "%s", err.msg);

    write_text("unit.ini", "[camera]\nfps = 3 cm\n");
    snprintf(path, sizeof path, "%s/unit.ini", tmpdir);
    cr_expect_eq(bk_camera_calib_load(path, &c, &err), -1, "a length is not a frame rate");
}

/* The shared frame a_straight_tilt1deg.json publishes the moving clamp's
 * filament end of a straight 29 cm filament rotated by 1 degree about the
 * origin (62.3413, 138.5) px: (522.5886, 130.4664) px. */
Test(camera, mapping_matches_published_rotated_frame)
{
    bk_camera_calib c;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    c.clamp_col_px = 62.3413;
    c.clamp_row_px = 138.5;
    c.axis_deg = 1.0;
    double col, row;
    bk_camera_cm_to_px(&c, 29.0, 0.0, &col, &row);
    cr_expect_float_eq(col, 522.5886, 2e-4);
    cr_expect_float_eq(row, 130.4664, 2e-4);
    double x, y;
    bk_camera_px_to_cm(&c, col, row, &x, &y);
    cr_expect_float_eq(x, 29.0, 1e-12);
    cr_expect_float_eq(y, 0.0, 1e-12);
    /* y up: a point above the origin (smaller row) has y > 0. */
    c.axis_deg = 0;
    bk_camera_px_to_cm(&c, 62.3413, 138.5 - 10, &x, &y);
    cr_expect_float_eq(y, 10 * 0.063, 1e-12);
}

static void write_png(const char *name)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", tmpdir, name);
    uint8_t rgb[3 * 4] = {0};
    bk_err err;
    cr_assert_eq(bk_png_write_rgb(path, rgb, 2, 2, 6, NULL, NULL, 0, &err), 0, "%s", err.msg);
}

Test(camera, sequences_by_rate_and_by_times_file, .init = make_tmpdir, .fini = remove_tmpdir)
{
    write_png("f_002.png");
    write_png("f_000.png");
    write_png("f_001.png");
    bk_camera_calib c;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    c.fps = 70;
    bk_camera_seq s;
    cr_assert_eq(bk_camera_seq_open(tmpdir, &c, &s, &err), 0, "%s", err.msg);
    cr_assert_eq(s.n, 3);
    cr_expect_not_null(strstr(s.paths[0], "f_000.png"), "name order");
    cr_expect_not_null(strstr(s.paths[2], "f_002.png"));
    cr_expect_float_eq(s.t_s[2], 2.0 / 70, 1e-15);
    bk_camera_seq_free(&s);

    /* A named times file selects and orders frames, and says which it left out. */
    write_text("times.csv", "frame,t_s\nf_001,0.5\nf_002.png,0.54\n");
    warnings_begin();
    cr_assert_eq(bk_camera_seq_open(tmpdir, &c, &s, &err), 0, "%s", err.msg);
    const char *w = warnings_end();
    cr_expect_not_null(strstr(w, "lists 2 of the 3 frames"), "%s", w);
    cr_expect_not_null(strstr(w, "1 left out: f_000.png"), "%s", w);
    cr_assert_eq(s.n, 2);
    cr_expect_not_null(strstr(s.paths[0], "f_001.png"));
    cr_expect_float_eq(s.t_s[1], 0.54, 1e-15);
    bk_camera_seq_free(&s);

    /* Bare times: one per PNG, in name order; a wrong count is an error. */
    write_text("times.csv", "t_s\n0\n0.1\n0.2\n");
    cr_assert_eq(bk_camera_seq_open(tmpdir, &c, &s, &err), 0, "%s", err.msg);
    cr_expect_float_eq(s.t_s[2], 0.2, 1e-15);
    bk_camera_seq_free(&s);
    write_text("times.csv", "t_s\n0\n0.1\n");
    cr_expect_eq(bk_camera_seq_open(tmpdir, &c, &s, &err), -1);
    write_text("times.csv", "frame,t_s\nf_001,0.5\nf_009,0.6\n");
    cr_expect_eq(bk_camera_seq_open(tmpdir, &c, &s, &err), -1);
    cr_expect_not_null(strstr(err.msg, "f_009"), "%s", err.msg);
    write_text("times.csv", "frame,t_s\nf_001,0.5\nf_002,0.5\n");
    warnings_begin();
    cr_expect_eq(bk_camera_seq_open(tmpdir, &c, &s, &err), -1, "times must increase");
    warnings_end();
}

Test(camera, shared_sequence_times)
{
    const char *dir = support_camera_data();
    if (!dir)
        cr_skip_test("camera-frames data not found (set BUCKLE_CAMERA_DATA)");
    bk_camera_calib c;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    bk_camera_seq s;
    warnings_begin();
    cr_assert_eq(bk_camera_seq_open(dir, &c, &s, &err), 0, "%s", err.msg);
    const char *w = warnings_end();
    /* README: the d_seq_* frames, 0.04 s apart; times.csv names 30 of them. */
    cr_expect_not_null(strstr(w, "lists 30 of the 39 frames"), "%s", w);
    cr_expect_eq(s.n, 30);
    cr_expect_float_eq(s.t_s[29] - s.t_s[0], 29 * 0.04, 1e-9);
    cr_expect_not_null(strstr(s.paths[29], "d_seq_029.png"));
    bk_camera_seq_free(&s);
}
