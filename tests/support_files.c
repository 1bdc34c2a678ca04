/* support_files: see support_files.h. */
#include "support_files.h"

#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

char *support_slurp_opt(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *buf = malloc((size_t)(len > 0 ? len : 0) + 1);
    cr_assert_not_null(buf);
    size_t got = fread(buf, 1, (size_t)(len > 0 ? len : 0), f);
    buf[got] = 0;
    fclose(f);
    if (n) *n = got;
    return buf;
}

char *support_slurp(const char *path, size_t *n)
{
    char *buf = support_slurp_opt(path, n);
    cr_assert_not_null(buf, "cannot open %s", path);
    return buf;
}

void support_same_file(const char *a, const char *b)
{
    size_t na, nb;
    char *x = support_slurp(a, &na), *y = support_slurp(b, &nb);
    cr_assert(na == nb && memcmp(x, y, na) == 0, "%s and %s differ", a, b);
    free(x);
    free(y);
}

int support_sh(const char *cmd, char *err, size_t len)
{
    size_t n = strlen(cmd) + 200;
    char *full = malloc(n), pe[] = "/tmp/buckle-sh-e-XXXXXX";
    int fd = mkstemp(pe);
    if (!full || fd < 0) cr_assert_fail("support_sh: no memory or no temporary file");
    close(fd);
    snprintf(full, n, "%s >/dev/null 2>%s", cmd, pe);
    int st = system(full);
    free(full);
    FILE *f = fopen(pe, "r");
    size_t k = f && len ? fread(err, 1, len - 1, f) : 0;
    if (len) err[k] = 0;
    if (f) fclose(f);
    remove(pe);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

const char *support_camera_data(void)
{
    static char buf[1024];
    const char *env = getenv("BUCKLE_CAMERA_DATA");
    snprintf(buf, sizeof buf, "%s", env && *env ? env : "../shared/data/camera-frames");
    struct stat st;
    return stat(buf, &st) == 0 && S_ISDIR(st.st_mode) ? buf : NULL;
}

void support_write(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f, "%s", path);
    cr_assert(fputs(text, f) >= 0 && fclose(f) == 0, "%s: write failed", path);
}
