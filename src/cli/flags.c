/* flags: the single flag parser and usage printer (see include/cli/flags.h). */
#include "cli/flags.h"

#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "app/scene.h"
#include "base/suggest.h"
#include "camera/recording.h"
#include "cli/interrupt.h"

static int is_help(const char *a) { return !strcmp(a, "--help") || !strcmp(a, "-h"); }

static const bk_flag *find_flag(const bk_command_spec *spec, const char *arg)
{
    for (size_t i = 0; i < spec->n_flags; i++) {
        const bk_flag *f = &spec->flags[i];
        if (!strcmp(arg, f->name) || (f->alias && !strcmp(arg, f->alias))) return f;
    }
    return NULL;
}

static int unknown_flag(const bk_command_spec *spec, const char *arg, bk_err *err)
{
    const char *names[130];
    size_t n = 0;
    names[n++] = "--help";
    if (spec->set) names[n++] = "--set";
    for (size_t i = 0; i < spec->n_flags && n < 128; i++) names[n++] = spec->flags[i].name;
    char hint[160];
    return bk_err_input(err, "unknown flag \"%s\"%s (see buckle %s --help)", arg,
                        bk_suggest_phrase(hint, sizeof hint, arg, names, n), spec->name);
}

/* One parsed item: a flag with its value, or a --set assignment. */
typedef struct item {
    const bk_flag *flag;  /* NULL: a --set */
    const char *value;
} item;

int bk_cli_parse(const bk_command_spec *spec, int argc, char **argv, void *job, bk_err *err)
{
    for (int i = 1; i < argc; i++)
        if (is_help(argv[i])) {
            bk_cli_usage(spec, job, stdout);
            return 1;
        }
    item *items = calloc((size_t)argc + 1, sizeof *items);
    const char **pos = calloc((size_t)argc + 1, sizeof *pos);
    if (!items || !pos) {
        free(items);
        free(pos);
        return bk_err_nomem(err, "the command line");
    }
    size_t ni = 0, np = 0;
    int rc = 0;
    /* First pass: recognise everything, so that a typo anywhere is reported
     * before any file is read. */
    for (int i = 1; i < argc && rc == 0; i++) {
        const char *a = argv[i];
        if (spec->set && !strncmp(a, "--set=", 6)) {
            items[ni++] = (item){NULL, a + 6};
            continue;
        }
        if (spec->set && !strcmp(a, "--set")) {
            if (i + 1 >= argc) rc = bk_err_input(err, "--set needs SECTION.KEY=VALUE");
            else items[ni++] = (item){NULL, argv[++i]};
            continue;
        }
        if (a[0] == '-' && a[1] != 0) {
            /* --name=value is --name value */
            char name[64];
            const char *eq = a[1] == '-' ? strchr(a, '=') : NULL, *v = NULL;
            if (eq && (size_t)(eq - a) < sizeof name) {
                memcpy(name, a, (size_t)(eq - a));
                name[eq - a] = 0;
            }
            const bk_flag *f = find_flag(spec, eq ? name : a);
            if (!f || (eq && !f->metavar)) {
                rc = f ? bk_err_input(err, "%s takes no value", name) : unknown_flag(spec, eq ? name : a, err);
                break;
            }
            if (eq) v = eq + 1;
            else if (f->metavar) {
                if (i + 1 >= argc) {
                    rc = bk_err_input(err, "%s needs a value (%s)", a, f->metavar);
                    break;
                }
                v = argv[++i];
            }
            items[ni++] = (item){f, v};
            continue;
        }
        if (spec->max_positional >= 0 && (int)np >= spec->max_positional) {
            rc = spec->max_positional == 0
                     ? bk_err_input(err, "unexpected argument \"%s\" (see buckle %s --help)", a, spec->name)
                     : bk_err_input(err, "more than one %s given: \"%s\" and \"%s\"", spec->positional, pos[0], a);
            break;
        }
        pos[np++] = a;
    }
    /* Info flags end the command before anything is read. */
    for (size_t k = 0; rc == 0 && k < ni; k++)
        if (items[k].flag && items[k].flag->info) {
            rc = items[k].flag->apply(job, items[k].value, err) < 0 ? -1 : 1;
            goto done;
        }
    if (rc == 0 && spec->positional_apply) {
        if (np == 0 && spec->max_positional == 1 && !spec->positional_default)
            rc = bk_err_input(err, "%s is required (see buckle %s --help)", spec->positional, spec->name);
        else if (np == 0 && spec->positional_default)
            rc = spec->positional_apply(job, spec->positional_default, err);
        for (size_t k = 0; rc == 0 && k < np; k++) rc = spec->positional_apply(job, pos[k], err);
    }
    for (int early = 1; early >= 0; early--)
        for (size_t k = 0; rc == 0 && k < ni; k++) {
            const bk_flag *f = items[k].flag;
            if ((f ? f->early : 0) != early) continue;
            if (!f) rc = spec->set(job, items[k].value, err);
            else if (f->apply) rc = f->apply((char *)job + f->store, items[k].value, err);
            else if (f->metavar) memcpy((char *)job + f->store, &items[k].value, sizeof items[k].value);
            else *(int *)(void *)((char *)job + f->store) = 1;
            if (rc < 0 && f && err && !strstr(err->msg, f->name)) bk_err_prefix(err, f->name);
        }
done:
    free(items);
    free(pos);
    if (rc < 0 && err && err->cls == BK_ERR_RUN) err->cls = BK_ERR_INPUT;
    return rc < 0 ? -1 : rc;
}

