/* recording: owns what `--camera` names: telling a folder, a TIFF, an image
 * and a video apart, the natural order of a folder, the frame times (times
 * file, camera.fps or the video's own), the frame selection, the checks made
 * before any frame is decoded, and reading frame k as a bk_frame. The file
 * formats themselves are in video.c (FFmpeg), tiff.c (libtiff) and
 * io/png.c (libpng). See include/camera/recording.h. */
#include "camera/recording.h"
#include "base/warn.h"
#include "io/png.h"
#include "base/option.h"
#include "rec_backend.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

typedef enum { REC_PNG, REC_TIFF, REC_JPEG, REC_VIDEO } rec_kind;
static const char *const kind_name[] = {"PNG", "TIFF", "JPEG", "video"};

struct bk_recording {
    char path[1024];
    int folder;              /* a folder of images (else one file) */
    rec_kind kind;           /* of the file, or of the folder's images */
    size_t n_all;            /* frames in the recording */
    char **files;            /* folder: n_all paths in natural order */
    bk_rec_file *file;       /* a video, a single JPEG or a TIFF file; NULL for PNGs */
    size_t n;                /* selected frames */
    size_t *index;           /* selected -> recording frame */
    double *t_s;             /* selected times (s) */
    int width, height, bits;
    unsigned max;
    size_t max_pixels; /* camera.max_pixels */
    char time_source[300];
    char describe[600];
    char *warn;              /* "" or lines */
    char name[1100];         /* bk_recording_frame_name's buffer */
};

void bk_frame_free(bk_frame *f)
{
    if (!f)
        return;
    free(f->px);
    memset(f, 0, sizeof *f);
}

int bk_frame_to_image(const bk_frame *f, bk_image *img, bk_err *err)
{
    memset(img, 0, sizeof *img);
    size_t np = (size_t)f->width * (size_t)f->height;
    if (!f->px || np == 0 || f->max == 0)
        return bk_err_input(err, "empty frame");
    img->lum = malloc(np * sizeof *img->lum);
    if (!img->lum)
        return bk_err_nomem(err, "a frame");
    img->width = f->width;
    img->height = f->height;
    for (size_t i = 0; i < np; i++)
        img->lum[i] = (float)((double)f->px[i] / (double)f->max);
    return 0;
}

void bk_camera_select_all(bk_camera_select *s)
{
    s->from_s = -INFINITY;
    s->to_s = INFINITY;
    s->every = 1;
}

int bk_camera_select_arg(bk_camera_select *s, const char *flag, const char *value, bk_err *err)
{
    if (strcmp(flag, "--every") == 0) {
        char *end;
        errno = 0;
        long k = strtol(value, &end, 10);
        if (end == value || *end || errno || k < 1)
            return bk_err_input(err, "--every: expected a whole number >= 1, got \"%s\"", value);
        s->every = k;
        return 0;
    }
    double *t = strcmp(flag, "--from") == 0 ? &s->from_s : strcmp(flag, "--to") == 0 ? &s->to_s
                                                                                      : NULL;
    if (!t)
        return bk_err_input(err, "%s: not a selection flag (--from, --to, --every)", flag);
    if (bk_unit_parse(value, "s", t, err) < 0) {
        bk_err_prefix(err, flag);
        return bk_err_reclass(err, BK_ERR_INPUT);
    }
    return 0;
}

/* ---- natural order ---- */

int bk_natural_cmp(const char *a, const char *b)
{
    const unsigned char *p = (const unsigned char *)a, *q = (const unsigned char *)b;
    int zeros = 0; /* tie-break: fewer leading zeros first */
    while (*p && *q) {
        if (isdigit(*p) && isdigit(*q)) {
            const unsigned char *p0 = p, *q0 = q;
            while (*p == '0')
                p++;
            while (*q == '0')
                q++;
            if (!zeros)
                zeros = (int)(p - p0) - (int)(q - q0);
            const unsigned char *ps = p, *qs = q;
            while (isdigit(*p))
                p++;
            while (isdigit(*q))
                q++;
            size_t lp = (size_t)(p - ps), lq = (size_t)(q - qs);
            if (lp != lq)
                return lp < lq ? -1 : 1;
            int c = memcmp(ps, qs, lp);
            if (c)
                return c;
            (void)p0;
            (void)q0;
            continue;
        }
        if (*p != *q)
            return *p < *q ? -1 : 1;
        p++;
        q++;
    }
    if (*p || *q)
        return *p ? 1 : -1;
    return zeros;
}

