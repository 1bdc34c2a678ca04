/* util: small helpers every layer shares, written once: the "same output
 * time" test, 1-2-5 nice numbers, the display unit of a force and #rrggbb
 * colours, sorting and medians. No allocation; the sorts work in place. */
#ifndef BK_BASE_UTIL_H
#define BK_BASE_UTIL_H

#include <stddef.h>

/* Output times closer than 1e-9 relative (to max(1, |b_s|)) are one time,
 * e.g. 33.3 s and frame 1998 at 60/s. */
int bk_time_same(double a_s, double b_s);

typedef enum {
    BK_NICE_FLOOR,   /* the largest not above x */
    BK_NICE_ROUND,   /* the nearest: mantissa below 1.5 -> 1, 3.5 -> 2, 7.5 -> 5, else 10 */
    BK_NICE_CEIL     /* the smallest not below x (within 1e-12 relative) */
} bk_nice_mode;

/* 1, 2 or 5 times a power of ten near x > 0 (x <= 0 or NaN: 1). */
double bk_nice_125(double x, bk_nice_mode mode);

/* The display unit for forces up to max_N, so that values read 1..999:
 * returns its size in N (1, 1e-3 or 1e-6; a value in it is F_N / size)
 * and sets *name to "N", "mN" or "µN". */
double bk_force_unit(double max_N, const char **name);

/* "#rrggbb" (or, with alpha_ok, "#rrggbbaa") into 0..255 components; alpha
 * 255 when not given. 0, or -1 when malformed (the caller names the key). */
int bk_colour_parse(const char *text, int alpha_ok, unsigned rgba[4]);

/* Sorts v[0..n) ascending in place (NaN order unspecified). */
void bk_sort_doubles(double *v, size_t n);

/* The median of v[0..n), sorting v in place; NaN when n is 0. */
double bk_median_sort(double *v, size_t n);

#endif
