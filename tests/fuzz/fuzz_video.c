/* fuzz_video: the video reader (camera/video.c over FFmpeg's libraries,
 * loaded with dlopen) on a memfd: the packet scan at open, then decoding
 * the first and last frames, as camera/recording does. FFmpeg itself is not
 * instrumented; what is fuzzed is buckle's handling of what it returns
 * (stream and codec checks, timestamps, geometry, pixel conversion).
 * Frames over 4 Mpx are skipped, as camera.max_pixels refuses them. */
#define _GNU_SOURCE
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

#include "../../src/camera/rec_backend.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int fd = memfd_create("video", 0);
    if (fd < 0) return 0;
    if (write(fd, data, size) != (ssize_t)size) { close(fd); return 0; }
    char path[64];
    snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
    bk_err err = {0};
    bk_video *v = bk_video_open(path, &err);
    if (!v) {
        if (!err.msg[0]) abort();
        close(fd);
        return 0;
    }
    int w, h, bits;
    unsigned max;
    bk_video_geometry(v, &w, &h, &bits, &max);
    if (w <= 0 || h <= 0 || bits < 1 || bits > 16) abort();
    size_t n = bk_video_count(v);
    const double *t = bk_video_times(v);
    for (size_t k = 0; t && k < n; k++)
        if (!isfinite(t[k])) abort();
    size_t np = (size_t)w * (size_t)h;
    uint16_t *px = np <= ((size_t)4 << 20) ? malloc(np * sizeof *px) : NULL;
    size_t pick[2] = {0, n ? n - 1 : 0};
    for (int i = 0; px && n && i < 2; i++) {
        if (bk_video_read(v, pick[i], px, &err) != 0) {
            if (!err.msg[0]) abort();
            break;
        }
        for (size_t j = 0; j < np; j++)
            if (px[j] > max) abort();
    }
    free(px);
    bk_video_close(v);
    close(fd);
    return 0;
}
