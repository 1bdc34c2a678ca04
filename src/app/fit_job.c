/* cmd_fit: `buckle fit-drag`, the command-line face of camera/fit. Owns its
 * argument parsing, the tracking of the sequence up to T1, the three fits
 * (all frames after T0, the odd and the even ones) and the outputs
 * fit.txt, distance.csv and fit_frames.csv. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/fit_job.h"
#include "app/compare.h"
#include "base/outfile.h"
#include "app/run.h"
#include "camera/fit.h"
#include "camera/recording.h"
#include "app/camera_summary.h"

/* 1 N s/m^2 = 10 dyn s/cm^2 (1 N = 1e5 dyn, 1 m^2 = 1e4 cm^2). */
#define DYN_S_CM2_PER_NS_M2 10.0

int bk_fit_job_init(bk_fit_job *a)
{
    memset(a, 0, sizeof *a);
    a->out = "out/fit-drag";
    a->t1_s = INFINITY;
    a->every = 1;
    return 0;
}

int bk_fit_job_scene(bk_fit_job *a, const char *scene, bk_err *err)
{
    a->scene = scene;
    return bk_camjob_load(&a->cj, scene, err);
}

int bk_fit_job_calib(bk_fit_job *a, const char *path, bk_err *err)
{
    a->calib = path;
    return bk_camjob_calib_load(&a->cj, path, err);
}

/* The scene drives the simulation (and every frame from T0 on is fitted)
 * instead of a relaxation from the T0 frame's shape. */
static int driven(const bk_fit_job *a)
{
    return a->fit_offset || a->cj.scene.proto.kind == BK_PROTO_TRAJECTORY;
}

/* What the tracking hands the fit. */
typedef struct fit_data {
    size_t k0;               /* index of the T0 frame */
    double t0_s;
    double *r0, length_m;    /* initial beads and rest length (relaxation from T0) */
    double *r0_2N, length_2N_m; /* the same with 2N segments (fit.richardson) */
    bk_fit_obs *obs;         /* frames after T0 */
    size_t *frame_of;        /* their indices in the sequence */
    size_t n_obs;
    bk_track_tally tally;    /* for the summary line */
    int low_coverage;        /* tracking stopped at a frame below track.min_coverage */
} fit_data;

static void fit_data_free(fit_data *d)
{
    for (size_t k = 0; k < d->n_obs; k++)
        bk_fit_obs_free(&d->obs[k]);
    free(d->obs);
    free(d->frame_of);
    free(d->r0);
    free(d->r0_2N);
}

/* Tracks frames in time order up to T1; the one nearest T0 gives the
 * initial shape, the later ones the observations. */
