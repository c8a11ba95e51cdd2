/* retarget/bonemap_names.c: the naming conventions kt_bonemap_auto recognises, one table per
 * convention. A pattern is compared after normalisation (bonemap_internal.h: lower case, no
 * separators, no namespace); '$' stands for the side token, tried as "left"/"l" on the left
 * bones and "right"/"r" on the right ones, so "thigh_$" covers thigh_l, thigh.L, thighLeft.
 * Several patterns may name one bone; the first matching joint wins.
 *
 * Choices where conventions disagree with the 22-bone VRM set:
 *   - CMU BVH: LowerBack is VRM spine, Spine chest, Spine1 upperChest; LHipJoint and Neck1
 *     are unmapped (they fold into hips and neck).
 *   - CMU ASF: joints sit at bone starts (datasets/asf_amc.h), so lfemur is the upper leg,
 *     ltibia the lower leg, lhumerus the upper arm, lradius the forearm, lwrist the hand,
 *     lowerback/upperback/thorax spine/chest/upperChest, lowerneck neck, upperneck unmapped.
 *   - Unreal: spine_01 spine, spine_02 chest, spine_03 upperChest (spine_04/05 of the UE5
 *     mannequin unmapped), neck_01 neck.
 *   - Rigify: DEF-spine hips, DEF-spine.001 spine, .002 chest, .003 upperChest, .004 neck,
 *     .006 head (Rigify's spine chain runs hips -> head).
 *   - Khronos CesiumMan / RiggedFigure: torso_joint_1..3 hips/spine/chest, neck_joint_1..2
 *     neck/head, arm_joint_*_1..3 upper arm/forearm/hand (CesiumMan numbers its left arm
 *     __4_, __3_, __2_ from the shoulder out and its right arm R, R__2_, R__3_),
 *     leg_joint_*_1,2,3,5 upper leg/lower leg/foot/toes.
 */
#include "retarget/bonemap_internal.h"

#define B(bone, ...) {KT_HUMANOID_##bone, {__VA_ARGS__, NULL}}

static const kt__bonemap_entry mixamo[] = {
    B(HIPS, "Hips"), B(SPINE, "Spine"), B(CHEST, "Spine1"), B(UPPER_CHEST, "Spine2"), B(NECK, "Neck"),
    B(HEAD, "Head"), B(LEFT_SHOULDER, "$Shoulder"), B(LEFT_UPPER_ARM, "$Arm"), B(LEFT_LOWER_ARM, "$ForeArm"),
    B(LEFT_HAND, "$Hand"), B(LEFT_UPPER_LEG, "$UpLeg"), B(LEFT_LOWER_LEG, "$Leg"), B(LEFT_FOOT, "$Foot"),
    B(LEFT_TOES, "$ToeBase"),
};
static const kt__bonemap_entry cmu_bvh[] = {
    B(HIPS, "Hips"), B(SPINE, "LowerBack"), B(CHEST, "Spine"), B(UPPER_CHEST, "Spine1"), B(NECK, "Neck"),
    B(HEAD, "Head"), B(LEFT_SHOULDER, "$Shoulder"), B(LEFT_UPPER_ARM, "$Arm"), B(LEFT_LOWER_ARM, "$ForeArm"),
    B(LEFT_HAND, "$Hand"), B(LEFT_UPPER_LEG, "$UpLeg"), B(LEFT_LOWER_LEG, "$Leg"), B(LEFT_FOOT, "$Foot"),
    B(LEFT_TOES, "$ToeBase"),
};
/* cgspeed's "3dsMax-friendly" CMU release (bvh11's 131_*.bvh): lowerneck is the neck
 * and Neck its upper part (unmapped, like Neck1), Collar/Shoulder/Elbow/Wrist the arm. */
