/* fuzz_times: the times-file reader of camera/recording (frame,t_s or bare
 * t_s rows, a header, comments, frames named or numbered) over a folder of
 * four 8x4 PNG frames made once in /tmp. Invariant: an accepted file gives
 * finite times, at least one frame and at most the folder's four. */
#define _GNU_SOURCE
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "base/warn.h"
#include "camera/recording.h"
#include "io/png.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static char folder[64];

static void quiet(void *ctx, const char *msg)
{
    (void)ctx;
    (void)msg;
}

static int make_folder(void)
{
    snprintf(folder, sizeof folder, "/tmp/fuzz_times_XXXXXX");
    if (!mkdtemp(folder)) return -1;
    uint8_t rgb[8 * 4 * 3];
    memset(rgb, 200, sizeof rgb);
    for (int k = 1; k <= 4; k++) {
        char path[128];
        snprintf(path, sizeof path, "%s/f%d.png", folder, k);
        bk_err err = {0};
        if (bk_png_write_rgb(path, rgb, 8, 4, 8 * 3, NULL, NULL, 0, &err)) return -1;
    }
    bk_warn_set_handler(quiet, NULL);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (!folder[0] && make_folder()) abort();
    int fd = memfd_create("times", 0);
    if (fd < 0) return 0;
    if (write(fd, data, size) != (ssize_t)size) { close(fd); return 0; }
    bk_camera_calib c;
    bk_err err = {0};
    if (bk_camera_calib_defaults(&c, &err)) abort();
    snprintf(c.times_file, sizeof c.times_file, "/proc/self/fd/%d", fd);
    bk_recording *r = bk_recording_open(folder, &c, NULL, &err);
    if (r) {
        size_t n = bk_recording_count(r);
        if (n < 1 || n > 4) abort();
        for (size_t k = 0; k < n; k++)
            if (!isfinite(bk_recording_time(r, k))) abort();
        bk_recording_close(r);
    } else if (!err.msg[0]) {
        abort();
    }
    close(fd);
    return 0;
}
