/* deflate: owns the two deflate engines of the frame encoder (see
 * src/io/deflate.h), the per-thread deflater and the loading of ISA-L. */
#include "deflate.h"

#include <isa-l/igzip_lib.h>
#include <zlib.h>

#include <limits.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "base/dl.h"
#include "base/error.h"

static int zbuf_room(bk_zbuf *b, size_t more)
{
    return bk_grow((void **)&b->p, &b->cap, b->len + more, 1, NULL, NULL);
}

int bk_zbuf_put(bk_zbuf *b, const void *data, size_t n)
{
    if (zbuf_room(b, n) != 0)
        return -1;
    memcpy(b->p + b->len, data, n);
    b->len += n;
    return 0;
}

/* ---- ISA-L, through dlopen ---------------------------------------------- */

typedef struct isal_api {
    void (*isal_deflate_init)(struct isal_zstream *s);
    void (*isal_deflate_reset)(struct isal_zstream *s);
    int (*isal_deflate_set_dict)(struct isal_zstream *s, uint8_t *dict, uint32_t n);
    int (*isal_deflate_set_hufftables)(struct isal_zstream *s, struct isal_hufftables *t, int type);
    int (*isal_deflate)(struct isal_zstream *s);
    uint32_t (*isal_adler32)(uint32_t init, const unsigned char *buf, uint64_t len);
} isal_api;

#define ISAL_ENTRY(f) BK_DL_ENTRY(isal_api, f, #f)
static const bk_dl_entry isal_entries[] = {
    ISAL_ENTRY(isal_deflate_init), ISAL_ENTRY(isal_deflate_reset), ISAL_ENTRY(isal_deflate_set_dict),
    ISAL_ENTRY(isal_deflate_set_hufftables),
    ISAL_ENTRY(isal_deflate), ISAL_ENTRY(isal_adler32),
};
#undef ISAL_ENTRY
static isal_api isal;
static bk_dl_library isal_lib = {"BUCKLE_ISAL_LIB", "libisal.so.2", "libisal2", NULL, isal_entries,
                                 sizeof isal_entries / sizeof *isal_entries, &isal, 0};

/* ---- the deflater ------------------------------------------------------- */

struct bk_deflater {
    int engine, level, strategy;   /* engine: BK_PNG_DEFLATE_ZLIB or _ISAL, as chosen */
    int asked;                     /* the engine asked for (AUTO too), so a thread's next frame skips the choice */
    z_stream zs;
    int zs_ok;
    struct isal_zstream *is;
    uint8_t *level_buf;            /* in the block of is */
    bk_zbuf pend;                  /* igzip compresses a piece in one call: its input waits here */
    const uint8_t *dict;           /* igzip: the piece's dictionary, set when the piece is compressed */
    size_t dict_n;
    int fixed;                     /* igzip: the piece in deflate's fixed codes */
    uint8_t *row;                  /* zlib: bk_deflater_row's buffer */
    size_t row_len, row_cap;       /* the row asked for; its buffer's size */
};

static void deflater_free(void *p)
{
    bk_deflater *d = p;
    if (!d)
        return;
    if (d->zs_ok)
        deflateEnd(&d->zs);
    free(d->is);
    free(d->pend.p);
    free(d->row);
    free(d);
}

static pthread_key_t thread_key;
static pthread_once_t thread_key_once = PTHREAD_ONCE_INIT;
static void thread_key_make(void) { pthread_key_create(&thread_key, deflater_free); }

static bk_deflater *deflater_alloc(int engine, int level, int strategy, bk_err *err)
{
    bk_deflater *d = bk_calloc(1, sizeof *d, err, "the PNG deflater");
    if (!d)
        return NULL;
    *d = (bk_deflater){.engine = engine, .level = level, .strategy = strategy};
    if (engine == BK_PNG_DEFLATE_ISAL) {
        /* one block: the stream's state, then igzip's level-1 buffer */
        if (!(d->is = bk_calloc(1, sizeof *d->is + ISAL_DEF_LVL1_DEFAULT, err, "the PNG deflater"))) {
            deflater_free(d);
            return NULL;
        }
        d->level_buf = (uint8_t *)(d->is + 1);
        isal.isal_deflate_init(d->is);
    } else {
        if (deflateInit2(&d->zs, level, Z_DEFLATED, -15, 8, strategy) != Z_OK) {
            deflater_free(d);
            bk_err_nomem(err, "the PNG deflater");
            return NULL;
        }
        d->zs_ok = 1;
    }
    return d;
}