static const kt__bonemap_entry cmu_3dsmax[] = {
    B(HIPS, "Hips"), B(SPINE, "lowerback"), B(CHEST, "Chest"), B(UPPER_CHEST, "Chest2"), B(NECK, "lowerneck"),
    B(HEAD, "Head"), B(LEFT_SHOULDER, "$Collar"), B(LEFT_UPPER_ARM, "$Shoulder"), B(LEFT_LOWER_ARM, "$Elbow"),
    B(LEFT_HAND, "$Wrist"), B(LEFT_UPPER_LEG, "$Hip"), B(LEFT_LOWER_LEG, "$Knee"), B(LEFT_FOOT, "$Ankle"),
    B(LEFT_TOES, "$Toe"),
};
static const kt__bonemap_entry cmu_asf[] = {
    B(HIPS, "root"), B(SPINE, "lowerback"), B(CHEST, "upperback"), B(UPPER_CHEST, "thorax"),
    B(NECK, "lowerneck"), B(HEAD, "head"), B(LEFT_SHOULDER, "$clavicle"), B(LEFT_UPPER_ARM, "$humerus"),
    B(LEFT_LOWER_ARM, "$radius"), B(LEFT_HAND, "$wrist"), B(LEFT_UPPER_LEG, "$femur"),
    B(LEFT_LOWER_LEG, "$tibia"), B(LEFT_FOOT, "$foot"), B(LEFT_TOES, "$toes"),
};
static const kt__bonemap_entry unreal[] = {
    B(HIPS, "pelvis"), B(SPINE, "spine_01"), B(CHEST, "spine_02"), B(UPPER_CHEST, "spine_03"), B(NECK, "neck_01"),
    B(HEAD, "head"), B(LEFT_SHOULDER, "clavicle_$"), B(LEFT_UPPER_ARM, "upperarm_$"),
    B(LEFT_LOWER_ARM, "lowerarm_$"), B(LEFT_HAND, "hand_$"), B(LEFT_UPPER_LEG, "thigh_$"),
    B(LEFT_LOWER_LEG, "calf_$"), B(LEFT_FOOT, "foot_$"), B(LEFT_TOES, "ball_$"),
};
static const kt__bonemap_entry rigify[] = {
    B(HIPS, "DEF-spine"), B(SPINE, "DEF-spine.001"), B(CHEST, "DEF-spine.002"), B(UPPER_CHEST, "DEF-spine.003"),
    B(NECK, "DEF-spine.004"), B(HEAD, "DEF-spine.006"), B(LEFT_SHOULDER, "DEF-shoulder.$"),
    B(LEFT_UPPER_ARM, "DEF-upper_arm.$"), B(LEFT_LOWER_ARM, "DEF-forearm.$"), B(LEFT_HAND, "DEF-hand.$"),
    B(LEFT_UPPER_LEG, "DEF-thigh.$"), B(LEFT_LOWER_LEG, "DEF-shin.$"), B(LEFT_FOOT, "DEF-foot.$"),
    B(LEFT_TOES, "DEF-toe.$"),
};
static const kt__bonemap_entry khronos[] = {
    B(HIPS, "torso_joint_1", "Skeleton_torso_joint_1"), B(SPINE, "torso_joint_2", "Skeleton_torso_joint_2"),
    B(CHEST, "torso_joint_3", "Skeleton_torso_joint_3"), B(NECK, "neck_joint_1", "Skeleton_neck_joint_1"),
    B(HEAD, "neck_joint_2", "Skeleton_neck_joint_2"),
    B(LEFT_UPPER_ARM, "arm_joint_$_1", "Skeleton_arm_joint_L__4_", "R:Skeleton_arm_joint_R"),
    B(LEFT_LOWER_ARM, "arm_joint_$_2", "Skeleton_arm_joint_L__3_", "R:Skeleton_arm_joint_R__2_"),
    B(LEFT_HAND, "arm_joint_$_3", "Skeleton_arm_joint_L__2_", "R:Skeleton_arm_joint_R__3_"),
    B(LEFT_UPPER_LEG, "leg_joint_$_1"), B(LEFT_LOWER_LEG, "leg_joint_$_2"), B(LEFT_FOOT, "leg_joint_$_3"),
    B(LEFT_TOES, "leg_joint_$_5"),
};
static const kt__bonemap_entry vrm[] = {
    B(HIPS, "hips"), B(SPINE, "spine"), B(CHEST, "chest"), B(UPPER_CHEST, "upperChest"), B(NECK, "neck"),
    B(HEAD, "head"), B(LEFT_SHOULDER, "$Shoulder"), B(LEFT_UPPER_ARM, "$UpperArm"), B(LEFT_LOWER_ARM, "$LowerArm"),
    B(LEFT_HAND, "$Hand"), B(LEFT_UPPER_LEG, "$UpperLeg"), B(LEFT_LOWER_LEG, "$LowerLeg"), B(LEFT_FOOT, "$Foot"),
    B(LEFT_TOES, "$Toes"),
};

#define N(a) (sizeof(a) / sizeof((a)[0]))
/* Order is the tie-break when two conventions match as many bones (CMU BVH before Mixamo:
 * a rig with LowerBack scores higher as CMU anyway). */
static const kt__bonemap_convention conventions[] = {
    {"vrm", vrm, N(vrm)},       {"mixamo", mixamo, N(mixamo)},    {"cmu_bvh", cmu_bvh, N(cmu_bvh)},
    {"cmu_3dsmax", cmu_3dsmax, N(cmu_3dsmax)},
    {"cmu_asf", cmu_asf, N(cmu_asf)}, {"unreal", unreal, N(unreal)}, {"rigify", rigify, N(rigify)},
    {"khronos", khronos, N(khronos)},
};

const kt__bonemap_convention *kt__bonemap_conventions(size_t *count)
{
    *count = N(conventions);
    return conventions;
}
