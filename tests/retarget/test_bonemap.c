/* tests/retarget/test_bonemap.c: automatic bone maps on real rigs (Khronos samples, our
 * characters, CMU BVH and ASF) and on synthetic rigs named in Mixamo, Unreal and Rigify style;
 * the side check; the override file and its errors. */
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/asf_amc.h"
#include "datasets/bvh.h"
#include "datasets/character.h"
#include "datasets/gltf_read.h"
#include "retarget/bonemap.h"
#include "solver/humanoid.h"
#include "tests/kt_test.h"

#define B(x) KT_HUMANOID_##x

static void expect(int *kt__failed, const kt_skeleton *s, const kt_bonemap *m, int bone, const char *joint)
{
    const int j = m->joint[bone];
    KT_ASSERT_MSG(j >= 0 && strcmp(s->joints[j].name, joint) == 0, "%s: expected '%s', got '%s'",
                  kt_humanoid_bone_name((size_t)bone), joint, j >= 0 ? s->joints[j].name : "(unmapped)");
}

static void auto_ok(int *kt__failed, const kt_skeleton *s, kt_bonemap *m, kt_bonemap_report *r, const char *conv)
{
    KT_ASSERT_OK(kt_bonemap_auto(s, m, r));
    kt_bonemap_report_print(s, m, r, stdout);
    KT_ASSERT_MSG(strcmp(m->convention, conv) == 0, "convention '%s', expected '%s'", m->convention, conv);
    KT_ASSERT(!r->sides_contradict);
}

KT_TEST(khronos_rigs)
{
    const char *files[] = {"CesiumMan.glb", "RiggedFigure.glb"};
    for (int i = 0; i < 2; ++i) {
        char path[512];
        snprintf(path, sizeof path, KT_SHARED_DATA "/gltf/%s", files[i]);
        kt_gltf_character *c = NULL;
        KT_ASSERT_OK(kt_gltf_read(path, NULL, &c));
        if (!c)
            return;
        kt_bonemap m;
        kt_bonemap_report r;
        auto_ok(kt__failed, c->skeleton, &m, &r, "khronos");
        KT_ASSERT(r.mapped_count == 19 && r.unmapped_joint_count == 0 && r.issue_count == 0);
        const char *pre = i == 0 ? "Skeleton_" : "";
        char n[64];
        snprintf(n, sizeof n, "%storso_joint_1", pre);
        expect(kt__failed, c->skeleton, &m, B(HIPS), n);
        expect(kt__failed, c->skeleton, &m, B(LEFT_UPPER_LEG), "leg_joint_L_1");
        expect(kt__failed, c->skeleton, &m, B(RIGHT_TOES), "leg_joint_R_5");
        expect(kt__failed, c->skeleton, &m, B(LEFT_HAND), i == 0 ? "Skeleton_arm_joint_L__2_" : "arm_joint_L_3");
        expect(kt__failed, c->skeleton, &m, B(RIGHT_LOWER_ARM), i == 0 ? "Skeleton_arm_joint_R__2_" : "arm_joint_R_2");
        kt_gltf_character_destroy(c);
    }
    /* The two-bone samples follow no convention: a clear error, then a map file does it. */
    kt_gltf_character *c = NULL;
    KT_ASSERT_OK(kt_gltf_read(KT_SHARED_DATA "/gltf/RiggedSimple.glb", NULL, &c));
    if (!c)
        return;
    kt_bonemap m;
    kt_bonemap_clear(&m);
    KT_ASSERT_STATUS(KT_ERR_NOT_FOUND, kt_bonemap_auto(c->skeleton, &m, NULL));
    KT_ASSERT(strstr(kt_status_detail(), "'Bone'") != NULL);
    KT_ASSERT_OK(kt_bonemap_read_string("{\"bones\": {\"hips\": \"Bone\", \"spine\": \"Bone.001\"}}", "rs.json",
                                        c->skeleton, 0, &m));
    KT_ASSERT(m.joint[B(HIPS)] == 0 && m.joint[B(SPINE)] == 1 && strcmp(m.convention, "custom") == 0);
    kt_gltf_character_destroy(c);
    KT_ASSERT_OK(kt_gltf_read(KT_SHARED_DATA "/gltf/SimpleSkin.gltf", NULL, &c));
    KT_ASSERT_STATUS(KT_ERR_NOT_FOUND, kt_bonemap_auto(c->skeleton, &m, NULL));
    kt_gltf_character_destroy(c);
}

