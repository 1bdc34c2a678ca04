/* recording: every camera recording `--camera` can name, read as one kind of
 * frame. A recording is one of
 *   - a video file (any container and codec FFmpeg's libraries decode: AVI,
 *     MOV, MKV with MJPEG, FFV1, raw grey, H.264, ...),
 *   - a TIFF file with one or more pages (8- or 16-bit grey, or RGB),
 *   - a single PNG or JPEG image,
 *   - a folder of PNG, TIFF or JPEG images (one kind per folder), taken in
 *     natural order: f2 before f10.
 * Each frame becomes a bk_frame: grey levels at the source's bit depth
 * (16-bit stays 16-bit) and its time.
 *
 * Frame times, first rule that applies:
 *   1. a times file (camera.times_file; for a folder DIR/times.csv when
 *      present): rows `frame,t_s` (frame = file name with or without its
 *      extension in a folder, the 0-based frame number in a video or TIFF)
 *      select and order frames; rows `t_s` give every frame's time in order.
 *      Frames a named times file does not list are left out with a warning
 *      that names them (camera.strict makes it an error);
 *   2. camera.fps > 0: frame k at k / fps (this overrides a video's own
 *      timestamps: high-speed cameras store a playback rate);
 *   3. a video's own timestamps (first frame at its container time);
 *   4. otherwise an error asking for one of the above.
 * Then the selection (bk_camera_select) keeps the frames with from_s <= t <=
 * to_s and of those every every-th, before anything is decoded.
 *
 * Frames are named in messages as the file's path (folders) or as
 * PATH[k] with k the 0-based frame number in the file (videos, TIFF). */
#ifndef BK_CAMERA_RECORDING_H
#define BK_CAMERA_RECORDING_H

#include <stddef.h>
#include <stdint.h>

#include "camera/camera.h"
#include "io/png.h"
#include "base/error.h"

/* One grey-level camera frame. */
typedef struct bk_frame {
    int width, height;  /* px */
    uint16_t *px;       /* width*height grey levels, row-major, top row first */
    unsigned max;       /* full scale of px: 2^bits - 1 (255 for 8-bit, 65535 for 16-bit) */
    int bits;           /* bit depth of the samples: 8, 10, 12, 16 */
    double t_s;         /* s: the frame's time */
    size_t index;       /* 0-based frame number in the recording (before selection) */
} bk_frame;

void bk_frame_free(bk_frame *f);

/* The frame as a bk_image of luminance = grey level / full scale (rgb NULL),
 * the tracker's and the renderer's input; the same arithmetic as
 * bk_tracker_step_frame. Free with bk_image_free. */
int bk_frame_to_image(const bk_frame *f, bk_image *img, bk_err *err);

/* Which frames to read: from_s <= t <= to_s, then every every-th of those
 * (the first one kept). */
typedef struct bk_camera_select {
    double from_s;      /* s; -INFINITY: from the first frame */
    double to_s;        /* s; +INFINITY: to the last */
    long every;         /* >= 1 */
} bk_camera_select;

/* Everything: (-inf, +inf, 1). */
void bk_camera_select_all(bk_camera_select *s);

/* One command-line flag of the selection: "--from" or "--to" with a time
 * (unit suffix allowed, bare numbers in s), "--every" with an integer >= 1. */
int bk_camera_select_arg(bk_camera_select *s, const char *flag, const char *value, bk_err *err);

typedef struct bk_recording bk_recording;

/* Opens what path names and lists its frames with their times; applies the
 * times rules above and the selection (NULL: all). Checks, before any frame
 * is decoded, what can be checked cheaply: the frame sizes of a folder or
 * TIFF (all equal), the codec (FFmpeg must have a decoder), the video's
 * integrity (every packet read back, the header's frame count, and the last
 * selected frame decoded). Every error names the file, and the frame where
 * there is one. */
bk_recording *bk_recording_open(const char *path, const bk_camera_calib *c,
                                const bk_camera_select *sel, bk_err *err);
void bk_recording_close(bk_recording *r);

/* Selected frames, in time order. */
size_t bk_recording_count(const bk_recording *r);
/* Frames in the recording (before the times file and the selection). */
size_t bk_recording_total(const bk_recording *r);
double bk_recording_time(const bk_recording *r, size_t k);
/* Name of selected frame k for messages and CSV columns (see above). */
const char *bk_recording_frame_name(const bk_recording *r, size_t k);
/* Frame size (px) and source bit depth, known after open. */
void bk_recording_size(const bk_recording *r, int *width, int *height, int *bits);
/* One line saying what the recording is and where its times come from,
 * e.g. "video (AVI, mjpeg, 8-bit, 586x278), 40 frames, times from camera.fps". */
const char *bk_recording_describe(const bk_recording *r);
/* Warnings given while opening (frames a times file does not list), one per
 * line; "" when none. Each was also passed to bk_warn (base/warn.h). */
const char *bk_recording_warnings(const bk_recording *r);

/* Reads selected frame k into f (its pixel buffer reused when the size
 * matches). Reading in increasing k is the fast path; any order works. */
int bk_recording_read(bk_recording *r, size_t k, bk_frame *f, bk_err *err);

/* Natural order of names: digit runs compare as numbers (f2 < f10), the rest
 * byte by byte; equal numbers with more leading zeros come later. */
int bk_natural_cmp(const char *a, const char *b);

#endif
