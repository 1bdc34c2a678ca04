/* png: owns all libpng use in buckle. Writes 8-bit RGB and 16-bit grey
 * images whole or not at all (bk_outblob) and reads any PNG into a
 * luminance image in [0,1], optionally keeping 8-bit RGB.
 *
 * libpng reports errors by calling our error callback, which records the
 * message and longjmps back into the function that set the jump buffer;
 * that function frees what it owns and returns -1 with a message naming the
 * file. Everything that must survive the longjmp and was changed after
 * setjmp is volatile, as C requires. */
#include "io/png.h"

#include "deflate.h"
#include "base/outfile.h"

#include <png.h>
#include <zlib.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The error-callback context: libpng's message, kept until we report it,
 * and the last warning, which often says why an error followed; and, when
 * writing, the file's bytes (all three are read after a longjmp). */
typedef struct pngio_ctx {
    char msg[200];
    char warn[120];
    bk_zbuf file;
} pngio_ctx;

static void pngio_on_error(png_structp png, png_const_charp msg)
{
    pngio_ctx *ctx = png_get_error_ptr(png);
    if (ctx) {
        if (ctx->warn[0])
            snprintf(ctx->msg, sizeof ctx->msg, "%s (%s)", msg ? msg : "unknown error", ctx->warn);
        else
            snprintf(ctx->msg, sizeof ctx->msg, "%s", msg ? msg : "unknown error");
    }
    png_longjmp(png, 1);
}

/* Warnings (e.g. a bad CRC in an ancillary chunk) do not stop a read, and
 * the library never prints, so they are only kept for the message of a
 * later error. One is an error: libpng reports a chunk over the
 * png_set_chunk_malloc_max limit as a (benign) warning and then still
 * allocates and reads the whole declared length, 2 GB for a 43-byte file. */
static void pngio_on_warning(png_structp png, png_const_charp msg)
{
    pngio_ctx *ctx = png_get_error_ptr(png);
    if (!ctx || !msg)
        return;
    snprintf(ctx->warn, sizeof ctx->warn, "%s", msg);
    if (strstr(msg, "chunk data is too large")) {
        ctx->warn[0] = 0;
        pngio_on_error(png, msg);
    }
}

/* Hard ceiling of any image, in pixels: small enough that 8 bytes per pixel
 * cannot overflow size_t on 32-bit hosts. */
#define BK_PNG_MAX_PIXELS ((size_t)1 << 28)
/* Largest ancillary chunk (text, ICC profile) read into memory, and most
 * ancillary chunks kept: our frames carry six short tEXt chunks. */
#define BK_PNG_MAX_CHUNK_BYTES ((png_alloc_size_t)1 << 20)
#define BK_PNG_MAX_CHUNKS 256
/* Longest side accepted (libpng's own default is 10^6). */
#define BK_PNG_MAX_SIDE 65536u

/* Fills a png_text array from the caller's pairs after checking the keyword
 * rules (1..79 characters), so libpng never rejects them mid-write. */
static int pngio_text_build(const bk_png_text *text, size_t n_text, png_text **out,
                          const char *path, bk_err *err)
{
    *out = NULL;
    if (n_text == 0)
        return 0;
    if (n_text > INT_MAX)
        return bk_err_set(err, "%s: too many tEXt chunks", path);
    png_text *t = calloc(n_text, sizeof *t);
    if (!t)
        return bk_err_nomem(err, path);
    for (size_t i = 0; i < n_text; i++) {
        size_t klen = text[i].key ? strlen(text[i].key) : 0;
        if (klen < 1 || klen > 79) {
            free(t);
            return bk_err_set(err, "%s: tEXt keyword %zu must have 1..79 characters", path, i);
        }
        t[i].compression = PNG_TEXT_COMPRESSION_NONE;
        /* libpng copies the strings; its struct is just not const-qualified. */
        t[i].key = (png_charp)(uintptr_t)text[i].key;
        t[i].text = (png_charp)(uintptr_t)(text[i].value ? text[i].value : "");
    }
    *out = t;
    return 0;
}

enum { ROWS_BOTTOM_UP = 1, ROWS_RGBX = 2 };

/* What a writer puts after the header: it sets its compression, calls
 * png_write_info and writes the image data and the end. */
typedef void (*pngio_body)(png_structp png, png_infop info, void *arg);

/* libpng writes the file into memory (bk_zbuf), so it reaches the disk in
 * one write; the one error possible there is running out of memory. */
static void pngio_mem_write(png_structp png, png_bytep data, size_t n)
{
    if (bk_zbuf_put(png_get_io_ptr(png), data, n) != 0)
        png_error(png, "out of memory");
}

