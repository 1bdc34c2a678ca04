/* pipeline: owns the threads of frame production (one render thread with
 * the GL context, PNG encoder threads), the bounded snapshot queue between
 * the simulation and the renderer, the pool of RGB buffers between the
 * renderer and the encoders, and the shared stop state. One mutex guards
 * all of it (the rates are hundreds of frames a second, far below where
 * that lock would matter), with a condition variable per kind of wait. */
#include "app/pipeline.h"

#include <errno.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/png.h"

enum { MAX_ENCODERS = 16, TEXT_LEN = 48 };

/* The static layer's rows, compressed once, shared by the encoders of the
 * frames drawn on that layer; freed when the last of them is written. */
typedef struct ref_box {
    bk_png_ref *ref;
    int users;                  /* the pipeline's current one, plus a job each */
    unsigned long gen;          /* the layer generation it was made from */
} ref_box;

/* A frame's tEXt values, made on the thread that queues its snapshot. */
typedef struct job_texts {
    char t[TEXT_LEN], f0[TEXT_LEN], fN[TEXT_LEN], kappa[TEXT_LEN];
} job_texts;

typedef struct job {
    long seq;                   /* frame number, 1-based */
    bk_render_copy *buf;        /* the frame as read back: RGBA, rows bottom-up */
    ref_box *ref;               /* rows the encoder may reuse, or NULL */
    job_texts text;
} job;

struct bk_pipeline {
    bk_pipeline_opts o;
    bk_render_opts ropts;
    char dir[4096], scene[BK_OPT_STRLEN];
    pthread_mutex_t mu;
    /* Each wait has a condition of its own, so that a frame's hand-overs
     * wake only the thread they concern (every thread woken for nothing
     * cost two context switches, and with one broadcast for all, each
     * frame woke every thread about four times); wake_all_locked wakes all
     * for the rare events (start, failure, interrupt, the end). */
    pthread_cond_t cv;          /* the rest: the render thread ready, the buffers in place */
    pthread_cond_t cv_snap;     /* the render thread: a snapshot to draw */
    pthread_cond_t cv_buf;      /* the render thread: a free frame buffer */
    pthread_cond_t cv_job;      /* the encoders: a frame to encode */
    pthread_cond_t cv_space;    /* bk_pipeline_push: room in the snapshot ring */
    /* snapshot ring: slots[head .. head+count) wait to be drawn */
    bk_snapshot **slots;
    bk_render_ribbon **ahead;   /* each slot's ribbon, built by bk_pipeline_push */
    double *slot_fmax;          /* the force scale it was built with (force_max_N then) */
    long *slot_seq;
    job_texts *slot_text;       /* each slot's frame's tEXt values (bk_pipeline_push) */
    size_t qn, head, count;
    size_t q_low;               /* a full ring's pusher sleeps until count is down to this */
    long pushed;
    /* drawn frames: jobs[jhead .. jhead+jcount) wait to be written */
    job *jobs;
    size_t jn, jhead, jcount;
    bk_render_copy **free_bufs; /* each keeps the frame it last held (bk_render_copy_update) */
    uint8_t *movie_rgb;         /* RGB top-down for the movie pipe (render thread only) */
    ref_box *ref;               /* the current static layer's rows (render thread sets) */
    unsigned long ref_gen, seen_gen;   /* layer generations: compressed, last seen */
    size_t nfree, nbufs;
    int width, height;
    /* state */
    int input_done, render_done, ready, failed, interrupted, finished;
    int started;                /* start_rest ran: 1 done, -1 it failed (the error in start_err) */
    bk_err start_err;
    bk_err err;
    size_t written;
    char gl_desc[300];          /* back end, GL vendor and renderer, once ready */
    const char *png_desc;       /* the frame encoder's deflate engine (bk_png_deflate_describe) */
    const bk_trace *run_trace;  /* the whole run's force history (bk_pipeline_run_set) */
    pthread_t render_thr, enc_thr[MAX_ENCODERS];
    int render_started, n_enc;  /* encoders running */
    int enc_waiting;            /* of them, waiting on cv_job */
    int enc_max, enc_auto;      /* at most; auto: started one at a time as needed */
    bk_image bg;                /* render.background_image, decoded before the threads start */
};

