/* test_png: PNG round trips, and failures on malformed input that must come
 * back as messages naming the file, never as crashes. Reference files for
 * the 16-bit and palette cases are written here with libpng's own low-level
 * API, independently of src/io/png.c. */
#include <criterion/criterion.h>

#include <png.h>
#include <zlib.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <unistd.h>

#include "base/outfile.h"
#include "io/png.h"
#include "support_cli.h"
#include "support_files.h"
#include "support_frames.h"

static char tmpdir[64];

static void make_tmpdir(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/bk_test_png_XXXXXX");
    cr_assert_not_null(mkdtemp(tmpdir));
}

static void remove_tmpdir(void)
{
    bk_sf_rmtree(tmpdir);
}

static void path_in_tmp(char *buf, size_t len, const char *name)
{
    snprintf(buf, len, "%s/%s", tmpdir, name);
}

/* A deterministic RGB pattern covering all 256 levels in each channel. */
static void fill_pattern(uint8_t *rgb, int w, int h, size_t stride)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint8_t *p = rgb + (size_t)y * stride + 3 * (size_t)x;
            p[0] = (uint8_t)(x * 7 + y);
            p[1] = (uint8_t)(x + y * 13);
            p[2] = (uint8_t)(x * y);
        }
}

static void roundtrip_with(int level, int filter_none, int filter, int strategy);
static void roundtrip(int level, int filter_none) { roundtrip_with(level, filter_none, 0, 0); }

static void roundtrip_with(int level, int filter_none, int filter, int strategy)
{
    const int w = 37, h = 23;
    const size_t stride = 3 * w + 5;  /* padded rows must be honoured */
    uint8_t *rgb = calloc(stride * h, 1);
    fill_pattern(rgb, w, h, stride);
    char path[128];
    path_in_tmp(path, sizeof path, "rt.png");
    bk_png_write_opts o = {.zlib_level = level, .filter_none = filter_none, .filter = filter,
                           .strategy = strategy};
    bk_png_text t[2] = {{"Software", "buckle test"}, {"bk:time_s", "0.125"}};
    bk_err err = {0};
    cr_assert_eq(bk_png_write_rgb(path, rgb, w, h, stride, &o, t, 2, &err), 0, "%s", err.msg);

    char tmp[160];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    cr_expect_neq(access(tmp, F_OK), 0, "the temporary file must be renamed away");

    bk_image img;
    cr_assert_eq(bk_png_read(path, 1, &img, &err), 0, "%s", err.msg);
    cr_expect_eq(img.width, w);
    cr_expect_eq(img.height, h);
    cr_assert_not_null(img.rgb);
    int bad = 0;
    double max_lum_err = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const uint8_t *p = rgb + (size_t)y * stride + 3 * (size_t)x;
            const uint8_t *q = img.rgb + 3 * ((size_t)y * w + (size_t)x);
            bad += memcmp(p, q, 3) != 0;
            double lum = (0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]) / 255.0;
            double e = fabs(lum - img.lum[(size_t)y * w + (size_t)x]);
            if (e > max_lum_err)
                max_lum_err = e;
        }
    cr_expect_eq(bad, 0, "%d pixels differ", bad);
    cr_expect_lt(max_lum_err, 1e-6, "Rec. 709 luminance off by %g", max_lum_err);
    cr_expect_str_eq(bk_image_text(&img, "Software"), "buckle test");
    cr_expect_str_eq(bk_image_text(&img, "bk:time_s"), "0.125");
    cr_expect_null(bk_image_text(&img, "absent"));
    bk_image_free(&img);
    free(rgb);
}

Test(png, roundtrip_fast, .init = make_tmpdir, .fini = remove_tmpdir)
{
    roundtrip(1, 1);
}

Test(png, roundtrip_best_adaptive, .init = make_tmpdir, .fini = remove_tmpdir)
{
    roundtrip(9, 0);
}

/* The encoder choices buckle-bench frames compares (Z_RLE, Z_FILTERED, a
 * fixed filter) are lossless too. */
Test(png, roundtrip_other_strategies_and_filters, .init = make_tmpdir, .fini = remove_tmpdir)
{
    roundtrip_with(1, 0, PNG_FILTER_UP, Z_RLE);
    roundtrip_with(1, 0, PNG_FILTER_PAETH, Z_FILTERED);
    roundtrip_with(1, 1, 0, Z_RLE);
}

/* A GL readback as it comes (RGBA, rows bottom-up) gives the image the
 * pattern describes, and the same file as the RGB path. */