static void pngio_mem_flush(png_structp png) { (void)png; }

/* One file writer for every pixel format and encoder: libpng's header and
 * tEXt chunks and the body, built in memory, then a file that appears at
 * path once whole. */
static int pngio_write_file(const char *path, int width, int height, int color_type,
                            int bit_depth, const bk_png_text *text, size_t n_text,
                            pngio_body body, void *arg, bk_err *err)
{
    png_text *built;
    if (pngio_text_build(text, n_text, &built, path, err))
        return -1;
    png_text *volatile ptext = built;   /* read after a longjmp */
    pngio_ctx ctx = {{0}, {0}, {0}};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx,
                                              pngio_on_error, pngio_on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info) {
        png_destroy_write_struct(&png, &info);
        free(ptext);
        return bk_err_nomem(err, path);
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(ptext);
        free(ctx.file.p);
        return bk_err_set(err, "%s: cannot write PNG: %s", path, ctx.msg);
    }
    png_set_write_fn(png, &ctx.file, pngio_mem_write, pngio_mem_flush);
    png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, bit_depth, color_type,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (ptext)
        png_set_text(png, info, ptext, (int)n_text);
    body(png, info, arg);
    png_destroy_write_struct(&png, &info);
    free(ptext);
    bk_outblob out;
    int rc = bk_outblob_open(&out, path, err);
    if (rc == 0) {
        bk_outblob_put(&out, ctx.file.p, ctx.file.len);
        rc = bk_outblob_publish(&out, err);
    }
    free(ctx.file.p);
    return rc;
}

typedef struct rows_arg {
    const uint8_t *rows;
    int height, level;
    size_t stride;
    unsigned layout;
    const bk_png_write_opts *opts;
} rows_arg;

static void rows_body(png_structp png, png_infop info, void *arg)
{
    const rows_arg *a = arg;
    const bk_png_write_opts *opts = a->opts;
    png_set_compression_level(png, a->level);
    if (opts && opts->strategy)
        png_set_compression_strategy(png, opts->strategy);
    if (!opts || opts->filter_none)
        png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_NONE);
    else if (opts->filter)
        png_set_filter(png, PNG_FILTER_TYPE_BASE, opts->filter);
    png_write_info(png, info);
    if (a->layout & ROWS_RGBX)
        png_set_filler(png, 0, PNG_FILLER_AFTER);   /* on write: strips the 4th byte */
    for (int y = 0; y < a->height; y++)
        png_write_row(png, a->rows + (size_t)(a->layout & ROWS_BOTTOM_UP ? a->height - 1 - y : y) *
                                         a->stride);
    png_write_end(png, info);
}

/* One writer for every pixel format through libpng's own compression:
 * `rows` holds `height` rows `stride` bytes apart, already in PNG byte
 * order (16-bit samples big-endian); ROWS_BOTTOM_UP: the last row is the
 * image's top; ROWS_RGBX: RGB pixels of 4 bytes whose 4th libpng drops. */
/* What every writer checks first: a path, pixels, and a size libpng and
 * this module's limit accept. */
static int png_args_check(const char *path, const void *pixels, int width, int height, bk_err *err)
{
    if (!path || !pixels || width <= 0 || height <= 0)
        return bk_err_set(err, "%s: bad image arguments", path ? path : "(null)");
    if ((size_t)width * (size_t)height > BK_PNG_MAX_PIXELS)
        return bk_err_set(err, "%s: image %dx%d too large", path, width, height);
    return 0;
}

static int pngio_write_rows(const char *path, const uint8_t *rows, int width, int height,
                          size_t stride, int color_type, int bit_depth, unsigned layout,
                          const bk_png_write_opts *opts, const bk_png_text *text,
                          size_t n_text, bk_err *err)
{
    if (png_args_check(path, rows, width, height, err))
        return -1;
    int level = opts ? opts->zlib_level : 1;
    if (level < 0 || level > 9)
        return bk_err_set(err, "%s: zlib level %d outside 0..9", path, level);
    rows_arg a = { rows, height, level, stride, layout, opts };
    return pngio_write_file(path, width, height, color_type, bit_depth, text, n_text, rows_body,
                            &a, err);
}

int bk_png_write_rgb(const char *path, const uint8_t *rgb, int width, int height,
                     size_t stride, const bk_png_write_opts *opts,
                     const bk_png_text *text, size_t n_text, bk_err *err)
{
    if (width > 0 && stride < 3 * (size_t)width)
        return bk_err_set(err, "%s: stride %zu shorter than a row", path ? path : "(null)", stride);
    return pngio_write_rows(path, rgb, width, height, stride, PNG_COLOR_TYPE_RGB, 8, 0, opts, text,
                          n_text, err);
}

