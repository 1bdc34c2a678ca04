/* figures: the paper's Figs. 1, 3, 4 and 5 composed on plot/figure from
 * finished run folders (app/figrun), the theory computed as needed, and
 * Table I beside them (app/table1); see include/app/figures.h. */
#include "app/figures.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/figrun.h"
#include "app/run.h"
#include "base/outfile.h"
#include "base/util.h"
#include "camera/camera.h"
#include "io/png.h"
#include "io/rundir.h"
#include "physics/snapshot.h"
#include "physics/theory.h"
#include "plot/figure.h"
#include "render/frame.h"

#define PATHLEN 1024

/* ---- Fig. 1: theory ------------------------------------------------------ */

#define FIG1_N 900

typedef struct mode_curves {
    double ratio[FIG1_N], kp[FIG1_N], km[FIG1_N], keff[FIG1_N];
} mode_curves;

/* kappa_+-L and kappa_eff L of mode n = 1 of one parity on a grid of P/P_c;
 * NaN where the mode decays (kappa_- imaginary). kappa_eff is broken (NaN)
 * at each change of the inflection count, so its jumps are not bridged. */
static int fig1_curves(bk_theory_workspace *ws, int parity, double rmax, mode_curves *m, bk_err *err)
{
    size_t prev_inflect = 0;
    for (size_t i = 0; i < FIG1_N; i++) {
        double r = rmax * (double)(i + 1) / FIG1_N, p = r * BK_THEORY_P_CRIT;
        bk_theory_mode mode;
        bk_kappa k;
        m->ratio[i] = r;
        m->kp[i] = m->km[i] = m->keff[i] = NAN;
        if (bk_theory_mode_solve(ws, p, parity, 1, &mode, err)) return -1;
        if (mode.gamma < 0) { prev_inflect = 0; continue; }
        m->kp[i] = mode.kappa_plus;
        m->km[i] = sqrt(fmax(mode.kappa_minus2, 0));
        if (bk_theory_mode_kappa(ws, &mode, &k, err)) return -1;
        m->keff[i] = k.n_inflect == prev_inflect || prev_inflect == 0 ? k.kappaL : NAN;
        prev_inflect = k.n_inflect;
    }
    return 0;
}

/* The inset: the symmetric mode at P = ratio P_c with its inflection points. */
static int fig1_inset(bk_fig_axes *in, bk_theory_workspace *ws, double ratio, bk_err *err)
{
    bk_theory_mode mode;
    if (bk_theory_mode_solve(ws, ratio * BK_THEORY_P_CRIT, +1, 1, &mode, err)) return -1;
    double s[201], y[201], pos[64], py[64];
    for (int i = 0; i <= 200; i++) {
        s[i] = i / 200.0;
        y[i] = bk_theory_mode_eval(&mode, s[i], 0);
    }
    size_t n = bk_theory_mode_inflections(ws, &mode, pos, 64);
    if (n > 64) n = 64;
    for (size_t i = 0; i < n; i++) py[i] = bk_theory_mode_eval(&mode, pos[i], 0);
    double amax = 0;
    for (int i = 0; i <= 200; i++) amax = fmax(amax, fabs(y[i]));
    bk_fig_axis_range(in, BK_FIG_X, -0.04, 1.04);
    bk_fig_axis_range(in, BK_FIG_Y, -1.25 * amax, 1.25 * amax);
    bk_fig_line(in, BK_FIG_Y, s, y, 201, (bk_fig_style){BK_FIG_BLACK, 0.8, 0, 0}, NULL);
    bk_fig_dots(in, BK_FIG_Y, pos, py, n, (bk_fig_style){BK_FIG_VERMILLION, 0, 0, 1.4}, NULL);
    return 0;
}

