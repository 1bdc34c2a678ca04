/* snapstore: the frames' snapshots of a run, kept between the data pass and
 * the frames pass, so that frames are drawn after the whole run is known
 * (its largest tension, its whole force history) without simulating it a
 * second time. The store is a temporary file in the run folder, unlinked
 * as soon as it is open: it costs about 8 * (3 N + 20) bytes a frame
 * (9 MB for paper-slow's 2401 frames at N = 150), never memory, and
 * nothing of it is left behind, whatever way the run ends. Snapshots come
 * back bit for bit, in the order they were put. */
#ifndef BK_APP_SNAPSTORE_H
#define BK_APP_SNAPSTORE_H

#include <stddef.h>

#include "base/error.h"
#include "physics/snapshot.h"

typedef struct bk_snapstore bk_snapstore;

/* An empty store in dir (which must exist and be writable). */
bk_snapstore *bk_snapstore_alloc(const char *dir, bk_err *err);
void bk_snapstore_free(bk_snapstore *st);

/* Appends a copy of s (every field, its inflection points too). */
int bk_snapstore_put(bk_snapstore *st, const bk_snapshot *s, bk_err *err);

/* Snapshots put so far. */
size_t bk_snapstore_count(const bk_snapstore *st);

/* Reading starts again at the first snapshot. */
int bk_snapstore_rewind(bk_snapstore *st, bk_err *err);

/* The next snapshot into s (of the same n_beads as those put). */
int bk_snapstore_get(bk_snapstore *st, bk_snapshot *s, bk_err *err);

#endif
