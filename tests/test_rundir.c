/* Tests of io/rundir and io/csv: every reader of a run folder finds its
 * columns by name, so a folder whose CSV columns are reordered must give
 * the same numbers as the folder as written: the table reader, `ensemble
 * --collect`, `figures` (Table I) and initial.shape = csv. Also the reader's
 * file:line errors, and run.txt read back as INI. */
#include <criterion/criterion.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "support_files.h"
#include "cli/commands.h"
#include "app/ensemble.h"
#include "app/run.h"
#include "io/csv.h"
#include "io/rundir.h"
#include "plot/figure.h"

static void release_font_caches(void) { bk_fig_release_caches(); }
TestSuite(rundir, .fini = release_font_caches);

/* Rewrites a CSV with its columns in reverse order (comments kept). */
static void reverse_columns(const char *path)
{
    char *text = support_slurp(path, NULL), *save = NULL;
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f);
    for (char *line = strtok_r(text, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        if (line[0] == '#') { fprintf(f, "%s\n", line); continue; }
        char *cell[64], *s2 = NULL;
        size_t n = 0;
        for (char *c = strtok_r(line, ",", &s2); c && n < 64; c = strtok_r(NULL, ",", &s2)) cell[n++] = c;
        for (size_t k = n; k-- > 0;) fprintf(f, "%s%s", cell[k], k ? "," : "\n");
    }
    fclose(f);
    free(text);
}

static void small_scene(bk_scene *s)
{
    bk_err err;
    cr_assert_eq(bk_scene_load(s, "paper-fast", &err), 0, "%s", err.msg);
    cr_assert_eq(bk_scene_set(s, "filament.N=40", &err), 0);
    cr_assert_eq(bk_scene_set(s, "protocol.t_end=0.08", &err), 0);
    cr_assert_eq(bk_scene_set(s, "output.shapes_at=0.0625", &err), 0);
    cr_assert_eq(bk_scene_set(s, "frames.enabled=false", &err), 0);
}

static void copy_tree(const char *from, const char *to)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "cp -r '%s' '%s'", from, to);
    cr_assert_eq(system(cmd), 0);
}

static void remove_tree(const char *dir)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    cr_assert_eq(system(cmd), 0);
}

static void reverse_run(const char *dir)
{
    char p[1200];
    snprintf(p, sizeof p, "%s/" BK_RUNDIR_FORCES, dir);
    reverse_columns(p);
    snprintf(p, sizeof p, "%s/" BK_RUNDIR_KAPPA, dir);
    reverse_columns(p);
    snprintf(p, sizeof p, "%s/shapes/shape_t000000.062500000.csv", dir);
    reverse_columns(p);
}

static void same_table(const char *a, const char *b, const bk_rundir_format *fmt)
{
    bk_csv_table ta, tb;
    bk_err err;
    cr_assert_eq(bk_rundir_table_read(a, fmt, &ta, &err), 0, "%s", err.msg);
    cr_assert_eq(bk_rundir_table_read(b, fmt, &tb, &err), 0, "%s", err.msg);
    cr_assert_eq(ta.n, tb.n);
    cr_assert_gt(ta.n, 2);
    for (size_t k = 0; k < fmt->ncol; k++)
        for (size_t i = 0; i < ta.n; i++) {
            double x = ta.col[k][i], y = tb.col[k][i];
            cr_assert((isnan(x) && isnan(y)) || x == y, "%s row %zu column %s: %g vs %g", b, i, fmt->col[k].name, x, y);
        }
    bk_csv_table_free(&ta);
    bk_csv_table_free(&tb);
}

/* Runs `buckle figures` in-process with stdout and stderr silenced. */
static int figures(const char *dir, const char *out)
{
    char *argv[] = {"figures", (char *)dir, "--fig", "5", "--format", "svg", "-o", (char *)out};
    fflush(stdout);
    fflush(stderr);
    int so = dup(1), se = dup(2);
    FILE *null = fopen("/dev/null", "w");
    dup2(fileno(null), 1);
    dup2(fileno(null), 2);
    int rc = bk_cmd_figures(8, argv);
    fflush(stdout);
    fflush(stderr);
    dup2(so, 1);
    dup2(se, 2);
    close(so);
    close(se);
    fclose(null);
    return rc;
}

