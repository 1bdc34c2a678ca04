/* figure_ticks: where the ticks of a plot axis go and what they say:
 * 1-2-5 steps on linear axes, whole decades on log axes, the widening of a
 * data range to nice ends. Pure arithmetic, no cairo. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "plot/figure.h"

#include "base/util.h"

/* U+2212 MINUS SIGN: a hyphen is too short beside digits. */
#define MINUS "\xe2\x88\x92"

double bk_fig_nice_step(double lo, double hi, int target)
{
    double span = fabs(hi - lo);
    if (!(span > 0) || !isfinite(span)) span = fabs(lo) > 0 ? fabs(lo) : 1.0;
    if (target < 1) target = 1;
    return bk_nice_125(span / target, BK_NICE_ROUND);
}

/* Replaces a leading '-' by the typographic minus. */
static void set_label(char *dst, size_t len, const char *num)
{
    if (num[0] == '-') snprintf(dst, len, MINUS "%s", num + 1);
    else snprintf(dst, len, "%s", num);
}

static void format_value(double v, double step, char *dst, size_t len)
{
    char num[32];
    int decimals = (int)-floor(log10(step) + 1e-9);
    if (decimals < 0) decimals = 0;
    if (fabs(v) >= 1e6 || decimals > 6) snprintf(num, sizeof num, "%g", v);
    else snprintf(num, sizeof num, "%.*f", decimals, v);
    if (strcmp(num, "-0") == 0 || (num[0] == '-' && strspn(num + 1, "0.") == strlen(num + 1)))
        memmove(num, num + 1, strlen(num));
    set_label(dst, len, num);
}

void bk_fig_ticks_linear(double lo, double hi, int target, bk_fig_ticks *t)
{
    memset(t, 0, sizeof *t);
    if (lo > hi) { double s = lo; lo = hi; hi = s; }
    double step = bk_fig_nice_step(lo, hi, target);
    double k0 = ceil(lo / step - 1e-9), k1 = floor(hi / step + 1e-9);
    for (double k = k0; k <= k1 && t->n < BK_FIG_MAX_TICKS; k++) {
        double v = k * step;
        if (fabs(v) < 1e-9 * step) v = 0;
        t->v[t->n] = v;
        format_value(v, step, t->label[t->n], sizeof t->label[t->n]);
        t->n++;
    }
}

/* Under two decades in range: labelled 1, 2, 5 x 10^k (or every digit). */
static void ticks_log_short(double lo, double hi, bk_fig_ticks *t)
{
    static const double sets[2][9] = {{1, 2, 5}, {1, 2, 3, 4, 5, 6, 7, 8, 9}};
    static const size_t nset[2] = {3, 9};
    for (int s = 0; s < 2 && t->n < 2; s++) {
        t->n = 0;
        for (double k = floor(log10(lo)); k <= ceil(log10(hi)); k++)
            for (size_t j = 0; j < nset[s]; j++) {
                double v = sets[s][j] * pow(10.0, k);
                if (v < lo * (1 - 1e-9) || v > hi * (1 + 1e-9) || t->n >= BK_FIG_MAX_TICKS) continue;
                t->v[t->n] = v;
                format_value(v, pow(10.0, k), t->label[t->n], sizeof t->label[t->n]);
                t->n++;
            }
    }
}

static void add_minor(bk_fig_ticks *t, double v)
{
    if (t->n_minor < sizeof t->minor / sizeof t->minor[0]) t->minor[t->n_minor++] = v;
}

void bk_fig_ticks_log(double lo, double hi, int target, bk_fig_ticks *t)
{
    memset(t, 0, sizeof *t);
    if (lo > hi) { double s = lo; lo = hi; hi = s; }
    if (!(lo > 0)) lo = hi > 0 ? hi * 1e-3 : 1e-3;
    int k0 = (int)ceil(log10(lo) - 1e-9), k1 = (int)floor(log10(hi) + 1e-9);
    if (k1 - k0 + 1 < 2) { ticks_log_short(lo, hi, t); return; }
    if (target < 2) target = 2;
    int every = (k1 - k0 + target - 1) / target;
    if (every < 1) every = 1;
    for (int k = k0; k <= k1 && t->n < BK_FIG_MAX_TICKS; k++) {
        double v = pow(10.0, k);
        if (((k % every) + every) % every != 0) { add_minor(t, v); continue; }
        t->v[t->n] = v;
        if (k < 0) snprintf(t->label[t->n], sizeof t->label[t->n], "10^{" MINUS "%d}", -k);
        else snprintf(t->label[t->n], sizeof t->label[t->n], "10^{%d}", k);
        t->n++;
    }
    if (every > 1) return;
    for (int k = k0 - 1; k <= k1; k++)
        for (int m = 2; m <= 9; m++) {
            double v = m * pow(10.0, k);
            if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) add_minor(t, v);
        }
}

void bk_fig_nice_range(double *lo, double *hi, int log_scale, int target)
{
    double a = *lo, b = *hi;
    if (a > b) { double s = a; a = b; b = s; }
    if (log_scale) {
        if (!(b > 0)) { *lo = 0.1; *hi = 1; return; }
        if (!(a > 0)) a = b * 1e-3;
        double la = floor(log10(a) + 1e-9), lb = ceil(log10(b) - 1e-9);
        if (lb <= la) lb = la + 1;
        *lo = pow(10.0, la);
        *hi = pow(10.0, lb);
        return;
    }
    if (a == b) {
        double d = a != 0 ? fabs(a) * 0.1 : 1.0;
        a -= d;
        b += d;
    }
    double step = bk_fig_nice_step(a, b, target);
    *lo = floor(a / step + 1e-9) * step;
    *hi = ceil(b / step - 1e-9) * step;
}
