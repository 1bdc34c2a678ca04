/* scene: the scene's option table, presets, INI parsing (io/ini) with
 * file:line messages, --set overrides, validation and the run record. */
#include "app/scene.h"

#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "app/shape_csv.h"
#include "app/tracked_shape.h"
#include "io/trajectory.h"
#include "base/suggest.h"
#include "base/util.h"
#include "io/ini.h"
#include "io/png.h"
#include "io/rundir.h"
#include "physics/analysis.h"
#include "physics/integrate.h"
#include "physics/protocol.h"

#define BK_OPTION_STRUCT bk_scene
static const bk_option scene_options[] = {
#include "app/scene_options.def"
};
#define N_OPTS (sizeof scene_options / sizeof scene_options[0])

/* The scene's own table holds several sections, in order; each run of one
 * section is a group, and the physics core's, renderer's and camera's
 * tables follow as groups of their own. */
#define FIELD(s, f) ((s) ? (void *)&(s)->f : NULL)

size_t bk_scene_groups(bk_scene *s, bk_optgroup *g, size_t cap)
{
    if (cap < BK_SCENE_MAX_GROUPS) return 0;
    size_t ng = 0;
    g[ng++] = (bk_optgroup){"filament", bk_filament_option_table, bk_filament_option_count, FIELD(s, filament)};
    g[ng++] = (bk_optgroup){"clamp", bk_clamp_option_table, bk_clamp_option_count, FIELD(s, proto)};
    g[ng++] = (bk_optgroup){"protocol", bk_protocol_option_table, bk_protocol_option_count, FIELD(s, proto)};
    for (size_t i = 0; i < N_OPTS;) {
        size_t j = i;
        while (j < N_OPTS && strcmp(scene_options[j].section, scene_options[i].section) == 0) j++;
        g[ng++] = (bk_optgroup){scene_options[i].section, &scene_options[i], j - i, s};
        if (strcmp(scene_options[i].section, "initial") == 0)
            g[ng++] = (bk_optgroup){"integrator", bk_integ_option_table, bk_integ_option_count, FIELD(s, integ)};
        i = j;
    }
    g[ng++] = (bk_optgroup){"render", bk_render_option_table, bk_render_option_count, FIELD(s, render)};
    g[ng++] = (bk_optgroup){"camera", bk_camera_option_table, bk_camera_option_count, FIELD(s, camera)};
    return ng;
}

size_t bk_scene_option_count(void)
{
    bk_optgroup g[BK_SCENE_MAX_GROUPS];
    return bk_optgroups_count(g, bk_scene_groups(NULL, g, BK_SCENE_MAX_GROUPS));
}

/* Option i of the flat index, and the base pointer it applies to in s. */
static const bk_option *option_at(size_t i, bk_scene *s, void **base)
{
    bk_optgroup g[BK_SCENE_MAX_GROUPS];
    return bk_optgroups_at(g, bk_scene_groups(s, g, BK_SCENE_MAX_GROUPS), i, base);
}

const bk_option *bk_scene_option(size_t i) { return option_at(i, NULL, NULL); }

static const char preset_slow[] =
    "; The paper's slow experiment: v0 = 0.062 cm/s, Table I a) and b).\n"
    "[protocol]\nv0 = 0.062 cm/s\nstop_disp = 2.1 cm\nt_end = 40 s\n"
    "[output]\nshapes_at = 10, 33.3\n";
static const char preset_fast[] =
    "; The paper's fast experiment: v0 = 5 cm/s, Table I c) and d).\n"
    "[protocol]\nv0 = 5 cm/s\nstop_disp = 1.5 cm\nt_end = 1 s\n"
    "[output]\nshapes_at = 0.0625, 0.25\n";

static const char *const preset_names[] = {"paper-slow", "paper-fast", NULL};
static const char *const preset_texts[] = {preset_slow, preset_fast};

const char *const *bk_scene_presets(void) { return preset_names; }

static long find_option(const char *section, const char *key)
{
    bk_optgroup g[BK_SCENE_MAX_GROUPS];
    return bk_optgroups_find(g, bk_scene_groups(NULL, g, BK_SCENE_MAX_GROUPS), section, key);
}