Test(png, rgbx_bottom_up_is_the_rgb_image, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const int w = 37, h = 23;
    uint8_t *rgb = calloc((size_t)3 * w * h, 1), *rgbx = calloc((size_t)4 * w * h, 1);
    fill_pattern(rgb, w, h, 3 * (size_t)w);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint8_t *q = rgbx + 4 * ((size_t)(h - 1 - y) * w + x);
            memcpy(q, rgb + 3 * ((size_t)y * w + x), 3);
            q[3] = (uint8_t)(200 + x);   /* must be dropped */
        }
    char a[128], b[128];
    path_in_tmp(a, sizeof a, "rgb.png");
    path_in_tmp(b, sizeof b, "rgbx.png");
    bk_png_write_opts o = {.zlib_level = 1, .filter_none = 1};
    bk_err err = {0};
    cr_assert_eq(bk_png_write_rgb(a, rgb, w, h, 3 * (size_t)w, &o, NULL, 0, &err), 0, "%s", err.msg);
    cr_assert_eq(bk_png_write_rgbx_flipped(b, rgbx, w, h, &o, NULL, 0, &err), 0, "%s", err.msg);
    bk_image img;
    cr_assert_eq(bk_png_read(b, 1, &img, &err), 0, "%s", err.msg);
    cr_assert(img.width == w && img.height == h);
    cr_expect_eq(memcmp(img.rgb, rgb, (size_t)3 * w * h), 0, "pixels differ from the pattern");
    bk_image_free(&img);
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    cr_assert(fa && fb);
    int same = 1, ca, cb;
    do {
        ca = fgetc(fa), cb = fgetc(fb);
        same = same && ca == cb;
    } while (ca != EOF && cb != EOF);
    fclose(fa);
    fclose(fb);
    cr_expect(same, "the two paths give different files");
    free(rgb);
    free(rgbx);
}

/* ---- frames written against a reference (bk_png_ref) ------------------- */

/* Inflates the file's IDAT chunks with zlib itself, which checks the
 * stream's Adler-32; returns the inflated length, -1 when the stream is
 * not one whole valid zlib stream. */
static long idat_inflate(const char *path, uint8_t *out, size_t cap)
{
    FILE *f = fopen(path, "rb");
    cr_assert_not_null(f);
    static uint8_t file[1 << 20];
    size_t n = fread(file, 1, sizeof file, f);
    fclose(f);
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    cr_assert_eq(inflateInit(&zs), Z_OK);
    zs.next_out = out;
    zs.avail_out = (uInt)cap;
    int rc = Z_OK;
    for (size_t i = 8; i + 12 <= n && rc == Z_OK;) {
        size_t len = (size_t)file[i] << 24 | (size_t)file[i + 1] << 16 | (size_t)file[i + 2] << 8 | file[i + 3];
        if (memcmp(file + i + 4, "IDAT", 4) == 0) {
            zs.next_in = file + i + 8;
            zs.avail_in = (uInt)len;
            rc = inflate(&zs, Z_NO_FLUSH);
        }
        i += 12 + len;
    }
    long got = rc == Z_STREAM_END ? (long)zs.total_out : -1;
    inflateEnd(&zs);
    return got;
}

/* RGBX rows bottom-up, as a GL readback, from top-down RGB. */
static void to_rgbx_flipped(const uint8_t *rgb, uint8_t *rgbx, int w, int h)
{
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            uint8_t *q = rgbx + 4 * ((size_t)(h - 1 - y) * w + x);
            memcpy(q, rgb + 3 * ((size_t)y * w + x), 3);
            q[3] = 255;
        }
}

/* Writes `frame` against `ref` (either may share rows with the other) and
 * checks that libpng decodes exactly the frame's pixels, that zlib finds
 * one valid stream of the filtered rows, and that the text survives. The
 * reference's pieces are made by one deflate engine, the frame's rows by
 * another (zlib, ISA-L's igzip): pieces of either concatenate. */
static void ref_case_engines(const uint8_t *ref_rgb, const uint8_t *rgb, int w, int h, const char *what,
                             int ref_engine, int engine, int codes)
{
    uint8_t *ref_x = malloc((size_t)4 * w * h), *x = malloc((size_t)4 * w * h);
    to_rgbx_flipped(ref_rgb, ref_x, w, h);
    to_rgbx_flipped(rgb, x, w, h);
    bk_png_write_opts ro = {.zlib_level = 1, .filter_none = 1, .deflate = ref_engine};
    bk_png_write_opts o = {.zlib_level = 1, .filter_none = 1, .deflate = engine, .codes = codes};
    bk_err err = {0};
    bk_png_ref *ref = bk_png_ref_alloc(ref_x, w, h, &ro, &err);
    cr_assert_not_null(ref, "%s", err.msg);
    char path[128];
    path_in_tmp(path, sizeof path, "ref.png");
    const bk_png_text text[] = { { "t_s", "1.5" }, { "scene", what } };
    cr_assert_eq(bk_png_write_rgbx_flipped_ref(path, x, w, h, &o, ref, text, 2, &err), 0, "%s", err.msg);
    bk_image img;
    cr_assert_eq(bk_png_read(path, 1, &img, &err), 0, "%s: %s", what, err.msg);
    cr_assert(img.width == w && img.height == h);
    cr_expect_eq(memcmp(img.rgb, rgb, (size_t)3 * w * h), 0, "%s: decoded pixels differ", what);
    cr_expect_str_eq(bk_image_text(&img, "scene"), what);
    bk_image_free(&img);
    size_t raw = (size_t)h * (1 + 3 * (size_t)w);
    uint8_t *inflated = malloc(raw + 16);
    cr_expect_eq(idat_inflate(path, inflated, raw + 16), (long)raw, "%s: not one valid zlib stream", what);
    free(inflated);
    bk_png_ref_free(ref);
    free(ref_x);
    free(x);
}

