/* tests/cli/fuzz_project.c: the project.json reader (cli/pipeline_project.c) on arbitrary
 * bytes: never crashes, leaks or accepts a project that breaks its own invariants.
 * KT_FUZZ_SEED_DIRS: project
 * KT_FUZZ_MAX_LEN: 4096 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cli/pipeline.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = malloc(size + 1);
    if (!text)
        return 0;
    memcpy(text, data, size);
    text[size] = '\0';
    kt_project p;
    if (kt_project_read_string(text, "fuzz.json", "base", &p) == KT_OK) {
        /* what the reader accepts is a runnable shape: cameras or synth, characters */
        if (!(p.has_synth || (p.camera_count > 0 && p.markerset)) || p.character_count == 0 ||
            p.character_count > KT_PROJECT_MAX_CHARACTERS)
            abort();
        for (size_t i = 0; i < p.camera_count; ++i)
            if (!p.videos[i] || !p.camera_files[i])
                abort();
        kt_project_release(&p);
    }
    free(text);
    return 0;
}