int bk_png_write_rgbx_flipped(const char *path, const uint8_t *rgbx, int width, int height,
                              const bk_png_write_opts *opts, const bk_png_text *text,
                              size_t n_text, bk_err *err)
{
    return pngio_write_rows(path, rgbx, width, height, 4 * (size_t)(width > 0 ? width : 0),
                            PNG_COLOR_TYPE_RGB, 8, ROWS_BOTTOM_UP | ROWS_RGBX, opts, text, n_text,
                            err);
}

/* ---- frames that share rows with a reference ---------------------------- */

/* The image data of a PNG is one zlib stream. Raw deflate output that ends
 * with Z_SYNC_FLUSH is byte-aligned, and a piece made by a fresh compressor
 * refers to nothing before it, so such pieces concatenate into one valid
 * deflate stream: the reference's rows are compressed once and the bytes
 * reused. Pieces come per row and per block of REF_BLOCK rows (a piece
 * costs about 15 bytes of its own, so long runs of reused rows go by
 * blocks), each also compressed with the rows above as its dictionary
 * (rows repeat downwards: backgrounds, the colour bar), which is valid
 * where those rows of the frame are the reference's too. A run of other
 * rows is compressed with the frame's row above as its dictionary. The
 * stream is framed by hand (header, pieces, an empty final block, the
 * Adler-32 of all filtered rows) and written with png_write_chunk; libpng
 * still writes the signature, header, text and CRCs. */
enum { REF_BLOCK = 8 };

/* A run of changed rows goes on through rows equal to the reference when
 * another changed row follows within this many bytes, half the deflate
 * window: the next changed rows then still have those of the run before
 * in reach. A new run starts the matcher afresh with one row of dictionary,
 * so a line of text finds the glyphs of the line above only within a run:
 * the gap between a frame's two lines of labels (9 rows) is such a
 * stretch, and ending the run there made paper-slow's frames 2.9 %
 * larger. Over longer gaps little of the run before stays in the window,
 * and compressing the rows between costs more than it saves: with the
 * trace (its rows 10 to 18 below the ribbon's in many frames) a bridge of
 * the whole window took 5.7 % more of the encoders' instructions than
 * this one for 0.46 % fewer bytes (callgrind; without the trace the same
 * bytes and 0.3 %). */
enum { BRIDGE_BYTES = 16384 };

/* A piece covers rows [first, first + n): units 0..height-1 are the rows,
 * then the blocks. */
struct bk_png_ref {
    int width, height, level, strategy, engine, n_blocks;
    uint8_t *rgbx;       /* the reference as given: 4*width bytes a row, bottom-up */
    uint8_t *z;          /* the pieces, one after another */
    size_t *z_off;       /* 2*units+1 offsets into z: unit u alone at [2u, 2u+1),
                            after the rows above it at [2u+1, 2u+2) */
    uLong *adler;        /* Adler-32 of each unit's filtered rows */
};

/* Filter byte 0 (none), then RGB from one RGBX row. Each pixel is one
 * 4-byte copy whose fourth byte the next pixel overwrites (one load and
 * one store a pixel instead of three each); the last pixel copies 3. */
static void row_pack(uint8_t *dst, const uint8_t *rgbx, int width)
{
    *dst++ = 0;
    int x = 0;
    for (; x + 1 < width; x++, rgbx += 4, dst += 3)
        memcpy(dst, rgbx, 4);
    if (x < width)
        memcpy(dst, rgbx, 3);
}

static int opts_level(const bk_png_write_opts *opts) { return opts ? opts->zlib_level : 1; }
static int opts_strategy(const bk_png_write_opts *opts) { return opts ? opts->strategy : 0; }
static int opts_engine(const bk_png_write_opts *opts) { return opts ? opts->deflate : BK_PNG_DEFLATE_AUTO; }
static int opts_fixed(const bk_png_write_opts *opts) { return opts && opts->codes == BK_PNG_CODES_FIXED; }

const char *bk_png_deflate_describe(const bk_png_write_opts *opts, bk_err *err)
{
    return bk_deflater_describe(opts_engine(opts), opts_level(opts), opts_fixed(opts), err);
}

/* The dictionary of a chained piece: as many bytes above its first row as
 * it holds itself (one row for a row, a block for a block), at most the
 * 32 KiB window. */
