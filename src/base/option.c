/* option: parsing values with unit suffixes into SI, and applying option
 * tables to the structs they describe (see include/base/option.h). */
#include "base/option.h"

#include "base/suggest.h"
#include "base/warn.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

typedef struct unit_def {
    const char *suffix;
    const char *si;     /* SI unit the suffix measures */
    double factor;      /* value in SI = number * factor */
} unit_def;

static const unit_def units[] = {
    {"m", "m", 1.0}, {"cm", "m", 1e-2}, {"mm", "m", 1e-3}, {"um", "m", 1e-6}, {"µm", "m", 1e-6},
    {"s", "s", 1.0}, {"ms", "s", 1e-3}, {"us", "s", 1e-6},
    {"N", "N", 1.0}, {"mN", "N", 1e-3}, {"uN", "N", 1e-6}, {"dyn", "N", 1e-5},
    {"Pa", "Pa", 1.0}, {"kPa", "Pa", 1e3}, {"MPa", "Pa", 1e6}, {"GPa", "Pa", 1e9},
    {"Pa*s", "Pa*s", 1.0}, {"N*s/m^2", "Pa*s", 1.0}, {"dyn*s/cm^2", "Pa*s", 0.1},
    {"m/s", "m/s", 1.0}, {"cm/s", "m/s", 1e-2}, {"mm/s", "m/s", 1e-3}, {"um/s", "m/s", 1e-6},
    {"N*m^2", "N*m^2", 1.0},
    {"px", "px", 1.0}, {"mm/px", "mm/px", 1.0}, {"fps", "1/s", 1.0}, {"Hz", "1/s", 1.0},
    {"%", "1", 0.01},
};

int bk_unit_parse(const char *text, const char *unit, double *out, bk_err *err)
{
    const char *p = text;
    while (isspace((unsigned char)*p)) p++;
    if (!*p) return bk_err_input(err, "expected a number, got an empty value");
    char *end;
    errno = 0;
    double v = strtod(p, &end);
    if (end == p) return bk_err_input(err, "expected a number, got \"%s\"", text);
    if (errno == ERANGE || !isfinite(v)) return bk_err_input(err, "number out of range or not finite: \"%s\"", text);
    while (isspace((unsigned char)*end)) end++;
    char suf[32];
    size_t len = strlen(end);
    while (len > 0 && isspace((unsigned char)end[len - 1])) len--;
    if (len >= sizeof suf) return bk_err_input(err, "unknown unit \"%s\"", end);
    memcpy(suf, end, len);
    suf[len] = 0;
    if (!*suf) {
        *out = v;
        return 0;
    }
    for (size_t i = 0; i < sizeof units / sizeof units[0]; i++) {
        if (strcmp(suf, units[i].suffix) != 0) continue;
        if (strcmp(units[i].si, unit) != 0)
            return bk_err_input(err, "unit \"%s\" measures %s, but this value is in %s", suf,
                              units[i].si, *unit ? unit : "no unit");
        *out = v * units[i].factor;
        return 0;
    }
    return bk_err_input(err, "unknown unit \"%s\" (expected a value in %s)", suf, *unit ? unit : "no unit");
}

/* Dimensionless ("1") and unitless ("") values print no unit. */
static int unit_shown(const bk_option *o) { return *o->unit && strcmp(o->unit, "1") != 0; }

static int check_range(const bk_option *o, double v, const char *text, bk_err *err)
{
    if (o->min <= o->max && (v < o->min || v > o->max))
        return bk_err_input(err, "%s.%s must be between %g and %g%s%s, got \"%s\"", o->section, o->key,
                          o->min, o->max, unit_shown(o) ? " " : "", unit_shown(o) ? o->unit : "", text);
    if (o->plaus_lo < o->plaus_hi && (v < o->plaus_lo || v > o->plaus_hi))
        bk_warn("%s.%s = %g%s%s is outside its plausible range [%g, %g]%s%s (a bare number is SI); using it",
                o->section, o->key, v, unit_shown(o) ? " " : "", unit_shown(o) ? o->unit : "", o->plaus_lo,
                o->plaus_hi, unit_shown(o) ? " " : "", unit_shown(o) ? o->unit : "");
    return 0;
}