static int track_frames(const bk_fit_job *a, const bk_camjob *j, fit_data *d, bk_err *err)
{
    memset(d, 0, sizeof *d);
    bk_camera_select sel;
    bk_camera_select_all(&sel);
    sel.to_s = a->t1_s;
    sel.every = a->every;
    bk_recording *rec = bk_recording_open(a->camera, &j->scene.camera, &sel, err);
    if (!rec)
        return -1;
    size_t n = bk_recording_count(rec), k0 = 0;
    const int drive = driven(a);
    for (size_t k = 1; k < n; k++)
        if (fabs(bk_recording_time(rec, k) - a->t0_s) < fabs(bk_recording_time(rec, k0) - a->t0_s))
            k0 = k;
    if (drive) /* the first frame at or after T0 is the first observation */
        for (k0 = 0; k0 < n && bk_recording_time(rec, k0) < a->t0_s - 1e-9; k0++) {
        }
    d->k0 = k0;
    d->t0_s = k0 < n ? bk_recording_time(rec, k0) : a->t0_s;
    size_t N = (size_t)j->scene.filament.N;
    d->r0 = malloc(2 * (N + 1) * sizeof *d->r0);
    d->r0_2N = malloc(2 * (2 * N + 1) * sizeof *d->r0_2N);
    d->obs = calloc(n, sizeof *d->obs);
    d->frame_of = calloc(n, sizeof *d->frame_of);
    bk_tracker *t = bk_tracker_alloc(&j->scene.camera, &j->track, err);
    int rc = !t ? -1 : (!d->r0 || !d->r0_2N || !d->obs || !d->frame_of) ? bk_err_nomem(err, NULL) : 0;
    bk_frame img = {0};
    for (size_t k = 0; rc == 0 && k < n; k++) {
        bk_track_frame f = {0};
        double t_s = bk_recording_time(rec, k);
        const char *name = bk_recording_frame_name(rec, k);
        if (bk_recording_read(rec, k, &img, err))
            rc = -1;
        else {
            rc = bk_track_frame_alloc(&f, (size_t)img.width, err);
            if (rc == 0 && bk_tracker_step_frame(t, &img, &f, err))
                rc = bk_err_prefix(err, name);
            else if (rc == 0 && k >= k0 && f.low_coverage) { /* fitting to a few columns: a wrong c without a word */
                d->low_coverage = 1;
                rc = bk_err_set(err, "frame %zu (%s): coverage %.2f %% is below track.min_coverage = %.2f %%;"
                                " likely cause: %s", k, name, 100 * f.coverage, 100 * j->track.min_coverage,
                                f.cause);
            }
        }
        const bk_camera_calib *c = t ? bk_tracker_calib(t) : NULL;
        if (rc == 0)
            bk_track_tally_add(&d->tally, &f, k, t_s);
        if (rc == 0 && k == k0 && !drive &&
            (bk_fit_initial_shape(&f, c, j->fit.smooth_m, N, d->r0, &d->length_m, err) ||
             (j->fit.richardson &&
              bk_fit_initial_shape(&f, c, j->fit.smooth_m, 2 * N, d->r0_2N, &d->length_2N_m, err))))
            rc = bk_err_prefix(err, name);
        if (rc == 0 && (drive ? k >= k0 : k > k0)) {
            if (bk_fit_obs_from_track(&f, c, t_s, &d->obs[d->n_obs], err))
                rc = bk_err_prefix(err, name);
            else
                d->frame_of[d->n_obs++] = k;
        }
        bk_track_frame_free(&f);
    }
    bk_frame_free(&img);
    bk_tracker_free(t);
    bk_recording_close(rec);
    if (rc == 0 && d->n_obs < 2)
        rc = bk_err_set(err, "fit-drag: %zu frame(s) %s T0 = %g s up to T1; need at least 2",
                        d->n_obs, drive ? "from" : "after", d->t0_s);
    return rc;
}

typedef struct fit_out {
    bk_fit_result res[3];       /* all, odd, even */
    double *grid_c, *grid_d[3];
} fit_out;

static const char *const subset_name[3] = {"all", "odd", "even"};