static size_t dict_len(size_t first, size_t n, size_t row1)
{
    size_t above = first * row1, len = n * row1;
    if (len > above)
        len = above;
    return len > 32768 ? 32768 : len;
}

/* Whether prev's pieces can stand for a new reference's: the same size
 * and compression (each piece was made by a fresh compressor from its rows
 * and dictionary alone, so equal inputs give equal bytes). */
static int ref_pieces_match(const bk_png_ref *prev, int width, int height, const bk_png_write_opts *opts)
{
    return prev && prev->width == width && prev->height == height && prev->level == opts_level(opts) &&
           prev->strategy == opts_strategy(opts) && prev->engine == opts_engine(opts);
}

/* Filters rows [y0, y1) (top-down) of the bottom-up rgbx into flt, those
 * not yet there. */
static void rows_pack(uint8_t *flt, uint8_t *packed, const uint8_t *rgbx, int width, size_t h, size_t y0,
                      size_t y1)
{
    size_t row4 = 4 * (size_t)width, row1 = 1 + 3 * (size_t)width;
    for (size_t y = y0; y < y1; y++)
        if (!packed[y]) {
            row_pack(flt + y * row1, rgbx + (h - 1 - y) * row4, width);
            packed[y] = 1;
        }
}

bk_png_ref *bk_png_ref_update(const bk_png_ref *prev, const uint8_t *rgbx, int width, int height,
                              const bk_png_write_opts *opts, bk_err *err)
{
    int level = opts_level(opts);
    if (!rgbx || width <= 0 || height <= 0 || (size_t)width * (size_t)height > BK_PNG_MAX_PIXELS ||
        level < 0 || level > 9) {
        bk_err_set(err, "png: bad reference image arguments");
        return NULL;
    }
    if (!ref_pieces_match(prev, width, height, opts))
        prev = NULL;
    size_t row4 = 4 * (size_t)width, row1 = 1 + 3 * (size_t)width, h = (size_t)height;
    size_t nb = (h + REF_BLOCK - 1) / REF_BLOCK, units = h + nb;
    /* one block: the record, the pieces' offsets and checksums, the pixels */
    bk_png_ref *r = malloc(sizeof *r + sizeof *r->z_off * (2 * units + 1) + sizeof *r->adler * units + row4 * h);
    uint8_t *flt = malloc(row1 * h);   /* the rows filtered, top-down, as a piece needs them */
    uint8_t *packed = calloc(h, 1);     /* which rows of flt are filled */
    /* diff_upto[y]: how many of the rows above row y (top-down) differ from
     * prev's, so that a range's count is one subtraction */
    size_t *diff_upto = prev ? malloc(sizeof *diff_upto * (h + 1)) : NULL;
    bk_deflater *d = NULL;
    bk_zbuf b = {0};
    if (!r || !flt || !packed || (prev && !diff_upto)) {
        free(r);
        r = NULL;
        goto nomem;
    }
    *r = (bk_png_ref){ width, height, level, opts_strategy(opts), opts_engine(opts), (int)nb,
                       NULL, NULL, NULL, NULL };
    r->z_off = (size_t *)(r + 1);
    r->adler = (uLong *)(r->z_off + 2 * units + 1);
    r->rgbx = (uint8_t *)(r->adler + units);
    memcpy(r->rgbx, rgbx, row4 * h);
    if (prev) {
        diff_upto[0] = 0;
        for (size_t y = 0; y < h; y++) {
            size_t at = (h - 1 - y) * row4;
            diff_upto[y + 1] = diff_upto[y] + (memcmp(rgbx + at, prev->rgbx + at, row4) != 0);
        }
    }
    if (!(d = bk_deflater_for_thread(opts_engine(opts), level, r->strategy, err)))
        goto fail;
    for (size_t u = 0; u < units; u++) {
        size_t first = u < h ? u : (u - h) * REF_BLOCK;
        size_t n = u < h ? 1 : (first + REF_BLOCK <= h ? REF_BLOCK : h - first);
        const uint8_t *data = flt + first * row1;
        /* a unit whose rows are prev's has prev's checksum, and its pieces
         * need no row filtered but those of a dictionary that changed */
        int same = prev && diff_upto[first + n] == diff_upto[first];
        if (!same)
            rows_pack(flt, packed, rgbx, width, h, first, first + n);
        r->adler[u] = same ? prev->adler[u] : adler32(adler32(0L, Z_NULL, 0), data, (uInt)(n * row1));
        for (int chained = 0; chained < 2; chained++) {
            size_t dl = chained ? dict_len(first, n, row1) : 0;
            size_t k = 2 * u + (size_t)chained, from = first - (dl + row1 - 1) / row1;
            r->z_off[k] = b.len;
            if (prev && diff_upto[first + n] == diff_upto[from]) {   /* its rows and dictionary as before */
                if (bk_zbuf_put(&b, prev->z + prev->z_off[k], prev->z_off[k + 1] - prev->z_off[k]) != 0)
                    goto nomem;
                continue;
            }
            rows_pack(flt, packed, rgbx, width, h, from, first + n);
            if (bk_deflater_start(d, data - dl, dl, 0) != 0 || bk_deflater_add(d, &b, data, n * row1, 1) != 0)
                goto nomem;
        }
    }
    r->z_off[2 * units] = b.len;
    r->z = b.p;
    free(flt);
    free(packed);
    free(diff_upto);
    return r;
nomem:
    bk_err_nomem(err, "png: reference image");
fail:
    free(b.p);
    free(flt);
    free(packed);
    free(diff_upto);
    bk_png_ref_free(r);
    return NULL;
}

