/* output: temporary-then-rename output files, binary files published
 * whole (bk_outblob), and mkdir -p.
 *
 * A full disk must not cost what was already written. The FILE a caller
 * writes to is a stdio cookie over our own write(2) loop, so we know how
 * many bytes reached the file before the first failed write; after one,
 * every later write is refused, so the file stays a prefix of what was
 * written (no gap where a buffer was lost and later ones landed). On close
 * the prefix is cut back to its last complete line, fsynced and renamed
 * into place, and the error says how much was kept. */
#define _GNU_SOURCE
#include "base/outfile.h"

#include <errno.h>
#include <fcntl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int bk_mkdir_p(const char *dir, bk_err *err) { return bk_mkdir_p_made(dir, NULL, err); }

/* dir without its trailing slashes ("/" stays), into buf; -1 if too long. */
static int dir_copy(char *buf, size_t size, const char *dir)
{
    if (snprintf(buf, size, "%s", dir) >= (int)size) return -1;
    for (size_t n = strlen(buf); n > 1 && buf[n - 1] == '/'; n--) buf[n - 1] = '\0';
    return 0;
}

/* Each prefix ending at a slash, then the whole: the first mkdir that
 * succeeds is the first folder that was missing, and every one after it is
 * new too. */
int bk_mkdir_p_made(const char *dir, size_t *made, bk_err *err)
{
    char buf[1024];
    if (made) *made = 0;
    if (dir_copy(buf, sizeof buf, dir) < 0) return bk_err_io(err, "%s: path too long", dir);
    size_t first = 0;
    for (char *p = buf + 1;; p++) {
        if (*p && *p != '/') continue;
        char c = *p;
        *p = 0;
        if (mkdir(buf, 0777) == 0) {
            if (!first) first = strlen(buf);
        } else if (errno != EEXIST) {
            if (made) *made = first;   /* what it made before, for bk_mkdir_undo */
            return bk_err_io(err, "%s: %s", buf, strerror(errno));
        }
        *p = c;
        if (!c) break;
    }
    if (made) *made = first;
    return 0;
}

void bk_mkdir_undo(const char *dir, size_t made)
{
    char p[1024];
    if (made == 0 || dir_copy(p, sizeof p, dir) < 0) return;
    while (strlen(p) >= made && rmdir(p) == 0) {
        char *slash = strrchr(p, '/');
        if (!slash || slash == p) return;
        *slash = '\0';
    }
}

/* The cookie: the file descriptor (read-write: the cut to whole lines reads its end), the bytes known to be in the file, and
 * the first write error. */
typedef struct outfile_sink {
    int fd;
    long long good;
    int error;
} outfile_sink;

static ssize_t sink_write(void *cookie, const char *buf, size_t size)
{
    outfile_sink *s = cookie;
    if (s->error) {
        errno = s->error;
        return -1;
    }
    size_t done = 0;
    while (done < size) {
        ssize_t n = write(s->fd, buf + done, size - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            s->error = n < 0 ? errno : ENOSPC;
            break;
        }
        done += (size_t)n;
        s->good += n;
    }
    /* stdio treats a short count as an error too; report what landed */
    if (done == 0 && s->error) {
        errno = s->error;
        return -1;
    }
    return (ssize_t)done;
}

static int sink_close(void *cookie)
{
    (void)cookie; /* the descriptor is closed by bk_outfile_close, after the fsync */
    return 0;
}

