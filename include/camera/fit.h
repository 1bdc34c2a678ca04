/* fit: the drag coefficient c from tracked relaxation frames, as in the
 * paper's "Estimation of the drag coefficient": the tracked shape at T0 is
 * the initial shape of a simulation with both ends held; for a trial c the
 * simulated contours at the later frame times are compared with the tracked
 * ones, and the distance is minimised over log c (GSL Brent).
 *
 * Distance (documented choice): for every visible tracked column of every
 * frame used, the perpendicular (euclidean) distance from the tracked point
 * to the simulated bead polyline at that frame's time; D is the RMS over all
 * those points. A true curve-to-curve distance, so it stays meaningful where
 * the filament is steep, unlike a vertical difference.
 *
 * Uncertainty interval (documented choice): the c where
 *     D(c)^2 <= D_min^2 + sigma^2 / n_frames,
 * with sigma the tracking error (option fit.sigma, default the paper's
 * 0.013 cm). Reason: an error that moves a whole tracked curve (the clamp
 * position, the calibration, a frame's illumination) is shared by all its
 * columns, so a frame is one measurement with error sigma, and n frames
 * average it down; raising the mean square by sigma^2/n is then the
 * one-standard-error rise (Delta chi^2 = 1).
 *
 * Driven fits (bk_fit_alloc_driven): the simulation runs a scene's own
 * protocol (a measured trajectory) from its initial shape, starting at the
 * camera time t_offset, which bk_fit_minimise_offset fits with c.
 * bk_fit_extrapolate removes the model's O(N^-2) discretisation error by a
 * second fit at 2N (Richardson).
 *
 * Units: positions in m inside, c in N s/m^2 (= Pa s; 1 N s/m^2 =
 * 10 dyn s/cm^2). */
#ifndef BK_CAMERA_FIT_H
#define BK_CAMERA_FIT_H

#include <stddef.h>

#include "camera/camera.h"
#include "camera/track.h"
#include "base/error.h"
#include "physics/integrate.h"
#include "physics/model.h"
#include "physics/protocol.h"
#include "base/option.h"

typedef struct bk_fit_params {
#define BK_OPTION_MEMBERS
#include "camera/fit_options.def"
} bk_fit_params;

/* INI section "fit"; offsets into bk_fit_params. */
extern const bk_option bk_fit_option_table[];
extern const size_t bk_fit_option_count;
int bk_fit_params_defaults(bk_fit_params *p, bk_err *err);
int bk_fit_params_set(bk_fit_params *p, const char *key, const char *value, bk_err *err);
/* Reads section [fit] of an INI file (other sections ignored). */
int bk_fit_params_load(const char *path, bk_fit_params *p, bk_err *err);

/* One tracked frame as points in the filament frame (m): x from the fixed
 * clamp towards the moving one, y up; visible columns only, x ascending. */
typedef struct bk_fit_obs {
    double t_s;
    size_t n;
    double *xy_m;   /* 2n, interleaved */
} bk_fit_obs;

/* Fills o from a tracked frame (allocates xy_m); fails with fewer than 2
 * visible columns. */
int bk_fit_obs_from_track(const bk_track_frame *f, const bk_camera_calib *c, double t_s,
                          bk_fit_obs *o, bk_err *err);
void bk_fit_obs_free(bk_fit_obs *o);

/* The model's initial beads (2(N+1)) from a tracked frame: the visible
 * columns smoothed (local quadratic, sigma smooth_m), joined to the fixed
 * clamp point (the origin) and the detected moving clamp point, then
 * resampled into n_seg segments of equal chord. *length_m = n_seg * chord:
 * used as the rest length, the shape starts unstrained (a tracked arc
 * length 0.1 % off L would otherwise load the filament with EA 1e-3, about
 * a thousand Euler loads). */
int bk_fit_initial_shape(const bk_track_frame *f, const bk_camera_calib *c, double smooth_m,
                         size_t n_seg, double *r, double *length_m, bk_err *err);

/* Resamples a polyline (n_pts points, interleaved, m) into n_seg equal
 * chords from its first to its last point; *chord_m is the chord length. */
int bk_fit_resample_equal_chords(const double *pts, size_t n_pts, size_t n_seg, double *r,
                                 double *chord_m, bk_err *err);

/* RMS (returned) and maximum (*max_m, may be NULL) over the n points xy of
 * the perpendicular distance to the polyline r of nb points, m. Points are
 * expected in ascending x and the polyline roughly so (it is searched near
 * the segment spanning each point's x). */
double bk_fit_curve_distance(const double *xy, size_t n, const double *r, size_t nb,
                             double *max_m);

typedef struct bk_fit bk_fit;

/* The model's discretisation: c fitted with N segments runs
 * c_N = c + a N^-BK_FIT_ORDER + ..., the order measured on relaxation
 * frames of an N = 600 run (tests/test_fit.c, README). */
