/* fuzz_png: the PNG reader on a memfd, with and without the RGB copy,
 * under a 4 Mpx limit so that valid huge headers are refused fast (the
 * limit itself is tested in tests/test_png_limits.c). */
#include "fuzz_memfd.h"
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "io/png.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64];
    int fd = fuzz_memfd(data, size, path);
    if (fd < 0) return 0;
    bk_image img;
    bk_err err = {0};
    int keep = size > 0 && (data[size - 1] & 1);
    if (bk_png_read_max(path, keep, (size_t)4 << 20, &img, &err) == 0) {
        volatile float sum = 0;
        for (size_t i = 0; i < (size_t)img.width * (size_t)img.height; i++) sum += img.lum[i];
        if (!(sum >= 0)) abort();   /* every luminance is in [0, 1] */
        bk_image_free(&img);
    } else if (!err.msg[0]) {
        abort();
    }
    close(fd);
    return 0;
}