static int fig1_build(bk_fig *f, double rmax, bk_err *err)
{
    bk_theory_workspace *ws = bk_theory_workspace_alloc(bk_theory_inflect_cap(rmax * BK_THEORY_P_CRIT, 1));
    mode_curves *sym = malloc(sizeof *sym), *anti = malloc(sizeof *anti);
    int rc = -1;
    if (!ws || !sym || !anti) { bk_err_nomem(err, NULL); goto done; }
    if (fig1_curves(ws, +1, rmax, sym, err) || fig1_curves(ws, -1, rmax, anti, err)) goto done;
    double mean[FIG1_N];
    for (size_t i = 0; i < FIG1_N; i++) mean[i] = sqrt(sym->ratio[i] * BK_THEORY_P_CRIT / 2);
    bk_fig_axes *ax = bk_fig_axes_add(f, 0, 0, bk_fig_width_pt(f), bk_fig_height_pt(f));
    if (!ax) { bk_err_nomem(err, NULL); goto done; }
    bk_fig_axis_set(ax, BK_FIG_X, BK_FIG_LINEAR, 0, rmax, "P/P_{c}");
    bk_fig_axis_set(ax, BK_FIG_Y, BK_FIG_LINEAR, 0, 0, "\xce\xbaL");
    bk_fig_axes_legend(ax, 1);
    bk_fig_line(ax, BK_FIG_Y, sym->ratio, sym->keff, FIG1_N, (bk_fig_style){BK_FIG_BLUE, 2.2, 0, 0},
                "symmetric n = 1: \xce\xba_{eff}L");
    bk_fig_line(ax, BK_FIG_Y, sym->ratio, sym->kp, FIG1_N, (bk_fig_style){BK_FIG_BLUE, 0.7, 0, 0},
                "symmetric n = 1: \xce\xba_{+}L");
    bk_fig_line(ax, BK_FIG_Y, sym->ratio, sym->km, FIG1_N, (bk_fig_style){BK_FIG_BLUE, 0.7, BK_FIG_DASHED, 0},
                "symmetric n = 1: \xce\xba_{\xe2\x88\x92}L");
    bk_fig_line(ax, BK_FIG_Y, anti->ratio, anti->keff, FIG1_N, (bk_fig_style){BK_FIG_ORANGE, 2.2, 0, 0},
                "antisymmetric n = 1: the same");
    bk_fig_line(ax, BK_FIG_Y, anti->ratio, anti->kp, FIG1_N, (bk_fig_style){BK_FIG_ORANGE, 0.7, 0, 0}, NULL);
    bk_fig_line(ax, BK_FIG_Y, anti->ratio, anti->km, FIG1_N, (bk_fig_style){BK_FIG_ORANGE, 0.7, BK_FIG_DASHED, 0}, NULL);
    bk_fig_line(ax, BK_FIG_Y, sym->ratio, mean, FIG1_N, (bk_fig_style){BK_FIG_BLACK, 0.9, BK_FIG_DASHED, 0},
                "mean \xe2\x88\x9a(p/2), p = PL^{2}/EI");
    bk_fig_axes *in = bk_fig_inset_add(ax, 0.34, 0.22);
    rc = in ? fig1_inset(in, ws, fmin(10, rmax), err) : bk_err_nomem(err, NULL);
done:
    bk_theory_workspace_free(ws);
    free(sym);
    free(anti);
    return rc;
}

/* ---- Fig. 4: forces and kappa against log time --------------------------- */

static int fig4_panel(bk_fig_axes *ax, const bk_figrun *r, char label, int nruns)
{
    const bk_csv_table *F = &r->forces, *K = &r->kappa;
    double fmax_N = 0;
    for (size_t i = 0; i < F->n; i++) fmax_N = fmax(fmax_N, fmax(F->col[1][i], F->col[2][i]));
    const char *unit;
    double scale = 1.0 / bk_force_unit(fmax_N, &unit);
    double *pm = malloc(F->n * sizeof *pm), *pf = malloc(F->n * sizeof *pf);
    double *kt = malloc(K->n * sizeof *kt), *kv = malloc(K->n * sizeof *kv);
    if (!pm || !pf || !kt || !kv) { free(pm); free(pf); free(kt); free(kv); return -1; }
    for (size_t i = 0; i < F->n; i++) { pm[i] = F->col[2][i] * scale; pf[i] = F->col[1][i] * scale; }
    /* Dots closer than ~1/300 of the time axis would merge into a line. */
    size_t nk = 0;
    double last = -INFINITY, tmin = INFINITY, tmax = 0;
    for (size_t i = 0; i < K->n; i++)
        if (K->col[0][i] > 0) { tmin = fmin(tmin, K->col[0][i]); tmax = fmax(tmax, K->col[0][i]); }
    double gap = log10(tmax / tmin) / 300;
    for (size_t i = 0; i < K->n; i++) {
        double t = K->col[0][i];
        if (!(t > 0) || !isfinite(K->col[1][i]) || log10(t) - last < gap) continue;
        last = log10(t);
        kt[nk] = t;
        kv[nk++] = K->col[1][i];
    }
    char axis_label[64], panel[160], run[128];
    snprintf(axis_label, sizeof axis_label, "P (%s)", unit);
    bk_figrun_label(r, run, sizeof run);
    if (nruns > 1) snprintf(panel, sizeof panel, "%c)  %s", label, run);
    else snprintf(panel, sizeof panel, "%s", run);
    bk_fig_axes_panel_label(ax, panel);
    bk_fig_axis_set(ax, BK_FIG_X, BK_FIG_LOG, 0, 0, "t (s)");
    bk_fig_axis_set(ax, BK_FIG_Y, BK_FIG_LINEAR, 0, 0, axis_label);
    bk_fig_axis_set(ax, BK_FIG_Y2, BK_FIG_LINEAR, 0, 0, "\xce\xba_{eff}L");
    bk_fig_axes_legend(ax, 1);
    int rc = bk_fig_line(ax, BK_FIG_Y, F->col[0], pm, F->n, (bk_fig_style){BK_FIG_VERMILLION, 0, 0, 0}, "moving clamp");
    rc |= bk_fig_line(ax, BK_FIG_Y, F->col[0], pf, F->n, (bk_fig_style){BK_FIG_BLUE, 0, BK_FIG_DASHED, 0}, "fixed clamp");
    rc |= bk_fig_dots(ax, BK_FIG_Y2, kt, kv, nk, (bk_fig_style){BK_FIG_BLACK, 0, 0, 0.75}, "\xce\xba_{eff}L");
    free(pm); free(pf); free(kt); free(kv);
    return rc;
}