bk_png_ref *bk_png_ref_alloc(const uint8_t *rgbx, int width, int height,
                             const bk_png_write_opts *opts, bk_err *err)
{
    return bk_png_ref_update(NULL, rgbx, width, height, opts, err);
}

void bk_png_ref_free(bk_png_ref *ref)
{
    if (ref)
        free(ref->z);
    free(ref);
}

/* Appends reference unit u's piece (chained or alone) and its checksum. */
static int ref_put(const bk_png_ref *ref, size_t u, int chained, size_t bytes, bk_zbuf *b,
                   uLong *adler)
{
    size_t k = 2 * u + (size_t)chained;
    *adler = adler32_combine(*adler, ref->adler[u], (z_off_t)bytes);
    return bk_zbuf_put(b, ref->z + ref->z_off[k], ref->z_off[k + 1] - ref->z_off[k]);
}

/* The zlib stream of the image: the reference's pieces where rows are
 * equal to it, the other rows compressed here, a fresh compressor for
 * each run of them. */
static int idat_build(const uint8_t *rgbx, int width, int height, const bk_png_write_opts *opts,
                      const bk_png_ref *ref, const uint8_t *changed, bk_zbuf *b, bk_err *err)
{
    size_t row4 = 4 * (size_t)width, row1 = 1 + 3 * (size_t)width, h = (size_t)height;
    bk_deflater *d = bk_deflater_for_thread(opts_engine(opts), opts_level(opts), opts_strategy(opts), err);
    if (!d)
        return -1;
    uint8_t *above = bk_malloc_n(1, row1, err, "a PNG row");
    if (!above)
        return -1;
    /* CMF 0x78: deflate, 32 KiB window; FLG: the level class, check bits */
    uint8_t head[2] = { 0x78, (uint8_t)(bk_deflater_flevel(d) << 6) };
    head[1] = (uint8_t)(head[1] + 31 - (0x78 * 256 + head[1]) % 31);
    uLong adler = adler32(0L, Z_NULL, 0);
    int rc = bk_zbuf_put(b, head, 2), in_run = 0;
    size_t same_above = 0;   /* rows just above y equal to the reference's */
    size_t bridge_to = 0;    /* rows above this one go into the run whatever they hold */
    size_t bridge_rows = BRIDGE_BYTES / row1;
#define ROW_OF(img, y) ((img) + (h - 1 - (y)) * row4)
#define SAME(y) ((changed && !changed[y]) || memcmp(ROW_OF(rgbx, y), ROW_OF(ref->rgbx, y), row4) == 0)
    for (size_t y = 0; y < h && rc == 0;) {
        const uint8_t *src = ROW_OF(rgbx, y);
        if (ref && in_run && y >= bridge_to && SAME(y)) {
            size_t k = 1;
            while (k <= bridge_rows && y + k < h && SAME(y + k))
                k++;
            if (k <= bridge_rows && y + k < h)
                bridge_to = y + k;
        }
        if (ref && y >= bridge_to && SAME(y)) {
            if (in_run)
                rc = bk_deflater_add(d, b, NULL, 0, 1);
            in_run = 0;
            size_t n = y % REF_BLOCK == 0 ? (y + REF_BLOCK <= h ? REF_BLOCK : h - y) : 1, k = 1;
            while (n > 1 && k < n && SAME(y + k))
                k++;
            if (n > 1 && k == n) {   /* a whole block */
                size_t u = h + y / REF_BLOCK;
                if (rc == 0)
                    rc = ref_put(ref, u, y > 0 && same_above >= n, n * row1, b, &adler);
            } else {
                n = 1;
                if (rc == 0)
                    rc = ref_put(ref, y, same_above >= 1, row1, b, &adler);
            }
            same_above += n;
            y += n;
            continue;
        }
        if (!in_run) {
            if (y > 0)
                row_pack(above, ROW_OF(rgbx, y - 1), width);   /* as the decoder has it */
            rc = bk_deflater_start(d, above, y > 0 ? row1 : 0, opts_fixed(opts));
        }
        in_run = 1;
        same_above = 0;
        uint8_t *in = rc == 0 ? bk_deflater_row(d, row1) : NULL;
        if (!in) {
            rc = -1;
            break;
        }
        row_pack(in, src, width);
        adler = bk_deflater_adler32(d, (uint32_t)adler, in, row1);
        rc = bk_deflater_add_row(d, b);
        y++;
    }
#undef SAME
#undef ROW_OF
    /* the last run, then an empty final block */
    if (rc == 0 && in_run)
        rc = bk_deflater_add(d, b, NULL, 0, 1);
    if (rc == 0)
        rc = bk_deflater_finish(d, b);
    free(above);
    uint8_t tail[4] = { (uint8_t)(adler >> 24), (uint8_t)(adler >> 16), (uint8_t)(adler >> 8),
                        (uint8_t)adler };
    if (rc == 0)
        rc = bk_zbuf_put(b, tail, 4);
    return rc == 0 ? 0 : bk_err_nomem(err, "a PNG's image data");
}

