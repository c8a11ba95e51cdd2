/* retarget/actor_calibrate.h: actor calibration (DESIGN.md, "the actor"): the actor's
 * segment lengths and where each tag / named marker sits on its bone, from a window of
 * captured frames, as ONE nonlinear least-squares problem over all of them (Ceres;
 * retarget/actor_calibrate_ceres.cc):
 *
 *   unknowns: every window frame's pose (57 DoF on the humanoid), one scale factor per
 *             humanoid segment (kt_humanoid_describe's segment_scale; left and right
 *             shared when `symmetric`), each tag's pose and each marker's offset on its
 *             bone (tags/markers the markerset gives as measured are calibrated too
 *             unless fix_given; their initial pose is the prior's centre);
 *   residuals: for every valid sample in the window, the bound point's position minus
 *             the sample, / sigma, and for tags with an orientation the rotation vector
 *             of (tag q * sample q^-1), / orientation_sigma, both under a robust loss
 *             (Huber by default, scale loss_scale in sigma units; Triggs et al. 2000,
 *             "Bundle adjustment - a modern synthesis", sec. 3.3, on robust cost
 *             functions); weak priors (s - 1) / scale_sigma, (t - t0) / offset_sigma and
 *             rotvec(q q0^-1) / rotation_sigma, which hold the directions the window
 *             does not observe (a marker's offset along an axis the bone never turns
 *             about) near the template and the markerset; and per frame the per-frame
 *             solve's own pose terms (options.solve): its natural-pose prior
 *             sqrt(natural_weight) * tangent(pose) and its joint limits as a penalty on
 *             the excess beyond each limit (none when solve.ik.ignore_limits). Without
 *             them the window settles on poses the per-frame solve cannot take (on
 *             OpenSim's walk: the marker-less spine joints trading +-40 deg, knees
 *             hyper-extended by 12 deg) with the markerset fitted to those, and the
 *             calibrated actor then solves no better than the template (20 mm);
 *   start:    the per-frame actor solve (actor_solve.h) on the template with the given
 *             markerset over the whole clip, read at the window frames; named markers
 *             without an offset start at the mean of their samples in the bone frames.
 * The pose blocks are eliminated by the Schur complement (Ceres DENSE_SCHUR: each data
 * residual touches one frame's pose and the shared lengths and tag pose), the structure
 * of bundle adjustment, so a window costs little more than its shared unknowns.
 * Derivatives by automatic differentiation (ceres::DynamicAutoDiffCostFunction).
 */
#ifndef KT_RETARGET_ACTOR_CALIBRATE_H
#define KT_RETARGET_ACTOR_CALIBRATE_H

#include <stddef.h>

#include "capture/markerset.h"
#include "capture/tracks.h"
#include "core/status.h"
#include "retarget/actor_solve.h"
#include "solver/ceres_ik.h"
#include "solver/humanoid.h"
#include "solver/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A zeroed struct means the defaults given here. */
typedef struct kt_actor_calibrate_options {
    const size_t *frames;      /* borrowed [frame_count]: the window; NULL: every stride-th frame */
    size_t frame_count;
    size_t max_frames;         /* 0: 40 (window size when frames is NULL: stride = ceil(frames / max)) */
    double height;             /* the template's height, m; 0: KT_HUMANOID_DEFAULT_HEIGHT */
    int symmetric;             /* nonzero: left and right segments share one scale */
    int fix_scales;            /* nonzero: lengths are not calibrated */
    int fix_given;             /* nonzero: tags with calibrate = 0 and markers with an offset stay */
    double position_sigma;     /* 0: 0.01 m */
    double orientation_sigma;  /* 0: 0.05 rad */
    double scale_sigma;        /* 0: 0.2 (prior on each scale) */
    double offset_sigma;       /* 0: 0.05 m (prior on tag / marker offsets) */
    double rotation_sigma;     /* 0: 0.5 rad (prior on tag rotations) */
    kt_ceres_loss loss;        /* 0 (KT_CERES_LOSS_NONE) means Huber; set Cauchy explicitly */
    double loss_scale;         /* 0: 2 (sigma units) */
    int no_loss;               /* nonzero: plain least squares */
    int max_iterations;        /* 0: 100 */
    kt_actor_solve_options solve; /* the initial per-frame solve; its natural_weight and
                                     ik.ignore_limits also set the window's pose terms */
} kt_actor_calibrate_options;

#define KT_ACTOR_CALIBRATE_MESSAGE_MAX 256

typedef struct kt_actor_calibration {
    double height;                                /* the template height used */
    double segment_scale[KT_HUMANOID_BONE_COUNT]; /* estimated (leaf bones: 1) */
    size_t frames;               /* window frames */
    size_t observations;         /* samples used (position rows / 3) */
    double rms_before, rms_after; /* marker position RMS over the window, m (unweighted) */
    double max_before, max_after;
    double orientation_rms_before, orientation_rms_after; /* rad */
    int iterations;
    int converged;               /* Ceres reported convergence */
    double initial_cost, final_cost;
    double solve_seconds;        /* in ceres::Solve */
    double seconds;              /* the whole calibration, including the initial solve */
    char message[KT_ACTOR_CALIBRATE_MESSAGE_MAX];
} kt_actor_calibration;

/* Calibrates from `tracks` bound to `ms` (see actor.h) on the humanoid template. Outputs
 * (each optional but at least one): *out_ms, a copy of ms with the estimated tag poses
 * (calibrate flags kept) and marker offsets (has_offset set), ready for
 * kt_markerset_write; *out_skel, kt_humanoid_create_scaled(height, segment_scale);
 * *report. Errors: KT_ERR_INVALID_ARG for NULLs, bad options (named), a window frame out
 * of range or fewer than 2 usable window frames; KT_ERR_NOT_FOUND when nothing binds;
 * KT_ERR_DEPENDENCY when Ceres fails (its message in the detail). Outputs untouched on
 * failure. */
kt_status kt_actor_calibrate(const kt_marker_tracks *tracks, const kt_markerset *ms,
                             const kt_actor_calibrate_options *options, kt_markerset **out_ms,
                             kt_skeleton **out_skel, kt_actor_calibration *report);

#ifdef __cplusplus
}
#endif

#endif