/* ---- shared state ------------------------------------------------------- */

/* Every condition of the pipeline, for set-up, tear-down and wake_all_locked. */
enum { N_CONDS = 5 };
static void conds_of(bk_pipeline *p, pthread_cond_t *c[N_CONDS])
{
    c[0] = &p->cv, c[1] = &p->cv_snap, c[2] = &p->cv_buf, c[3] = &p->cv_job, c[4] = &p->cv_space;
}

static void wake_all_locked(bk_pipeline *p)
{
    pthread_cond_t *c[N_CONDS];
    conds_of(p, c);
    for (int i = 0; i < N_CONDS; i++)
        pthread_cond_broadcast(c[i]);
}

/* Records the first error and wakes every stage so that each one stops.
 * Called with the lock held. */
static void fail_locked(bk_pipeline *p, const char *msg)
{
    if (!p->failed) {
        p->failed = 1;
        snprintf(p->err.msg, sizeof p->err.msg, "%s", msg);
    }
    wake_all_locked(p);
}

static void fail(bk_pipeline *p, const char *msg)
{
    pthread_mutex_lock(&p->mu);
    fail_locked(p, msg);
    pthread_mutex_unlock(&p->mu);
}

static int interrupt_seen_locked(bk_pipeline *p)
{
    if (!p->interrupted && p->o.interrupt && *p->o.interrupt) {
        p->interrupted = 1;
        wake_all_locked(p);
    }
    return p->interrupted;
}

/* ---- render thread ------------------------------------------------------ */

static void *encoder_main(void *arg);
static int thread_start(pthread_t *t, void *(*fn)(void *), void *arg);

static void ref_release_locked(ref_box *b)
{
    if (b && --b->users == 0) {
        bk_png_ref_free(b->ref);
        free(b);
    }
}

/* The encoders reuse the rows a frame shares with the static layer it
 * started from. A new layer is compressed once it has served two frames
 * in a row, so a run whose colour scale changes every frame never pays
 * for it; until then frames are encoded whole, which gives the same pixels. */
static int ref_update(bk_pipeline *p, bk_render *r, bk_err *e)
{
    unsigned long gen = bk_render_layer_generation(r);
    if (p->o.skip_png || gen == p->ref_gen)
        return 0;
    if (gen != p->seen_gen) {
        p->seen_gen = gen;
        return 0;
    }
    p->ref_gen = gen;
    ref_box *nb = NULL;
    if (gen != 0) {
        const uint8_t *layer = bk_render_layer_rgba(r, e);
        if (!layer)
            return -1;
        /* only this thread replaces p->ref, so it may read it unlocked */
        bk_png_ref *ref = bk_png_ref_update(p->ref ? p->ref->ref : NULL, layer, p->width, p->height,
                                            &p->o.png, e);
        if (!ref)
            return -1;
        if (!(nb = malloc(sizeof *nb))) {
            bk_png_ref_free(ref);
            return bk_err_nomem(e, "pipeline: static layer");
        }
        *nb = (ref_box){ ref, 1, gen };
    }
    pthread_mutex_lock(&p->mu);
    ref_release_locked(p->ref);
    p->ref = nb;
    pthread_mutex_unlock(&p->mu);
    return 0;
}

static void job_texts_make(job_texts *j, const bk_snapshot *s)
{
    snprintf(j->t, sizeof j->t, "%.9g", s->t_s);
    snprintf(j->f0, sizeof j->f0, "%.9g,%.9g", s->force0_N[0], s->force0_N[1]);
    snprintf(j->fN, sizeof j->fN, "%.9g,%.9g", s->forceN_N[0], s->forceN_N[1]);
    if (s->has_kappa)
        snprintf(j->kappa, sizeof j->kappa, "%.9g +- %.9g", s->kappaL, s->kappaL_se);
    else
        snprintf(j->kappa, sizeof j->kappa, "none");
}

