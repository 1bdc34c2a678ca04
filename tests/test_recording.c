/* test_recording: camera recordings in every accepted form, made here from
 * the synthetic frames (tests/support_frames*.c) with the ffmpeg program and
 * libtiff, then read by camera/recording and tracked. The truth for each is
 * the tracking of the same frames as a folder of 8-bit PNGs (a second,
 * independent path through libpng): equal for the lossless recordings (FFV1
 * in MKV, raw grey in AVI, a 16-bit TIFF stack), within 0.05 px RMS for
 * MJPEG and JPEG at the highest quality. Also the times rules, the natural
 * order and every bad recording: each an error naming file and frame. */
#include <criterion/criterion.h>
#include <criterion/redirect.h>

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <tiffio.h>

#include "cli/commands.h"
#include "camera/recording.h"
#include "camera/track.h"
#include "support_frames.h"
#include "support_frames2.h"
#include "support_capture.h"
#include "support_files.h"

enum { NF = 12, W = 586, H = 120 };

static char tmpdir[64];

static void make_tmpdir(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/bk_test_rec_XXXXXX");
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

/* The generator's setup of frame k: a bump growing from 0.5 to 1.6 cm
 * while the moving clamp advances 1.2 mm a frame. */
static void frame_params(int k, bk_sf_params *sp, double *A)
{
    bk_sf2_defaults_small(sp);
    *A = 0.5 + 0.1 * k;
    sp->curve = bump;
    sp->ctx = A;
    sp->x_end_cm = 29.0 - 0.12 * k;
    sp->seed = 100 + (unsigned long)k;
}

static void calib(bk_camera_calib *c)
{
    bk_sf_params sp;
    double A;
    frame_params(0, &sp, &A);
    bk_sf2_calib(&sp, c);
    c->fps = 0;
}

static void path_in(char *buf, size_t len, const char *name)
{
    snprintf(buf, len, "%s/%s", tmpdir, name);
}

static void sh(const char *fmt, const char *a, const char *b)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, fmt, a, b);
    cr_assert_eq(system(cmd), 0, "command failed: %s", cmd);
}

/* The NF frames as 8-bit grey levels, in tmpdir/frames.gray (raw, for
 * ffmpeg), and optionally in memory. */
static void write_raw_frames(uint8_t (*keep)[W * H])
{
    char raw[256];
    path_in(raw, sizeof raw, "frames.gray");
    FILE *f = fopen(raw, "wb");
    cr_assert_not_null(f);
    static uint8_t g[W * H];
    for (int k = 0; k < NF; k++) {
        bk_sf_params sp;
        double A;
        frame_params(k, &sp, &A);
        bk_image img;
        static double row[W];
        static unsigned char vis[W];
        cr_assert_eq(bk_sf_render(&sp, &img, row, vis), 0);
        cr_assert_eq(img.width, W);
        cr_assert_eq(img.height, H);
        for (int i = 0; i < W * H; i++)
            g[i] = (uint8_t)lround(img.lum[i] * 255.0);
        bk_image_free(&img);
        cr_assert_eq(fwrite(g, 1, sizeof g, f), sizeof g);
        if (keep)
            memcpy(keep[k], g, sizeof g);
    }
    cr_assert_eq(fclose(f), 0);
}

/* ffmpeg, from the raw frames at 25 frames/s, with output options opts. */
static void ffmpeg_make(const char *opts, const char *out)
{
    cr_assert_eq(system("ffmpeg -version > /dev/null 2>&1"), 0,
                 "the ffmpeg program is needed (Debian package ffmpeg; make deps installs it)");
    char raw[256], dst[256], cmd[1400];
    path_in(raw, sizeof raw, "frames.gray");
    path_in(dst, sizeof dst, out);
    snprintf(cmd, sizeof cmd,
             "ffmpeg -nostdin -loglevel error -y -f rawvideo -pix_fmt gray -s %dx%d -framerate 25"
             " -i %s %s %s", W, H, raw, opts, dst);
    cr_assert_eq(system(cmd), 0, "%s", cmd);
}

/* A 16-bit grey TIFF stack of the frames (8-bit levels times 257, so the
 * luminance is the same), deflate-compressed, 16 rows a strip. */