static void ref_case(const uint8_t *ref_rgb, const uint8_t *rgb, int w, int h, const char *what)
{
    /* the reference's engine, the frame's, the frame's codes with igzip */
    static const int engines[][3] = {{BK_PNG_DEFLATE_ZLIB, BK_PNG_DEFLATE_ZLIB, BK_PNG_CODES_DYNAMIC},
                                     {BK_PNG_DEFLATE_ISAL, BK_PNG_DEFLATE_ISAL, BK_PNG_CODES_DYNAMIC},
                                     {BK_PNG_DEFLATE_ISAL, BK_PNG_DEFLATE_ISAL, BK_PNG_CODES_FIXED},
                                     {BK_PNG_DEFLATE_ZLIB, BK_PNG_DEFLATE_ISAL, BK_PNG_CODES_DYNAMIC},
                                     {BK_PNG_DEFLATE_ZLIB, BK_PNG_DEFLATE_ISAL, BK_PNG_CODES_FIXED},
                                     {BK_PNG_DEFLATE_ISAL, BK_PNG_DEFLATE_ZLIB, BK_PNG_CODES_FIXED}};
    for (size_t k = 0; k < sizeof engines / sizeof *engines; k++) {
        char label[96];
        snprintf(label, sizeof label, "%s, engines %d/%d, codes %d", what, engines[k][0], engines[k][1],
                 engines[k][2]);
        ref_case_engines(ref_rgb, rgb, w, h, label, engines[k][0], engines[k][1], engines[k][2]);
    }
}

/* The engine asked for is the one that runs: igzip here (libisal2 is a
 * build dependency), zlib when asked, or at a level other than 1 in auto. */
Test(png, deflate_engine_is_the_one_asked_for)
{
    bk_err err = {0};
    bk_png_write_opts o = {.zlib_level = 1, .deflate = BK_PNG_DEFLATE_AUTO};
    const char *name = bk_png_deflate_describe(&o, &err);
    cr_assert_not_null(name, "%s", err.msg);
    cr_expect_str_eq(name, "igzip (ISA-L) level 1");
    o.deflate = BK_PNG_DEFLATE_ZLIB;
    cr_expect_str_eq(bk_png_deflate_describe(&o, &err), "zlib level 1");
    o = (bk_png_write_opts){.zlib_level = 6, .deflate = BK_PNG_DEFLATE_AUTO};
    cr_expect_str_eq(bk_png_deflate_describe(&o, &err), "zlib level 6");
    o.deflate = BK_PNG_DEFLATE_ISAL;
    cr_expect_str_eq(bk_png_deflate_describe(&o, &err), "igzip (ISA-L) level 1");
    o.codes = BK_PNG_CODES_FIXED;
    cr_expect_str_eq(bk_png_deflate_describe(&o, &err), "igzip (ISA-L) level 0, fixed codes");
    o.deflate = BK_PNG_DEFLATE_ZLIB;
    cr_expect_str_eq(bk_png_deflate_describe(&o, &err), "zlib level 6", "zlib ignores the codes");
}

/* Equal rows in every arrangement: none, all, the first and last, single
 * rows, runs across the 8-row blocks and a short last block (h = 29). */
Test(png, ref_rows_decode_to_the_frame, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const int w = 41, h = 29;
    size_t n = (size_t)3 * w * h, row = (size_t)3 * w;
    uint8_t *ref = malloc(n), *f = malloc(n);
    /* a reference with repeated rows (chained pieces find matches above) */
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int k = 0; k < 3; k++)
                ref[(size_t)y * row + 3 * (size_t)x + (size_t)k] = (uint8_t)(y < 10 ? 255 : x * 5 + k * 40 + (y / 4) * 9);
    for (int variant = 0; variant < 6; variant++) {
        memcpy(f, ref, n);
        for (int y = 0; y < h; y++) {
            int changed = variant == 0 ? 1 : variant == 1 ? 0 : variant == 2 ? (y > 0 && y < h - 1)
                        : variant == 3 ? y % 3 == 1 : variant == 4 ? (y >= 5 && y < 19) : y % 8 == 7;
            if (changed)
                f[(size_t)y * row + (size_t)(y % w) * 3] ^= 0x5a;
        }
        char what[32];
        snprintf(what, sizeof what, "variant %d", variant);
        ref_case(ref, f, w, h, what);
    }
    free(ref);
    free(f);
}

/* Reads a whole file (at most cap bytes) into buf; returns its length. */
static size_t file_bytes(const char *path, uint8_t *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    cr_assert_not_null(f, "%s", path);
    size_t n = fread(buf, 1, cap, f);
    fclose(f);
    return n;
}

/* Writes each of the frames against ref_a and ref_b and asserts the files
 * byte-equal and decoding to the frame. */
