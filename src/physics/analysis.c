/* analysis: inflection points and the paper's effective wavenumber.
 *
 * The paper's criterion: consecutive inflection points are half a wavelength
 * apart, so lambda = 2 * mean spacing and kappa_eff = 2 pi / lambda. Its
 * spread gives the SD; the SE divides by sqrt(number of spacings). */
#include "physics/analysis.h"

#include <math.h>

#include "physics/model.h"

/* Position of a point between vertices i and i+1 at fraction f, measured
 * along x or along the arc length accumulated in *arc. */
static double measure_at(const double *r, size_t i, double f, bk_measure measure, double arc_i)
{
    double dx = r[2 * i + 2] - r[2 * i], dy = r[2 * i + 3] - r[2 * i + 1];
    if (measure == BK_MEASURE_X) return r[2 * i] + f * dx;
    return arc_i + f * sqrt(dx * dx + dy * dy);
}

size_t bk_inflections_find(const double *r, size_t n, size_t first, size_t last,
                           bk_measure measure, double *out_xy, double *pos, size_t cap)
{
    if (n < 3 || first < 1 || last > n - 2 || first >= last) return 0;
    size_t count = 0;
    double arc = 0.0; /* arc length at vertex i */
    for (size_t i = 0; i < first; i++) {
        double dx = r[2 * i + 2] - r[2 * i], dy = r[2 * i + 3] - r[2 * i + 1];
        arc += sqrt(dx * dx + dy * dy);
    }
    /* A zero angle is not a sign change by itself: remember the last nonzero
     * angle and place the crossing between it and the next opposite one. */
    size_t prev = first;
    double th_prev = bk_model_turning_angle(r, first);
    double arc_prev = arc;
    for (size_t i = first + 1; i <= last; i++) {
        double dx = r[2 * i] - r[2 * i - 2], dy = r[2 * i + 1] - r[2 * i - 1];
        arc += sqrt(dx * dx + dy * dy);
        double th = bk_model_turning_angle(r, i);
        if (th == 0.0) continue;
        if (th_prev == 0.0) { prev = i; th_prev = th; arc_prev = arc; continue; }
        if ((th > 0) != (th_prev > 0)) {
            /* linear interpolation of the angle between vertex prev and vertex i,
             * walked along the polyline segments in between */
            double f = th_prev / (th_prev - th);
            double span = (double)(i - prev) * f;
            size_t seg = prev + (size_t)floor(span);
            double fs = span - floor(span);
            if (seg >= i) { seg = i - 1; fs = 1.0; }
            double arc_seg = arc_prev;
            for (size_t k = prev; k < seg; k++) {
                double ex = r[2 * k + 2] - r[2 * k], ey = r[2 * k + 3] - r[2 * k + 1];
                arc_seg += sqrt(ex * ex + ey * ey);
            }
            if (count < cap) {
                if (out_xy) {
                    out_xy[2 * count] = r[2 * seg] + fs * (r[2 * seg + 2] - r[2 * seg]);
                    out_xy[2 * count + 1] = r[2 * seg + 1] + fs * (r[2 * seg + 3] - r[2 * seg + 1]);
                }
                if (pos) pos[count] = measure_at(r, seg, fs, measure, arc_seg);
            }
            count++;
        }
        prev = i;
        th_prev = th;
        arc_prev = arc;
    }
    return count;
}

bk_kappa bk_kappa_from_positions(const double *pos, size_t m, double length_m)
{
    bk_kappa k = {m, NAN, NAN, NAN};
    if (m < 2) return k;
    size_t nh = m - 1;
    double mean = 0.0;
    for (size_t j = 0; j < nh; j++) mean += fabs(pos[j + 1] - pos[j]);
    mean /= (double)nh;
    double var = 0.0;
    for (size_t j = 0; j < nh; j++) {
        double d = fabs(pos[j + 1] - pos[j]) - mean;
        var += d * d;
    }
    double sd_h = nh > 1 ? sqrt(var / (double)(nh - 1)) : 0.0;
    /* kappa L = pi L / mean(h); first-order propagation of the spread of h */
    k.kappaL = M_PI * length_m / mean;
    k.kappaL_sd = k.kappaL * sd_h / mean;
    k.kappaL_se = k.kappaL_sd / sqrt((double)nh);
    return k;
}

bk_kappa bk_kappa_of_curve(const double *r, size_t n, size_t first, size_t last,
                           bk_measure measure, double length_m, double *pos_work)
{
    size_t m = bk_inflections_find(r, n, first, last, measure, NULL, pos_work, n);
    if (m > n) m = n;
    return bk_kappa_from_positions(pos_work, m, length_m);
}