KT_TEST(our_characters_after_write_and_load)
{
    for (int k = 0; k < KT_CHARACTER_KIND_COUNT; ++k) {
        kt_character *ch = NULL;
        KT_ASSERT_OK(kt_character_create((kt_character_kind)k, &ch));
        char path[512];
        snprintf(path, sizeof path, KT_TEST_TMP "/bonemap_%s.glb", ch->name);
        KT_ASSERT_OK(kt_character_write_glb(ch, path));
        kt_gltf_character *c = NULL;
        KT_ASSERT_OK(kt_gltf_read(path, NULL, &c));
        if (!c)
            return;
        kt_bonemap m;
        kt_bonemap_report r;
        auto_ok(kt__failed, c->skeleton, &m, &r, "kinetag");
        KT_ASSERT(r.mapped_count == KT_HUMANOID_BONE_COUNT && r.issue_count == 0);
        for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
            expect(kt__failed, c->skeleton, &m, b, kt_humanoid_bone_name((size_t)b));
        kt_gltf_character_destroy(c);
        kt_character_destroy(ch);
    }
}

KT_TEST(cmu_bvh_and_asf)
{
    kt_motion *mo = NULL;
    KT_ASSERT_OK(kt_bvh_read(KT_SHARED_DATA "/bvh/01_01.bvh", NULL, &mo));
    if (!mo)
        return;
    kt_bonemap m;
    kt_bonemap_report r;
    auto_ok(kt__failed, mo->skel, &m, &r, "cmu_bvh");
    KT_ASSERT(r.mapped_count == KT_HUMANOID_BONE_COUNT);
    expect(kt__failed, mo->skel, &m, B(SPINE), "LowerBack");
    expect(kt__failed, mo->skel, &m, B(UPPER_CHEST), "Spine1");
    expect(kt__failed, mo->skel, &m, B(LEFT_LOWER_LEG), "LeftLeg");
    expect(kt__failed, mo->skel, &m, B(RIGHT_LOWER_ARM), "RightForeArm");
    KT_ASSERT(kt_skeleton_find(mo->skel, "LHipJoint") >= 0);
    kt_motion_destroy(mo);

    kt_asf *asf = NULL;
    KT_ASSERT_OK(kt_asf_read(KT_SHARED_DATA "/bvh/01.asf", NULL, &asf));
    if (!asf)
        return;
    const kt_skeleton *s = kt_asf_skeleton(asf);
    auto_ok(kt__failed, s, &m, &r, "cmu_asf");
    KT_ASSERT(r.mapped_count == KT_HUMANOID_BONE_COUNT);
    expect(kt__failed, s, &m, B(HIPS), "root");
    expect(kt__failed, s, &m, B(LEFT_UPPER_LEG), "lfemur");
    expect(kt__failed, s, &m, B(RIGHT_HAND), "rwrist");
    expect(kt__failed, s, &m, B(UPPER_CHEST), "thorax");
    kt_asf_destroy(asf);
}

/* The humanoid template with its joints renamed: names[b] for bone b. */
static kt_skeleton *renamed(const char *const names[KT_HUMANOID_BONE_COUNT])
{
    kt_joint_desc d[KT_HUMANOID_BONE_COUNT];
    size_t n = 0;
    if (kt_humanoid_describe(KT_HUMANOID_DEFAULT_HEIGHT, NULL, d, KT_HUMANOID_BONE_COUNT, &n) != KT_OK)
        return NULL;
    for (size_t j = 0; j < n; ++j) {
        if (d[j].parent)
            d[j].parent = names[kt_humanoid_bone_find(d[j].parent)];
        d[j].name = names[j];
    }
    kt_skeleton_desc sd = {d, n};
    kt_skeleton *s = NULL;
    return kt_skeleton_create(&sd, &s) == KT_OK ? s : NULL;
}

