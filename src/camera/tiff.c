/* tiff: owns the libtiff side of camera/recording: a TIFF file of one or
 * more pages (a scientific camera's stack), each page one frame of 8- or
 * 16-bit unsigned grey (min-is-black or min-is-white) or RGB(A), in strips
 * with any compression libtiff reads. Colour becomes grey by the Rec. 709
 * weights, rounded to the source depth. See src/camera/rec_backend.h.
 *
 * libtiff reports through handlers; ours keep the last message to quote in
 * our errors and print nothing.
 *
 * libtiff (libtiff.so.6, Debian libtiff6) is loaded with dlopen when the
 * first stack is opened: linked, its dependencies (libLerc and with it
 * libstdc++, libwebp, libjpeg, libzstd, liblzma, libjbig, libdeflate) cost
 * every buckle process their relocation, several ms, for `buckle --version`
 * as much as for a run. The header gives the types; the calls below go
 * through the table bk_dl_load fills (tif_lib). */
#include "rec_backend.h"

#include <tiffio.h>

#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/dl.h"

static struct tif_api {
    int (*GetField)(TIFF *, uint32_t, ...);
    int (*GetFieldDefaulted)(TIFF *, uint32_t, ...);
    int (*IsTiled)(TIFF *);
    TIFF *(*OpenExt)(const char *, const char *, TIFFOpenOptions *);
    TIFFOpenOptions *(*OpenOptionsAlloc)(void);
    void (*OpenOptionsFree)(TIFFOpenOptions *);
    void (*OpenOptionsSetErrorHandlerExtR)(TIFFOpenOptions *, TIFFErrorHandlerExtR, void *);
    void (*OpenOptionsSetWarningHandlerExtR)(TIFFOpenOptions *, TIFFErrorHandlerExtR, void *);
    int (*ReadDirectory)(TIFF *);
    int (*ReadScanline)(TIFF *, void *, uint32_t, uint16_t);
    tmsize_t (*ScanlineSize)(TIFF *);
    int (*SetDirectory)(TIFF *, tdir_t);
    void (*Close)(TIFF *);
} tif_fn;

#define TIFFGetField tif_fn.GetField
#define TIFFGetFieldDefaulted tif_fn.GetFieldDefaulted
#define TIFFIsTiled tif_fn.IsTiled
#define TIFFOpenExt tif_fn.OpenExt
#define TIFFOpenOptionsAlloc tif_fn.OpenOptionsAlloc
#define TIFFOpenOptionsFree tif_fn.OpenOptionsFree
#define TIFFOpenOptionsSetErrorHandlerExtR tif_fn.OpenOptionsSetErrorHandlerExtR
#define TIFFOpenOptionsSetWarningHandlerExtR tif_fn.OpenOptionsSetWarningHandlerExtR
#define TIFFReadDirectory tif_fn.ReadDirectory
#define TIFFReadScanline tif_fn.ReadScanline
#define TIFFScanlineSize tif_fn.ScanlineSize
#define TIFFSetDirectory tif_fn.SetDirectory
#define TIFFClose tif_fn.Close

#define TIF_ENTRY(field) BK_DL_ENTRY(struct tif_api, field, "TIFF" #field)
static const bk_dl_entry tif_entries[] = {
    TIF_ENTRY(GetField), TIF_ENTRY(GetFieldDefaulted), TIF_ENTRY(IsTiled), TIF_ENTRY(OpenExt),
    TIF_ENTRY(OpenOptionsAlloc), TIF_ENTRY(OpenOptionsFree), TIF_ENTRY(OpenOptionsSetErrorHandlerExtR),
    TIF_ENTRY(OpenOptionsSetWarningHandlerExtR), TIF_ENTRY(ReadDirectory), TIF_ENTRY(ReadScanline),
    TIF_ENTRY(ScanlineSize), TIF_ENTRY(SetDirectory), TIF_ENTRY(Close),
};
#undef TIF_ENTRY

static bk_dl_library tif_lib = {"BUCKLE_TIFF_LIB", "libtiff.so.6", "libtiff6", "libtiff >= 4.5",
                                tif_entries, sizeof tif_entries / sizeof *tif_entries, &tif_fn, 0};

typedef struct bk_tiff {
    bk_rec_file file;       /* first: a bk_tiff is a bk_rec_file */
    char msg[256];          /* libtiff's last error */
    TIFF *tif;
    uint8_t *line;
} bk_tiff;