static int cmp_natural_ptr(const void *a, const void *b)
{
    return bk_natural_cmp(*(char *const *)a, *(char *const *)b);
}

/* ---- kinds and headers ---- */

static int ends_with(const char *s, const char *suf)
{
    size_t n = strlen(s), m = strlen(suf);
    return n > m && strcasecmp(s + n - m, suf) == 0;
}

/* Kind of an image file by its name; -1 if not an image. */
static int image_kind(const char *name)
{
    if (ends_with(name, ".png"))
        return REC_PNG;
    if (ends_with(name, ".tif") || ends_with(name, ".tiff"))
        return REC_TIFF;
    if (ends_with(name, ".jpg") || ends_with(name, ".jpeg"))
        return REC_JPEG;
    return -1;
}

/* Width, height and bit depth from a PNG's IHDR chunk, without decoding. */
static int png_header(const char *path, int *w, int *h, int *bits, bk_err *err)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return bk_err_input(err, "%s: cannot open: %s", path, strerror(errno));
    unsigned char b[26];
    size_t got = fread(b, 1, sizeof b, f);
    fclose(f);
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (got < sizeof b || memcmp(b, sig, 8) != 0 || memcmp(b + 12, "IHDR", 4) != 0)
        return bk_err_input(err, "%s: not a PNG file", path);
    *w = (int)((unsigned)b[16] << 24 | (unsigned)b[17] << 16 | (unsigned)b[18] << 8 | b[19]);
    *h = (int)((unsigned)b[20] << 24 | (unsigned)b[21] << 16 | (unsigned)b[22] << 8 | b[23]);
    *bits = b[24] == 16 ? 16 : 8; /* palettes and 1-4 bit grey are read as 8-bit */
    if (*w <= 0 || *h <= 0)
        return bk_err_input(err, "%s: bad PNG size", path);
    return 0;
}

/* Width, height and precision from a JPEG's start-of-frame marker. */
static int jpeg_header(const char *path, int *w, int *h, int *bits, bk_err *err)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return bk_err_input(err, "%s: cannot open: %s", path, strerror(errno));
    int rc = -1;
    if (fgetc(f) == 0xFF && fgetc(f) == 0xD8) {
        for (;;) {
            int c = fgetc(f);
            while (c == 0xFF)
                c = fgetc(f);
            if (c == EOF || c == 0xD9 || c == 0xDA)
                break;
            int hi = fgetc(f), lo = fgetc(f);
            if (hi == EOF || lo == EOF)
                break;
            long len = hi << 8 | lo;
            /* SOF0..SOF15 except DHT (C4), JPG (C8) and DAC (CC). */
            if (c >= 0xC0 && c <= 0xCF && c != 0xC4 && c != 0xC8 && c != 0xCC) {
                unsigned char s[5];
                if (fread(s, 1, 5, f) == 5) {
                    *bits = s[0] > 8 ? 16 : 8;
                    *h = s[1] << 8 | s[2];
                    *w = s[3] << 8 | s[4];
                    rc = *w > 0 && *h > 0 ? 0 : -1;
                }
                break;
            }
            if (len < 2 || fseek(f, len - 2, SEEK_CUR) != 0)
                break;
        }
    }
    fclose(f);
    return rc ? bk_err_input(err, "%s: not a JPEG file, or no frame header", path) : 0;
}

/* One image file of a folder: its size and depth; for a TIFF the full page
 * check of tiff.c. */
static int image_header(rec_kind kind, const char *path, int *w, int *h, int *bits, bk_err *err)
{
    if (kind == REC_PNG)
        return png_header(path, w, h, bits, err);
    if (kind == REC_JPEG)
        return jpeg_header(path, w, h, bits, err);
    bk_rec_file *t = bk_rec_tiff.open(path, err);
    if (!t)
        return -1;
    *w = t->width;
    *h = t->height;
    *bits = t->bits;
    size_t n = t->n;
    bk_rec_tiff.close(t);
    if (n != 1)
        return bk_err_input(err, "%s: holds %zu pages; in a folder each TIFF is one frame (give a"
                          " multi-page TIFF as --camera FILE)", path, n);
    return 0;
}