/* Sets option i of the flat index from text. */
static int set_option(bk_scene *s, long i, const char *text, bk_err *err)
{
    void *base;
    const bk_option *o = option_at((size_t)i, s, &base);
    return bk_option_set(o, base, text, err);
}

typedef struct parse_ctx {
    bk_scene *scene;
} parse_ctx;

static int handler(void *user, const char *section, const char *name, const char *value, int line, bk_err *err)
{
    parse_ctx *c = user;
    if (strcmp(section, BK_RUNDIR_RECORD_SECTION) == 0) {
        /* a run record read as a scene: what the run derived, recomputed from
         * the other sections, so it is read past (names checked) */
        (void)line;
        if (strcmp(name, "scene") == 0) snprintf(c->scene->origin, sizeof c->scene->origin, "%s", value);
        for (const char *const *k = bk_rundir_record_keys; *k; k++)
            if (strcmp(*k, name) == 0) return 0;
        return bk_err_input(err, "unknown key \"%s\" in section [%s] (a run record's derived values)", name,
                            section);
    }
    long i = find_option(section, name);
    if (i < 0) {
        bk_optgroup g[BK_SCENE_MAX_GROUPS];
        char full[160], hint[200];
        snprintf(full, sizeof full, "%s.%s", section, name);
        return bk_err_input(err, "unknown key \"%s\" in section [%s]%s (see buckle run --help)", name, section,
                            bk_optgroups_suggest(g, bk_scene_groups(NULL, g, BK_SCENE_MAX_GROUPS), full, hint,
                                                 sizeof hint));
    }
    if (set_option(c->scene, i, value, err) < 0) return -1;
    c->scene->line[i] = line;
    return 0;
}

static void stem_of(const char *path, char *out, size_t len)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(out, len, "%s", b);
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = 0;
}

static int scene_defaults(bk_scene *s, bk_err *err)
{
    memset(s, 0, sizeof *s);
    size_t n = bk_scene_option_count();
    if (n > sizeof s->line / sizeof s->line[0]) return bk_err_input(err, "internal: too many options");
    for (size_t i = 0; i < n; i++)
        if (set_option(s, (long)i, bk_scene_option(i)->def, err) < 0) return bk_err_prefix(err, "internal default");
    return 0;
}

int bk_scene_load(bk_scene *s, const char *what, bk_err *err)
{
    if (scene_defaults(s, err) < 0) return -1;
    parse_ctx c = {.scene = s};
    for (size_t i = 0; preset_names[i]; i++)
        if (strcmp(what, preset_names[i]) == 0) {
            snprintf(s->name, sizeof s->name, "%s", what);
            snprintf(s->source, sizeof s->source, "preset %s", what);
            return bk_ini_parse_text(s->source, preset_texts[i], strlen(preset_texts[i]), handler, &c, err);
        }
    stem_of(what, s->name, sizeof s->name);
    snprintf(s->source, sizeof s->source, "%s", what);
    struct stat st;
    if (stat(what, &st) != 0) {
        char safe[BK_OPT_STRLEN], hint[160];
        int e = errno;
        bk_text_escape(safe, sizeof safe, what);
        return bk_err_input(err, "%s: cannot open scene file (not a preset either: paper-slow, paper-fast): %s%s",
                            safe, strerror(e), bk_suggest_phrase(hint, sizeof hint, what, preset_names, 2));
    }
    return bk_ini_parse_file(what, handler, &c, err);
}

int bk_scene_load_text(bk_scene *s, const char *name, const char *text, size_t len, bk_err *err)
{
    if (scene_defaults(s, err) < 0) return -1;
    parse_ctx c = {.scene = s};
    stem_of(name, s->name, sizeof s->name);
    snprintf(s->source, sizeof s->source, "%s", name);
    return bk_ini_parse_text(name, text, len, handler, &c, err);
}

int bk_scene_set(bk_scene *s, const char *assignment, bk_err *err)
{
    bk_optgroup g[BK_SCENE_MAX_GROUPS];
    long i = bk_optgroups_set(g, bk_scene_groups(s, g, BK_SCENE_MAX_GROUPS), assignment, err);
    if (i < 0) return -1;
    s->line[i] = -1;
    return 0;
}

