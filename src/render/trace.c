/* trace: history and drawing of the live force trace (see
 * include/render/trace.h). The history is decimated at draw time to a
 * point per 3 px (a dot per 4 px), so a long run does not make frames
 * slower as it goes. */
#include "render/trace.h"

#include "base/util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

typedef struct sample {
    double t_s, P_moving_N, P_fixed_N, kappaL;
} sample;

struct bk_trace {
    sample *s;
    size_t n, cap;
    double P_max_N, kappa_max;
    double t_end_s, P_end_N;   /* axes of the last drawing */
};

bk_trace *bk_trace_alloc(void) { return calloc(1, sizeof(bk_trace)); }

void bk_trace_free(bk_trace *t)
{
    if (!t) return;
    free(t->s);
    free(t);
}

int bk_trace_push(bk_trace *t, const bk_snapshot *snap)
{
    if (t->n == t->cap) {
        size_t cap = t->cap ? 2 * t->cap : 256;
        sample *s = realloc(t->s, cap * sizeof *s);
        if (!s) return -1;
        t->s = s;
        t->cap = cap;
    }
    sample *x = &t->s[t->n++];
    x->t_s = snap->t_s;
    x->P_fixed_N = snap->force0_N[0];
    x->P_moving_N = -snap->forceN_N[0];
    x->kappaL = snap->has_kappa ? snap->kappaL : NAN;
    t->P_max_N = fmax(t->P_max_N, fmax(fabs(x->P_fixed_N), fabs(x->P_moving_N)));
    if (isfinite(x->kappaL)) t->kappa_max = fmax(t->kappa_max, x->kappaL);
    return 0;
}

static void series_draw(const bk_trace *t, bk_draw *d, const bk_trace_style *st, int which, bk_rgba col)
{
    float w = st->x1 - st->x0, h = st->y1 - st->y0;
    float px = 0, py = 0;
    int have = 0;
    for (size_t i = 0; i < t->n; i++) {
        const sample *s = &t->s[i];
        double v = which == 0 ? s->P_moving_N : s->P_fixed_N;
        float x = st->x0 + w * (float)(s->t_s / t->t_end_s);
        float y = st->y1 - h * (float)fmin(1.0, fmax(0.0, v / t->P_end_N));
        /* a segment per 3 px at most, but always the latest point: every
         * primitive has a fixed cost in the rasterizer, far above its pixels */
        if (have && x - px < 3.0f && i + 1 < t->n) continue;
        if (have) bk_draw_line(d, px, py, x, y, st->line_px, col, 0);
        px = x;
        py = y;
        have = 1;
    }
}

static void kappa_draw(const bk_trace *t, bk_draw *d, const bk_trace_style *st, double k_end)
{
    float w = st->x1 - st->x0, h = st->y1 - st->y0, last = -1e9f;
    for (size_t i = 0; i < t->n; i++) {
        const sample *s = &t->s[i];
        if (!isfinite(s->kappaL)) continue;
        float x = st->x0 + w * (float)(s->t_s / t->t_end_s);
        if (x - last < 4.0f && i + 1 < t->n) continue;
        last = x;
        float y = st->y1 - h * (float)fmin(1.0, s->kappaL / k_end);
        bk_draw_disc(d, x, y, 0.9f * st->line_px + 0.3f, 0.0f, st->kappa_col, st->kappa_col);
    }
}

void bk_trace_draw(bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st, double unit_N,
                   const char *unit_name)
{
    if (t->n == 0) return;
    double now = t->s[t->n - 1].t_s;
    t->t_end_s = st->t_max_s > 0.0 ? fmax(st->t_max_s, now) : bk_nice_125(now > 0 ? now : 1e-6, BK_NICE_CEIL);
    t->P_end_N = bk_nice_125(t->P_max_N > 0 ? t->P_max_N / unit_N : 1.0, BK_NICE_CEIL) * unit_N;
    double k_end = bk_nice_125(t->kappa_max > 0 ? t->kappa_max : 1.0, BK_NICE_CEIL);
    /* Every line first, then every disc: each change of primitive kind is
     * one more batch for the rasterizer, which costs more than the shapes. */
    float lw = 1.0f;
    bk_draw_line(d, st->x0, st->y1, st->x1, st->y1, lw, st->ink, 1); /* time axis */
    bk_draw_line(d, st->x0, st->y0, st->x0, st->y1, lw, st->ink, 1); /* force axis */
    if (st->kappa) bk_draw_line(d, st->x1, st->y0, st->x1, st->y1, lw, st->kappa_col, 1);
    series_draw(t, d, st, 1, st->fixed);
    series_draw(t, d, st, 0, st->moving);
    float xc = st->x0 + (st->x1 - st->x0) * (float)(now / t->t_end_s);
    bk_draw_line(d, xc, st->y0, xc, st->y1, lw, st->ink, 1); /* cursor */
    if (st->kappa) kappa_draw(t, d, st, k_end);
    char buf[64];
    float asc = (float)bk_font_ascent_px(font), gap = 2.0f;
    snprintf(buf, sizeof buf, "%g %s", t->P_end_N / unit_N, unit_name);
    bk_draw_text(d, st->x0 + gap, st->y0 + asc + gap, BK_ALIGN_LEFT, st->ink, buf);
    snprintf(buf, sizeof buf, "%g s", t->t_end_s);
    bk_draw_text(d, st->x1, st->y1 + asc + gap, BK_ALIGN_RIGHT, st->ink, buf);
    bk_draw_text(d, st->x0, st->y1 + asc + gap, BK_ALIGN_LEFT, st->ink, "0");
    /* the legend sits above the box, so it never covers the curves */
    float above = st->y0 - gap - 0.3f * asc;
    double wm = bk_draw_text(d, st->x0, above, BK_ALIGN_LEFT, st->moving, "moving");
    bk_draw_text(d, st->x0 + (float)wm + 2.0f * asc, above, BK_ALIGN_LEFT, st->fixed, "fixed");
    if (st->kappa) {
        snprintf(buf, sizeof buf, "\xce\xba" "L (0 .. %g)", k_end);
        bk_draw_text(d, st->x1, above, BK_ALIGN_RIGHT, st->kappa_col, buf);
    }
}
