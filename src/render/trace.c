/* trace: history and drawing of the live force trace (see
 * include/render/trace.h). The history is decimated at draw time to at
 * most two points per 3 px, the smallest and the largest load of that
 * stretch, so a long run does not make frames slower as it goes and a
 * short peak (the start-up transient of a fast compression) stays drawn. */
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
    int sealed;
};

/* The axes of one drawing. */
typedef struct axes {
    size_t n;                  /* samples drawn: those at or before now */
    double t_end_s, P_end_N;
} axes;

bk_trace *bk_trace_alloc(void) { return calloc(1, sizeof(bk_trace)); }

void bk_trace_free(bk_trace *t)
{
    if (!t) return;
    free(t->s);
    free(t);
}

void bk_trace_seal(bk_trace *t) { t->sealed = 1; }
int bk_trace_sealed(const bk_trace *t) { return t->sealed; }
double bk_trace_peak_N(const bk_trace *t) { return t->P_max_N; }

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

static double load_of(const sample *s, int which) { return which == 0 ? s->P_moving_N : s->P_fixed_N; }

static void point_of(const bk_trace_style *st, const axes *a, const sample *s, int which, float *x, float *y)
{
    float w = st->x1 - st->x0, h = st->y1 - st->y0;
    *x = st->x0 + w * (float)(s->t_s / a->t_end_s);
    *y = st->y1 - h * (float)fmin(1.0, fmax(0.0, load_of(s, which) / a->P_end_N));
}

/* Bins of 3 px: each gives its smallest and largest load, in time order
 * (every primitive has a fixed cost in the rasterizer, far above its
 * pixels), and the latest point is always drawn. */
static void series_draw(const bk_trace *t, const axes *a, bk_draw *d, const bk_trace_style *st, int which,
                        bk_rgba col)
{
    float px = 0, py = 0, x, y, bx = 0;
    int have = 0;
    size_t b0 = 0, lo = 0, hi = 0;
    for (size_t i = 0; i <= a->n; i++) {
        float xi = 0;
        if (i < a->n) point_of(st, a, &t->s[i], which, &xi, &y);
        if (i == 0) { bx = xi; continue; }
        if (i < a->n && xi - bx < 3.0f) continue;
        /* the bin [b0, i): its extremes */
        lo = hi = b0;
        for (size_t k = b0 + 1; k < i; k++) {
            double v = load_of(&t->s[k], which);
            if (v < load_of(&t->s[lo], which)) lo = k;
            if (v > load_of(&t->s[hi], which)) hi = k;
        }
        size_t pick[3] = {lo < hi ? lo : hi, lo < hi ? hi : lo, i - 1};
        for (int k = 0; k < 3; k++) {
            if (k > 0 && pick[k] == pick[k - 1]) continue;
            if (k == 2 && pick[k] == pick[0]) continue;
            point_of(st, a, &t->s[pick[k]], which, &x, &y);
            if (have) bk_draw_line(d, px, py, x, y, st->line_px, col, 0);
            px = x;
            py = y;
            have = 1;
        }
        b0 = i;
        bx = xi;
    }
}

static void kappa_draw(const bk_trace *t, const axes *a, bk_draw *d, const bk_trace_style *st, double k_end)
{
    float w = st->x1 - st->x0, h = st->y1 - st->y0, last = -1e9f;
    for (size_t i = 0; i < a->n; i++) {
        const sample *s = &t->s[i];
        if (!isfinite(s->kappaL)) continue;
        float x = st->x0 + w * (float)(s->t_s / a->t_end_s);
        if (x - last < 4.0f && i + 1 < a->n) continue;
        last = x;
        float y = st->y1 - h * (float)fmin(1.0, s->kappaL / k_end);
        bk_draw_disc(d, x, y, 0.9f * st->line_px + 0.3f, 0.0f, st->kappa_col, st->kappa_col);
    }
}

int bk_trace_fixed(const bk_trace *t, const bk_trace_style *st)
{
    return t->sealed && t->n > 0 && !(st->t_max_s > 0.0);
}

void bk_trace_draw(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st, double now_s,
                   double unit_N, const char *unit_name)
{
    bk_trace_draw_parts(t, d, font, st, now_s, unit_N, unit_name, BK_TRACE_FIXED | BK_TRACE_MOVING);
}

void bk_trace_draw_parts(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st,
                         double now_s, double unit_N, const char *unit_name, int parts)
{
    axes a = {0, 0, 0};
    while (a.n < t->n && t->s[a.n].t_s <= now_s * (1 + 1e-12)) a.n++;
    /* the fixed parts do not depend on now (bk_trace_fixed), so drawn
     * alone they stand for every frame, also one before the first sample */
    if (parts == BK_TRACE_FIXED) a.n = t->n;
    if (a.n == 0) return;
    double now = now_s, P_max = t->P_max_N, k_max = t->kappa_max;
    if (!t->sealed) { /* the history so far is all there is: the axes grow with it */
        now = t->s[a.n - 1].t_s;
    }
    double t_last = t->sealed ? t->s[t->n - 1].t_s : now;
    a.t_end_s = st->t_max_s > 0.0 ? fmax(st->t_max_s, now)
                : t->sealed       ? t_last
                                  : bk_nice_125(now > 0 ? now : 1e-6, BK_NICE_CEIL);
    if (!(a.t_end_s > 0)) a.t_end_s = 1e-6;
    a.P_end_N = bk_nice_125(P_max > 0 ? P_max / unit_N : 1.0, BK_NICE_CEIL) * unit_N;
    double k_end = bk_nice_125(k_max > 0 ? k_max : 1.0, BK_NICE_CEIL);
    /* Every line first, then every disc: each change of primitive kind is
     * one more batch for the rasterizer, which costs more than the shapes. */
    float lw = 1.0f;
    int fixed = parts & BK_TRACE_FIXED, moving = parts & BK_TRACE_MOVING;
    if (fixed) {
        bk_draw_line(d, st->x0, st->y1, st->x1, st->y1, lw, st->ink, 1); /* time axis */
        bk_draw_line(d, st->x0, st->y0, st->x0, st->y1, lw, st->ink, 1); /* force axis */
        if (st->kappa) bk_draw_line(d, st->x1, st->y0, st->x1, st->y1, lw, st->kappa_col, 1);
    }
    char buf[64];
    float asc = (float)bk_font_ascent_px(font), gap = 2.0f;
    if (moving) {
        series_draw(t, &a, d, st, 1, st->fixed);
        series_draw(t, &a, d, st, 0, st->moving);
        float xc = st->x0 + (st->x1 - st->x0) * (float)(now / a.t_end_s);
        bk_draw_line(d, xc, st->y0, xc, st->y1, lw, st->ink, 1); /* cursor */
        if (st->kappa) kappa_draw(t, &a, d, st, k_end);
        /* inside the box, where the curves pass: drawn above them, with them */
        snprintf(buf, sizeof buf, "%g %s", a.P_end_N / unit_N, unit_name);
        bk_draw_text(d, st->x0 + gap, st->y0 + asc + gap, BK_ALIGN_LEFT, st->ink, buf);
    }
    if (!fixed)
        return;
    snprintf(buf, sizeof buf, "%g s", a.t_end_s);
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