static int tif_on_error(TIFF *tif, void *user, const char *module, const char *fmt, va_list ap)
{
    (void)tif;
    (void)module;
    bk_tiff *t = user;
    if (t)
        vsnprintf(t->msg, sizeof t->msg, fmt, ap);
    return 1; /* handled: libtiff prints nothing */
}

static int tif_on_warning(TIFF *tif, void *user, const char *module, const char *fmt, va_list ap)
{
    (void)tif;
    (void)user;
    (void)module;
    (void)fmt;
    (void)ap;
    return 1;
}

typedef struct tif_page {
    uint32_t w, h;
    uint16_t bits, spp, photo, fmt, planar;
} tif_page;

static int tif_page_read(bk_tiff *t, size_t k, tif_page *p, bk_err *err)
{
    memset(p, 0, sizeof *p);
    p->spp = 1;
    p->fmt = SAMPLEFORMAT_UINT;
    p->planar = PLANARCONFIG_CONTIG;
    p->photo = PHOTOMETRIC_MINISBLACK;
    if (!TIFFGetField(t->tif, TIFFTAG_IMAGEWIDTH, &p->w) ||
        !TIFFGetField(t->tif, TIFFTAG_IMAGELENGTH, &p->h))
        return bk_err_input(err, "%s[%zu]: the page has no size", t->file.path, k);
    TIFFGetFieldDefaulted(t->tif, TIFFTAG_BITSPERSAMPLE, &p->bits);
    TIFFGetFieldDefaulted(t->tif, TIFFTAG_SAMPLESPERPIXEL, &p->spp);
    TIFFGetFieldDefaulted(t->tif, TIFFTAG_SAMPLEFORMAT, &p->fmt);
    TIFFGetFieldDefaulted(t->tif, TIFFTAG_PLANARCONFIG, &p->planar);
    TIFFGetField(t->tif, TIFFTAG_PHOTOMETRIC, &p->photo);
    if (p->bits != 8 && p->bits != 16)
        return bk_err_input(err, "%s[%zu]: %u bits per sample; 8 or 16 are read", t->file.path, k,
                          (unsigned)p->bits);
    if (p->fmt != SAMPLEFORMAT_UINT)
        return bk_err_input(err, "%s[%zu]: samples are not unsigned integers (format %u)", t->file.path,
                          k, (unsigned)p->fmt);
    int grey = p->photo == PHOTOMETRIC_MINISBLACK || p->photo == PHOTOMETRIC_MINISWHITE;
    if (!(grey && p->spp >= 1) && !(p->photo == PHOTOMETRIC_RGB && p->spp >= 3))
        return bk_err_input(err, "%s[%zu]: photometric %u with %u samples per pixel; grey or RGB"
                          " are read", t->file.path, k, (unsigned)p->photo, (unsigned)p->spp);
    if (p->spp > 4) /* a header's claim sizes the row buffer: grey, RGB or RGBA are read */
        return bk_err_input(err, "%s[%zu]: %u samples per pixel; at most 4 (RGBA) are read", t->file.path,
                            k, (unsigned)p->spp);
    if (p->spp > 1 && p->planar != PLANARCONFIG_CONTIG)
        return bk_err_input(err, "%s[%zu]: separate colour planes are not read", t->file.path, k);
    if (TIFFIsTiled(t->tif))
        return bk_err_input(err, "%s[%zu]: a tiled TIFF; only strips are read (tiffcp -s converts)",
                          t->file.path, k);
    return 0;
}

static void tiff_close(bk_rec_file *f);