static void refs_write_alike(const bk_png_ref *ref_a, const bk_png_ref *ref_b, const uint8_t *const *frames,
                             int n_frames, int w, int h, const bk_png_write_opts *o, const char *what)
{
    static uint8_t fa[1 << 20], fb[1 << 20];
    uint8_t *x = malloc((size_t)4 * w * h);
    bk_err err = {0};
    char pa[128], pb[128];
    path_in_tmp(pa, sizeof pa, "a.png");
    path_in_tmp(pb, sizeof pb, "b.png");
    for (int k = 0; k < n_frames; k++) {
        to_rgbx_flipped(frames[k], x, w, h);
        cr_assert_eq(bk_png_write_rgbx_flipped_ref(pa, x, w, h, o, ref_a, NULL, 0, &err), 0, "%s", err.msg);
        cr_assert_eq(bk_png_write_rgbx_flipped_ref(pb, x, w, h, o, ref_b, NULL, 0, &err), 0, "%s", err.msg);
        size_t na = file_bytes(pa, fa, sizeof fa), nb = file_bytes(pb, fb, sizeof fb);
        cr_expect(na == nb && memcmp(fa, fb, na) == 0, "%s, frame %d: the files differ (%zu, %zu bytes)", what, k,
                  na, nb);
        bk_image img;
        cr_assert_eq(bk_png_read(pb, 1, &img, &err), 0, "%s: %s", what, err.msg);
        cr_expect_eq(memcmp(img.rgb, frames[k], (size_t)3 * w * h), 0, "%s, frame %d: decoded pixels differ", what,
                     k);
        bk_image_free(&img);
    }
    free(x);
}

/* A reference made from an earlier one (bk_png_ref_update: its pieces kept
 * where their rows and dictionaries are unchanged) gives the files a
 * reference made afresh gives, byte for byte: for a layer of repeated rows
 * (a piece's first row matches the row above it, in its dictionary)
 * changed in a band that ends inside a block, in one that ends at a block's
 * top (the block keeps its rows but not its dictionary), in one row,
 * everywhere, nowhere, and with an earlier reference of another size; at a width where a block's dictionary is cut
 * to the 32 KiB window; with each engine. The frames use pieces of every
 * kind: whole blocks, rows chained and alone. A piece kept against a
 * changed dictionary decodes to other pixels. */
Test(png, ref_update_gives_the_bytes_of_a_fresh_ref, .init = make_tmpdir, .fini = remove_tmpdir)
{
    static const int sizes[][2] = {{41, 45}, {1500, 20}};
    static const int engines[] = {BK_PNG_DEFLATE_ZLIB, BK_PNG_DEFLATE_ISAL};
    for (size_t si = 0; si < 2; si++) {
        int w = sizes[si][0], h = sizes[si][1];
        size_t n = (size_t)3 * w * h, row = (size_t)3 * w;
        uint8_t *a = malloc(n), *b = malloc(n), *f[3];
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                for (int k = 0; k < 3; k++)
                    a[(size_t)y * row + 3 * (size_t)x + (size_t)k] = (uint8_t)(y < 6 ? 250 : x * 5 + k * 40);
        for (int variant = 0; variant < 5; variant++) {
            memcpy(b, a, n);
            for (int y = 0; y < h; y++) {
                int changed = variant == 0 ? (y >= 9 && y < 13) : variant == 1 ? y == h / 2
                            : variant == 2 ? 1 : variant == 3 ? 0 : (y >= 13 && y < 16);
                if (changed)
                    for (int x = w / 3; x < w / 2; x++)
                        b[(size_t)y * row + 3 * (size_t)x] ^= 0x33;
            }
            for (int k = 0; k < 3; k++) {
                f[k] = malloc(n);
                memcpy(f[k], b, n);
                for (int y = 0; y < h; y++)
                    if (k == 1 ? y % 3 == 1 : k == 2 ? y % 2 == 0 : 0)
                        f[k][(size_t)y * row + (size_t)(y % w) * 3] ^= 0x5a;
            }
            uint8_t *ax = malloc((size_t)4 * w * h), *bx = malloc((size_t)4 * w * h), *small = calloc(4 * 9 * 9, 1);
            to_rgbx_flipped(a, ax, w, h);
            to_rgbx_flipped(b, bx, w, h);
            for (size_t e = 0; e < 2; e++) {
                bk_png_write_opts o = {.zlib_level = 1, .filter_none = 1, .deflate = engines[e]};
                bk_err err = {0};
                bk_png_ref *ra = bk_png_ref_alloc(ax, w, h, &o, &err);
                bk_png_ref *other = bk_png_ref_alloc(small, 9, 9, &o, &err);
                bk_png_ref *fresh = bk_png_ref_alloc(bx, w, h, &o, &err);
                bk_png_ref *upd = bk_png_ref_update(ra, bx, w, h, &o, &err);
                bk_png_ref *upd_other = bk_png_ref_update(other, bx, w, h, &o, &err);
                cr_assert(ra && other && fresh && upd && upd_other, "%s", err.msg);
                char what[96];
                snprintf(what, sizeof what, "%dx%d, variant %d, engine %d", w, h, variant, engines[e]);
                refs_write_alike(fresh, upd, (const uint8_t *const *)f, 3, w, h, &o, what);
                refs_write_alike(fresh, upd_other, (const uint8_t *const *)f, 3, w, h, &o, what);
                bk_png_ref_free(ra);
                bk_png_ref_free(other);
                bk_png_ref_free(fresh);
                bk_png_ref_free(upd);
                bk_png_ref_free(upd_other);
            }
            for (int k = 0; k < 3; k++)
                free(f[k]);
            free(ax);
            free(bx);
            free(small);
        }
        free(a);
        free(b);
    }
}

