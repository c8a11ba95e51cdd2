/* retarget/retarget.h: the retargeting driver (DESIGN.md, "Retargeting", steps 2 and 3):
 * transfer (transfer.h), then per frame one IK job (solver/ik.h) on the target with
 *   - hard targets: planted foot points during their contacts (contacts.h) and held
 *     effector keys (effector_keys.h), solved exactly through the lecture's Lagrange
 *     (KKT) system [2 B^T B  A^T; A 0] [x; lambda] = [2 B^T q; p];
 *   - soft terms: the natural pose = the transferred pose of the frame (the lecture's
 *     h = sum w_i (theta_i - theta'_i)^2), the transferred positions of the hands and
 *     the head (unless keyed), and optionally a temporal prior toward the previous
 *     solution.
 * Blending: for blend_time seconds before a contact starts and after it ends the planted
 * spot pulls as a soft position target whose share s rises smoothly (smoothstep) toward
 * the contact: weight = stiffness * s / (1 - s) against the pose term's stiffness, so the
 * foot eases onto the spot and the switch to the hard target at the contact's first frame
 * moves it only by the small remainder; effector keys blend the same way over their
 * file's blend time. With contacts on, a foot point below the ground (its standing height,
 * kt_transfer_report.target_clearance) is lifted onto it: softly before the solve, hard
 * after it when the solve pushed it there, each time moved with the foot's other point
 * when that is held or blending, so the two targets agree with the rigid foot. Frames
 * with no hard, blending or lifting target keep the transferred pose unchanged (no
 * solve); without contacts and keys the output is the plain transfer.
 *
 * A hard target the skeleton cannot reach leaves the KKT system inconsistent: the frame
 * is then solved as far as it goes (kt_ik's report: converged = 0), counted in
 * unreachable_frames and flagged in its frame report; the run still succeeds.
 * Everything is allocated before the frame loop; frames allocate nothing.
 */
#ifndef KT_RETARGET_RETARGET_H
#define KT_RETARGET_RETARGET_H

#include <stddef.h>

#include "core/status.h"
#include "retarget/bonemap.h"
#include "retarget/contacts.h"
#include "retarget/effector_keys.h"
#include "retarget/transfer.h"
#include "solver/ik.h"
#include "solver/motion.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A zeroed struct means the defaults. */
typedef struct kt_retarget_options {
    kt_transfer_options transfer;
    int contacts;                 /* nonzero: detect foot contacts and hold them */
    kt_contact_options contact;
    const kt_effector_keys *keys; /* borrowed, or NULL */
    const char *keys_path;        /* a keys file read here when keys is NULL; NULL: none */
    double pose_weight;           /* natural-pose weight per DoF; 0: 1 */
    double effector_weight;       /* soft hands/head positions, per m^2; 0: 10 */
    double prior_weight;          /* temporal prior per DoF; 0: off */
    double blend_time;            /* contact blending, seconds; 0: 0.1; < 0: none */
    double reach_tolerance;       /* hard residual (m or rad) above which a frame counts as
                                     unreachable; 0: 1e-6 */
    kt_ik_options ik;             /* per-frame solver settings (zero: kt_ik defaults) */
} kt_retarget_options;

typedef struct kt_retarget_frame {
    int solved;            /* 0 when the frame kept the transferred pose (nothing to hold) */
    int iterations;
    size_t hard_targets;   /* hard targets in this frame */
    double hard_residual;  /* largest hard-target error after the solve (m or rad) */
    double soft_rms;       /* RMS of the soft position targets' errors (m), incl. blending ones */
    int unreachable;       /* hard_residual > reach_tolerance */
} kt_retarget_frame;

typedef struct kt_retarget_report {
    kt_transfer_report transfer;
    kt_retarget_frame *frames;     /* owned [frame_count] */
    size_t frame_count;
    kt_contact *contacts;          /* owned [contact_count], spots planted on the target */
    size_t contact_count;
    kt_contact_metrics before;     /* plain transfer */
    kt_contact_metrics after;      /* with contacts and keys */
    size_t unreachable_frames;
    double hard_residual_max;
    int iterations_max;
} kt_retarget_report;

/* Frees the report's arrays (the struct itself is the caller's); NULL is fine. */
void kt_retarget_report_free(kt_retarget_report *report);

/* source (mapped by source_map) onto target (mapped by target_map): *out gets the new
 * clip; report optional (free it with kt_retarget_report_free). Errors as
 * kt_transfer_run, plus KT_ERR_INVALID_ARG for bad weights, effector keys on a bone the
 * target does not map, or the keys file's errors (kt_effector_keys_read). *out and the
 * report are untouched on failure. */
kt_status kt_retarget_run(const kt_motion *source, const kt_bonemap *source_map, const kt_skeleton *target,
                          const kt_bonemap *target_map, const kt_retarget_options *options, kt_motion **out,
                          kt_retarget_report *report);

#ifdef __cplusplus
}
#endif

#endif