#define BK_FIT_ORDER 2

/* m: the filament (its drag is replaced by each trial c); r0: initial beads
 * at time t0_s; obs: frames after t0_s in time order (copied by pointer:
 * they must outlive the fit). clamp: bk_clamp_scheme. */
bk_fit *bk_fit_alloc(const bk_model *m, int clamp, const double *r0, double t0_s,
                     const bk_fit_obs *obs, size_t n_obs, const char *integrator,
                     const bk_integ_opts *opts, bk_err *err);
void bk_fit_free(bk_fit *f);

/* A fit of a driven simulation: it starts from r0 at camera time t_offset_s
 * (the frame k is compared at simulation time obs[k].t_s - t_offset_s; a
 * frame before it with r0) and runs protocol pp (its trajectory samples
 * copied). bk_fit_alloc is this with a relaxation from T0 = t_offset_s. */
/* Sets the camera time at the simulation's t = 0 (the offset of later D and simulations). */
void bk_fit_set_offset(bk_fit *f, double t_offset_s);

bk_fit *bk_fit_alloc_driven(const bk_model *m, const bk_protocol_params *pp, const double *r0,
                            double t_offset_s, const bk_fit_obs *obs, size_t n_obs, const char *integrator,
                            const bk_integ_opts *opts, bk_err *err);

/* D(c) in m over the frames k with use[k] != 0 (use NULL: all). */
int bk_fit_distance(bk_fit *f, double drag_Pa_s, const unsigned char *use, double *d_m,
                    bk_err *err);

/* Simulated beads (2(N+1)) at every frame time for drag c: out[k] for obs k. */
int bk_fit_simulate(bk_fit *f, double drag_Pa_s, double **out, bk_err *err);

typedef struct bk_fit_result {
    double drag_Pa_s;          /* optimum */
    double d_min_m;          /* D at the optimum */
    double c_lo_Ns_m2, c_hi_Ns_m2; /* interval: D^2 <= D_min^2 + sigma^2/n_frames */
    int lo_open, hi_open;    /* 1: the interval reaches the search range's end there */
    double d_limit_m;        /* D at the interval's edges */
    size_t n_frames;         /* frames used */
    long evaluations;        /* simulations run */
    /* bk_fit_extrapolate: the fits at N and 2N behind drag_Pa_s */
    int extrapolated;
    double drag_N_Pa_s, drag_2N_Pa_s; /* N s/m^2 */
    /* bk_fit_minimise_offset: the camera time at the simulation's t = 0 */
    int has_offset;
    double t_offset_s, t_lo_s, t_hi_s;   /* s: optimum and interval */
    double t_offset_N_s, t_offset_2N_s;  /* s: at N and 2N when extrapolated */
} bk_fit_result;

/* Evaluates D on p->grid log-spaced c in [c_min, c_max] (into grid_c and
 * grid_d, p->grid entries each, may be NULL), brackets the smallest, refines
 * it with gsl_min_fminimizer_brent on log c, and finds the interval edges
 * by bisection on log c. p->c_min/c_max must be resolved (> 0). Fails if the
 * minimum is at an end of the range. */
int bk_fit_minimise(bk_fit *f, const bk_fit_params *p, const unsigned char *use, double *grid_c,
                    double *grid_d, bk_fit_result *res, bk_err *err);

/* Fits c and the time offset together (res->has_offset): Gauss-Newton with
 * Levenberg damping on the signed point-to-curve distances, in (ln c,
 * t_offset), from (c_start, t_start), derivatives by central differences.
 * Intervals from the same rule as bk_fit_minimise in its quadratic form:
 * D^2 - D_min^2 ~ d^T J^T J d / n_points <= sigma^2 / n_frames, each
 * parameter's the extent of that ellipse (the other one free). */
int bk_fit_minimise_offset(bk_fit *f, const bk_fit_params *p, const unsigned char *use, double c_start,
                           double t_start_s, bk_fit_result *res, bk_err *err);

/* Richardson extrapolation in N: res holds a fit made with N segments
 * (bk_fit_minimise or _offset); fine is the same fit with 2N (the initial
 * shape resampled at 2N). Refits there from res's optimum and replaces the
 * optimum with x_R = x_2N + (x_2N - x_N) / (2^BK_FIT_ORDER - 1) for c (and
 * the offset), and D_min with the distance of the 2N fit. The interval keeps its noise widths about the new optimum
 * and widens on both sides by the extrapolation's correction |x_R - x_2N|,
 * the error estimate of the unextrapolated 2N fit, so that it holds the
 * discretisation error as well as the tracking noise. */
int bk_fit_extrapolate(bk_fit *fine, const bk_fit_params *p, const unsigned char *use, bk_fit_result *res,
                       bk_err *err);

#endif
