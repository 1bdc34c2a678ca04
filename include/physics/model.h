/* model: the paper's discrete filament (its "Numerical simulation" section).
 *
 * N segments of rest length dl = L/N join beads r_0..r_N in the plane. Bead
 * coordinates are stored interleaved, r[2n] = x_n, r[2n+1] = y_n, in metres.
 *
 *   V_E = EA/(2 dl) sum_{n=0}^{N-1} (|r_{n+1}-r_n| - dl)^2
 *   V_B = EI/dl     sum_{n=1}^{N-1} [1 - cos(theta_n)]
 *
 * theta_n is the turning angle at bead n. For the second-order ("ghost")
 * clamp the end beads carry one more bending term each, see
 * bk_model_energy(): with d = r_1 - r_0 and t the clamp direction,
 *   V_clamp = EI/dl * (d x t)^2 / |d|^2,
 * which is the half-weight bending term 1/2 EI/dl [1 - cos] at r_0 with a
 * ghost bead mirrored across the line through r_0 normal to t.
 *
 * Gradient and Hessian are analytic. The Hessian of the 2(N+1) coordinates is
 * symmetric with half-bandwidth BK_MODEL_HALF_BW (bead n couples to n +- 2)
 * and is stored in GSL's symmetric band layout: band[i*(p+1) + j] = H(i+j, i).
 * Units: SI throughout (m, N, J).
 */
#ifndef BK_PHYSICS_MODEL_H
#define BK_PHYSICS_MODEL_H

#include <stddef.h>

#include "base/option.h"

#define BK_MODEL_HALF_BW 5

typedef struct bk_model {
    size_t n_seg;       /* N, number of segments (>= 4) */
    double length_m;    /* L, rest length */
    double dl_m;        /* L/N */
    double EA_N;        /* stretching stiffness E*A */
    double EI_Nm2;      /* bending stiffness E*I */
    double drag_Pa_s;  /* c, drag per unit length (Pa s = N s/m^2) */
    /* ghost clamp terms: weight 0 (off) or 1; unit vectors into the filament */
    int clamp_terms;
    double t0[2];       /* clamp direction at bead 0 */
    double tN[2];       /* clamp direction at bead N */
} bk_model;

/* The [filament] a scene describes: geometry, material and drag, with its
 * option table (the only default of each value). */
typedef struct bk_filament {
#define BK_OPTION_MEMBERS
#include "physics/filament_options.def"
} bk_filament;

extern const bk_option bk_filament_option_table[];
extern const size_t bk_filament_option_count;

/* m from a filament description (bk_model_init with its fields). */
void bk_model_init_filament(bk_model *m, const bk_filament *f);

/* Fills m from material and geometry: rectangular section width x thickness. */
void bk_model_init(bk_model *m, size_t n_seg, double length_m, double width_m,
                   double thickness_m, double E_Pa, double drag_Pa_s);

/* Drag coefficient of bead n: c dl (inner) or c dl/2 (ends), in N s/m. */
double bk_model_bead_drag(const bk_model *m, size_t n);

/* Energies in J. Either pointer may be NULL. */
void bk_model_energy(const bk_model *m, const double *r, double *V_E_J, double *V_B_J);

/* g = dV/dr (N), length 2(N+1). Overwrites g. */
void bk_model_gradient(const bk_model *m, const double *r, double *g);

/* Adds dV/dr and d2V/dr2 (band layout above, 2(N+1) rows x (BK_MODEL_HALF_BW+1))
 * after zeroing both. Either may be NULL. */
void bk_model_hessian(const bk_model *m, const double *r, double *g, double *band);

/* Segment tensions T_k = EA (|r_{k+1}-r_k|/dl - 1) in N, k = 0..N-1. */
void bk_model_tension(const bk_model *m, const double *r, double *T_N);

/* Signed turning angle at bead n = 1..N-1 (rad), positive counter-clockwise. */
double bk_model_turning_angle(const double *r, size_t n);

#endif