Test(rundir, every_reader_gives_the_same_numbers_with_the_columns_reordered)
{
    static bk_scene s;
    small_scene(&s);
    char root[] = "/tmp/buckle-rundir-XXXXXX", ens[300], rev[300], a[600], b[600];
    cr_assert_not_null(mkdtemp(root));
    snprintf(ens, sizeof ens, "%s/ens", root);
    snprintf(rev, sizeof rev, "%s/rev", root);
    bk_err err;
    bk_ensemble_opts o = {.members = 3, .seed = 5, .perturb_m = 2e-4, .perturb_modes = 6, .jobs = 1, .dir = ens, .quiet = 1};
    cr_assert_eq(bk_ensemble_run(&s, &o, &err), 0, "%s", err.msg);
    copy_tree(ens, rev);
    for (int k = 0; k < 3; k++) {
        snprintf(a, sizeof a, "%s/member_%04d", rev, k);
        reverse_run(a);
    }
    /* the table reader */
    static const bk_rundir_format *const fmts[2] = {&bk_rundir_forces, &bk_rundir_kappa};
    for (int f = 0; f < 2; f++) {
        snprintf(a, sizeof a, "%s/member_0001/%s", ens, fmts[f]->file);
        snprintf(b, sizeof b, "%s/member_0001/%s", rev, fmts[f]->file);
        same_table(a, b, fmts[f]);
    }
    snprintf(a, sizeof a, "%s/member_0001/shapes/shape_t000000.062500000.csv", ens);
    snprintf(b, sizeof b, "%s/member_0001/shapes/shape_t000000.062500000.csv", rev);
    same_table(a, b, &bk_rundir_shape);
    /* ensemble --collect (times from run.txt) */
    cr_assert_eq(bk_ensemble_collect(rev, NULL, 0, &err), 0, "%s", err.msg);
    snprintf(a, sizeof a, "%s/" BK_RUNDIR_ENSEMBLE, ens);
    snprintf(b, sizeof b, "%s/" BK_RUNDIR_ENSEMBLE, rev);
    char *ta = support_slurp(a, NULL), *tb = support_slurp(b, NULL);
    cr_expect_str_eq(ta, tb, "ensemble.csv differs with the members' columns reordered");
    free(ta);
    free(tb);
    /* figures: Table I of the ensemble folder (member 1 and the quantiles) */
    char oa[400], ob[400];
    snprintf(oa, sizeof oa, "%s/figs-a", root);
    snprintf(ob, sizeof ob, "%s/figs-b", root);
    snprintf(a, sizeof a, "%s/" BK_RUNDIR_MEMBERS, rev);
    reverse_columns(a);
    cr_assert_eq(figures(ens, oa), 0);
    cr_assert_eq(figures(rev, ob), 0);
    snprintf(a, sizeof a, "%s/table1.csv", oa);
    snprintf(b, sizeof b, "%s/table1.csv", ob);
    ta = support_slurp(a, NULL);
    tb = support_slurp(b, NULL);
    cr_expect_str_eq(ta, tb, "table1.csv differs with the columns reordered");
    cr_expect(strstr(ta, ",3,") != NULL, "three members in Table I: %s", ta);
    free(ta);
    free(tb);
    /* initial.shape = csv: the same beads from the reordered shapes/ file */
    double *r[2];
    for (int k = 0; k < 2; k++) {
        char set[700];
        snprintf(set, sizeof set, "initial.csv=%s/member_0002/shapes/shape_t000000.062500000.csv", k ? rev : ens);
        cr_assert_eq(bk_scene_set(&s, "initial.shape=csv", &err), 0, "%s", err.msg);
        cr_assert_eq(bk_scene_set(&s, set, &err), 0, "%s", err.msg);
        bk_model m;
        bk_protocol_params pp;
        bk_integ_opts io;
        cr_assert_eq(bk_run_setup(&s, &m, &pp, &r[k], &io, &err), 0, "%s", err.msg);
    }
    for (size_t i = 0; i < 2 * 41; i++) cr_expect_eq(r[0][i], r[1][i], "bead coordinate %zu", i);
    free(r[0]);
    free(r[1]);
    remove_tree(root);
}