static int write_outputs(const bk_fit_job *a, const bk_camjob *j, const fit_data *d, bk_fit *fit,
                         const fit_out *o, const unsigned char *odd, bk_err *err)
{
    size_t ng = (size_t)j->fit.grid, N = (size_t)j->scene.filament.N;
    bk_outfile f;
    if (bk_outfile_open(&f, a->out, "distance.csv", err))
        return -1;
    fputs("c_Ns_m2,c_dyn_s_cm2,D_all_mm,D_odd_mm,D_even_mm\n", f.f);
    for (size_t i = 0; i < ng; i++)
        fprintf(f.f, "%.9g,%.9g,%.9g,%.9g,%.9g\n", o->grid_c[i],
                o->grid_c[i] * DYN_S_CM2_PER_NS_M2, o->grid_d[0][i] * 1e3,
                o->grid_d[1][i] * 1e3, o->grid_d[2][i] * 1e3);
    if (bk_outfile_close(&f, err))
        return -1;
    /* Per-frame distances at the optimum of all frames. */
    double **beads = calloc(d->n_obs, sizeof *beads);
    int rc = beads ? 0 : bk_err_nomem(err, NULL);
    for (size_t k = 0; rc == 0 && k < d->n_obs; k++)
        if (!(beads[k] = malloc(2 * (N + 1) * sizeof **beads)))
            rc = bk_err_nomem(err, NULL);
    if (rc == 0)
        rc = bk_fit_simulate(fit, o->res[0].drag_Pa_s, beads, err);
    if (rc == 0)
        rc = bk_outfile_open(&f, a->out, "fit_frames.csv", err);
    if (rc == 0) {
        fputs("frame,t_s,subset,rms_mm,max_mm\n", f.f);
        for (size_t k = 0; k < d->n_obs; k++) {
            double mx, rms = bk_fit_curve_distance(d->obs[k].xy_m, d->obs[k].n, beads[k], N + 1,
                                                   &mx);
            fprintf(f.f, "%zu,%.9g,%s,%.9g,%.9g\n", d->frame_of[k], d->obs[k].t_s,
                    odd[k] ? "odd" : "even", rms * 1e3, mx * 1e3);
        }
        rc = bk_outfile_close(&f, err);
    }
    for (size_t k = 0; beads && k < d->n_obs; k++)
        free(beads[k]);
    free(beads);
    if (rc || bk_outfile_open(&f, a->out, "fit.txt", err))
        return -1;
    fprintf(f.f, "# buckle %s fit-drag %s --camera %s\n", BUCKLE_VERSION, a->scene, a->camera);
    if (driven(a))
        fprintf(f.f, "driven: the scene simulated from camera time camera.t_offset = %.9g s%s; frames from %.9g s "
                "(frame %zu); rest length the scene's L %.9g m\n",
                j->scene.camera.t_offset_s, a->fit_offset ? " (the start of the offset fit)" : "", d->t0_s, d->k0,
                j->scene.filament.L_m);
    else
        fprintf(f.f, "T0 = %.9g s (frame %zu); rest length from the T0 shape %.9g m (scene L %.9g m)\n",
                d->t0_s, d->k0, d->length_m, j->scene.filament.L_m);
    fprintf(f.f, "distance: RMS perpendicular distance, tracked columns to simulated filament\n");
    fprintf(f.f, "interval: D^2 <= D_min^2 + sigma^2/n_frames, sigma = %.9g m\n", j->fit.sigma_m);
    for (int s = 0; s < 3; s++) {
        const bk_fit_result *r = &o->res[s];
        fprintf(f.f,
                "%-4s frames %3zu: c = %.6g N s/m^2 = %.6g dyn s/cm^2, interval [%.6g%s, %.6g%s] "
                "N s/m^2, D_min = %.6g mm, D_limit = %.6g mm, %ld simulations\n",
                subset_name[s], r->n_frames, r->drag_Pa_s, r->drag_Pa_s * DYN_S_CM2_PER_NS_M2,
                r->c_lo_Ns_m2, r->lo_open ? " (range end)" : "", r->c_hi_Ns_m2,
                r->hi_open ? " (range end)" : "", r->d_min_m * 1e3, r->d_limit_m * 1e3,
                r->evaluations);
        if (r->has_offset)
            fprintf(f.f, "%-4s t_offset = %.6g s, interval [%.6g, %.6g] s\n", subset_name[s], r->t_offset_s,
                    r->t_lo_s, r->t_hi_s);
        if (r->extrapolated)
            fprintf(f.f, "%-4s Richardson in N (order %d): c(N = %ld) = %.6g, c(2N) = %.6g N s/m^2; interval "
                    "widened by %.3g N s/m^2\n",
                    subset_name[s], BK_FIT_ORDER, j->scene.filament.N, r->drag_N_Pa_s, r->drag_2N_Pa_s,
                    fabs(r->drag_Pa_s - r->drag_2N_Pa_s));
        if (r->extrapolated && r->has_offset)
            fprintf(f.f, "%-4s Richardson in N: t_offset(N) = %.6g s, t_offset(2N) = %.6g s\n", subset_name[s],
                    r->t_offset_N_s, r->t_offset_2N_s);
    }
    fprintf(f.f, "\n# resolved options\n");
    bk_camjob_write(j, f.f);
    return bk_outfile_close(&f, err);
}