/* ---- folders ---- */

static char *path_join(const char *dir, const char *name)
{
    size_t n = strlen(dir) + strlen(name) + 2;
    char *p = malloc(n);
    if (p)
        snprintf(p, n, "%s/%s", dir, name);
    return p;
}

static int rec_list_folder(bk_recording *r, bk_err *err)
{
    DIR *d = opendir(r->path);
    if (!d)
        return bk_err_input(err, "%s: cannot open the folder: %s", r->path, strerror(errno));
    size_t cap = 0;
    int kind = -1, rc = 0;
    const char *first_of_kind = NULL;
    struct dirent *e;
    while (rc == 0 && (e = readdir(d)) != NULL) {
        int k = e->d_name[0] == '.' ? -1 : image_kind(e->d_name);
        if (k < 0)
            continue;
        if (kind >= 0 && k != kind) {
            rc = bk_err_input(err, "%s: holds both %s (%s) and %s (%s) images; a recording is one"
                            " kind", r->path, kind_name[kind], first_of_kind, kind_name[k],
                            e->d_name);
            break;
        }
        if (r->n_all == cap) {
            cap = cap ? 2 * cap : 64;
            char **p = realloc(r->files, cap * sizeof *p);
            if (!p) {
                rc = bk_err_nomem(err, r->path);
                break;
            }
            r->files = p;
        }
        if (!(r->files[r->n_all] = path_join(r->path, e->d_name))) {
            rc = bk_err_nomem(err, r->path);
            break;
        }
        if (kind < 0)
            first_of_kind = strrchr(r->files[r->n_all], '/') + 1;
        kind = k;
        r->n_all++;
    }
    closedir(d);
    if (rc)
        return -1;
    if (r->n_all == 0)
        return bk_err_input(err, "%s: no PNG, TIFF or JPEG images in the folder", r->path);
    r->kind = (rec_kind)kind;
    if (r->n_all > 1) /* qsort(NULL, 0, ...) is undefined */
        qsort(r->files, r->n_all, sizeof *r->files, cmp_natural_ptr);
    /* Every image the same size, checked from the headers. */
    for (size_t i = 0; i < r->n_all; i++) {
        int w, h, bits;
        if (image_header(r->kind, r->files[i], &w, &h, &bits, err))
            return -1;
        if (i == 0) {
            r->width = w;
            r->height = h;
            r->bits = bits;
        } else if (w != r->width || h != r->height) {
            return bk_err_input(err, "%s: %dx%d px, but the first frame (%s) is %dx%d px; all"
                              " frames of a recording must have one size", r->files[i], w, h,
                              r->files[0], r->width, r->height);
        } else if (bits != r->bits) {
            return bk_err_input(err, "%s: %d-bit, but the first frame (%s) is %d-bit", r->files[i],
                              bits, r->files[0], r->bits);
        }
    }
    r->max = (1u << r->bits) - 1;
    return 0;
}

/* ---- times ---- */

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = 0;
    return s;
}

/* Recording frame named by a times row, or (size_t)-1. In a folder: a file
 * name with or without its extension; else a 0-based frame number. */
static size_t rec_find_frame(const bk_recording *r, const char *name)
{
    if (!r->folder) {
        char *end;
        errno = 0;
        unsigned long long k = strtoull(name, &end, 10);
        if (end == name || *end || errno || name[0] == '-' || k >= r->n_all)
            return (size_t)-1;
        return (size_t)k;
    }
    size_t ln = strlen(name);
    for (size_t i = 0; i < r->n_all; i++) {
        const char *base = strrchr(r->files[i], '/') + 1;
        const char *dot = strrchr(base, '.');
        size_t stem = dot ? (size_t)(dot - base) : strlen(base);
        if (strcmp(base, name) == 0 || (ln == stem && strncmp(base, name, stem) == 0))
            return i;
    }
    return (size_t)-1;
}

