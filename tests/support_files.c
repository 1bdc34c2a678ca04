/* support_files: see support_files.h. */
#include "support_files.h"

#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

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
