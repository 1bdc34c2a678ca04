/* snapstore: the frames' snapshots of a run on a temporary, unlinked file
 * (see include/app/snapstore.h). A record is the snapshot struct's scalars
 * followed by its arrays, all in this machine's binary form: the file never
 * outlives the process, so it needs no portable format. */
#include "app/snapstore.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct bk_snapstore {
    FILE *f;
    size_t n;
    char path[1200];
    char buf[256 << 10];   /* the stream's buffer (see bk_snapstore_alloc) */
};

bk_snapstore *bk_snapstore_alloc(const char *dir, bk_err *err)
{
    bk_snapstore *st = bk_calloc(1, sizeof *st, err, "the frames' snapshot store");
    if (!st)
        return NULL;
    snprintf(st->path, sizeof st->path, "%s/.snapshots-XXXXXX", dir);
    int fd = mkstemp(st->path);
    if (fd < 0) {
        bk_err_io(err, "%s: cannot make the frames' snapshot store: %s", dir, strerror(errno));
        free(st);
        return NULL;
    }
    unlink(st->path); /* gone from the folder now; the data lives until close */
    if (!(st->f = fdopen(fd, "w+b"))) {
        close(fd);
        bk_err_nomem(err, "the frames' snapshot store");
        free(st);
        return NULL;
    }
    /* stdio's 4 kB buffer made a read(2) and a write(2) of every 4 kB,
     * 2,300 of each for paper-slow's 9 MB; this one makes 36 (glibc takes a
     * size only with a buffer) */
    setvbuf(st->f, st->buf, _IOFBF, sizeof st->buf);
    return st;
}

void bk_snapstore_free(bk_snapstore *st)
{
    if (!st) return;
    if (st->f) fclose(st->f);
    free(st);
}

size_t bk_snapstore_count(const bk_snapstore *st) { return st->n; }

int bk_snapstore_put(bk_snapstore *st, const bk_snapshot *s, bk_err *err)
{
    size_t nb = s->n_beads, ni = s->n_inflect > s->cap_inflect ? s->cap_inflect : s->n_inflect;
    bk_snapshot head = *s;
    head.n_inflect = ni;
    head.r_m = head.tension_N = head.inflect_m = NULL;
    if (fwrite(&head, sizeof head, 1, st->f) != 1 || fwrite(s->r_m, sizeof *s->r_m, 2 * nb, st->f) != 2 * nb ||
        fwrite(s->tension_N, sizeof *s->tension_N, nb - 1, st->f) != nb - 1 ||
        fwrite(s->inflect_m, sizeof *s->inflect_m, 2 * ni, st->f) != 2 * ni)
        return bk_err_io(err, "the frames' snapshot store in %.*s: %s", (int)(strrchr(st->path, '/') - st->path),
                         st->path, strerror(errno ? errno : EIO));
    st->n++;
    return 0;
}

int bk_snapstore_rewind(bk_snapstore *st, bk_err *err)
{
    if (fflush(st->f) != 0 || fseek(st->f, 0, SEEK_SET) != 0)
        return bk_err_io(err, "the frames' snapshot store: %s", strerror(errno));
    return 0;
}

int bk_snapstore_get(bk_snapstore *st, bk_snapshot *s, bk_err *err)
{
    bk_snapshot head;
    if (fread(&head, sizeof head, 1, st->f) != 1) return bk_err_io(err, "the frames' snapshot store: short read");
    if (head.n_beads != s->n_beads || head.n_inflect > s->cap_inflect)
        return bk_err_set(err, "the frames' snapshot store: a snapshot of %zu beads, expected %zu", head.n_beads,
                          s->n_beads);
    size_t nb = head.n_beads, ni = head.n_inflect;
    bk_snapshot_header_set(s, &head);
    if (fread(s->r_m, sizeof *s->r_m, 2 * nb, st->f) != 2 * nb ||
        fread(s->tension_N, sizeof *s->tension_N, nb - 1, st->f) != nb - 1 ||
        fread(s->inflect_m, sizeof *s->inflect_m, 2 * ni, st->f) != 2 * ni)
        return bk_err_io(err, "the frames' snapshot store: short read");
    return 0;
}
