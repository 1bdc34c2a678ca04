/* bench_frames: the frames pipeline of `buckle run paper-slow` at camera
 * size with every overlay on: finished PNG frames per second, the real-time
 * factor, the time of each stage alone (simulate, draw, read back, encode),
 * the run with frames off, and the cost of the live force trace. Medians,
 * with the other variants measured in the same call. */
#include "base/clock.h"
#include "bench_frames.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "base/outfile.h"
#include "app/run.h"
#include "app/scene.h"
#include "io/png.h"
#include "physics/sim.h"
#include "render/frame.h"
#include "render/gl.h"
#include "render/trace.h"
#include <unistd.h>

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    return v[n / 2];
}

static int load(bk_scene *s, int frames, int trace, bk_err *err)
{
    if (bk_scene_load(s, "paper-slow", err) < 0) return -1;
    /* the Table I run: to 33.3 s, 2000 frames at 60/s; every overlay on */
    const char *sets[] = {"protocol.t_end=33.3", "render.brackets=true"};
    for (size_t i = 0; i < 2; i++)
        if (bk_scene_set(s, sets[i], err) < 0) return -1;
    s->frames = frames;
    s->render.trace = trace;
    return bk_scene_validate(s, err);
}

static double time_run(const bk_scene *s, bk_err *err)
{
    char dir[] = "/tmp/buckle-bench-frames-XXXXXX";
    if (!mkdtemp(dir)) return -1;
    bk_run_opts ro = {.out_dir = dir, .quiet = 1};
    double t0 = bk_clock_s();
    int rc = bk_run_execute(s, &ro, err);
    double t = bk_clock_s() - t0;
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) return -1;
    return rc < 0 ? -1 : t;
}

/* zlib strategy x PNG filter on real frames (NS of them, kept from
 * stage_times), each variant encoding every frame in turn, interleaved:
 * median ms per frame and mean bytes. What the renderer uses is the first
 * row; the issue asked whether Z_RLE, Z_FILTERED or a filter beat it. */
enum { NS = 40 };
static uint8_t *sample_rgb[NS];
static int sample_w, sample_h, sample_level;

static void png_variants(void)
{
    static const struct { const char *name; int strategy, filter_none, filter; } v[] = {
        {"default strategy, filter none (the renderer's)", 0, 1, 0},
        {"Z_FILTERED, filter none", 1, 1, 0},
        {"Z_RLE, filter none", 3, 1, 0},
        {"default strategy, filter sub", 0, 0, 0x10},
        {"default strategy, filter up", 0, 0, 0x20},
        {"Z_RLE, filter up", 3, 0, 0x20},
        {"Z_FILTERED, filter paeth", 1, 0, 0x80},
        {"default strategy, adaptive filters", 0, 0, 0},
    };
    enum { NV = sizeof v / sizeof v[0] };
    static double t[NV][NS];
    double bytes[NV] = {0};
    char path[] = "/tmp/buckle-bench-variant.png";
    bk_err err;
    for (int i = 0; i < NS; i++)
        if (!sample_rgb[i]) return;   /* out of memory: no table */
    for (int i = 0; i < NS; i++)
        for (int k = 0; k < NV; k++) {
            bk_png_write_opts po = {.zlib_level = sample_level, .filter_none = v[k].filter_none,
                                    .filter = v[k].filter, .strategy = v[k].strategy};
            double t0 = bk_clock_s();
            if (bk_png_write_rgb(path, sample_rgb[i], sample_w, sample_h, (size_t)sample_w * 3, &po, NULL, 0, &err) < 0) {
                fprintf(stderr, "bench frames: %s\n", err.msg);
                return;
            }
            t[k][i] = 1e3 * (bk_clock_s() - t0);
            FILE *f = fopen(path, "rb");
            if (f) { fseek(f, 0, SEEK_END); bytes[k] += (double)ftell(f); fclose(f); }
        }
    remove(path);
    printf("\n| PNG encoding, zlib level %d (%d frames of the run) | ms per frame (median) | kB per frame |\n|---|---|---|\n",
           sample_level, NS);
    for (int k = 0; k < NV; k++)
        printf("| %s | %.3f | %.1f |\n", v[k].name, median(t[k], NS), bytes[k] / NS / 1e3);
}