static const char *rec_base(const bk_recording *r, size_t i, char *buf, size_t len)
{
    if (r->folder)
        return strrchr(r->files[i], '/') + 1;
    snprintf(buf, len, "%zu", i);
    return buf;
}

static int rec_warn(bk_recording *r, const char *line)
{
    size_t have = r->warn ? strlen(r->warn) : 0, add = strlen(line) + 2;
    char *w = realloc(r->warn, have + add);
    if (!w)
        return -1;
    snprintf(w + have, add, "%s\n", line);
    r->warn = w;
    return 0;
}

/* Reads a times file into (order, t) over the recording's frames: named
 * rows select and order; bare rows time every frame in order. */
static int rec_read_times(bk_recording *r, const char *tpath, int strict, size_t **order,
                          double **times, size_t *n_out, bk_err *err)
{
    FILE *fp = fopen(tpath, "r");
    if (!fp)
        return bk_err_input(err, "%s: cannot open the times file: %s", tpath, strerror(errno));
    size_t cap = 0, n = 0, n_named = 0, n_bare = 0;
    size_t *ord = NULL;
    double *t = NULL;
    unsigned char *seen = calloc(r->n_all, 1);
    char buf[2048];
    int line = 0, rc = seen ? 0 : bk_err_nomem(err, tpath), content = 0;
    while (rc == 0 && fgets(buf, sizeof buf, fp)) {
        line++;
        if (!strchr(buf, '\n') && !feof(fp)) {
            rc = bk_err_input(err, "%s:%d: line too long", tpath, line);
            break;
        }
        char *s = trim(buf);
        if (!*s || *s == '#')
            continue;
        content++;
        char *comma = strrchr(s, ','), *num = s, *name = NULL;
        if (comma) {
            *comma = 0;
            name = trim(s);
            num = trim(comma + 1);
        }
        char *end;
        double v = strtod(num, &end);
        int numeric = end != num && !*trim(end);
        if (!numeric && content == 1 && !(name && rec_find_frame(r, name) != (size_t)-1))
            continue; /* the header: only the first row, and not one naming a frame */
        if (!numeric || !isfinite(v)) {
            rc = bk_err_input(err, "%s:%d: the time \"%s\" is not a number (rows are frame,t_s or"
                            " t_s, in s)", tpath, line, num);
            break;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 256;
            size_t *o2 = realloc(ord, cap * sizeof *o2);
            double *t2 = o2 ? realloc(t, cap * sizeof *t2) : NULL;
            if (o2)
                ord = o2;
            if (t2)
                t = t2;
            if (!o2 || !t2) {
                rc = bk_err_nomem(err, tpath);
                break;
            }
        }
        if (name) {
            size_t k = rec_find_frame(r, name);
            if (k == (size_t)-1)
                rc = r->folder ? bk_err_input(err, "%s:%d: frame %s: no such image in %s", tpath,
                                            line, name, r->path)
                               : bk_err_input(err, "%s:%d: frame \"%s\": not a frame number of %s"
                                            " (0..%zu)", tpath, line, name, r->path,
                                            r->n_all - 1);
            else if (seen[k])
                rc = bk_err_input(err, "%s:%d: frame %s is listed twice", tpath, line, name);
            else {
                seen[k] = 1;
                ord[n] = k;
                t[n++] = v;
                n_named++;
            }
        } else {
            ord[n] = n_bare;
            t[n++] = v;
            n_bare++;
        }
    }
    fclose(fp);
    if (rc == 0 && n_named && n_bare)
        rc = bk_err_input(err, "%s: mixes frame,t_s rows and bare t_s rows", tpath);
    if (rc == 0 && n == 0)
        rc = bk_err_input(err, "%s: no times in the file", tpath);
    if (rc == 0 && n_bare && n_bare != r->n_all)
        rc = bk_err_input(err, "%s: %zu times for the %zu frames of %s (one bare time per frame,"
                        " or frame,t_s rows)", tpath, n_bare, r->n_all, r->path);
    if (rc == 0 && n_named && n_named < r->n_all) {
        /* Never silently: name the frames the times file leaves out. */
        char msg[900], nb[32];
        int len = snprintf(msg, sizeof msg, "%s lists %zu of the %zu frames of %s; %zu left out:",
                           tpath, n_named, r->n_all, r->path, r->n_all - n_named);
        size_t shown = 0;
        for (size_t i = 0; i < r->n_all && len < (int)sizeof msg; i++) {
            if (seen[i])
                continue;
            if (shown++ == 5) {
                len += snprintf(msg + len, sizeof msg - (size_t)len, " ...");
                break;
            }
            len += snprintf(msg + len, sizeof msg - (size_t)len, " %s", rec_base(r, i, nb,
                                                                                  sizeof nb));
        }
        if (strict)
            rc = bk_err_input(err, "%s (camera.strict)", msg);
        else if (rec_warn(r, msg))
            rc = bk_err_nomem(err, tpath);
        else
            bk_warn("%s", msg);
    }
    free(seen);
    if (rc) {
        free(ord);
        free(t);
        return -1;
    }
    *order = ord;
    *times = t;
    *n_out = n;
    return 0;
}

