/* scene: the scene's option table, presets, INI parsing (libinih) with
 * file:line messages, --set overrides, validation and the run record. */
#include "app/scene.h"

#include <ini.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "physics/analysis.h"
#include "physics/integrate.h"
#include "physics/protocol.h"

#define OPT(sec, key, type, unit, def, lo, hi, choices, field, doc) \
    {sec, key, type, unit, def, lo, hi, choices, offsetof(bk_scene, field), doc}

static const bk_option scene_options[] = {
    OPT("filament", "N", BK_OPT_INT, "1", "150", 4, 100000, NULL, N, "number of segments"),
    OPT("filament", "L", BK_OPT_REAL, "m", "29 cm", 1e-9, 1e3, NULL, L_m, "rest length"),
    OPT("filament", "width", BK_OPT_REAL, "m", "4 mm", 1e-12, 1, NULL, width_m, "strip width a"),
    OPT("filament", "thickness", BK_OPT_REAL, "m", "100 um", 1e-12, 1, NULL, thickness_m,
        "strip thickness e (bending about the width: I = a e^3/12)"),
    OPT("filament", "E", BK_OPT_REAL, "Pa", "2.5 GPa", 1e-3, 1e15, NULL, E_Pa, "Young's modulus"),
    OPT("filament", "c", BK_OPT_REAL, "Pa*s", "91 dyn*s/cm^2", 1e-12, 1e12, NULL, c_Pas,
        "drag coefficient per unit length (N s/m^2)"),
    OPT("clamp", "scheme", BK_OPT_ENUM, "", "ghost", 1, 0, "ghost|paper", clamp,
        "clamp discretisation: ghost (second order, default) or paper (beads 0,1 and N-1,N held)"),
    OPT("protocol", "kind", BK_OPT_ENUM, "", "speed", 1, 0, "speed|load|relax", protocol,
        "speed: push the moving end at v0, then hold; load: constant load P; relax: both ends held"),
    OPT("protocol", "v0", BK_OPT_REAL, "m/s", "0.062 cm/s", 0, 1e3, NULL, v0_m_s, "compression speed (speed)"),
    OPT("protocol", "stop_disp", BK_OPT_REAL, "m", "2.1 cm", 0, 1e3, NULL, stop_disp_m,
        "the piston stops after this displacement (speed)"),
    OPT("protocol", "stop_time", BK_OPT_REAL, "s", "0", 0, 1e12, NULL, stop_time_s,
        "the piston stops at this time if earlier (speed; 0 = no limit)"),
    OPT("protocol", "load", BK_OPT_REAL, "N", "0", -1e9, 1e9, NULL, load_N,
        "constant compressive load P (load); see load_ratio"),
    OPT("protocol", "load_ratio", BK_OPT_REAL, "1", "0", 0, 1e9, NULL, load_ratio,
        "P/P_c with P_c = 4 pi^2 EI/L^2; used when > 0 instead of load (load)"),
    OPT("protocol", "t_end", BK_OPT_REAL, "s", "40 s", 1e-12, 1e9, NULL, t_end_s, "end of the run"),
    OPT("initial", "shape", BK_OPT_ENUM, "", "mode1", 1, 0, "mode1|modes|csv", shape,
        "mode1: A0 (1-cos 2 pi s/L)/2; modes: sum of amplitudes of sin(pi s/L) sin(k pi s/L); csv: a file"),
    OPT("initial", "A0", BK_OPT_REAL, "m", "1 mm", -1, 1, NULL, A0_m, "amplitude of the first mode (mode1)"),
    OPT("initial", "modes", BK_OPT_REALS, "m", "", -1, 1, NULL, modes_m,
        "amplitudes of modes k = 1, 2, ... (modes)"),
    OPT("initial", "csv", BK_OPT_STRING, "", "", 1, 0, NULL, csv,
        "shape file with x and y columns in m, e.g. a shapes/ file of an earlier run (csv)"),
    OPT("initial", "perturb", BK_OPT_REAL, "m", "0", 0, 1, NULL, perturb_m,
        "amplitude of a seeded random perturbation sum_k xi_k phi_k / k^2"),
    OPT("initial", "perturb_modes", BK_OPT_INT, "1", "10", 0, 10000, NULL, perturb_modes,
        "number of modes in the perturbation"),
    OPT("initial", "seed", BK_OPT_INT, "1", "1", 0, 4294967295.0, NULL, seed, "seed of the perturbation"),
    OPT("integrator", "method", BK_OPT_STRING, "", "rodas4", 1, 0, NULL, method,
        "rodas4 | gsl-msbdf | gsl-rk8pd | gsl-rkf45 | gsl-rk4imp | gsl-bsimp"),
    OPT("integrator", "atol", BK_OPT_REAL, "m", "1e-7 m", 1e-16, 1, NULL, atol_m,
        "absolute tolerance on bead positions"),
    OPT("integrator", "rtol", BK_OPT_REAL, "1", "0", 0, 1, NULL, rtol, "relative tolerance"),
    OPT("integrator", "h0", BK_OPT_REAL, "s", "1e-8 s", 1e-16, 1e6, NULL, h0_s, "first step"),
    OPT("integrator", "max_steps", BK_OPT_INT, "1", "10000000", 1, 1e12, NULL, max_steps, "step budget"),
    OPT("integrator", "wall_cap", BK_OPT_REAL, "s", "0", 0, 1e9, NULL, wall_cap_s,
        "stop with an error after this much wall-clock time (0 = none)"),
    OPT("output", "dir", BK_OPT_STRING, "", "", 1, 0, NULL, out_dir, "output folder (default out/<name>)"),
    OPT("output", "fps", BK_OPT_REAL, "1/s", "60", 1e-6, 1e9, NULL, fps,
        "output (frame) rate per simulated second; the camera's is 60 or 70"),
    OPT("output", "shapes_at", BK_OPT_REALS, "s", "", 0, 1e12, NULL, shapes_at_s,
        "times of the shapes/ files (the Table I snapshots in the presets)"),
    OPT("output", "log_per_decade", BK_OPT_INT, "1", "20", 0, 1000, NULL, log_per_decade,
        "extra log-spaced output times per decade, for log-time plots of the forces"),
    OPT("output", "log_t_min", BK_OPT_REAL, "s", "1e-5 s", 1e-15, 1e9, NULL, log_t_min_s,
        "first log-spaced output time"),
    OPT("output", "kappa", BK_OPT_BOOL, "", "true", 1, 0, NULL, kappa, "compute kappa_eff at every output"),
    OPT("output", "measure", BK_OPT_ENUM, "", "x", 1, 0, "x|arc", measure,
        "inflection spacing along x (as the camera's y(x)) or along the arc length"),
    OPT("frames", "enabled", BK_OPT_BOOL, "", "true", 1, 0, NULL, frames,
        "render PNG frames into frames/ (off: no GL context, font or encoder threads)"),
    OPT("frames", "slowmo", BK_OPT_REAL, "1", "1", 1e-6, 1e6, NULL, slowmo,
        "slow motion: frames per simulated second = output.fps * slowmo"),
    OPT("frames", "at", BK_OPT_REALS, "s", "", 0, 1e12, NULL, frames_at_s,
        "render only at these times (figure snapshots), e.g. 10, 33.3"),
    OPT("frames", "png_level", BK_OPT_INT, "1", "1", 0, 9, NULL, png_level,
        "zlib level of the PNGs (1: fast, 9: small)"),
    OPT("frames", "encoders", BK_OPT_INT, "1", "2", 1, 64, NULL, encoders, "PNG encoder threads"),
    OPT("frames", "movie", BK_OPT_STRING, "", "", 1, 0, NULL, movie,
        "also pipe the frames to ffmpeg into this movie file (H.264, yuv420p)"),
    OPT("frames", "movie_only", BK_OPT_BOOL, "", "false", 1, 0, NULL, movie_only,
        "with a movie: write no PNG files"),
};
#define N_OPTS (sizeof scene_options / sizeof scene_options[0])

