/* fuzz_trajectory: the piston-record reader of protocol.kind = trajectory
 * (io/trajectory over io/csv: t_s,disp_m or a tracked.csv) on a memfd.
 * Invariant: an accepted record has at least two rows, strictly increasing
 * finite times and finite displacements; a refusal has a message. */
#include "fuzz_memfd.h"
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "io/trajectory.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64];
    int fd = fuzz_memfd(data, size, path);
    if (fd < 0) return 0;
    double *t = NULL, *x = NULL;
    size_t n = 0;
    bk_err err = {0};
    if (bk_trajectory_read(path, &t, &x, &n, &err) == 0) {
        if (n < 2) abort();
        for (size_t k = 0; k < n; k++) {
            if (!isfinite(t[k]) || !isfinite(x[k])) abort();
            if (k && !(t[k] > t[k - 1])) abort();
        }
        free(t);
        free(x);
    } else if (!err.msg[0]) {
        abort();
    }
    close(fd);
    return 0;
}
