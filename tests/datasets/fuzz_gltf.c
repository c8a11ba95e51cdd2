/* libFuzzer harness for the glTF character loader (kt_gltf_read_memory). Not part of the
 * ctest build (test_gltf_read.c runs a fixed-seed mutation pass instead); build it from a
 * configured tree with
 *
 *   clang -std=c11 -D_POSIX_C_SOURCE=200809L -I. -g -O1 -fsanitize=fuzzer,address,undefined \
 *         tests/datasets/fuzz_gltf.c build/datasets/libkt_datasets.a build/capture/libkt_capture.a \
 *         build/solver/libkt_solver.a build/core/libkt_core.a -ltinygltf -lstdc++ -ljansson -lpthread -lm \
 *         -o fuzz_gltf
 *   ./fuzz_gltf -max_total_time=60 ../shared/data/gltf
 */
#include <stdint.h>
#include <stdio.h>

#include "datasets/gltf_read.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_gltf_character *c = NULL;
    if (kt_gltf_read_memory(data, size, "fuzz.glb", NULL, NULL, &c) == KT_OK)
        kt_gltf_character_destroy(c);
    return 0;
}