/* The engine that runs for (engine, level): ISA-L loaded when it is to be
 * used; -1 and the message when ISAL was asked for and does not load. */
static int engine_resolve(int engine, int level, bk_err *err)
{
    if (level == 0)
        return BK_PNG_DEFLATE_ZLIB;   /* stored blocks: nothing to gain */
    if (engine == BK_PNG_DEFLATE_ZLIB || (engine == BK_PNG_DEFLATE_AUTO && level != 1))
        return BK_PNG_DEFLATE_ZLIB;
    bk_err quiet = {0};
    if (bk_dl_load(&isal_lib, engine == BK_PNG_DEFLATE_ISAL ? err : &quiet) == 0)
        return BK_PNG_DEFLATE_ISAL;
    return engine == BK_PNG_DEFLATE_ISAL ? -1 : BK_PNG_DEFLATE_ZLIB;
}

bk_deflater *bk_deflater_for_thread(int engine, int level, int strategy, bk_err *err)
{
    pthread_once(&thread_key_once, thread_key_make);
    bk_deflater *d = pthread_getspecific(thread_key);
    if (d && d->asked == engine && d->level == level && d->strategy == strategy)
        return d;   /* every frame after a thread's first: no lock, no choice again */
    int asked = engine;
    if ((engine = engine_resolve(engine, level, err)) < 0)
        return NULL;
    deflater_free(d);
    pthread_setspecific(thread_key, NULL);
    if (!(d = deflater_alloc(engine, level, strategy, err)))
        return NULL;
    d->asked = asked;
    pthread_setspecific(thread_key, d);
    return d;
}

const char *bk_deflater_describe(int engine, int level, int fixed, bk_err *err)
{
    static const char *zlib_names[] = {"zlib level 0", "zlib level 1", "zlib level 2", "zlib level 3",
                                       "zlib level 4", "zlib level 5", "zlib level 6", "zlib level 7",
                                       "zlib level 8", "zlib level 9"};
    if (level < 0 || level > 9) {
        bk_err_input(err, "png: zlib level %d outside 0..9", level);
        return NULL;
    }
    engine = engine_resolve(engine, level, err);
    if (engine < 0)
        return NULL;
    if (engine == BK_PNG_DEFLATE_ISAL)
        return fixed ? "igzip (ISA-L) level 0, fixed codes" : "igzip (ISA-L) level 1";
    return zlib_names[level];
}

int bk_deflater_flevel(const bk_deflater *d)
{
    if (d->engine == BK_PNG_DEFLATE_ISAL)
        return 0;
    return d->level < 2 ? 0 : d->level < 6 ? 1 : d->level == 6 ? 2 : 3;
}

int bk_deflater_start(bk_deflater *d, const uint8_t *dict, size_t n, int fixed)
{
    if (d->engine == BK_PNG_DEFLATE_ISAL) {
        d->pend.len = 0;
        d->dict = dict;
        d->dict_n = n;
        d->fixed = fixed;
        return 0;
    }
    if (deflateReset(&d->zs) != Z_OK)
        return -1;
    return n && deflateSetDictionary(&d->zs, dict, (uInt)n) != Z_OK ? -1 : 0;
}

/* igzip's stream made ready for a piece: level 0 in deflate's fixed codes
 * (no histogram, no tables to build: about 30 us less a piece, and a body
 * that only matches) or level 1 with codes built for the piece; then the
 * dictionary. */
static int isal_piece_start(bk_deflater *d)
{
    struct isal_zstream *s = d->is;
    isal.isal_deflate_reset(s);
    if (d->fixed) {
        s->level = 0;
        if (isal.isal_deflate_set_hufftables(s, NULL, IGZIP_HUFFTABLE_STATIC) != COMP_OK)
            return -1;
    } else {
        s->level = 1;
        s->level_buf = d->level_buf;
        s->level_buf_size = ISAL_DEF_LVL1_DEFAULT;
    }
    s->gzip_flag = IGZIP_DEFLATE;
    s->end_of_stream = 0;
    return d->dict_n && isal.isal_deflate_set_dict(s, (uint8_t *)(uintptr_t)d->dict, (uint32_t)d->dict_n) != COMP_OK
               ? -1
               : 0;
}