static const char *const mixamo[] = {
    "mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine1", "mixamorig:Spine2", "mixamorig:Neck",
    "mixamorig:Head", "mixamorig:LeftShoulder", "mixamorig:LeftArm", "mixamorig:LeftForeArm",
    "mixamorig:LeftHand", "mixamorig:RightShoulder", "mixamorig:RightArm", "mixamorig:RightForeArm",
    "mixamorig:RightHand", "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot",
    "mixamorig:LeftToeBase", "mixamorig:RightUpLeg", "mixamorig:RightLeg", "mixamorig:RightFoot",
    "mixamorig:RightToeBase"};
static const char *const mixamo_bare[] = {
    "Hips", "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
    "RightShoulder", "RightArm", "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
    "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"};
static const char *const unreal[] = {
    "pelvis", "spine_01", "spine_02", "spine_03", "neck_01", "head", "clavicle_l", "upperarm_l", "lowerarm_l",
    "hand_l", "clavicle_r", "upperarm_r", "lowerarm_r", "hand_r", "thigh_l", "calf_l", "foot_l", "ball_l",
    "thigh_r", "calf_r", "foot_r", "ball_r"};
static const char *const rigify[] = {
    "DEF-spine", "DEF-spine.001", "DEF-spine.002", "DEF-spine.003", "DEF-spine.004", "DEF-spine.006",
    "DEF-shoulder.L", "DEF-upper_arm.L", "DEF-forearm.L", "DEF-hand.L", "DEF-shoulder.R", "DEF-upper_arm.R",
    "DEF-forearm.R", "DEF-hand.R", "DEF-thigh.L", "DEF-shin.L", "DEF-foot.L", "DEF-toe.L", "DEF-thigh.R",
    "DEF-shin.R", "DEF-foot.R", "DEF-toe.R"};
static const char *const rigify_underscore[] = {
    "DEF_spine", "DEF_spine_001", "DEF_spine_002", "DEF_spine_003", "DEF_spine_004", "DEF_spine_006",
    "DEF_shoulder_Left", "DEF_upper_arm_Left", "DEF_forearm_Left", "DEF_hand_Left", "DEF_shoulder_Right",
    "DEF_upper_arm_Right", "DEF_forearm_Right", "DEF_hand_Right", "DEF_thigh_L", "DEF_shin_L", "DEF_foot_L",
    "DEF_toe_L", "DEF_thigh_R", "DEF_shin_R", "DEF_foot_R", "DEF_toe_R"};

KT_TEST(synthetic_conventions)
{
    const char *const *sets[] = {mixamo, mixamo_bare, unreal, rigify, rigify_underscore};
    const char *conv[] = {"mixamo", "mixamo", "unreal", "rigify", "rigify"};
    for (int i = 0; i < 5; ++i) {
        kt_skeleton *s = renamed(sets[i]);
        KT_ASSERT(s != NULL);
        if (!s)
            continue;
        kt_bonemap m;
        kt_bonemap_report r;
        auto_ok(kt__failed, s, &m, &r, conv[i]);
        KT_ASSERT(r.mapped_count == KT_HUMANOID_BONE_COUNT && r.issue_count == 0);
        for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
            expect(kt__failed, s, &m, b, sets[i][b]);
        kt_skeleton_destroy(s);
    }
}

