/* tests/datasets/fuzz_bvh.c: libFuzzer harness for the BVH reader, and the writer over
 * whatever clip it accepts (tests/CMakeLists.txt builds it with -fsanitize=fuzzer under
 * clang, and with tests/fuzz_replay.c everywhere).
 * KT_FUZZ_SHARED_SEEDS: bvh/01_01.bvh bvh/131_01.bvh bvh/131_03.bvh
 * KT_FUZZ_MAX_LEN: 8192
 */
#include <stdint.h>
#include <stdio.h>

#include "datasets/bvh.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_motion *m = NULL;
    if (kt_bvh_read_mem("fuzz.bvh", (const char *)data, size, NULL, &m) != KT_OK)
        return 0;
    FILE *f = fopen("/dev/null", "w");
    if (f) {
        kt_bvh_write_stream(f, m, NULL);
        fclose(f);
    }
    kt_motion_destroy(m);
    return 0;
}