static void write_tiff_stack(const char *name, uint8_t (*frames)[W * H])
{
    char path[256];
    path_in(path, sizeof path, name);
    TIFF *t = TIFFOpen(path, "w");
    cr_assert_not_null(t);
    static uint16_t line[W];
    for (int k = 0; k < NF; k++) {
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, (uint32_t)W);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, (uint32_t)H);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        TIFFSetField(t, TIFFTAG_PLANARCONFIG, PLANARCONFIG_CONTIG);
        TIFFSetField(t, TIFFTAG_COMPRESSION, COMPRESSION_ADOBE_DEFLATE);
        TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 16);
        TIFFSetField(t, TIFFTAG_SUBFILETYPE, FILETYPE_PAGE);
        for (int r = 0; r < H; r++) {
            for (int c = 0; c < W; c++)
                line[c] = (uint16_t)(frames[k][r * W + c] * 257u);
            cr_assert_eq(TIFFWriteScanline(t, line, (uint32_t)r, 0), 1);
        }
        cr_assert_eq(TIFFWriteDirectory(t), 1);
    }
    TIFFClose(t);
}

static bk_recording *open_rec(const char *name, const bk_camera_calib *c,
                              const bk_camera_select *sel, bk_err *err)
{
    char path[256];
    path_in(path, sizeof path, name);
    return bk_recording_open(path, c, sel, err);
}

/* Tracks every selected frame of a recording: y[k][col] (NaN untracked). */
static size_t track_rec(const char *name, double (*y)[W], double *t_s)
{
    bk_camera_calib c;
    calib(&c);
    c.fps = 25;
    bk_track_params p;
    bk_err err;
    cr_assert_eq(bk_track_params_defaults(&p, &err), 0);
    bk_recording *rec = open_rec(name, &c, NULL, &err);
    cr_assert_not_null(rec, "%s", err.msg);
    bk_tracker *t = bk_tracker_alloc(&c, &p, &err);
    cr_assert_not_null(t, "%s", err.msg);
    bk_track_frame f;
    cr_assert_eq(bk_track_frame_alloc(&f, W, &err), 0);
    bk_frame fr = {0};
    size_t n = bk_recording_count(rec);
    for (size_t k = 0; k < n; k++) {
        cr_assert_eq(bk_recording_read(rec, k, &fr, &err), 0, "%s", err.msg);
        cr_assert_eq(bk_tracker_step_frame(t, &fr, &f, &err), 0, "%s", err.msg);
        cr_assert_gt(f.coverage, 0.95, "%s frame %zu: coverage %g", name, k, f.coverage);
        memcpy(y[k], f.y_px, sizeof y[k]);
        if (t_s)
            t_s[k] = fr.t_s;
    }
    bk_frame_free(&fr);
    bk_track_frame_free(&f);
    bk_tracker_free(t);
    bk_recording_close(rec);
    return n;
}

/* RMS and count of the differences where both tracked; counts columns
 * tracked in one and not the other in *mismatch. */
static double rms_diff(double (*a)[W], double (*b)[W], size_t n, size_t *mismatch)
{
    double s = 0;
    size_t m = 0;
    *mismatch = 0;
    for (size_t k = 0; k < n; k++)
        for (int c = 0; c < W; c++) {
            int fa = isfinite(a[k][c]), fb = isfinite(b[k][c]);
            if (fa != fb)
                (*mismatch)++;
            if (fa && fb) {
                double d = a[k][c] - b[k][c];
                s += d * d;
                m++;
            }
        }
    return m ? sqrt(s / (double)m) : NAN;
}

static double y_png[NF][W], y_other[NF][W];

Test(recording, natural_order)
{
    cr_expect_lt(bk_natural_cmp("f2.png", "f10.png"), 0);
    cr_expect_gt(bk_natural_cmp("f10.png", "f9.png"), 0);
    cr_expect_lt(bk_natural_cmp("f9.png", "g1.png"), 0);
    cr_expect_lt(bk_natural_cmp("run2_f3", "run10_f1"), 0, "every digit run counts");
    cr_expect_lt(bk_natural_cmp("f_007.png", "f_010.png"), 0, "padded names keep their order");
    cr_expect_lt(bk_natural_cmp("f1.png", "f01.png"), 0, "a tie: fewer leading zeros first");
    cr_expect_eq(bk_natural_cmp("f12.png", "f12.png"), 0);
    cr_expect_lt(bk_natural_cmp("f99999999999999999999", "f100000000000000000000"), 0,
                 "numbers longer than any integer type");
}

/* The PNG folder written by ffmpeg is named f1.png .. f12.png (no padding):
 * frame k must be the k-th written, at k / fps. */
