/* test_ini: the INI reader on the inputs that broke libinih's 200-byte line
 * buffer (issue 12, finding 1) and on the smaller defects: a directory, a
 * NUL byte, binary bytes in messages. Each expected value is the one the
 * file states when read as whole lines. */
#include <criterion/criterion.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "app/scene.h"
#include "camera/camera.h"
#include "io/ini.h"

static char dir[64], path[128];

static void setup(void)
{
    snprintf(dir, sizeof dir, "/tmp/bk_test_ini_XXXXXX");
    cr_assert_not_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/scene.ini", dir);
}

static void teardown(void)
{
    remove(path);
    rmdir(dir);
}

static void write_bytes(const char *text, size_t n)
{
    FILE *f = fopen(path, "wb");
    cr_assert_not_null(f);
    cr_assert_eq(fwrite(text, 1, n, f), n);
    fclose(f);
}

static void write_text(const char *text) { write_bytes(text, strlen(text)); }

/* "; xxxx...x" of n characters, then `tail`, on one line. */
static char *long_line(size_t n, const char *prefix, const char *tail)
{
    char *s = malloc(n + strlen(prefix) + strlen(tail) + 2);
    strcpy(s, prefix);
    size_t k = strlen(s);
    memset(s + k, 'x', n);
    strcpy(s + k + n, tail);
    return s;
}

static bk_scene scene;

TestSuite(ini, .init = setup, .fini = teardown);

Test(ini, long_comment_is_one_comment)
{
    char *l = long_line(300, "; ", " N = 40");
    char text[1024];
    snprintf(text, sizeof text, "[filament]\n%s\n", l);
    free(l);
    write_text(text);
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, path, &err), 0, "%s", err.msg);
    cr_assert_eq(scene.filament.N, 150, "a comment set N = %ld", scene.filament.N);
}

Test(ini, long_value_is_parsed_whole)
{
    /* 60 times "0.5, " = 300 characters of one list */
    char text[1024] = "[output]\nshapes_at = ";
    for (int i = 0; i < 60; i++) strcat(text, i ? ", 0.5" : "0.5");
    strcat(text, "\n");
    write_text(text);
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, path, &err), 0, "%s", err.msg);
    cr_assert_eq(scene.shapes_at_s.n, 60);
    cr_assert_eq(scene.kappa, 1);
    /* the same line with "kappa=false" at the end is one bad list, not two keys */
    text[strlen(text) - 1] = 0;
    strcat(text, " kappa=false\n");
    write_text(text);
    cr_assert_eq(bk_scene_load(&scene, path, &err), -1);
    cr_assert(strstr(err.msg, "scene.ini:2: output.shapes_at"), "%s", err.msg);
}

Test(ini, line_numbers_count_whole_lines)
{
    char *l = long_line(700, "; ", "");
    char text[1024];
    snprintf(text, sizeof text, "[filament]\n%s\nfoo = 1\n", l);
    free(l);
    write_text(text);
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, path, &err), -1);
    cr_assert(strstr(err.msg, "scene.ini:3: unknown key \"foo\""), "%s", err.msg);
}

Test(ini, bom_crlf_and_inline_comments)
{
    write_text("\xef\xbb\xbf[filament]\r\nN = 40 ; segments\r\nL = 20 cm\r\n[output]\nkappa=false\n");
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, path, &err), 0, "%s", err.msg);
    cr_assert_eq(scene.filament.N, 40);
    cr_assert_float_eq(scene.filament.L_m, 0.2, 1e-15);
    cr_assert_eq(scene.kappa, 0);
    cr_assert_eq(scene.line[0], 2, "N came from line 2");
}

Test(ini, directory_is_an_error)
{
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, dir, &err), -1, "a directory ran the defaults");
    cr_assert(strstr(err.msg, "is a directory"), "%s", err.msg);
}

Test(ini, nul_byte_is_an_error_naming_the_line)
{
    write_bytes("[filament]\nN = 1\0" "00\n", 17);
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, path, &err), -1, "NUL cut the value to N = 1... silently");
    cr_assert(strstr(err.msg, "scene.ini:2: NUL byte"), "%s", err.msg);
}

Test(ini, binary_bytes_are_escaped_in_messages)
{
    write_text("[filament]\n\x1b[2J\x9b\xff = 3\n");
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, path, &err), -1);
    cr_assert(strstr(err.msg, "scene.ini:2: unknown key \"\\x1b[2J\\x9b\\xff\""), "%s", err.msg);
    for (const char *p = err.msg; *p; p++)
        cr_assert((unsigned char)*p >= 0x20 && (unsigned char)*p < 0x7f, "raw byte 0x%02x", (unsigned char)*p);
    /* valid UTF-8 stays readable */
    char out[64];
    bk_text_escape(out, sizeof out, "2 \xc2\xb5m \xc2\x9b");
    cr_assert_str_eq(out, "2 \xc2\xb5m \\xc2\\x9b");
}

Test(ini, not_an_ini_line_is_an_error)
{
    write_text("[filament]\nN 40\n");
    bk_err err;
    cr_assert_eq(bk_scene_load(&scene, path, &err), -1);
    cr_assert(strstr(err.msg, "scene.ini:2: not a valid INI line"), "%s", err.msg);
}

Test(ini, calibration_section_reads_whole_lines)
{
    char *l = long_line(400, "# ", " mm_per_px = 5");
    char text[1024];
    snprintf(text, sizeof text, "[camera]\n%s\nclamp_col = 12.5\n[other]\nmm_per_px = 7\n", l);
    free(l);
    write_text(text);
    bk_camera_calib c;
    bk_err err;
    cr_assert_eq(bk_camera_calib_defaults(&c, &err), 0);
    cr_assert_eq(bk_camera_calib_load(path, &c, &err), 0, "%s", err.msg);
    cr_assert_float_eq(c.mm_per_px, 0.63, 1e-15, "the comment or [other] set mm_per_px = %g", c.mm_per_px);
    cr_assert_float_eq(c.clamp_col_px, 12.5, 1e-15);
    write_text("[camera]\n\nmm_per_px = -1\n");
    cr_assert_eq(bk_camera_calib_load(path, &c, &err), -1);
    cr_assert(strstr(err.msg, "scene.ini:3: camera.mm_per_px must be between"), "%s", err.msg);
}
