/* fuzz_reader: one input through one of camera/recording's file readers
 * (src/camera/rec_backend.h) on a memfd, as recording uses it: open (which
 * checks what it can without decoding), then the first and last frames.
 * Frames over 4 Mpx are skipped, as camera.max_pixels refuses them before
 * decoding. Invariants: a refusal has a message; an accepted file has a
 * sane geometry, finite ascending times and levels within full scale. */
#ifndef BK_FUZZ_READER_H
#define BK_FUZZ_READER_H

#include "fuzz_memfd.h"
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "../../src/camera/rec_backend.h"

static int fuzz_reader_one(const bk_rec_reader *rd, const uint8_t *data, size_t size)
{
    char path[64];
    int fd = fuzz_memfd(data, size, path);
    if (fd < 0) return 0;
    bk_err err = {0};
    bk_rec_file *f = rd->open(path, &err);
    if (!f) {
        if (!err.msg[0]) abort();
        close(fd);
        return 0;
    }
    if (f->width <= 0 || f->height <= 0 || f->bits < 1 || f->bits > 16 || f->n == 0) abort();
    for (size_t k = 0; f->t_s && k < f->n; k++)
        if (!isfinite(f->t_s[k]) || (k && f->t_s[k] < f->t_s[k - 1])) abort();
    size_t np = (size_t)f->width * (size_t)f->height;
    uint16_t *px = np <= ((size_t)4 << 20) ? malloc(np * sizeof *px) : NULL;
    size_t pick[2] = {0, f->n - 1};
    for (int i = 0; px && i < 2; i++) {
        if (rd->read(f, pick[i], px, &err) != 0) {
            if (!err.msg[0]) abort();
            break;
        }
        for (size_t j = 0; j < np; j++)
            if (px[j] > f->max) abort();
    }
    free(px);
    rd->close(f);
    close(fd);
    return 0;
}

#endif
