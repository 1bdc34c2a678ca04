/* model: energies, gradient and banded Hessian of the paper's bead model
 * (see include/physics/model.h for the formulas and the storage layout). */
#include "physics/model.h"

#include <stddef.h>

#define BK_OPTION_STRUCT bk_filament
const bk_option bk_filament_option_table[] = {
#include "physics/filament_options.def"
};
const size_t bk_filament_option_count = sizeof bk_filament_option_table / sizeof bk_filament_option_table[0];

void bk_model_init_filament(bk_model *m, const bk_filament *f)
{
    bk_model_init(m, (size_t)f->N, f->L_m, f->width_m, f->thickness_m, f->E_Pa, f->drag_Pa_s);
}

#include <math.h>
#include <string.h>

#define P1 (BK_MODEL_HALF_BW + 1)

void bk_model_init(bk_model *m, size_t n_seg, double length_m, double width_m,
                   double thickness_m, double E_Pa, double drag_Pa_s)
{
    memset(m, 0, sizeof *m);
    m->n_seg = n_seg;
    m->length_m = length_m;
    m->dl_m = length_m / (double)n_seg;
    m->EA_N = E_Pa * width_m * thickness_m;
    /* bending about the axis in the plane of the strip: I = w e^3 / 12 */
    m->EI_Nm2 = E_Pa * width_m * thickness_m * thickness_m * thickness_m / 12.0;
    m->drag_Pa_s = drag_Pa_s;
    m->clamp_terms = 1;
    m->t0[0] = 1.0;
    m->tN[0] = -1.0;
}

double bk_model_bead_drag(const bk_model *m, size_t n)
{
    double full = m->drag_Pa_s * m->dl_m;
    return (n == 0 || n == m->n_seg) ? 0.5 * full : full;
}

double bk_model_turning_angle(const double *r, size_t n)
{
    double ax = r[2 * n] - r[2 * n - 2], ay = r[2 * n + 1] - r[2 * n - 1];
    double bx = r[2 * n + 2] - r[2 * n], by = r[2 * n + 3] - r[2 * n + 1];
    return atan2(ax * by - ay * bx, ax * bx + ay * by);
}

void bk_model_tension(const bk_model *m, const double *r, double *T_N)
{
    for (size_t k = 0; k < m->n_seg; k++) {
        double dx = r[2 * k + 2] - r[2 * k], dy = r[2 * k + 3] - r[2 * k + 1];
        T_N[k] = m->EA_N * (sqrt(dx * dx + dy * dy) / m->dl_m - 1.0);
    }
}

/* Clamp term E = k (d x t)^2 / |d|^2 of the ghost scheme, d = r_1 - r_0. */
static double clamp_energy(double k, const double d[2], const double t[2])
{
    double s = d[0] * t[1] - d[1] * t[0];
    return k * s * s / (d[0] * d[0] + d[1] * d[1]);
}

void bk_model_energy(const bk_model *m, const double *r, double *V_E_J, double *V_B_J)
{
    const size_t N = m->n_seg;
    const double kE = 0.5 * m->EA_N / m->dl_m, kB = m->EI_Nm2 / m->dl_m;
    double ve = 0.0, vb = 0.0;
    for (size_t k = 0; k < N; k++) {
        double dx = r[2 * k + 2] - r[2 * k], dy = r[2 * k + 3] - r[2 * k + 1];
        double e = sqrt(dx * dx + dy * dy) - m->dl_m;
        ve += kE * e * e;
    }
    for (size_t n = 1; n < N; n++) {
        double ax = r[2 * n] - r[2 * n - 2], ay = r[2 * n + 1] - r[2 * n - 1];
        double bx = r[2 * n + 2] - r[2 * n], by = r[2 * n + 3] - r[2 * n + 1];
        vb += kB * (1.0 - (ax * bx + ay * by) / sqrt((ax * ax + ay * ay) * (bx * bx + by * by)));
    }
    if (m->clamp_terms) {
        double d0[2] = {r[2] - r[0], r[3] - r[1]};
        double dN[2] = {r[2 * N - 2] - r[2 * N], r[2 * N - 1] - r[2 * N + 1]};
        vb += clamp_energy(kB, d0, m->t0) + clamp_energy(kB, dN, m->tN);
    }
    if (V_E_J) *V_E_J = ve;
    if (V_B_J) *V_B_J = vb;
}

/* Adds the 2x2 block `blk` (row-major, blk[a*2+b] = d2V/dr_i[a] dr_j[b])
 * coupling beads i < j into the lower band: H(2j+b, 2i+a). */
static void band_add_off(double *band, size_t i, size_t j, const double blk[4])
{
    size_t c0 = 2 * i, off = 2 * (j - i);
    band[c0 * P1 + off] += blk[0];           /* (2j,   2i)   */
    band[c0 * P1 + off + 1] += blk[1];       /* (2j+1, 2i)   */
    band[(c0 + 1) * P1 + off - 1] += blk[2]; /* (2j,   2i+1) */
    band[(c0 + 1) * P1 + off] += blk[3];     /* (2j+1, 2i+1) */
}