Test(rundir, csv_errors_name_file_line_and_column)
{
    char path[] = "/tmp/buckle-csv-XXXXXX";
    int fd = mkstemp(path);
    cr_assert_geq(fd, 0);
    close(fd);
    bk_csv_table t;
    bk_err err;
    const bk_csv_col cols[2] = {{"t_s", 0}, {"kappaL", BK_CSV_NAN_OK}};
    /* NaN where the column allows it; reordered and extra columns */
    support_write(path, "# comment\nkappaL,extra,t_s\nnan,x,0.5\n3.25,y,1\n");
    cr_assert_eq(bk_csv_read(path, cols, 2, &t, &err), 0, "%s", err.msg);
    cr_expect_eq(t.n, 2);
    cr_expect(isnan(t.col[1][0]));
    cr_expect_eq(t.col[0][1], 1.0);
    cr_expect_eq(t.col[1][1], 3.25);
    cr_expect_eq(t.line[1], 4);
    bk_csv_table_free(&t);
    /* NaN where it does not */
    support_write(path, "t_s,kappaL\n0,1\nnan,2\n");
    cr_expect_eq(bk_csv_read(path, cols, 2, &t, &err), -1);
    char want[300];
    snprintf(want, sizeof want, "%s:3: column t_s (field 1) must be a finite number", path);
    cr_expect(strstr(err.msg, want) != NULL, "got \"%s\"", err.msg);
    cr_expect_eq(err.cls, BK_ERR_INPUT);
    /* a missing column, named */
    support_write(path, "t_s,kappa\n0,1\n");
    cr_expect_eq(bk_csv_read(path, cols, 2, &t, &err), -1);
    cr_expect(strstr(err.msg, ":1: the header has no column kappaL") != NULL, "got \"%s\"", err.msg);
    /* a cell that is not a number */
    support_write(path, "t_s,kappaL\n0,1\n0.5,abc\n");
    cr_expect_eq(bk_csv_read(path, cols, 2, &t, &err), -1);
    cr_expect(strstr(err.msg, ":3: column kappaL (field 2) is not a number: \"abc\"") != NULL, "got \"%s\"", err.msg);
    remove(path);
}

Test(rundir, run_record_reads_back_as_ini)
{
    char dir[] = "/tmp/buckle-record-XXXXXX", path[300];
    cr_assert_not_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/" BK_RUNDIR_RECORD, dir);
    FILE *f = fopen(path, "w");
    cr_assert_not_null(f);
    bk_rundir_record rec = {"9.9", "preset paper-fast", "ok", 1000, 8.25e-7, 0.002, 4 * M_PI * M_PI * 8.25e-7 / 0.09, 1.5,
                            NULL, NULL};
    bk_rundir_record_write(f, &rec);
    fputs("\n[filament]\nL = 0.3 ; [m]\n\n[protocol]\nv0 = 0.62 cm/s\n\n[output]\nshapes_at = 0.5,2,33.3\n", f);
    fclose(f);
    bk_rundir_info info;
    bk_err err;
    cr_assert_eq(bk_rundir_info_read(dir, &info, &err), 0, "%s", err.msg);
    cr_expect_str_eq(info.scene, "preset paper-fast");
    cr_expect_eq(info.EI_Nm2, 8.25e-7);
    cr_expect_float_eq(info.Pc_N, 4 * M_PI * M_PI * 8.25e-7 / 0.09, 1e-8 * info.Pc_N); /* %.9g */
    cr_expect_eq(info.L_m, 0.3);
    cr_expect_float_eq(info.v0_mps, 0.0062, 1e-15);
    cr_expect_eq(info.shapes_at_s.n, 3);
    cr_expect_eq(info.shapes_at_s.v[2], 33.3);
    cr_expect(isnan(info.E_Pa), "absent keys are NaN");
    /* a malformed value names run.txt:line and the key: the third line appended */
    f = fopen(path, "r");
    int lines = 0;
    for (int ch; (ch = fgetc(f)) != EOF;) lines += ch == '\n';
    fclose(f);
    f = fopen(path, "a");
    fputs("\n[filament]\nE = 2.5 parsecs\n", f);
    fclose(f);
    cr_expect_eq(bk_rundir_info_read(dir, &info, &err), -1);
    char where[64];
    snprintf(where, sizeof where, "run.txt:%d: filament.E", lines + 3);
    cr_expect(strstr(err.msg, where) != NULL, "got \"%s\", expected %s", err.msg, where);
    cr_expect_eq(err.cls, BK_ERR_INPUT);
    remove(path);
    rmdir(dir);
}
