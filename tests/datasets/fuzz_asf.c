/* tests/datasets/fuzz_asf.c: libFuzzer harness for the ASF skeleton reader.
 * KT_FUZZ_SHARED_SEEDS: bvh/01.asf
 * KT_FUZZ_MAX_LEN: 8192
 */
#include <stdint.h>

#include "datasets/asf_amc.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_asf *asf = NULL;
    if (kt_asf_read_memory("fuzz.asf", (const char *)data, size, NULL, &asf) == KT_OK)
        kt_asf_destroy(asf);
    return 0;
}
