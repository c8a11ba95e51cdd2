/* tests/datasets/fuzz_trc.c: libFuzzer harness for the TRC reader.
 * KT_FUZZ_SHARED_SEEDS: opensim/subject01_walk1.trc opensim/std_walking2_markers.trc
 * KT_FUZZ_MAX_LEN: 8192
 */
#include <stdint.h>

#include "datasets/trc.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_marker_tracks *t = NULL;
    kt_trc_info info;
    if (kt_trc_read_string("fuzz.trc", (const char *)data, size, &t, &info) == KT_OK) {
        kt_trc_info_release(&info);
        kt_marker_tracks_destroy(t);
    }
    return 0;
}
