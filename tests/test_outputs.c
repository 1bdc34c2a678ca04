/* Tests of what a run writes and what it refuses before it starts (issue
 * 11): lossless output times and shapes/ names, lists of any practical
 * length, run.txt run again as a scene giving byte-identical data, a rerun
 * replacing an earlier run's outputs, and each input that used to fail only
 * after the simulation now failing first with exit 2. The truths are
 * counts and times derived from the request itself, and cmp of files. */
#include <criterion/criterion.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support_files.h"
#include "support_cli.h"
#include "base/option.h"
#include "base/outfile.h"


static char err_text[16384];

/* Runs cmd with stdout discarded; returns its exit status, stderr in err_text. */
static int sh(const char *cmd)
{
    return support_sh(cmd, err_text, sizeof err_text);
}

static int exists(const char *dir, const char *name)
{
    char p[1400];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    return access(p, F_OK) == 0;
}

/* Entries of dir whose names start with prefix. */
static int count_prefix(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    for (struct dirent *e; (e = readdir(d));) n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return n;
}

static void rm_rf(const char *dir)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    system(cmd);
}

#define QUICK "paper-fast --set filament.N=30 --set protocol.t_end=0.1 --set output.shapes_at=0.0625 --quiet"

/* A list takes a trailing comma, and a list set again replaces the last. */
Test(outputs, a_list_is_read_whole_and_replaced)
{
    static bk_reals r;
    const bk_option o = {"output", "shapes_at", BK_OPT_REALS, "s", "", 0, 1e12, NULL, 0, "", 0, 0, NULL};
    cr_assert_eq(bk_option_set(&o, &r, "1, 2, 3 ms,", NULL), 0);
    cr_assert_eq(r.n, 3);
    cr_assert(r.v[0] == 1 && r.v[1] == 2 && r.v[2] == 3e-3);
    cr_assert_eq(bk_option_set(&o, &r, "7", NULL), 0);
    cr_assert(r.n == 1 && r.v[0] == 7);
    /* the record writes reals that read back exactly: 0.1 mm is not 1e-4 in binary */
    const bk_option t = {"filament", "thickness", BK_OPT_REAL, "m", "", 0, 1, NULL, 0, "", 0, 0, NULL};
    double v = 0, back;
    cr_assert_eq(bk_option_set(&t, &v, "0.1 mm", NULL), 0);
    char buf[64];
    bk_option_format(&t, &v, buf, sizeof buf);
    back = strtod(buf, NULL);
    cr_assert(back == v, "%s reads back as %.17g, not %.17g", buf, back, v);
}

/* 300 shapes_at times from a scene file, on one line of some 2400 characters:
 * 300 shape files plus the one at t_end, each under its own name; and the
 * list's bound is named when exceeded. */
Test(outputs, three_hundred_shapes_at_all_written)
{
    char dir[] = "/tmp/buckle-o300-XXXXXX", ini[1100], cmd[4096], out[1100];
    cr_assert(mkdtemp(dir));
    snprintf(ini, sizeof ini, "%s/many.ini", dir);
    FILE *f = fopen(ini, "w");
    fprintf(f, "[output]\nshapes_at = ");
    for (int i = 1; i <= 300; i++) fprintf(f, "%.4f%s", 0.0003 * i, i == 300 ? "\n" : ", ");
    fclose(f);
    snprintf(out, sizeof out, "%s/run", dir);
    snprintf(cmd, sizeof cmd, "%s run %s --set filament.N=20 --set protocol.t_end=0.1 --set protocol.v0=5cm/s "
             "--set protocol.stop_disp=1.5cm --no-frames -o %s --quiet", bin(), ini, out);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    char shapes[1200];
    snprintf(shapes, sizeof shapes, "%s/shapes", out);
    cr_assert_eq(count_prefix(shapes, "shape_t"), 301);
    for (int i = 1; i <= 300; i++) {
        char name[64];
        snprintf(name, sizeof name, "shape_t%016.9f.csv", 0.0003 * i);
        cr_assert(exists(shapes, name), "%s missing", name);
    }
    /* one value over the bound: refused, naming the key and the bound */
    size_t cap = (BK_OPT_MAXREALS + 2) * 8 + 512;
    char *big = malloc(cap);
    int w = snprintf(big, cap, "%s run " QUICK " --no-frames -o %s/big --set output.shapes_at=", bin(), dir);
    for (int i = 0; i <= BK_OPT_MAXREALS; i++) w += snprintf(big + w, cap - (size_t)w, "%s0.01", i ? "," : "");
    cr_assert_eq(sh(big), 2, "%s", err_text);
    free(big);
    cr_assert(strstr(err_text, "output.shapes_at") && strstr(err_text, "more than 4096 values"), "%s", err_text);
    rm_rf(dir);
}

