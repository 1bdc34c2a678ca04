/* ini: the INI reader (see include/io/ini.h). The file is read whole and
 * split into lines here, not by libinih, whose fixed line buffer (200 bytes
 * in Debian's build) cut a long line into pieces that it then parsed as
 * separate lines: a long comment ending in "N = 40" set N. */
#include "io/ini.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

void bk_text_escape(char *dst, size_t len, const char *src)
{
    if (!len) return;
    size_t o = 0;
    const unsigned char *s = (const unsigned char *)src;
    while (*s && o + 1 < len) {
        unsigned c = *s;
        size_t n = c < 0x80 ? 1 : (c >= 0xc2 && c <= 0xdf) ? 2 : (c >= 0xe0 && c <= 0xef) ? 3
                                : (c >= 0xf0 && c <= 0xf4)   ? 4
                                                             : 0;
        for (size_t k = 1; k < n; k++)
            if ((s[k] & 0xc0) != 0x80) n = 0;
        /* C0 and C1 controls (C1 as U+0080..U+009F) can drive a terminal */
        int control = (c < 0x20 && c != '\t') || c == 0x7f || (c == 0xc2 && n == 2 && s[1] < 0xa0);
        if (n == 0 || control) {
            if (o + 5 > len) break;
            snprintf(dst + o, len - o, "\\x%02x", c);
            o += 4;
            s++;
            continue;
        }
        if (o + n + 1 > len) break;
        memcpy(dst + o, s, n);
        o += n;
        s += n;
    }
    dst[o] = 0;
}

/* "name:line: msg", made safe to print, of class cls. */
static int fail_class(bk_err *err, bk_err_class cls, const char *name, int line, const char *msg)
{
    char raw[1200], safe[sizeof err->msg];
    if (line > 0) snprintf(raw, sizeof raw, "%s:%d: %s", name, line, msg);
    else snprintf(raw, sizeof raw, "%s: %s", name, msg);
    bk_text_escape(safe, sizeof safe, raw);
    bk_err_input(err, "%s", safe);
    return bk_err_reclass(err, cls);
}

/* Bad input (exit 2), like every problem with a file the user named. */
static int fail_at(bk_err *err, const char *name, int line, const char *msg)
{
    return fail_class(err, BK_ERR_INPUT, name, line, msg);
}

static int is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

static char *trim(char *s, char *end)
{
    while (s < end && is_space(*s)) s++;
    while (end > s && is_space(end[-1])) end--;
    *end = 0;
    return s;
}

/* The first ';' that follows a space: libinih's inline comment rule. */
static char *inline_comment(char *s)
{
    for (char *p = s; *p; p++)
        if (*p == ';' && p > s && is_space(p[-1])) return p;
    return NULL;
}

/* Parses buf[0..len) in place; buf[len] must be writable. */
static int parse_buffer(const char *name, char *buf, size_t len, bk_ini_handler fn, void *user, bk_err *err)
{
    const char *nul = memchr(buf, 0, len);
    if (nul) {
        int line = 1;
        for (const char *p = buf; p < nul; p++) line += *p == '\n';
        return fail_at(err, name, line, "NUL byte in the file (not a text file?)");
    }
    buf[len] = 0;
    char section[BK_OPT_STRLEN] = "";
    char *p = buf, *end = buf + len;
    if (len >= 3 && memcmp(p, "\xef\xbb\xbf", 3) == 0) p += 3;
    for (int line = 1; p < end; line++) {
        char *eol = memchr(p, '\n', (size_t)(end - p));
        if (!eol) eol = end;
        char *next = eol < end ? eol + 1 : end;
        char *s = trim(p, eol);
        p = next;
        if (!*s || *s == ';' || *s == '#') continue;
        if (*s == '[') {
            char *close = strchr(s, ']');
            if (!close) return fail_at(err, name, line, "section header without a closing ]");
            char *rest = close + 1;
            while (is_space(*rest)) rest++;
            if (*rest && *rest != ';' && *rest != '#')
                return fail_at(err, name, line, "text after the section header");
            char *sec = trim(s + 1, close);
            if (!*sec) return fail_at(err, name, line, "empty section name");
            if (strlen(sec) >= sizeof section) return fail_at(err, name, line, "section name too long");
            memcpy(section, sec, strlen(sec) + 1);
            continue;
        }
        char *cmt = inline_comment(s);
        char *sep = strpbrk(s, "=:");
        if (!sep || (cmt && cmt < sep))
            return fail_at(err, name, line, "not a valid INI line (expected key = value, [section] or ; comment)");
        char *value = sep + 1;
        char *vcmt = inline_comment(value);
        char *key = trim(s, sep);
        if (!*key) return fail_at(err, name, line, "no key before the =");
        value = trim(value, vcmt ? vcmt : value + strlen(value));
        bk_err e = {0};
        if (fn(user, section, key, value, line, &e) < 0) return fail_class(err, e.cls, name, line, e.msg);
    }
    return 0;
}