static bk_rec_file *tiff_open(const char *path, bk_err *err)
{
    if (bk_dl_load(&tif_lib, err) != 0)
        return NULL;
    bk_tiff *t = calloc(1, sizeof *t);
    TIFFOpenOptions *o = TIFFOpenOptionsAlloc();
    if (!t || !o) {
        free(t);
        TIFFOpenOptionsFree(o);
        bk_err_nomem(err, path);
        return NULL;
    }
    t->file.reader = &bk_rec_tiff;
    snprintf(t->file.path, sizeof t->file.path, "%s", path);
    TIFFOpenOptionsSetErrorHandlerExtR(o, tif_on_error, t);
    TIFFOpenOptionsSetWarningHandlerExtR(o, tif_on_warning, t);
    t->tif = TIFFOpenExt(path, "r", o);
    TIFFOpenOptionsFree(o);
    if (!t->tif) {
        bk_err_input(err, "%s: not a readable TIFF file%s%s", path, t->msg[0] ? ": " : "", t->msg);
        tiff_close(&t->file);
        return NULL;
    }
    /* Every page once: the count, and the same size and depth throughout. */
    tif_page first = {0};
    int rc = 0;
    do {
        tif_page p;
        rc = tif_page_read(t, t->file.n, &p, err);
        if (rc == 0 && t->file.n == 0)
            first = p;
        else if (rc == 0 && (p.w != first.w || p.h != first.h))
            rc = bk_err_input(err, "%s[%zu]: the page is %ux%u px, page 0 %ux%u", path, t->file.n,
                            (unsigned)p.w, (unsigned)p.h, (unsigned)first.w, (unsigned)first.h);
        else if (rc == 0 && p.bits != first.bits)
            rc = bk_err_input(err, "%s[%zu]: %u-bit, page 0 %u-bit", path, t->file.n, (unsigned)p.bits,
                            (unsigned)first.bits);
        t->file.n++;
    } while (rc == 0 && TIFFReadDirectory(t->tif));
    if (rc == 0 && t->msg[0])
        rc = bk_err_input(err, "%s[%zu]: cannot read the page's directory (a truncated file?): %s",
                          path, t->file.n, t->msg);
    if (rc == 0 && (first.w > 100000 || first.h > 100000))
        rc = bk_err_input(err, "%s: %ux%u px is too large", path, (unsigned)first.w,
                        (unsigned)first.h);
    if (rc) {
        tiff_close(&t->file);
        return NULL;
    }
    t->file.width = (int)first.w;
    t->file.height = (int)first.h;
    t->file.bits = first.bits;
    t->file.max = (1u << t->file.bits) - 1;
    t->line = malloc((size_t)TIFFScanlineSize(t->tif) + 16);
    if (!t->line) {
        bk_err_nomem(err, path);
        tiff_close(&t->file);
        return NULL;
    }
    return &t->file;
}

static void tiff_close(bk_rec_file *f)
{
    bk_tiff *t = (bk_tiff *)f;
    if (!t)
        return;
    if (t->tif)
        TIFFClose(t->tif);
    free(t->line);
    free(t);
}

static int tiff_read(bk_rec_file *f, size_t page, uint16_t *px, bk_err *err)
{
    bk_tiff *t = (bk_tiff *)f;
    if (page >= t->file.n)
        return bk_err_input(err, "%s: no page %zu (the file holds %zu)", t->file.path, page, t->file.n);
    t->msg[0] = 0;
    if (!TIFFSetDirectory(t->tif, (tdir_t)page))
        return bk_err_input(err, "%s[%zu]: cannot read the page: %s", t->file.path, page, t->msg);
    tif_page p;
    if (tif_page_read(t, page, &p, err))
        return -1;
    uint8_t *line = realloc(t->line, (size_t)TIFFScanlineSize(t->tif) + 16);
    if (!line)
        return bk_err_nomem(err, t->file.path);
    t->line = line;
    const double wr = 0.2126, wg = 0.7152, wb = 0.0722;
    size_t w = (size_t)t->file.width, spp = p.spp;
    for (uint32_t r = 0; r < p.h; r++) {
        if (TIFFReadScanline(t->tif, line, r, 0) < 0)
            return bk_err_input(err, "%s[%zu]: cannot read row %u (a truncated file?)%s%s", t->file.path,
                              page, (unsigned)r, t->msg[0] ? ": " : "", t->msg);
        uint16_t *d = px + (size_t)r * w;
        for (size_t c = 0; c < w; c++) {
            double s[3];
            for (size_t q = 0; q < (spp >= 3 && p.photo == PHOTOMETRIC_RGB ? 3 : 1); q++) {
                size_t i = c * spp + q;
                s[q] = p.bits == 16 ? (double)((const uint16_t *)(const void *)line)[i]
                                    : (double)line[i];
            }
            double v = p.photo == PHOTOMETRIC_RGB ? wr * s[0] + wg * s[1] + wb * s[2] : s[0];
            if (p.photo == PHOTOMETRIC_MINISWHITE)
                v = t->file.max - v;
            d[c] = (uint16_t)lround(v);
        }
    }
    return 0;
}

const bk_rec_reader bk_rec_tiff = {"TIFF", "pages", tiff_open, tiff_read, tiff_close};