Test(recording, folder_in_natural_order, .init = make_tmpdir, .fini = remove_tmpdir)
{
    static uint8_t frames[NF][W * H];
    write_raw_frames(frames);
    char dir[256];
    path_in(dir, sizeof dir, "png");
    cr_assert_eq(mkdir(dir, 0777), 0);
    ffmpeg_make("", "png/f%d.png");
    bk_camera_calib c;
    calib(&c);
    c.fps = 70;
    bk_err err;
    bk_recording *rec = open_rec("png", &c, NULL, &err);
    cr_assert_not_null(rec, "%s", err.msg);
    cr_assert_eq(bk_recording_count(rec), NF);
    bk_frame fr = {0};
    for (size_t k = 0; k < NF; k++) {
        char want[32];
        snprintf(want, sizeof want, "/f%zu.png", k + 1);
        const char *name = bk_recording_frame_name(rec, k);
        cr_expect_not_null(strstr(name, want), "frame %zu is %s", k, name);
        cr_expect_float_eq(bk_recording_time(rec, k), (double)k / 70, 1e-12);
        cr_assert_eq(bk_recording_read(rec, k, &fr, &err), 0, "%s", err.msg);
        cr_expect_eq(fr.max, 255u);
        int same = 1;
        for (int i = 0; i < W * H; i++)
            same &= fr.px[i] == frames[k][i];
        cr_expect(same, "frame %zu holds the k-th frame's grey levels", k);
    }
    bk_frame_free(&fr);
    bk_recording_close(rec);
}

Test(recording, lossless_recordings_track_as_the_pngs, .init = make_tmpdir,
     .fini = remove_tmpdir, .timeout = 240)
{
    static uint8_t frames[NF][W * H];
    write_raw_frames(frames);
    char dir[256];
    path_in(dir, sizeof dir, "png");
    cr_assert_eq(mkdir(dir, 0777), 0);
    ffmpeg_make("", "png/f%d.png");
    ffmpeg_make("-c:v ffv1 -pix_fmt gray", "ffv1.mkv");
    ffmpeg_make("-c:v rawvideo -pix_fmt gray", "raw.avi");
    write_tiff_stack("stack16.tif", frames);
    cr_assert_eq(track_rec("png", y_png, NULL), NF);
    const char *names[] = {"ffv1.mkv", "raw.avi", "stack16.tif"};
    for (int i = 0; i < 3; i++) {
        cr_assert_eq(track_rec(names[i], y_other, NULL), NF, "%s", names[i]);
        size_t mism;
        double rms = rms_diff(y_png, y_other, NF, &mism);
        cr_expect_eq(mism, 0, "%s: %zu columns tracked differently", names[i], mism);
        cr_expect_eq(rms, 0.0, "%s: %g px RMS from the PNGs' tracking", names[i], rms);
    }
}

Test(recording, mjpeg_and_jpeg_track_within_005px, .init = make_tmpdir, .fini = remove_tmpdir,
     .timeout = 240)
{
    write_raw_frames(NULL);
    char dir[256];
    path_in(dir, sizeof dir, "png");
    cr_assert_eq(mkdir(dir, 0777), 0);
    path_in(dir, sizeof dir, "jpg");
    cr_assert_eq(mkdir(dir, 0777), 0);
    ffmpeg_make("", "png/f%d.png");
    ffmpeg_make("-c:v mjpeg -q:v 1 -pix_fmt yuvj444p", "mjpeg.avi");
    ffmpeg_make("-c:v mjpeg -q:v 1 -pix_fmt yuvj444p", "jpg/f%d.jpg");
    cr_assert_eq(track_rec("png", y_png, NULL), NF);
    const char *names[] = {"mjpeg.avi", "jpg"};
    for (int i = 0; i < 2; i++) {
        cr_assert_eq(track_rec(names[i], y_other, NULL), NF, "%s", names[i]);
        size_t mism;
        double rms = rms_diff(y_png, y_other, NF, &mism);
        cr_log_info("%s: %.4f px RMS from the PNGs' tracking, %zu columns differ in coverage",
                    names[i], rms, mism);
        cr_expect_lt(rms, 0.05, "%s: %g px RMS", names[i], rms);
        cr_expect_lt(mism, NF * 5, "%s: %zu columns tracked in one only", names[i], mism);
    }
}

