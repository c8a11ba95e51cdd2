/* libFuzzer harness for the tracks sidecar reader (datasets/tracks_file.h). Not part of
 * the ctest build (test_tracks_file.c runs a fixed-seed mutation pass instead); run with
 *
 *   clang -std=c11 -D_POSIX_C_SOURCE=200809L -I. -g -O1 -fsanitize=fuzzer,address,undefined \
 *         tests/datasets/fuzz_tracks_file.c datasets/tracks_file_read.c datasets/trc.c \
 *         datasets/text_reader.c capture/tracks.c solver/[a-z]*.c core/[a-z]*.c -ljansson -lpthread -lm \
 *         -o fuzz_tracks_file
 *   ./fuzz_tracks_file -max_total_time=60
 */
#include <stdint.h>

#include "datasets/tracks_file.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_marker_tracks *t = NULL;
    if (kt_tracks_sidecar_read_string("fuzz.tracks", (const char *)data, size, &t) == KT_OK)
        kt_marker_tracks_destroy(t);
    return 0;
}
