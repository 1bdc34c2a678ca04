/* ini: loading one INI section into an option table (see include/io/ini.h). */
#include "io/ini.h"

#include <errno.h>
#include <ini.h>
#include <string.h>

typedef struct section_ctx {
    const char *section;
    const bk_option *table;
    size_t n;
    void *base;
} section_ctx;

/* One key of the file: those of our section go into the table. */
static int section_key(void *user, const char *section, const char *name, const char *value, bk_err *err)
{
    section_ctx *c = user;
    if (strcmp(section, c->section) != 0) return 0;
    return bk_options_set_key(c->table, c->n, c->base, name, value, err);
}

int bk_ini_load_section(const char *path, const char *section, const bk_option *table, size_t n, void *base,
                        bk_err *err)
{
    section_ctx c = {section, table, n, base};
    return bk_ini_each_key(path, section_key, &c, err);
}

typedef struct each_ctx {
    bk_ini_key_fn fn;
    void *user;
    bk_err err;
    int failed;
} each_ctx;

static int each_handler(void *user, const char *section, const char *name, const char *value)
{
    each_ctx *c = user;
    if (c->failed) return 1; /* the first error is the one reported */
    if (c->fn(c->user, section, name, value, &c->err) < 0) {
        c->failed = 1;
        return 0;
    }
    return 1;
}

int bk_ini_each_key(const char *path, bk_ini_key_fn fn, void *user, bk_err *err)
{
    each_ctx c = {fn, user, {0}, 0};
    int rc = ini_parse(path, each_handler, &c);
    if (rc == -1) return bk_err_input(err, "%s: cannot open: %s", path, strerror(errno));
    if (rc == -2) return bk_err_nomem(err, path);
    if (c.failed) {
        bk_err_class cls = c.err.cls;
        bk_err_set(err, "%s:%d: %s", path, rc, c.err.msg);
        return bk_err_reclass(err, cls);
    }
    if (rc > 0) return bk_err_input(err, "%s:%d: INI syntax error", path, rc);
    return 0;
}