/* 16 bits stay 16 bits: levels that are not multiples of 257 come back. */
Test(recording, sixteen_bit_kept, .init = make_tmpdir, .fini = remove_tmpdir)
{
    char path[256];
    path_in(path, sizeof path, "g16.tif");
    TIFF *t = TIFFOpen(path, "w");
    cr_assert_not_null(t);
    uint16_t line[64];
    for (int k = 0; k < 3; k++) {
        TIFFSetField(t, TIFFTAG_IMAGEWIDTH, 64u);
        TIFFSetField(t, TIFFTAG_IMAGELENGTH, 8u);
        TIFFSetField(t, TIFFTAG_BITSPERSAMPLE, 16);
        TIFFSetField(t, TIFFTAG_SAMPLESPERPIXEL, 1);
        TIFFSetField(t, TIFFTAG_PHOTOMETRIC, PHOTOMETRIC_MINISBLACK);
        TIFFSetField(t, TIFFTAG_ROWSPERSTRIP, 8);
        for (int r = 0; r < 8; r++) {
            for (int c = 0; c < 64; c++)
                line[c] = (uint16_t)(1000 * k + 997 * r + 13 * c + 1);
            cr_assert_eq(TIFFWriteScanline(t, line, (uint32_t)r, 0), 1);
        }
        TIFFWriteDirectory(t);
    }
    TIFFClose(t);
    /* Also through FFV1 (gray16le): the same levels, the codec's other depth. */
    sh("ffmpeg -nostdin -loglevel error -y -i %s -c:v ffv1 -pix_fmt gray16le %s.mkv", path, path);
    bk_camera_calib c;
    calib(&c);
    c.fps = 10;
    for (int pass = 0; pass < 2; pass++) {
        bk_err err;
        bk_recording *rec = open_rec(pass ? "g16.tif.mkv" : "g16.tif", &c, NULL, &err);
        cr_assert_not_null(rec, "%s", err.msg);
        cr_assert_eq(bk_recording_count(rec), pass ? 1 : 3, "pass %d", pass);
        bk_frame fr = {0};
        cr_assert_eq(bk_recording_read(rec, 0, &fr, &err), 0, "%s", err.msg);
        cr_expect_eq(fr.bits, 16);
        cr_expect_eq(fr.max, 65535u);
        int same = 1;
        for (int r = 0; r < 8; r++)
            for (int cc = 0; cc < 64; cc++)
                same &= fr.px[r * 64 + cc] == (uint16_t)(997 * r + 13 * cc + 1);
        cr_expect(same, "pass %d: the 16-bit levels come back exactly", pass);
        bk_frame_free(&fr);
        bk_recording_close(rec);
    }
}

static void write_file(const char *name, const char *text)
{
    char path[256];
    path_in(path, sizeof path, name);
    support_write(path, text);
}

/* A video's own timestamps (25 frames/s), camera.fps overriding them, a
 * times file of bare times, and the selection. */
Test(recording, video_times_and_selection, .init = make_tmpdir, .fini = remove_tmpdir)
{
    write_raw_frames(NULL);
    ffmpeg_make("-c:v ffv1 -pix_fmt gray", "v.mkv");
    ffmpeg_make("-c:v rawvideo -pix_fmt gray", "v.avi");
    bk_camera_calib c;
    calib(&c);
    bk_err err;
    const char *names[] = {"v.mkv", "v.avi"};
    for (int i = 0; i < 2; i++) {
        bk_recording *rec = open_rec(names[i], &c, NULL, &err);
        cr_assert_not_null(rec, "%s", err.msg);
        cr_assert_eq(bk_recording_count(rec), NF);
        for (size_t k = 0; k < NF; k++)
            cr_expect_float_eq(bk_recording_time(rec, k), 0.04 * (double)k, 1e-9, "%s", names[i]);
        cr_expect_not_null(strstr(bk_recording_describe(rec), "timestamps"), "%s",
                           bk_recording_describe(rec));
        bk_recording_close(rec);
    }
    /* A high-speed camera's playback rate is not its capture rate. */
    c.fps = 1000;
    bk_camera_select sel;
    bk_camera_select_all(&sel);
    cr_assert_eq(bk_camera_select_arg(&sel, "--from", "2ms", &err), 0, "%s", err.msg);
    cr_assert_eq(bk_camera_select_arg(&sel, "--to", "0.0095", &err), 0, "%s", err.msg);
    cr_assert_eq(bk_camera_select_arg(&sel, "--every", "3", &err), 0, "%s", err.msg);
    bk_recording *rec = open_rec("v.mkv", &c, &sel, &err);
    cr_assert_not_null(rec, "%s", err.msg);
    /* t = 2..9 ms: frames 2..9; every third: 2, 5, 8. */
    cr_assert_eq(bk_recording_count(rec), 3);
    bk_frame fr = {0};
    for (size_t k = 0; k < 3; k++) {
        cr_expect_float_eq(bk_recording_time(rec, k), (2 + 3 * (double)k) / 1000, 1e-12);
        cr_assert_eq(bk_recording_read(rec, k, &fr, &err), 0, "%s", err.msg);
        cr_expect_eq(fr.index, 2 + 3 * k);
    }
    bk_frame_free(&fr);
    bk_recording_close(rec);
    cr_expect_eq(bk_camera_select_arg(&sel, "--every", "0", &err), -1);
    cr_expect_eq(bk_camera_select_arg(&sel, "--from", "3 cm", &err), -1, "a length is no time");
    /* Bare times for a video: one per frame. */
    c.fps = 0;
    char times[NF * 16 + 8] = "t_s\n";
    for (int k = 0; k < NF; k++)
        snprintf(times + strlen(times), 16, "%g\n", 0.5 + 0.01 * k * k);
    write_file("v_times.csv", times);
    snprintf(c.times_file, sizeof c.times_file, "v_times.csv");
    rec = open_rec("v.mkv", &c, NULL, &err);
    cr_assert_not_null(rec, "%s", err.msg);
    cr_expect_float_eq(bk_recording_time(rec, 11), 0.5 + 0.01 * 121, 1e-12);
    bk_recording_close(rec);
    /* A selection with no frame in it. */
    c.times_file[0] = 0;
    sel.from_s = 5;
    sel.to_s = 6;
    sel.every = 1;
    cr_expect_null(open_rec("v.mkv", &c, &sel, &err));
    cr_expect_not_null(strstr(err.msg, "no frame between"), "%s", err.msg);
}

