/* shape_csv: the initial-shape CSV of a scene (initial.shape = csv), read
 * by io/rundir (x and y columns in a length unit, finite numbers, file:line
 * for a bad cell) and then checked against the filament before a run.
 * Refused: fewer than 2 points, a start away from the fixed clamp at (0, 0)
 * by more than BK_SHAPE_CSV_ORIGIN_TOL * L, a polyline that turns back on
 * itself (two consecutive segments at more than 90 degrees), and a length
 * differing from L by more than BK_SHAPE_CSV_LENGTH_TOL * L. */
#ifndef BK_APP_SHAPE_CSV_H
#define BK_APP_SHAPE_CSV_H

#include <stddef.h>

#include "base/error.h"

#define BK_SHAPE_CSV_LENGTH_TOL 0.01   /* relative: 1 % of L */
#define BK_SHAPE_CSV_ORIGIN_TOL 1e-3   /* relative to L */

/* Reads the points (x, y pairs in m, malloc'ed into *pts) and checks them
 * against the rest length L_m; every failure is bad input naming path. */
int bk_shape_csv_read(const char *path, double L_m, double **pts, size_t *n, bk_err *err);

/* The checks alone, on n points p (x0 y0 x1 y1 ...). */
int bk_shape_csv_check(const char *path, const double *p, size_t n, double L_m, bk_err *err);

#endif
