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

static float x_of(const bk_trace_style *st, const axes *a, const sample *s)
{
    return st->x0 + (st->x1 - st->x0) * (float)(s->t_s / a->t_end_s);
}

static void point_of(const bk_trace_style *st, const axes *a, const sample *s, int which, float *x, float *y)
{
    float h = st->y1 - st->y0;
    *x = x_of(st, a, s);
    *y = st->y1 - h * (float)fmin(1.0, fmax(0.0, load_of(s, which) / a->P_end_N));
}

/* How far left of its leftmost point a primitive's pixels can reach: its
 * quad (draw.c) reaches its half width (or radius) + 0.75 px beyond the
 * points, a segment's corners that times sqrt 2, and 1 px more is kept
 * for rounding. */
static float seg_reach(float line_px) { return (0.5f * line_px + 0.75f) * 1.5f + 1.0f; }
static float disc_reach(float r_px) { return r_px + 1.75f; }
static float kappa_r(const bk_trace_style *st) { return 0.9f * st->line_px + 0.3f; }
static float marker_r(const bk_trace_style *st) { return st->line_px; }

/* Bins of 3 px: each gives its smallest and largest load, in time order
 * (every primitive has a fixed cost in the rasterizer, far above its
 * pixels), and the latest point is always drawn. The bins start at the
 * first sample and depend only on the times, so a bin that a later sample
 * has closed never changes: bins_open gives the first sample of the last
 * (open) bin of the first n samples, the samples before it are settled. */
static size_t bins_open(const bk_trace *t, const axes *a, const bk_trace_style *st, size_t n,
                        const bk_trace_resume *from)
{
    size_t b0 = from && from->bin < n ? from->bin : 0;
    float bx = 0;
    for (size_t i = b0; i < n; i++) {
        float xi = x_of(st, a, &t->s[i]);
        if (i == b0) { bx = xi; continue; }
        if (xi - bx < 3.0f) continue;
        b0 = i;
        bx = xi;
    }
    return b0;
}

/* The polyline through the bins of the first n samples; only its segments
 * that can reach columns x >= x_from. When n is a settled count, the
 * segments drawn are those of every later drawing up to sample n - 1. */
static void series_draw(const bk_trace *t, const axes *a, size_t n, bk_draw *d, const bk_trace_style *st,
                        int which, bk_rgba col, float x_from, const bk_trace_resume *from)
{
    float px = 0, py = 0, x, y, bx = 0, reach = seg_reach(st->line_px);
    int have = 0;
    size_t b0 = from && from->bin < n ? from->bin : 0, lo = 0, hi = 0;
    if (b0 > 0) {   /* a bin starts there: the one before ended at its latest sample */
        point_of(st, a, &t->s[b0 - 1], which, &px, &py);
        have = 1;
    }
    for (size_t i = b0; i <= n; i++) {
        float xi = 0;
        if (i < n) xi = x_of(st, a, &t->s[i]);
        if (i == b0) { bx = xi; continue; }
        if (i < n && xi - bx < 3.0f) continue;
        /* the bin [b0, i) ends at its latest sample, as every segment
         * so far does: left of x_from, that is all that is needed */
        if (x_of(st, a, &t->s[i - 1]) + reach < x_from) {
            point_of(st, a, &t->s[i - 1], which, &px, &py);
            have = 1;
            b0 = i;
            bx = xi;
            continue;
        }
        /* its extremes */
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
            if (have && fmaxf(px, x) + reach >= x_from) bk_draw_line(d, px, py, x, y, st->line_px, col, 0);
            px = x;
            py = y;
            have = 1;
        }
        b0 = i;
        bx = xi;
    }
}

/* A dot every 4 px or more, and one at the latest sample (unless settled:
 * then that one is left to the drawings that have it last). */
