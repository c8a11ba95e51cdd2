/* tests/retarget/test_export.c: clips exported into characters' own glTF files, checked by
 * the Khronos glTF-Validator and by sampling the written channels back. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/atomic_file.h"
#include "datasets/character.h"
#include "datasets/gltf_read.h"
#include "datasets/sample_motion.h"
#include "retarget/export.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "tests/kt_gltf_validator.h"
#include "tests/kt_test.h"

#define GLTF_DIR KT_SHARED_DATA "/gltf/"

/* Runs the validator (printing its report) and returns its error count; *warnings gets
 * warnings + hints from the summary line. */
static int validate(const char *path, int *warnings)
{
    int rc = kt_test_gltf_validate(path);
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "'%s' '%s/validate.mjs' '%s' 2>&1", KT_NODE, KT_GLTF_VALIDATOR_DIR, path);
    FILE *p = popen(cmd, "r");
    int e = -1, w = -1, i = -1, h = -1;
    char line[1024];
    while (p && fgets(line, sizeof line, p)) {
        const char *s = strstr(line, "errors,");
        if (s) {
            const char *c = strrchr(line, ':');
            if (c)
                sscanf(c + 1, " %d errors, %d warnings, %d infos, %d hints", &e, &w, &i, &h);
        }
    }
    if (p)
        pclose(p);
    *warnings = w + h;
    return rc == 0 ? e : (rc < 0 ? -1 : (e > 0 ? e : 1));
}

/* Checks every joint's node at each key time against the clip's local transform. */
static void check_channels(int *kt__failed, const char *path, const char *clip, const kt_gltf_character *ch,
                           const kt_motion *m)
{
    kt_gltf_trs *trs = calloc(ch->node_count, sizeof *trs);
    double worst = 0.0;
    for (size_t k = 0; k < m->frame_count; k += (m->frame_count / 7) + 1) {
        const double t = (double)(float)((double)k / m->frame_rate);
        KT_ASSERT_OK(kt_gltf_sample_nodes(path, clip, t, trs, ch->node_count));
        for (size_t j = 0; j < ch->joint_count; ++j) {
            const int mj = kt_skeleton_find(m->skel, ch->skeleton->joints[j].name);
            KT_ASSERT(mj >= 0);
            const kt_xform local = kt_fk_local(m->skel, (size_t)mj, kt_motion_pose_const(m, k));
            const kt_xform want = kt_xform_mul(kt_xform_inverse(ch->parent_offset[j]), local);
            const kt_quat got = trs[ch->joint_node[j]].q;
            const double d = fmin(kt_quat_norm(kt_quat_add(got, kt_quat_neg(want.q))),
                                  kt_quat_norm(kt_quat_add(got, want.q)));
            worst = fmax(worst, d);
            KT_ASSERT(d < 1e-6);
            if (ch->skeleton->joints[j].parent < 0)
                KT_ASSERT_VEC3_NEAR(trs[ch->joint_node[j]].t, kt_vec3_scale(want.t, 1.0 / ch->parent_scale[j]),
                                    1e-5);
        }
    }
    printf("%s '%s': worst node rotation error %.2g\n", path, clip, worst);
    free(trs);
}

/* The skin, mesh and rest pose of `b` equal those of `a`. */
static void check_same_character(int *kt__failed, const kt_gltf_character *a, const kt_gltf_character *b)
{
    KT_ASSERT(a->joint_count == b->joint_count && a->vertex_count == b->vertex_count &&
              a->mesh_count == b->mesh_count && a->primitive_count == b->primitive_count &&
              a->node_count == b->node_count);
    if (a->joint_count != b->joint_count)
        return;
    for (size_t j = 0; j < a->joint_count; ++j) {
        KT_ASSERT(a->joint_node[j] == b->joint_node[j]);
        KT_ASSERT(memcmp(a->inverse_bind + j * 16, b->inverse_bind + j * 16, 16 * sizeof(double)) == 0);
        KT_ASSERT_VEC3_NEAR(a->skeleton->joints[j].rest.t, b->skeleton->joints[j].rest.t, 1e-12);
        KT_ASSERT_QUAT_NEAR(a->skeleton->joints[j].rest.q, b->skeleton->joints[j].rest.q, 1e-12);
    }
}

