/* retarget/transfer_internal.h: helpers shared by the transfer, contacts and driver files
 * (not installed; the canonical tree and the rest-pose alignment of transfer.h). */
#ifndef KT_RETARGET_TRANSFER_INTERNAL_H
#define KT_RETARGET_TRANSFER_INTERNAL_H

#include "core/status.h"
#include "retarget/bonemap.h"
#include "solver/math.h"
#include "solver/skeleton.h"

/* Parent of a canonical bone in the humanoid tree (-1 for the hips). */
int kt__canonical_parent(int bone);

/* Checks a map against a skeleton: entries in range or -1, no joint used twice, hips
 * mapped. `what` names the map in the detail ("source map"). */
kt_status kt__bonemap_check(const kt_skeleton *skel, const kt_bonemap *map, const char *what);

/* The foot points contacts and the ground use: leftFoot, leftToes, rightFoot, rightToes. */
#define KT__FOOT_POINTS 4
extern const int kt__foot_bones[KT__FOOT_POINTS];

/* The other point of the same foot (foot <-> toes), or -1 for a bone that is neither. */
int kt__foot_partner(int bone);

/* A[b] for every canonical bone (transfer.h): the rotation turning the target's rest bone
 * onto the source's reference bone; identity for bones unmapped on either side.
 * src_world / tgt_world are the skeletons' world frames in the reference / rest pose. */
void kt__align_bones(const kt_xform *src_world, const kt_bonemap *src_map, const kt_xform *tgt_world,
                     const kt_bonemap *tgt_map, kt_quat align[KT_HUMANOID_BONE_COUNT]);

/* The shortest-arc rotation turning unit u onto unit v. */
kt_quat kt__quat_arc(kt_vec3 u, kt_vec3 v);

#endif
