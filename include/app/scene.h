/* scene: everything a run is told, from a preset, an INI file and --set
 * overrides; validated, in SI units, with the line each value came from.
 * The parameters are declared once, in the option tables of scene.c. */
#ifndef BK_APP_SCENE_H
#define BK_APP_SCENE_H

#include <stdio.h>

#include "camera/camera.h"
#include "base/option.h"
#include "physics/integrate.h"
#include "physics/model.h"
#include "physics/protocol.h"
#include "render/frame.h"

typedef enum { BK_SHAPE_MODE1 = 0, BK_SHAPE_MODES = 1, BK_SHAPE_CSV = 2, BK_SHAPE_TRACKED = 3 } bk_shape_kind;

typedef struct bk_scene {
    char name[BK_OPT_STRLEN];       /* run name: preset name or file stem */
    char source[BK_OPT_STRLEN];     /* where it came from, for messages */
    char origin[BK_OPT_STRLEN];     /* a run record's [record] scene: the first source, kept on re-runs */
    /* [filament], [clamp] and [protocol]: the physics core's own tables */
    bk_filament filament;
    bk_protocol_params proto;
    /* [integrator]: the physics core's own table (physics/integrate.h) */
    bk_integ_opts integ;
    /* [protocol] trajectory, [initial], [output], [frames]: the scene's own table */
#define BK_OPTION_MEMBERS
#include "app/scene_options.def"
    /* [render] and [camera]: the renderer's and the camera's own tables */
    bk_render_opts render;
    bk_camera_calib camera;
    /* where each option was last set: its line in `source`; 0 = default,
     * -1 = --set on the command line; indexed like bk_scene_option() */
    int line[256];
} bk_scene;

/* The scene as option groups, one per INI section, in the order of --help,
 * run.txt and the README: [filament] [clamp] [protocol] [initial]
 * [integrator] [output] [frames] [render] [camera]. Returns the count. */
#define BK_SCENE_MAX_GROUPS 12
size_t bk_scene_groups(bk_scene *s, bk_optgroup *g, size_t cap);

/* Every option a scene has, across the scene's, the renderer's and the
 * camera's tables: i = 0 .. bk_scene_option_count()-1. */
size_t bk_scene_option_count(void);
const bk_option *bk_scene_option(size_t i);

/* Defaults, then the preset or file `what` (a preset name, or a path). */
int bk_scene_load(bk_scene *s, const char *what, bk_err *err);
/* Defaults, then the INI text (len bytes); `name` stands for the file in
 * messages (and gives the run name). */
int bk_scene_load_text(bk_scene *s, const char *name, const char *text, size_t len, bk_err *err);
/* One "section.key=value" override (from --set). */
int bk_scene_set(bk_scene *s, const char *assignment, bk_err *err);
/* Cross-field checks, after all overrides; messages cite file:line. */
int bk_scene_validate(bk_scene *s, bk_err *err);
/* A run stops when the moving end reaches the fixed clamp (x <= 0) or
 * leaves the box of this many filament lengths around it: no physical run
 * of the model gets there. */
#define BK_SCENE_BOX_L 3.0

/* The physical-sanity and size limits of a scene (scene_limits.c), part
 * of bk_scene_validate. */
int bk_scene_check_limits(const bk_scene *s, bk_err *err);
/* "file:line: msg" (or "--set section.key: msg") for option section.key. */
int bk_scene_fail(const bk_scene *s, const char *section, const char *key, bk_err *err, const char *msg);

/* Fails with msg prefixed by where (section, key) was set: "file:line: ",
 * "--set section.key: ", or the scene's source; bad input. Returns -1. */
int bk_scene_fail_at(const bk_scene *s, const char *section, const char *key, bk_err *err, const char *msg);

/* Names of the built-in presets, NULL-terminated. */
const char *const *bk_scene_presets(void);

/* Every resolved parameter with its unit and doc, one per line, INI style. */
void bk_scene_write(const bk_scene *s, FILE *f);

#endif
