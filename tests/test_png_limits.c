/* test_png_limits: the PNG reader's bounds (issue 12, findings 2 and 3) on
 * files crafted byte by byte here (signature, chunks and CRCs written by
 * this test, not by libpng), and low bit depths read with their true grey
 * levels v / (2^depth - 1). */
#include <criterion/criterion.h>

#include <png.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <unistd.h>

#include "io/png.h"

static char dir[64], path[128];

static void setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/bk_test_pngl_XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/x.png", dir);
}

static void teardown(void)
{
    remove(path);
    rmdir(dir);
}

TestSuite(png_limits, .init = setup, .fini = teardown);

/* CRC-32 of PNG (ISO 3309, polynomial 0xedb88320), bit by bit. */
static uint32_t crc32_of(const uint8_t *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

static void put32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* Signature and an IHDR chunk (8-bit grey): 33 bytes at buf. libpng reads
 * the header up to the first IDAT before the size can be checked. */
static size_t header(uint8_t *buf, uint32_t w, uint32_t h)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    memcpy(buf, sig, 8);
    put32(buf + 8, 13);
    memcpy(buf + 12, "IHDR", 4);
    put32(buf + 16, w);
    put32(buf + 20, h);
    buf[24] = 8;   /* bit depth */
    buf[25] = 0;   /* grey */
    buf[26] = buf[27] = buf[28] = 0;
    put32(buf + 29, crc32_of(buf + 12, 17));
    return 33;
}

static void write_bytes(const uint8_t *b, size_t n)
{
    FILE *f = fopen(path, "wb");
    cr_assert_not_null(f);
    cr_assert_eq(fwrite(b, 1, n, f), n);
    fclose(f);
}

static long peak_rss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

Test(png_limits, text_chunk_declaring_2GB_fails_at_its_header)
{
    uint8_t b[64];
    size_t n = header(b, 4, 4);
    put32(b + n, 0x7fffffffu);   /* tEXt length 2^31 - 1 */
    memcpy(b + n + 4, "tEXt", 4);
    b[n + 8] = 'a';
    b[n + 9] = 0;
    n += 10;
    cr_assert_eq(n, 43);
    write_bytes(b, n);
    long before = peak_rss_kb();
    bk_image img;
    bk_err err = {0};
    cr_assert_eq(bk_png_read(path, 0, &img, &err), -1);
    cr_assert(strstr(err.msg, path), "%s", err.msg);
    cr_assert(strstr(err.msg, "too large"), "refused by the chunk limit, not by a failed 2 GB read: %s", err.msg);
    cr_assert_lt(peak_rss_kb() - before, 64 * 1024, "peak memory grew by %ld kB", peak_rss_kb() - before);
}

Test(png_limits, huge_dimensions_are_refused_before_allocating)
{
    uint8_t b[64];
    size_t n = header(b, 16384, 16384);
    put32(b + n, 0);   /* an empty IDAT chunk: the header ends there */
    memcpy(b + n + 4, "IDAT", 4);
    put32(b + n + 8, crc32_of(b + n + 4, 4));
    n += 12;
    write_bytes(b, n);
    long before = peak_rss_kb();
    bk_image img;
    bk_err err = {0};
    cr_assert_eq(bk_png_read(path, 0, &img, &err), -1);
    cr_assert(strstr(err.msg, "16384x16384 = 268.4 Mpx is over the limit of 64.0 Mpx per frame"), "%s", err.msg);
    cr_assert_null(img.lum);
    cr_assert_lt(peak_rss_kb() - before, 64 * 1024, "peak memory grew by %ld kB", peak_rss_kb() - before);
    /* a side over 65536 is refused by libpng's own user limit */
    n = header(b, 100000, 1);
    write_bytes(b, n);
    cr_assert_eq(bk_png_read(path, 0, &img, &err), -1);
    cr_assert(strstr(err.msg, "Image width exceeds user limit"), "%s", err.msg);
}

/* Writes a w x h grey image of `depth` bits with libpng's low-level API. */
static void write_grey(int depth, int w, int h, int interlace, unsigned (*level)(int x, int y))
{
    FILE *f = fopen(path, "wb");
    cr_assert_not_null(f);
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    cr_assert(png && info);
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)w, (png_uint_32)h, depth, PNG_COLOR_TYPE_GRAY,
                 interlace ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    int passes = png_set_interlace_handling(png);
    uint8_t row[64];
    for (int p = 0; p < passes; p++)
        for (int y = 0; y < h; y++) {
            memset(row, 0, sizeof row);
            for (int x = 0; x < w; x++) {
                unsigned v = level(x, y);
                int bit = x * depth;
                row[bit / 8] |= (uint8_t)(v << (8 - depth - bit % 8));
            }
            png_write_row(png, row);
        }
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    fclose(f);
}

static int g_depth;
static unsigned level_of(int x, int y) { return (unsigned)(x * 3 + y) % (1u << g_depth); }

Test(png_limits, low_bit_depths_keep_their_grey_levels)
{
    const int w = 21, h = 9;
    for (int interlace = 0; interlace < 2; interlace++)
        for (int depth = 1; depth <= 4; depth *= 2) {
            g_depth = depth;
            write_grey(depth, w, h, interlace, level_of);
            bk_image img;
            bk_err err = {0};
            cr_assert_eq(bk_png_read(path, 1, &img, &err), 0, "%s", err.msg);
            cr_assert_eq(img.width, w);
            cr_assert_eq(img.height, h);
            double full = (double)((1u << depth) - 1);
            for (int y = 0; y < h; y++)
                for (int x = 0; x < w; x++) {
                    double want = level_of(x, y) / full;
                    cr_assert_float_eq(img.lum[y * w + x], want, 1e-6, "depth %d interlace %d at (%d,%d): %g, not %g",
                                       depth, interlace, x, y, img.lum[y * w + x], want);
                }
            bk_image_free(&img);
        }
}

Test(png_limits, pixel_limit_can_be_raised)
{
    g_depth = 1;
    write_grey(1, 300, 200, 0, level_of);
    bk_image img;
    bk_err err = {0};
    cr_assert_eq(bk_png_read_max(path, 0, 59999, &img, &err), -1);
    cr_assert(strstr(err.msg, "over the limit"), "%s", err.msg);
    cr_assert_eq(bk_png_read_max(path, 0, 60000, &img, &err), 0, "%s", err.msg);
    bk_image_free(&img);
    setenv("BUCKLE_MAX_PIXELS", "59999", 1);
    cr_assert_eq(bk_png_max_pixels(), 59999);
    cr_assert_eq(bk_png_read(path, 0, &img, &err), -1);
    setenv("BUCKLE_MAX_PIXELS", "60000", 1);
    cr_assert_eq(bk_png_read(path, 0, &img, &err), 0, "%s", err.msg);
    bk_image_free(&img);
    unsetenv("BUCKLE_MAX_PIXELS");
    cr_assert_eq(bk_png_max_pixels(), (size_t)64000000);
}