typedef struct idat_arg {
    const bk_zbuf *b;
} idat_arg;

static void idat_body(png_structp png, png_infop info, void *arg)
{
    const idat_arg *a = arg;
    png_write_info(png, info);
    png_write_chunk(png, (png_const_bytep) "IDAT", a->b->p, a->b->len);
    png_write_chunk(png, (png_const_bytep) "IEND", NULL, 0);
}

int bk_png_write_rgbx_flipped_ref(const char *path, const uint8_t *rgbx, int width, int height,
                                  const bk_png_write_opts *opts, const bk_png_ref *ref,
                                  const bk_png_text *text, size_t n_text, bk_err *err)
{
    return bk_png_write_rgbx_flipped_ref_rows(path, rgbx, width, height, opts, ref, NULL, text,
                                              n_text, err);
}

int bk_png_write_rgbx_flipped_ref_rows(const char *path, const uint8_t *rgbx, int width,
                                       int height, const bk_png_write_opts *opts,
                                       const bk_png_ref *ref, const uint8_t *changed,
                                       const bk_png_text *text, size_t n_text, bk_err *err)
{
    if (png_args_check(path, rgbx, width, height, err))
        return -1;
    int level = opts_level(opts), strategy = opts_strategy(opts);
    if (level < 0 || level > 9)
        return bk_err_set(err, "%s: zlib level %d outside 0..9", path, level);
    if (ref && (ref->width != width || ref->height != height || ref->level != level ||
                ref->strategy != strategy))
        ref = NULL;
    bk_zbuf b = {0};
    if (idat_build(rgbx, width, height, opts, ref, changed, &b, err) != 0) {
        free(b.p);
        return bk_err_prefix(err, path);
    }
    int rc;
    if (b.len > PNG_UINT_31_MAX) {
        rc = bk_err_set(err, "%s: image data over 2 GiB", path);
    } else {
        idat_arg a = { &b };
        rc = pngio_write_file(path, width, height, PNG_COLOR_TYPE_RGB, 8, text, n_text, idat_body,
                              &a, err);
    }
    free(b.p);
    return rc;
}

int bk_png_write_grey16(const char *path, const uint16_t *grey, int width, int height,
                        const bk_png_write_opts *opts, const bk_png_text *text,
                        size_t n_text, bk_err *err)
{
    if (png_args_check(path, grey, width, height, err))
        return -1;
    size_t n = (size_t)width * (size_t)height;
    uint8_t *be = malloc(2 * n);
    if (!be)
        return bk_err_nomem(err, path);
    /* PNG stores 16-bit samples big-endian whatever the host. */
    for (size_t i = 0; i < n; i++) {
        be[2 * i] = (uint8_t)(grey[i] >> 8);
        be[2 * i + 1] = (uint8_t)(grey[i] & 0xff);
    }
    int rc = pngio_write_rows(path, be, width, height, 2 * (size_t)width, PNG_COLOR_TYPE_GRAY, 16, 0,
                            opts, text, n_text, err);
    free(be);
    return rc;
}