/* Times 2 ns apart are two outputs with two names; times 0.1 ns apart, in
 * one list or against t_end, are refused before anything is written; an
 * output at 5e-10 s is a row of its own beside t = 0. */
Test(outputs, close_times_are_kept_apart_or_refused)
{
    char dir[] = "/tmp/buckle-oclose-XXXXXX", cmd[2048], path[1200];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s run " QUICK " --no-frames --set output.shapes_at=5e-10,0.05,0.050000002 -o %s/a",
             bin(), dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(path, sizeof path, "%s/a/shapes", dir);
    cr_assert_eq(count_prefix(path, "shape_t"), 4, "3 requested + t_end");
    cr_assert(exists(path, "shape_t000000.050000000.csv") && exists(path, "shape_t000000.050000002.csv"));
    snprintf(path, sizeof path, "%s/a/forces.csv", dir);
    size_t n;
    char *text = support_slurp(path, &n);
    int at0 = 0, at_tiny = 0;
    for (char *line = strtok(text, "\n"); line; line = strtok(NULL, "\n")) {
        double t = strtod(line, NULL);
        if (line[0] == 't') continue;
        at0 += t == 0.0;
        at_tiny += t == 5e-10;
    }
    free(text);
    cr_assert(at0 == 1 && at_tiny == 1, "rows at 0: %d, at 5e-10 s: %d", at0, at_tiny);

    const char *bad[] = {"output.shapes_at=0.05,0.0500000001", "output.shapes_at=0.0999999999", "frames.at=0.02,0.02"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        snprintf(cmd, sizeof cmd, "%s run " QUICK " --set %s -o %s/bad", bin(), bad[i], dir);
        cr_assert_eq(sh(cmd), 2, "%s: %s", bad[i], err_text);
        cr_assert(strstr(err_text, "1 ns"), "%s: %s", bad[i], err_text);
        snprintf(path, sizeof path, "%s/bad", dir);
        cr_assert_neq(access(path, F_OK), 0, "%s: nothing written", bad[i]);
    }
    rm_rf(dir);
}

/* run.txt is a scene: run again, it makes byte-identical data files, and
 * its own text differs in the date and command lines only. Values with
 * more than 9 digits must survive the record. */
