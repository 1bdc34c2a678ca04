/* camera_summary: the summary line of the commands that read
 * camera frames (see include/app/camera_summary.h). */
#include "app/camera_summary.h"

#include <math.h>
#include <string.h>

void bk_track_tally_add(bk_track_tally *s, const bk_track_frame *f, size_t k, double t_s)
{
    if (s->n == 0) {
        s->t0_s = t_s;
        s->cov_min = INFINITY;
    }
    s->t1_s = t_s;
    s->n++;
    s->cov_sum += f->coverage;
    if (f->coverage < s->cov_min) {
        s->cov_min = f->coverage;
        s->cov_min_frame = k;
    }
    for (int c = f->col_first; c <= f->col_last; c++)
        /* The columns' own fits, not the fitted centre-line (which is
         * smooth already): their scatter is the tracking noise. */
        if (f->visible[c] && isfinite(f->y_col_px[c]) && isfinite(f->y_smooth_px[c])) {
            double d = f->y_col_px[c] - f->y_smooth_px[c];
            s->res2_px2 += d * d;
            s->n_res++;
        }
}

void bk_track_tally_print(const bk_track_tally *s, const char *who, const char *extra,
                          const char *outdir, FILE *out)
{
    double rms = s->n_res ? sqrt(s->res2_px2 / (double)s->n_res) : NAN;
    fprintf(out, "%s: %zu frames read, t = %.6g .. %.6g s, coverage min %.2f %% (frame %zu) mean"
            " %.2f %%, centre-line RMS residual %.3f px about its smoothed fit%s%s, outputs in %s\n",
            who, s->n, s->t0_s, s->t1_s, 100 * s->cov_min, s->cov_min_frame,
            s->n ? 100 * s->cov_sum / (double)s->n : NAN, rms, extra ? ", " : "",
            extra ? extra : "", outdir);
    fflush(out);
}
