/* tests/retarget/fuzz_bonemap.c: libFuzzer harness for the bone map file reader, against a
 * skeleton with CMU BVH joint names (the built-in humanoid renamed).
 * KT_FUZZ_SEED_DIRS: bonemap json
 * KT_FUZZ_MAX_LEN: 4096
 */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "retarget/bonemap.h"
#include "solver/humanoid.h"
#include "tests/kt_fuzz.h"

static const kt_skeleton *skeleton(void)
{
    static kt_skeleton *sk = NULL;
    if (!sk) {
        static const char *const names[KT_HUMANOID_BONE_COUNT] = {
            "Hips", "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm",
            "LeftHand", "RightShoulder", "RightArm", "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg",
            "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"};
        kt_joint_desc joints[KT_HUMANOID_BONE_COUNT];
        size_t count = 0;
        if (kt_humanoid_describe(KT_HUMANOID_DEFAULT_HEIGHT, NULL, joints, KT_HUMANOID_BONE_COUNT, &count) != KT_OK)
            abort();
        for (size_t j = 0; j < count; ++j) {
            int parent = joints[j].parent && joints[j].parent[0] ? kt_humanoid_bone_find(joints[j].parent) : -1;
            joints[j].name = names[kt_humanoid_bone_find(joints[j].name)];
            joints[j].parent = parent >= 0 ? names[parent] : NULL;
        }
        kt_skeleton_desc desc = {joints, count};
        if (kt_skeleton_create(&desc, &sk) != KT_OK)
            abort();
    }
    return sk;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *text = kt_fuzz_text(data, size);
    if (!text)
        return 0;
    kt_bonemap map;
    kt_bonemap_read_string(text, "fuzz.json", skeleton(), (int)(size & 1), &map);
    free(text);
    return 0;
}
