/* pipeline: frames from a running simulation. The simulation thread pushes
 * snapshots into a bounded queue; a render thread, which owns the GL
 * context, draws them; encoder threads write them as PNG files
 * <frames_dir>/frame_00001.png, ... numbered in push order. Every queue is
 * bounded, so a slow stage holds back the ones before it (push blocks) and
 * memory stays fixed. Frame contents depend only on the snapshots, never on
 * thread timing.
 *
 * An error in any stage (GL, a failed write, ...) stops every stage: the
 * next push and bk_pipeline_finish() return -1 with that stage's message.
 * Files already written are whole (PNGs are written to .tmp and renamed).
 * On an interrupt (the caller's SIGINT flag) the frame in hand and every
 * frame already drawn are finished, then the pipeline stops.
 * With frames off nothing is created: no thread, no GL context, no font.
 * A movie stream gets every frame's raw RGB24 bytes in frame order from the
 * render thread (e.g. `ffmpeg -f rawvideo -pix_fmt rgb24 -s WxH -i -`); a
 * failed write (ffmpeg gone) stops the pipeline like any other error. */
#ifndef BK_APP_PIPELINE_H
#define BK_APP_PIPELINE_H

#include <signal.h>
#include <stddef.h>
#include <stdio.h>

#include "io/png.h"
#include "base/error.h"
#include "physics/snapshot.h"
#include "render/frame.h"
#include "render/gl.h"
#include "render/trace.h"

typedef struct bk_pipeline_opts {
    int frames;                    /* 0: frames off; push and finish do nothing */
    const char *frames_dir;        /* created if missing (its parent must exist) */
    size_t n_beads;                /* of every snapshot pushed */
    const bk_render_opts *render;  /* drawing options */
    double force_max_N;            /* the run's max |T|, for render.force_max = 0 (auto) */
    bk_png_write_opts png;         /* zlib level and filter */
    const char *scene_name;        /* tEXt "scene" of every frame */
    int encoders;                  /* PNG encoder threads; 0: auto, one more whenever every
                                      buffer waits to be encoded, up to the online cores */
    size_t queue_len;              /* snapshots waiting to be drawn (0: 16) */
    const bk_gl_backend *backend;  /* NULL: as render->backend says */
    volatile sig_atomic_t *interrupt;  /* set by the caller's SIGINT handler, or NULL */
    FILE *movie;                   /* or NULL: raw RGB24 frames, in order (an ffmpeg pipe) */
    int skip_png;                  /* 1: no PNG files (movie only); no encoder threads */
    int start_async;               /* 1: bk_pipeline_start returns as soon as the render thread
                                      runs; bk_pipeline_ready tells when it has its context */
} bk_pipeline_opts;

typedef struct bk_pipeline bk_pipeline;

/* Starts the threads; returns once the render thread has its context and
 * font, so setup errors (no GL, missing font) come back here, before any
 * simulation. With o->start_async it returns as soon as the render thread
 * runs (its context takes 60-130 ms, mostly loading libLLVM), and the
 * setup errors come from bk_pipeline_ready, the first push or finish. */
bk_pipeline *bk_pipeline_start(const bk_pipeline_opts *o, bk_err *err);

/* 1 once the render thread has its context (and the buffers and encoders
 * are in place), -1 with the setup error when it could not; with wait 0,
 * 0 while it is still making it. Always 1 with frames off. Caller's
 * thread only (the one that pushes). */
int bk_pipeline_ready(bk_pipeline *p, int wait, bk_err *err);

/* Queues a copy of s as the next frame; blocks while the queue is full.
 * -1 once the pipeline has stopped (error or interrupt), with the reason. */
int bk_pipeline_push(bk_pipeline *p, const bk_snapshot *s, bk_err *err);

/* What only the whole run tells, given after the pipeline started and
 * before the first push: the colour scale's |T| and the run's force
 * history for the live trace (sealed; NULL: the frames' own). */
void bk_pipeline_run_set(bk_pipeline *p, double force_max_N, const bk_trace *run_trace);

/* No more snapshots: drains every stage, joins every thread. 0, or -1 with
 * the first error (or the interrupt). */
int bk_pipeline_finish(bk_pipeline *p, bk_err *err);

/* Frees a finished pipeline (or stops and joins one that was not). */
void bk_pipeline_free(bk_pipeline *p);

/* The GL back end with its vendor and renderer strings (bk_gl_describe);
 * "" when frames are off. */
const char *bk_pipeline_gl_describe(const bk_pipeline *p);
/* The frame encoder's deflate engine ("igzip (ISA-L) level 1"), NULL without PNGs. */
const char *bk_pipeline_png_describe(const bk_pipeline *p);

/* Frames finished so far: PNG files written (or, movie only, frames piped). */
size_t bk_pipeline_frames_written(const bk_pipeline *p);

#endif
