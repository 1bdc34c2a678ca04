/* fuzz_scene: the scene parser with units (INI text through
 * bk_scene_load_text), then every line again as a --set assignment
 * (set-by-key), then the cross-field validation. Invariant: no crash, no
 * sanitizer report, and every failure has a message. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "app/scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static bk_scene scene;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    bk_err err = {0};
    if (bk_scene_load_text(&scene, "fuzz.ini", (const char *)data, size, &err) < 0) {
        if (!err.msg[0]) abort();
        return 0;
    }
    char *copy = malloc(size + 1);
    if (!copy) return 0;
    memcpy(copy, data, size);
    copy[size] = 0;
    for (char *save = copy, *line; (line = strsep(&save, "\n"));)
        if (strchr(line, '=') && bk_scene_set(&scene, line, &err) < 0 && !err.msg[0]) abort();
    free(copy);
    /* validation may read initial.csv: keep it off the file system */
    if (scene.shape == BK_SHAPE_CSV) scene.shape = BK_SHAPE_MODE1;
    if (bk_scene_validate(&scene, &err) < 0 && !err.msg[0]) abort();
    return 0;
}
