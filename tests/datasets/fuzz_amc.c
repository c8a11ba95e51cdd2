/* tests/datasets/fuzz_amc.c: libFuzzer harness for the AMC motion reader, against CMU
 * subject 01's skeleton (../shared/data/bvh/01.asf, read once).
 * KT_FUZZ_SHARED_SEEDS: bvh/01_01.amc
 * KT_FUZZ_MAX_LEN: 8192
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "datasets/asf_amc.h"
#include "tests/kt_fuzz.h"

static kt_asf *skeleton(void)
{
    static kt_asf *asf = NULL;
    if (!asf) {
        FILE *f = fopen(KT_SHARED_DATA "/bvh/01.asf", "rb");
        if (!f)
            abort(); /* the harness cannot run without it */
        static char text[1 << 16];
        size_t n = fread(text, 1, sizeof text, f);
        fclose(f);
        if (kt_asf_read_memory("01.asf", text, n, NULL, &asf) != KT_OK)
            abort();
    }
    return asf;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_motion *m = NULL;
    if (kt_amc_read_memory(skeleton(), "fuzz.amc", (const char *)data, size, &m) == KT_OK)
        kt_motion_destroy(m);
    return 0;
}