/* ---- Fig. 5: kappa against the mean force after its maximum ----------- */

/* Points (mean force [unit], kappa L) after the maximum mean force. */
static size_t fig5_points(const bk_figrun *r, double scale, double *x, double *y)
{
    const bk_csv_table *F = &r->forces, *K = &r->kappa;
    size_t imax = 0, n = 0;
    for (size_t i = 0; i < F->n; i++)
        if (F->col[1][i] + F->col[2][i] > F->col[1][imax] + F->col[2][imax]) imax = i;
    double tmax = F->col[0][imax];
    for (size_t i = 0; i < K->n && i < F->n; i++) {
        if (K->col[0][i] <= tmax || !isfinite(K->col[1][i])) continue;
        if (!bk_time_same(F->col[0][i], K->col[0][i])) continue;
        double P = 0.5 * (F->col[1][i] + F->col[2][i]);
        if (!(P > 0)) continue;
        x[n] = P * scale;
        y[n++] = K->col[1][i];
    }
    return n;
}

static int fig5_theory(bk_fig_axes *ax, const bk_figrun *r, double scale, double xlo, double xhi, bk_err *err)
{
    enum { NT = 240 };
    double x[NT], y[NT];
    double pmax = bk_theory_p_from_load(xhi / scale, r->EI_Nm2, r->L_m);
    bk_theory_workspace *ws = bk_theory_workspace_alloc(bk_theory_inflect_cap(pmax, 1));
    if (!ws) return bk_err_nomem(err, NULL);
    for (int i = 0; i < NT; i++) {
        x[i] = xlo * pow(xhi / xlo, i / (NT - 1.0));
        bk_theory_mode m;
        double p = bk_theory_p_from_load(x[i] / scale, r->EI_Nm2, r->L_m);
        if (bk_theory_mode_solve(ws, p, +1, 1, &m, err)) { bk_theory_workspace_free(ws); return -1; }
        y[i] = m.kappa_plus;
    }
    bk_theory_workspace_free(ws);
    return bk_fig_line(ax, BK_FIG_Y, x, y, NT, (bk_fig_style){BK_FIG_BLUE, 1.2, 0, 0},
                       "theory \xce\xba_{+}L, symmetric n = 1") ? bk_err_nomem(err, NULL) : 0;
}

/* An ensemble's spread at each snapshot time: kappa L from 25 to 75 %
 * (thick) and 5 to 95 % (thin), and the mean force from 5 to 95 %, crossing
 * at the medians. */