/* zlib: feeds n bytes with flush, appending its output to b. */
static int zlib_feed(z_stream *zs, bk_zbuf *b, const uint8_t *data, size_t n, int flush)
{
    zs->next_in = (Bytef *)(uintptr_t)data;
    zs->avail_in = (uInt)n;
    for (;;) {
        if (zbuf_room(b, 1024 + n / 4) != 0)
            return -1;
        zs->next_out = b->p + b->len;
        zs->avail_out = (uInt)(b->cap - b->len > UINT_MAX ? UINT_MAX : b->cap - b->len);
        uInt before = zs->avail_out;
        int rc = deflate(zs, flush);
        b->len += before - zs->avail_out;
        if (rc == Z_STREAM_ERROR)
            return -1;
        /* done when the input is in and deflate left room (it has no more to give) */
        if (zs->avail_in == 0 && zs->avail_out != 0)
            return 0;
    }
}

/* igzip: the whole piece in one sync-flushed call (more output room when
 * it asks for it). */
static int isal_piece(struct isal_zstream *s, bk_zbuf *b, const uint8_t *data, size_t n)
{
    s->next_in = (uint8_t *)(uintptr_t)data;
    s->avail_in = (uint32_t)n;
    s->flush = SYNC_FLUSH;
    for (;;) {
        if (zbuf_room(b, 4096 + n + n / 8) != 0)
            return -1;
        s->next_out = b->p + b->len;
        s->avail_out = (uint32_t)(b->cap - b->len > UINT32_MAX ? UINT32_MAX : b->cap - b->len);
        uint32_t before = s->avail_out;
        int rc = isal.isal_deflate(s);
        b->len += before - s->avail_out;
        if (rc != COMP_OK)
            return -1;
        if (s->avail_in == 0 && s->avail_out != 0 && s->internal_state.state == ZSTATE_NEW_HDR)
            return 0;
    }
}

int bk_deflater_add(bk_deflater *d, bk_zbuf *b, const uint8_t *data, size_t n, int last)
{
    if (d->engine != BK_PNG_DEFLATE_ISAL)
        return zlib_feed(&d->zs, b, data, n, last ? Z_SYNC_FLUSH : Z_NO_FLUSH);
    if (!last || d->pend.len) {
        if (n && bk_zbuf_put(&d->pend, data, n) != 0)
            return -1;
        if (!last)
            return 0;
        data = d->pend.p;
        n = d->pend.len;
    }
    d->pend.len = 0;
    return n > UINT32_MAX || isal_piece_start(d) != 0 ? -1 : isal_piece(d->is, b, data, n);
}

uint8_t *bk_deflater_row(bk_deflater *d, size_t n)
{
    d->row_len = n;
    if (d->engine == BK_PNG_DEFLATE_ISAL)
        return zbuf_room(&d->pend, n) == 0 ? d->pend.p + d->pend.len : NULL;
    return bk_grow((void **)&d->row, &d->row_cap, n, 1, NULL, NULL) == 0 ? d->row : NULL;
}

int bk_deflater_add_row(bk_deflater *d, bk_zbuf *b)
{
    if (d->engine != BK_PNG_DEFLATE_ISAL)
        return zlib_feed(&d->zs, b, d->row, d->row_len, Z_NO_FLUSH);
    d->pend.len += d->row_len;   /* written in place */
    return 0;
}

uint32_t bk_deflater_adler32(const bk_deflater *d, uint32_t adler, const uint8_t *p, size_t n)
{
    if (d->engine == BK_PNG_DEFLATE_ISAL)
        return isal.isal_adler32(adler, p, n);
    return (uint32_t)adler32(adler, p, (uInt)n);
}

int bk_deflater_finish(bk_deflater *d, bk_zbuf *b)
{
    (void)d;
    /* A final block of the fixed code holding only its end code: the bits
     * 1 (BFINAL), 01 (fixed Huffman), 0000000 (end of block), padded. */
    static const uint8_t last_block[2] = {0x03, 0x00};
    return bk_zbuf_put(b, last_block, sizeof last_block);
}
