/* What a process maps: `buckle --version` and a frames-off run must not load
 * the GL back ends (libOSMesa, libEGL and the libLLVM they pull in), nor
 * cairo or FreeType; a run with frames must load a GL back end (the
 * control that shows the check can see a library being loaded). The
 * dynamic loader itself reports every library it maps (LD_DEBUG=libs). */
#include <criterion/criterion.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support_cli.h"


/* Runs args under LD_DEBUG=libs; returns the loader's report (malloc'd). */
static char *loaded_by(const char *args)
{
    char path[] = "/tmp/buckle-ldd-XXXXXX", cmd[2048];
    int fd = mkstemp(path);
    cr_assert(fd >= 0);
    close(fd);
    snprintf(cmd, sizeof cmd, "LD_DEBUG=libs LD_DEBUG_OUTPUT=%s %s %s >/dev/null 2>&1", path, bin(), args);
    int st = system(cmd);
    cr_assert(WIFEXITED(st) && WEXITSTATUS(st) == 0, "%s failed", cmd);
    /* LD_DEBUG_OUTPUT appends .PID: read every such file */
    char all[600];
    snprintf(all, sizeof all, "cat %s.* 2>/dev/null; rm -f %s %s.*", path, path, path);
    FILE *p = popen(all, "r");
    cr_assert(p);
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    size_t got;
    while ((got = fread(buf + n, 1, cap - n - 1, p)) > 0) {
        n += got;
        if (cap - n < 2) buf = realloc(buf, cap *= 2);
    }
    buf[n] = 0;
    pclose(p);
    return buf;
}

static int maps(const char *report, const char *lib)
{
    char needle[128];
    snprintf(needle, sizeof needle, "calling init: ");
    for (const char *p = report; (p = strstr(p, needle)) != NULL; p += strlen(needle)) {
        const char *end = strchr(p, '\n');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        char line[512];
        snprintf(line, sizeof line, "%.*s", (int)(len < 511 ? len : 511), p);
        if (strstr(line, lib)) return 1;
    }
    return 0;
}

/* libtiff: its dependencies (libLerc, libstdc++, libwebp, ...) cost more startup than the rest */
static const char *const heavy[] = {"libLLVM", "libOSMesa", "libEGL", "libcairo", "libfreetype", "libfontconfig", "libtiff"};

Test(startup, version_loads_no_gl_nor_cairo)
{
    char *r = loaded_by("--version");
    cr_assert(maps(r, "libc.so"), "the loader report is empty: %.200s", r);
    for (size_t i = 0; i < sizeof heavy / sizeof heavy[0]; i++)
        cr_expect(!maps(r, heavy[i]), "buckle --version loads %s", heavy[i]);
    free(r);
}

Test(startup, frames_off_run_loads_no_gl_nor_cairo)
{
    char dir[] = "/tmp/buckle-startup-XXXXXX", args[400];
    cr_assert(mkdtemp(dir));
    snprintf(args, sizeof args, "run paper-fast --set protocol.t_end=0.07 --set output.shapes_at=0.0625 --set filament.N=30 --no-frames -o %s/r --quiet", dir);
    char *r = loaded_by(args);
    for (size_t i = 0; i < sizeof heavy / sizeof heavy[0]; i++)
        cr_expect(!maps(r, heavy[i]), "a frames-off run loads %s", heavy[i]);
    free(r);
    /* the control: with frames, a GL library and FreeType are loaded */
    snprintf(args, sizeof args, "run paper-fast --set protocol.t_end=0.07 --set output.shapes_at=0.0625 --set output.fps=30 --set filament.N=30 -o %s/f --quiet", dir);
    r = loaded_by(args);
    cr_expect(maps(r, "libLLVM"), "a run with frames loads no libLLVM: is the check blind?");
    cr_expect(maps(r, "libfreetype"), "a run with frames loads no FreeType");
    cr_expect(!maps(r, "libcairo"), "a run with frames loads cairo");
    free(r);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}