/* Frames a times file leaves out: a warning naming how many and the first
 * ones; an error with camera.strict. A row that does not parse names its line. */
Test(recording, times_file_rules, .init = make_tmpdir, .fini = remove_tmpdir)
{
    write_raw_frames(NULL);
    char dir[256];
    path_in(dir, sizeof dir, "png");
    cr_assert_eq(mkdir(dir, 0777), 0);
    ffmpeg_make("", "png/f%d.png");
    write_file("png/times.csv", "frame,t_s\nf1,0\nf2.png,0.1\nf3,0.2\nf4,0.3\n# f5 lost\n"
                                "f6,0.5\nf7,0.6\nf8,0.7\n");
    bk_camera_calib c;
    calib(&c);
    bk_err err;
    warnings_begin();
    bk_recording *rec = open_rec("png", &c, NULL, &err);
    const char *warned = warnings_end();
    cr_assert_not_null(rec, "%s", err.msg);
    cr_expect_not_null(strstr(warned, "lists 7 of the 12 frames"), "warned: %s", warned);
    cr_expect_eq(bk_recording_count(rec), 7);
    const char *w = bk_recording_warnings(rec);
    cr_expect_not_null(strstr(w, "lists 7 of the 12 frames"), "%s", w);
    cr_expect_not_null(strstr(w, "5 left out: f5.png f9.png f10.png f11.png f12.png"), "%s", w);
    cr_expect_not_null(strstr(bk_recording_frame_name(rec, 4), "f6.png"));
    bk_recording_close(rec);
    c.strict = 1;
    cr_expect_null(open_rec("png", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "5 left out: f5.png"), "%s", err.msg);
    cr_expect_not_null(strstr(err.msg, "strict"), "%s", err.msg);
    c.strict = 0;
    /* Not a number: an error at its line, never a header dropped in silence. */
    write_file("png/times.csv", "frame,t_s\nf1,0\nf2,0.1\nf3,abc\n");
    cr_expect_null(open_rec("png", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "times.csv:4"), "%s", err.msg);
    cr_expect_not_null(strstr(err.msg, "abc"), "%s", err.msg);
    /* On the first line too, when the row names a frame. */
    write_file("png/times.csv", "f1,zero\nf2,0.1\n");
    cr_expect_null(open_rec("png", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "times.csv:1"), "%s", err.msg);
    write_file("png/times.csv", "t_s\n0\n0.1\n0.2\n0.3\n0.4\n0.5\n0.6\n0.7\n0.8\n0.9\n1.0\n1.1x\n");
    cr_expect_null(open_rec("png", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "times.csv:13"), "%s", err.msg);
    write_file("png/times.csv", "frame,t_s\nf1,0\nf13,0.1\n");
    cr_expect_null(open_rec("png", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "times.csv:3: frame f13"), "%s", err.msg);
    /* Without a times file or a frame rate a folder has no times. */
    path_in(dir, sizeof dir, "png/times.csv");
    cr_assert_eq(remove(dir), 0);
    cr_expect_null(open_rec("png", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "camera.fps"), "%s", err.msg);
}