int bk_outfile_open(bk_outfile *o, const char *dir, const char *name, bk_err *err)
{
    memset(o, 0, sizeof *o);
    if (snprintf(o->path, sizeof o->path, "%s/%s", dir, name) >= (int)sizeof o->path)
        return bk_err_io(err, "%s/%s: path too long", dir, name);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp", o->path);
    outfile_sink *s = calloc(1, sizeof *s);
    if (!s) return bk_err_nomem(err, o->tmp);
    s->fd = open(o->tmp, O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (s->fd < 0) {
        int e = errno;
        free(s);
        return bk_err_io(err, "%s: %s", o->tmp, strerror(e));
    }
    cookie_io_functions_t io = {.read = NULL, .write = sink_write, .seek = NULL, .close = sink_close};
    o->f = fopencookie(s, "w", io);
    if (!o->f) {
        close(s->fd);
        remove(o->tmp);
        free(s);
        return bk_err_io(err, "%s: cannot open a stream", o->tmp);
    }
    o->sink = s;
    return 0;
}

/* Cuts the file back to its last complete line within the good prefix;
 * returns the bytes kept. */
static long long keep_whole_lines(int fd, long long good)
{
    char buf[4096];
    long long end = good;
    while (end > 0) {
        long long from = end > (long long)sizeof buf ? end - (long long)sizeof buf : 0;
        ssize_t n = pread(fd, buf, (size_t)(end - from), from);
        if (n <= 0) { end = 0; break; }
        ssize_t i = n;
        while (i > 0 && buf[i - 1] != '\n') i--;
        if (i > 0) { end = from + i; break; }
        end = from;
    }
    if (ftruncate(fd, end) != 0) return -1;
    return end;
}

int bk_outfile_close(bk_outfile *o, bk_err *err)
{
    if (!o->f) return 0;
    outfile_sink *s = o->sink;
    int bad = fflush(o->f) != 0 || ferror(o->f);
    fclose(o->f);
    o->f = NULL;
    o->sink = NULL;
    int werr = s->error ? s->error : bad ? EIO : 0;
    long long kept = s->good;
    if (werr) kept = keep_whole_lines(s->fd, s->good);
    int serr = fsync(s->fd) != 0 ? errno : 0;
    int cerr = close(s->fd) != 0 ? errno : 0;
    free(s);
    if (werr && kept <= 0) {
        remove(o->tmp);
        return bk_err_io(err, "%s: write failed: %s (nothing could be kept)", o->path, strerror(werr));
    }
    if (rename(o->tmp, o->path) < 0) {
        int e = errno;
        remove(o->tmp);
        return bk_err_io(err, "%s: cannot rename %s into place: %s (its data is lost)", o->path, o->tmp,
                          strerror(e));
    }
    if (werr)
        return bk_err_io(err, "%s: write failed: %s; kept the first %lld bytes (whole lines only)", o->path,
                          strerror(werr), kept);
    if (serr || cerr)
        return bk_err_io(err, "%s: %s failed: %s (the file may be incomplete on disk)", o->path,
                          serr ? "fsync" : "close", strerror(serr ? serr : cerr));
    return 0;
}

void bk_outfile_discard(bk_outfile *o)
{
    if (!o->f) return;
    outfile_sink *s = o->sink;
    fclose(o->f);
    o->f = NULL;
    o->sink = NULL;
    close(s->fd);
    free(s);
    remove(o->tmp);
}

/* ---- binary files published whole ---------------------------------------- */

/* Whether files may be made unnamed: -1 not known yet, then 0 for good
 * without /proc (linkat names the file by its descriptor's path there) or
 * after a file system or kernel without O_TMPFILE. Encoder threads read
 * and set it concurrently; every one of them would set the same. */
static atomic_int blob_unnamed_ok = -1;

int bk_outblob_open(bk_outblob *o, const char *path, bk_err *err)
{
    memset(o, 0, sizeof *o);
    o->fd = -1;
    if (snprintf(o->path, sizeof o->path, "%s", path) >= (int)sizeof o->path)
        return bk_err_io(err, "%s: path too long", path);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp", path);
    if (atomic_load(&blob_unnamed_ok) < 0)
        atomic_store(&blob_unnamed_ok, access("/proc/self/fd", X_OK) == 0);
    if (atomic_load(&blob_unnamed_ok)) {
        char dir[4096];
        const char *slash = strrchr(path, '/');
        if (!slash)
            snprintf(dir, sizeof dir, ".");
        else
            snprintf(dir, sizeof dir, "%.*s", slash == path ? 1 : (int)(slash - path), path);
        o->fd = open(dir, O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
        if (o->fd >= 0) {
            o->unnamed = 1;
            return 0;
        }
        int e = errno;
        if (e == EOPNOTSUPP || e == EISDIR || e == EINVAL)
            atomic_store(&blob_unnamed_ok, 0);   /* then a named temporary, as below */
        else
            return bk_err_io(err, "%s: cannot create: %s", path, strerror(e));
    }
    if ((o->fd = open(o->tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666)) < 0)
        return bk_err_io(err, "%s: cannot create: %s", o->tmp, strerror(errno));
    return 0;
}

int bk_outblob_put(bk_outblob *o, const void *data, size_t n)
{
    const char *p = data;
    while (n > 0 && !o->error) {
        ssize_t k = write(o->fd, p, n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0) {
            o->error = k < 0 ? errno : ENOSPC;
            break;
        }
        p += k;
        n -= (size_t)k;
    }
    return o->error ? -1 : 0;
}

void bk_outblob_discard(bk_outblob *o)
{
    if (o->fd < 0)
        return;
    close(o->fd);
    o->fd = -1;
    if (!o->unnamed)
        remove(o->tmp);
}

/* Whether linkat may name a file by its descriptor alone (AT_EMPTY_PATH:
 * Linux 6.10 lets a process do so for a file it opened; older kernels want
 * CAP_DAC_READ_SEARCH): -1 not known yet, 1 yes, 0 no, then through
 * /proc/self/fd, a path walk through procfs more per file. */
static atomic_int blob_flink_ok = -1;

/* Links the unnamed file of fd at path. */
static int blob_link(int fd, const char *path)
{
    if (atomic_load(&blob_flink_ok) != 0) {
        if (linkat(fd, "", AT_FDCWD, path, AT_EMPTY_PATH) == 0) {
            atomic_store(&blob_flink_ok, 1);
            return 0;
        }
        if (errno != ENOENT && errno != EPERM)
            return -1;
        if (atomic_load(&blob_flink_ok) == 1)
            return -1;   /* it worked before: ENOENT means path's folder went */
        atomic_store(&blob_flink_ok, 0);
    }
    char self[64];
    snprintf(self, sizeof self, "/proc/self/fd/%d", fd);
    return linkat(AT_FDCWD, self, AT_FDCWD, path, AT_SYMLINK_FOLLOW);
}

int bk_outblob_publish(bk_outblob *o, bk_err *err)
{
    if (o->fd < 0)
        return bk_err_io(err, "%s: not open", o->path);
    if (o->error) {
        int e = o->error;
        bk_outblob_discard(o);
        return bk_err_io(err, "%s: write failed: %s", o->path, strerror(e));
    }
    if (o->unnamed) {
        int rc = blob_link(o->fd, o->path);
        if (rc != 0 && errno == EEXIST) {
            /* linkat does not replace: a file already at path is replaced
             * by naming this one path.tmp and renaming that, below */
            remove(o->tmp);
            rc = blob_link(o->fd, o->tmp);
            o->unnamed = rc != 0;
        }
        if (rc != 0) {
            int e = errno;
            bk_outblob_discard(o);
            return bk_err_io(err, "%s: cannot link the written file into place: %s", o->path, strerror(e));
        }
    }
    int cerr = close(o->fd) != 0 ? errno : 0;
    o->fd = -1;
    if (o->unnamed)   /* it is at path */
        return cerr ? bk_err_io(err, "%s: close failed: %s", o->path, strerror(cerr)) : 0;
    if (cerr) {
        remove(o->tmp);
        return bk_err_io(err, "%s: write failed: %s", o->tmp, strerror(cerr));
    }
    if (rename(o->tmp, o->path) != 0) {
        int e = errno;
        remove(o->tmp);
        return bk_err_io(err, "%s: cannot rename from %s: %s", o->path, o->tmp, strerror(e));
    }
    return 0;
}
