/* tests/retarget/fuzz_effector_keys.c: libFuzzer harness for the effector keys reader; every
 * curve it accepts is evaluated across and beyond its key times.
 * KT_FUZZ_SEED_DIRS: effector_keys json
 * KT_FUZZ_MAX_LEN: 4096
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "retarget/effector_keys.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = kt_fuzz_text(data, size);
    if (!text)
        return 0;
    kt_effector_keys *keys = NULL;
    if (kt_effector_keys_parse(text, "fuzz.json", &keys) == KT_OK) {
        for (size_t i = 0; i < kt_effector_keys_count(keys); ++i)
            for (double t = -1.0; t <= 5.0; t += 0.25) {
                kt_effector_sample s;
                kt_effector_keys_eval(keys, i, t, 1.0 / 30.0, &s);
            }
        kt_effector_keys_destroy(keys);
    }
    free(text);
    return 0;
}