/* "file:line: " or "--set " prefix for a message about option (section, key). */
int bk_scene_fail_at(const bk_scene *s, const char *section, const char *key, bk_err *err, const char *msg)
{
    long i = find_option(section, key);
    int line = i >= 0 ? s->line[i] : 0;
    if (line > 0) return bk_err_input(err, "%s:%d: %s", s->source, line, msg);
    if (line < 0) {
        size_t ns = strlen(section), nk = strlen(key); /* no "--set a.b: a.b: ..." */
        if (!strncmp(msg, section, ns) && msg[ns] == '.' && !strncmp(msg + ns + 1, key, nk) && msg[ns + 1 + nk] == ':')
            msg += ns + nk + 3;
        return bk_err_input(err, "--set %s.%s: %s", section, key, msg);
    }
    return bk_err_input(err, "%s: %s", s->source, msg);
}

#define fail_at bk_scene_fail_at


/* A list of output times: none after t_end, and no two closer than the
 * shapes/ names' 1 ns (two requests that would become one output). */
static int check_times(const bk_scene *s, const char *section, const char *key, const bk_reals *r, bk_err *err)
{
    char msg[400];
    for (size_t i = 0; i < r->n; i++)
        if (r->v[i] > s->proto.t_end_s) {
            snprintf(msg, sizeof msg, "%s.%s: %.9g s is after t_end = %.9g s", section, key, r->v[i],
                     s->proto.t_end_s);
            return fail_at(s, section, key, err, msg);
        }
    if (r->n < 2) return 0;
    double *v = malloc(r->n * sizeof *v);
    if (!v) return bk_err_nomem(err, "a list of times");
    memcpy(v, r->v, r->n * sizeof *v);
    bk_sort_doubles(v, r->n);
    for (size_t i = 1; i < r->n; i++)
        if (v[i] - v[i - 1] < BK_RUNDIR_SHAPE_RES_S) {
            snprintf(msg, sizeof msg, "%s.%s: %.17g s and %.17g s are closer than the output resolution of 1 ns",
                     section, key, v[i - 1], v[i]);
            free(v);
            return fail_at(s, section, key, err, msg);
        }
    free(v);
    return 0;
}

/* Colours (string options documented as #rrggbb) and files to read (fonts,
 * a background image, the initial shape) of every group, checked before
 * any simulation: they are otherwise used only when the first frame is
 * drawn, after the physics of a two-pass run. */
static int check_colours_and_files(bk_scene *s, bk_err *err)
{
    bk_optgroup g[BK_SCENE_MAX_GROUPS];
    size_t ng = bk_scene_groups(s, g, BK_SCENE_MAX_GROUPS), n = bk_optgroups_count(g, ng);
    char msg[700];
    for (size_t i = 0; i < n; i++) {
        void *base;
        const bk_option *o = bk_optgroups_at(g, ng, i, &base);
        if (o->type != BK_OPT_STRING) continue;
        const char *v = (const char *)base + o->offset;
        unsigned rgba[4];
        if (strstr(o->doc, "#rrggbb") && bk_colour_parse(v, 1, rgba) < 0) {
            snprintf(msg, sizeof msg, "%s.%s = \"%s\" is not a colour: write #rrggbb, e.g. #ffffff for white",
                     o->section, o->key, v);
            return fail_at(s, o->section, o->key, err, msg);
        }
        int is_file = strcmp(o->key, "font") == 0 || strcmp(o->key, "background_image") == 0 ||
                      (strcmp(o->section, "initial") == 0 && strcmp(o->key, "csv") == 0 && s->shape == BK_SHAPE_CSV);
        if (is_file && (s->frames || strcmp(o->section, "initial") == 0) && *v) {
            FILE *f = fopen(v, "rb");
            if (!f) {
                snprintf(msg, sizeof msg, "%s.%s: cannot read %s: %s", o->section, o->key, v, strerror(errno));
                return fail_at(s, o->section, o->key, err, msg);
            }
            fclose(f);
            /* a background image is decoded now, not after the physics */
            bk_image img = {0};
            bk_err e2 = {0};
            if (strcmp(o->key, "background_image") == 0 && bk_png_read(v, 1, &img, &e2) != 0) {
                snprintf(msg, sizeof msg, "%s.%s: %s", o->section, o->key, e2.msg);
                return fail_at(s, o->section, o->key, err, msg);
            }
            bk_image_free(&img);
        }
    }
    return 0;
}

