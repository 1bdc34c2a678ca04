/* colormap: the force colouring. Moreland's diverging "cool-warm" map
 * (K. Moreland, "Diverging color maps for scientific visualization", 2009):
 * blue (59,76,192) for compression through a neutral grey (221,221,221) at
 * zero to red (180,4,38) for tension, interpolated in his Msh space so that
 * lightness changes uniformly. Plus the scales that map a tension in N to
 * the map's parameter s in [0,1], symmetric about zero (s = 0.5). No GL. */
#ifndef BK_RENDER_COLORMAP_H
#define BK_RENDER_COLORMAP_H

#define BK_COLORMAP_N 256

typedef enum {
    BK_FORCE_LINEAR = 0,  /* s = 1/2 + T/(2 Tmax) */
    BK_FORCE_LOG = 1,     /* sign(T) times log10 |T| over `decades` decades below Tmax */
    BK_FORCE_SYMLOG = 2   /* sign(T) log10(1 + |T|/T_lin), linear near zero */
} bk_force_map;

typedef struct bk_force_scale {
    bk_force_map map;
    double max_N;        /* |T| at the ends of the bar (> 0) */
    double decades;      /* LOG: decades shown below max_N (> 0) */
    double linthresh_N;  /* SYMLOG: T_lin (> 0) */
} bk_force_scale;

/* The map evaluated exactly at s in [0,1] (clamped): sRGB in [0,1]. */
void bk_colormap_coolwarm(double s, float rgb[3]);

/* Fills a lookup table of BK_COLORMAP_N entries, s = i/(N-1). */
void bk_colormap_table(float lut[BK_COLORMAP_N][3]);

/* Linear interpolation in a table from bk_colormap_table(). */
void bk_colormap_lookup(const float lut[BK_COLORMAP_N][3], double s, float rgb[3]);

/* Map parameter s in [0,1] of a tension T (N); NaN gives 0.5. */
double bk_force_scale_eval(const bk_force_scale *fs, double T_N);

#endif
