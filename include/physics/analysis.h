/* analysis: what is measured on a shape: inflection points, the effective
 * wavenumber of the paper's criterion, the clamp forces, the snapshot. */
#ifndef BK_PHYSICS_ANALYSIS_H
#define BK_PHYSICS_ANALYSIS_H

#include <stddef.h>

typedef enum { BK_MEASURE_X = 0, BK_MEASURE_ARC = 1 } bk_measure;

typedef struct bk_kappa {
    size_t n_inflect;   /* inflection points found */
    double kappaL;      /* kappa_eff * L (NaN with fewer than 2 points) */
    double kappaL_se;   /* standard error: sd / sqrt(number of half-wavelengths) */
    double kappaL_sd;   /* standard deviation, propagated from the half-wavelengths */
} bk_kappa;

/* Inflection points of the polyline r (n points, interleaved x,y, metres):
 * sign changes of the discrete curvature (turning angle) at the vertices
 * first..last (inclusive, 1 <= first, last <= n-2), located by linear
 * interpolation along the polyline. Writes up to cap points (x,y) to out_xy
 * and, when pos is not NULL, their positions along x or arc length to pos.
 * Returns the number found (may exceed cap; only cap are written). */
size_t bk_inflections_find(const double *r, size_t n, size_t first, size_t last,
                           bk_measure measure, double *out_xy, double *pos, size_t cap);

/* kappa_eff from the sorted positions of m inflection points (metres):
 * half-wavelengths h_j = pos[j+1]-pos[j], lambda = 2 mean(h), kappa = 2 pi/lambda. */
bk_kappa bk_kappa_from_positions(const double *pos, size_t m, double length_m);

/* Convenience: inflections and kappa of a polyline in one call; workspace-free
 * (uses pos_work of capacity n). */
bk_kappa bk_kappa_of_curve(const double *r, size_t n, size_t first, size_t last,
                           bk_measure measure, double length_m, double *pos_work);

#endif
