/* fuzz_memfd: a fuzz input as a file in memory (memfd) with a path, so that
 * each reader runs its own file-reading code, not a string parser. */
#ifndef BK_FUZZ_MEMFD_H
#define BK_FUZZ_MEMFD_H

#define _GNU_SOURCE
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <sys/mman.h>
#include <unistd.h>

/* The descriptor (close it when done) and "/proc/self/fd/N" in path; -1
 * when the memfd cannot be made or written. */
static inline int fuzz_memfd(const uint8_t *data, size_t size, char path[64])
{
    int fd = memfd_create("fuzz", 0);
    if (fd < 0) return -1;
    if (write(fd, data, size) != (ssize_t)size) {
        close(fd);
        return -1;
    }
    snprintf(path, 64, "/proc/self/fd/%d", fd);
    return fd;
}

#endif