/* Adds a symmetric diagonal block of bead i (lower triangle only). */
static void band_add_diag(double *band, size_t i, const double blk[4])
{
    band[2 * i * P1] += blk[0];
    band[2 * i * P1 + 1] += blk[2];
    band[(2 * i + 1) * P1] += blk[3];
}

/* Block (i, j) for any order of i != j. */
static void band_add_pair(double *band, size_t i, size_t j, const double blk[4])
{
    if (i < j) {
        band_add_off(band, i, j, blk);
    } else {
        double t[4] = {blk[0], blk[2], blk[1], blk[3]};
        band_add_off(band, j, i, t);
    }
}

/* Stretching of the segment d = r_{k+1} - r_k: gradient wrt d and 2x2 Hessian. */
static void stretch_terms(const bk_model *m, const double d[2], double gd[2], double K[4])
{
    double len = sqrt(d[0] * d[0] + d[1] * d[1]);
    double e[2] = {d[0] / len, d[1] / len};
    double kE = m->EA_N / m->dl_m, ext = len - m->dl_m;
    gd[0] = kE * ext * e[0];
    gd[1] = kE * ext * e[1];
    double q = ext / len; /* transverse stiffness factor (|d| - dl)/|d| */
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++)
            K[a * 2 + b] = kE * (e[a] * e[b] + q * ((a == b) - e[a] * e[b]));
}

/* Bending term kB (1 - u.w) with u = a/|a|, w = b/|b|:
 * gradients wrt a and b, and the 2x2 blocks Haa, Hab (d2/da db), Hbb. */
static void bend_terms(double kB, const double a[2], const double b[2], double ga[2], double gb[2],
                       double Haa[4], double Hab[4], double Hbb[4])
{
    double la = sqrt(a[0] * a[0] + a[1] * a[1]), lb = sqrt(b[0] * b[0] + b[1] * b[1]);
    double u[2] = {a[0] / la, a[1] / la}, w[2] = {b[0] / lb, b[1] / lb};
    double c = u[0] * w[0] + u[1] * w[1];
    double pa[2] = {w[0] - c * u[0], w[1] - c * u[1]}; /* |a| dc/da */
    double pb[2] = {u[0] - c * w[0], u[1] - c * w[1]}; /* |b| dc/db */
    for (int i = 0; i < 2; i++) {
        ga[i] = -kB * pa[i] / la;
        gb[i] = -kB * pb[i] / lb;
    }
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double d = (i == j);
            double caa = -(u[i] * pa[j] + pa[i] * u[j] + c * (d - u[i] * u[j])) / (la * la);
            double cbb = -(w[i] * pb[j] + pb[i] * w[j] + c * (d - w[i] * w[j])) / (lb * lb);
            double cab = ((d - w[i] * w[j]) - u[i] * pb[j]) / (la * lb);
            Haa[i * 2 + j] = -kB * caa;
            Hbb[i * 2 + j] = -kB * cbb;
            Hab[i * 2 + j] = -kB * cab;
        }
}

/* Clamp term k s^2/q, s = d x t, q = |d|^2: gradient and Hessian wrt d. */
static void clamp_terms(double k, const double d[2], const double t[2], double gd[2], double Hd[4])
{
    double n[2] = {t[1], -t[0]}; /* ds/dd */
    double s = d[0] * t[1] - d[1] * t[0], q = d[0] * d[0] + d[1] * d[1];
    for (int i = 0; i < 2; i++) gd[i] = k * (2.0 * s * n[i] / q - 2.0 * s * s * d[i] / (q * q));
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++)
            Hd[i * 2 + j] = k * (2.0 * n[i] * n[j] / q
                                 - 4.0 * s * (n[i] * d[j] + d[i] * n[j]) / (q * q)
                                 - 2.0 * s * s * (i == j) / (q * q)
                                 + 8.0 * s * s * d[i] * d[j] / (q * q * q));
}

static void neg(const double in[4], double out[4])
{
    for (int i = 0; i < 4; i++) out[i] = -in[i];
}

/* A term that depends on d = r_j - r_i only: gradient +-gd, Hessian [[K,-K],[-K,K]]. */
static void add_pair(double *g, double *band, size_t i, size_t j, const double gd[2], const double K[4])
{
    if (g) {
        g[2 * i] -= gd[0]; g[2 * i + 1] -= gd[1];
        g[2 * j] += gd[0]; g[2 * j + 1] += gd[1];
    }
    if (band) {
        double mK[4];
        neg(K, mK);
        band_add_diag(band, i, K);
        band_add_diag(band, j, K);
        band_add_pair(band, i, j, mK);
    }
}