/* The built-in clips play on the template humanoid; the characters have its joint names. */
KT_TEST(walk_onto_generated_characters)
{
    kt_skeleton *human = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&human));
    for (int kind = 0; kind < KT_CHARACTER_KIND_COUNT; ++kind) {
        kt_character *c = NULL;
        KT_ASSERT_OK(kt_character_create((kt_character_kind)kind, &c));
        char src[512], dst[512];
        snprintf(src, sizeof src, KT_TEST_TMP "/export_%s.glb", c->name);
        snprintf(dst, sizeof dst, KT_TEST_TMP "/export_%s_walk.glb", c->name);
        KT_ASSERT_OK(kt_character_write_glb(c, src));
        kt_gltf_character *ch = NULL, *back = NULL;
        KT_ASSERT_OK(kt_gltf_read(src, NULL, &ch));
        kt_motion *walk = NULL;
        KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, human, 30.0, 2.0, &walk));
        if (!ch || !walk)
            return;
        kt_export_clip clip = {"walk", walk};
        KT_ASSERT_OK(kt_export_gltf(src, ch, &clip, 1, NULL, dst));
        int warnings = -1;
        KT_ASSERT(validate(dst, &warnings) == 0);
        KT_ASSERT_MSG(warnings == 0, "%d warnings/hints on our own file", warnings);
        KT_ASSERT_OK(kt_gltf_read(dst, NULL, &back));
        if (back) {
            check_same_character(kt__failed, ch, back);
            KT_ASSERT(back->animation_count == 1 && strcmp(back->animations[0].name, "walk") == 0);
            KT_ASSERT_NEAR(back->animations[0].duration, kt_motion_duration(walk), 1e-6);
        }
        check_channels(kt__failed, dst, "walk", ch, walk);
        kt_gltf_character_destroy(back);
        kt_gltf_character_destroy(ch);
        kt_motion_destroy(walk);
        kt_character_destroy(c);
    }
    kt_skeleton_destroy(human);
}

/* A clip on the loaded skeleton itself: each joint swings about its own axes. */
static kt_motion *swing_clip(const kt_gltf_character *ch, double amp)
{
    kt_motion *m = NULL;
    if (kt_motion_create(ch->skeleton, 24.0, 25, &m) != KT_OK)
        return NULL;
    for (size_t k = 0; k < m->frame_count; ++k) {
        double *p = kt_motion_pose(m, k);
        for (size_t j = 0; j < ch->joint_count; ++j) {
            const kt_joint *jt = &ch->skeleton->joints[j];
            const double ph = (double)k / 24.0 * 2.0 * 3.14159265358979 + (double)j;
            const kt_quat q = kt_quat_from_rotvec(
                kt_vec3_make(amp * sin(ph), amp * 0.5 * cos(1.3 * ph), amp * 0.3 * sin(0.7 * ph)));
            double *dst = p + jt->param_offset + (jt->type == KT_JOINT_FREE ? 3 : 0);
            dst[0] = q.x;
            dst[1] = q.y;
            dst[2] = q.z;
            dst[3] = q.w;
            if (jt->type == KT_JOINT_FREE)
                p[jt->param_offset + 0] = 0.1 * sin(ph);
        }
    }
    return m;
}

KT_TEST(clip_onto_khronos_files)
{
    const char *files[] = {"CesiumMan.glb", "RiggedFigure.glb", "RiggedSimple.glb", "SimpleSkin.gltf"};
    for (size_t i = 0; i < 4; ++i) {
        char src[512], dst[512];
        snprintf(src, sizeof src, GLTF_DIR "%s", files[i]);
        snprintf(dst, sizeof dst, KT_TEST_TMP "/swing_%s", files[i]);
        kt_gltf_character *ch = NULL, *back = NULL;
        KT_ASSERT_OK(kt_gltf_read(src, NULL, &ch));
        if (!ch)
            continue;
        kt_motion *m = swing_clip(ch, 0.6);
        KT_ASSERT(m != NULL);
        kt_export_clip clip = {"swing", m};
        kt_export_options o = kt_export_options_default();
        o.keep_existing = (i % 2 == 0);
        KT_ASSERT_OK(kt_export_gltf(src, ch, &clip, 1, &o, dst));
        int warnings = -1;
        KT_ASSERT(validate(dst, &warnings) == 0);
        printf("%s: %d warnings/hints (printed above)\n", dst, warnings);
        KT_ASSERT_OK(kt_gltf_read(dst, NULL, &back));
        if (back) {
            check_same_character(kt__failed, ch, back);
            KT_ASSERT(back->animation_count == (o.keep_existing ? 2u : 1u));
            KT_ASSERT(strcmp(back->animations[back->animation_count - 1].name, "swing") == 0);
        }
        check_channels(kt__failed, dst, "swing", ch, m);
        kt_gltf_character_destroy(back);
        kt_gltf_character_destroy(ch);
        kt_motion_destroy(m);
    }
}

