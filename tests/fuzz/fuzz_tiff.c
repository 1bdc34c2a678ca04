/* fuzz_tiff: the TIFF reader (camera/tiff.c through libtiff) on a memfd:
 * every page's directory at open, then the pages' pixels, as
 * camera/recording reads them. Frames over 4 Mpx are skipped, as
 * camera.max_pixels refuses them before decoding. Invariant: every level
 * read is within the depth's full scale. */
#define _GNU_SOURCE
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
    int fd = memfd_create("tiff", 0);
    if (fd < 0) return 0;
    if (write(fd, data, size) != (ssize_t)size) { close(fd); return 0; }
    char path[64];
    snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
    bk_err err = {0};
    bk_tiff *t = bk_tiff_open(path, &err);
    if (!t) {
        if (!err.msg[0]) abort();
        close(fd);
        return 0;
    }
    int w, h, bits;
    unsigned max;
    bk_tiff_geometry(t, &w, &h, &bits, &max);
    if (w <= 0 || h <= 0 || bits < 1 || bits > 16) abort();
    size_t np = (size_t)w * (size_t)h;
    uint16_t *px = np <= ((size_t)4 << 20) ? malloc(np * sizeof *px) : NULL;
    for (size_t k = 0; px && k < bk_tiff_count(t) && k < 8; k++) {
        if (bk_tiff_read(t, k, px, &err) != 0) {
            if (!err.msg[0]) abort();
            break;
        }
        for (size_t i = 0; i < np; i++)
            if (px[i] > max) abort();
    }
    free(px);
    bk_tiff_close(t);
    close(fd);
    return 0;
}
