/* retarget/bonemap.h: which joint of a character (or of a source skeleton) plays which
 * canonical humanoid bone (DESIGN.md, kt_bonemap). Canonical bones are the VRM humanoid names
 * of solver/humanoid.h (KT_HUMANOID_HIPS .. KT_HUMANOID_RIGHT_TOES), so maps are portable
 * between rigs.
 *
 * kt_bonemap_auto recognises the common naming conventions (Mixamo, the Unreal mannequin, VRM,
 * the CMU BVH and ASF names, Blender Rigify deform bones, the Khronos CesiumMan / RiggedFigure
 * rig) and confirms the result by topology (two legs below the hips, arms below the chest, a
 * head above the neck). A JSON override file (kt_bonemap_read) maps canonical names to joint
 * names explicitly:
 *
 *   { "convention": "custom",              optional, informational
 *     "bones": { "hips": "pelvis", "leftUpperLeg": "thigh_l", ... } }
 *                                          canonical name -> joint name; null unmaps a bone
 *
 * A map may leave bones unmapped (a rig without toes or upper chest); the transfer treats an
 * unmapped canonical bone as folded into its mapped parent. hips must be mapped.
 */
#ifndef KT_RETARGET_BONEMAP_H
#define KT_RETARGET_BONEMAP_H

#include <stddef.h>

#include "core/status.h"
#include "solver/humanoid.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_BONEMAP_CONVENTION_MAX 32

typedef struct kt_bonemap {
    /* Skeleton joint index playing each canonical bone, -1 when unmapped. */
    int joint[KT_HUMANOID_BONE_COUNT];
    /* The convention recognised ("mixamo", "unreal", "vrm", "cmu_bvh", "cmu_asf", "rigify",
     * "khronos", "kinetag"), or "custom" for a file, "" when none. */
    char convention[KT_BONEMAP_CONVENTION_MAX];
} kt_bonemap;

#ifdef __cplusplus
}
#endif

#endif