/* The render thread writes the movie itself: frames are already in order
 * there, and a pipe write is a memcpy into the kernel. */
static int movie_write(bk_pipeline *p, const uint8_t *rgba, bk_err *e)
{
    size_t bytes = (size_t)3 * (size_t)p->width * (size_t)p->height;
    bk_gl_rgba_raw_to_rgb(rgba, p->movie_rgb, p->width, p->height);
    if (fwrite(p->movie_rgb, 1, bytes, p->o.movie) != bytes || fflush(p->o.movie) != 0)
        return bk_err_set(e, "movie: writing a frame to the encoder failed: %s", strerror(errno));
    return 0;
}

/* A hand-over that wakes a sleeping thread costs the waker a futex call
 * and the wake-up, 20-40 us of the render thread's time on the virtual
 * machines measured, where waking another core goes through the
 * hypervisor. The encoders, the faster stage, would sleep between frames
 * and be woken for each. So a sleeping encoder is woken once
 * JOBS_PER_WAKE frames wait, and writes them one after another; one more
 * for each frame that waits beyond (the awake ones fall behind). The
 * render thread wakes them all before it waits for a buffer itself, and
 * at the end. paper-slow: 18,200 futex calls before, 2,100 with this and
 * the snapshot ring's low mark (bk_pipeline_push), system time 0.23 ->
 * 0.17 ms a frame. */
enum { JOBS_PER_WAKE = 3 };
static int jobs_wake_due(const bk_pipeline *p)
{
    int awake = p->n_enc - p->enc_waiting;
    return p->enc_waiting > 0 && p->jcount >= (size_t)(JOBS_PER_WAKE + awake);
}

/* Draws the oldest queued snapshot into a free buffer and queues the
 * result for the encoders. Returns 0 to go on, 1 when done (no more
 * input, an interrupt or an error). */
static int render_one(bk_pipeline *p, bk_render *r)
{
    pthread_mutex_lock(&p->mu);
    while (p->count == 0 && !p->input_done && !p->failed && !interrupt_seen_locked(p))
        pthread_cond_wait(&p->cv_snap, &p->mu);
    if (p->failed || p->interrupted || p->count == 0) {
        pthread_mutex_unlock(&p->mu);
        return 1;
    }
    bk_snapshot *s = p->slots[p->head];
    const bk_render_ribbon *ahead = p->ahead[p->head];
    job j = { p->slot_seq[p->head], NULL, NULL, p->slot_text[p->head] };
    double fmax_N = p->slot_fmax[p->head];
    const bk_trace *run_trace = p->run_trace;
    pthread_mutex_unlock(&p->mu);

    bk_err e = {0};
    bk_render_trace_use(r, run_trace);
    int rc = bk_render_frame_ahead(r, s, fmax_N, ahead, &e);

    pthread_mutex_lock(&p->mu);
    p->head = (p->head + 1) % p->qn;   /* the slot is free once drawn: GL has the data */
    p->count--;
    if (p->count <= p->q_low)   /* a no-op unless the pusher waits (bk_pipeline_push) */
        pthread_cond_broadcast(&p->cv_space);
    /* Every buffer waits to be encoded: the encoders are the slower stage,
     * so with frames.encoders = 0 one more starts while cores are left. */
    if (rc == 0 && p->nfree == 0 && p->enc_auto && p->n_enc < p->enc_max && !p->failed &&
        thread_start(&p->enc_thr[p->n_enc], encoder_main, p) == 0)
        p->n_enc++;
    if (rc == 0 && p->nfree == 0 && p->jcount > 0)   /* fewer than jobs_wake_due wants */
        pthread_cond_broadcast(&p->cv_job);
    while (rc == 0 && p->nfree == 0 && !p->failed)
        pthread_cond_wait(&p->cv_buf, &p->mu);
    if (rc != 0 || p->failed) {
        if (rc != 0)
            fail_locked(p, e.msg);
        pthread_mutex_unlock(&p->mu);
        return 1;
    }
    j.buf = p->free_bufs[--p->nfree];
    pthread_mutex_unlock(&p->mu);

    /* as GL holds it: the encoders drop the 4th byte and flip the rows, in
     * parallel, instead of this thread (which is the pipeline's slowest);
     * only the rows that changed since the buffer's last frame are read */
    rc = bk_render_copy_update(r, j.buf, &e);
    if (rc == 0)
        rc = ref_update(p, r, &e);

    pthread_mutex_lock(&p->mu);
    if (rc != 0) {
        p->free_bufs[p->nfree++] = j.buf;
        fail_locked(p, e.msg);
        pthread_mutex_unlock(&p->mu);
        return 1;
    }
    pthread_mutex_unlock(&p->mu);

    if (p->o.movie && movie_write(p, j.buf->rgba, &e) != 0) {
        pthread_mutex_lock(&p->mu);
        p->free_bufs[p->nfree++] = j.buf;
        fail_locked(p, e.msg);
        pthread_mutex_unlock(&p->mu);
        return 1;
    }

    pthread_mutex_lock(&p->mu);
    if (p->o.skip_png) {
        p->free_bufs[p->nfree++] = j.buf;
        p->written++;   /* a movie-only frame is finished once piped */
    } else {
        if ((j.ref = p->ref))
            j.ref->users++;
        p->jobs[(p->jhead + p->jcount) % p->jn] = j;
        p->jcount++;
        if (jobs_wake_due(p))
            pthread_cond_signal(&p->cv_job);
    }
    pthread_mutex_unlock(&p->mu);
    return 0;
}

