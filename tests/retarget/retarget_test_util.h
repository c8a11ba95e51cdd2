/* tests/retarget/retarget_test_util.h: bone maps by exact humanoid names, skeleton
 * copies with edited rest poses, and world-frame helpers for the retarget tests. */
#ifndef KT_TESTS_RETARGET_TEST_UTIL_H
#define KT_TESTS_RETARGET_TEST_UTIL_H

#include <stdlib.h>
#include <string.h>

#include "retarget/bonemap.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "solver/motion.h"
#include "solver/skeleton.h"

/* Every canonical bone mapped to the joint of the same VRM name (or -1). */
static inline kt_bonemap rt_map_by_name(const kt_skeleton *skel)
{
    kt_bonemap m;
    memset(&m, 0, sizeof m);
    for (size_t b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        m.joint[b] = kt_skeleton_find(skel, kt_humanoid_bone_name(b));
    strcpy(m.convention, "kinetag");
    return m;
}

/* The CMU BVH names (01_01.bvh); LHipJoint, RHipJoint and Neck1 stay unmapped. */
static inline kt_bonemap rt_map_cmu(const kt_skeleton *skel)
{
    static const char *const names[KT_HUMANOID_BONE_COUNT] = {
        "Hips", "LowerBack", "Spine", "Spine1", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm",
        "LeftHand", "RightShoulder", "RightArm", "RightForeArm", "RightHand", "LeftUpLeg", "LeftLeg", "LeftFoot",
        "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"};
    kt_bonemap m;
    memset(&m, 0, sizeof m);
    for (size_t b = 0; b < KT_HUMANOID_BONE_COUNT; ++b)
        m.joint[b] = kt_skeleton_find(skel, names[b]);
    strcpy(m.convention, "cmu_bvh");
    return m;
}

/* A copy of skel with the rest rotations of joints a and b turned by qa and qb (applied
 * before the rest rotation); drop_limits clears those two joints' limits, which were set
 * about the old rest. NULL on failure. */
static inline kt_skeleton *rt_rest_turned_copy(const kt_skeleton *skel, const char *a, kt_quat qa, const char *b,
                                               kt_quat qb, int drop_limits)
{
    kt_joint_desc *d = calloc(skel->joint_count, sizeof *d);
    if (!d)
        return NULL;
    for (size_t j = 0; j < skel->joint_count; ++j) {
        const kt_joint *jt = &skel->joints[j];
        d[j].name = jt->name;
        d[j].parent = jt->parent >= 0 ? skel->joints[jt->parent].name : NULL;
        d[j].type = jt->type;
        d[j].rest = jt->rest;
        d[j].axis = jt->axis;
        d[j].has_limits = jt->has_limits;
        memcpy(d[j].lower, jt->lower, sizeof d[j].lower);
        memcpy(d[j].upper, jt->upper, sizeof d[j].upper);
        const int is_a = strcmp(jt->name, a) == 0, is_b = strcmp(jt->name, b) == 0;
        if (is_a || is_b) {
            d[j].rest.q = kt_quat_mul(is_a ? qa : qb, jt->rest.q);
            if (drop_limits)
                d[j].has_limits = 0;
        }
    }
    kt_skeleton_desc desc = {d, skel->joint_count};
    kt_skeleton *out = NULL;
    kt_status s = kt_skeleton_create(&desc, &out);
    free(d);
    return s == KT_OK ? out : NULL;
}

/* A copy of skel with the upper arms' rest rotated down by `angle` radians (an A-pose
 * when skel is a T-pose humanoid); NULL on failure. */
static inline kt_skeleton *rt_apose_copy(const kt_skeleton *skel, double angle)
{
    return rt_rest_turned_copy(skel, "leftUpperArm", kt_quat_from_axis_angle(kt_vec3_make(0, 0, 1), -angle),
                               "rightUpperArm", kt_quat_from_axis_angle(kt_vec3_make(0, 0, 1), angle), 0);
}

/* World position of a joint in one frame of a clip (scratch world [joint_count]). */
static inline kt_vec3 rt_joint_pos(const kt_motion *m, size_t frame, size_t joint, kt_xform *world)
{
    kt_fk_run(m->skel, kt_motion_pose_const(m, frame), world);
    return world[joint].t;
}

#endif
