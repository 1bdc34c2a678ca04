/* png: PNG files through libpng, for the renderer (writing frames) and the
 * camera layer (reading camera frames). Errors never longjmp out to the
 * caller or abort: every failure comes back as -1 with a message that names
 * the file. Writes go to "<path>.tmp" and are renamed into place when whole. */
#ifndef BK_IO_PNG_H
#define BK_IO_PNG_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"

typedef struct bk_png_text {
    const char *key;    /* tEXt keyword, 1..79 Latin-1 characters */
    const char *value;
} bk_png_text;

typedef struct bk_png_write_opts {
    int zlib_level;     /* 0..9; the renderer's default is 1 */
    int filter_none;    /* 1: PNG_FILTER_NONE (fast); 0: libpng's adaptive filters */
    int filter;         /* when filter_none is 0: one PNG_FILTER_* mask; 0: all (adaptive) */
    int strategy;       /* zlib strategy: 0 Z_DEFAULT_STRATEGY, 1 Z_FILTERED, 3 Z_RLE; the
                           renderer keeps 0 (measured fastest and smallest, buckle-bench frames) */
    int deflate;        /* the engine of the frame encoder (bk_png_write_rgbx_flipped_ref*): a
                           bk_png_deflate; the other writers use libpng's zlib */
    int codes;          /* a bk_png_codes: the frame encoder's Huffman codes with igzip (the
                           reference's pieces, made once, always take dynamic ones) */
} bk_png_write_opts;

/* Deflate engines: AUTO (0) is igzip when the level is 1 and ISA-L's
 * libisal.so.2 loads, else zlib; ISAL without the library is an error. */
typedef enum { BK_PNG_DEFLATE_AUTO = 0, BK_PNG_DEFLATE_ZLIB, BK_PNG_DEFLATE_ISAL } bk_png_deflate;
/* Huffman codes of the frame encoder's own pieces with igzip: built for
 * each piece (level 1), or deflate's fixed codes (level 0: faster, larger). */
typedef enum { BK_PNG_CODES_DYNAMIC = 0, BK_PNG_CODES_FIXED } bk_png_codes;

/* The engine opts give the frame encoder on this machine, for run records
 * ("igzip (ISA-L) level 1", "zlib level 6"); NULL with a message when
 * opts ask for ISA-L and it does not load. */
const char *bk_png_deflate_describe(const bk_png_write_opts *opts, bk_err *err);

/* Writes an 8-bit RGB image, rows top-down, `stride` bytes apart. */
int bk_png_write_rgb(const char *path, const uint8_t *rgb, int width, int height,
                     size_t stride, const bk_png_write_opts *opts,
                     const bk_png_text *text, size_t n_text, bk_err *err);

/* Writes the same 8-bit RGB PNG from pixels of 4 bytes (R, G, B and a byte
 * that is dropped) with rows bottom-up, 4*width bytes apart: a GL readback
 * as it comes, so the render thread need not convert it first. */
int bk_png_write_rgbx_flipped(const char *path, const uint8_t *rgbx, int width, int height,
                              const bk_png_write_opts *opts, const bk_png_text *text,
                              size_t n_text, bk_err *err);

/* Frames that share rows with a reference image (the renderer's static
 * layer: background, scale bars, colour bar). The reference keeps each of
 * its rows compressed on its own, once; a frame row equal to the reference
 * row costs a memcmp and a copy of those bytes, and only the other rows go
 * through zlib. The file decodes to exactly the pixels given; its bytes
 * differ from bk_png_write_rgbx_flipped's (the IDAT stream is cut into
 * independently compressed runs of rows, about 15 bytes a row more for the
 * reused rows). Immutable once made, so encoder threads share one. */
typedef struct bk_png_ref bk_png_ref;

/* The reference from pixels laid out as bk_png_write_rgbx_flipped takes
 * them (RGBX, rows bottom-up); compressed with the options' level and
 * strategy (filter none). NULL and err set when memory runs out. */
bk_png_ref *bk_png_ref_alloc(const uint8_t *rgbx, int width, int height,
                             const bk_png_write_opts *opts, bk_err *err);
/* The same reference, made faster from an earlier one (prev, or NULL):
 * its compressed pieces are reused where the rows they hold, and the rows
 * above them that serve as their dictionary, are unchanged; the bytes are
 * those bk_png_ref_alloc gives. When the trace's settled curve grows into
 * the layer, only the inset's rows are compressed again. */
bk_png_ref *bk_png_ref_update(const bk_png_ref *prev, const uint8_t *rgbx, int width, int height,
                              const bk_png_write_opts *opts, bk_err *err);
void bk_png_ref_free(bk_png_ref *ref);

/* bk_png_write_rgbx_flipped's image, with rows equal to ref's taken from
 * it (ref may be NULL: every row compressed; a ref of another size or
 * level is ignored). Filter none; tEXt chunks before the image data. */
int bk_png_write_rgbx_flipped_ref(const char *path, const uint8_t *rgbx, int width, int height,
                                  const bk_png_write_opts *opts, const bk_png_ref *ref,
                                  const bk_png_text *text, size_t n_text, bk_err *err);
/* The same, told which rows may differ from ref's: changed[y] (image rows
 * top-down, height bytes) 0 means row y is ref's row and is taken from it
 * without comparing; NULL: every row is compared. */
int bk_png_write_rgbx_flipped_ref_rows(const char *path, const uint8_t *rgbx, int width,
                                       int height, const bk_png_write_opts *opts,
                                       const bk_png_ref *ref, const uint8_t *changed,
                                       const bk_png_text *text, size_t n_text, bk_err *err);

/* Writes a 16-bit grey image, rows top-down and contiguous (synthetic
 * camera frames: 16 bits keep sub-grey-level detail). */
int bk_png_write_grey16(const char *path, const uint16_t *grey, int width, int height,
                        const bk_png_write_opts *opts, const bk_png_text *text,
                        size_t n_text, bk_err *err);

/* An image read back: grey luminance in [0,1] (from 8/16-bit grey, grey+alpha,
 * RGB or RGBA, palette; Rec. 709 weights for colour), and the original
 * 8-bit RGB when keep_rgb was asked for (else NULL). */
typedef struct bk_image {
    int width, height;
    float *lum;         /* width*height, row-major, top row first */
    uint8_t *rgb;       /* 3*width*height or NULL */
    size_t n_text;
    char **text_keys, **text_values;   /* tEXt chunks, owned */
} bk_image;

/* Reading is bounded: at most bk_png_max_pixels() pixels per image (the
 * default BK_PNG_DEFAULT_MAX_PIXELS = 64 Mpx, or the environment variable
 * BUCKLE_MAX_PIXELS, up to 2^28), ancillary chunks of at most 1 MiB and at
 * most 256 of them; a larger image is refused before any pixel memory is
 * allocated. Memory used: 4 bytes per pixel (7 with keep_rgb) plus one row. */
#define BK_PNG_DEFAULT_MAX_PIXELS ((size_t)64000000)
int bk_png_read(const char *path, int keep_rgb, bk_image *img, bk_err *err);
/* The same with an explicit pixel limit (0: the 2^28 ceiling). */
int bk_png_read_max(const char *path, int keep_rgb, size_t max_pixels, bk_image *img, bk_err *err);
/* The limit bk_png_read applies: BUCKLE_MAX_PIXELS if set, else the default. */
size_t bk_png_max_pixels(void);
void bk_image_free(bk_image *img);

/* Looks up a tEXt value by key; NULL if absent. */
const char *bk_image_text(const bk_image *img, const char *key);

#endif