static void *render_main(void *arg)
{
    bk_pipeline *p = arg;
    bk_err e = {0};
    bk_render *r = bk_render_alloc(&p->ropts, p->o.backend, &e);
    pthread_mutex_lock(&p->mu);
    p->ready = 1;
    if (r && p->bg.rgb && bk_render_background_set(r, p->bg.rgb, p->bg.width, p->bg.height, &e)) {
        bk_render_free(r);
        r = NULL;
    }
    if (!r)
        fail_locked(p, e.msg);
    else {
        p->width = bk_render_width(r);
        p->height = bk_render_height(r);
        snprintf(p->gl_desc, sizeof p->gl_desc, "%s", bk_render_gl_describe(r));
    }
    pthread_cond_broadcast(&p->cv);
    pthread_mutex_unlock(&p->mu);
    /* The first snapshot comes after the whole run's simulation (see
     * bk_run_execute): the shaders are made ready meanwhile. */
    if (r && bk_render_warm(r, p->o.n_beads, &e) != 0) {
        fail(p, e.msg);
        bk_render_free(r);
        r = NULL;
    }
    /* wait until start_rest has the buffers and encoders in place (or gave up) */
    pthread_mutex_lock(&p->mu);
    while (r && p->nbufs == 0 && !p->failed)
        pthread_cond_wait(&p->cv, &p->mu);
    pthread_mutex_unlock(&p->mu);
    if (r)
        while (render_one(p, r) == 0) {
        }
    bk_render_free(r);   /* on the thread that owns the context */
    pthread_mutex_lock(&p->mu);
    p->render_done = 1;
    wake_all_locked(p);
    pthread_mutex_unlock(&p->mu);
    return NULL;
}

/* ---- encoder threads ------------------------------------------------------- */

static int job_write(bk_pipeline *p, const job *j, bk_err *e)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/frame_%05ld.png", p->dir, j->seq);
    const bk_png_text text[] = {
        { "t_s", j->text.t }, { "force_fixed_N", j->text.f0 }, { "force_moving_N", j->text.fN },
        { "kappaL", j->text.kappa }, { "scene", p->scene }, { "Software", "buckle" },
    };
    /* rows the copy knows to be the layer's need no comparing, when the
     * encoder's reference was made from that same layer */
    const uint8_t *changed = j->ref && j->buf->gen && j->ref->gen == j->buf->gen ? j->buf->changed
                                                                               : NULL;
    return bk_png_write_rgbx_flipped_ref_rows(path, j->buf->rgba, p->width, p->height, &p->o.png,
                                              j->ref ? j->ref->ref : NULL, changed, text,
                                              sizeof text / sizeof text[0], e);
}

