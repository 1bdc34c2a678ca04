/* fuzz_shape_csv: the initial-shape CSV reader (io/rundir's polyline over
 * io/csv) and its checks against L = 0.29 m, on a memfd. Invariant: an
 * accepted shape has finite points, starts at the clamp and has a length
 * within 1 % of L. */
#include "fuzz_memfd.h"
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "app/shape_csv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char path[64];
    int fd = fuzz_memfd(data, size, path);
    if (fd < 0) return 0;
    double *p;
    size_t n;
    bk_err err = {0};
    const double L = 0.29;
    if (bk_shape_csv_read(path, L, &p, &n, &err) < 0) {
        close(fd);
        if (!err.msg[0]) abort();
        return 0;
    }
    close(fd);
    double total = 0;
    for (size_t i = 0; i + 1 < n; i++) total += hypot(p[2 * i + 2] - p[2 * i], p[2 * i + 3] - p[2 * i + 1]);
    if (n < 2 || !(fabs(total - L) <= 0.01 * L + 1e-12) || hypot(p[0], p[1]) > 1e-3 * L) abort();
    free(p);
    return 0;
}
