/* retarget/actor_calibrate_internal.h: the C interface between actor_calibrate.c (set-up,
 * initial solve, outputs) and its Ceres shim actor_calibrate_ceres.cc (the problem). */
#ifndef KT_RETARGET_ACTOR_CALIBRATE_INTERNAL_H
#define KT_RETARGET_ACTOR_CALIBRATE_INTERNAL_H

#include <stddef.h>

#include "core/status.h"
#include "solver/ceres_ik.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One sample: window frame, bound item, target values and sqrt weights. */
typedef struct kt__calib_obs {
    size_t frame;
    size_t item;
    int has_orientation;
    double p[3];
    double q[4]; /* x y z w */
    double sw_position, sw_orientation;
} kt__calib_obs;

typedef struct kt__calib_item {
    size_t joint;
    int is_tag;
    int fixed;      /* not calibrated */
    double t[3];    /* in/out, bone frame */
    double q[4];    /* in/out, x y z w (tags) */
    double t0[3];   /* prior centre */
    double q0[4];
    double sw_offset, sw_rotation; /* prior sqrt weights (1 / sigma) */
} kt__calib_item;

typedef struct kt__calib_problem {
    const kt_skeleton *skel;  /* the template at the height, unit scales */
    const int *scale_group;   /* [joint_count]: the scale unknown of the segment a joint
                                 carries (scales its children's offsets), -1: none */
    size_t group_count;
    double *scales;           /* [group_count] in/out */
    double sw_scale;          /* prior sqrt weight */
    double sw_pose;           /* sqrt weight of the prior toward each frame's initial pose; 0: 1e-3 */
    double sw_natural;        /* sqrt of the per-frame solve's natural-pose weight (per DoF,
                                 toward the rest pose); 0: none */
    double sw_limit;          /* sqrt weight of the joint-limit penalty per radian (or metre)
                                 beyond a limit; 0: limits not applied */
    int fix_scales;
    size_t frame_count;
    double *poses;            /* [frame_count * param_count] in/out */
    size_t item_count;
    kt__calib_item *items;
    size_t obs_count;
    const kt__calib_obs *obs;
    kt_ceres_loss loss;       /* NONE: plain */
    double loss_scale;
    int max_iterations;
    /* out */
    int iterations, converged;
    double initial_cost, final_cost, seconds;
    char message[256];
} kt__calib_problem;

kt_status kt__actor_calibrate_ceres(kt__calib_problem *p);

#ifdef __cplusplus
}
#endif

#endif
