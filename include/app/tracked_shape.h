/* tracked_shape: the initial shape of initial.shape = tracked, from one
 * frame file that `buckle track` writes (OUT/tracked/frame_NNNNN.csv:
 * x_cm, y_cm, visible, y_smooth_cm in the filament frame, the fixed clamp
 * point at the origin) and the moving clamp point of that frame, (x, 0)
 * with x the clamp_x_cm of row NNNNN of OUT/tracked.csv beside it.
 *
 * The polyline is the fixed clamp point, the visible columns strictly
 * between the clamps (y_smooth_cm where finite, else y_cm), and the moving
 * clamp point. Its length against the scene's L (documented choice): a
 * length more than 1 % off L is refused (bad input, as for initial.shape =
 * csv; the clamp distance or the scale is then wrong, not the shape).
 * Within 1 %, the clamp points stay where they were tracked and the
 * shape's height is scaled, y -> lambda y, until N equal chords from clamp
 * to clamp are exactly L/N long: the filament starts unstrained with the
 * scene's rest length and the measured clamp distance, and the tracked
 * shape's form. (Neither trimming nor extending an end: both would move a
 * clamp point the simulation holds.) */
#ifndef BK_APP_TRACKED_SHAPE_H
#define BK_APP_TRACKED_SHAPE_H

#include <stddef.h>

#include "base/error.h"

/* Beads r (2(N+1)) of the tracked shape with rest length L_m; *lambda (may
 * be NULL) the height scale applied; warn: issue the scaling warning (0
 * for a check ahead of the read that warns). Bad input names the file. */
int bk_tracked_shape_read(const char *frame_csv, size_t n_seg, double L_m, double *r, double *lambda, int warn,
                          bk_err *err);

/* The same from a polyline already in m (first point at the origin, the
 * last the moving clamp point). */
int bk_tracked_shape_fit(const char *what, const double *pts, size_t n_pts, size_t n_seg, double L_m, double *r,
                         double *lambda, int warn, bk_err *err);

#endif