static int fig5_ensemble(bk_fig_axes *ax, const bk_figrun *r, double scale, unsigned rgb)
{
    size_t nt = r->shapes_at.n;
    double *tx = malloc((9 * nt + 1) * sizeof *tx), *ty = malloc((9 * nt + 1) * sizeof *ty);
    double *bx = malloc((3 * nt + 1) * sizeof *bx), *by = malloc((3 * nt + 1) * sizeof *by);
    double *mx = malloc((nt + 1) * sizeof *mx), *my = malloc((nt + 1) * sizeof *my);
    int rc = tx && ty && bx && by && mx && my ? 0 : -1;
    size_t n = 0, nb = 0, nm = 0, members = 0;
    for (size_t j = 0; j < nt && rc == 0; j++) {
        bk_ens_stats st;
        if (bk_ens_stats_at(r, r->shapes_at.v[j], &st)) { rc = -1; break; }
        if (st.n < 2) continue;
        members = st.n > members ? st.n : members;
        double xm = st.force_N[2] * scale, ym = st.kappaL[2];
        double seg[3][4] = {{xm, st.kappaL[0], xm, st.kappaL[4]},
                            {st.force_N[0] * scale, ym, st.force_N[4] * scale, ym}};
        for (int q = 0; q < 2; q++) {
            tx[n] = seg[q][0]; ty[n++] = seg[q][1];
            tx[n] = seg[q][2]; ty[n++] = seg[q][3];
            tx[n] = NAN; ty[n++] = NAN;
        }
        mx[nm] = xm; my[nm++] = ym;
        bx[nb] = xm; by[nb++] = st.kappaL[1];
        bx[nb] = xm; by[nb++] = st.kappaL[3];
        bx[nb] = NAN; by[nb++] = NAN;
    }
    char label[96];
    snprintf(label, sizeof label, "%zu members: median, 25\xe2\x80\x93" "75, 5\xe2\x80\x93" "95 %%", members);
    /* White halos part the marks from the dots of the same colour beneath. */
    if (rc == 0 && nb) {
        rc = bk_fig_line(ax, BK_FIG_Y, tx, ty, n, (bk_fig_style){0xffffff, 2.4, 0, 0}, NULL);
        rc |= bk_fig_line(ax, BK_FIG_Y, bx, by, nb, (bk_fig_style){0xffffff, 4.4, 0, 0}, NULL);
        rc |= bk_fig_dots(ax, BK_FIG_Y, mx, my, nm, (bk_fig_style){0xffffff, 0, 0, 2.9}, NULL);
        rc |= bk_fig_line(ax, BK_FIG_Y, tx, ty, n, (bk_fig_style){rgb, 0.9, 0, 0}, NULL);
        rc |= bk_fig_line(ax, BK_FIG_Y, bx, by, nb, (bk_fig_style){rgb, 2.6, 0, 0}, label);
        rc |= bk_fig_dots(ax, BK_FIG_Y, mx, my, nm, (bk_fig_style){rgb, 0, 0, 2.0}, NULL);
    }
    free(tx); free(ty); free(bx); free(by); free(mx); free(my);
    return rc;
}

static int fig5_build(bk_fig *f, bk_figrun *runs, size_t nruns, bk_err *err)
{
    double fmax_N = 0;
    for (size_t k = 0; k < nruns; k++)
        for (size_t i = 0; i < runs[k].forces.n; i++) fmax_N = fmax(fmax_N, runs[k].forces.col[2][i]);
    const char *unit;
    double scale = 1.0 / bk_force_unit(fmax_N, &unit), xlo = INFINITY, xhi = 0;
    bk_fig_axes *ax = bk_fig_axes_add(f, 0, 0, bk_fig_width_pt(f), bk_fig_height_pt(f));
    if (!ax) return bk_err_nomem(err, NULL);
    char xl[64];
    snprintf(xl, sizeof xl, "mean clamp force (%s)", unit);
    bk_fig_axis_set(ax, BK_FIG_X, BK_FIG_LOG, 0, 0, xl);
    bk_fig_axis_set(ax, BK_FIG_Y, BK_FIG_LINEAR, 0, 0, "\xce\xba_{eff}L");
    bk_fig_axes_legend(ax, 1);
    for (size_t k = 0; k < nruns; k++) {
        size_t n = runs[k].kappa.n;
        double *x = malloc((n ? n : 1) * sizeof *x), *y = malloc((n ? n : 1) * sizeof *y);
        if (!x || !y) { free(x); free(y); return bk_err_nomem(err, NULL); }
        size_t m = fig5_points(&runs[k], scale, x, y);
        for (size_t i = 0; i < m; i++) { xlo = fmin(xlo, x[i]); xhi = fmax(xhi, x[i]); }
        char label[128];
        bk_figrun_label(&runs[k], label, sizeof label);
        if (runs[k].is_ensemble) strncat(label, ", member 1", sizeof label - strlen(label) - 1);
        int rc = bk_fig_dots(ax, BK_FIG_Y, x, y, m, (bk_fig_style){bk_fig_palette[k % 8], 0, 0, 0.9}, label);
        free(x);
        free(y);
        if (rc == 0 && runs[k].is_ensemble) rc = fig5_ensemble(ax, &runs[k], scale, bk_fig_palette[k % 8]);
        if (rc) return bk_err_nomem(err, NULL);
    }
    if (!(xhi > xlo)) return bk_err_input(err, "%s: no kappa values after the force maximum", runs[0].dir);
    return fig5_theory(ax, &runs[0], scale, xlo, xhi, err);
}