/* A frame of the renderer's size whose changed rows make runs far longer
 * than one buffer of the igzip engine (200 rows of 1801 bytes), over a
 * reference of noise that no engine can shrink (stored blocks). */
Test(png, ref_long_runs_and_incompressible_rows, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const int w = 600, h = 300;
    size_t n = (size_t)3 * w * h, row = (size_t)3 * w;
    uint8_t *ref = malloc(n), *f = malloc(n);
    uint32_t seed = 12345;
    for (size_t i = 0; i < n; i++) {
        seed = seed * 1664525u + 1013904223u;
        ref[i] = (uint8_t)(seed >> 24);
    }
    memcpy(f, ref, n);
    for (int y = 50; y < 250; y++)
        for (size_t i = 0; i < row; i++)
            f[(size_t)y * row + i] = (uint8_t)(i % 7 == 0 ? 255u - f[(size_t)y * row + i] : ((size_t)y + i / 3) & 0xffu);
    ref_case(ref, f, w, h, "long runs");
    free(ref);
    free(f);
}

/* A reference of another size is not used, and the frame is still right. */
Test(png, ref_of_another_size_is_ignored, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const int w = 16, h = 12;
    uint8_t *rgb = malloc((size_t)3 * w * h), *x = malloc((size_t)4 * w * h), *other = calloc((size_t)4 * 8 * 8, 1);
    fill_pattern(rgb, w, h, 3 * (size_t)w);
    to_rgbx_flipped(rgb, x, w, h);
    bk_png_write_opts o = {.zlib_level = 1, .filter_none = 1};
    bk_err err = {0};
    bk_png_ref *ref = bk_png_ref_alloc(other, 8, 8, &o, &err);
    cr_assert_not_null(ref);
    char path[128];
    path_in_tmp(path, sizeof path, "other.png");
    cr_assert_eq(bk_png_write_rgbx_flipped_ref(path, x, w, h, &o, ref, NULL, 0, &err), 0, "%s", err.msg);
    cr_assert_eq(bk_png_write_rgbx_flipped_ref(path, x, w, h, &o, NULL, NULL, 0, &err), 0, "%s", err.msg);
    bk_image img;
    cr_assert_eq(bk_png_read(path, 1, &img, &err), 0, "%s", err.msg);
    cr_expect_eq(memcmp(img.rgb, rgb, (size_t)3 * w * h), 0);
    bk_image_free(&img);
    bk_png_ref_free(ref);
    free(rgb);
    free(x);
    free(other);
}

Test(png, grey16_roundtrip_exact, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const int w = 300, h = 3;  /* 900 distinct 16-bit levels */
    uint16_t g[900];
    for (int i = 0; i < w * h; i++)
        g[i] = (uint16_t)(i * 72 + 11);
    char path[128];
    path_in_tmp(path, sizeof path, "g16.png");
    bk_err err = {0};
    cr_assert_eq(bk_png_write_grey16(path, g, w, h, NULL, NULL, 0, &err), 0, "%s", err.msg);
    bk_image img;
    cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
    cr_expect_null(img.rgb);
    double worst = 0;
    for (int i = 0; i < w * h; i++) {
        double e = fabs(img.lum[i] - g[i] / 65535.0);
        worst = e > worst ? e : worst;
    }
    /* float keeps 24 bits: 16-bit levels survive to ~6e-8. */
    cr_expect_lt(worst, 1e-7, "16-bit grey luminance error %g", worst);
    bk_image_free(&img);
}

/* Writes a PNG with libpng directly: the reference for formats that
 * bk_png cannot write itself. */
static void write_reference(const char *path, int w, int h, int depth, int color,
                            const png_color *palette, int n_palette, const uint8_t *rows)
{
    FILE *fp = fopen(path, "wb");
    cr_assert_not_null(fp);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    cr_assert(png && info);
    if (setjmp(png_jmpbuf(png)))
        cr_assert_fail("reference writer failed");
    png_init_io(png, fp);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, color, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (palette)
        png_set_PLTE(png, info, palette, n_palette);
    png_write_info(png, info);
    size_t rowbytes = png_get_rowbytes(png, info);
    for (int y = 0; y < h; y++)
        png_write_row(png, rows + (size_t)y * rowbytes);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    fclose(fp);
}

Test(png, grey16_independent_writer, .init = make_tmpdir, .fini = remove_tmpdir)
{
    /* Big-endian 16-bit samples 0, 1, 257, 32768, 65535. */
    const uint8_t row[10] = {0, 0, 0, 1, 1, 1, 0x80, 0, 0xff, 0xff};
    char path[128];
    path_in_tmp(path, sizeof path, "ref16.png");
    write_reference(path, 5, 1, 16, PNG_COLOR_TYPE_GRAY, NULL, 0, row);
    bk_image img;
    bk_err err = {0};
    cr_assert_eq(bk_png_read(path, 1, &img, &err), 0, "%s", err.msg);
    const double want[5] = {0, 1 / 65535.0, 257 / 65535.0, 32768 / 65535.0, 1};
    for (int i = 0; i < 5; i++)
        cr_expect_float_eq(img.lum[i], want[i], 1e-7, "sample %d", i);
    cr_expect_eq(img.rgb[3 * 4], 255);
    cr_expect_eq(img.rgb[3 * 3], 128);  /* 32768/257 = 127.5 rounds to 128 */
    bk_image_free(&img);
}

