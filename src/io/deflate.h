/* deflate: raw deflate pieces for io/png's frame encoder, by one of two
 * engines: zlib, or igzip from Intel's ISA-L (libisal.so.2, Debian libisal2),
 * whose deflate of a frame's changed rows is about 5x faster than zlib's
 * level 1 (the whole frame encoder about 2.4x, buckle-bench frames) for
 * about 5 % more bytes; in deflate's fixed codes (bk_deflater_start) igzip
 * is faster still, for about 5 % more bytes again. Every piece ends
 * byte-aligned with a sync flush, so pieces from either engine, made at any
 * time, concatenate into one valid deflate stream. ISA-L is loaded with
 * dlopen at the first frame; its header gives only the types. Private to
 * src/io. */
#ifndef BK_IO_DEFLATE_H
#define BK_IO_DEFLATE_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"
#include "io/png.h"

/* A growing output buffer. */
typedef struct bk_zbuf {
    uint8_t *p;
    size_t len, cap;
} bk_zbuf;

int bk_zbuf_put(bk_zbuf *b, const void *data, size_t n);

typedef struct bk_deflater bk_deflater;

/* The calling thread's deflater for this engine, level (0..9: zlib's
 * meaning; igzip runs its level 1, or 0 for fixed codes, for any level
 * from 1) and zlib strategy,
 * made at its first use and freed when the thread ends. engine
 * BK_PNG_DEFLATE_AUTO takes igzip for level 1 when libisal.so.2 loads,
 * else zlib; BK_PNG_DEFLATE_ISAL without the library is an error naming it.
 * NULL with the message when it cannot be made. */
bk_deflater *bk_deflater_for_thread(int engine, int level, int strategy, bk_err *err);

/* What for_thread would give, for run records: "igzip (ISA-L) level 1",
 * "igzip (ISA-L) level 0, fixed codes" (fixed: pieces in deflate's fixed
 * codes, igzip only) or "zlib level 1"; NULL with the message when it
 * cannot be had. */
const char *bk_deflater_describe(int engine, int level, int fixed, bk_err *err);
/* The 2-bit level class of the zlib header's FLG byte for its output. */
int bk_deflater_flevel(const bk_deflater *d);

/* Starts a piece with no history, or with dict[0..n) (n <= 32 KiB) as the
 * bytes before it, as the decoder will have them; dict must stay as it is
 * until the piece ends. fixed: igzip writes the piece in deflate's fixed
 * Huffman codes at its level 0 (no codes to build for it, about 1.4x
 * faster for the frame encoder, about 5 % more bytes in paper-slow);
 * zlib ignores it. */
int bk_deflater_start(bk_deflater *d, const uint8_t *dict, size_t n, int fixed);
/* Adds data[0..n) to the piece; last: the piece ends after it (sync
 * flush), byte-aligned. Output is appended to b. -1 when out of memory. */
int bk_deflater_add(bk_deflater *d, bk_zbuf *b, const uint8_t *data, size_t n, int last);
/* Room for the piece's next n bytes, to fill and then commit with
 * bk_deflater_add_row: igzip keeps a piece's input until its end, so the
 * row is written where it waits instead of being copied there. NULL when
 * out of memory. */
uint8_t *bk_deflater_row(bk_deflater *d, size_t n);
int bk_deflater_add_row(bk_deflater *d, bk_zbuf *b);
/* The Adler-32 of a zlib stream, continued over p[0..n): ISA-L's vector
 * version with igzip, zlib's otherwise (the same number). */
uint32_t bk_deflater_adler32(const bk_deflater *d, uint32_t adler, const uint8_t *p, size_t n);
/* Appends an empty final block: the end of the deflate stream. */
int bk_deflater_finish(bk_deflater *d, bk_zbuf *b);

#endif
