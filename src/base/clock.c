/* clock: monotonic seconds and the start-up stamps (see include/base/clock.h). */
#include "base/clock.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

double bk_clock_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

void bk_clock_stamp(const char *what)
{
    static int on = -1; /* the environment is read once: later calls cost a compare */
    if (on < 0) on = getenv("BUCKLE_STAMPS") != NULL;
    if (on) fprintf(stderr, "buckle-stamp %s %.9f\n", what, bk_clock_s());
}