/* Prints a doc that may run over several lines, each indented to col. */
static void print_doc(FILE *f, const char *doc, int col)
{
    for (const char *p = doc; *p;) {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        fprintf(f, "%.*s\n", (int)n, p);
        if (!nl) break;
        p = nl + 1;
        fprintf(f, "%*s", col, "");
    }
}

void bk_cli_usage(const bk_command_spec *spec, void *job, FILE *f)
{
    fprintf(f, "usage: buckle %s %s\n\n%s\n", spec->name, spec->synopsis, spec->about);
    fprintf(f, "\nflags:\n");
    for (size_t i = 0; i < spec->n_flags; i++) {
        const bk_flag *fl = &spec->flags[i];
        char head[80];
        snprintf(head, sizeof head, "%s%s%s%s%s", fl->alias ? fl->alias : "", fl->alias ? ", " : "", fl->name,
                 fl->metavar ? " " : "", fl->metavar ? fl->metavar : "");
        fprintf(f, "  %-24s ", head);
        print_doc(f, fl->doc, 27);
    }
    if (spec->set) fprintf(f, "  %-24s %s\n", "--set SECTION.KEY=VALUE", "any option below (repeatable, no limit)");
    fprintf(f, "  %-24s %s\n", "-h, --help", "this text");
    if (spec->groups) {
        bk_optgroup g[16];
        size_t ng = spec->groups(job, g, 16);
        if (ng) {
            fprintf(f, "\noptions (section.key, SI unit, default, meaning); values take unit suffixes\n"
                       "(m cm mm um, s ms us, N mN dyn, Pa kPa MPa GPa, Pa*s dyn*s/cm^2, m/s cm/s mm/s):\n");
            bk_optgroups_usage(f, g, ng);
        }
    }
    if (spec->usage_more) spec->usage_more(f);
    if (spec->tail) fprintf(f, "\n%s", spec->tail);
    fprintf(f, "\nexit status: 0 ok; 1 a run that failed part-way (outputs so far are kept whole);\n"
               "2 bad input (nothing is run); 128+N stopped by signal N (130 SIGINT).\n");
}

int bk_cli_fail(const char *name, bk_err *err, int interrupted_signal)
{
    if (interrupted_signal) {
        err->cls = BK_ERR_INTERRUPTED;
        err->signal = interrupted_signal;
    }
    fprintf(stderr, "buckle %s: %s\n", name, err->msg);
    return bk_err_exit_status(err);
}

int bk_cli_main(const bk_command_spec *spec, int argc, char **argv)
{
    bk_err err = {0};
    bk_cli_call call = {NULL, argc, argv};
    void *job = calloc(1, spec->job_size);
    int rc = job ? 0 : bk_err_nomem(&err, "the command's job");
    if (rc == 0 && spec->init) rc = spec->init(job, &err);
    if (rc == 0) rc = bk_cli_parse(spec, argc, argv, job, &err);
    if (rc == 0) {
        if (spec->interruptible) call.stop = bk_interrupt_install();
        rc = spec->run(job, &call, &err);
    }
    if (job && spec->fini) spec->fini(job);
    free(job);
    return rc < 0 ? bk_cli_fail(spec->name, &err, call.stop ? *call.stop : 0) : BK_EXIT_OK;
}

void bk_cli_command_line(const bk_cli_call *call, char *buf, size_t len)
{
    size_t used = 0;
    int full = 0;
#define PUT(ch) do { if (used + 1 < len) buf[used++] = (ch); else full = 1; } while (0)
    for (const char *c = "buckle"; *c; c++) PUT(*c);
    for (int i = 0; i < call->argc; i++) {
        const char *a = call->argv[i];
        int safe = *a != 0;
        for (const char *c = a; *c; c++)
            safe &= (*c >= 'a' && *c <= 'z') || (*c >= 'A' && *c <= 'Z') || (*c >= '0' && *c <= '9') ||
                    strchr("-_./=,:+@%", *c) != NULL;
        PUT(' ');
        if (!safe) PUT('\'');
        for (const char *c = a; *c; c++) {
            if (*c == '\'') { PUT('\''); PUT('\\'); PUT('\''); PUT('\''); }
            else PUT(*c);
        }
        if (!safe) PUT('\'');
    }
#undef PUT
    buf[full ? 0 : used] = 0;
}

int bk_cli_select_from(void *sel, const char *value, bk_err *err)
{
    return bk_camera_select_arg(sel, "--from", value, err);
}
int bk_cli_select_to(void *sel, const char *value, bk_err *err) { return bk_camera_select_arg(sel, "--to", value, err); }
int bk_cli_select_every(void *sel, const char *value, bk_err *err)
{
    return bk_camera_select_arg(sel, "--every", value, err);
}

int bk_cli_long(const char *v, long lo, long hi, long *out, bk_err *err)
{
    char *end;
    errno = 0;
    long x = strtol(v, &end, 10);
    if (end == v || *end || errno == ERANGE || x < lo || x > hi)
        return bk_err_input(err, "must be an integer from %ld to %ld, got \"%s\"", lo, hi, v);
    *out = x;
    return 0;
}

int bk_cli_scene_load(void *job, const char *value, bk_err *err) { return bk_scene_load(job, value, err); }
int bk_cli_scene_set(void *job, const char *value, bk_err *err) { return bk_scene_set(job, value, err); }
size_t bk_cli_scene_groups(void *job, bk_optgroup *g, size_t cap) { return bk_scene_groups(job, g, cap); }
