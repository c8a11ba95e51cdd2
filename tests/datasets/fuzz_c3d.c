/* tests/datasets/fuzz_c3d.c: libFuzzer harness for the C3D reader; whatever it accepts is
 * written back to memory and read again, which must succeed.
 * KT_FUZZ_SHARED_SEEDS: opensim/walking2.c3d
 * KT_FUZZ_MAX_LEN: 16384
 */
#include <stdint.h>
#include <stdlib.h>

#include "capture/tracks.h"
#include "datasets/c3d.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_marker_tracks *t = NULL;
    if (kt_c3d_read_memory(data, size, "fuzz.c3d", NULL, &t, NULL) != KT_OK)
        return 0;
    void *out = NULL;
    size_t out_size = 0;
    if (kt_c3d_write_memory(t, NULL, &out, &out_size) == KT_OK) {
        kt_marker_tracks *again = NULL;
        if (kt_c3d_read_memory(out, out_size, "rewritten.c3d", NULL, &again, NULL) != KT_OK)
            abort(); /* our own output must read back */
        kt_marker_tracks_destroy(again);
        free(out);
    }
    kt_marker_tracks_destroy(t);
    return 0;
}