/* The scene's options and the tables other modules declare for their own
 * structs inside bk_scene, flattened into one index for lines and --help. */
typedef struct group {
    const bk_option *table;
    size_t n;
    size_t base;   /* offset of the struct the table fills, inside bk_scene */
} group;

static size_t groups(group g[3])
{
    g[0] = (group){scene_options, N_OPTS, 0};
    g[1] = (group){bk_render_option_table, bk_render_option_count, offsetof(bk_scene, render)};
    g[2] = (group){bk_camera_option_table, bk_camera_option_count, offsetof(bk_scene, camera)};
    return 3;
}

size_t bk_scene_option_count(void)
{
    group g[3];
    size_t ng = groups(g), n = 0;
    for (size_t i = 0; i < ng; i++) n += g[i].n;
    return n;
}

/* Option i of the flat index, and the base pointer it applies to in s. */
static const bk_option *option_at(size_t i, bk_scene *s, void **base)
{
    group g[3];
    size_t ng = groups(g);
    for (size_t k = 0; k < ng; k++) {
        if (i < g[k].n) {
            if (base) *base = (char *)s + g[k].base;
            return &g[k].table[i];
        }
        i -= g[k].n;
    }
    return NULL;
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
    size_t n = bk_scene_option_count();
    for (size_t i = 0; i < n; i++) {
        const bk_option *o = bk_scene_option(i);
        if (strcmp(o->section, section) == 0 && strcmp(o->key, key) == 0) return (long)i;
    }
    return -1;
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
    FILE *f;
    const char *text;   /* preset text instead of f */
    size_t pos;
    int line;
    int err_line;
    bk_err err;
} parse_ctx;