/* cache: 0 every part drawn every frame, 1 the static layer with dirty
 * rows (the default), 2 the static layer copied whole (render.dirty = false).
 * Per-frame times of drawing, reading back and encoding, each alone, over
 * the snapshots of the run (n frames, evenly spread), as the pipeline does
 * them: RGBA read back as it comes, PNGs written against the static layer
 * (bk_png_ref; enc_ms), and for comparison the same frames through
 * libpng's whole-image path (whole_ms) with their mean sizes in kB.
 * backend NULL: render.backend decides. */
typedef struct stage_ms {
    double draw, read, enc, whole, enc_kB, whole_kB;
    double enc_zlib, enc_zlib_kB;   /* the same frames, rows reused, through zlib instead of igzip */
} stage_ms;

static double file_kB(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    fseek(f, 0, SEEK_END);
    double kB = (double)ftell(f) / 1e3;
    fclose(f);
    return kB;
}

/* The sealed history of the n frames' snapshots, as buckle run hands the
 * renderer the whole run's before the frames (the trace's fixed parts and
 * its settled curve then live in the static layer); NULL on failure. */
static bk_trace *run_history(const bk_scene *s, int n, bk_err *err)
{
    bk_model m;
    bk_protocol_params pp;
    double *r0;
    bk_integ_opts io;
    if (bk_run_setup(s, &m, &pp, &r0, &io, err) < 0) return NULL;
    bk_sim *sim = bk_sim_alloc(&m, &pp, r0, s->integ.method, &io, err);
    free(r0);
    bk_snapshot *sn = sim ? bk_snapshot_alloc(m.n_seg + 1) : NULL;
    bk_trace *t = sn ? bk_trace_alloc() : NULL;
    int rc = t ? 0 : -1;
    for (int i = 0; i < n && rc == 0; i++) {
        if (bk_sim_advance(sim, s->proto.t_end_s * (i + 1) / n, err) != BK_INTEG_OK) { rc = -1; break; }
        bk_sim_snapshot(sim, sn, 1, s->measure);
        if (bk_trace_push(t, sn) != 0) rc = bk_err_nomem(err, "bench frames: the run's history");
    }
    if (rc == 0) bk_trace_seal(t);
    else { bk_trace_free(t); t = NULL; }
    bk_snapshot_free(sn);
    bk_sim_free(sim);
    return t;
}

