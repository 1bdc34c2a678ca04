/* snapshot: the one record that flows from the simulation to every consumer
 * (CSV writers, renderer, comparison). It owns copies of everything, so a
 * consumer never reaches back into the integrator. SI units. */
#ifndef BK_PHYSICS_SNAPSHOT_H
#define BK_PHYSICS_SNAPSHOT_H

#include <stddef.h>

typedef struct bk_snapshot {
    long index;             /* output index, 0-based, in time order */
    double t_s;             /* simulated time */
    size_t n_beads;         /* N + 1 */
    double *r_m;            /* 2*n_beads, interleaved x,y */
    double *tension_N;      /* n_beads - 1 segment tensions, positive = stretched */
    double force0_N[2];     /* reaction the clamp at bead 0 (fixed end) applies on the filament */
    double forceN_N[2];     /* reaction the clamp at bead N (moving end) applies on the filament */
    double disp_m;          /* displacement of the moving clamp from its start, positive = compression */
    double V_E_J, V_B_J;    /* stretching and bending energies */
    double ymax_m;          /* max |y| over the beads */
    /* inflection-point analysis; valid only when has_kappa */
    int has_kappa;
    size_t n_inflect;       /* number of inflection points found */
    size_t cap_inflect;     /* allocated length of inflect_m / 2 */
    double *inflect_m;      /* 2*n_inflect, interleaved x,y of each inflection point */
    double kappaL;          /* kappa_eff * L, NaN when fewer than 2 inflection points */
    double kappaL_se;       /* its standard error */
    double kappaL_sd;       /* its standard deviation */
} bk_snapshot;

bk_snapshot *bk_snapshot_alloc(size_t n_beads);
void bk_snapshot_free(bk_snapshot *s);
/* Copies src into dst; both must have the same n_beads. */
/* Copies src's scalar fields (time, counts, forces, ...) into dst and keeps
 * dst's own arrays and their capacity: the first half of a copy, and what
 * a reader of stored snapshots needs before it fills the arrays. */
void bk_snapshot_header_set(bk_snapshot *dst, const bk_snapshot *src);
void bk_snapshot_copy(bk_snapshot *dst, const bk_snapshot *src);

#endif
