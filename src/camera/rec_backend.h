/* rec_backend: the file readers behind camera/recording (private to
 * src/camera). A reader is a small table (open, read, close) chosen by the
 * file's kind; every open file starts with the same bk_rec_file head, so
 * recording reads a TIFF stack and a video through one path. Readers give
 * grey levels as uint16_t at the source's depth (full scale 2^bits - 1) and
 * name the file and frame in every error. */
#ifndef BK_CAMERA_REC_BACKEND_H
#define BK_CAMERA_REC_BACKEND_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"

typedef struct bk_rec_reader bk_rec_reader;

/* The head of every open file, filled by its reader's open. */
typedef struct bk_rec_file {
    const bk_rec_reader *reader;
    char path[1024];
    char format[128];        /* "AVI, mjpeg" for a video; "" */
    size_t n;                /* frames (pages) in the file */
    int width, height, bits; /* px, px, bits per grey sample */
    unsigned max;            /* full scale: 2^bits - 1 */
    const double *t_s;       /* the file's own frame times (s), ascending; NULL: none */
} bk_rec_file;

struct bk_rec_reader {
    const char *kind;        /* "TIFF", "video" */
    const char *unit;        /* what one frame is called: "pages", "frames" */
    /* Opens the file and checks what can be checked without decoding (a
     * video: every packet read once for the count and the timestamps; a
     * TIFF: every page's size and sample format). */
    bk_rec_file *(*open)(const char *path, bk_err *err);
    /* Decodes frame k (0-based) into px (width*height). A video sends the
     * frames before k to its decoder only when the codec needs them (not
     * for intra-only codecs such as MJPEG, FFV1 or raw video); going back
     * seeks. */
    int (*read)(bk_rec_file *f, size_t k, uint16_t *px, bk_err *err);
    void (*close)(bk_rec_file *f);   /* NULL is a no-op */
};

/* TIFF files with one or more pages through libtiff: tiff.c */
extern const bk_rec_reader bk_rec_tiff;
/* Videos (and single JPEG images) through FFmpeg's libraries: video.c */
extern const bk_rec_reader bk_rec_video;

#endif