/* ---- Fig. 3: snapshot panels ------------------------------------------- */

typedef struct shape {
    bk_csv_table t;   /* s_m, x_m, y_m, tension_N */
    double t_s;
} shape;

/* The shapes/ file whose time is nearest to t. */
static int shape_read(const bk_figrun *r, double t_s, shape *sh, bk_err *err)
{
    static const char *const cols[] = {BK_COL_S_M, BK_COL_X_M, BK_COL_Y_M, BK_COL_TENSION_N};
    char path[PATHLEN + 600];
    if (bk_rundir_shape_find(r->dir, t_s, path, sizeof path, &sh->t_s, err)) return -1;
    if (bk_figrun_csv_read(path, cols, 4, 0x8, &sh->t, err)) return -1;
    if (sh->t.n < 3) { bk_csv_table_free(&sh->t); return bk_err_input(err, "%s: fewer than 3 beads", path); }
    return 0;
}

/* The tracked shape of the tracked frame nearest to t, in metres (x, y). */
static size_t tracked_shape(const bk_figrun *r, double t_s, double **x, double **y)
{
    static const char *const cols[] = {"x_cm", "y_cm"};
    if (!r->has_track) return 0;
    size_t i = bk_csv_nearest(&r->tracked, 0, t_s);
    char path[PATHLEN + 64];
    snprintf(path, sizeof path, "%s/tracked/frame_%05ld.csv", r->track_dir, lround(r->tracked.col[3][i]));
    bk_csv_table t;
    if (bk_figrun_csv_read(path, cols, 2, 0x3, &t, NULL)) return 0;
    *x = t.col[0];
    *y = t.col[1];
    for (size_t k = 0; k < t.n; k++) { (*x)[k] /= 100; (*y)[k] /= 100; }
    t.col[0] = t.col[1] = NULL;
    size_t n = t.n;
    bk_csv_table_free(&t);
    return n;
}

/* The shape as a snapshot (positions, tensions, the piston travel from
 * forces.csv, which places it in the frame); NULL on no memory. */
static bk_snapshot *shape_snapshot(const bk_figrun *r, const shape *sh)
{
    bk_snapshot *s = bk_snapshot_alloc(sh->t.n);
    if (!s) return NULL;
    s->t_s = sh->t_s;
    s->disp_m = r->forces.col[3][bk_csv_nearest(&r->forces, 0, sh->t_s)];
    for (size_t i = 0; i < sh->t.n; i++) {
        s->r_m[2 * i] = sh->t.col[1][i];
        s->r_m[2 * i + 1] = sh->t.col[2][i];
        if (i + 1 < sh->t.n) s->tension_N[i] = sh->t.col[3][i];
    }
    return s;
}

/* Shapes 1 cm below and the 3 cm / 1 cm scale bars, in the panel's pixel
 * coordinates (x right, y down). */