Test(png, palette_and_grey_alpha, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const png_color pal[2] = {{255, 0, 0}, {0, 0, 255}};
    const uint8_t prow[2] = {0, 1};
    char path[128];
    path_in_tmp(path, sizeof path, "pal.png");
    write_reference(path, 2, 1, 8, PNG_COLOR_TYPE_PALETTE, pal, 2, prow);
    bk_image img;
    bk_err err = {0};
    cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
    cr_expect_float_eq(img.lum[0], 0.2126, 1e-6);
    cr_expect_float_eq(img.lum[1], 0.0722, 1e-6);
    bk_image_free(&img);

    const uint8_t garow[4] = {51, 255, 204, 0};  /* alpha is ignored */
    path_in_tmp(path, sizeof path, "ga.png");
    write_reference(path, 2, 1, 8, PNG_COLOR_TYPE_GRAY_ALPHA, NULL, 0, garow);
    cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
    cr_expect_float_eq(img.lum[0], 0.2, 1e-6);
    cr_expect_float_eq(img.lum[1], 0.8, 1e-6);
    bk_image_free(&img);
}

Test(png, truncated_file_gives_error, .init = make_tmpdir, .fini = remove_tmpdir)
{
    const int w = 64, h = 64;
    uint8_t *rgb = malloc(3 * w * h);
    fill_pattern(rgb, w, h, 3 * w);
    char path[128];
    path_in_tmp(path, sizeof path, "trunc.png");
    bk_png_write_opts o = {.zlib_level = 0, .filter_none = 1};  /* stored: size known, so cutting hits IDAT */
    bk_err err = {0};
    cr_assert_eq(bk_png_write_rgb(path, rgb, w, h, 3 * w, &o, NULL, 0, &err), 0, "%s", err.msg);
    free(rgb);
    FILE *fp = fopen(path, "rb");
    fseek(fp, 0, SEEK_END);
    long size = ftell(fp);
    fclose(fp);
    const long cuts[3] = {12, 40, size / 2};  /* in IHDR, just after it, inside IDAT */
    for (int i = 0; i < 3; i++) {
        cr_assert_eq(truncate(path, cuts[i]), 0);
        bk_image img;
        err.msg[0] = 0;
        cr_expect_eq(bk_png_read(path, 0, &img, &err), -1, "cut at %ld", cuts[i]);
        cr_expect_not_null(strstr(err.msg, path), "message must name the file: %s", err.msg);
        cr_expect_null(img.lum);
    }
}

Test(png, non_png_and_missing_files, .init = make_tmpdir, .fini = remove_tmpdir)
{
    char path[128];
    path_in_tmp(path, sizeof path, "not.png");
    FILE *fp = fopen(path, "w");
    fputs("x_px,y_px\n1,2\n", fp);
    fclose(fp);
    bk_image img;
    bk_err err = {0};
    cr_expect_eq(bk_png_read(path, 0, &img, &err), -1);
    cr_expect_not_null(strstr(err.msg, path));
    cr_expect_not_null(strstr(err.msg, "not a PNG"), "%s", err.msg);

    path_in_tmp(path, sizeof path, "absent.png");
    cr_expect_eq(bk_png_read(path, 0, &img, &err), -1);
    cr_expect_not_null(strstr(err.msg, path));
}

Test(png, corrupt_crc_in_header_gives_error, .init = make_tmpdir, .fini = remove_tmpdir)
{
    uint8_t rgb[12] = {0};
    char path[128];
    path_in_tmp(path, sizeof path, "crc.png");
    bk_err err = {0};
    cr_assert_eq(bk_png_write_rgb(path, rgb, 2, 2, 6, NULL, NULL, 0, &err), 0, "%s", err.msg);
    FILE *fp = fopen(path, "r+b");
    fseek(fp, 8 + 8 + 3, SEEK_SET);  /* the width's low byte inside IHDR */
    fputc(0x7f, fp);
    fclose(fp);
    bk_image img;
    cr_expect_eq(bk_png_read(path, 0, &img, &err), -1);
    cr_expect_not_null(strstr(err.msg, path), "%s", err.msg);
}

Test(png, bad_write_arguments, .init = make_tmpdir, .fini = remove_tmpdir)
{
    uint8_t rgb[12] = {0};
    char path[128];
    path_in_tmp(path, sizeof path, "bad.png");
    bk_err err = {0};
    bk_png_write_opts o = {.zlib_level = 12, .filter_none = 1};
    cr_expect_eq(bk_png_write_rgb(path, rgb, 2, 2, 6, &o, NULL, 0, &err), -1);
    bk_png_text t = {"", "empty keyword"};
    cr_expect_eq(bk_png_write_rgb(path, rgb, 2, 2, 6, NULL, &t, 1, &err), -1);
    cr_expect_eq(bk_png_write_rgb("/nonexistent-dir/x.png", rgb, 2, 2, 6, NULL, NULL, 0, &err), -1);
    cr_expect_not_null(strstr(err.msg, "/nonexistent-dir/x.png"), "%s", err.msg);
}

