/* fuzz_figures_csv: the one CSV reader of the run folders (io/csv: forces,
 * kappa, shapes, tracked, ensemble tables read by `buckle figures` and
 * ensemble --collect), on a memfd, with a column of each kind. Invariant:
 * no crash; a column without BK_CSV_NAN_OK is finite in every row. */
#include "fuzz_memfd.h"
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "io/csv.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const bk_csv_col cols[] = {
        {"t_s", 0}, {"P_fixed_N", 0}, {"kappaL", BK_CSV_NAN_OK}, {"scene", BK_CSV_TEXT | BK_CSV_OPTIONAL},
        {"disp_m", BK_CSV_OPTIONAL},
    };
    char path[64];
    int fd = fuzz_memfd(data, size, path);
    if (fd < 0) return 0;
    bk_csv_table t;
    bk_err err = {0};
    if (bk_csv_read(path, cols, 5, &t, &err) == 0) {
        for (size_t i = 0; i < t.n; i++)
            if (!isfinite(t.col[0][i]) || !isfinite(t.col[1][i]) || (t.col[4] && !isfinite(t.col[4][i]))) abort();
        bk_csv_table_free(&t);
    } else if (!err.msg[0]) {
        abort();
    }
    close(fd);
    return 0;
}
