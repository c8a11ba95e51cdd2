/* tests/retarget/test_transfer.c: rest-pose alignment and motion transfer
 * (retarget/transfer.h) on the built-in walk, the generated characters and an A-pose
 * copy of one. */
#include "datasets/character.h"
#include "datasets/sample_motion.h"
#include "retarget/transfer.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "tests/kt_test.h"
#include "tests/retarget/retarget_test_util.h"

static kt_motion *walk_on(const kt_skeleton *skel, double seconds)
{
    kt_motion *m = NULL;
    if (kt_sample_motion_create(KT_SAMPLE_WALK, skel, 60.0, seconds, &m) != KT_OK)
        return NULL;
    return m;
}

/* Identical rigs: every joint's parameters come through unchanged. */
KT_TEST(identity_exact)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = walk_on(h, 2.0);
    KT_ASSERT(src);
    kt_bonemap map = rt_map_by_name(h);
    kt_motion *out = NULL;
    kt_transfer_report rep;
    KT_ASSERT_OK(kt_transfer_run(src, &map, h, &map, NULL, &out, &rep));
    KT_ASSERT(out->frame_count == src->frame_count);
    KT_ASSERT_NEAR(rep.scale, 1.0, 1e-15);
    KT_ASSERT(rep.mapped_bones == KT_HUMANOID_BONE_COUNT);
    KT_ASSERT(rep.source_kind == KT_REST_POSE_T && rep.target_kind == KT_REST_POSE_T);
    KT_ASSERT(rep.clamped == 0);
    double worst = 0.0;
    for (size_t f = 0; f < src->frame_count; ++f) {
        const double *a = kt_motion_pose_const(src, f), *b = kt_motion_pose_const(out, f);
        for (size_t j = 0; j < h->joint_count; ++j) {
            const kt_joint *jt = &h->joints[j];
            size_t o = jt->param_offset;
            if (jt->type == KT_JOINT_BALL || jt->type == KT_JOINT_FREE) {
                size_t q = jt->type == KT_JOINT_FREE ? o + 3 : o;
                kt_quat qa = kt_quat_make(a[q], a[q + 1], a[q + 2], a[q + 3]);
                kt_quat qb = kt_quat_make(b[q], b[q + 1], b[q + 2], b[q + 3]);
                KT_ASSERT_QUAT_NEAR(qa, qb, 1e-12);
                double e = kt_quat_angle_between(qa, qb);
                worst = e > worst ? e : worst;
            }
            if (jt->type == KT_JOINT_FREE)
                for (int k = 0; k < 3; ++k)
                    KT_ASSERT_NEAR(a[o + k], b[o + k], 1e-12);
            if (jt->type == KT_JOINT_HINGE)
                KT_ASSERT_NEAR(a[o], b[o], 1e-12);
        }
    }
    printf("identity transfer: largest rotation difference %.3g rad\n", worst);
    kt_motion_destroy(out);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

/* Onto both characters: every mapped bone keeps its world orientation (all rest
 * rotations are the identity on both), the hips height scales with the legs. */
