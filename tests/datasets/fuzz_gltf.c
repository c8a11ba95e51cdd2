/* tests/datasets/fuzz_gltf.c: libFuzzer harness for the glTF character loader
 * (kt_gltf_read_memory); tests/CMakeLists.txt builds it (docs/fuzzing.md).
 * KT_FUZZ_SHARED_SEEDS: gltf/RiggedSimple.glb gltf/SimpleSkin.gltf gltf/RiggedFigure.glb
 * KT_FUZZ_MAX_LEN: 65536
 */
#include <stdint.h>
#include <stdio.h>

#include "datasets/gltf_read.h"
#include "tests/kt_fuzz.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    kt_gltf_character *c = NULL;
    if (kt_gltf_read_memory(data, size, "fuzz.glb", NULL, NULL, &c) == KT_OK)
        kt_gltf_character_destroy(c);
    return 0;
}
