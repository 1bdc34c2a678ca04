/* output: temporary-then-rename output files, and mkdir -p. */
#include "base/outfile.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int bk_mkdir_p(const char *dir, bk_err *err)
{
    char buf[1024];
    if (snprintf(buf, sizeof buf, "%s", dir) >= (int)sizeof buf) return bk_err_io(err, "%s: path too long", dir);
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (mkdir(buf, 0777) < 0 && errno != EEXIST) return bk_err_io(err, "%s: %s", buf, strerror(errno));
        *p = '/';
    }
    if (mkdir(buf, 0777) < 0 && errno != EEXIST) return bk_err_io(err, "%s: %s", buf, strerror(errno));
    return 0;
}

int bk_outfile_open(bk_outfile *o, const char *dir, const char *name, bk_err *err)
{
    memset(o, 0, sizeof *o);
    if (snprintf(o->path, sizeof o->path, "%s/%s", dir, name) >= (int)sizeof o->path)
        return bk_err_io(err, "%s/%s: path too long", dir, name);
    snprintf(o->tmp, sizeof o->tmp, "%s.tmp", o->path);
    o->f = fopen(o->tmp, "w");
    if (!o->f) return bk_err_io(err, "%s: %s", o->tmp, strerror(errno));
    return 0;
}

int bk_outfile_close(bk_outfile *o, bk_err *err)
{
    if (!o->f) return 0;
    int bad = fflush(o->f) != 0 || ferror(o->f);
    int saved = errno;
    if (fclose(o->f) != 0 && !bad) { bad = 1; saved = errno; }
    o->f = NULL;
    if (bad) {
        remove(o->tmp);
        return bk_err_io(err, "%s: write failed: %s", o->path, strerror(saved));
    }
    if (rename(o->tmp, o->path) < 0) return bk_err_io(err, "%s: %s", o->path, strerror(errno));
    return 0;
}

void bk_outfile_discard(bk_outfile *o)
{
    if (!o->f) return;
    fclose(o->f);
    o->f = NULL;
    remove(o->tmp);
}