static void fig3_overlay(bk_fig_axes *ax, bk_render *rd, const bk_snapshot *s, const double *tx,
                         const double *ty, size_t nt, int w, int h)
{
    size_t n = s->n_beads;
    double *c = malloc((n + nt + 1) * sizeof *c), *rr = malloc((n + nt + 1) * sizeof *rr);
    if (!c || !rr) { free(c); free(rr); return; }
    /* Simulation and camera in yellow and blue: far apart in lightness (so
     * apart in grey print and to every common colour-vision deficiency),
     * each edged to stand out on a light or a dark grey frame. The
     * simulation is a wide band and the tracked shape a thin line on top,
     * so where they agree the yellow shows on both sides of the blue. */
    for (size_t i = 0; i < n; i++) bk_render_to_px(rd, s, s->r_m[2 * i], s->r_m[2 * i + 1] - 0.01, &c[i], &rr[i]);
    bk_fig_line(ax, BK_FIG_Y, c, rr, n, (bk_fig_style){0x333333, 3.4, 0, 0}, NULL);
    bk_fig_line(ax, BK_FIG_Y, c, rr, n, (bk_fig_style){BK_FIG_YELLOW, 2.6, 0, 0}, NULL);
    if (nt) {
        for (size_t i = 0; i < nt; i++) bk_render_to_px(rd, s, tx[i], ty[i] - 0.01, &c[i], &rr[i]);
        bk_fig_line(ax, BK_FIG_Y, c, rr, nt, (bk_fig_style){0xffffff, 1.5, 0, 0}, NULL);
        bk_fig_line(ax, BK_FIG_Y, c, rr, nt, (bk_fig_style){BK_FIG_BLUE, 0.8, 0, 0}, NULL);
    }
    free(c);
    free(rr);
    double c0, c1, r0;
    bk_render_to_px(rd, s, 0, 0, &c0, &r0);
    bk_render_to_px(rd, s, 0.01, 0, &c1, &r0);
    /* bottom left: the rendered frame's colour bar holds the bottom right */
    double cm = c1 - c0, x0 = 0.13 * w, y0 = h - 0.12 * h;
    double bx[3] = {x0 + 3 * cm, x0, x0}, by[3] = {y0, y0, y0 - cm};
    bk_fig_line(ax, BK_FIG_Y, bx, by, 3, (bk_fig_style){BK_FIG_BLACK, 1.2, 0, 0}, NULL);
    bk_fig_text(ax, x0 + 1.5 * cm, y0 + 0.02 * h, "n", 0, BK_FIG_BLACK, "3 cm");
    bk_fig_text(ax, x0 - 0.012 * w, y0 - 0.5 * cm, "e", 0, BK_FIG_BLACK, "1 cm");
}

/* The camera frame nearest to t from RUN/camera/ (PNGs with times.csv or
 * camera.fps; calibration from RUN/camera/calib.ini or run.txt's [camera]),
 * as RGB8. Returns 1 when there is one, 0 when there is no camera folder. */
static int camera_frame(const bk_figrun *r, double t_s, bk_camera_calib *calib, bk_image *img, bk_err *err)
{
    char dir[PATHLEN + 16], ini[PATHLEN + 32];
    snprintf(dir, sizeof dir, "%s/camera", r->dir);
    DIR *d = opendir(dir);
    if (!d) return 0;
    closedir(d);
    if (bk_camera_calib_defaults(calib, err)) return -1;
    snprintf(ini, sizeof ini, "%s/calib.ini", dir);
    FILE *f = fopen(ini, "r");
    if (f) fclose(f);
    else snprintf(ini, sizeof ini, "%s/run.txt", r->dir);
    if (bk_camera_calib_load(ini, calib, err)) return -1;
    bk_camera_seq seq;
    if (bk_camera_seq_open(dir, calib, &seq, err)) return -1;
    size_t best = 0;
    for (size_t i = 1; i < seq.n; i++)
        if (fabs(seq.t_s[i] - t_s) < fabs(seq.t_s[best] - t_s)) best = i;
    int rc = seq.n ? bk_png_read(seq.paths[best], 1, img, err) : bk_err_set(err, "%s: no frames", dir);
    bk_camera_seq_free(&seq);
    if (rc) return -1;
    if (!img->rgb) {
        img->rgb = malloc((size_t)img->width * (size_t)img->height * 3);
        if (!img->rgb) return bk_err_nomem(err, NULL);
        for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; i++)
            img->rgb[3 * i] = img->rgb[3 * i + 1] = img->rgb[3 * i + 2] = (uint8_t)lround(255 * img->lum[i]);
    }
    return 1;
}

/* The panel's picture: the camera frame where one exists (the simulated
 * filament is then only the yellow line), else the rendered frame with
 * its tension colour bar. The
 * overlays use the renderer's placement scaled to the picture's size. */
