/* fuzz_calib: the calibration reader (bk_camera_calib_load, i.e. the file
 * path of bk_ini_load_section with the camera table) on a memfd, so the
 * file-reading code runs as well. */
#define _GNU_SOURCE
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

#include "camera/camera.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    int fd = memfd_create("calib", 0);
    if (fd < 0) return 0;
    if (write(fd, data, size) != (ssize_t)size) { close(fd); return 0; }
    char path[64];
    snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
    bk_camera_calib c;
    bk_err err = {0};
    if (bk_camera_calib_defaults(&c, &err) < 0) abort();
    if (bk_camera_calib_load(path, &c, &err) < 0 && !err.msg[0]) abort();
    close(fd);
    return 0;
}