/* The times file to use: camera.times_file (relative to the folder, or to
 * a file's own folder), else DIR/times.csv for a folder; NULL for none. */
static char *rec_times_path(const bk_recording *r, const bk_camera_calib *c)
{
    struct stat st;
    if (c->times_file[0]) {
        if (c->times_file[0] == '/')
            return strdup(c->times_file);
        if (r->folder)
            return path_join(r->path, c->times_file);
        char dir[1024];
        snprintf(dir, sizeof dir, "%s", r->path);
        char *slash = strrchr(dir, '/');
        if (!slash)
            return strdup(c->times_file);
        *slash = 0;
        return path_join(dir, c->times_file);
    }
    if (!r->folder)
        return NULL;
    char *p = path_join(r->path, "times.csv");
    if (p && stat(p, &st) != 0) {
        free(p);
        p = NULL;
    }
    return p;
}

static int rec_times(bk_recording *r, const bk_camera_calib *c, const bk_camera_select *sel,
                     bk_err *err)
{
    size_t *ord = NULL, n = 0;
    double *t = NULL;
    char *tpath = rec_times_path(r, c);
    int rc = 0;
    if (tpath) {
        rc = rec_read_times(r, tpath, c->strict, &ord, &t, &n, err);
        snprintf(r->time_source, sizeof r->time_source, "times from %s", tpath);
        free(tpath);
        if (rc)
            return -1;
    } else {
        const double *own = r->file ? r->file->t_s : NULL;
        n = r->n_all;
        ord = malloc(n * sizeof *ord);
        t = malloc(n * sizeof *t);
        if (!ord || !t) {
            free(ord);
            free(t);
            return bk_err_nomem(err, r->path);
        }
        if (c->fps > 0)
            snprintf(r->time_source, sizeof r->time_source, "times from camera.fps = %g/s",
                     c->fps);
        else if (own)
            snprintf(r->time_source, sizeof r->time_source, "times from the video's timestamps");
        else if (n == 1)
            snprintf(r->time_source, sizeof r->time_source, "one frame at t = 0");
        else
            rc = bk_err_input(err, "%s: no frame times: give a times file (camera.times_file%s) or"
                            " a frame rate (camera.fps)", r->path,
                            r->folder ? ", or times.csv in the folder" : "");
        for (size_t k = 0; rc == 0 && k < n; k++) {
            ord[k] = k;
            t[k] = c->fps > 0 ? (double)k / c->fps : own ? own[k] : 0.0;
        }
    }
    for (size_t k = 1; rc == 0 && k < n; k++)
        if (!(t[k] > t[k - 1])) {
            char a[32], b[32];
            rc = bk_err_input(err, "%s: frame %s at %g s does not follow frame %s at %g s", r->path,
                            rec_base(r, ord[k], a, sizeof a), t[k],
                            rec_base(r, ord[k - 1], b, sizeof b), t[k - 1]);
        }
    /* The selection: a time window, then every K-th frame of it. */
    bk_camera_select all;
    bk_camera_select_all(&all);
    if (!sel)
        sel = &all;
    if (rc == 0 && sel->every < 1)
        rc = bk_err_input(err, "every %ld: must be at least 1", sel->every);
    if (rc == 0 && !(sel->to_s >= sel->from_s))
        rc = bk_err_input(err, "the selection ends (%g s) before it starts (%g s)", sel->to_s,
                        sel->from_s);
    size_t m = 0, in = 0;
    for (size_t k = 0; rc == 0 && k < n; k++) {
        if (!(t[k] >= sel->from_s && t[k] <= sel->to_s))
            continue;
        if (in++ % (size_t)sel->every == 0) {
            ord[m] = ord[k];
            t[m++] = t[k];
        }
    }
    if (rc == 0 && m == 0)
        rc = bk_err_input(err, "%s: no frame between %g s and %g s (its frames span %g .. %g s)",
                        r->path, sel->from_s, sel->to_s, t[0], t[n - 1]);
    if (rc) {
        free(ord);
        free(t);
        return -1;
    }
    r->index = ord;
    r->t_s = t;
    r->n = m;
    return 0;
}

