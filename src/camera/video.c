/* video: owns the FFmpeg side of camera/recording: opening a video file (or
 * a single JPEG image, which FFmpeg reads as a one-frame video), listing its
 * frames and their timestamps from the packets without decoding, and
 * decoding one frame to grey levels. See src/camera/rec_backend.h.
 *
 * Grey levels: for grey and YUV sources the luma plane is copied as it is
 * (no range or gamma conversion: the tracker needs a monotone brightness,
 * and copying keeps lossless codecs exact); other pixel formats (RGB,
 * palettes) go through libswscale to 8- or 16-bit grey.
 *
 * FFmpeg logs through av_log; its messages are kept (the last one per
 * thread) to be quoted in our errors, and never printed. */
#include "rec_backend.h"

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/imgutils.h>
#include <libavutil/pixdesc.h>
#include <libswscale/swscale.h>

#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "base/dl.h"

/* FFmpeg's libraries are loaded with dlopen on the first video, like the GL
 * back ends and cairo: linking libavcodec would map its ~140 dependencies
 * (librsvg, cairo, FreeType among them) into every buckle process. */
#define FF_LIB_NAME(lib, MAJOR) "lib" #lib ".so." AV_STRINGIFY(MAJOR)
#define FF_PACKAGE(lib, MAJOR) "lib" #lib AV_STRINGIFY(MAJOR)
#define FF_AVFORMAT(X) \
    X(avformat_open_input) X(avformat_find_stream_info) X(av_find_best_stream) X(av_read_frame) \
    X(av_seek_frame) X(avformat_close_input)
#define FF_AVCODEC(X) \
    X(avcodec_get_name) X(avcodec_descriptor_get) X(avcodec_alloc_context3) X(avcodec_parameters_to_context) \
    X(avcodec_open2) X(av_packet_unref) X(avcodec_flush_buffers) X(av_packet_alloc) X(avcodec_free_context) \
    X(av_packet_free) X(avcodec_receive_frame) X(avcodec_send_packet)
#define FF_AVUTIL(X) \
    X(av_fourcc_make_string) X(av_pix_fmt_desc_get) X(av_frame_alloc) X(av_frame_free) X(av_log_set_callback) \
    X(av_strerror) X(av_frame_unref)
#define FF_SWSCALE(X) X(sws_freeContext) X(sws_getCachedContext) X(sws_scale)

typedef struct ff_api {
#define FF_FIELD(name) __typeof__(name) *name;
    FF_AVUTIL(FF_FIELD) FF_SWSCALE(FF_FIELD) FF_AVCODEC(FF_FIELD) FF_AVFORMAT(FF_FIELD)
#undef FF_FIELD
} ff_api;
static ff_api ff;

#define FF_ENTRY(name) BK_DL_ENTRY(ff_api, name, #name),
static const bk_dl_entry ff_avutil[] = {FF_AVUTIL(FF_ENTRY)}, ff_swscale[] = {FF_SWSCALE(FF_ENTRY)},
                         ff_avcodec[] = {FF_AVCODEC(FF_ENTRY)}, ff_avformat[] = {FF_AVFORMAT(FF_ENTRY)};
#undef FF_ENTRY
#define FF_LIBRARY(lib, MAJOR, table) \
    {NULL, FF_LIB_NAME(lib, MAJOR), FF_PACKAGE(lib, MAJOR), NULL, table, sizeof table / sizeof *table, &ff, 0}
/* in the order they depend on each other */
static bk_dl_library ff_libs[] = {
    FF_LIBRARY(avutil, LIBAVUTIL_VERSION_MAJOR, ff_avutil),
    FF_LIBRARY(swscale, LIBSWSCALE_VERSION_MAJOR, ff_swscale),
    FF_LIBRARY(avcodec, LIBAVCODEC_VERSION_MAJOR, ff_avcodec),
    FF_LIBRARY(avformat, LIBAVFORMAT_VERSION_MAJOR, ff_avformat),
};