/* The fit at the scene's N and, for fit.richardson, at 2N. */
static int make_fits(const bk_fit_job *a, const bk_camjob *j, const fit_data *d, bk_fit **fit, bk_fit **fine,
                     bk_err *err)
{
    *fit = *fine = NULL;
    bk_scene *sc = malloc(sizeof *sc);
    if (!sc)
        return bk_err_nomem(err, NULL);
    int rc = 0;
    for (int level = 0; rc == 0 && level < (j->fit.richardson ? 2 : 1); level++) {
        *sc = j->scene;
        sc->filament.N *= level ? 2 : 1;
        bk_model m;
        bk_protocol_params pp;
        bk_integ_opts io;
        double *r = NULL;
        if ((rc = bk_run_setup(sc, &m, &pp, &r, &io, err)))
            break;
        bk_fit *ft;
        if (driven(a)) {
            ft = bk_fit_alloc_driven(&m, &pp, r, sc->camera.t_offset_s, d->obs, d->n_obs, sc->integ.method, &io, err);
        } else {
            /* the filament of the scene with the T0 shape's own rest length */
            bk_model_init(&m, m.n_seg, level ? d->length_2N_m : d->length_m, sc->filament.width_m,
                          sc->filament.thickness_m, sc->filament.E_Pa, sc->filament.drag_Pa_s);
            ft = bk_fit_alloc(&m, sc->proto.clamp, level ? d->r0_2N : d->r0, d->t0_s, d->obs, d->n_obs,
                              sc->integ.method, &io, err);
        }
        free(r);
        if (!ft)
            rc = -1;
        else
            *(level ? fine : fit) = ft;
    }
    free(sc);
    return rc;
}

/* One subset: the fit (with the offset, or over c alone on the grid), then
 * the extrapolation in N. grid_c is filled when NULL results are not. */
static int fit_subset(const bk_fit_job *a, const bk_camjob *j, const bk_fit_params *p, bk_fit *fit, bk_fit *fine,
                      const unsigned char *mask, double *grid_c, double *grid_d, bk_fit_result *res, bk_err *err)
{
    if (a->fit_offset) {
        if (bk_fit_minimise_offset(fit, p, mask, j->scene.filament.drag_Pa_s, j->scene.camera.t_offset_s, res, err))
            return -1;
        /* the distance curve in c at the fitted offset */
        size_t n = (size_t)p->grid;
        double ua = log(p->drag_min_Pa_s), ub = log(p->drag_max_Pa_s);
        bk_fit_set_offset(fit, res->t_offset_s);
        for (size_t i = 0; i < n; i++) {
            grid_c[i] = exp(ua + (ub - ua) * (double)i / (double)(n - 1));
            if (bk_fit_distance(fit, grid_c[i], mask, &grid_d[i], err))
                return -1;
        }
        bk_fit_set_offset(fit, j->scene.camera.t_offset_s);
    } else if (bk_fit_minimise(fit, p, mask, grid_c, grid_d, res, err))
        return -1;
    return fine ? bk_fit_extrapolate(fine, p, mask, res, err) : 0;
}