/* ---- open, read ---- */

bk_recording *bk_recording_open(const char *path, const bk_camera_calib *c,
                                const bk_camera_select *sel, bk_err *err)
{
    struct stat st;
    if (stat(path, &st) != 0) {
        bk_err_input(err, "%s: %s", path, strerror(errno));
        return NULL;
    }
    bk_recording *r = bk_calloc(1, sizeof *r, err, path);
    if (!r)
        return NULL;
    snprintf(r->path, sizeof r->path, "%s", path);
    size_t pl = strlen(r->path);
    while (pl > 1 && r->path[pl - 1] == '/')
        r->path[--pl] = 0;
    r->folder = S_ISDIR(st.st_mode);
    int rc = 0;
    if (r->folder) {
        rc = rec_list_folder(r, err);
    } else {
        int k = image_kind(path);
        r->kind = k == REC_PNG || k == REC_TIFF ? (rec_kind)k : k == REC_JPEG ? REC_JPEG : REC_VIDEO;
        if (r->kind == REC_PNG) {
            r->files = malloc(sizeof *r->files);
            rc = !r->files || !(r->files[0] = strdup(r->path))
                     ? bk_err_nomem(err, path)
                     : png_header(path, &r->width, &r->height, &r->bits, err);
            r->n_all = r->files && r->files[0] ? 1 : 0;
            r->max = (1u << r->bits) - 1;
        } else {
            r->file = (r->kind == REC_TIFF ? &bk_rec_tiff : &bk_rec_video)->open(path, err);
            rc = r->file ? 0 : -1;
            if (r->file) {
                r->width = r->file->width;
                r->height = r->file->height;
                r->bits = r->file->bits;
                r->max = r->file->max;
                r->n_all = r->file->n;
            }
        }
    }
    /* Before any frame is decoded: a header can promise any size. */
    if (rc == 0 && (double)r->width * (double)r->height > (double)c->max_pixels)
        rc = bk_err_input(err, "%s: frames of %dx%d = %.1f Mpx are over camera.max_pixels = %ld;"
                          " raise it (--set camera.max_pixels=N) to read them", path, r->width,
                          r->height, (double)r->width * (double)r->height / 1e6, c->max_pixels);
    r->max_pixels = (size_t)c->max_pixels;
    if (rc == 0)
        rc = rec_times(r, c, sel, err);
    if (rc == 0) {
        if (r->folder)
            snprintf(r->describe, sizeof r->describe, "folder of %zu %s images (%d-bit, %dx%d px),"
                     " %zu read, %s", r->n_all, kind_name[r->kind], r->bits, r->width, r->height,
                     r->n, r->time_source);
        else
            snprintf(r->describe, sizeof r->describe, "%s file (%s%s%d-bit, %dx%d px), %zu %s, %zu"
                     " read, %s", kind_name[r->kind], r->file ? r->file->format : "",
                     r->file && r->file->format[0] ? "; " : "", r->bits, r->width, r->height,
                     r->n_all, r->file ? r->file->reader->unit : "frames", r->n, r->time_source);
        /* Decode the last frame to be read now: a truncated or damaged file
         * fails here, before a command writes anything. */
        bk_frame f = {0};
        rc = bk_recording_read(r, r->n - 1, &f, err);
        bk_frame_free(&f);
    }
    if (rc) {
        bk_recording_close(r);
        return NULL;
    }
    return r;
}