/* 0 when the libraries are there; else -1 with the reason. */
static int ff_ready(const char *path, bk_err *err)
{
    for (size_t i = 0; i < sizeof ff_libs / sizeof *ff_libs; i++)
        if (bk_dl_load(&ff_libs[i], err)) {
            bk_err_reclass(err, BK_ERR_INPUT);
            bk_err_prefix(err, "cannot read videos");
            return bk_err_prefix(err, path);
        }
    return 0;
}

typedef struct bk_video {
    bk_rec_file file;        /* first: a bk_video is a bk_rec_file */
    AVFormatContext *fmt;
    int si;                  /* the video stream's index */
    AVCodecContext *dec;
    AVPacket *pkt;
    AVFrame *frm;
    struct SwsContext *sws;
    uint8_t *grey;           /* swscale output (GRAY8 or GRAY16) */
    int intra_only;          /* every packet decodes on its own */
    int64_t *pts;            /* presentation timestamps, ascending (stream time base) */
    double *t_s;
    int have_pts;
    size_t next;             /* frame the decoder outputs next when reading on; (size_t)-1: unknown */
    int flushed;             /* end of file reached and the decoder drained */
} bk_video;

static _Thread_local char vid_last_log[256];

static void vid_log(void *avcl, int level, const char *fmt, va_list vl)
{
    (void)avcl;
    if (level > AV_LOG_ERROR)
        return;
    char buf[sizeof vid_last_log];
    vsnprintf(buf, sizeof buf, fmt, vl);
    size_t n = strlen(buf);
    while (n > 0 && (buf[n - 1] == '\n' || buf[n - 1] == ' '))
        buf[--n] = 0;
    if (n)
        memcpy(vid_last_log, buf, n + 1);
}

