/* tsan_main: the threaded code run under ThreadSanitizer (make tsan).
 * Criterion's own process arena does not start under TSan, so this is a
 * plain program: each check returns 0 or 1, TSan aborts on any race
 * (halt_on_error=1), and the last line is "N passed, N failed". */
#include <gsl/gsl_errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "app/ensemble.h"
#include "app/run.h"

typedef int (*check_fn)(void);

static int check_ensemble_threads(void)
{
    static bk_scene s;
    bk_err err;
    if (bk_scene_load(&s, "paper-fast", &err) < 0 || bk_scene_set(&s, "filament.N=30", &err) < 0 ||
        bk_scene_set(&s, "protocol.t_end=0.07", &err) < 0 || bk_scene_set(&s, "output.shapes_at=0.0625", &err) < 0) {
        fprintf(stderr, "ensemble: %s\n", err.msg);
        return 1;
    }
    char dir[] = "/tmp/buckle-tsan-XXXXXX";
    if (!mkdtemp(dir)) return 1;
    bk_ensemble_opts o = {.members = 4, .seed = 1, .perturb_m = 1e-4, .perturb_modes = 6, .jobs = 2,
                          .dir = dir, .quiet = 1};
    int rc = bk_ensemble_run(&s, &o, &err);
    if (rc < 0) fprintf(stderr, "ensemble: %s\n", err.msg);
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) return 1;
    return rc < 0;
}

/* A run with frames: the simulation thread, the render thread and PNG
 * encoder threads (two, or started as needed), with back-pressure on a
 * short queue, and the static layer's rows shared by the encoders. */
static int pipeline_run(const char *encoders)
{
    static bk_scene s;
    bk_err err;
    const char *sets[] = {"filament.N=40", "protocol.t_end=0.2", "output.shapes_at=0.0625", encoders,
                          "output.fps=120"};
    if (bk_scene_load(&s, "paper-fast", &err) < 0) return 1;
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        if (bk_scene_set(&s, sets[i], &err) < 0) { fprintf(stderr, "pipeline: %s\n", err.msg); return 1; }
    char dir[] = "/tmp/buckle-tsan-XXXXXX";
    if (!mkdtemp(dir)) return 1;
    bk_run_opts ro = {.out_dir = dir, .quiet = 1};
    int rc = bk_run_execute(&s, &ro, &err);
    if (rc < 0) fprintf(stderr, "pipeline: %s\n", err.msg);
    char path[300];
    snprintf(path, sizeof path, "%s/frames/frame_00025.png", dir); /* 0.2 s at 120/s: 25 frames */
    FILE *f = fopen(path, "rb");
    if (f) fclose(f);
    else { fprintf(stderr, "pipeline: %s missing\n", path); rc = -1; }
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    if (system(cmd) != 0) return 1;
    return rc < 0;
}

static int check_pipeline_threads(void) { return pipeline_run("frames.encoders=2"); }
static int check_pipeline_auto(void) { return pipeline_run("frames.encoders=0"); }

int main(void)
{
    gsl_set_error_handler_off(); /* as buckle's main: GSL failures come back as codes */
    struct { const char *name; check_fn fn; } checks[] = {
        {"ensemble with 2 worker threads", check_ensemble_threads},
        {"frames pipeline: simulation, render and 2 encoder threads", check_pipeline_threads},
        {"frames pipeline: encoder threads started as needed", check_pipeline_auto},
    };
    int passed = 0, failed = 0;
    for (size_t i = 0; i < sizeof checks / sizeof checks[0]; i++) {
        int bad = checks[i].fn();
        printf("[%s] %s\n", bad ? "FAIL" : "PASS", checks[i].name);
        if (bad) failed++;
        else passed++;
    }
    printf("%d passed, %d failed\n", passed, failed);
    return failed != 0;
}