static void kappa_draw(const bk_trace *t, const axes *a, size_t n, int settled, bk_draw *d,
                       const bk_trace_style *st, double k_end, float x_from, const bk_trace_resume *from)
{
    float h = st->y1 - st->y0, last = -1e9f, r = kappa_r(st);
    size_t i0 = 0;
    if (from && from->dot > 0 && from->dot < n) {   /* a dot was drawn at dot - 1 */
        i0 = from->dot;
        last = x_of(st, a, &t->s[i0 - 1]);
    }
    for (size_t i = i0; i < n; i++) {
        const sample *s = &t->s[i];
        if (!isfinite(s->kappaL)) continue;
        float x = x_of(st, a, s);
        if (x - last < 4.0f && (settled || i + 1 < n)) continue;
        last = x;
        if (x + disc_reach(r) < x_from) continue;
        float y = st->y1 - h * (float)fmin(1.0, s->kappaL / k_end);
        bk_draw_disc(d, x, y, r, 0.0f, st->kappa_col, st->kappa_col);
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

/* The axes of a drawing at now_s: 0 when there is nothing to draw. */
static int axes_make(const bk_trace *t, const bk_trace_style *st, double now_s, double unit_N, int all,
                     axes *a, double *now, double *k_end)
{
    size_t lo = 0, hi = t->n;   /* the samples at or before now (sealed: in time order) */
    while (!t->sealed && lo < t->n && t->s[lo].t_s <= now_s * (1 + 1e-12)) lo++;
    while (t->sealed && lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (t->s[mid].t_s <= now_s * (1 + 1e-12)) lo = mid + 1;
        else hi = mid;
    }
    a->n = lo;
    /* the fixed parts do not depend on now (bk_trace_fixed), so drawn
     * alone they stand for every frame, also one before the first sample */
    if (all) a->n = t->n;
    if (a->n == 0) return 0;
    double P_max = t->P_max_N, k_max = t->kappa_max;
    *now = now_s;
    if (!t->sealed) { /* the history so far is all there is: the axes grow with it */
        *now = t->s[a->n - 1].t_s;
    }
    double t_last = t->sealed ? t->s[t->n - 1].t_s : *now;
    a->t_end_s = st->t_max_s > 0.0 ? fmax(st->t_max_s, *now)
                 : t->sealed       ? t_last
                                   : bk_nice_125(*now > 0 ? *now : 1e-6, BK_NICE_CEIL);
    if (!(a->t_end_s > 0)) a->t_end_s = 1e-6;
    a->P_end_N = bk_nice_125(P_max > 0 ? P_max / unit_N : 1.0, BK_NICE_CEIL) * unit_N;
    *k_end = bk_nice_125(k_max > 0 ? k_max : 1.0, BK_NICE_CEIL);
    return 1;
}

/* The moving parts: of the drawing at now (n = a->n, settled = 0), or
 * those of its first n samples that every later drawing has the same
 * (settled = 1: no marker, no dot forced at the end); only what can reach
 * columns x >= x_from. The order is the one of every drawing (lines, then
 * the marker, then the kappa dots, then the label above them), so a part
 * drawn alone over the same pixels gives them as the whole drawing does. */
static void moving_draw(const bk_trace *t, const axes *a, size_t n, int settled, double now, double k_end,
                        bk_draw *d, const bk_font *font, const bk_trace_style *st, double unit_N,
                        const char *unit_name, float x_from, const bk_trace_resume *from)
{
    float lw = 1.0f;
    series_draw(t, a, n, d, st, 1, st->fixed, x_from, from);
    series_draw(t, a, n, d, st, 0, st->moving, x_from, from);
    if (!settled) {
        /* The marker of now: a tick below the time axis and a dot at each
         * curve's latest point. (A cursor the box's height made every row
         * of the inset change in every frame.) */
        float xc = st->x0 + (st->x1 - st->x0) * (float)(now / a->t_end_s), tick = 1.5f * st->line_px;
        bk_draw_line(d, xc, st->y1, xc, st->y1 + tick, lw, st->ink, 1);
        for (int which = 1; which >= 0; which--) {
            float x, y;
            point_of(st, a, &t->s[n - 1], which, &x, &y);
            bk_draw_disc(d, x, y, marker_r(st), 0.0f, which ? st->fixed : st->moving,
                         which ? st->fixed : st->moving);
        }
    }
    if (st->kappa) kappa_draw(t, a, n, settled, d, st, k_end, x_from, from);
    /* inside the box, where the curves pass: drawn above them, with them */
    char buf[64];
    float asc = (float)bk_font_ascent_px(font), gap = 2.0f;
    snprintf(buf, sizeof buf, "%g %s", a->P_end_N / unit_N, unit_name);
    float base = st->y0 + asc + gap;
    if (st->x0 + gap + (float)bk_font_text_width(font, buf) + 4.0f < x_from) /* glyphs may pass their advance */
        return;
    /* Drawn in part (x_from finite) over pixels that already have it, it is
     * needed only where the other parts change rows it is in. */
    if (isfinite(x_from)) {
        const uint8_t *rows = bk_draw_rows(d);
        int y0 = (int)floorf(base - asc) - 3, y1 = (int)ceilf(base + (float)bk_font_descent_px(font)) + 3, meet = 0;
        for (int y = y0 < 0 ? 0 : y0; y <= y1 && y < st->target_h_px; y++)
            meet |= rows[y];
        if (!meet)
            return;
    }
    bk_draw_text(d, st->x0 + gap, base, BK_ALIGN_LEFT, st->ink, buf);
}

void bk_trace_draw_parts(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st,
                         double now_s, double unit_N, const char *unit_name, int parts)
{
    axes a;
    double now, k_end;
    if (!axes_make(t, st, now_s, unit_N, parts == BK_TRACE_FIXED, &a, &now, &k_end)) return;
    /* Every line first, then every disc: each change of primitive kind is
     * one more batch for the rasterizer, which costs more than the shapes. */
    float lw = 1.0f;
    int fixed = parts & BK_TRACE_FIXED, moving = parts & BK_TRACE_MOVING;
    if (fixed) {
        bk_draw_line(d, st->x0, st->y1, st->x1, st->y1, lw, st->ink, 1); /* time axis */
        bk_draw_line(d, st->x0, st->y0, st->x0, st->y1, lw, st->ink, 1); /* force axis */
        if (st->kappa) bk_draw_line(d, st->x1, st->y0, st->x1, st->y1, lw, st->kappa_col, 1);
    }
    if (moving) moving_draw(t, &a, a.n, 0, now, k_end, d, font, st, unit_N, unit_name, -INFINITY, NULL);
    if (!fixed)
        return;
    char buf[64];
    float asc = (float)bk_font_ascent_px(font), gap = 2.0f;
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

size_t bk_trace_settled(const bk_trace *t, const bk_trace_style *st, double now_s, const bk_trace_resume *from,
                        float *edge_px)
{
    axes a;
    double now, k_end;
    *edge_px = -INFINITY;
    if (!bk_trace_fixed(t, st) || !axes_make(t, st, now_s, 1.0, 0, &a, &now, &k_end)) return 0;
    size_t b0 = bins_open(t, &a, st, a.n, from);
    if (b0 > 0) {
        float reach = fmaxf(seg_reach(st->line_px), disc_reach(fmaxf(kappa_r(st), marker_r(st))));
        *edge_px = floorf(x_of(st, &a, &t->s[b0 - 1]) - reach);
    }
    return b0;
}

void bk_trace_draw_settled(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st,
                           size_t n_settled, double unit_N, const char *unit_name, float x_from_px,
                           const bk_trace_resume *from)
{
    axes a;
    double now, k_end;
    if (n_settled == 0 || !axes_make(t, st, 0.0, unit_N, 1, &a, &now, &k_end)) return;
    moving_draw(t, &a, n_settled, 1, now, k_end, d, font, st, unit_N, unit_name, x_from_px, from);
}

void bk_trace_draw_moving_from(const bk_trace *t, bk_draw *d, const bk_font *font, const bk_trace_style *st,
                               double now_s, double unit_N, const char *unit_name, float x_from_px,
                               const bk_trace_resume *from)
{
    axes a;
    double now, k_end;
    if (!axes_make(t, st, now_s, unit_N, 0, &a, &now, &k_end)) return;
    moving_draw(t, &a, a.n, 0, now, k_end, d, font, st, unit_N, unit_name, x_from_px, from);
}

bk_trace_resume bk_trace_resume_at(const bk_trace *t, const bk_trace_style *st, float x_px)
{
    bk_trace_resume r = {0, 0};
    axes a;
    double now, k_end;
    if (!bk_trace_fixed(t, st) || !isfinite(x_px) || !axes_make(t, st, 0.0, 1.0, 1, &a, &now, &k_end)) return r;
    float bx = 0, last = -1e9f, rk = disc_reach(kappa_r(st)), rs = seg_reach(st->line_px);
    for (size_t i = 0; i < t->n; i++) {
        float xi = x_of(st, &a, &t->s[i]);
        if (xi + rk + rs + 4.0f >= x_px) break;   /* every later part reaches past x_px - those */
        if (i == 0) bx = xi;
        else if (xi - bx >= 3.0f) {
            bx = xi;
            if (x_of(st, &a, &t->s[i - 1]) + rs < x_px) r.bin = i;
        }
        if (isfinite(t->s[i].kappaL) && xi - last >= 4.0f) {   /* a dot at i, as kappa_draw has it */
            last = xi;
            if (xi + rk < x_px) r.dot = i + 1;
        }
    }
    return r;
}