/* inih has no line numbers in the handler; count the lines we feed it. */
static char *reader(char *buf, int size, void *stream)
{
    parse_ctx *c = stream;
    if (c->f) {
        char *r = fgets(buf, size, c->f);
        if (r) c->line++;
        return r;
    }
    if (!c->text[c->pos]) return NULL;
    size_t n = 0;
    while (c->text[c->pos] && n + 1 < (size_t)size) {
        char ch = c->text[c->pos++];
        buf[n++] = ch;
        if (ch == '\n') break;
    }
    buf[n] = 0;
    c->line++;
    return buf;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    parse_ctx *c = user;
    if (c->err_line) return 1; /* keep the first error only */
    long i = find_option(section, name);
    if (i < 0) {
        c->err_line = c->line;
        bk_err_set(&c->err, "unknown key \"%s\" in section [%s] (see buckle run --help)", name, section);
        return 0;
    }
    if (set_option(c->scene, i, value, &c->err) < 0) {
        c->err_line = c->line;
        return 0;
    }
    c->scene->line[i] = c->line;
    return 1;
}

static void stem_of(const char *path, char *out, size_t len)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    snprintf(out, len, "%s", b);
    char *dot = strrchr(out, '.');
    if (dot && dot != out) *dot = 0;
}

int bk_scene_load(bk_scene *s, const char *what, bk_err *err)
{
    memset(s, 0, sizeof *s);
    size_t n = bk_scene_option_count();
    if (n > sizeof s->line / sizeof s->line[0]) return bk_err_set(err, "internal: too many options");
    for (size_t i = 0; i < n; i++)
        if (set_option(s, (long)i, bk_scene_option(i)->def, err) < 0) return bk_err_prefix(err, "internal default");
    parse_ctx c = {.scene = s};
    for (size_t i = 0; preset_names[i]; i++)
        if (strcmp(what, preset_names[i]) == 0) c.text = preset_texts[i];
    if (c.text) {
        snprintf(s->name, sizeof s->name, "%s", what);
        snprintf(s->source, sizeof s->source, "preset %s", what);
    } else {
        c.f = fopen(what, "r");
        if (!c.f)
            return bk_err_set(err, "%s: cannot open scene file (not a preset either: paper-slow, paper-fast)",
                              what);
        stem_of(what, s->name, sizeof s->name);
        snprintf(s->source, sizeof s->source, "%s", what);
    }
    int rc = ini_parse_stream(reader, &c, handler, &c);
    if (c.f) fclose(c.f);
    if (c.err_line) return bk_err_set(err, "%s:%d: %s", s->source, c.err_line, c.err.msg);
    if (rc != 0) return bk_err_set(err, "%s:%d: not a valid INI line", s->source, rc);
    return 0;
}

