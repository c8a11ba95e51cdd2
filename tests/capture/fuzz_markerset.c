/* tests/capture/fuzz_markerset.c: libFuzzer harness for the markerset reader, and validation
 * of what it accepts against the built-in humanoid.
 * KT_FUZZ_SEED_DIRS: markerset json
 * KT_FUZZ_MAX_LEN: 8192
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "capture/markerset.h"
#include "solver/humanoid.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static kt_skeleton *humanoid = NULL;
    if (!humanoid && kt_humanoid_create(&humanoid) != KT_OK)
        abort();
    char *text = kt_fuzz_text(data, size);
    if (!text)
        return 0;
    kt_markerset *ms = NULL;
    if (kt_markerset_read_string(text, "fuzz.json", &ms) == KT_OK) {
        kt_markerset_validate(ms, humanoid);
        kt_markerset_destroy(ms);
    }
    free(text);
    return 0;
}