/* "reason" for an FFmpeg error code, with the decoder's last log line. */
static const char *vid_reason(int code, char *buf, size_t len)
{
    char e[AV_ERROR_MAX_STRING_SIZE];
    ff.av_strerror(code, e, sizeof e);
    if (vid_last_log[0])
        snprintf(buf, len, "%s (%s)", e, vid_last_log);
    else
        snprintf(buf, len, "%s", e);
    vid_last_log[0] = 0;
    return buf;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Opens the container and the decoder of its best video stream. */
static int vid_open_input(bk_video *v, bk_err *err)
{
    char why[400];
    int rc = ff.avformat_open_input(&v->fmt, v->file.path, NULL, NULL);
    if (rc < 0)
        return bk_err_input(err, "%s: not a readable video or image: %s", v->file.path,
                          vid_reason(rc, why, sizeof why));
    return 0;
}

static int vid_open_decoder(bk_video *v, bk_err *err)
{
    char why[400];
    int rc = ff.avformat_find_stream_info(v->fmt, NULL);
    if (rc < 0)
        return bk_err_input(err, "%s: cannot read the stream parameters: %s", v->file.path,
                          vid_reason(rc, why, sizeof why));
    const AVCodec *codec = NULL;
    v->si = ff.av_find_best_stream(v->fmt, AVMEDIA_TYPE_VIDEO, -1, -1, &codec, 0);
    if (v->si == AVERROR_STREAM_NOT_FOUND)
        return bk_err_input(err, "%s: no video stream", v->file.path);
    AVStream *st = v->fmt->streams[v->si >= 0 ? v->si : 0];
    const char *cname = ff.avcodec_get_name(st->codecpar->codec_id);
    if (v->si < 0 || !codec) {
        char tag[AV_FOURCC_MAX_STRING_SIZE] = "";
        if (st->codecpar->codec_tag)
            ff.av_fourcc_make_string(tag, st->codecpar->codec_tag);
        return bk_err_input(err, "%s: codec %s%s%s%s: this FFmpeg (libavcodec %s) has no decoder for"
                          " it; convert the file, e.g. to FFV1 or a TIFF stack", v->file.path, cname,
                          tag[0] ? " (fourcc " : "", tag, tag[0] ? ")" : "",
                          AV_STRINGIFY(LIBAVCODEC_VERSION));
    }
    snprintf(v->file.format, sizeof v->file.format, "%s, %s", v->fmt->iformat->name, cname);
    const AVCodecDescriptor *cd = ff.avcodec_descriptor_get(st->codecpar->codec_id);
    v->intra_only = cd && (cd->props & AV_CODEC_PROP_INTRA_ONLY);
    v->dec = ff.avcodec_alloc_context3(codec);
    if (!v->dec)
        return bk_err_nomem(err, v->file.path);
    rc = ff.avcodec_parameters_to_context(v->dec, st->codecpar);
    /* One thread: frames come out in order, and the machine is shared. Damage
     * is an error, not a concealed frame. */
    v->dec->thread_count = 1;
    v->dec->err_recognition |= AV_EF_EXPLODE | AV_EF_CRCCHECK;
    if (rc >= 0)
        rc = ff.avcodec_open2(v->dec, codec, NULL);
    if (rc < 0)
        return bk_err_input(err, "%s: cannot open the %s decoder: %s", v->file.path, cname,
                          vid_reason(rc, why, sizeof why));
    v->file.width = st->codecpar->width;
    v->file.height = st->codecpar->height;
    const AVPixFmtDescriptor *pd = ff.av_pix_fmt_desc_get((enum AVPixelFormat)st->codecpar->format);
    if (v->file.width <= 0 || v->file.height <= 0 || !pd)
        return bk_err_input(err, "%s: the video stream has no frame size or pixel format", v->file.path);
    int depth = pd->comp[0].depth;
    v->file.bits = depth > 8 && !(pd->flags & AV_PIX_FMT_FLAG_RGB) ? depth : depth > 8 ? 16 : 8;
    v->file.max = (1u << v->file.bits) - 1;
    return 0;
}

/* Reads every packet of the stream once for the count and the timestamps. */
static int vid_scan(bk_video *v, bk_err *err)
{
    size_t cap = 0;
    int all_pts = 1, rc;
    char why[400];
    while ((rc = ff.av_read_frame(v->fmt, v->pkt)) >= 0) {
        if (v->pkt->stream_index != v->si) {
            ff.av_packet_unref(v->pkt);
            continue;
        }
        if (v->pkt->flags & AV_PKT_FLAG_CORRUPT) {
            ff.av_packet_unref(v->pkt);
            return bk_err_input(err, "%s[%zu]: the frame's data is incomplete (a truncated file?)",
                              v->file.path, v->file.n);
        }
        if (v->file.n == cap) {
            cap = cap ? 2 * cap : 256;
            int64_t *p = realloc(v->pts, cap * sizeof *p);
            if (!p) {
                ff.av_packet_unref(v->pkt);
                return bk_err_nomem(err, v->file.path);
            }
            v->pts = p;
        }
        int64_t ts = v->pkt->pts != AV_NOPTS_VALUE ? v->pkt->pts : v->pkt->dts;
        all_pts &= ts != AV_NOPTS_VALUE;
        v->pts[v->file.n++] = ts;
        ff.av_packet_unref(v->pkt);
    }
    if (rc != AVERROR_EOF)
        return bk_err_input(err, "%s: read error after frame %zu: %s", v->file.path, v->file.n,
                          vid_reason(rc, why, sizeof why));
    if (v->file.n == 0)
        return bk_err_input(err, "%s: the video stream holds no frames", v->file.path);
    AVStream *st = v->fmt->streams[v->si];
    if (st->nb_frames > 0 && (uint64_t)st->nb_frames > v->file.n)
        return bk_err_input(err, "%s: the header lists %lld frames but the file holds %zu: a truncated"
                          " file? (frame %zu on are missing)", v->file.path, (long long)st->nb_frames,
                          v->file.n, v->file.n);
    v->have_pts = all_pts;
    if (all_pts) {
        qsort(v->pts, v->file.n, sizeof *v->pts, cmp_i64);
        for (size_t k = 1; k < v->file.n; k++)
            if (v->pts[k] == v->pts[k - 1])
                v->have_pts = 0; /* repeated timestamps: no use for times or seeking */
    }
    if (v->have_pts) {
        v->t_s = malloc(v->file.n * sizeof *v->t_s);
        if (!v->t_s)
            return bk_err_nomem(err, v->file.path);
        double tb = av_q2d(st->time_base);
        for (size_t k = 0; k < v->file.n; k++)
            v->t_s[k] = (double)v->pts[k] * tb;
        /* A container that states its length (the stream's, or the file's
         * when it holds only this stream) shows a cut-off end: Matroska
         * files just end early, with every packet left whole. */
        double dur = NAN, fd = INFINITY;
        if (st->duration != AV_NOPTS_VALUE && st->duration > 0)
            dur = (double)st->duration * tb;
        else if (v->fmt->nb_streams == 1 && v->fmt->duration != AV_NOPTS_VALUE &&
                 v->fmt->duration > 0)
            dur = (double)v->fmt->duration / AV_TIME_BASE;
        for (size_t k = 1; k < v->file.n; k++)
            fd = fmin(fd, v->t_s[k] - v->t_s[k - 1]);
        double start = st->start_time != AV_NOPTS_VALUE ? (double)st->start_time * tb
                                                        : v->t_s[0];
        double end = v->t_s[v->file.n - 1] - start + fd;
        if (isfinite(dur) && isfinite(fd) && end + 0.5 * fd < dur)
            return bk_err_input(err, "%s: the container says %.6g s long, but its frames end at %.6g s:"
                              " a truncated file? (frames from %zu on are missing)", v->file.path, dur,
                              end, v->file.n);
    }
    return 0;
}

/* To the keyframe at or before target (a timestamp): a seek, or, for the
 * first frame, when there are no timestamps or when the seek fails (some
 * demuxers cannot seek, e.g. a single image), reopening the file. */
static int vid_rewind(bk_video *v, int64_t target, bk_err *err)
{
    ff.avcodec_flush_buffers(v->dec);
    v->flushed = 0;
    v->next = (size_t)-1;
    if (v->have_pts && target != v->pts[0] &&
        ff.av_seek_frame(v->fmt, v->si, target, AVSEEK_FLAG_BACKWARD) >= 0)
        return 0;
    ff.avformat_close_input(&v->fmt);
    if (vid_open_input(v, err))
        return -1;
    v->next = 0;
    return 0;
}

static void vid_close(bk_rec_file *f);

static bk_rec_file *vid_open(const char *path, bk_err *err)
{
    if (ff_ready(path, err))
        return NULL;
    ff.av_log_set_callback(vid_log);
    bk_video *v = bk_calloc(1, sizeof *v, err, path);
    if (!v)
        return NULL;
    v->file.reader = &bk_rec_video;
    snprintf(v->file.path, sizeof v->file.path, "%s", path);
    v->pkt = ff.av_packet_alloc();
    v->frm = ff.av_frame_alloc();
    if (!v->pkt || !v->frm) {
        bk_err_nomem(err, path);
        vid_close(&v->file);
        return NULL;
    }
    if (vid_open_input(v, err) || vid_open_decoder(v, err) || vid_scan(v, err) ||
        vid_rewind(v, v->have_pts ? v->pts[0] : 0, err)) {
        vid_close(&v->file);
        return NULL;
    }
    v->file.t_s = v->have_pts ? v->t_s : NULL;
    return &v->file;
}

static void vid_close(bk_rec_file *f)
{
    bk_video *v = (bk_video *)f;
    if (!v)
        return;
    ff.avcodec_free_context(&v->dec);
    ff.avformat_close_input(&v->fmt);
    ff.av_packet_free(&v->pkt);
    ff.av_frame_free(&v->frm);
    ff.sws_freeContext(v->sws);
    free(v->grey);
    free(v->pts);
    free(v->t_s);
    free(v);
}

/* Index of timestamp ts among the frames, or (size_t)-1. */
static size_t vid_index_of(const bk_video *v, int64_t ts)
{
    size_t lo = 0, hi = v->file.n;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (v->pts[mid] < ts)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < v->file.n && v->pts[lo] == ts ? lo : (size_t)-1;
}

/* The decoded frame as grey levels. */
static int vid_convert(bk_video *v, size_t k, uint16_t *px, bk_err *err)
{
    AVFrame *f = v->frm;
    if (f->width != v->file.width || f->height != v->file.height)
        return bk_err_input(err, "%s[%zu]: the frame is %dx%d px, the stream %dx%d", v->file.path, k,
                          f->width, f->height, v->file.width, v->file.height);
    const AVPixFmtDescriptor *pd = ff.av_pix_fmt_desc_get((enum AVPixelFormat)f->format);
    if (!pd)
        return bk_err_input(err, "%s[%zu]: unknown pixel format", v->file.path, k);
    const AVComponentDescriptor *y = &pd->comp[0];
    int wide = y->depth > 8;
    int luma = !(pd->flags & (AV_PIX_FMT_FLAG_RGB | AV_PIX_FMT_FLAG_PAL | AV_PIX_FMT_FLAG_BITSTREAM |
                              AV_PIX_FMT_FLAG_FLOAT)) &&
               y->plane == 0 && y->offset == 0 && y->shift == 0 && y->step == (wide ? 2 : 1) &&
               y->depth == v->file.bits;
    size_t w = (size_t)v->file.width;
    if (luma) {
        int be = (pd->flags & AV_PIX_FMT_FLAG_BE) != 0;
        for (int r = 0; r < v->file.height; r++) {
            const uint8_t *s = f->data[0] + (ptrdiff_t)r * f->linesize[0];
            uint16_t *d = px + (size_t)r * w;
            if (!wide)
                for (size_t c = 0; c < w; c++)
                    d[c] = s[c];
            else
                for (size_t c = 0; c < w; c++)
                    d[c] = be ? (uint16_t)(s[2 * c] << 8 | s[2 * c + 1])
                              : (uint16_t)(s[2 * c + 1] << 8 | s[2 * c]);
        }
        return 0;
    }
    enum AVPixelFormat dst = v->file.bits > 8 ? AV_PIX_FMT_GRAY16 : AV_PIX_FMT_GRAY8;
    size_t bpp = v->file.bits > 8 ? 2 : 1;
    v->sws = ff.sws_getCachedContext(v->sws, f->width, f->height, (enum AVPixelFormat)f->format,
                                  v->file.width, v->file.height, dst, SWS_POINT | SWS_ACCURATE_RND |
                                  SWS_BITEXACT, NULL, NULL, NULL);
    if (!v->grey)
        v->grey = malloc(w * (size_t)v->file.height * bpp);
    if (!v->sws || !v->grey)
        return bk_err_input(err, "%s[%zu]: cannot convert pixel format %s to grey", v->file.path, k,
                          pd->name);
    uint8_t *dd[4] = {v->grey, NULL, NULL, NULL};
    int dl[4] = {(int)(w * bpp), 0, 0, 0};
    ff.sws_scale(v->sws, (const uint8_t *const *)f->data, f->linesize, 0, f->height, dd, dl);
    for (size_t i = 0; i < w * (size_t)v->file.height; i++)
        px[i] = bpp == 2 ? ((const uint16_t *)(const void *)v->grey)[i] : v->grey[i];
    return 0;
}

static int vid_read(bk_rec_file *f, size_t k, uint16_t *px, bk_err *err)
{
    bk_video *v = (bk_video *)f;
    char why[400];
    if (k >= v->file.n)
        return bk_err_input(err, "%s: no frame %zu (the file holds %zu)", v->file.path, k, v->file.n);
    /* Back, or (with timestamps, for a codec that needs its references)
     * far ahead: seek to the keyframe before k. */
    int behind = v->next == (size_t)-1 || k < v->next;
    int far = !behind && v->have_pts && !v->intra_only && k > v->next + 64;
    if ((behind || far) && vid_rewind(v, v->have_pts ? v->pts[k] : 0, err))
        return -1;
    for (;;) {
        int rc = ff.avcodec_receive_frame(v->dec, v->frm);
        if (rc == 0) {
            int64_t ts = v->frm->best_effort_timestamp;
            size_t idx = v->have_pts ? vid_index_of(v, ts) : v->next;
            if (idx == (size_t)-1)
                idx = v->next; /* a timestamp the packets did not carry: count on */
            if (idx == (size_t)-1) {
                ff.av_frame_unref(v->frm);
                return bk_err_input(err, "%s[%zu]: cannot place the decoded frame (timestamp %lld)",
                                  v->file.path, k, (long long)ts);
            }
            v->next = idx + 1;
            int bad = (v->frm->flags & AV_FRAME_FLAG_CORRUPT) || v->frm->decode_error_flags;
            if (idx == k && bad) {
                ff.av_frame_unref(v->frm);
                return bk_err_input(err, "%s[%zu]: the frame is damaged", v->file.path, k);
            }
            rc = idx == k ? vid_convert(v, k, px, err) : 0;
            ff.av_frame_unref(v->frm);
            if (idx == k || rc)
                return rc;
            if (idx > k)
                return bk_err_input(err, "%s[%zu]: decoding went past the frame", v->file.path, k);
            continue;
        }
        if (rc == AVERROR_EOF)
            return bk_err_input(err, "%s[%zu]: the file ends before this frame (truncated?)",
                              v->file.path, k);
        if (rc != AVERROR(EAGAIN))
            return bk_err_input(err, "%s[%zu]: cannot decode: %s", v->file.path, k,
                              vid_reason(rc, why, sizeof why));
        /* The decoder wants input. */
        if (v->flushed)
            return bk_err_input(err, "%s[%zu]: the file ends before this frame (truncated?)",
                              v->file.path, k);
        rc = ff.av_read_frame(v->fmt, v->pkt);
        if (rc == AVERROR_EOF) {
            v->flushed = 1;
            ff.avcodec_send_packet(v->dec, NULL);
            continue;
        }
        if (rc < 0)
            return bk_err_input(err, "%s[%zu]: read error: %s", v->file.path, k,
                              vid_reason(rc, why, sizeof why));
        if (v->pkt->stream_index != v->si) {
            ff.av_packet_unref(v->pkt);
            continue;
        }
        int64_t ts = v->pkt->pts != AV_NOPTS_VALUE ? v->pkt->pts : v->pkt->dts;
        size_t pidx = v->have_pts ? vid_index_of(v, ts) : (size_t)-1;
        /* Intra-only codecs: a frame before the wanted one is not decoded. */
        if (v->intra_only && v->have_pts && pidx != (size_t)-1 && pidx < k) {
            v->next = pidx + 1;
            ff.av_packet_unref(v->pkt);
            continue;
        }
        rc = ff.avcodec_send_packet(v->dec, v->pkt);
        ff.av_packet_unref(v->pkt);
        if (rc < 0 && rc != AVERROR(EAGAIN))
            return bk_err_input(err, "%s[%zu]: cannot decode: %s", v->file.path,
                              pidx != (size_t)-1 ? pidx : k, vid_reason(rc, why, sizeof why));
    }
}

const bk_rec_reader bk_rec_video = {"video", "frames", vid_open, vid_read, vid_close};
