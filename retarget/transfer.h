/* retarget/transfer.h: motion transfer from one skeleton onto another through bone maps
 * (DESIGN.md, "Retargeting", step 2).
 *
 * Rest poses are aligned bone by bone in world space. For every canonical bone b mapped
 * on both sides, with Ws_b the source bone's world orientation, Ws_b^ref the same in the
 * source's reference pose (its rest pose, or a pose the caller gives, e.g. a T-pose frame
 * of a CMU clip) and Wt_b^rest the target bone's world rest orientation,
 *     Wt_b = (Ws_b Ws_b^ref^-1) A_b Wt_b^rest
 * where A_b turns the target's rest bone onto the source's reference bone: the world
 * rotation change of the source is carried through the alignment, and the target's own
 * local frames (their roll about the bone) never enter, so rigs whose bone frames are
 * rolled differently transfer alike. A_b is built down the canonical tree: the hips (and
 * the spine, chest, upperChest, neck) align a frame of two directions (up the spine,
 * and left-right between the legs or the upper arms), so a source facing another way is
 * turned with it; a limb bone first takes its parent's alignment, then the shortest arc
 * that turns its direction (toward the next mapped bone down the limb) onto the
 * source's; leaf bones (head, hands, toes) take their parent's. This is what makes a
 * T-pose source drive an A-pose target with the world arm directions kept (and the other
 * way round); kt_rest_pose_classify names the rest pose from the arm angle for reports
 * and checks. With align = KT_TRANSFER_ALIGN_NONE the rest orientations are taken as
 * matching (A_b = identity), which is exact for identical rigs.
 *
 * Bones unmapped on the target keep their rest local rotation; a source bone unmapped
 * between two mapped ones (CMU's LHipJoint, Neck1) is folded in, since only the mapped
 * bones' world orientations are read. A target hinge (knee, elbow) takes the twist of
 * the wanted local rotation about its axis (swing-twist decomposition); the result is
 * projected onto the target's joint limits unless ignore_limits.
 *
 * Root translation: the hips' world position is scaled by the leg-length ratio
 * s = (target hip height) / (source hip height), both measured in the same stance, the
 * reference pose (the source's, and on the target the source's reference transferred
 * onto it, "the target's reference pose"), from the hips down to the lowest mapped foot
 * or toe joint, about the ground: p_t = (s p_s.x, g + s (p_s.y - g), s p_s.z), so the
 * ground height g is the same on both (kt_transfer_ground finds it, see below). The
 * target's rest pose is not used for this: a rig's rest (node) pose may stand otherwise
 * than its source (the COLLADA-converted Khronos rigs have the feet pointed down 60
 * degrees, the ankle 65 mm above the toe joint, where the CMU reference has 25 mm), and
 * a leg measured there would lift the whole body off the ground by the difference.
 */
#ifndef KT_RETARGET_TRANSFER_H
#define KT_RETARGET_TRANSFER_H

#include <stddef.h>

#include "core/status.h"
#include "retarget/bonemap.h"
#include "solver/motion.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kt_rest_pose_kind {
    KT_REST_POSE_UNKNOWN = 0, /* the arms are not mapped, or hang lower than 70 degrees */
    KT_REST_POSE_T,           /* upper arms within 20 degrees of horizontal */
    KT_REST_POSE_A            /* upper arms 20 .. 70 degrees below horizontal */
} kt_rest_pose_kind;

/* "unknown", "T-pose", "A-pose". */
const char *kt_rest_pose_kind_name(kt_rest_pose_kind kind);

/* Names the pose `params` (NULL: the rest pose) of `skel` from the mean angle of the two
 * upper arms (upperArm -> lowerArm joints, else -> hand) below the horizontal plane;
 * *arm_angle (optional) gets that angle in radians (NaN when no arm is mapped). */
kt_rest_pose_kind kt_rest_pose_classify(const kt_skeleton *skel, const kt_bonemap *map, const double *params,
                                        double *arm_angle);

typedef enum kt_transfer_align {
    KT_TRANSFER_ALIGN_BONES = 0, /* per-bone alignment of rest directions (above) */
    KT_TRANSFER_ALIGN_NONE       /* rest orientations taken as matching */
} kt_transfer_align;

/* A zeroed struct means the defaults. */
typedef struct kt_transfer_options {
    kt_transfer_align align;
    const double *source_reference; /* borrowed [source param_count] or NULL: the source's rest
                                       pose is its reference (T-pose or A-pose) */
    int has_ground;                 /* nonzero: ground_height below is the ground */
    double ground_height;           /* world y of the ground (see kt_transfer_ground) */
    int ignore_limits;              /* nonzero: the transferred pose is not clamped to limits */
} kt_transfer_options;

/* What a transfer found. */
typedef struct kt_transfer_report {
    kt_rest_pose_kind source_kind, target_kind; /* of the source reference and the target rest */
    double source_arm_angle, target_arm_angle;  /* radians below horizontal */
    double scale;             /* leg-length ratio applied to the root */
    double source_leg, target_leg; /* hip heights above the lowest foot joint, metres */
    double ground;            /* ground height used, world y */
    size_t mapped_bones;      /* canonical bones mapped on both sides */
    size_t clamped;           /* DoF values clamped to the target's limits, over all frames */
    double target_clearance[KT_HUMANOID_BONE_COUNT]; /* the target's foot / toe joints' heights
                                 above the lowest of them in its reference pose, by canonical
                                 bone (kt_transfer_clearance): their standing heights above
                                 the ground, for kt_contacts_plant and kt_contacts_measure */
} kt_transfer_report;

/* The ground height of a clip: the 5th percentile over frames of the lowest value, over
 * mapped foot / toe joints, of the joint's height minus its height above the lowest such joint in the
 * reference pose, i.e. the height of the lowest foot joint when the foot stands as in
 * the reference pose (soles are unknown for an arbitrary rig, so the ground is measured
 * at that joint). reference NULL: the rest pose. KT_ERR_INVALID_ARG when no foot or toe
 * is mapped. */
kt_status kt_transfer_ground(const kt_motion *source, const kt_bonemap *map, const double *reference,
                             double *out);

/* Each mapped foot / toe joint's height above the lowest of them in `params` (NULL:
 * rest), by canonical bone into clearance[KT_HUMANOID_BONE_COUNT] (0 for other bones);
 * *leg (optional) gets the hips' height above that lowest joint. */
void kt_transfer_clearance(const kt_skeleton *skel, const kt_bonemap *map, const double *params,
                           double clearance[KT_HUMANOID_BONE_COUNT], double *leg);

/* Transfers `source` (a clip on any skeleton, mapped by source_map) onto `target`
 * (mapped by target_map): *out gets a new clip on a copy of target at the source's
 * frame rate and frame count, quaternions on one hemisphere frame to frame.
 * report optional. Errors: KT_ERR_INVALID_ARG for NULL pointers, map entries out of range,
 * hips unmapped on either side, a target without a free joint at or above its hips, a
 * reference pose that fails kt_pose_validate, no mapped foot (for the ground and the
 * leg ratio), a degenerate (zero) leg length; KT_ERR_OUT_OF_MEMORY. *out untouched on
 * failure. */
kt_status kt_transfer_run(const kt_motion *source, const kt_bonemap *source_map, const kt_skeleton *target,
                          const kt_bonemap *target_map, const kt_transfer_options *options, kt_motion **out,
                          kt_transfer_report *report);

#ifdef __cplusplus
}
#endif

#endif
