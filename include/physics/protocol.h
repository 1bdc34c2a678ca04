/* protocol: clamps and what drives them; maps the state vector q of the
 * integrator onto bead positions, and builds the ODE (bk_ode) to integrate.
 *
 * Clamp schemes:
 *  - ghost (default, second order): the clamp point is the end bead, which is
 *    prescribed; the clamp direction enters through the half-weight ghost
 *    bending term of the model (bk_model.clamp_terms = 1). Free: beads 1..N-1.
 *  - paper: beads 0,1 and N-1,N are prescribed along the clamp direction (the
 *    paper's choice; first order, the clamp sits O(dl) off). Free: 2..N-2.
 *
 * Protocols (the fixed clamp is at bead 0, the moving one at bead N):
 *  - speed: the moving clamp advances towards the fixed one at v0 until the
 *    displacement reaches stop_disp (or t reaches stop_time), then is held;
 *  - load: a constant compressive load P on the moving clamp, which slides
 *    along x with its angle held (one more state coordinate, its x);
 *  - relax: both clamps held;
 *  - trajectory: the moving clamp follows a measured displacement d(t)
 *    towards the fixed one, given as samples (traj_t_s, traj_d_m) by the
 *    caller (the physics core reads no files). Samples within rest_tol of
 *    the first value at the start, or of the last value at the end, are the
 *    piston at rest and held exactly there; in between, d(t) is GSL's
 *    monotone cubic (gsl_interp_steffen; linear for two samples), which
 *    keeps a monotone record monotone and passes through every sample.
 *    The start and the stop of the motion are breakpoints of the ODE. The
 *    samples' clock reads traj_t0_s at the simulation's t = 0, and the
 *    displacement counts from there: d_sim(t) = D(t + t0) - D(t0), with D
 *    held at its first (last) value before (after) the samples.
 * State ordering: free beads interleaved (x,y), then the slider x. */
#ifndef BK_PHYSICS_PROTOCOL_H
#define BK_PHYSICS_PROTOCOL_H

#include <stddef.h>

#include "base/error.h"
#include "physics/integrate.h"
#include "base/option.h"
#include "physics/model.h"

typedef enum { BK_CLAMP_GHOST = 0, BK_CLAMP_PAPER = 1 } bk_clamp_scheme;
typedef enum { BK_PROTO_SPEED = 0, BK_PROTO_LOAD = 1, BK_PROTO_RELAX = 2, BK_PROTO_TRAJECTORY = 3 } bk_protocol_kind;

typedef struct bk_protocol_params {
#define BK_OPTION_MEMBERS
#include "physics/clamp_options.def"
#define BK_OPTION_MEMBERS
#include "physics/protocol_options.def"
    /* trajectory: the samples, set by the caller (no option; copied by
     * bk_protocol_alloc): times (s, strictly increasing) and displacement
     * of the moving clamp towards the fixed one (m, any origin) */
    const double *traj_t_s, *traj_d_m;
    size_t traj_n;
    double traj_t0_s;     /* trajectory: the samples' time at the simulation's t = 0 (s) */
} bk_protocol_params;

/* [clamp] (scheme) and [protocol] (kind, v0, stop_disp, stop_time, load,
 * load_ratio, t_end): both fill a bk_protocol_params. */
extern const bk_option bk_clamp_option_table[];
extern const size_t bk_clamp_option_count;
extern const bk_option bk_protocol_option_table[];
extern const size_t bk_protocol_option_count;

/* load_N from load_ratio (P_c = 4 pi^2 EI / L^2 of the model) when set. */
void bk_protocol_params_resolve(bk_protocol_params *pp, const bk_model *m);

typedef struct bk_protocol bk_protocol;

/* r_init (2(N+1) coordinates) is copied; the model is copied and its clamp
 * terms set from the scheme. */
bk_protocol *bk_protocol_alloc(const bk_model *m, const bk_protocol_params *pp, const double *r_init,
                               bk_err *err);
void bk_protocol_free(bk_protocol *p);

const bk_model *bk_protocol_model(const bk_protocol *p);
size_t bk_protocol_dim(const bk_protocol *p);
const bk_ode *bk_protocol_ode(bk_protocol *p);

/* State of the initial shape. */
void bk_protocol_state_init(const bk_protocol *p, double *q);

/* All bead coordinates at time t from state q. */
void bk_protocol_beads(const bk_protocol *p, double t, const double *q, double *r);

/* Time at which the piston stops (speed and trajectory protocols), else +inf. */
double bk_protocol_stop_time(const bk_protocol *p);

/* The times t > 0 where the drive is not smooth (the piston starts or
 * stops), ascending, into bp (room for 2); returns their count. */
size_t bk_protocol_breakpoints(const bk_protocol *p, double bp[2]);

/* The prescribed displacement of the moving clamp at time t (m, towards the
 * fixed clamp) and its velocity (m/s, may be NULL): 0 for load and relax. */
double bk_protocol_travel(const bk_protocol *p, double t, double *vel_m_s);

/* Displacement of the moving clamp from its start, positive towards the fixed clamp, m. */
double bk_protocol_displacement(const bk_protocol *p, const double *r);

/* Reaction forces the clamps apply on the filament (N): minus the internal
 * force on the prescribed beads of each clamp, i.e. the sum of dV/dr over
 * them. Compression gives F0[0] > 0 and FN[0] < 0. grad_work: 2(N+1). */
void bk_protocol_clamp_forces(const bk_protocol *p, const double *r, double *grad_work,
                              double F0[2], double FN[2]);

/* First and last bead whose turning angle belongs to the free filament
 * (the clamped ends are excluded from the inflection search). */
void bk_protocol_interior(const bk_protocol *p, size_t *first, size_t *last);

#endif