static int fig3_picture(bk_render *rd, const bk_figrun *r, const bk_snapshot *s, bk_image *img,
                        bk_err *err)
{
    bk_camera_calib calib;
    int cam = camera_frame(r, s->t_s, &calib, img, err);
    if (cam) return cam < 0 ? -1 : 0;
    memset(img, 0, sizeof *img);
    img->width = bk_render_width(rd);
    img->height = bk_render_height(rd);
    img->rgb = malloc((size_t)img->width * (size_t)img->height * 3);
    if (!img->rgb) return bk_err_nomem(err, NULL);
    /* the run's own colour scale (run.txt), so the panel's colours are the
     * movie's; a record without it falls back to this shape's largest |T| */
    double fmax_N = 0;
    bk_err e2;
    if (bk_run_record_tension_max(r->dir, &fmax_N, &e2) < 0) fmax_N = 0;
    if (bk_render_frame(rd, s, fmax_N, err)) return -1;
    return bk_render_read_rgb(rd, img->rgb, err);
}

static int fig3_panel(bk_fig *f, bk_render *rd, const bk_figrun *r, double t_s, double box[4],
                      char label, bk_err *err)
{
    shape sh = {0};
    if (shape_read(r, t_s, &sh, err)) return -1;
    bk_image img = {0};
    bk_snapshot *s = shape_snapshot(r, &sh);
    bk_fig_axes *ax = s ? bk_fig_axes_add(f, box[0], box[1], box[2], box[3]) : NULL;
    int rc = ax ? fig3_picture(rd, r, s, &img, err) : bk_err_nomem(err, NULL);
    if (rc == 0) {
        int w = bk_render_width(rd), h = bk_render_height(rd);
        bk_fig_axes_bare(ax, 1);
        bk_fig_image(ax, img.rgb, img.width, img.height, (size_t)img.width * 3);
        /* Pixel centres sit at integer coordinates: the image spans -0.5 .. n-0.5. */
        bk_fig_axis_range(ax, BK_FIG_X, -0.5, w - 0.5);
        bk_fig_axis_range(ax, BK_FIG_Y, h - 0.5, -0.5);
        char text[160], run[64];
        bk_figrun_label(r, run, sizeof run);
        snprintf(text, sizeof text, "%c)  %s, t = %.4g s", label, run, sh.t_s);
        bk_fig_axes_panel_label(ax, text);
        double *tx = NULL, *ty = NULL;
        size_t nt = tracked_shape(r, sh.t_s, &tx, &ty);
        fig3_overlay(ax, rd, s, tx, ty, nt, w, h);
        free(tx);
        free(ty);
    }
    bk_snapshot_free(s);
    bk_image_free(&img);
    bk_csv_table_free(&sh.t);
    return rc;
}

static int fig3_build(const bk_figures_job *a, bk_figrun *runs, size_t nruns, char *path, bk_err *err)
{
    size_t npanel = 0;
    for (size_t k = 0; k < nruns; k++) npanel += runs[k].shapes_at.n;
    if (!npanel) return bk_err_input(err, "fig3: no run has output.shapes_at times");
    bk_render_opts ro;
    if (bk_render_opts_defaults(&ro, err)) return -1;
    ro.zoom = 2;
    /* the rendered frame (no camera frame) is coloured by tension: its
     * colour bar says so, with numbers and unit */
    ro.overlay = ro.labels = ro.scalebars = 0;
    bk_render *rd = bk_render_alloc(&ro, NULL, err);
    if (!rd) return bk_err_prefix(err, "fig3: renderer");
    int cols = a->o.width_m > 0.12 ? 2 : 1;
    size_t rows = (npanel + (size_t)cols - 1) / (size_t)cols;
    double gap = 3, wpt = a->o.width_m * BK_FIG_PT_PER_M;
    double pw = (wpt - (cols - 1) * gap) / cols, ph = pw * bk_render_height(rd) / bk_render_width(rd);
    double hpt = (double)rows * ph + (double)(rows - 1) * gap;
    bk_fig *f = bk_fig_alloc(path, &a->o, hpt / BK_FIG_PT_PER_M, err);
    int rc = f ? 0 : -1;
    size_t p = 0;
    for (size_t k = 0; k < nruns && rc == 0; k++)
        for (size_t j = 0; j < runs[k].shapes_at.n && rc == 0; j++, p++) {
            double box[4] = {(double)(p % (size_t)cols) * (pw + gap), (double)(p / (size_t)cols) * (ph + gap), pw, ph};
            rc = fig3_panel(f, rd, &runs[k], runs[k].shapes_at.v[j], box, (char)('a' + p % 26), err);
        }
    if (rc == 0) rc = bk_fig_finish(f, err);
    bk_fig_free(f);
    bk_render_free(rd);
    return rc;
}