Test(outputs, run_txt_reruns_to_identical_data)
{
    char dir[] = "/tmp/buckle-orerun-XXXXXX", cmd[2048], a[1200], b[1200];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s run " QUICK " --no-frames --set filament.E=2.123456789012e9 "
             "--set filament.thickness=0.1mm --set output.shapes_at=0.0625,0.08 -o %s/a", bin(), dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(cmd, sizeof cmd, "%s run %s/a/run.txt --quiet -o %s/b", bin(), dir, dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    const char *files[] = {"forces.csv", "kappa.csv", "shapes/shape_t000000.062500000.csv",
                           "shapes/shape_t000000.080000000.csv", "shapes/shape_t000000.100000000.csv"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        snprintf(a, sizeof a, "%s/a/%s", dir, files[i]);
        snprintf(b, sizeof b, "%s/b/%s", dir, files[i]);
        support_same_file(a, b);
    }
    snprintf(a, sizeof a, "%s/b/shapes", dir);
    cr_assert_eq(count_prefix(a, "shape_t"), 3);
    snprintf(a, sizeof a, "%s/a/run.txt", dir);
    snprintf(b, sizeof b, "%s/b/run.txt", dir);
    size_t na, nb;
    char *x = support_slurp(a, &na), *y = support_slurp(b, &nb);
    cr_assert(strstr(x, "; command: buckle run paper-fast") && strstr(x, "; date: 20"), "%s", x);
    cr_assert(strstr(x, "; version: buckle "));
    /* the lines of each, without the date line and the command comment
     * (its first line and its continuations, "; " and three blanks) */
    char *sx, *sy, *lx, *ly;
    char *kx[4096], *ky[4096];
    size_t nx = 0, ny = 0;
    int in_cmd = 0;
    for (lx = strtok_r(x, "\n", &sx); lx && nx < 4096; lx = strtok_r(NULL, "\n", &sx)) {
        in_cmd = !strncmp(lx, "; command: ", 11) || (in_cmd && !strncmp(lx, ";   ", 4));
        if (!in_cmd && strncmp(lx, "; date: ", 8)) kx[nx++] = lx;
    }
    in_cmd = 0;
    for (ly = strtok_r(y, "\n", &sy); ly && ny < 4096; ly = strtok_r(NULL, "\n", &sy)) {
        in_cmd = !strncmp(ly, "; command: ", 11) || (in_cmd && !strncmp(ly, ";   ", 4));
        if (!in_cmd && strncmp(ly, "; date: ", 8)) ky[ny++] = ly;
    }
    cr_assert_eq(nx, ny, "same number of lines besides date and command");
    for (size_t i = 0; i < nx; i++) cr_assert_str_eq(kx[i], ky[i]);
    free(x);
    free(y);
    rm_rf(dir);
}

/* A rerun into a folder replaces the earlier run's outputs whole: after a
 * 20-frame run, --frames-at with two times leaves exactly two frames, the
 * old shapes go, and files no run writes stay. */
Test(outputs, rerun_leaves_only_its_own_files)
{
    char dir[] = "/tmp/buckle-oreplace-XXXXXX", cmd[2048], path[1200];
    cr_assert(mkdtemp(dir));
    /* 100 frames per simulated second over 0.19 s: frames at 0, 0.01, ..., 0.19 */
    snprintf(cmd, sizeof cmd, "%s run paper-fast --set filament.N=20 --set protocol.t_end=0.19 --set output.fps=100 "
             "--set output.shapes_at=0.0625 --set render.force_max=0.5 --quiet -o %s/r", bin(), dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(path, sizeof path, "%s/r/frames", dir);
    cr_assert_eq(count_prefix(path, "frame_"), 20);
    FILE *f;
    snprintf(path, sizeof path, "%s/r/notes.txt", dir);
    f = fopen(path, "w"); fputs("mine\n", f); fclose(f);
    snprintf(path, sizeof path, "%s/r/frames/notes.txt", dir);
    f = fopen(path, "w"); fputs("mine\n", f); fclose(f);
    snprintf(cmd, sizeof cmd, "%s run paper-fast --set filament.N=20 --set protocol.t_end=0.19 --set output.fps=100 "
             "--set output.shapes_at=0.1 --set render.force_max=0.5 --frames-at 0.05,0.1 --quiet -o %s/r", bin(), dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(path, sizeof path, "%s/r/frames", dir);
    cr_assert_eq(count_prefix(path, "frame_"), 2, "only this run's frames");
    cr_assert(exists(path, "frame_00001.png") && exists(path, "frame_00002.png") && exists(path, "notes.txt"));
    snprintf(path, sizeof path, "%s/r/shapes", dir);
    cr_assert_eq(count_prefix(path, "shape_t"), 2, "0.1 s and t_end only");
    cr_assert(!exists(path, "shape_t000000.062500000.csv"));
    snprintf(path, sizeof path, "%s/r", dir);
    cr_assert(exists(path, "notes.txt"), "an unrelated file stays");
    rm_rf(dir);
}

/* A run that cannot start loses nothing of the earlier run in its folder:
 * its frames encoder (ISA-L asked for and not loadable) or its GL back end
 * (OSMesa asked for and not loadable) fails before any output is replaced,
 * and every file of the earlier run is still there, byte for byte. */
Test(outputs, a_run_that_cannot_start_keeps_the_earlier_outputs)
{
    char dir[] = "/tmp/buckle-okeep-XXXXXX", cmd[2048];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s run " QUICK " --frames-at 0.05 -o %s/r && cp -r %s/r %s/copy", bin(), dir, dir,
             dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    static const char *const fails[][3] = {
        {"BUCKLE_ISAL_LIB=/nonexistent/libisal.so", "--set frames.png_deflate=isal", "BUCKLE_ISAL_LIB"},
        {"BUCKLE_OSMESA_LIB=/nonexistent/libOSMesa.so", "--set render.backend=osmesa", "BUCKLE_OSMESA_LIB"},
    };
    for (size_t i = 0; i < sizeof fails / sizeof fails[0]; i++) {
        snprintf(cmd, sizeof cmd, "%s %s run " QUICK " --frames-at 0.05 %s -o %s/r", fails[i][0], bin(), fails[i][1],
                 dir);
        cr_assert_neq(sh(cmd), 0, "case %zu must fail", i);
        cr_assert(strstr(err_text, fails[i][2]), "case %zu: %s", i, err_text);
        cr_expect(!strstr(err_text, "; also "), "case %zu: one failure, told once: %s", i, err_text);
        /* diff -r exits 0 only when both trees hold the same files with the same bytes */
        snprintf(cmd, sizeof cmd, "diff -r %s/copy %s/r", dir, dir);
        cr_assert_eq(sh(cmd), 0, "case %zu: the earlier outputs changed: %s", i, err_text);
    }
    char path[1200];
    snprintf(path, sizeof path, "%s/r/frames", dir);
    cr_assert(exists(path, "frame_00001.png"), "the earlier frame is there");
    snprintf(path, sizeof path, "%s/r", dir);
    cr_assert(exists(path, "forces.csv") && exists(path, "run.txt"));
    rm_rf(dir);
}

/* Nor does it leave a folder it made, or a frames/ it made in one that had
 * none; and it says that nothing was written instead of counting outputs. */
Test(outputs, a_run_that_cannot_start_makes_no_folder_and_says_so)
{
    char dir[] = "/tmp/buckle-onone-XXXXXX", cmd[2048], path[1200];
    cr_assert(mkdtemp(dir));
    const char *fail = "BUCKLE_OSMESA_LIB=/nonexistent/libOSMesa.so";
    const char *quick = "paper-fast --set filament.N=30 --set protocol.t_end=0.1 --set output.shapes_at=0.0625 "
                        "--frames-at 0.05";
    snprintf(cmd, sizeof cmd, "%s %s run %s --set render.backend=osmesa -o %s/new/deeper", fail, bin(), quick, dir);
    cr_assert_neq(sh(cmd), 0, "must fail");
    cr_assert(strstr(err_text, "BUCKLE_OSMESA_LIB"), "fails for its GL: %s", err_text);
    cr_expect(strstr(err_text, "stopped before writing anything"), "%s", err_text);
    cr_expect(!strstr(err_text, "outputs in") && !strstr(err_text, "frames in"), "no count of outputs: %s", err_text);
    snprintf(path, sizeof path, "%s/new", dir);
    cr_expect_neq(access(path, F_OK), 0, "%s was made and left", path);
    /* a folder of a frames-off run, then a frames run that cannot start */
    snprintf(cmd, sizeof cmd, "%s run %s --quiet --no-frames -o %s/off && cp -r %s/off %s/copy", bin(), quick, dir, dir,
             dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(cmd, sizeof cmd, "%s %s run %s --quiet --set render.backend=osmesa -o %s/off", fail, bin(), quick, dir);
    cr_assert_neq(sh(cmd), 0, "must fail");
    cr_assert(strstr(err_text, "BUCKLE_OSMESA_LIB"), "fails for its GL: %s", err_text);
    snprintf(path, sizeof path, "%s/off/frames", dir);
    cr_expect_neq(access(path, F_OK), 0, "an empty %s was left", path);
    snprintf(cmd, sizeof cmd, "diff -r %s/copy %s/off", dir, dir);
    cr_expect_eq(sh(cmd), 0, "the earlier outputs changed: %s", err_text);
    rm_rf(dir);
}

/* What bk_mkdir_p_made reports it made is what mkdir -p made, folder by
 * folder (the truth: which folders exist before and after), and
 * bk_mkdir_undo removes exactly those, and none that holds a file. */
Test(outputs, mkdir_reports_the_folders_it_made_and_undo_removes_only_those)
{
    char dir[] = "/tmp/buckle-omk-XXXXXX", path[1200], base[1200];
    cr_assert(mkdtemp(dir));
    bk_err e;
    size_t made = 99;
    snprintf(path, sizeof path, "%s/a/b/c/", dir);   /* a trailing slash too */
    cr_assert_eq(bk_mkdir_p_made(path, &made, &e), 0, "%s", e.msg);
    snprintf(base, sizeof base, "%s/a", dir);
    cr_expect_eq(made, strlen(base), "made from %s: %zu, not %zu", base, strlen(base), made);
    snprintf(base, sizeof base, "%s/a/b/c", dir);
    cr_expect_eq(access(base, F_OK), 0);
    cr_assert_eq(bk_mkdir_p_made(path, &made, &e), 0, "%s", e.msg);
    cr_expect_eq(made, 0, "nothing new: %zu", made);
    snprintf(path, sizeof path, "%s/a/b/d/e", dir);
    cr_assert_eq(bk_mkdir_p_made(path, &made, &e), 0, "%s", e.msg);
    snprintf(base, sizeof base, "%s/a/b/d", dir);
    cr_expect_eq(made, strlen(base));
    bk_mkdir_undo(path, made);
    cr_expect_neq(access(base, F_OK), 0, "%s made and left", base);
    snprintf(base, sizeof base, "%s/a/b", dir);
    cr_expect_eq(access(base, F_OK), 0, "%s was there before and went", base);
    /* a folder with a file in it stays, and so do its parents */
    snprintf(path, sizeof path, "%s/f/g", dir);
    cr_assert_eq(bk_mkdir_p_made(path, &made, &e), 0, "%s", e.msg);
    snprintf(base, sizeof base, "%s/f/g/keep.csv", dir);
    FILE *f = fopen(base, "w");
    cr_assert(f);
    fclose(f);
    bk_mkdir_undo(path, made);
    cr_expect_eq(access(base, F_OK), 0, "%s went", base);
    /* a path it cannot make: an error, and *made what it made before (here nothing) */
    snprintf(path, sizeof path, "%s/f/g/keep.csv/x", dir);
    made = 99;
    cr_expect_neq(bk_mkdir_p_made(path, &made, &e), 0);
    cr_expect_eq(made, 0);
    rm_rf(dir);
}

/* Each of these used to fail only after the physics (exit 1): now exit 2,
 * with the file:line or --set key, and no forces.csv. The default colour
 * scale (render.force_max = 0) renders in a second pass, after the data. */
Test(outputs, late_failures_now_stop_before_the_run)
{
    char dir[] = "/tmp/buckle-olate-XXXXXX", cmd[2048], path[1200], ini[1200];
    cr_assert(mkdtemp(dir));
    snprintf(ini, sizeof ini, "%s/white.ini", dir);
    FILE *f = fopen(ini, "w");
    fputs("[protocol]\nt_end = 0.1 s\n\n[render]\nbackground = white\n", f);
    fclose(f);
    struct { const char *args, *needle; int ffmpeg; } cases[] = {
        {"%s run %s --set filament.N=30 --quiet -o %s/out", "white.ini:5: render.background", 0},
        {"%s run " QUICK " --set render.font=/nonexistent/font.ttf -o %s/out", "--set render.font", 0},
        {"%s run " QUICK " --frames-at 0.05,0.5 -o %s/out", "--set frames.at: 0.5 s is after t_end", 0},
        {"%s run " QUICK " --set output.shapes_at=0.2 -o %s/out", "--set output.shapes_at: 0.2 s is after t_end", 0},
        {"%s run " QUICK " --movie /nonexistent/dir/m.mp4 -o %s/out", "does not exist", 0},
        {"%s run " QUICK " --movie %s/m.gif -o %s/out", "cannot write H.264", 1},
        {"%s run " QUICK " --movie %s/m.webm -o %s/out", "cannot write H.264", 1},
    };
    int have_ffmpeg = system("ffmpeg -version >/dev/null 2>&1") == 0;
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        if (cases[i].ffmpeg && !have_ffmpeg) continue;
        if (i == 0) snprintf(cmd, sizeof cmd, cases[i].args, bin(), ini, dir);
        else if (cases[i].ffmpeg) snprintf(cmd, sizeof cmd, cases[i].args, bin(), dir, dir);
        else snprintf(cmd, sizeof cmd, cases[i].args, bin(), dir);
        cr_assert_eq(sh(cmd), 2, "case %zu: %s", i, err_text);
        cr_assert(strstr(err_text, cases[i].needle), "case %zu: %s", i, err_text);
        snprintf(path, sizeof path, "%s/out/forces.csv", dir);
        cr_assert_neq(access(path, F_OK), 0, "case %zu: nothing simulated", i);
    }
    /* a background image that is not a PNG: decoded before the run, not
     * by the render thread after the physics */
    snprintf(cmd, sizeof cmd, "%s run " QUICK " --set render.background_image=%s -o %s/out", bin(), ini, dir);
    cr_assert_eq(sh(cmd), 2, "%s", err_text);
    cr_assert(strstr(err_text, "--set render.background_image") && strstr(err_text, "white.ini"), "%s", err_text);
    snprintf(path, sizeof path, "%s/out/forces.csv", dir);
    cr_assert_neq(access(path, F_OK), 0, "nothing simulated");
    snprintf(path, sizeof path, "%s", dir);
    cr_assert_eq(count_prefix(path, "m."), 0, "no trial movie left behind");
    rm_rf(dir);
}

/* A movie name with a quote, a dollar and a space: ffmpeg gets it as one
 * argument (no shell), and the movie has every frame: 0.1 s at 60 frames/s
 * is floor(6) + 1 = 7 frames. */
Test(outputs, movie_name_with_quote_works)
{
    if (system("ffmpeg -version >/dev/null 2>&1 && ffprobe -version >/dev/null 2>&1") != 0)
        cr_skip_test("ffmpeg is not installed");
    char dir[] = "/tmp/buckle-oquote-XXXXXX", cmd[2048], path[1200];
    cr_assert(mkdtemp(dir));
    snprintf(cmd, sizeof cmd, "%s run " QUICK " --set frames.movie_only=true --movie \"%s/it's \\$HOME x.mp4\" -o %s/r",
             bin(), dir, dir);
    cr_assert_eq(sh(cmd), 0, "%s", err_text);
    snprintf(path, sizeof path, "%s/it's $HOME x.mp4", dir);
    struct stat sb;
    cr_assert_eq(stat(path, &sb), 0, "the movie has its literal name");
    snprintf(cmd, sizeof cmd, "ffprobe -v error -count_frames -show_entries stream=nb_read_frames -of csv=p=0 "
             "\"%s/it's \\$HOME x.mp4\" > %s/probe.txt", dir, dir);
    cr_assert_eq(system(cmd), 0);
    snprintf(path, sizeof path, "%s/probe.txt", dir);
    size_t n;
    char *text = support_slurp(path, &n);
    cr_assert_eq(atoi(text), 7, "frames: %s", text);
    free(text);
    rm_rf(dir);
}