static void add_bend(double *g, double *band, size_t n, const double *r, double kB)
{
    double a[2] = {r[2 * n] - r[2 * n - 2], r[2 * n + 1] - r[2 * n - 1]};
    double b[2] = {r[2 * n + 2] - r[2 * n], r[2 * n + 3] - r[2 * n + 1]};
    double ga[2], gb[2], Haa[4], Hab[4], Hbb[4];
    bend_terms(kB, a, b, ga, gb, Haa, Hab, Hbb);
    if (g) { /* a = r_n - r_{n-1}, b = r_{n+1} - r_n */
        for (int i = 0; i < 2; i++) {
            g[2 * (n - 1) + i] -= ga[i];
            g[2 * n + i] += ga[i] - gb[i];
            g[2 * (n + 1) + i] += gb[i];
        }
    }
    if (!band) return;
    /* With S_{n-1} = (-I, 0), S_n = (I, -I), S_{n+1} = (0, I) acting on (a, b):
     * block(p,q) = S_p H S_q^T, H = [[Haa, Hab], [Hab^T, Hbb]]. */
    double Hba[4] = {Hab[0], Hab[2], Hab[1], Hab[3]};
    double B_mm[4], B_m0[4], B_mp[4], B_00[4], B_0p[4], B_pp[4];
    for (int k = 0; k < 4; k++) {
        B_mm[k] = Haa[k];
        B_m0[k] = -(Haa[k] - Hab[k]);
        B_mp[k] = -Hab[k];
        B_00[k] = Haa[k] - Hab[k] - Hba[k] + Hbb[k];
        B_0p[k] = Hab[k] - Hbb[k];
        B_pp[k] = Hbb[k];
    }
    band_add_diag(band, n - 1, B_mm);
    band_add_off(band, n - 1, n, B_m0);
    band_add_off(band, n - 1, n + 1, B_mp);
    band_add_diag(band, n, B_00);
    band_add_off(band, n, n + 1, B_0p);
    band_add_diag(band, n + 1, B_pp);
}



/* The two ghost-clamp terms, d = r_1 - r_0 and d = r_{N-1} - r_N. */
static void add_clamps(const bk_model *m, const double *r, double *g, double *band)
{
    const size_t N = m->n_seg;
    const double kB = m->EI_Nm2 / m->dl_m;
    double gd[2], K[4];
    double d0[2] = {r[2] - r[0], r[3] - r[1]};
    clamp_terms(kB, d0, m->t0, gd, K);
    add_pair(g, band, 0, 1, gd, K);
    double dN[2] = {r[2 * N - 2] - r[2 * N], r[2 * N - 1] - r[2 * N + 1]};
    clamp_terms(kB, dN, m->tN, gd, K);
    add_pair(g, band, N, N - 1, gd, K);
}

void bk_model_hessian(const bk_model *m, const double *r, double *g, double *band)
{
    const size_t N = m->n_seg, nc = 2 * (N + 1);
    const double kB = m->EI_Nm2 / m->dl_m;
    if (g) memset(g, 0, nc * sizeof *g);
    if (band) memset(band, 0, nc * P1 * sizeof *band);
    for (size_t k = 0; k < N; k++) {
        double d[2] = {r[2 * k + 2] - r[2 * k], r[2 * k + 3] - r[2 * k + 1]};
        double gd[2], K[4];
        stretch_terms(m, d, gd, K);
        add_pair(g, band, k, k + 1, gd, K);
    }
    for (size_t n = 1; n < N; n++) add_bend(g, band, n, r, kB);
    if (m->clamp_terms) add_clamps(m, r, g, band);
}

/* The gradient alone, without the Hessian blocks: this is the force of
 * every integrator stage, so it is kept lean (one pass over segments,
 * one over bends, unit vectors computed once per segment). */
void bk_model_gradient(const bk_model *m, const double *r, double *g)
{
    const size_t N = m->n_seg;
    const double kE = m->EA_N / m->dl_m, kB = m->EI_Nm2 / m->dl_m, dl = m->dl_m;
    double ux = 0, uy = 0, la = 0; /* unit vector and length of the previous segment */
    memset(g, 0, 2 * (N + 1) * sizeof *g);
    for (size_t k = 0; k < N; k++) {
        double dx = r[2 * k + 2] - r[2 * k], dy = r[2 * k + 3] - r[2 * k + 1];
        double lb = sqrt(dx * dx + dy * dy), inv = 1.0 / lb;
        double wx = dx * inv, wy = dy * inv;
        double f = kE * (lb - dl); /* tension */
        g[2 * k] -= f * wx;
        g[2 * k + 1] -= f * wy;
        g[2 * k + 2] += f * wx;
        g[2 * k + 3] += f * wy;
        if (k > 0) { /* bend at bead k between segments a = k-1 and b = k */
            double c = ux * wx + uy * wy;
            double ga_x = -kB * (wx - c * ux) / la, ga_y = -kB * (wy - c * uy) / la;
            double gb_x = -kB * (ux - c * wx) * inv, gb_y = -kB * (uy - c * wy) * inv;
            g[2 * k - 2] -= ga_x;
            g[2 * k - 1] -= ga_y;
            g[2 * k] += ga_x - gb_x;
            g[2 * k + 1] += ga_y - gb_y;
            g[2 * k + 2] += gb_x;
            g[2 * k + 3] += gb_y;
        }
        ux = wx; uy = wy; la = lb;
    }
    if (m->clamp_terms) add_clamps(m, r, g, NULL);
}