KT_TEST(two_clips_and_failed_export_keeps_file)
{
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_STOCKY, &c));
    const char *src = KT_TEST_TMP "/two_src.glb", *dst = KT_TEST_TMP "/two_clips.gltf";
    KT_ASSERT_OK(kt_character_write_glb(c, src));
    kt_gltf_character *ch = NULL, *back = NULL;
    KT_ASSERT_OK(kt_gltf_read(src, NULL, &ch));
    kt_motion *walk = NULL, *wave = NULL;
    kt_skeleton *human = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&human));
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, human, 30.0, 1.5, &walk));
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WAVE, human, 30.0, 4.0, &wave));
    kt_skeleton_destroy(human);
    if (!ch || !walk || !wave)
        return;
    kt_export_clip clips[2] = {{"walk", walk}, {"wave", wave}};
    KT_ASSERT_OK(kt_export_gltf(src, ch, clips, 2, NULL, dst));
    int warnings = -1;
    KT_ASSERT(validate(dst, &warnings) == 0);
    KT_ASSERT(warnings == 0);
    KT_ASSERT_OK(kt_gltf_read(dst, NULL, &back));
    KT_ASSERT(back && back->animation_count == 2);
    check_channels(kt__failed, dst, "walk", ch, walk);
    check_channels(kt__failed, dst, "wave", ch, wave);

    char *before = NULL, *after = NULL;
    size_t nb = 0, na = 0;
    KT_ASSERT_OK(kt_file_read_all(dst, &before, &nb));
    kt_export_clip same[2] = {{"walk", walk}, {"walk", wave}};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_export_gltf(src, ch, same, 2, NULL, dst));
    KT_ASSERT(strstr(kt_status_detail(), "'walk'") != NULL);
    /* A clip missing one of the character's joints. */
    kt_skeleton *small = NULL;
    kt_joint_desc jd = {"hips", NULL, KT_JOINT_FREE, {{0, 1, 0}, {0, 0, 0, 1}}, {0, 0, 0}, 0, {0}, {0}};
    kt_skeleton_desc sd = {&jd, 1};
    KT_ASSERT_OK(kt_skeleton_create(&sd, &small));
    kt_motion *bad = NULL;
    KT_ASSERT_OK(kt_motion_create(small, 30.0, 3, &bad));
    kt_export_clip badc = {"bad", bad};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_export_gltf(src, ch, &badc, 1, NULL, dst));
    KT_ASSERT(strstr(kt_status_detail(), "spine") != NULL);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_export_gltf(src, ch, clips, 2, NULL, KT_TEST_TMP "/no_such_dir/x.glb"));
    KT_ASSERT_OK(kt_file_read_all(dst, &after, &na));
    KT_ASSERT(na == nb && before && after && memcmp(before, after, nb) == 0);
    free(before);
    free(after);
    kt_motion_destroy(bad);
    kt_skeleton_destroy(small);
    kt_gltf_character_destroy(back);
    kt_gltf_character_destroy(ch);
    kt_motion_destroy(walk);
    kt_motion_destroy(wave);
    kt_character_destroy(c);
}

/* Our own writer carries clips too: the generated character written with its walk. */
KT_TEST(own_writer_with_animation)
{
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &c));
    const char *plain = KT_TEST_TMP "/own_plain.glb", *path = KT_TEST_TMP "/own_walk.glb";
    KT_ASSERT_OK(kt_character_write_glb(c, plain));
    kt_gltf_character *ch = NULL;
    KT_ASSERT_OK(kt_gltf_read(plain, NULL, &ch));
    kt_motion *walk = NULL;
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WALK, c->skeleton, 30.0, 1.0, &walk));
    kt_export_anim *a = NULL;
    KT_ASSERT_OK(kt_export_animation(ch, walk, "walk", &a));
    if (!a)
        return;
    kt_gltf_document d;
    KT_ASSERT_OK(kt_character_document(c, &d));
    d.animations = &a->anim;
    d.animation_count = 1;
    KT_ASSERT_OK(kt_gltf_write(&d, path, KT_GLTF_GLB));
    int warnings = -1;
    KT_ASSERT(validate(path, &warnings) == 0);
    KT_ASSERT(warnings == 0);
    check_channels(kt__failed, path, "walk", ch, walk);
    /* A clip with a flipped hemisphere is refused. */
    float *q = (float *)a->channels[0].values;
    for (int i = 0; i < 4; ++i)
        q[4 + i] = -q[4 + i];
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_gltf_write(&d, path, KT_GLTF_GLB));
    KT_ASSERT(strstr(kt_status_detail(), "hemisphere") != NULL);
    kt_export_anim_destroy(a);
    kt_gltf_character_destroy(ch);
    kt_motion_destroy(walk);
    kt_character_destroy(c);
}

KT_TEST_MAIN(walk_onto_generated_characters, clip_onto_khronos_files, two_clips_and_failed_export_keeps_file,
             own_writer_with_animation)