/* The run's frames through igzip, in its fixed codes (the default) and in
 * codes built for each piece, and through zlib (ISA-L made unloadable)
 * decode to the same pixels; asking for igzip without the library is an
 * error before any frame, and auto falls back to zlib and says so. */
static void run_frames(const char *env, const char *set, const char *dir, int expect_status, char *err, size_t len)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "%s %s run paper-fast --frames-at 0.1,0.2 -q -o %s %s", env, bin(), dir, set);
    int st = support_sh(cmd, err, len);
    cr_assert_eq(st, expect_status, "%s: exit %d: %s", cmd, st, err);
}

/* Counts the deflate blocks of a PNG's image data by type (0 stored, 1
 * fixed codes, 2 dynamic codes): zlib's inflate stops at each block's end
 * (Z_BLOCK) and says how many bits of the last byte it took are unused;
 * the next block's three header bits follow them. */
static void idat_block_types(const char *path, int counts[3])
{
    static uint8_t file[1 << 20], idat[1 << 20], out[1 << 22];
    FILE *f = fopen(path, "rb");
    cr_assert_not_null(f, "%s", path);
    size_t n = fread(file, 1, sizeof file, f), m = 0;
    fclose(f);
    for (size_t i = 8; i + 12 <= n;) {
        size_t len = (size_t)file[i] << 24 | (size_t)file[i + 1] << 16 | (size_t)file[i + 2] << 8 | file[i + 3];
        if (memcmp(file + i + 4, "IDAT", 4) == 0) {
            memcpy(idat + m, file + i + 8, len);
            m += len;
        }
        i += 12 + len;
    }
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    cr_assert_eq(inflateInit(&zs), Z_OK);
    zs.next_in = idat;
    zs.avail_in = (uInt)m;
    zs.next_out = out;
    zs.avail_out = sizeof out;
    counts[0] = counts[1] = counts[2] = 0;
    for (int rc = Z_OK; rc == Z_OK;) {
        rc = inflate(&zs, Z_BLOCK);
        cr_assert(rc == Z_OK || rc == Z_STREAM_END, "%s: inflate: %d", path, rc);
        if (rc == Z_STREAM_END || !(zs.data_type & 128))
            continue;
        int unused = zs.data_type & 7;   /* the next header: after them, or at the next byte */
        const uint8_t *p = unused ? zs.next_in - 1 : zs.next_in;
        unsigned bits = p[0] | (unsigned)(p + 1 < idat + m ? p[1] : 0) << 8;
        int type = (int)((bits >> (unused ? 8 - unused : 0)) >> 1 & 3);
        cr_assert(type < 3, "%s: a block of the reserved type", path);
        counts[type]++;
    }
    inflateEnd(&zs);
}

static int file_has(const char *path, const char *text)
{
    char *s = support_slurp(path, NULL);
    int has = strstr(s, text) != NULL;
    free(s);
    return has;
}

Test(png, frames_by_either_engine_are_the_same_pixels, .init = make_tmpdir, .fini = remove_tmpdir)
{
    char a[128], b[128], c[128], d[128], pa[256], pb[256], msg[2000];
    path_in_tmp(a, sizeof a, "isal");
    path_in_tmp(b, sizeof b, "zlib");
    path_in_tmp(c, sizeof c, "none");
    path_in_tmp(d, sizeof d, "isal-dynamic");
    const char *gone = "BUCKLE_ISAL_LIB=/nonexistent/libisal-missing.so";
    run_frames("", "--set frames.png_deflate=isal", a, 0, msg, sizeof msg);
    run_frames("", "--set frames.png_deflate=isal --set frames.png_codes=dynamic", d, 0, msg, sizeof msg);
    run_frames(gone, "", b, 0, msg, sizeof msg);
    run_frames(gone, "--set frames.png_deflate=isal", c, 1, msg, sizeof msg);
    cr_expect(strstr(msg, "frames.png_deflate") && strstr(msg, "BUCKLE_ISAL_LIB"), "%s", msg);
    const char *const dirs[2] = {a, d}, *const says[2] = {"png_deflate = igzip (ISA-L) level 0, fixed codes",
                                                          "png_deflate = igzip (ISA-L) level 1"};
    int types[2][3];   /* deflate blocks by type (stored, fixed, dynamic), fixed codes and dynamic */
    snprintf(pb, sizeof pb, "%s/run.txt", b);
    cr_expect(file_has(pb, "png_deflate = zlib level 1"), "%s", pb);
    for (int i = 0; i < 2; i++) {
        snprintf(pa, sizeof pa, "%s/run.txt", dirs[i]);
        cr_expect(file_has(pa, says[i]), "%s: %s", pa, says[i]);
        snprintf(pa, sizeof pa, "%s/frames/frame_00002.png", dirs[i]);
        idat_block_types(pa, types[i]);
        cr_log_info("%s: %d stored, %d fixed, %d dynamic blocks", pa, types[i][0], types[i][1], types[i][2]);
        for (int k = 1; k <= 2; k++) {
            bk_image ia, ib;
            bk_err err = {0};
            snprintf(pa, sizeof pa, "%s/frames/frame_%05d.png", dirs[i], k);
            snprintf(pb, sizeof pb, "%s/frames/frame_%05d.png", b, k);
            cr_assert_eq(bk_png_read(pa, 1, &ia, &err), 0, "%s", err.msg);
            cr_assert_eq(bk_png_read(pb, 1, &ib, &err), 0, "%s", err.msg);
            cr_assert(ia.width == ib.width && ia.height == ib.height);
            cr_expect_eq(memcmp(ia.rgb, ib.rgb, (size_t)3 * ia.width * ia.height), 0, "%s: frame %d differs", pa, k);
            bk_image_free(&ia);
            bk_image_free(&ib);
        }
    }
    /* The same pieces both ways (the layer's, in whatever codes igzip's
     * level 1 chose for each, and the frame's own), so as many blocks; the
     * frame's own went from dynamic codes to fixed ones. */
    cr_expect_eq(types[0][1] + types[0][2], types[1][1] + types[1][2], "as many coded blocks");
    cr_expect_gt(types[0][1], types[1][1], "the frame's own pieces in fixed codes");
    cr_expect_lt(types[0][2], types[1][2], "and none of them in dynamic codes");
}