/* Converts the decoded rows (grey or RGB, 8 or 16 bits, no alpha) into the
 * bk_image's luminance and optional RGB. Luminance uses the Rec. 709 weights
 * on the stored (gamma-encoded) values: the tracker only needs a monotone
 * brightness, not linear light. */
static void pngio_rows_convert(const uint8_t *rows, size_t rowbytes, int y0, int width, int height,
                             int channels, int bit_depth, bk_image *img)
{
    const double wr = 0.2126, wg = 0.7152, wb = 0.0722;
    const double full = bit_depth == 16 ? 65535.0 : 255.0;
    for (int y = y0; y < y0 + height; y++) {
        const uint8_t *row = rows + (size_t)(y - y0) * rowbytes;
        for (int x = 0; x < width; x++) {
            double c[3] = {0, 0, 0};
            for (int k = 0; k < channels; k++) {
                size_t i = (size_t)x * (size_t)channels + (size_t)k;
                c[k] = bit_depth == 16 ? (double)((row[2 * i] << 8) | row[2 * i + 1])
                                       : (double)row[i];
            }
            if (channels == 1)
                c[1] = c[2] = c[0];
            size_t p = (size_t)y * (size_t)width + (size_t)x;
            img->lum[p] = (float)((wr * c[0] + wg * c[1] + wb * c[2]) / full);
            if (img->rgb)
                for (int k = 0; k < 3; k++)
                    img->rgb[3 * p + (size_t)k] =
                        (uint8_t)(bit_depth == 16 ? (c[k] * 255.0 / 65535.0 + 0.5) : c[k]);
        }
    }
}

static int pngio_text_copy(png_structp png, png_infop info, bk_image *img)
{
    png_textp t = NULL;
    int n = png_get_text(png, info, &t, NULL);
    if (n <= 0)
        return 0;
    img->text_keys = calloc((size_t)n, sizeof *img->text_keys);
    img->text_values = calloc((size_t)n, sizeof *img->text_values);
    if (!img->text_keys || !img->text_values)
        return -1;
    for (int i = 0; i < n; i++) {
        const char *v = t[i].text ? t[i].text : "";
        img->text_keys[i] = malloc(strlen(t[i].key) + 1);
        img->text_values[i] = malloc(strlen(v) + 1);
        img->n_text = (size_t)i + 1;
        if (!img->text_keys[i] || !img->text_values[i])
            return -1;
        strcpy(img->text_keys[i], t[i].key);
        strcpy(img->text_values[i], v);
    }
    return 0;
}

/* Asks libpng for 8- or 16-bit grey or RGB without alpha, whatever the file
 * holds; returns the channel count and sets *bit_depth. */
static int pngio_read_setup(png_structp png, png_infop info, int *bit_depth)
{
    int color = png_get_color_type(png, info);
    /* Palette to RGB, grey below 8 bits to 8, tRNS to alpha (then dropped). */
    png_set_expand(png);
    if (color & PNG_COLOR_MASK_ALPHA || png_get_valid(png, info, PNG_INFO_tRNS))
        png_set_strip_alpha(png);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    *bit_depth = png_get_bit_depth(png, info);
    return png_get_channels(png, info);
}

size_t bk_png_max_pixels(void)
{
    const char *v = getenv("BUCKLE_MAX_PIXELS");
    if (v && *v) {
        char *end;
        errno = 0;
        unsigned long long x = strtoull(v, &end, 10);
        if (*end == 0 && errno == 0 && x > 0)
            return x > BK_PNG_MAX_PIXELS ? BK_PNG_MAX_PIXELS : (size_t)x;
    }
    return BK_PNG_DEFAULT_MAX_PIXELS;
}

/* Limits set before the first chunk is read. libpng's defaults let a
 * 43-byte file whose tEXt chunk declares 2^31-1 bytes allocate and read
 * 2 GB before failing; these make it fail at the chunk header. */
static void pngio_read_limits(png_structp png)
{
    /* the product of the sides is checked after the header */
    png_set_user_limits(png, BK_PNG_MAX_SIDE, BK_PNG_MAX_SIDE);
    png_set_chunk_malloc_max(png, BK_PNG_MAX_CHUNK_BYTES);
    png_set_chunk_cache_max(png, BK_PNG_MAX_CHUNKS);
}

int bk_png_read(const char *path, int keep_rgb, bk_image *img, bk_err *err)
{
    return bk_png_read_max(path, keep_rgb, bk_png_max_pixels(), img, err);
}