static int parse_bool(const char *t, int *out)
{
    static const char *yes[] = {"1", "true", "yes", "on"}, *no[] = {"0", "false", "no", "off"};
    for (int i = 0; i < 4; i++) {
        if (strcasecmp(t, yes[i]) == 0) { *out = 1; return 0; }
        if (strcasecmp(t, no[i]) == 0) { *out = 0; return 0; }
    }
    return -1;
}

static int parse_enum(const bk_option *o, const char *t, int *out)
{
    const char *c = o->choices;
    for (int idx = 0; c && *c; idx++) {
        const char *bar = strchr(c, '|');
        size_t n = bar ? (size_t)(bar - c) : strlen(c);
        if (strlen(t) == n && strncmp(t, c, n) == 0) { *out = idx; return 0; }
        c = bar ? bar + 1 : NULL;
    }
    return -1;
}

/* Names the option in front of a parse error. */
static int opt_prefix(const bk_option *o, bk_err *err)
{
    char name[128];
    snprintf(name, sizeof name, "%s.%s", o->section, o->key);
    return bk_err_prefix(err, name);
}

static int parse_reals(const bk_option *o, const char *text, bk_reals *r, bk_err *err)
{
    r->n = 0;
    const char *p = text;
    while (isspace((unsigned char)*p)) p++;
    if (!*p) return 0; /* empty list */
    char buf[128];
    while (*p) {
        while (isspace((unsigned char)*p)) p++;
        if (!*p) break; /* after a trailing comma */
        const char *comma = strchr(p, ',');
        size_t n = comma ? (size_t)(comma - p) : strlen(p);
        if (n >= sizeof buf) return bk_err_input(err, "%s.%s: list item too long", o->section, o->key);
        memcpy(buf, p, n);
        buf[n] = 0;
        if (r->n == BK_OPT_MAXREALS)
            return bk_err_input(err, "%s.%s: more than %d values (the limit of a list)", o->section, o->key,
                                BK_OPT_MAXREALS);
        double v;
        if (bk_unit_parse(buf, o->unit, &v, err) < 0) return opt_prefix(o, err);
        if (check_range(o, v, buf, err) < 0) return -1;
        r->v[r->n++] = v;
        p = comma ? comma + 1 : p + n;
    }
    return 0;
}

int bk_option_set(const bk_option *o, void *base, const char *text, bk_err *err)
{
    char *field = (char *)base + o->offset;
    while (isspace((unsigned char)*text)) text++;
    switch (o->type) {
    case BK_OPT_REAL: {
        double v;
        if (bk_unit_parse(text, o->unit, &v, err) < 0) return opt_prefix(o, err);
        if (check_range(o, v, text, err) < 0) return -1;
        memcpy(field, &v, sizeof v);
        return 0;
    }
    case BK_OPT_INT: {
        char *end;
        errno = 0;
        long v = strtol(text, &end, 10);
        while (isspace((unsigned char)*end)) end++;
        if (end == text || *end || errno == ERANGE)
            return bk_err_input(err, "%s.%s must be an integer%s, got \"%s\"", o->section, o->key,
                              o->min <= o->max ? " in range" : "", text);
        if (check_range(o, (double)v, text, err) < 0) return -1;
        memcpy(field, &v, sizeof v);
        return 0;
    }
    case BK_OPT_BOOL: {
        int v;
        if (parse_bool(text, &v) < 0)
            return bk_err_input(err, "%s.%s must be true or false, got \"%s\"", o->section, o->key, text);
        memcpy(field, &v, sizeof v);
        return 0;
    }
    case BK_OPT_ENUM: {
        int v;
        if (parse_enum(o, text, &v) < 0)
            return bk_err_input(err, "%s.%s must be one of %s, got \"%s\"", o->section, o->key, o->choices, text);
        memcpy(field, &v, sizeof v);
        return 0;
    }
    case BK_OPT_STRING:
        if (strlen(text) >= BK_OPT_STRLEN)
            return bk_err_input(err, "%s.%s is longer than %d characters", o->section, o->key, BK_OPT_STRLEN - 1);
        snprintf(field, BK_OPT_STRLEN, "%s", text);
        return 0;
    case BK_OPT_REALS:
        return parse_reals(o, text, (bk_reals *)(void *)field, err);
    }
    return bk_err_input(err, "%s.%s: unknown option type", o->section, o->key);
}

/* The shortest %g text (9 to 17 digits) that reads back as exactly v, so a
 * run record run again is the same run. */