static int run(const bk_fit_job *a, bk_camjob *j, bk_err *err)
{
    fit_data d;
    if (track_frames(a, j, &d, err)) {
        fit_data_free(&d);
        /* A frame below track.min_coverage is a tracking failure, exit 1 as
         * in track and compare; anything else there is the input's fault. */
        return d.low_coverage ? -1 : bk_err_reclass(err, BK_ERR_INPUT);
    }
    int status = -1;
    bk_fit *fit = NULL, *fine = NULL;
    size_t ng = (size_t)j->fit.grid;
    fit_out o = {0};
    unsigned char *odd = calloc(d.n_obs, 1), *even = calloc(d.n_obs, 1);
    o.grid_c = malloc(ng * sizeof *o.grid_c);
    for (int s = 0; s < 3; s++)
        o.grid_d[s] = malloc(ng * sizeof *o.grid_d[s]);
    if (!odd || !even || !o.grid_c || !o.grid_d[0] || !o.grid_d[1] || !o.grid_d[2]) {
        bk_err_nomem(err, NULL);
        goto done;
    }
    if (make_fits(a, j, &d, &fit, &fine, err))
        goto done;
    bk_fit_params p = j->fit;
    if (!(p.drag_min_Pa_s > 0))
        p.drag_min_Pa_s = j->scene.filament.drag_Pa_s / 4;
    if (!(p.drag_max_Pa_s > 0))
        p.drag_max_Pa_s = j->scene.filament.drag_Pa_s * 4;
    for (size_t k = 0; k < d.n_obs; k++) {
        odd[k] = k % 2 == 0;   /* the 1st, 3rd, ... frame after T0 */
        even[k] = !odd[k];
    }
    const unsigned char *masks[3] = {NULL, odd, even};
    for (int s = 0; s < 3; s++)
        if (fit_subset(a, j, &p, fit, fine, masks[s], o.grid_c, o.grid_d[s], &o.res[s], err)) {
            bk_err_prefix(err, subset_name[s]);
            goto done;
        }
    if (a->fit_offset) /* fit_frames.csv at the fitted offset */
        bk_fit_set_offset(fit, o.res[0].t_offset_s);
    size_t made = 0;
    if (bk_mkdir_p_made(a->out, &made, err) || write_outputs(a, j, &d, fit, &o, odd, err)) {
        bk_mkdir_undo(a->out, made);   /* the outputs are written whole or not at all: no empty folder */
        goto done;
    }
    for (int s = 0; s < 3; s++) {
        printf("%-4s %3zu frames: c = %.5g N s/m^2 (%.5g dyn s/cm^2) in [%.5g, %.5g]%s, "
               "D = %.4g mm",
               subset_name[s], o.res[s].n_frames, o.res[s].drag_Pa_s,
               o.res[s].drag_Pa_s * DYN_S_CM2_PER_NS_M2, o.res[s].c_lo_Ns_m2, o.res[s].c_hi_Ns_m2,
               o.res[s].lo_open || o.res[s].hi_open ? " (reaches the search range)" : "",
               o.res[s].d_min_m * 1e3);
        if (o.res[s].has_offset)
            printf(", t_offset = %.5g s in [%.5g, %.5g]", o.res[s].t_offset_s, o.res[s].t_lo_s, o.res[s].t_hi_s);
        printf("\n");
    }
    char extra[128];
    snprintf(extra, sizeof extra, "fitted RMS distance %.4g mm", o.res[0].d_min_m * 1e3);
    bk_track_tally_print(&d.tally, "buckle fit-drag", extra, a->out, stdout);
    status = 0;
done:
    bk_fit_free(fit);
    bk_fit_free(fine);
    free(odd);
    free(even);
    free(o.grid_c);
    for (int s = 0; s < 3; s++)
        free(o.grid_d[s]);
    fit_data_free(&d);
    return status;
}

int bk_fit_job_run(bk_fit_job *a, bk_err *err)
{
    if (!a->camera) return bk_err_input(err, "--camera REC is required");
    if (!a->have_t0)
        return bk_err_input(err, "--from T0 is required (a time after the piston stopped; with a driven scene the "
                                 "first frame used)");
    if (!(a->t1_s > a->t0_s)) return bk_err_input(err, "--to %g s is not after --from %g s", a->t1_s, a->t0_s);
    if (bk_scene_validate(&a->cj.scene, err)) return -1;
    return run(a, &a->cj, err);
}
