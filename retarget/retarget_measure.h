/* retarget/retarget_measure.h: figures of a retargeted clip against its source, for
 * reports and acceptance tests: how far the target's limbs point away from the
 * source's, how fast planted feet slide, and which unit a BVH file is in.
 */
#ifndef KT_RETARGET_RETARGET_MEASURE_H
#define KT_RETARGET_RETARGET_MEASURE_H

#include <stddef.h>

#include "core/status.h"
#include "retarget/bonemap.h"
#include "retarget/contacts.h"
#include "solver/motion.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

/* World direction error of the limb segments (upper arm -> lower arm -> hand, upper
 * leg -> lower leg -> foot -> toes, neck -> head, on both sides): per frame and per segment
 * mapped at both ends on both clips, the angle between the source's and the target's
 * unit direction from the segment's first joint to its second. The transfer carries
 * world rotation changes through a rest alignment of these directions (transfer.h), so
 * the angle measures what the constraints (planted feet) and joint limits changed.
 * Both clips must have the same frame count. */
typedef struct kt_direction_error {
    double mean, p95, max; /* radians over all frames and segments */
    size_t segments;       /* segments compared per frame */
} kt_direction_error;

kt_status kt_measure_directions(const kt_motion *source, const kt_bonemap *source_map, const kt_motion *target,
                                const kt_bonemap *target_map, kt_direction_error *out);

/* Mean horizontal speed of the contact points over their contact intervals (total path
 * over total time, m/s) on `motion` (mapped by map); 0 when there are no contacts. */
kt_status kt_measure_sliding_speed(const kt_motion *motion, const kt_bonemap *map, const kt_contact *contacts,
                                   size_t count, double *out);

/* The BVH unit of a skeleton read at scale 1 (file units): the candidate among metres,
 * centimetres, millimetres, inches and the CMU unit (0.0254 / 0.45 m) that puts the rest
 * pose's largest extent (the stature, or the arm span of a T-pose) closest, in ratio,
 * to 1.75 m. *height gets that extent in metres at the chosen scale. */
/* The largest extent (x, y or z) of the rest pose's joint positions, metres. */
double kt_measure_rest_extent(const kt_skeleton *skel);

/* A skeleton without extent gives KT_BVH_DETECT_DEFAULT (centimetres). */
#define KT_BVH_DETECT_DEFAULT 0.01
double kt_bvh_detect_scale(const kt_skeleton *file_units, double *height);

#ifdef __cplusplus
}
#endif

#endif