Test(recording, bad_folders, .init = make_tmpdir, .fini = remove_tmpdir)
{
    bk_camera_calib c;
    calib(&c);
    c.fps = 10;
    bk_err err;
    char dir[256];
    path_in(dir, sizeof dir, "empty");
    cr_assert_eq(mkdir(dir, 0777), 0);
    write_file("empty/notes.txt", "no frames here\n");
    cr_expect_null(open_rec("empty", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "empty: no PNG, TIFF or JPEG images"), "%s", err.msg);
    /* Mixed sizes: the odd one out is named, with both sizes. */
    path_in(dir, sizeof dir, "mixed");
    cr_assert_eq(mkdir(dir, 0777), 0);
    uint8_t rgb[3 * 40 * 30] = {0};
    char p[300];
    snprintf(p, sizeof p, "%s/f1.png", dir);
    cr_assert_eq(bk_png_write_rgb(p, rgb, 40, 30, 120, NULL, NULL, 0, &err), 0, "%s", err.msg);
    snprintf(p, sizeof p, "%s/f2.png", dir);
    cr_assert_eq(bk_png_write_rgb(p, rgb, 40, 30, 120, NULL, NULL, 0, &err), 0, "%s", err.msg);
    snprintf(p, sizeof p, "%s/f10.png", dir);
    cr_assert_eq(bk_png_write_rgb(p, rgb, 40, 29, 120, NULL, NULL, 0, &err), 0, "%s", err.msg);
    cr_expect_null(open_rec("mixed", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "f10.png: 40x29 px"), "%s", err.msg);
    cr_expect_not_null(strstr(err.msg, "f1.png) is 40x30"), "%s", err.msg);
    /* Two kinds of image in one folder. */
    write_file("mixed/f10.png", "");
    cr_assert_eq(remove(p), 0);
    write_file("mixed/f3.tif", "not really\n");
    cr_expect_null(open_rec("mixed", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "both PNG"), "%s", err.msg);
}

/* Cut-off and damaged videos: errors naming the file and the frame, found
 * when the recording is opened; a damaged frame not selected is never
 * decoded (MJPEG is intra-only). */
Test(recording, bad_videos, .init = make_tmpdir, .fini = remove_tmpdir)
{
    write_raw_frames(NULL);
    ffmpeg_make("-c:v ffv1 -pix_fmt gray", "v.mkv");
    ffmpeg_make("-c:v rawvideo -pix_fmt gray", "v.avi");
    ffmpeg_make("-c:v mjpeg -q:v 1 -pix_fmt yuvj444p", "m.avi");
    bk_camera_calib c;
    calib(&c);
    bk_err err;
    const char *names[] = {"v.mkv", "v.avi", "m.avi"};
    for (int i = 0; i < 3; i++) {
        char src[256], dst[300];
        path_in(src, sizeof src, names[i]);
        snprintf(dst, sizeof dst, "%s/cut_%s", tmpdir, names[i]);
        struct stat st;
        cr_assert_eq(stat(src, &st), 0);
        FILE *in = fopen(src, "rb"), *out = fopen(dst, "wb");
        cr_assert(in && out);
        long keep = (long)st.st_size * 2 / 3;
        for (long b = 0; b < keep; b++)
            fputc(fgetc(in), out);
        fclose(in);
        fclose(out);
        cr_expect_null(bk_recording_open(dst, &c, NULL, &err), "%s", names[i]);
        cr_expect_not_null(strstr(err.msg, dst), "names the file: %s", err.msg);
        cr_expect_not_null(strstr(err.msg, "truncated"), "%s", err.msg);
        cr_log_info("%s cut to 2/3: %s", names[i], err.msg);
    }
    /* An unknown codec: the fourcc of m.avi replaced. */
    char src[256], dst[300];
    path_in(src, sizeof src, "m.avi");
    FILE *in = fopen(src, "rb");
    cr_assert_not_null(in);
    static unsigned char buf[1 << 22];
    size_t n = fread(buf, 1, sizeof buf, in);
    fclose(in);
    for (size_t i = 0; i + 4 < n && i < 8192; i++)
        if (!memcmp(buf + i, "MJPG", 4))
            memcpy(buf + i, "ZQZQ", 4);
    snprintf(dst, sizeof dst, "%s/unknown.avi", tmpdir);
    FILE *out = fopen(dst, "wb");
    fwrite(buf, 1, n, out);
    fclose(out);
    cr_expect_null(bk_recording_open(dst, &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "no decoder"), "%s", err.msg);
    cr_expect_not_null(strstr(err.msg, "ZQZQ"), "%s", err.msg);
    /* Frame 3 of m.avi damaged: its JPEG start marker and headers zeroed
     * (the start marker alone is not missed by the decoder). */
    size_t soi = 0;
    int seen = 0;
    for (size_t i = 0; i + 3 < n; i++)
        if (buf[i] == 0xFF && buf[i + 1] == 0xD8 && buf[i + 2] == 0xFF && seen++ == 3) {
            soi = i;
            break;
        }
    cr_assert_gt(soi, 0);
    for (size_t i = 0; i < 600; i++)
        buf[soi + i] = 0;
    memcpy(buf, "RIFF", 4);
    for (size_t i = 0; i + 4 < n && i < 8192; i++)
        if (!memcmp(buf + i, "ZQZQ", 4))
            memcpy(buf + i, "MJPG", 4);
    snprintf(dst, sizeof dst, "%s/damaged.avi", tmpdir);
    out = fopen(dst, "wb");
    fwrite(buf, 1, n, out);
    fclose(out);
    c.fps = 25;
    bk_recording *rec = bk_recording_open(dst, &c, NULL, &err);
    cr_assert_not_null(rec, "the last frame is whole: %s", err.msg);
    bk_frame fr = {0};
    int rc = 0;
    size_t k = 0;
    for (; k < bk_recording_count(rec) && rc == 0; k++)
        rc = bk_recording_read(rec, k, &fr, &err);
    cr_expect_eq(rc, -1, "frame 3 is damaged");
    cr_expect_not_null(strstr(err.msg, "damaged.avi[3]"), "names the frame: %s", err.msg);
    bk_recording_close(rec);
    bk_camera_select sel;
    bk_camera_select_all(&sel);
    sel.every = 2;
    rec = bk_recording_open(dst, &c, &sel, &err);
    cr_assert_not_null(rec, "%s", err.msg);
    for (k = 0; k < bk_recording_count(rec); k++)
        cr_expect_eq(bk_recording_read(rec, k, &fr, &err), 0, "frame %zu: %s", k, err.msg);
    bk_frame_free(&fr);
    bk_recording_close(rec);
}