KT_TEST(walk_onto_characters)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = walk_on(h, 2.0);
    KT_ASSERT(src);
    kt_bonemap sm = rt_map_by_name(h);
    kt_xform ws[KT_HUMANOID_BONE_COUNT], wt[KT_HUMANOID_BONE_COUNT];
    for (int kind = 0; kind < KT_CHARACTER_KIND_COUNT; ++kind) {
        kt_character *c = NULL;
        KT_ASSERT_OK(kt_character_create((kt_character_kind)kind, &c));
        kt_bonemap tm = rt_map_by_name(c->skeleton);
        kt_motion *out = NULL;
        kt_transfer_report rep;
        KT_ASSERT_OK(kt_transfer_run(src, &sm, c->skeleton, &tm, NULL, &out, &rep));
        KT_ASSERT_OK(kt_motion_validate(out));
        printf("%s: leg ratio %.4f (hips %.3f m over %.3f m), ground %.4f m, %zu DoF values clamped\n", c->name,
               rep.scale, rep.target_leg, rep.source_leg, rep.ground, rep.clamped);
        KT_ASSERT(kind == KT_CHARACTER_TALL ? rep.scale > 1.1 : rep.scale < 0.95);
        double worst = 0.0, hip_err = 0.0;
        for (size_t f = 0; f < src->frame_count; f += 7) {
            kt_fk_run(h, kt_motion_pose_const(src, f), ws);
            kt_fk_run(c->skeleton, kt_motion_pose_const(out, f), wt);
            for (size_t b = 0; b < KT_HUMANOID_BONE_COUNT; ++b) {
                double e = kt_quat_angle_between(ws[b].q, wt[b].q);
                worst = e > worst ? e : worst;
            }
            double want = rep.ground + rep.scale * (ws[0].t.y - rep.ground);
            hip_err = fmax(hip_err, fabs(wt[0].t.y - want));
            KT_ASSERT_NEAR(wt[0].t.z, rep.scale * ws[0].t.z, 1e-12);
        }
        printf("%s: largest world bone orientation difference %.3g rad, hips height error %.3g m\n", c->name,
               worst, hip_err);
        KT_ASSERT(worst < 1e-9);
        KT_ASSERT(hip_err < 1e-12);
        kt_motion_destroy(out);
        kt_character_destroy(c);
    }
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

static double dir_angle(kt_vec3 a, kt_vec3 b)
{
    return atan2(kt_vec3_norm(kt_vec3_cross(a, b)), kt_vec3_dot(a, b));
}

/* A T-pose source onto an A-pose target (the tall character with its upper arms turned
 * 45 degrees down at rest): the world arm directions are kept. */
KT_TEST(tpose_onto_apose)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = walk_on(h, 1.5);
    KT_ASSERT(src);
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &c));
    kt_skeleton *a = rt_apose_copy(c->skeleton, 45.0 * KT_PI / 180.0);
    KT_ASSERT(a);
    kt_bonemap sm = rt_map_by_name(h), tm = rt_map_by_name(a);
    double angle = 0.0;
    KT_ASSERT(kt_rest_pose_classify(a, &tm, NULL, &angle) == KT_REST_POSE_A);
    KT_ASSERT_NEAR(angle, 45.0 * KT_PI / 180.0, 1e-9);
    KT_ASSERT(kt_rest_pose_classify(h, &sm, NULL, NULL) == KT_REST_POSE_T);

    kt_transfer_options opt = {0};
    opt.ignore_limits = 1; /* the A-pose rest moves the arm limits with it */
    kt_motion *out = NULL, *plain = NULL;
    KT_ASSERT_OK(kt_transfer_run(src, &sm, a, &tm, &opt, &out, NULL));
    opt.align = KT_TRANSFER_ALIGN_NONE;
    KT_ASSERT_OK(kt_transfer_run(src, &sm, a, &tm, &opt, &plain, NULL));
    static const int seg[4][2] = {{KT_HUMANOID_LEFT_UPPER_ARM, KT_HUMANOID_LEFT_LOWER_ARM},
                                  {KT_HUMANOID_LEFT_LOWER_ARM, KT_HUMANOID_LEFT_HAND},
                                  {KT_HUMANOID_RIGHT_UPPER_ARM, KT_HUMANOID_RIGHT_LOWER_ARM},
                                  {KT_HUMANOID_RIGHT_LOWER_ARM, KT_HUMANOID_RIGHT_HAND}};
    kt_xform ws[KT_HUMANOID_BONE_COUNT], wt[KT_HUMANOID_BONE_COUNT], wp[KT_HUMANOID_BONE_COUNT];
    double worst = 0.0, worst_plain = 0.0;
    for (size_t f = 0; f < src->frame_count; f += 5) {
        kt_fk_run(h, kt_motion_pose_const(src, f), ws);
        kt_fk_run(a, kt_motion_pose_const(out, f), wt);
        kt_fk_run(a, kt_motion_pose_const(plain, f), wp);
        for (int s = 0; s < 4; ++s) {
            kt_vec3 d0 = kt_vec3_sub(ws[seg[s][1]].t, ws[seg[s][0]].t);
            kt_vec3 d1 = kt_vec3_sub(wt[seg[s][1]].t, wt[seg[s][0]].t);
            kt_vec3 d2 = kt_vec3_sub(wp[seg[s][1]].t, wp[seg[s][0]].t);
            worst = fmax(worst, dir_angle(d0, d1));
            worst_plain = fmax(worst_plain, dir_angle(d0, d2));
        }
    }
    printf("T -> A: arm direction error %.3g rad aligned, %.3g rad without alignment\n", worst, worst_plain);
    KT_ASSERT(worst < 1e-9);
    KT_ASSERT(worst_plain > 0.5); /* the check can fail: without alignment the arms hang 45 deg off */
    kt_motion_destroy(out);
    kt_motion_destroy(plain);
    kt_skeleton_destroy(a);
    kt_character_destroy(c);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