int bk_scene_set(bk_scene *s, const char *assignment, bk_err *err)
{
    const char *eq = strchr(assignment, '=');
    const char *dot = strchr(assignment, '.');
    if (!eq || !dot || dot > eq)
        return bk_err_set(err, "--set %s: expected section.key=value, e.g. filament.N=300", assignment);
    char section[64], key[64];
    size_t ns = (size_t)(dot - assignment), nk = (size_t)(eq - dot - 1);
    if (ns >= sizeof section || nk >= sizeof key) return bk_err_set(err, "--set %s: name too long", assignment);
    memcpy(section, assignment, ns);
    section[ns] = 0;
    memcpy(key, dot + 1, nk);
    key[nk] = 0;
    long i = find_option(section, key);
    if (i < 0) return bk_err_set(err, "--set %s: unknown key %s.%s (see buckle run --help)", assignment, section, key);
    if (set_option(s, i, eq + 1, err) < 0) return bk_err_prefix(err, "--set");
    s->line[i] = -1;
    return 0;
}

/* "file:line: " or "--set " prefix for a message about option (section, key). */
static int fail_at(const bk_scene *s, const char *section, const char *key, bk_err *err, const char *msg)
{
    long i = find_option(section, key);
    int line = i >= 0 ? s->line[i] : 0;
    if (line > 0) return bk_err_set(err, "%s:%d: %s", s->source, line, msg);
    if (line < 0) return bk_err_set(err, "--set %s.%s: %s", section, key, msg);
    return bk_err_set(err, "%s: %s", s->source, msg);
}

int bk_scene_validate(bk_scene *s, bk_err *err)
{
    char msg[400];
    if (s->protocol == BK_PROTO_SPEED && s->stop_disp_m >= s->L_m) {
        snprintf(msg, sizeof msg, "stop_disp = %g m is not shorter than the filament (L = %g m)",
                 s->stop_disp_m, s->L_m);
        return fail_at(s, "protocol", "stop_disp", err, msg);
    }
    if (s->clamp == BK_CLAMP_PAPER && s->N < 6)
        return fail_at(s, "filament", "N", err, "the paper clamp scheme needs N >= 6");
    if (s->shape == BK_SHAPE_MODES && s->modes_m.n == 0)
        return fail_at(s, "initial", "modes", err, "shape = modes needs at least one amplitude in modes");
    if (s->shape == BK_SHAPE_CSV && !s->csv[0])
        return fail_at(s, "initial", "csv", err, "shape = csv needs a file in csv");
    if (fabs(s->A0_m) > 0.5 * s->L_m)
        return fail_at(s, "initial", "A0", err, "A0 must be smaller than L/2");
    const char *const *names = bk_integrator_names();
    size_t k = 0;
    while (names[k] && strcmp(names[k], s->method) != 0) k++;
    if (!names[k]) {
        int w = snprintf(msg, sizeof msg, "unknown integrator \"%s\" (known:", s->method);
        for (size_t i = 0; names[i] && w > 0 && (size_t)w < sizeof msg; i++)
            w += snprintf(msg + w, sizeof msg - (size_t)w, "%s %s", i ? "," : "", names[i]);
        if (w > 0 && (size_t)w + 1 < sizeof msg) strcat(msg, ")");
        return fail_at(s, "integrator", "method", err, msg);
    }
    if (s->protocol == BK_PROTO_LOAD && s->load_ratio == 0.0 && s->load_N == 0.0)
        return fail_at(s, "protocol", "load", err, "kind = load needs load or load_ratio");
    return 0;
}

void bk_scene_write(const bk_scene *s, FILE *f)
{
    const char *section = "";
    size_t n = bk_scene_option_count();
    for (size_t i = 0; i < n; i++) {
        void *base;
        const bk_option *o = option_at(i, (bk_scene *)s, &base);
        if (strcmp(o->section, section) != 0) {
            fprintf(f, "\n[%s]\n", o->section);
            section = o->section;
        }
        char v[1024];
        bk_option_format(o, base, v, sizeof v);
        int unit = *o->unit && strcmp(o->unit, "1") != 0;
        fprintf(f, "%-15s = %-22s ; %s%s%s%s\n", o->key, v, unit ? "[" : "", unit ? o->unit : "",
                unit ? "] " : "", o->doc);
    }
}
