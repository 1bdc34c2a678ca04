/* fuzz_calib: the calibration reader (bk_camera_calib_load, i.e. the file
 * path of bk_ini_load_section with the camera table) on a memfd, so the
 * file-reading code runs as well. */
#include "fuzz_memfd.h"
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "camera/camera.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64];
    int fd = fuzz_memfd(data, size, path);
    if (fd < 0) return 0;
    bk_camera_calib c;
    bk_err err = {0};
    if (bk_camera_calib_defaults(&c, &err) < 0) abort();
    if (bk_camera_calib_load(path, &c, &err) < 0 && !err.msg[0]) abort();
    close(fd);
    return 0;
}
