/* retarget/contacts.h: foot contacts (DESIGN.md, "Retargeting", step 3): detected on the
 * source, planted on the target's ground, measured on the result.
 *
 * Contact points are the mapped foot (ankle) and toe joints of both feet, each detected
 * on its own, so a heel-off phase keeps the toes planted while the ankle rises. A point
 * is in contact while its height above the ground (kt_transfer_ground: its joint height
 * minus the ground minus its own height above the lowest foot joint in the reference
 * pose) and its horizontal speed (central differences) are low; both thresholds are
 * fractions of the source's leg length (hip height), so they fit any size of actor, and
 * use hysteresis: a contact starts when both are below the *_enter values and ends when
 * either exceeds the *_exit value. Contacts shorter than min_duration are dropped.
 *
 * On the target, a contact holds its point at a spot: the horizontal position of the
 * point in the transferred pose at the contact's first frame, at the height
 * ground + the target point's own clearance (its height above the target's lowest foot
 * joint when standing: in the target's reference pose, kt_transfer_report's
 * target_clearance, or in its rest pose), i.e. projected onto the ground plane. When the other point of the same
 * foot is already planted, the spot keeps the foot's length to that point's spot (the
 * direction from the transferred pose), so the two hard targets on the rigid foot agree.
 *
 * Sliding: per contact interval, the horizontal path length of the point over the
 * interval's frames. Penetration: over every frame and every mapped foot point, how far
 * the point is below its standing height ground + clearance.
 *
 * `clearance` below: [KT_HUMANOID_BONE_COUNT] standing heights by canonical bone
 * (kt_transfer_report.target_clearance), or NULL for the target's rest pose's
 * (kt_transfer_clearance), which is right only for a rig whose rest pose stands like the
 * source's reference.
 */
#ifndef KT_RETARGET_CONTACTS_H
#define KT_RETARGET_CONTACTS_H

#include <stddef.h>

#include "core/status.h"
#include "retarget/bonemap.h"
#include "solver/math.h"
#include "solver/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A zeroed struct means the defaults. */
typedef struct kt_contact_options {
    double height_enter;  /* fraction of leg length; 0: 0.02 */
    double height_exit;   /* 0: 0.04 */
    double speed_enter;   /* leg lengths per second; 0: 0.25 */
    double speed_exit;    /* 0: 0.5 */
    double min_duration;  /* seconds; 0: 0.1 */
} kt_contact_options;

typedef struct kt_contact {
    int bone;             /* canonical bone: KT_HUMANOID_LEFT_FOOT, _LEFT_TOES, _RIGHT_FOOT, _RIGHT_TOES */
    size_t start, end;    /* first and last frame, inclusive */
    kt_vec3 spot;         /* planted position on the target (kt_contacts_plant) */
} kt_contact;

/* Detects contacts on `source` (mapped by map) with the ground height `ground` and the
 * reference pose `reference` (NULL: rest). *out gets a malloc'ed array ordered by start
 * frame (free() it; NULL when there are none), *count its length. Errors:
 * KT_ERR_INVALID_ARG (NULL pointers, bad thresholds: not finite, negative, exit below
 * enter, no foot mapped), KT_ERR_OUT_OF_MEMORY; outputs untouched on failure. */
kt_status kt_contacts_detect(const kt_motion *source, const kt_bonemap *map, const double *reference, double ground,
                             const kt_contact_options *options, kt_contact **out, size_t *count);

/* Fills every contact's spot from `target` (the transferred clip, mapped by map), as
 * described above. Contacts must lie within the clip's frames (KT_ERR_INVALID_ARG). */
kt_status kt_contacts_plant(const kt_motion *target, const kt_bonemap *map, double ground, const double *clearance,
                            kt_contact *contacts, size_t count);

typedef struct kt_contact_metrics {
    double sliding_max;   /* largest per-interval horizontal path, metres */
    double sliding_mean;  /* mean over intervals */
    double penetration;   /* deepest point below its standing height, metres (>= 0) */
    size_t intervals;
} kt_contact_metrics;

/* Measures sliding over the contacts' intervals and penetration over all frames of
 * `motion` (mapped by map). */
kt_status kt_contacts_measure(const kt_motion *motion, const kt_bonemap *map, double ground, const double *clearance,
                              const kt_contact *contacts, size_t count, kt_contact_metrics *out);

#ifdef __cplusplus
}
#endif

#endif