static int stage_times(const bk_scene *s, const bk_gl_backend *backend, int n, int cache, stage_ms *out,
                       bk_err *err)
{
    bk_trace *run = NULL;
    if (s->render.trace && !(run = run_history(s, n, err))) return -1;
    bk_model m;
    bk_protocol_params pp;
    double *r0;
    bk_integ_opts io;
    if (bk_run_setup(s, &m, &pp, &r0, &io, err) < 0) { bk_trace_free(run); return -1; }
    bk_sim *sim = bk_sim_alloc(&m, &pp, r0, s->integ.method, &io, err);
    free(r0);
    if (!sim) { bk_trace_free(run); return -1; }
    bk_render *r = bk_render_alloc(&s->render, backend, err);
    if (!r) { bk_sim_free(sim); bk_trace_free(run); return -1; }
    bk_render_trace_use(r, run);
    bk_render_cache_set(r, cache != 0);
    bk_render_dirty_set(r, cache == 1);
    int w = bk_render_width(r), h = bk_render_height(r);
    size_t bytes = (size_t)w * (size_t)h * 4;
    bk_render_copy *copy = bk_render_copy_alloc(w, h);
    uint8_t *layer = malloc(bytes), *rgba;
    bk_snapshot *sn = bk_snapshot_alloc(m.n_seg + 1);
    double *td = malloc((size_t)n * sizeof *td), *tr = malloc((size_t)n * sizeof *tr), *te = malloc((size_t)n * sizeof *te),
           *tw = malloc((size_t)n * sizeof *tw), *tz = malloc((size_t)n * sizeof *tz);
    char path[] = "/tmp/buckle-bench-frame.png";
    bk_png_write_opts po = {.zlib_level = (int)s->png_level, .filter_none = 1, .deflate = s->png_deflate,
                            .codes = s->png_codes};
    bk_png_write_opts pz = po;
    pz.deflate = BK_PNG_DEFLATE_ZLIB;
    bk_png_ref *ref = NULL, *ref_z = NULL;
    unsigned long ref_gen = 0;
    double kB_e = 0, kB_w = 0, kB_z = 0;
    int rc = copy && layer && sn && td && tr && te && tw && tz ? 0 : bk_err_nomem(err, "bench frames");
    for (int i = 0; i < n && rc == 0; i++) {
        if (bk_sim_advance(sim, s->proto.t_end_s * (i + 1) / n, err) != BK_INTEG_OK) { rc = -1; break; }
        bk_sim_snapshot(sim, sn, 1, s->measure);
        double t0 = bk_clock_s();
        if (bk_render_frame(r, sn, 0.08, err) < 0) { rc = -1; break; }
        double t1 = bk_clock_s();
        if (bk_render_copy_update(r, copy, err) < 0) { rc = -1; break; }
        rgba = copy->rgba;
        double t2 = bk_clock_s();
        unsigned long gen = bk_render_layer_generation(r);
        if (gen != ref_gen) {   /* as the pipeline: the layer's rows compressed once */
            bk_png_ref_free(ref);
            bk_png_ref_free(ref_z);
            ref = ref_z = NULL;
            ref_gen = gen;
            if (gen && (bk_render_layer_read_rgba_raw(r, layer, err) < 0 ||
                        !(ref = bk_png_ref_alloc(layer, w, h, &po, err)) ||
                        !(ref_z = bk_png_ref_alloc(layer, w, h, &pz, err)))) { rc = -1; break; }
        }
        double t3 = bk_clock_s();
        if (bk_png_write_rgbx_flipped_ref_rows(path, rgba, w, h, &po, ref, copy->gen == ref_gen ? copy->changed : NULL,
                                               NULL, 0, err) < 0) { rc = -1; break; }
        double t4 = bk_clock_s();
        kB_e += file_kB(path);
        double t5 = bk_clock_s();
        if (bk_png_write_rgbx_flipped(path, rgba, w, h, &po, NULL, 0, err) < 0) { rc = -1; break; }
        double t6 = bk_clock_s();
        kB_w += file_kB(path);
        double t7 = bk_clock_s();
        if (bk_png_write_rgbx_flipped_ref_rows(path, rgba, w, h, &pz, ref_z, copy->gen == ref_gen ? copy->changed : NULL,
                                               NULL, 0, err) < 0) { rc = -1; break; }
        tz[i] = 1e3 * (bk_clock_s() - t7);
        kB_z += file_kB(path);
        if (i % (n / NS) == 0 && i / (n / NS) < NS && !sample_rgb[i / (n / NS)]) {
            uint8_t *keep = malloc((size_t)w * (size_t)h * 3);
            if (keep) bk_gl_rgba_raw_to_rgb(rgba, keep, w, h);
            sample_rgb[i / (n / NS)] = keep;
            sample_w = w, sample_h = h, sample_level = po.zlib_level;
        }
        td[i] = 1e3 * (t1 - t0);
        tr[i] = 1e3 * (t2 - t1);
        te[i] = 1e3 * (t4 - t3);
        tw[i] = 1e3 * (t6 - t5);
    }
    remove(path);
    if (rc == 0)
        *out = (stage_ms){median(td, n), median(tr, n), median(te, n), median(tw, n), kB_e / n, kB_w / n,
                          median(tz, n), kB_z / n};
    bk_png_ref_free(ref);
    bk_png_ref_free(ref_z);
    free(td); free(tr); free(te); free(tw); free(tz); bk_render_copy_free(copy); free(layer);
    bk_snapshot_free(sn);
    bk_render_free(r);
    bk_sim_free(sim);
    bk_trace_free(run);
    return rc;
}