static int fig_path(const bk_figures_job *a, const char *name, char *path, size_t len, bk_err *err)
{
    if (snprintf(path, len, "%s/%s.%s", a->out, name, bk_fig_format_ext(a->o.format)) >= (int)len)
        return bk_err_set(err, "%s: path too long", a->out);
    return 0;
}

/* Fig. 1 or 5: one panel filling the figure. */
static int single_panel(const bk_figures_job *a, const char *name, double aspect, bk_figrun *runs,
                        size_t nruns, bk_err *err)
{
    char path[PATHLEN + 32];
    if (fig_path(a, name, path, sizeof path, err)) return -1;
    double h = fmin(a->o.width_m * aspect, 0.09);
    bk_fig *f = bk_fig_alloc(path, &a->o, h, err);
    if (!f) return -1;
    int rc = name[3] == '1' ? fig1_build(f, a->fig1_max, err) : fig5_build(f, runs, nruns, err);
    if (rc == 0) rc = bk_fig_finish(f, err);
    bk_fig_free(f);
    if (rc == 0) printf("%s\n", path);
    return rc;
}

static int fig4_write(const bk_figures_job *a, bk_figrun *runs, size_t nruns, bk_err *err)
{
    char path[PATHLEN + 32];
    if (fig_path(a, "fig4", path, sizeof path, err)) return -1;
    /* One column: panels stacked; two columns: side by side in pairs. */
    size_t cols = a->o.width_m > 0.12 && nruns > 1 ? 2 : 1, rows = (nruns + cols - 1) / cols;
    double wpt = a->o.width_m * BK_FIG_PT_PER_M / (double)cols, ph = fmin(wpt * 0.7, 0.08 * BK_FIG_PT_PER_M);
    bk_fig *f = bk_fig_alloc(path, &a->o, ph * (double)rows / BK_FIG_PT_PER_M, err);
    if (!f) return -1;
    int rc = 0;
    for (size_t k = 0; k < nruns && rc == 0; k++) {
        bk_fig_axes *ax = bk_fig_axes_add(f, wpt * (double)(k % cols), ph * (double)(k / cols), wpt, ph);
        rc = ax ? fig4_panel(ax, &runs[k], (char)('a' + k), (int)nruns) : -1;
        if (rc) bk_err_nomem(err, NULL);
    }
    if (rc == 0) rc = bk_fig_finish(f, err);
    bk_fig_free(f);
    if (rc == 0) printf("%s\n", path);
    return rc;
}

static int write_figures(const bk_figures_job *a, bk_figrun *runs, bk_err *err)
{
    char path[PATHLEN + 32];
    int rc;
    if (a->want[1] && (rc = single_panel(a, "fig1", 0.78, runs, a->n_runs, err))) return rc;
    if (a->want[4] && a->n_runs && (rc = fig4_write(a, runs, a->n_runs, err))) return rc;
    if (a->want[5] && a->n_runs && (rc = single_panel(a, "fig5", 0.75, runs, a->n_runs, err))) return rc;
    if (a->want[3] && a->n_runs) {
        if (fig_path(a, "fig3", path, sizeof path, err)) return -1;
        if ((rc = fig3_build(a, runs, a->n_runs, path, err))) return rc;
        printf("%s\n", path);
    }
    if (!a->n_runs) return 0;
    if (bk_table1_write(a->out, runs, a->n_runs, err)) return -1;
    printf("%s/table1.csv\n%s/table1.md\n", a->out, a->out);
    return 0;
}

/* A first figure that fails leaves no folder the command made. */
static int write_all(const bk_figures_job *a, bk_figrun *runs, bk_err *err)
{
    size_t made;
    if (bk_mkdir_p_made(a->out, &made, err)) return -1;
    int rc = write_figures(a, runs, err);
    if (rc) bk_mkdir_undo(a->out, made);
    return rc;
}


int bk_figures_make(const bk_figures_job *job, bk_err *err)
{
    bk_figrun *runs = calloc(BK_FIGURES_MAX_RUNS, sizeof *runs);
    if (!runs) return bk_err_nomem(err, "the run folders");
    int rc = 0;
    for (size_t k = 0; k < job->n_runs && rc == 0; k++) rc = bk_figrun_read(&runs[k], job->runs[k], err);
    if (rc == 0) rc = write_all(job, runs, err);
    for (size_t k = 0; k < job->n_runs; k++) bk_figrun_free(&runs[k]);
    free(runs);
    bk_fig_release_caches();
    return rc;
}