KT_TEST(swapped_sides_are_reported)
{
    const char *names[KT_HUMANOID_BONE_COUNT];
    for (int b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        names[b] = unreal[kt_humanoid_bone_mirror((size_t)b)];
    kt_skeleton *s = renamed(names);
    if (!s)
        return;
    kt_bonemap m;
    kt_bonemap_report r;
    KT_ASSERT_OK(kt_bonemap_auto(s, &m, &r));
    kt_bonemap_report_print(s, &m, &r, stdout);
    KT_ASSERT(r.sides_contradict);
    KT_ASSERT(r.issue_count >= 1 && strstr(r.issues[r.issue_count - 1], "contradict") != NULL);
    kt_skeleton_destroy(s);
    /* A topology error: toes named under the other leg's foot are unmapped and reported. */
    kt_joint_desc d[KT_HUMANOID_BONE_COUNT];
    size_t n = 0;
    KT_ASSERT_OK(kt_humanoid_describe(KT_HUMANOID_DEFAULT_HEIGHT, NULL, d, KT_HUMANOID_BONE_COUNT, &n));
    d[B(LEFT_TOES)].parent = "rightFoot";
    kt_skeleton_desc sd = {d, n};
    KT_ASSERT_OK(kt_skeleton_create(&sd, &s));
    KT_ASSERT_OK(kt_bonemap_auto(s, &m, &r));
    KT_ASSERT(m.joint[B(LEFT_TOES)] < 0);
    KT_ASSERT(r.issue_count >= 1 && strstr(r.issues[0], "leftToes") != NULL);
    kt_skeleton_destroy(s);
}

KT_TEST(override_file)
{
    kt_skeleton *s = renamed(unreal);
    if (!s)
        return;
    kt_bonemap m, base;
    KT_ASSERT_OK(kt_bonemap_auto(s, &base, NULL));
    m = base;
    const char *path = KT_TEST_TMP "/override.json";
    const char *text = "{ \"convention\": \"mine\",\n  \"bones\": { \"upperChest\": null,\n"
                       "    \"leftToes\": \"foot_l\", \"leftFoot\": null } }\n";
    KT_ASSERT_OK(kt_file_write_atomic(path, text, strlen(text)));
    KT_ASSERT_OK(kt_bonemap_read(path, s, 1, &m));
    KT_ASSERT(m.joint[B(UPPER_CHEST)] < 0 && m.joint[B(LEFT_FOOT)] < 0);
    expect(kt__failed, s, &m, B(LEFT_TOES), "foot_l");
    expect(kt__failed, s, &m, B(HEAD), "head");
    KT_ASSERT(strcmp(m.convention, "mine") == 0);
    /* Instead of the automatic map: only what the file says. */
    kt_bonemap only = base;
    KT_ASSERT_OK(kt_bonemap_read_string("{\"bones\": {\"hips\": \"pelvis\"}}", "only.json", s, 0, &only));
    KT_ASSERT(only.joint[B(HIPS)] == 0 && only.joint[B(HEAD)] < 0);
    /* Write then read gives the same map. */
    const char *out = KT_TEST_TMP "/written_map.json";
    KT_ASSERT_OK(kt_bonemap_write(out, s, &base));
    kt_bonemap again;
    kt_bonemap_clear(&again);
    KT_ASSERT_OK(kt_bonemap_read(out, s, 0, &again));
    KT_ASSERT(memcmp(again.joint, base.joint, sizeof base.joint) == 0);
    KT_ASSERT(strcmp(again.convention, "unreal") == 0);

    /* Bad files: line:column errors, and the map untouched. */
    struct {
        const char *text, *part;
    } bad[] = {
        {"{\"bones\": {\n  \"hipz\": \"pelvis\"}}", "bad.json:2:"},
        {"{\"bones\": {\n  \"hips\": \"pelvis\",\n  \"head\": \"skull\"}}", "bad.json:3:"},
        {"{\"bones\": {\"hips\": 3}}", "bad.json:1:"},
        {"{\"bones\": {\"hips\": \"pelvis\",\n \"spine\": \"pelvis\"}}", "already plays"},
        {"{\"bonez\": {}}", "unknown key"},
        {"{\"bones\": {\"hips\": null}}", "hips must be mapped"},
        {"{\"bones\": {\"hips\": \"pelvis\",}}", "bad.json:1:"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        kt_bonemap keep = base;
        KT_ASSERT_STATUS(KT_ERR_PARSE, kt_bonemap_read_string(bad[i].text, "bad.json", s, 1, &keep));
        KT_ASSERT_MSG(strstr(kt_status_detail(), bad[i].part) != NULL, "'%s' lacks '%s'", kt_status_detail(),
                      bad[i].part);
        KT_ASSERT(memcmp(&keep, &base, sizeof keep) == 0);
    }
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_bonemap_read_string(bad[0].text, "bad.json", s, 1, &m));
    KT_ASSERT(strstr(kt_status_detail(), "leftUpperLeg") != NULL); /* lists the valid names */
    KT_ASSERT_STATUS(KT_ERR_IO, kt_bonemap_read(KT_TEST_TMP "/missing_map.json", s, 1, &m));
    kt_skeleton_destroy(s);
}

KT_TEST_MAIN(khronos_rigs, our_characters_after_write_and_load, cmu_bvh_and_asf, synthetic_conventions,
             swapped_sides_are_reported, override_file)