/* Frames already drawn are still written after an interrupt (they are the
 * "frame in hand"), but not after an error. */
static void *encoder_main(void *arg)
{
    bk_pipeline *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->mu);
        while (p->jcount == 0 && !p->render_done && !p->failed) {
            p->enc_waiting++;
            pthread_cond_wait(&p->cv_job, &p->mu);
            p->enc_waiting--;
        }
        if (p->failed || p->jcount == 0) {
            pthread_mutex_unlock(&p->mu);
            return NULL;
        }
        job j = p->jobs[p->jhead];
        p->jhead = (p->jhead + 1) % p->jn;
        p->jcount--;
        pthread_mutex_unlock(&p->mu);

        bk_err e = {0};
        int rc = job_write(p, &j, &e);

        pthread_mutex_lock(&p->mu);
        p->free_bufs[p->nfree++] = j.buf;
        ref_release_locked(j.ref);
        if (rc == 0)
            p->written++;
        else
            fail_locked(p, e.msg);
        pthread_cond_broadcast(&p->cv_buf);
        pthread_mutex_unlock(&p->mu);
    }
}

/* ---- set-up ------------------------------------------------------------- */

/* Threads run with every signal blocked: the caller's SIGINT handler then
 * runs on the caller's thread, and no write of ours fails with EINTR. */
static int thread_start(pthread_t *t, void *(*fn)(void *), void *arg)
{
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    int rc = pthread_create(t, NULL, fn, arg);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    return rc;
}

static int queues_alloc(bk_pipeline *p, bk_err *err)
{
    p->slots = calloc(p->qn, sizeof *p->slots);
    p->ahead = calloc(p->qn, sizeof *p->ahead);
    p->slot_fmax = calloc(p->qn, sizeof *p->slot_fmax);
    p->slot_seq = calloc(p->qn, sizeof *p->slot_seq);
    p->slot_text = calloc(p->qn, sizeof *p->slot_text);
    if (!p->slots || !p->ahead || !p->slot_fmax || !p->slot_seq || !p->slot_text)
        return bk_err_nomem(err, "the pipeline's buffers");
    for (size_t i = 0; i < p->qn; i++) {
        if (!(p->slots[i] = bk_snapshot_alloc(p->o.n_beads)))
            return bk_err_nomem(err, "the snapshots");
        if (!(p->ahead[i] = bk_render_ribbon_alloc(&p->ropts, err)))
            return -1;
    }
    return 0;
}

/* Buffers: one per encoder (as many as may run), as many queued as wake
 * them all (jobs_wake_due), one being drawn into, one spare so the
 * renderer rarely waits. */
static int buffers_alloc(bk_pipeline *p, bk_err *err)
{
    size_t n = 2 * (size_t)p->enc_max + JOBS_PER_WAKE + 1;
    p->jn = n;
    p->jobs = calloc(n, sizeof *p->jobs);
    p->free_bufs = calloc(n, sizeof *p->free_bufs);
    if (p->o.movie)
        p->movie_rgb = malloc((size_t)3 * (size_t)p->width * (size_t)p->height);
    if (!p->jobs || !p->free_bufs || (p->o.movie && !p->movie_rgb))
        return bk_err_nomem(err, "the pipeline's buffers");
    for (size_t i = 0; i < n; i++) {
        if (!(p->free_bufs[i] = bk_render_copy_alloc(p->width, p->height)))
            return bk_err_nomem(err, "the frame buffers");
        p->nfree++;
    }
    return 0;
}

/* The frames directory is made only once the render thread has its
 * context (start_rest), so a run that cannot render leaves no empty one;
 * what can be told before is told at the start. */
