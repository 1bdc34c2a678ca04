/* snapshot: allocation and copying of the record handed to consumers. */
#include "physics/snapshot.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

bk_snapshot *bk_snapshot_alloc(size_t n_beads)
{
    bk_snapshot *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    s->n_beads = n_beads;
    s->cap_inflect = n_beads;
    s->r_m = calloc(2 * n_beads, sizeof *s->r_m);
    s->tension_N = calloc(n_beads, sizeof *s->tension_N);
    s->inflect_m = calloc(2 * s->cap_inflect, sizeof *s->inflect_m);
    if (!s->r_m || !s->tension_N || !s->inflect_m) {
        bk_snapshot_free(s);
        return NULL;
    }
    s->kappaL = s->kappaL_se = s->kappaL_sd = NAN;
    return s;
}

void bk_snapshot_free(bk_snapshot *s)
{
    if (!s) return;
    free(s->r_m);
    free(s->tension_N);
    free(s->inflect_m);
    free(s);
}

void bk_snapshot_header_set(bk_snapshot *dst, const bk_snapshot *src)
{
    double *r = dst->r_m, *T = dst->tension_N, *inf = dst->inflect_m;
    size_t cap = dst->cap_inflect;
    *dst = *src;
    dst->r_m = r;
    dst->tension_N = T;
    dst->inflect_m = inf;
    dst->cap_inflect = cap;
}

void bk_snapshot_copy(bk_snapshot *dst, const bk_snapshot *src)
{
    bk_snapshot_header_set(dst, src);
    double *r = dst->r_m, *T = dst->tension_N, *inf = dst->inflect_m;
    size_t cap = dst->cap_inflect;
    memcpy(r, src->r_m, 2 * src->n_beads * sizeof *r);
    memcpy(T, src->tension_N, (src->n_beads - 1) * sizeof *T);
    if (dst->n_inflect > cap) dst->n_inflect = cap;
    memcpy(inf, src->inflect_m, 2 * dst->n_inflect * sizeof *inf);
}