int bk_ini_parse_text(const char *name, const char *text, size_t len, bk_ini_handler fn, void *user, bk_err *err)
{
    char *buf = malloc(len + 1);
    if (!buf) return bk_err_nomem(err, name);
    memcpy(buf, text, len);
    int rc = parse_buffer(name, buf, len, fn, user, err);
    free(buf);
    return rc;
}

int bk_ini_parse_file(const char *path, bk_ini_handler fn, void *user, bk_err *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        char msg[300];
        snprintf(msg, sizeof msg, "cannot open: %s", strerror(errno));
        return fail_at(err, path, 0, msg);
    }
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        return fail_at(err, path, 0, "is a directory, not an INI file");
    }
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap + 1);
    while (buf) {
        if (len == cap) {
            if (cap >= BK_INI_MAX_BYTES) break;
            cap *= 2;
            char *b2 = realloc(buf, cap + 1);
            if (!b2) { free(buf); buf = NULL; break; }
            buf = b2;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    int bad = ferror(f), saved = errno;
    fclose(f);
    if (!buf) return bk_err_nomem(err, path);
    if (len >= BK_INI_MAX_BYTES) {
        free(buf);
        char msg[120];
        snprintf(msg, sizeof msg, "larger than %zu MiB: not an INI file", BK_INI_MAX_BYTES >> 20);
        return fail_at(err, path, 0, msg);
    }
    if (bad) {
        free(buf);
        char msg[300];
        snprintf(msg, sizeof msg, "read error: %s", strerror(saved));
        return fail_at(err, path, 0, msg);
    }
    int rc = parse_buffer(path, buf, len, fn, user, err);
    free(buf);
    return rc;
}

typedef struct each_ctx {
    bk_ini_key_fn fn;
    void *user;
} each_ctx;

static int each_key(void *user, const char *section, const char *key, const char *value, int line, bk_err *err)
{
    (void)line;
    each_ctx *c = user;
    return c->fn(c->user, section, key, value, err);
}

int bk_ini_each_key(const char *path, bk_ini_key_fn fn, void *user, bk_err *err)
{
    each_ctx c = {fn, user};
    return bk_ini_parse_file(path, each_key, &c, err);
}

typedef struct section_ctx {
    const char *section;
    const bk_option *table;
    size_t n;
    void *base;
} section_ctx;

static int section_handler(void *user, const char *section, const char *key, const char *value, int line,
                           bk_err *err)
{
    (void)line;
    section_ctx *c = user;
    if (strcmp(section, c->section) != 0) return 0;
    return bk_options_set_key(c->table, c->n, c->base, key, value, err);
}

int bk_ini_load_section(const char *path, const char *section, const bk_option *table, size_t n, void *base,
                        bk_err *err)
{
    section_ctx c = {section, table, n, base};
    return bk_ini_parse_file(path, section_handler, &c, err);
}
