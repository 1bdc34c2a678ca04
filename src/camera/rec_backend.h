/* rec_backend: the file readers behind camera/recording (private to
 * src/camera). Each returns grey levels as uint16_t at the source's depth
 * (full scale 2^bits - 1) and names the file and frame in every error. */
#ifndef BK_CAMERA_REC_BACKEND_H
#define BK_CAMERA_REC_BACKEND_H

#include <stddef.h>
#include <stdint.h>

#include "base/error.h"

/* ---- video (and single JPEG images) through FFmpeg's libraries: video.c ---- */
typedef struct bk_video bk_video;

/* Opens the file, finds its video stream and decoder, and reads every packet
 * once (no decoding) for the frame count and the timestamps. */
bk_video *bk_video_open(const char *path, bk_err *err);
void bk_video_close(bk_video *v);
size_t bk_video_count(const bk_video *v);
/* Presentation times (s) of the frames in order, NULL if the stream has no
 * timestamps. */
const double *bk_video_times(const bk_video *v);
void bk_video_geometry(const bk_video *v, int *width, int *height, int *bits, unsigned *max);
/* "AVI, mjpeg" */
const char *bk_video_format(const bk_video *v);
/* Decodes frame k (0-based) into px (width*height). Frames before k are
 * sent to the decoder only when the codec needs them (not for intra-only
 * codecs such as MJPEG, FFV1 or raw video); going back seeks. */
int bk_video_read(bk_video *v, size_t k, uint16_t *px, bk_err *err);

/* ---- TIFF files with one or more pages through libtiff: tiff.c ---- */
typedef struct bk_tiff bk_tiff;

/* Opens the file and checks every page's size and sample format. */
bk_tiff *bk_tiff_open(const char *path, bk_err *err);
void bk_tiff_close(bk_tiff *t);
size_t bk_tiff_count(const bk_tiff *t);
void bk_tiff_geometry(const bk_tiff *t, int *width, int *height, int *bits, unsigned *max);
int bk_tiff_read(bk_tiff *t, size_t page, uint16_t *px, bk_err *err);

#endif