static int run_track(int n, const char **args)
{
    char *argv[24];
    argv[0] = "track";
    for (int i = 0; i < n; i++)
        argv[i + 1] = (char *)args[i];
    argv[n + 1] = NULL;
    return bk_cmd_track(n + 1, argv);
}

/* The command on a video: the selection flags, the summary line, and a
 * truncated video: exit 2 with nothing written. */
Test(recording, track_command_on_videos, .init = make_tmpdir, .fini = remove_tmpdir)
{
    write_raw_frames(NULL);
    ffmpeg_make("-c:v ffv1 -pix_fmt gray", "v.mkv");
    char ini[256], video[256], out[256], path[300];
    path_in(ini, sizeof ini, "calib.ini");
    bk_camera_calib c;
    calib(&c);
    FILE *f = fopen(ini, "w");
    cr_assert_not_null(f);
    fprintf(f, "[camera]\nclamp_col = %.9g\nclamp_row = %.9g\n", c.clamp_col_px, c.clamp_row_px);
    fclose(f);
    path_in(video, sizeof video, "v.mkv");
    path_in(out, sizeof out, "out");
    cr_redirect_stdout();
    cr_redirect_stderr();
    const char *args[] = {"--camera", video, "--calib", ini, "--from", "0.1s", "--every", "2",
                          "-o", out};
    cr_assert_eq(run_track(10, args), 0);
    fflush(stdout);
    snprintf(path, sizeof path, "%s/tracked.csv", out);
    f = fopen(path, "r");
    cr_assert_not_null(f);
    char line[1024];
    int rows = 0;
    double t[NF];
    cr_assert_not_null(fgets(line, sizeof line, f));
    while (fgets(line, sizeof line, f) && rows < NF) {
        cr_assert_eq(sscanf(line, "%*d,%lf", &t[rows]), 1);
        rows++;
    }
    fclose(f);
    /* From 0.1 s at 25/s: frames 3..11, every second one: 3, 5, 7, 9, 11. */
    cr_expect_eq(rows, 5);
    for (int k = 0; k < rows; k++)
        cr_expect_float_eq(t[k], 0.04 * (3 + 2 * k), 1e-9);
    /* A cut-off video: exit 2 and no output folder at all. */
    char cut[256], out2[256];
    path_in(cut, sizeof cut, "cut.mkv");
    struct stat st;
    cr_assert_eq(stat(video, &st), 0);
    cr_assert_eq(truncate(video, st.st_size / 2), 0);
    cr_assert_eq(rename(video, cut), 0);
    path_in(out2, sizeof out2, "out2");
    const char *args2[] = {"--camera", cut, "--calib", ini, "-o", out2};
    cr_expect_eq(run_track(6, args2), 2);
    cr_expect_neq(stat(out2, &st), 0, "nothing written");
    fflush(stdout);
    FILE *o = cr_get_redirected_stdout();
    char text[2048] = "";
    size_t got = fread(text, 1, sizeof text - 1, o);
    text[got] = 0;
    cr_expect_not_null(strstr(text, "buckle track: 5 frames read, t = 0.12 .. 0.44 s, coverage min"),
                       "the summary line: %s", text);
    cr_expect_not_null(strstr(text, out), "names the output folder: %s", text);
    fflush(stderr);
    o = cr_get_redirected_stderr();
    got = fread(text, 1, sizeof text - 1, o);
    text[got] = 0;
    cr_expect_not_null(strstr(text, "cut.mkv: the container says 0.48 s long, but its frames end at 0.2 s"),
                       "the cut-off video's error: %s", text);
}

