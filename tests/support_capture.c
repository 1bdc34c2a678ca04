/* support_capture: see support_capture.h. */
#include "support_capture.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "base/warn.h"

void capture_begin(capture *c)
{
    fflush(stdout);
    fflush(stderr);
    snprintf(c->path, sizeof c->path, "/tmp/buckle-capture-XXXXXX");
    int fd = mkstemp(c->path);
    c->saved_out = dup(1);
    c->saved_err = dup(2);
    dup2(fd, 1);
    dup2(fd, 2);
    close(fd);
}

char *capture_end(capture *c)
{
    fflush(stdout);
    fflush(stderr);
    dup2(c->saved_out, 1);
    dup2(c->saved_err, 2);
    close(c->saved_out);
    close(c->saved_err);
    FILE *f = fopen(c->path, "r");
    char *text = calloc(1, 1 << 16);
    size_t n = f && text ? fread(text, 1, (1 << 16) - 1, f) : 0;
    if (text) text[n] = 0;
    if (f) fclose(f);
    remove(c->path);
    return text;
}

static char warned[16384];
static bk_warn_fn warn_prev;

static void warn_keep(void *ctx, const char *msg)
{
    (void)ctx;
    size_t l = strlen(warned);
    snprintf(warned + l, sizeof warned - l, "%s\n", msg);
}

void warnings_begin(void)
{
    warned[0] = 0;
    warn_prev = bk_warn_set_handler(warn_keep, NULL);
}

const char *warnings_end(void)
{
    bk_warn_set_handler(warn_prev, NULL);
    return warned;
}
