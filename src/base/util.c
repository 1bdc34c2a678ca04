/* util: the shared small helpers (see include/base/util.h). */
#include "base/util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int bk_time_same(double a_s, double b_s)
{
    return fabs(a_s - b_s) <= 1e-9 * fmax(1.0, fabs(b_s));
}

double bk_nice_125(double x, bk_nice_mode mode)
{
    if (!(x > 0) || !isfinite(x)) return 1.0;
    double p = pow(10.0, floor(log10(x))), f = x / p;
    switch (mode) {
    case BK_NICE_FLOOR: return (f >= 5.0 ? 5.0 : f >= 2.0 ? 2.0 : 1.0) * p;
    case BK_NICE_ROUND: return (f < 1.5 ? 1.0 : f < 3.5 ? 2.0 : f < 7.5 ? 5.0 : 10.0) * p;
    case BK_NICE_CEIL: {
        static const double m[4] = {1, 2, 5, 10};
        for (int i = 0; i < 4; i++)
            if (m[i] * p >= x * (1 - 1e-12)) return m[i] * p;
        return 10.0 * p;
    }
    }
    return p;
}

double bk_force_unit(double max_N, const char **name)
{
    if (max_N >= 1.0) { *name = "N"; return 1.0; }
    if (max_N >= 1e-3) { *name = "mN"; return 1e-3; }
    *name = "\xc2\xb5N";
    return 1e-6;
}

int bk_colour_parse(const char *text, int alpha_ok, unsigned rgba[4])
{
    size_t n = strlen(text);
    int ok = text[0] == '#' && (n == 7 || (alpha_ok && n == 9));
    for (size_t i = 1; ok && i < n; i++) ok = strchr("0123456789abcdefABCDEF", text[i]) != NULL;
    if (!ok) return -1;
    rgba[3] = 255;
    for (size_t k = 0; k < (n - 1) / 2; k++) sscanf(text + 1 + 2 * k, "%2x", &rgba[k]);
    return 0;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

void bk_sort_doubles(double *v, size_t n)
{
    if (n > 1) qsort(v, n, sizeof *v, cmp_double); /* qsort(NULL, 0, ...) is undefined */
}

double bk_median_sort(double *v, size_t n)
{
    if (n == 0) return NAN;
    bk_sort_doubles(v, n);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