/* A TIFF stack cut short, and a stack inside a folder of TIFF frames. */
Test(recording, bad_tiffs, .init = make_tmpdir, .fini = remove_tmpdir)
{
    static uint8_t frames[NF][W * H];
    write_raw_frames(frames);
    write_tiff_stack("stack.tif", frames);
    char src[256], dst[300];
    path_in(src, sizeof src, "stack.tif");
    snprintf(dst, sizeof dst, "%s/cut.tif", tmpdir);
    struct stat st;
    cr_assert_eq(stat(src, &st), 0);
    FILE *in = fopen(src, "rb"), *out = fopen(dst, "wb");
    cr_assert(in && out);
    for (long b = 0; b < (long)st.st_size * 3 / 4; b++)
        fputc(fgetc(in), out);
    fclose(in);
    fclose(out);
    bk_camera_calib c;
    calib(&c);
    c.fps = 10;
    bk_err err;
    cr_expect_null(bk_recording_open(dst, &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "cut.tif["), "names the file and page: %s", err.msg);
    cr_expect_not_null(strstr(err.msg, "truncated"), "%s", err.msg);
    cr_log_info("TIFF stack cut to 3/4: %s", err.msg);
    char dir[256];
    path_in(dir, sizeof dir, "tifs");
    cr_assert_eq(mkdir(dir, 0777), 0);
    snprintf(dst, sizeof dst, "%s/tifs/f1.tif", tmpdir);
    cr_assert_eq(rename(src, dst), 0);
    cr_expect_null(open_rec("tifs", &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "f1.tif: holds 12 pages"), "%s", err.msg);
}

/* camera.max_pixels is checked from the header, before a frame is decoded:
 * one pixel under the frames' size refuses, their exact size reads. */
Test(recording, frame_pixel_limit, .init = make_tmpdir, .fini = remove_tmpdir)
{
    static uint8_t frames[NF][W * H];
    write_raw_frames(frames);
    write_tiff_stack("stack.tif", frames);
    ffmpeg_make("-c:v rawvideo -pix_fmt gray", "raw.avi");
    char dir[256];
    path_in(dir, sizeof dir, "png");
    cr_assert_eq(mkdir(dir, 0777), 0);
    ffmpeg_make("", "png/f%d.png");
    bk_camera_calib c;
    calib(&c);
    c.fps = 10;
    const char *names[] = {"stack.tif", "raw.avi", "png"};
    for (int i = 0; i < 3; i++) {
        char src[256];
        path_in(src, sizeof src, names[i]);
        bk_err err = {0};
        c.max_pixels = (long)W * H - 1;
        cr_expect_null(bk_recording_open(src, &c, NULL, &err), "%s", names[i]);
        cr_expect_not_null(strstr(err.msg, "586x120 = 0.1 Mpx are over camera.max_pixels = 70319"),
                           "%s", err.msg);
        cr_expect_eq(err.cls, BK_ERR_INPUT);
        c.max_pixels = (long)W * H;
        bk_recording *r = bk_recording_open(src, &c, NULL, &err);
        cr_expect_not_null(r, "%s: %s", names[i], err.msg);
        bk_recording_close(r);
    }
}

/* Found by fuzz_tiff: a 476-byte TIFF claiming 23809 samples per pixel made
 * the reader allocate a 2.9 GB row buffer. It is refused from the header. */
Test(recording, tiff_with_absurd_samples_per_pixel_is_refused)
{
    const char *path = "tests/fuzz/corpus/fuzz_tiff/crash-oom-spp23809.tif";
    struct stat st;
    if (stat(path, &st) != 0) cr_skip_test("run from the project folder (make test)");
    bk_camera_calib c;
    calib(&c);
    c.fps = 10;
    bk_err err = {0};
    cr_expect_null(bk_recording_open(path, &c, NULL, &err));
    cr_expect_not_null(strstr(err.msg, "23809 samples per pixel; at most 4 (RGBA) are read"), "%s", err.msg);
    cr_expect_eq(err.cls, BK_ERR_INPUT);
}