static int format_real(char *buf, size_t len, double v)
{
    int w = 0;
    for (int digits = 9; digits <= 17; digits++) {
        w = snprintf(buf, len, "%.*g", digits, v);
        if (w < 0 || (size_t)w >= len || strtod(buf, NULL) == v) break;
    }
    return w;
}

void bk_option_format(const bk_option *o, const void *base, char *buf, size_t len)
{
    const char *field = (const char *)base + o->offset;
    switch (o->type) {
    case BK_OPT_REAL: { double v; memcpy(&v, field, sizeof v); format_real(buf, len, v); return; }
    case BK_OPT_INT: { long v; memcpy(&v, field, sizeof v); snprintf(buf, len, "%ld", v); return; }
    case BK_OPT_BOOL: { int v; memcpy(&v, field, sizeof v); snprintf(buf, len, "%s", v ? "true" : "false"); return; }
    case BK_OPT_ENUM: {
        int v;
        memcpy(&v, field, sizeof v);
        const char *c = o->choices;
        for (int i = 0; i < v && c; i++) { c = strchr(c, '|'); if (c) c++; }
        size_t n = c ? strcspn(c, "|") : 0;
        snprintf(buf, len, "%.*s", (int)n, c ? c : "");
        return;
    }
    case BK_OPT_STRING: snprintf(buf, len, "%s", field); return;
    case BK_OPT_REALS: {
        const bk_reals *r = (const bk_reals *)(const void *)field;
        size_t used = 0;
        buf[0] = 0;
        for (size_t i = 0; i < r->n && used + 2 < len; i++) {
            if (i) buf[used++] = ',';
            int w = format_real(buf + used, len - used, r->v[i]);
            if (w < 0) break;
            used += (size_t)w;
        }
        return;
    }
    }
    snprintf(buf, len, "?");
}

/* The option that key was the former name of, or NULL. */
static const bk_option *opt_renamed(const bk_option *table, size_t n, const char *key)
{
    for (size_t i = 0; i < n; i++)
        if (table[i].was && !strcmp(table[i].was, key)) return &table[i];
    return NULL;
}

int bk_options_set_key(const bk_option *table, size_t n, void *base, const char *key, const char *value,
                       bk_err *err)
{
    for (size_t i = 0; i < n; i++)
        if (strcmp(table[i].key, key) == 0) return bk_option_set(&table[i], base, value, err);
    const char *names[256] = {0};
    size_t nn = n < 256 ? n : 256;
    for (size_t i = 0; i < nn; i++) names[i] = table[i].key;
    char hint[160];
    const bk_option *now = opt_renamed(table, n, key);
    if (now)
        return bk_err_input(err, "%s: unknown key \"%s\" (renamed: it is now \"%s\", in %s)",
                            table[0].section, key, now->key, now->unit);
    return bk_err_input(err, "%s: unknown key \"%s\"%s", n ? table[0].section : "options", key,
                        bk_suggest_phrase(hint, sizeof hint, key, names, nn));
}

int bk_options_defaults(const bk_option *table, size_t n, void *base, bk_err *err)
{
    for (size_t i = 0; i < n; i++)
        if (bk_option_set(&table[i], base, table[i].def, err) < 0)
            return bk_err_prefix(err, "internal default");
    return 0;
}

size_t bk_optgroups_count(const bk_optgroup *g, size_t ng)
{
    size_t n = 0;
    for (size_t k = 0; k < ng; k++) n += g[k].n;
    return n;
}

const bk_option *bk_optgroups_at(const bk_optgroup *g, size_t ng, size_t i, void **base)
{
    for (size_t k = 0; k < ng; k++) {
        if (i < g[k].n) {
            if (base) *base = g[k].base;
            return &g[k].table[i];
        }
        i -= g[k].n;
    }
    return NULL;
}

long bk_optgroups_find(const bk_optgroup *g, size_t ng, const char *section, const char *key)
{
    long idx = 0;
    for (size_t k = 0; k < ng; k++) {
        if (strcmp(g[k].section, section) == 0)
            for (size_t i = 0; i < g[k].n; i++)
                if (strcmp(g[k].table[i].key, key) == 0) return idx + (long)i;
        idx += (long)g[k].n;
    }
    return -1;
}