static int dir_check(const char *dir, bk_err *err)
{
    struct stat st;
    if (stat(dir, &st) == 0)
        return S_ISDIR(st.st_mode) ? 0 : bk_err_set(err, "frames directory %s: not a directory", dir);
    char parent[4096];   /* as long as the pipeline's own copy (opts_copy) */
    snprintf(parent, sizeof parent, "%s", dir);
    char *slash = strrchr(parent, '/');
    if (!slash)
        return 0;   /* in the working directory */
    if (slash == parent)
        slash[1] = '\0';   /* "/frames": in the root */
    else
        slash[0] = '\0';
    if (stat(parent, &st) != 0 || !S_ISDIR(st.st_mode))
        return bk_err_set(err, "frames directory %s: %s is not a directory", dir, parent);
    return 0;
}

static int dir_make(const char *dir, bk_err *err)
{
    if (mkdir(dir, 0777) != 0 && errno != EEXIST)
        return bk_err_set(err, "frames directory %s: %s", dir, strerror(errno));
    return dir_check(dir, err);
}

static int opts_copy(bk_pipeline *p, const bk_pipeline_opts *o, bk_err *err)
{
    p->o = *o;
    if (!o->render || (!o->frames_dir && !o->skip_png) || o->n_beads < 2)
        return bk_err_set(err, "pipeline: frames need render options, a frames_dir and "
                               "n_beads >= 2");
    if (o->skip_png && !o->movie)
        return bk_err_set(err, "pipeline: frames with neither PNG files nor a movie");
    if (o->frames_dir && strlen(o->frames_dir) >= sizeof p->dir)
        return bk_err_set(err, "pipeline: frames directory name too long");
    p->ropts = *o->render;
    snprintf(p->dir, sizeof p->dir, "%s", o->frames_dir ? o->frames_dir : "");
    snprintf(p->scene, sizeof p->scene, "%s", o->scene_name ? o->scene_name : "");
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    p->enc_auto = o->encoders <= 0;
    p->enc_max = p->enc_auto ? (int)(cores < 1 ? 1 : cores) : o->encoders;
    if (p->enc_max > MAX_ENCODERS)
        p->enc_max = MAX_ENCODERS;
    if (o->skip_png)
        p->enc_max = 0;
    p->qn = o->queue_len ? o->queue_len : 16;
    p->q_low = p->qn / 4;
    return 0;
}

/* Waits for the render thread to have its context (or to fail). */
static int render_wait_ready(bk_pipeline *p, bk_err *err)
{
    pthread_mutex_lock(&p->mu);
    while (!p->ready)
        pthread_cond_wait(&p->cv, &p->mu);
    int failed = p->failed;
    if (failed && err)
        *err = p->err;
    pthread_mutex_unlock(&p->mu);
    return failed ? -1 : 0;
}

/* The rest of the start, once the render thread has its context: the
 * buffers (of its frame size) and the encoders, then the render thread is
 * let begin. Run once, on the caller's thread; on failure every stage is
 * stopped and the error kept for every later call. */
static int start_rest(bk_pipeline *p, bk_err *err)
{
    if (p->started == 0) {
        bk_err e = {0};
        int rc = render_wait_ready(p, &e) != 0 || (!p->o.skip_png && dir_make(p->dir, &e) != 0) ||
                         buffers_alloc(p, &e) != 0
                     ? -1
                     : 0;
        int n_enc = p->enc_auto && p->enc_max > 0 ? 1 : p->enc_max;
        for (int i = 0; rc == 0 && i < n_enc; i++, p->n_enc++)
            if (thread_start(&p->enc_thr[i], encoder_main, p) != 0)
                rc = bk_err_set(&e, "pipeline: cannot start encoder thread %d", i + 1);
        if (rc == 0) {
            pthread_mutex_lock(&p->mu);
            p->nbufs = p->jn;   /* lets the render thread begin */
            pthread_cond_broadcast(&p->cv);
            pthread_mutex_unlock(&p->mu);
        } else {
            fail(p, e.msg);
            p->start_err = e;
        }
        p->started = rc == 0 ? 1 : -1;
    }
    if (p->started < 0 && err)
        *err = p->start_err;
    return p->started < 0 ? -1 : 0;
}