/* Unmapped bones: a target bone unmapped keeps its rest rotation, and the mapped bones
 * below it still take the source's world orientation; a source bone unmapped (folded)
 * passes its rotation on to the next mapped one. */
KT_TEST(unmapped_bones)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = walk_on(h, 1.0);
    KT_ASSERT(src);
    kt_bonemap sm = rt_map_by_name(h), tm = rt_map_by_name(h);
    tm.joint[KT_HUMANOID_LEFT_SHOULDER] = -1;
    sm.joint[KT_HUMANOID_CHEST] = -1;
    kt_motion *out = NULL;
    kt_transfer_options opt = {0};
    opt.ignore_limits = 1;
    KT_ASSERT_OK(kt_transfer_run(src, &sm, h, &tm, &opt, &out, NULL));
    kt_xform ws[KT_HUMANOID_BONE_COUNT], wt[KT_HUMANOID_BONE_COUNT];
    for (size_t f = 0; f < src->frame_count; f += 9) {
        const double *p = kt_motion_pose_const(out, f);
        const double *q = p + h->joints[KT_HUMANOID_LEFT_SHOULDER].param_offset;
        KT_ASSERT_QUAT_NEAR(kt_quat_make(q[0], q[1], q[2], q[3]), kt_quat_identity(), 0.0);
        kt_fk_run(h, kt_motion_pose_const(src, f), ws);
        kt_fk_run(h, p, wt);
        KT_ASSERT(kt_quat_angle_between(ws[KT_HUMANOID_LEFT_UPPER_ARM].q, wt[KT_HUMANOID_LEFT_UPPER_ARM].q) < 1e-9);
        KT_ASSERT(kt_quat_angle_between(ws[KT_HUMANOID_UPPER_CHEST].q, wt[KT_HUMANOID_UPPER_CHEST].q) < 1e-9);
        /* the target chest is unmapped on the source: it keeps rest, the spine carries nothing extra */
        const double *cq = p + h->joints[KT_HUMANOID_CHEST].param_offset;
        KT_ASSERT_QUAT_NEAR(kt_quat_make(cq[0], cq[1], cq[2], cq[3]), kt_quat_identity(), 0.0);
    }
    kt_motion_destroy(out);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

KT_TEST(bad_maps)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = walk_on(h, 0.5);
    KT_ASSERT(src);
    kt_bonemap sm = rt_map_by_name(h), tm = rt_map_by_name(h);
    kt_motion *out = NULL;
    tm.joint[KT_HUMANOID_HIPS] = -1;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_transfer_run(src, &sm, h, &tm, NULL, &out, NULL));
    KT_ASSERT(strstr(kt_status_detail(), "hips") != NULL);
    tm = rt_map_by_name(h);
    tm.joint[KT_HUMANOID_HEAD] = 99;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_transfer_run(src, &sm, h, &tm, NULL, &out, NULL));
    tm = rt_map_by_name(h);
    tm.joint[KT_HUMANOID_HEAD] = tm.joint[KT_HUMANOID_NECK];
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_transfer_run(src, &sm, h, &tm, NULL, &out, NULL));
    KT_ASSERT(out == NULL);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

KT_TEST_MAIN(identity_exact, walk_onto_characters, tpose_onto_apose, unmapped_bones, bad_maps)
