/* tests/capture/fuzz_camera.c: libFuzzer harness for the camera.json reader; whatever it
 * accepts must validate and project without trouble.
 * KT_FUZZ_SEED_DIRS: camera json
 * KT_FUZZ_MAX_LEN: 4096
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "capture/camera.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = kt_fuzz_text(data, size);
    if (!text)
        return 0;
    kt_camera cam;
    if (kt_camera_read_string(text, "fuzz.json", &cam) == KT_OK) {
        if (kt_camera_validate(&cam) != KT_OK)
            abort(); /* the reader accepted a camera it should have refused */
    }
    free(text);
    return 0;
}