int bk_pipeline_ready(bk_pipeline *p, int wait, bk_err *err)
{
    if (!p->o.frames || p->started > 0)
        return 1;
    if (!wait && p->started == 0) {
        pthread_mutex_lock(&p->mu);
        int ready = p->ready;
        pthread_mutex_unlock(&p->mu);
        if (!ready)
            return 0;
    }
    return start_rest(p, err) == 0 ? 1 : -1;
}

bk_pipeline *bk_pipeline_start(const bk_pipeline_opts *o, bk_err *err)
{
    bk_pipeline *p = bk_calloc(1, sizeof *p, err, "the pipeline");
    if (!p)
        return NULL;
    pthread_mutex_init(&p->mu, NULL);
    pthread_cond_t *c[N_CONDS];
    conds_of(p, c);
    for (int i = 0; i < N_CONDS; i++)
        pthread_cond_init(c[i], NULL);
    if (!o->frames) {   /* nothing to build: no thread, no context */
        p->o = *o;
        return p;
    }
    /* frames.png_deflate = isal without ISA-L fails here, before any frame */
    if (!o->skip_png && !(p->png_desc = bk_png_deflate_describe(&o->png, err))) {
        bk_err_prefix(err, "frames.png_deflate");
        goto fail;
    }
    if (opts_copy(p, o, err) != 0 || (!o->skip_png && dir_check(p->dir, err) != 0) ||
        queues_alloc(p, err) != 0)
        goto fail;
    if (p->ropts.background_image[0] && bk_png_read(p->ropts.background_image, 1, &p->bg, err)) {
        bk_err_prefix(err, "render.background_image");
        goto fail;
    }
    if (thread_start(&p->render_thr, render_main, p) != 0) {
        bk_err_set(err, "pipeline: cannot start the render thread");
        goto fail;
    }
    p->render_started = 1;
    if (o->start_async || start_rest(p, err) == 0)
        return p;
fail:
    if (p->render_started && !p->failed)
        fail(p, err ? err->msg : "pipeline: start failed");
    bk_pipeline_free(p);
    return NULL;
}

/* ---- the simulation side ------------------------------------------------ */

int bk_pipeline_push(bk_pipeline *p, const bk_snapshot *s, bk_err *err)
{
    if (!p->o.frames)
        return 0;
    if (bk_pipeline_ready(p, 1, err) < 0)
        return -1;
    if (s->n_beads != p->o.n_beads)
        return bk_err_set(err, "pipeline: snapshot of %zu beads, expected %zu", s->n_beads,
                          p->o.n_beads);
    pthread_mutex_lock(&p->mu);
    /* A full ring is let drain to q_low before this thread goes on: the
     * render thread (the pipeline's slowest, which frees the slots) then
     * wakes it once per qn - q_low frames instead of at each. */
    if (p->count == p->qn)
        while (p->count > p->q_low && !p->failed && !interrupt_seen_locked(p))
            pthread_cond_wait(&p->cv_space, &p->mu);
    if (p->failed || interrupt_seen_locked(p)) {
        if (p->failed) {
            if (err)
                *err = p->err;
        } else {
            bk_err_set(err, "interrupted: frames stopped after %ld snapshots", p->pushed);
        }
        pthread_mutex_unlock(&p->mu);
        return -1;
    }
    size_t idx = (p->head + p->count) % p->qn;
    pthread_mutex_unlock(&p->mu);

    /* The slot is invisible to the renderer until count covers it. Its
     * ribbon and its frame's tEXt values are made here, beside the render
     * thread, the pipeline's slowest (this thread waits for room most of
     * the time); should the ribbon's building fail, the render thread
     * builds it, and reports what stops it. This thread is the one that
     * sets force_max_N (bk_pipeline_run_set). */
    bk_snapshot_copy(p->slots[idx], s);
    p->slot_fmax[idx] = p->o.force_max_N;
    bk_err quiet = {0};
    bk_render_ribbon_build(p->ahead[idx], p->slots[idx], p->slot_fmax[idx], &quiet);
    job_texts_make(&p->slot_text[idx], s);

    pthread_mutex_lock(&p->mu);
    p->slot_seq[idx] = ++p->pushed;
    p->count++;
    pthread_cond_broadcast(&p->cv_snap);
    pthread_mutex_unlock(&p->mu);
    return 0;
}

