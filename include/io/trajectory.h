/* trajectory: the measured piston record that drives protocol.kind =
 * trajectory, as a CSV table (io/csv). Two layouts are read, found by the
 * header:
 *  - t_s, disp_m: time (s) and displacement of the moving clamp towards the
 *    fixed one (m, any origin): what `buckle track` writes as trajectory.csv;
 *  - t_s, clamp_x_cm: the tracked.csv of `buckle track` itself, the moving
 *    clamp point's distance from the fixed one (cm); the displacement is
 *    its decrease.
 * Times must increase strictly and every value be finite; each failure
 * names file:line. */
#ifndef BK_IO_TRAJECTORY_H
#define BK_IO_TRAJECTORY_H

#include <stddef.h>

#include "base/error.h"

/* *t_s and *disp_m malloc'd, n >= 2 rows. */
int bk_trajectory_read(const char *path, double **t_s, double **disp_m, size_t *n, bk_err *err);

/* Writes dir/trajectory.csv (t_s, disp_m, relative to the first frame)
 * from dir/tracked.csv; frames without a detected moving clamp are left
 * out, counted in a comment line and a warning. */
int bk_trajectory_write_from_tracked(const char *dir, bk_err *err);

#endif