int bench_frames_run(void)
{
    bk_gl_raster_threads_default(); /* as buckle's main() does, before any thread */
    static bk_scene on, off, tr;
    bk_err err;
    if (load(&on, 1, 0, &err) < 0 || load(&off, 0, 0, &err) < 0 || load(&tr, 1, 1, &err) < 0) {
        fprintf(stderr, "bench frames: %s\n", err.msg);
        return 1;
    }
    enum { R = 5 };
    double t_on[R], t_off[R], t_tr[R];
    for (int k = 0; k < R; k++) { /* interleaved, so load drifts hit all three alike */
        t_on[k] = time_run(&on, &err);
        t_off[k] = time_run(&off, &err);
        t_tr[k] = time_run(&tr, &err);
        if (t_on[k] < 0 || t_off[k] < 0 || t_tr[k] < 0) { fprintf(stderr, "bench frames: %s\n", err.msg); return 1; }
    }
    double spread_on = 0;
    {
        double mn = t_on[0], mx = t_on[0];
        for (int k = 1; k < R; k++) { mn = fmin(mn, t_on[k]); mx = fmax(mx, t_on[k]); }
        spread_on = mx - mn;
    }
    double m_on = median(t_on, R), m_off = median(t_off, R), m_tr = median(t_tr, R);
    stage_ms st, tst, ust, wst, bst[2];
    static const bk_gl_backend *const backends[2] = {&bk_gl_backend_osmesa, &bk_gl_backend_egl_surfaceless};
    int bok[2];
    if (stage_times(&on, NULL, 400, 1, &st, &err) < 0 || stage_times(&tr, NULL, 400, 1, &tst, &err) < 0 ||
        stage_times(&on, NULL, 400, 0, &ust, &err) < 0 || stage_times(&on, NULL, 400, 2, &wst, &err) < 0) {
        fprintf(stderr, "bench frames: %s\n", err.msg);
        return 1;
    }
    for (int b = 0; b < 2; b++) {
        bk_err be = {0};
        bok[b] = stage_times(&on, backends[b], 200, 1, &bst[b], &be) == 0;
    }
    double draw = st.draw, readb = st.read, enc = st.enc;
    const double frames = 1999.0; /* 0 .. 33.3 s at 60/s */
    double fps = frames / m_on, sim_ms = 1e3 * m_off / frames;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int n_enc = on.encoders > 0 ? (int)on.encoders : (int)(cores < 1 ? 1 : cores);
    double slowest = fmax(fmax(draw + readb, enc / (double)n_enc), sim_ms);
    printf("\n## Frames: paper-slow to 33.3 s at 586 x 278 px, every overlay on (median of %d)\n\n", R);
    printf("| run | wall median (s) | frames/s | real-time factor |\n|---|---|---|---|\n");
    bk_png_write_opts eo = {.zlib_level = (int)on.png_level, .deflate = on.png_deflate, .codes = on.png_codes};
    bk_err ee = {0};
    const char *engine = bk_png_deflate_describe(&eo, &ee);
    printf("| frames on (PNG by %s, encoders %s) | %.2f (spread %.2f) | %.0f | %.1f |\n", engine ? engine : ee.msg,
           on.encoders > 0 ? "fixed" : "auto", m_on, spread_on, fps, 33.3 / m_on);
    printf("| frames off (physics and CSV only) | %.3f | - | %.0f |\n", m_off, 33.3 / m_off);
    printf("| frames on + live force trace | %.2f | %.0f | %.1f (trace costs %+.0f %%) |\n", m_tr, frames / m_tr,
           33.3 / m_tr, 100.0 * (m_tr / m_on - 1.0));
    printf("\n| stage alone | ms per frame | share of the sum |\n|---|---|---|\n");
    double sum = draw + readb + enc + sim_ms;
    printf("| simulate (+ CSV) | %.3f | %.0f %% |\n| draw | %.3f | %.0f %% |\n| read back (llvmpipe rasterizes here) | %.3f | %.0f %% |\n"
           "| PNG encode, static rows reused | %.3f | %.0f %% |\n",
           sim_ms, 100 * sim_ms / sum, draw, 100 * draw / sum, readb, 100 * readb / sum, enc, 100 * enc / sum);
    printf("\nPNG encoding of the same frames: %.3f ms and %.1f kB with the static layer's rows reused, %.3f ms and "
           "%.1f kB through libpng whole (%+.0f %% time, %+.0f %% size).\n", st.enc, st.enc_kB, st.whole, st.whole_kB,
           100.0 * (st.enc / st.whole - 1.0), 100.0 * (st.enc_kB / st.whole_kB - 1.0));
    {
        bk_png_write_opts po = {.zlib_level = (int)on.png_level, .deflate = on.png_deflate, .codes = on.png_codes};
        bk_err de = {0};
        const char *eng = bk_png_deflate_describe(&po, &de);
        printf("\n| frame encoder, rows reused (400 frames) | ms per frame (median) | kB per frame | time vs zlib |\n"
               "|---|---|---|---|\n| zlib level %ld | %.3f | %.1f | 1 |\n| %s (frames.png_deflate = %s) | %.3f | %.1f | %.2f |\n",
               on.png_level, st.enc_zlib, st.enc_zlib_kB, eng ? eng : de.msg,
               on.png_deflate == BK_PNG_DEFLATE_ISAL ? "isal" : on.png_deflate == BK_PNG_DEFLATE_ZLIB ? "zlib" : "auto",
               st.enc, st.enc_kB, st.enc / st.enc_zlib);
    }
    printf("\n| back end (stages alone, 200 frames) | draw (ms) | read back (ms) | PNG encode (ms) | render stage frames/s |\n"
           "|---|---|---|---|---|\n");
    for (int b = 0; b < 2; b++) {
        if (!bok[b]) { printf("| %s | - | - | - | not available here |\n", backends[b]->name); continue; }
        printf("| %s | %.3f | %.3f | %.3f | %.0f |\n", backends[b]->name, bst[b].draw, bst[b].read, bst[b].enc,
               1e3 / (bst[b].draw + bst[b].read));
    }
    printf("\nWithout the static layer (every part drawn every frame): draw %.3f ms, read back %.3f ms per frame, "
           "against %.3f and %.3f with it (%+.0f %% for the render stage).\n", ust.draw, ust.read, draw, readb,
           100.0 * ((draw + readb) / (ust.draw + ust.read) - 1.0));
    printf("\nWith the static layer copied whole (render.dirty = false): draw %.3f ms, read back %.3f ms, PNG encode "
           "%.3f ms per frame, against %.3f, %.3f and %.3f with dirty rows (%+.0f %% for the three).\n", wst.draw,
           wst.read, wst.enc, draw, readb, enc, 100.0 * ((draw + readb + enc) / (wst.draw + wst.read + wst.enc) - 1.0));
    double tdraw = tst.draw, treadb = tst.read;
    png_variants();
    for (int i = 0; i < NS; i++) { free(sample_rgb[i]); sample_rgb[i] = NULL; }
    printf("\nRender stage alone (draw + read back) with the live force trace: %.3f ms against %.3f ms "
           "without (%+.0f %%).\n", tdraw + treadb, draw + readb, 100.0 * ((tdraw + treadb) / (draw + readb) - 1.0));
    printf("\nThe pipeline's frame time %.3f ms is %.2fx the slowest stage per frame (%.3f ms; encoding is split "
           "over the encoders).\n", 1e3 * m_on / frames, 1e3 * m_on / frames / slowest, slowest);
    bk_outfile o;
    if (bk_mkdir_p("out/bench", &err) < 0 || bk_outfile_open(&o, "out/bench", "frames.csv", &err) < 0) {
        fprintf(stderr, "bench frames: %s\n", err.msg);
        return 1;
    }
    fprintf(o.f, "quantity,value,unit\nwall_frames_on,%.6g,s\nwall_frames_off,%.6g,s\nwall_frames_trace,%.6g,s\n"
            "frames_per_s,%.6g,1/s\nrealtime_factor,%.6g,1\ndraw,%.6g,ms\nreadback,%.6g,ms\nencode,%.6g,ms\n"
            "simulate,%.6g,ms\ntrace_overhead,%.6g,1\nrender_stage_trace_overhead,%.6g,1\n",
            m_on, m_off, m_tr, fps, 33.3 / m_on, draw, readb, enc, sim_ms, m_tr / m_on - 1.0,
            (tdraw + treadb) / (draw + readb) - 1.0);
    if (bk_outfile_close(&o, &err) < 0) { fprintf(stderr, "bench frames: %s\n", err.msg); return 1; }
    return 0;
}