int bk_png_read_max(const char *path, int keep_rgb, size_t max_pixels, bk_image *img, bk_err *err)
{
    memset(img, 0, sizeof *img);
    if (!path)
        return bk_err_set(err, "(null): no path");
    /* volatile: read after the setjmp below */
    volatile size_t limit = max_pixels == 0 || max_pixels > BK_PNG_MAX_PIXELS ? BK_PNG_MAX_PIXELS : max_pixels;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return bk_err_set(err, "%s: cannot open: %s", path, strerror(errno));
    uint8_t sig[8];
    size_t got = fread(sig, 1, sizeof sig, fp);
    if (got != sizeof sig || png_sig_cmp(sig, 0, sizeof sig) != 0) {
        fclose(fp);
        return bk_err_set(err, "%s: not a PNG file (bad signature)", path);
    }
    pngio_ctx ctx = {{0}, {0}, {0}};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, pngio_on_error,
                                             pngio_on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!png || !info) {
        png_destroy_read_struct(&png, &info, NULL);
        fclose(fp);
        return bk_err_nomem(err, path);
    }
    uint8_t *volatile rows = NULL;
    png_bytep *volatile ptrs = NULL;
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        fclose(fp);
        free(rows);
        free(ptrs);
        bk_image_free(img);
        return bk_err_set(err, "%s: malformed or truncated PNG: %s", path, ctx.msg);
    }
    png_init_io(png, fp);
    png_set_sig_bytes(png, (int)sizeof sig);
    pngio_read_limits(png);
    png_read_info(png, info);
    png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    if ((size_t)w * (size_t)h > limit) {
        snprintf(ctx.msg, sizeof ctx.msg,
                 "%ux%u = %.1f Mpx is over the limit of %.1f Mpx per frame (raise it with BUCKLE_MAX_PIXELS)",
                 (unsigned)w, (unsigned)h, (double)w * (double)h / 1e6, (double)limit / 1e6);
        png_destroy_read_struct(&png, &info, NULL);
        fclose(fp);
        return bk_err_set(err, "%s: image too large: %s", path, ctx.msg);
    }
    int interlaced = png_get_interlace_type(png, info) != PNG_INTERLACE_NONE;
    int bit_depth;
    int channels = pngio_read_setup(png, info, &bit_depth);
    size_t rowbytes = png_get_rowbytes(png, info);
    if ((channels != 1 && channels != 3) || (bit_depth != 8 && bit_depth != 16) ||
        rowbytes != (size_t)w * (size_t)channels * (size_t)(bit_depth / 8))
        png_error(png, "unsupported pixel format after conversion");
    img->width = (int)w;
    img->height = (int)h;
    img->lum = malloc(sizeof *img->lum * (size_t)w * h);
    img->rgb = keep_rgb ? malloc(3 * (size_t)w * h) : NULL;
    if (!img->lum || (keep_rgb && !img->rgb))
        png_error(png, "out of memory");
    if (interlaced) {
        /* png_read_image wants every row at once for the seven passes */
        rows = malloc(rowbytes * h);
        ptrs = malloc(sizeof *ptrs * h);
        if (!rows || !ptrs)
            png_error(png, "out of memory");
        for (png_uint_32 y = 0; y < h; y++)
            ptrs[y] = rows + (size_t)y * rowbytes;
        png_read_image(png, ptrs);
        free(ptrs);
        ptrs = NULL;
        pngio_rows_convert(rows, rowbytes, 0, (int)w, (int)h, channels, bit_depth, img);
    } else {
        /* one row at a time: the decoded image never exists whole */
        rows = malloc(rowbytes);
        if (!rows)
            png_error(png, "out of memory");
        for (png_uint_32 y = 0; y < h; y++) {
            png_read_row(png, rows, NULL);
            pngio_rows_convert(rows, rowbytes, (int)y, (int)w, 1, channels, bit_depth, img);
        }
    }
    png_read_end(png, info);
    if (pngio_text_copy(png, info, img))
        png_error(png, "out of memory");
    png_destroy_read_struct(&png, &info, NULL);
    free(rows);
    fclose(fp);
    return 0;
}

void bk_image_free(bk_image *img)
{
    if (!img)
        return;
    for (size_t i = 0; i < img->n_text; i++) {
        free(img->text_keys ? img->text_keys[i] : NULL);
        free(img->text_values ? img->text_values[i] : NULL);
    }
    free(img->text_keys);
    free(img->text_values);
    free(img->lum);
    free(img->rgb);
    memset(img, 0, sizeof *img);
}

const char *bk_image_text(const bk_image *img, const char *key)
{
    for (size_t i = 0; img && key && i < img->n_text; i++)
        if (strcmp(img->text_keys[i], key) == 0)
            return img->text_values[i];
    return NULL;
}
