/* tests/datasets/fuzz_tracks_file.c: libFuzzer harness for the tracks sidecar reader
 * (datasets/tracks_file.h); tests/CMakeLists.txt builds it (docs/fuzzing.md).
 * KT_FUZZ_SEED_DIRS: tracks
 * KT_FUZZ_MAX_LEN: 4096
 */
#include <stdint.h>

#include "datasets/tracks_file.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_marker_tracks *t = NULL;
    if (kt_tracks_sidecar_read_string("fuzz.tracks", (const char *)data, size, &t) == KT_OK)
        kt_marker_tracks_destroy(t);
    return 0;
}