void bk_recording_close(bk_recording *r)
{
    if (!r)
        return;
    for (size_t i = 0; r->files && i < r->n_all; i++)
        free(r->files[i]);
    free(r->files);
    if (r->file)
        r->file->reader->close(r->file);
    free(r->index);
    free(r->t_s);
    free(r->warn);
    free(r);
}

size_t bk_recording_count(const bk_recording *r)
{
    return r->n;
}

size_t bk_recording_total(const bk_recording *r)
{
    return r->n_all;
}

double bk_recording_time(const bk_recording *r, size_t k)
{
    return k < r->n ? r->t_s[k] : NAN;
}

const char *bk_recording_frame_name(const bk_recording *r, size_t k)
{
    bk_recording *w = (bk_recording *)r; /* the name buffer only */
    if (k >= r->n)
        snprintf(w->name, sizeof w->name, "%s[?]", r->path);
    else if (r->files)
        return r->files[r->index[k]];
    else
        snprintf(w->name, sizeof w->name, "%s[%zu]", r->path, r->index[k]);
    return w->name;
}

void bk_recording_size(const bk_recording *r, int *width, int *height, int *bits)
{
    *width = r->width;
    *height = r->height;
    *bits = r->bits;
}

const char *bk_recording_describe(const bk_recording *r)
{
    return r->describe;
}

const char *bk_recording_warnings(const bk_recording *r)
{
    return r->warn ? r->warn : "";
}

/* One image file of a folder into px. */
static int rec_read_file(bk_recording *r, const char *file, uint16_t *px, bk_err *err)
{
    size_t np = (size_t)r->width * (size_t)r->height;
    int w = 0, h = 0;
    int rc;
    if (r->kind == REC_PNG) {
        bk_image img;
        if (bk_png_read_max(file, 0, r->max_pixels, &img, err))
            return -1;
        w = img.width;
        h = img.height;
        /* bk_png_read gives grey / full scale as float: exact back to the
         * integer levels for grey files (rounded luminance for colour). */
        for (size_t i = 0; w == r->width && h == r->height && i < np; i++)
            px[i] = (uint16_t)lround((double)img.lum[i] * r->max);
        bk_image_free(&img);
    } else { /* a TIFF page, or a JPEG through the video reader */
        const bk_rec_reader *rd = r->kind == REC_TIFF ? &bk_rec_tiff : &bk_rec_video;
        bk_rec_file *one = rd->open(file, err);
        if (!one)
            return -1;
        w = one->width;
        h = one->height;
        rc = w == r->width && h == r->height ? rd->read(one, 0, px, err) : 0;
        rd->close(one);
        if (rc)
            return -1;
    }
    if (w != r->width || h != r->height)
        return bk_err_input(err, "%s: %dx%d px, the recording's frames %dx%d", file, w, h, r->width,
                          r->height);
    return 0;
}

int bk_recording_read(bk_recording *r, size_t k, bk_frame *f, bk_err *err)
{
    if (k >= r->n)
        return bk_err_input(err, "%s: frame %zu of %zu selected", r->path, k, r->n);
    size_t np = (size_t)r->width * (size_t)r->height;
    if (!f->px || f->width != r->width || f->height != r->height) {
        free(f->px);
        f->px = malloc(np * sizeof *f->px);
        if (!f->px) {
            memset(f, 0, sizeof *f);
            return bk_err_nomem(err, r->path);
        }
        f->width = r->width;
        f->height = r->height;
    }
    size_t i = r->index[k];
    int rc = r->files ? rec_read_file(r, r->files[i], f->px, err)
                      : r->file->reader->read(r->file, i, f->px, err);
    if (rc) /* an unreadable frame is bad input (libpng's errors come unclassed) */
        return err && err->cls == BK_ERR_NOMEM ? -1 : bk_err_reclass(err, BK_ERR_INPUT);
    f->max = r->max;
    f->bits = r->bits;
    f->t_s = r->t_s[k];
    f->index = i;
    return 0;
}
