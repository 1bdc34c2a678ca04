/* shape: initial bead configurations, every segment exactly dl long.
 *
 * Modes are phi_k(s) = sin(pi s/L) sin(k pi s/L), which vanish with zero
 * slope at both ends (clamped); phi_1 = (1 - cos(2 pi s/L))/2 is the paper's
 * first clamped mode. Odd k are symmetric, even k antisymmetric. */
#ifndef BK_PHYSICS_SHAPE_H
#define BK_PHYSICS_SHAPE_H

#include <stddef.h>

#include "base/error.h"

/* y(s) = sum_k amp_m[k-1] phi_k(s) for k = 1..n_modes; beads r (2(N+1)):
 * r_0 at the origin, y_n = y(n dl), x from |r_{n+1}-r_n| = dl. */
int bk_shape_modes(size_t n_seg, double length_m, const double *amp_m, size_t n_modes, double *r,
                   bk_err *err);

/* Adds a seeded random perturbation: amplitude_m * sum_k xi_k phi_k / k^2
 * over k = 1..n_modes, xi_k standard normal from GSL's mt19937 with `seed`;
 * then re-imposes segment length dl. */
int bk_shape_perturb(size_t n_seg, double length_m, double amplitude_m, size_t n_modes,
                     unsigned long seed, double *r, bk_err *err);

/* Resamples a polyline (n_pts points, interleaved x,y, m) at N+1 points of
 * equal arc length. The curve's own arc length is kept (a curve longer or
 * shorter than L starts strained). */
int bk_shape_from_polyline(size_t n_seg, const double *pts, size_t n_pts, double *r, bk_err *err);

#endif
