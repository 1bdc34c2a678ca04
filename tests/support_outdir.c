/* support_outdir: checks a run folder after a fault (see support_outdir.h). */
#include "support_outdir.h"

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "io/png.h"

static int fail(char *why, size_t len, const char *fmt, const char *a, long b)
{
    snprintf(why, len, fmt, a, b);
    return -1;
}

/* Every line complete, with the header's number of fields, every field a
 * number ("nan" allowed: kappa and the last tension are undefined there). */
static int csv_check(const char *path, char *why, size_t len)
{
    FILE *f = fopen(path, "r");
    if (!f) return fail(why, len, "%s: cannot open (%ld)", path, 0);
    char line[1 << 16];
    long lineno = 0;
    int fields = -1, rc = 0;
    while (rc == 0 && fgets(line, sizeof line, f)) {
        lineno++;
        size_t n = strlen(line);
        if (n == 0 || line[n - 1] != '\n') { rc = fail(why, len, "%s:%ld: incomplete line", path, lineno); break; }
        if (line[0] == '#') continue;
        line[n - 1] = 0;
        int nf = 1;
        for (char *c = line; *c; c++) nf += *c == ',';
        if (fields < 0) { fields = nf; continue; }
        if (nf != fields) { rc = fail(why, len, "%s:%ld: wrong number of fields", path, lineno); break; }
        for (char *save = line, *tok; (tok = strsep(&save, ","));) {
            char *end;
            strtod(tok, &end);
            if (end == tok || *end) { rc = fail(why, len, "%s:%ld: not a number", path, lineno); break; }
        }
    }
    fclose(f);
    if (rc == 0 && fields < 0) rc = fail(why, len, "%s: no header (%ld)", path, 0);
    return rc;
}

static int walk(const char *dir, bk_outdir_report *r, char *why, size_t len)
{
    DIR *d = opendir(dir);
    if (!d) return fail(why, len, "%s: cannot open folder (%ld)", dir, 0);
    int rc = 0;
    for (struct dirent *e; rc == 0 && (e = readdir(d));) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        struct stat st;
        if (stat(path, &st) != 0) continue;
        size_t n = strlen(e->d_name);
        if (S_ISDIR(st.st_mode)) rc = walk(path, r, why, len);
        else if (strstr(e->d_name, ".tmp")) rc = fail(why, len, "%s: temporary file left behind (%ld)", path, 0);
        else if (n > 4 && !strcmp(e->d_name + n - 4, ".csv")) {
            rc = csv_check(path, why, len);
            r->csv++;
        } else if (n > 4 && !strcmp(e->d_name + n - 4, ".png")) {
            bk_image img;
            bk_err err;
            if (bk_png_read(path, 0, &img, &err) != 0) rc = fail(why, len, "%s (%ld)", err.msg, 0);
            bk_image_free(&img);
            r->png++;
        }
    }
    closedir(d);
    return rc;
}

int bk_outdir_check(const char *dir, bk_outdir_report *r, char *why, size_t len)
{
    memset(r, 0, sizeof *r);
    int rc = walk(dir, r, why, len);
    if (rc) return rc;
    char path[2048];
    snprintf(path, sizeof path, "%s/run.txt", dir);
    FILE *f = fopen(path, "r");
    if (!f) return fail(why, len, "%s: missing (%ld)", path, 0);
    char line[4096];
    while (fgets(line, sizeof line, f))
        if (!strncmp(line, "; status: ", 10)) {
            line[strcspn(line, "\n")] = 0;
            snprintf(r->status, sizeof r->status, "%.590s", line + 10);
        }
    fclose(f);
    if (!r->status[0]) return fail(why, len, "%s: no status line (%ld)", path, 0);
    return 0;
}