void bk_pipeline_run_set(bk_pipeline *p, double force_max_N, const bk_trace *run_trace)
{
    pthread_mutex_lock(&p->mu);   /* the render thread reads both under this lock */
    p->o.force_max_N = force_max_N;
    p->run_trace = run_trace;
    pthread_mutex_unlock(&p->mu);
}

static void threads_join(bk_pipeline *p)
{
    if (p->render_started)   /* the render thread waits for the rest of the start, or a failure */
        start_rest(p, NULL);
    pthread_mutex_lock(&p->mu);
    p->input_done = 1;
    wake_all_locked(p);
    pthread_mutex_unlock(&p->mu);
    if (p->render_started)
        pthread_join(p->render_thr, NULL);
    p->render_started = 0;
    pthread_mutex_lock(&p->mu);
    p->render_done = 1;   /* also when start() failed before the renderer ran */
    wake_all_locked(p);
    pthread_mutex_unlock(&p->mu);
    for (int i = 0; i < p->n_enc; i++)
        pthread_join(p->enc_thr[i], NULL);
    p->n_enc = 0;
    p->finished = 1;
}

int bk_pipeline_finish(bk_pipeline *p, bk_err *err)
{
    if (!p->o.frames)
        return 0;
    if (!p->finished)
        threads_join(p);
    if (p->failed) {
        if (err)
            *err = p->err;
        return -1;
    }
    if (p->interrupted)
        return bk_err_set(err, "interrupted: %zu frames written to %s", p->written, p->dir);
    return 0;
}

size_t bk_pipeline_frames_written(const bk_pipeline *p)
{
    pthread_mutex_lock((pthread_mutex_t *)&p->mu);
    size_t n = p->written;
    pthread_mutex_unlock((pthread_mutex_t *)&p->mu);
    return n;
}

const char *bk_pipeline_png_describe(const bk_pipeline *p)
{
    return p->png_desc;   /* set before start() returned */
}

const char *bk_pipeline_gl_describe(const bk_pipeline *p)
{
    return p->gl_desc;   /* written before start() returned, never after */
}

void bk_pipeline_free(bk_pipeline *p)
{
    if (!p)
        return;
    if (p->o.frames && !p->finished) {
        fail(p, "pipeline: freed before bk_pipeline_finish");
        threads_join(p);
    }
    for (size_t i = 0; p->slots && i < p->qn; i++)
        bk_snapshot_free(p->slots[i]);
    for (size_t i = 0; p->ahead && i < p->qn; i++)
        bk_render_ribbon_free(p->ahead[i]);
    free(p->slots);
    free(p->ahead);
    free(p->slot_fmax);
    free(p->slot_seq);
    free(p->slot_text);
    for (size_t i = 0; p->free_bufs && i < p->nfree; i++)
        bk_render_copy_free(p->free_bufs[i]);
    for (size_t i = 0; p->jobs && i < p->jcount; i++) {   /* drawn, never written (error) */
        bk_render_copy_free(p->jobs[(p->jhead + i) % p->jn].buf);
        ref_release_locked(p->jobs[(p->jhead + i) % p->jn].ref);
    }
    ref_release_locked(p->ref);
    free(p->free_bufs);
    free(p->movie_rgb);
    free(p->jobs);
    bk_image_free(&p->bg);
    pthread_mutex_destroy(&p->mu);
    pthread_cond_t *c[N_CONDS];
    conds_of(p, c);
    for (int i = 0; i < N_CONDS; i++)
        pthread_cond_destroy(c[i]);
    free(p);
}
