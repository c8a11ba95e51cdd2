/* capture/tag_pose.h: the pose of one square tag from its four corners in one camera.
 *
 * Method: the corners are undistorted to normalised image coordinates, the plane
 * homography from the tag's square to them is fitted (DLT on the four points), and the
 * two rotations that explain the homography's first-order behaviour at the tag centre are
 * found in closed form by IPPE (T. Collins and A. Bartoli, "Infinitesimal Plane-based Pose
 * Estimation", IJCV 109(3), 2014, section 4: the 2x2 Jacobian of the homography at the
 * centre, turned by the rotation that brings the centre's viewing ray onto the optical
 * axis, is a scaled 2x2 block of the rotation; its largest singular value gives the depth
 * and the two completions of the block, third row +-(e, f), the two-fold planar pose
 * ambiguity). Each rotation gets its translation by linear least squares over the four
 * points (paper, section 5) and is then refined by Levenberg-Marquardt on the 8 pixel
 * reprojection residuals through the full distortion model (kt_camera_project_camera and
 * its Jacobian); the pose is perturbed as R <- exp([w]x) R, t <- t + dt in the camera frame.
 *
 * Frames: the tag frame of capture/markerset.h (centre of the black square, x right, y up,
 * z out of the face; corner k at kt_markerset_tag_corners(size)[k], the detector's order).
 * Pixels in kt_camera's convention (pixel centres on integers); kt_tag_pose_from_detection
 * converts from the detector's (+0.5) convention.
 *
 * Covariance: with independent pixel noise of standard deviation sigma (options.pixel_sigma)
 * on each corner coordinate, the pose covariance is sigma^2 (J^T J)^-1 at the optimum (J the
 * 8x6 residual Jacobian). It is stored in world axes over (rotation vector, position of the
 * tag centre); position_sigma = sqrt(trace of the position block), so |error| / position_sigma
 * has an RMS of 1 when the noise model holds (likewise rotation_sigma in radians).
 *
 * Per-frame code: no allocation; numeric failures are status codes with a detail, outputs
 * untouched.
 */
#ifndef KT_CAPTURE_TAG_POSE_H
#define KT_CAPTURE_TAG_POSE_H

#include <stdbool.h>
#include <stddef.h>

#include "capture/camera.h"
#include "capture/detect.h"
#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_TAG_POSE_PIXEL_SIGMA_DEFAULT 0.5
#define KT_TAG_POSE_ITERATIONS_DEFAULT 20
#define KT_TAG_POSE_CONTINUITY_RATIO_DEFAULT 4.0
#define KT_TAG_POSE_NOISE_FLOOR_DEFAULT 3.0

/* Zero-initialised = defaults. */
typedef struct kt_tag_pose_options {
    double pixel_sigma;      /* corner noise, px per coordinate; 0 = KT_TAG_POSE_PIXEL_SIGMA_DEFAULT */
    int max_iterations;      /* LM iterations per solution; 0 = KT_TAG_POSE_ITERATIONS_DEFAULT */
    /* Continuity rule (kt_tag_pose_choose): the solution nearer the previous orientation is
     * kept unless its RMS is above noise_floor * pixel_sigma AND above continuity_ratio times
     * the other's RMS. 0 = the defaults (4 and 3). */
    double continuity_ratio;
    double noise_floor;
} kt_tag_pose_options;

typedef struct kt_tag_pose_solution {
    kt_xform camera_from_tag; /* p_cam = q p_tag + t */
    kt_xform world_from_tag;  /* camera->world_from_camera * camera_from_tag */
    kt_xform ippe_camera_from_tag; /* the closed-form IPPE pose before refinement */
    double rms_px;            /* RMS over the 8 pixel residuals after refinement */
    double covariance[36];    /* row-major 6x6, world axes, (rotation vector, centre position) */
    double position_sigma;    /* metres, sqrt(trace(position block)) */
    double rotation_sigma;    /* radians, sqrt(trace(rotation block)) */
    int iterations;           /* LM iterations taken */
} kt_tag_pose_solution;

typedef struct kt_tag_pose_quality {
    double rms_px;          /* of the chosen solution */
    double decision_margin; /* the detector's; negative when unknown (raw corners) */
    double size_px;         /* square root of the corner quadrilateral's area, px */
    double ambiguity;       /* rms of the better / rms of the worse solution, in [0, 1]; 0 when
                               only one distinct solution exists; near 1: the two are equally
                               plausible from this view alone */
    double position_sigma;  /* metres, of the chosen solution */
    double rotation_sigma;  /* radians */
    /* Product of four factors in [0, 1], each 1/2 at a documented knee:
     *   fit    1 / (1 + (rms / (2 sigma))^2)       (rms twice the assumed noise: 1/2)
     *   margin m / (m + 30), or 1 when unknown    (AprilTag's margin 30: 1/2)
     *   size   s^2 / (s^2 + 20^2)                (a 20 px tag: 1/2)
     *   choice 1 - ambiguity / 2                  (indistinguishable pair: 1/2)
     * A heuristic ordering for fusion and gating, not a probability. */
    double confidence;
} kt_tag_pose_quality;

typedef struct kt_tag_pose_result {
    kt_tag_pose_solution solutions[2]; /* [0] the lower RMS */
    size_t count;                      /* 1 or 2 distinct solutions */
    size_t chosen;                     /* index into solutions */
    bool used_previous;                /* the choice followed the previous orientation */
    kt_tag_pose_quality quality;       /* of solutions[chosen] */
} kt_tag_pose_result;

/* Both poses of a tag of edge `size` (metres, > 0) from corners[8] = u0 v0 .. u3 v3 (pixels,
 * kt_camera convention, markerset corner order). previous_world_q (NULL: none) is the tag's
 * world orientation in the previous frame, for kt_tag_pose_choose; decision_margin < 0 when
 * unknown. opts NULL = defaults. Errors: KT_ERR_INVALID_ARG (NULL, bad size or options, a
 * non-finite corner, invalid camera), KT_ERR_DEGENERATE (a corner that does not undistort,
 * three collinear corners, a singular homography, no solution with every corner in front of
 * the camera and the face towards it, LM breakdown). */
kt_status kt_tag_pose_estimate(const kt_camera *cam, const double corners[8], double size,
                               double decision_margin, const kt_quat *previous_world_q,
                               const kt_tag_pose_options *opts, kt_tag_pose_result *out);

/* As kt_tag_pose_estimate with the detection's corners (shifted by -0.5 px to kt_camera's
 * convention) and decision margin. */
kt_status kt_tag_pose_from_detection(const kt_camera *cam, const kt_tag_detection *det, double size,
                                     const kt_quat *previous_world_q, const kt_tag_pose_options *opts,
                                     kt_tag_pose_result *out);

/* Re-chooses between the solutions of `res` (in place) with the continuity rule of
 * kt_tag_pose_options (previous_world_q NULL: the lower RMS) and recomputes res->quality. */
void kt_tag_pose_choose(kt_tag_pose_result *res, const kt_quat *previous_world_q, const kt_tag_pose_options *opts);

#ifdef __cplusplus
}
#endif

#endif