/* Names in tmpdir, sorted, joined by spaces. */
static void dir_names(char *out, size_t len)
{
    struct dirent **e;
    int n = scandir(tmpdir, &e, NULL, alphasort);
    cr_assert_geq(n, 0);
    out[0] = 0;
    for (int i = 0; i < n; i++) {
        if (e[i]->d_name[0] != '.')
            snprintf(out + strlen(out), len - strlen(out), "%s%s", out[0] ? " " : "", e[i]->d_name);
        free(e[i]);
    }
    free(e);
}

static void expect_image(const char *path, const uint8_t *rgb, int w, int h)
{
    bk_image img;
    bk_err e = {0};
    cr_assert_eq(bk_png_read(path, 1, &img, &e), 0, "%s", e.msg);
    cr_assert(img.width == w && img.height == h && memcmp(img.rgb, rgb, (size_t)3 * w * h) == 0,
              "%s holds another image", path);
    bk_image_free(&img);
}

/* An image appears whole or not at all: nothing at its name (and, where
 * the file system makes the file unnamed, nothing at all) until it is
 * whole; a rewrite replaces the old image in one step; an abandoned write
 * leaves the old one. Checked on the file system of /tmp, and the PNG
 * writer's files against libpng's decoding of them. */
Test(png, image_appears_whole_or_not_at_all, .init = make_tmpdir, .fini = remove_tmpdir)
{
    enum { W = 37, H = 11 };
    uint8_t a[3 * W * H], b[3 * W * H];
    fill_pattern(a, W, H, 3 * W);
    for (size_t i = 0; i < sizeof b; i++)
        b[i] = (uint8_t)(255 - a[i]);
    char path[128], names[512];
    path_in_tmp(path, sizeof path, "f.png");
    bk_png_write_opts po = {.zlib_level = 1};
    bk_err e = {0};

    bk_outblob o;
    cr_assert_eq(bk_outblob_open(&o, path, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_outblob_put(&o, "partial", 7), 0);
    dir_names(names, sizeof names);
    cr_expect_str_eq(names, o.unnamed ? "" : "f.png.tmp", "while written");
    cr_log_info("O_TMPFILE here: %s", o.unnamed ? "yes, the file had no name" : "no, f.png.tmp");
    bk_outblob_discard(&o);
    dir_names(names, sizeof names);
    cr_expect_str_eq(names, "", "an abandoned write leaves nothing");

    cr_assert_eq(bk_png_write_rgb(path, a, W, H, 3 * W, &po, NULL, 0, &e), 0, "%s", e.msg);
    expect_image(path, a, W, H);
    /* the second write replaces the first (linkat cannot: renamed) */
    cr_assert_eq(bk_png_write_rgb(path, b, W, H, 3 * W, &po, NULL, 0, &e), 0, "%s", e.msg);
    expect_image(path, b, W, H);
    dir_names(names, sizeof names);
    cr_expect_str_eq(names, "f.png", "one file, no temporary");

    cr_assert_eq(bk_outblob_open(&o, path, &e), 0, "%s", e.msg);
    cr_assert_eq(bk_outblob_put(&o, "not a png", 9), 0);
    bk_outblob_discard(&o);
    expect_image(path, b, W, H);
    dir_names(names, sizeof names);
    cr_expect_str_eq(names, "f.png", "the abandoned rewrite left the old image alone");

    /* a folder that does not exist: an error naming the file, nothing made */
    char bad[160];
    snprintf(bad, sizeof bad, "%s/no/such/dir/f.png", tmpdir);
    cr_assert_eq(bk_png_write_rgb(bad, a, W, H, 3 * W, &po, NULL, 0, &e), -1);
    cr_expect(strstr(e.msg, "no/such/dir/f.png") && strstr(e.msg, "cannot create"), "%s", e.msg);
}
