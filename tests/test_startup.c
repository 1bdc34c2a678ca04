/* What a process maps: `buckle --version`, `buckle --help` and a
 * frames-off run must not load, nor even look for, the GL back ends
 * (libOSMesa, libEGL and the libLLVM they pull in), cairo, FreeType,
 * libtiff or FFmpeg; a run with frames must load a GL back end and
 * FreeType (the control that shows the check sees a dlopen'ed library).
 * The dynamic loader itself reports every library it maps (LD_DEBUG=libs). */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support_cli.h"
#include "base/dl.h"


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

/* Whether the loader initialised a library whose path contains lib: it
 * was loaded (linked or dlopen'ed). */
static int maps(const char *report, const char *lib)
{
    static const char needle[] = "calling init: ";
    for (const char *p = report; (p = strstr(p, needle)) != NULL; p += strlen(needle)) {
        const char *end = strchr(p, '\n');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        char line[512];
        snprintf(line, sizeof line, "%.*s", (int)(len < 511 ? len : 511), p);
        if (strstr(line, lib)) return 1;
    }
    return 0;
}

/* Whether the loader's report names lib at all: loaded, looked for on the
 * search path, or tried by a dlopen that failed. Stricter than maps(). */
static int touches(const char *report, const char *lib) { return strstr(report, lib) != NULL; }

/* The GL back ends and what they pull in (libLLVM through Mesa), cairo and
 * FreeType (figures, text), libtiff (its dependencies libLerc, libstdc++,
 * libwebp, ... cost more start-up than the rest), FFmpeg (videos), ISA-L
 * (the frames' deflate). */
static const char *const heavy[] = {"libLLVM", "libOSMesa", "libEGL", "libGL", "libgbm", "libcairo", "libfreetype",
                                    "libfontconfig", "libtiff", "libavformat", "libavcodec", "libswscale", "libavutil",
                                    "libisal"};
#define N_HEAVY (sizeof heavy / sizeof heavy[0])

Test(startup, version_loads_no_gl_cairo_tiff_nor_ffmpeg)
{
    char *r = loaded_by("--version");
    cr_assert(maps(r, "libc.so"), "the loader report is empty: %.200s", r);
    for (size_t i = 0; i < N_HEAVY; i++) cr_expect(!touches(r, heavy[i]), "buckle --version touches %s", heavy[i]);
    free(r);
}

Test(startup, help_loads_no_gl_cairo_tiff_nor_ffmpeg)
{
    char *r = loaded_by("--help");
    cr_assert(maps(r, "libc.so"), "the loader report is empty: %.200s", r);
    for (size_t i = 0; i < N_HEAVY; i++) cr_expect(!touches(r, heavy[i]), "buckle --help touches %s", heavy[i]);
    free(r);
}

Test(startup, frames_off_run_loads_no_gl_nor_cairo)
{
    char dir[] = "/tmp/buckle-startup-XXXXXX", args[400];
    cr_assert(mkdtemp(dir));
    snprintf(args, sizeof args, "run paper-fast --set protocol.t_end=0.07 --set output.shapes_at=0.0625 --set filament.N=30 --no-frames -o %s/r --quiet", dir);
    char *r = loaded_by(args);
    for (size_t i = 0; i < N_HEAVY; i++) cr_expect(!touches(r, heavy[i]), "a frames-off run touches %s", heavy[i]);
    free(r);
    /* the control: with frames, a GL library and FreeType are loaded */
    snprintf(args, sizeof args, "run paper-fast --set protocol.t_end=0.07 --set output.shapes_at=0.0625 --set output.fps=30 --set filament.N=30 -o %s/f --quiet", dir);
    r = loaded_by(args);
    cr_expect(maps(r, "libLLVM"), "a run with frames loads no libLLVM: is the check blind?");
    cr_expect(maps(r, "libfreetype"), "a run with frames loads no FreeType");
    cr_expect(maps(r, "libisal"), "a run with frames loads no ISA-L (frames.png_deflate = auto)");
    cr_expect(!maps(r, "libcairo"), "a run with frames loads cairo");
    free(r);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    system(cmd);
}

/* The loader of every optional library: a table of entry points bound from
 * libm here, checked by calling one (cos 0 = 1, cos pi = -1); a missing entry
 * point and a missing file are errors that name them. */
typedef struct libm_api {
    double (*cos)(double);
    double (*sqrt)(double);
} libm_api;

Test(startup, a_library_binds_every_entry_point_or_names_the_missing_one)
{
    static const bk_dl_entry good[] = {BK_DL_ENTRY(libm_api, cos, "cos"), BK_DL_ENTRY(libm_api, sqrt, "sqrt")};
    static const bk_dl_entry bad[] = {BK_DL_ENTRY(libm_api, cos, "cos"), BK_DL_ENTRY(libm_api, sqrt, "no_such_fn")};
    libm_api a = {0}, b = {0};
    bk_dl_library la = {NULL, "libm.so.6", "libc6", NULL, good, 2, &a, 0};
    bk_dl_library lb = {NULL, "libm.so.6", "libc6", "glibc 9", bad, 2, &b, 0};
    bk_dl_library lc = {"BUCKLE_TEST_LIBM", "libm.so.6", "libc6", NULL, good, 2, &b, 0};
    bk_err e = {0};
    cr_assert_eq(bk_dl_load(&la, &e), 0, "%s", e.msg);
    cr_assert_eq(a.cos(0.0), 1.0);
    cr_assert_eq(a.cos(M_PI), -1.0);
    cr_assert_eq(a.sqrt(2.25), 1.5);
    cr_assert_eq(bk_dl_load(&lb, &e), -1);
    cr_assert_str_eq(e.msg, "the loaded libm.so.6 lacks no_such_fn (needs glibc 9)");
    setenv("BUCKLE_TEST_LIBM", "/nonexistent/libm-missing.so", 1);
    cr_assert_eq(bk_dl_load(&lc, &e), -1);
    unsetenv("BUCKLE_TEST_LIBM");
    cr_assert(strstr(e.msg, "/nonexistent/libm-missing.so") && strstr(e.msg, "BUCKLE_TEST_LIBM"), "%s", e.msg);
    cr_assert_eq(bk_dl_load(&lc, &e), 0, "a later call tries again: %s", e.msg);
}
