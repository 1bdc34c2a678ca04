/* colormap: Moreland's cool-warm diverging map computed from its two end
 * colours in Msh space (a polar form of CIELAB), and the tension scales. */
#include "render/colormap.h"

#include <math.h>

static const double PI = 3.14159265358979323846;

/* D65 reference white, as in Moreland's construction. */
static const double WHITE_X = 0.9505, WHITE_Y = 1.0, WHITE_Z = 1.089;

typedef struct msh { double M, s, h; } msh;

static double srgb_to_linear(double c)
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

static double linear_to_srgb(double c)
{
    c = c < 0.0 ? 0.0 : (c > 1.0 ? 1.0 : c);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

static double lab_f(double t)
{
    return t > 0.008856 ? cbrt(t) : 7.787 * t + 16.0 / 116.0;
}

static double lab_finv(double f)
{
    return f > 0.20689 ? f * f * f : (f - 16.0 / 116.0) / 7.787;
}

static msh msh_from_srgb(const double c[3])
{
    double r = srgb_to_linear(c[0]), g = srgb_to_linear(c[1]), b = srgb_to_linear(c[2]);
    double X = 0.4124 * r + 0.3576 * g + 0.1805 * b;
    double Y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
    double Z = 0.0193 * r + 0.1192 * g + 0.9505 * b;
    double fx = lab_f(X / WHITE_X), fy = lab_f(Y / WHITE_Y), fz = lab_f(Z / WHITE_Z);
    double L = 116.0 * fy - 16.0, A = 500.0 * (fx - fy), B = 200.0 * (fy - fz);
    msh m;
    m.M = sqrt(L * L + A * A + B * B);
    m.s = m.M > 0.0 ? acos(L / m.M) : 0.0;
    m.h = atan2(B, A);
    return m;
}

static void srgb_from_msh(msh m, float out[3])
{
    double L = m.M * cos(m.s), A = m.M * sin(m.s) * cos(m.h), B = m.M * sin(m.s) * sin(m.h);
    double fy = (L + 16.0) / 116.0, fx = fy + A / 500.0, fz = fy - B / 200.0;
    double X = WHITE_X * lab_finv(fx), Y = WHITE_Y * lab_finv(fy), Z = WHITE_Z * lab_finv(fz);
    double r = 3.2406 * X - 1.5372 * Y - 0.4986 * Z;
    double g = -0.9689 * X + 1.8758 * Y + 0.0415 * Z;
    double b = 0.0557 * X - 0.2040 * Y + 1.0570 * Z;
    out[0] = (float)linear_to_srgb(r);
    out[1] = (float)linear_to_srgb(g);
    out[2] = (float)linear_to_srgb(b);
}

/* Hue of the saturated end carried towards the unsaturated midpoint, so the
 * path through grey does not kink (Moreland's "adjust hue"). */
static double hue_adjust(msh sat, double M_unsat)
{
    if (sat.M >= M_unsat)
        return sat.h;
    double spin = sat.s * sqrt(M_unsat * M_unsat - sat.M * sat.M) / (sat.M * sin(sat.s));
    return sat.h > -PI / 3.0 ? sat.h + spin : sat.h - spin;
}

void bk_colormap_coolwarm(double s, float rgb[3])
{
    static const double blue[3] = { 59.0 / 255.0, 76.0 / 255.0, 192.0 / 255.0 };
    static const double red[3] = { 180.0 / 255.0, 4.0 / 255.0, 38.0 / 255.0 };
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    msh m1 = msh_from_srgb(blue), m2 = msh_from_srgb(red);
    /* Distinct hues: pass through an unsaturated white of the larger M (>= 88). */
    double M_mid = fmax(fmax(m1.M, m2.M), 88.0);
    if (s < 0.5) {
        m2 = (msh){ M_mid, 0.0, 0.0 };
        s = 2.0 * s;
    } else {
        m1 = (msh){ M_mid, 0.0, 0.0 };
        s = 2.0 * s - 1.0;
    }
    if (m1.s < 0.05 && m2.s > 0.05)
        m1.h = hue_adjust(m2, m1.M);
    else if (m2.s < 0.05 && m1.s > 0.05)
        m2.h = hue_adjust(m1, m2.M);
    msh m = { (1.0 - s) * m1.M + s * m2.M, (1.0 - s) * m1.s + s * m2.s,
              (1.0 - s) * m1.h + s * m2.h };
    srgb_from_msh(m, rgb);
}

void bk_colormap_table(float lut[BK_COLORMAP_N][3])
{
    for (int i = 0; i < BK_COLORMAP_N; i++)
        bk_colormap_coolwarm((double)i / (BK_COLORMAP_N - 1), lut[i]);
}

void bk_colormap_lookup(const float lut[BK_COLORMAP_N][3], double s, float rgb[3])
{
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    double x = s * (BK_COLORMAP_N - 1);
    int i = (int)x;
    if (i >= BK_COLORMAP_N - 1)
        i = BK_COLORMAP_N - 2;
    float w = (float)(x - i);
    for (int k = 0; k < 3; k++)
        rgb[k] = (1.0f - w) * lut[i][k] + w * lut[i + 1][k];
}

double bk_force_scale_eval(const bk_force_scale *fs, double T_N)
{
    if (!isfinite(T_N) && !isinf(T_N))
        return 0.5;
    double sign = T_N < 0.0 ? -1.0 : 1.0, a = fabs(T_N), f;
    switch (fs->map) {
    case BK_FORCE_LOG: {
        double m = a / fs->max_N;
        f = m > 0.0 ? 1.0 + log10(m) / fs->decades : 0.0;
        break;
    }
    case BK_FORCE_SYMLOG:
        f = log10(1.0 + a / fs->linthresh_N) / log10(1.0 + fs->max_N / fs->linthresh_N);
        break;
    default:
        f = a / fs->max_N;
        break;
    }
    f = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
    return 0.5 + 0.5 * sign * f;
}