const char *bk_optgroups_suggest(const bk_optgroup *g, size_t ng, const char *full, char *hint, size_t len)
{
    char names[512][80];
    const char *ptr[512];
    size_t n = 0;
    for (size_t k = 0; k < ng; k++)
        for (size_t i = 0; i < g[k].n && n < 512; i++, n++) {
            snprintf(names[n], sizeof names[n], "%s.%s", g[k].section, g[k].table[i].key);
            ptr[n] = names[n];
        }
    return bk_suggest_phrase(hint, len, full, ptr, n);
}

long bk_optgroups_set(const bk_optgroup *g, size_t ng, const char *assignment, bk_err *err)
{
    const char *eq = strchr(assignment, '=');
    const char *dot = strchr(assignment, '.');
    if (!eq || !dot || dot > eq)
        return bk_err_input(err, "--set %s: expected section.key=value, e.g. filament.N=300", assignment);
    char section[64], key[64], full[130];
    size_t ns = (size_t)(dot - assignment), nk = (size_t)(eq - dot - 1);
    if (ns >= sizeof section || nk >= sizeof key)
        return bk_err_input(err, "--set %s: name too long", assignment);
    memcpy(section, assignment, ns);
    section[ns] = 0;
    memcpy(key, dot + 1, nk);
    key[nk] = 0;
    long i = bk_optgroups_find(g, ng, section, key);
    if (i < 0) {
        char hint[160];
        snprintf(full, sizeof full, "%s.%s", section, key);
        for (size_t k = 0; k < ng; k++) {
            const bk_option *now = strcmp(g[k].section, section) ? NULL : opt_renamed(g[k].table, g[k].n, key);
            if (now)
                return bk_err_input(err, "--set %s: unknown key %s (renamed: it is now %s.%s, in %s)", assignment,
                                    full, section, now->key, now->unit);
        }
        return bk_err_input(err, "--set %s: unknown key %s%s (see --help)", assignment, full,
                            bk_optgroups_suggest(g, ng, full, hint, sizeof hint));
    }
    void *base = NULL;
    const bk_option *o = bk_optgroups_at(g, ng, (size_t)i, &base);
    if (bk_option_set(o, base, eq + 1, err) < 0) return bk_err_prefix(err, "--set");
    return i;
}

int bk_optgroups_defaults(const bk_optgroup *g, size_t ng, bk_err *err)
{
    for (size_t k = 0; k < ng; k++)
        if (bk_options_defaults(g[k].table, g[k].n, g[k].base, err) < 0) return -1;
    return 0;
}

void bk_optgroups_usage(FILE *f, const bk_optgroup *g, size_t ng)
{
    for (size_t k = 0; k < ng; k++)
        for (size_t i = 0; i < g[k].n; i++) {
            const bk_option *t = &g[k].table[i];
            char name[80];
            snprintf(name, sizeof name, "%s.%s", t->section, t->key);
            fprintf(f, "  %-24s %-7s %-14s %s\n", name, *t->unit ? t->unit : "-", *t->def ? t->def : "\"\"",
                    t->doc);
        }
}

void bk_optgroups_markdown(FILE *f, const bk_optgroup *g, size_t ng)
{
    fprintf(f, "| key | SI unit | default | meaning |\n|---|---|---|---|\n");
    for (size_t k = 0; k < ng; k++)
        for (size_t i = 0; i < g[k].n; i++) {
            const bk_option *t = &g[k].table[i];
            fprintf(f, "| `%s.%s` | %s | `%s` | %s", t->section, t->key, *t->unit ? t->unit : "-", t->def, t->doc);
            if (t->choices) fprintf(f, " (%s)", t->choices);
            fprintf(f, " |\n");
        }
}

void bk_optgroups_write(FILE *f, const bk_optgroup *g, size_t ng)
{
    size_t cap = (size_t)BK_OPT_MAXREALS * 26 + 64; /* a whole list, each value exact */
    char *v = malloc(cap);
    if (!v) { fputs("; (out of memory writing the options)\n", f); return; }
    for (size_t k = 0; k < ng; k++) {
        fprintf(f, "\n[%s]\n", g[k].section);
        for (size_t i = 0; i < g[k].n; i++) {
            const bk_option *o = &g[k].table[i];
            bk_option_format(o, g[k].base, v, cap);
            int unit = unit_shown(o);
            fprintf(f, "%-15s = %-22s ; %s%s%s%s\n", o->key, v, unit ? "[" : "", unit ? o->unit : "",
                    unit ? "] " : "", o->doc);
        }
    }
    free(v);
}