int bk_scene_validate(bk_scene *s, bk_err *err)
{
    char msg[400];
    if (check_times(s, "output", "shapes_at", &s->shapes_at_s, err) < 0) return -1;
    if (check_times(s, "frames", "at", &s->frames_at_s, err) < 0) return -1;
    if (check_colours_and_files(s, err) < 0) return -1;
    if (s->proto.kind == BK_PROTO_SPEED && s->proto.stop_disp_m >= s->filament.L_m) {
        snprintf(msg, sizeof msg, "stop_disp = %g m is not shorter than the filament (L = %g m)",
                 s->proto.stop_disp_m, s->filament.L_m);
        return fail_at(s, "protocol", "stop_disp", err, msg);
    }
    if (s->proto.clamp == BK_CLAMP_PAPER && s->filament.N < 6)
        return fail_at(s, "filament", "N", err, "the paper clamp scheme needs N >= 6");
    if (s->shape == BK_SHAPE_MODES && s->modes_m.n == 0)
        return fail_at(s, "initial", "modes", err, "shape = modes needs at least one amplitude in modes");
    if (s->shape == BK_SHAPE_CSV && !s->csv[0])
        return fail_at(s, "initial", "csv", err, "shape = csv needs a file in csv");
    if (s->proto.kind == BK_PROTO_TRAJECTORY) { /* read before the run: bad input, exit 2 */
        if (!s->trajectory[0])
            return fail_at(s, "protocol", "trajectory", err, "kind = trajectory needs a file in protocol.trajectory");
        double *t, *d;
        size_t n;
        if (bk_trajectory_read(s->trajectory, &t, &d, &n, err) < 0) return bk_err_prefix(err, "protocol.trajectory");
        free(t);
        free(d);
    }
    if (s->shape == BK_SHAPE_TRACKED) {
        if (!s->tracked[0])
            return fail_at(s, "initial", "tracked", err, "shape = tracked needs a frame file in initial.tracked");
        size_t N = (size_t)s->filament.N;
        double *r = malloc(2 * (N + 1) * sizeof *r);
        if (!r) return bk_err_nomem(err, NULL);
        int rc = bk_tracked_shape_read(s->tracked, N, s->filament.L_m, r, NULL, 0, err);
        free(r);
        if (rc < 0) return bk_err_prefix(err, "initial.tracked");
    }
    if (s->shape == BK_SHAPE_CSV) { /* length and clamp checked before the run: bad input, exit 2 */
        double *pts;
        size_t np;
        if (bk_shape_csv_read(s->csv, s->filament.L_m, &pts, &np, err) < 0) return -1;
        free(pts);
    }
    if (fabs(s->A0_m) > 0.5 * s->filament.L_m)
        return fail_at(s, "initial", "A0", err, "A0 must be smaller than L/2");
    const char *const *names = bk_integrator_names();
    size_t k = 0;
    while (names[k] && strcmp(names[k], s->integ.method) != 0) k++;
    if (!names[k]) {
        int w = snprintf(msg, sizeof msg, "unknown integrator \"%s\" (known:", s->integ.method);
        for (size_t i = 0; names[i] && w > 0 && (size_t)w < sizeof msg; i++)
            w += snprintf(msg + w, sizeof msg - (size_t)w, "%s %s", i ? "," : "", names[i]);
        if (w > 0 && (size_t)w + 1 < sizeof msg) strcat(msg, ")");
        return fail_at(s, "integrator", "method", err, msg);
    }
    if (s->proto.kind == BK_PROTO_LOAD && s->proto.load_ratio == 0.0 && s->proto.load_N == 0.0)
        return fail_at(s, "protocol", "load", err, "kind = load needs load or load_ratio");
    return bk_scene_check_limits(s, err);
}

int bk_scene_fail(const bk_scene *s, const char *section, const char *key, bk_err *err, const char *msg)
{
    return fail_at(s, section, key, err, msg);
}

void bk_scene_write(const bk_scene *s, FILE *f)
{
    bk_optgroup g[BK_SCENE_MAX_GROUPS];
    bk_optgroups_write(f, g, bk_scene_groups((bk_scene *)s, g, BK_SCENE_MAX_GROUPS));
}
