/* enospc: an LD_PRELOAD shim that makes a disk look full, for the fault
 * tests (tests/test_faults.c). It counts write(2) and fsync(2) calls on
 * regular files whose path contains $BK_FAULT_MATCH (all regular files if
 * unset) and fails
 *   the $BK_FAULT_WRITE_AT-th write with ENOSPC (and every later one if
 *   $BK_FAULT_STICKY=1: a disk that stays full),
 *   the $BK_FAULT_FSYNC_AT-th fsync with EIO.
 * Standard streams, pipes and sockets are never touched. Only calls that go
 * through the dynamic symbol are seen (glibc's stdio calls write internally,
 * but buckle's bk_outfile writes through write(2) itself). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static long env_long(const char *name)
{
    const char *v = getenv(name);
    return v && *v ? strtol(v, NULL, 10) : 0;
}

/* A regular file whose path contains the match string. */
static int counted(int fd)
{
    struct stat st;
    if (fd <= 2 || fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return 0;
    const char *match = getenv("BK_FAULT_MATCH");
    if (!match || !*match) return 1;
    char link[64], path[4096];
    snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
    ssize_t n = readlink(link, path, sizeof path - 1);
    if (n < 0) return 0;
    path[n] = 0;
    return strstr(path, match) != NULL;
}

static long n_write, n_fsync;
static int full;

ssize_t write(int fd, const void *buf, size_t count)
{
    static ssize_t (*real)(int, const void *, size_t);
    if (!real) real = (ssize_t(*)(int, const void *, size_t))dlsym(RTLD_NEXT, "write");
    long at = env_long("BK_FAULT_WRITE_AT");
    if (at > 0 && counted(fd)) {
        long k = __atomic_add_fetch(&n_write, 1, __ATOMIC_SEQ_CST);
        if (k == at) full = 1;
        if (full && (k == at || env_long("BK_FAULT_STICKY"))) {
            errno = ENOSPC;
            return -1;
        }
    }
    return real(fd, buf, count);
}

int fsync(int fd)
{
    static int (*real)(int);
    if (!real) real = (int (*)(int))dlsym(RTLD_NEXT, "fsync");
    long at = env_long("BK_FAULT_FSYNC_AT");
    if (at > 0 && counted(fd) && __atomic_add_fetch(&n_fsync, 1, __ATOMIC_SEQ_CST) == at) {
        errno = EIO;
        return -1;
    }
    return real(fd);
}
