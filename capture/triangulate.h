/* capture/triangulate.h: points and tags seen by several calibrated cameras, and the fusion
 * of pose estimates of one tag in one frame.
 *
 * Point: linear triangulation (Hartley & Zisserman, "Multiple View Geometry", 2nd ed.,
 * section 12.2: each view's undistorted ray gives two linear equations x' (R X)_z - (R X)_x
 * = 0 in the world point; solved by the 3x3 normal equations) followed by Gauss-Newton with
 * Levenberg damping on the pixel reprojection errors through the distortion model. With
 * >= 3 views, while the largest view residual exceeds the outlier threshold, the view whose
 * removal leaves the lowest cost is dropped (leave-one-out), as long as >= 3 views remain
 * before dropping (so at least 2 stay).
 *
 * Tag: LM over world_from_tag on all 8 N corner residuals (capture/tag_pose_internal.h),
 * started from the single-view IPPE solution (capture/tag_pose.h, both branches of every view)
 * with the lowest RMS over all views, which also settles the planar ambiguity.
 *
 * Covariances are sigma^2 (J^T J)^-1 for the pixel noise sigma of the options, in world
 * axes; sigma figures are square roots of traces (RMS of |error| / sigma is 1 when the noise
 * model holds).
 *
 * Per-frame code: no allocation; failures are status codes with a detail, outputs untouched.
 */
#ifndef KT_CAPTURE_TRIANGULATE_H
#define KT_CAPTURE_TRIANGULATE_H

#include <stdbool.h>
#include <stddef.h>

#include "capture/camera.h"
#include "capture/tag_pose.h"
#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_TRIANGULATE_VIEWS_MAX 32
#define KT_TRIANGULATE_OUTLIER_SIGMAS_DEFAULT 5.0

/* Zero-initialised = defaults. */
typedef struct kt_triangulate_options {
    double pixel_sigma;   /* px per coordinate; 0 = KT_TAG_POSE_PIXEL_SIGMA_DEFAULT */
    int max_iterations;   /* 0 = 20 */
    /* A view is an outlier when its residual norm exceeds this many pixel_sigma;
     * 0 = KT_TRIANGULATE_OUTLIER_SIGMAS_DEFAULT; negative: never reject. */
    double outlier_sigmas;
} kt_triangulate_options;

typedef struct kt_triangulated_point {
    kt_vec3 position;       /* world, metres */
    double covariance[9];   /* row-major 3x3, m^2 */
    double sigma;           /* metres, sqrt(trace(covariance)) */
    double rms_px;          /* over the used views' residual coordinates */
    double residual_px[KT_TRIANGULATE_VIEWS_MAX]; /* |residual| per input view, used or not */
    bool used[KT_TRIANGULATE_VIEWS_MAX];
    size_t used_count;
    int iterations;
} kt_triangulated_point;

/* The world point seen at pixels[2 k], pixels[2 k + 1] (kt_camera convention) by cams[k],
 * k < view_count (2..KT_TRIANGULATE_VIEWS_MAX). opts NULL = defaults. Errors:
 * KT_ERR_INVALID_ARG (NULL, count out of range, non-finite pixel, invalid camera or options),
 * KT_ERR_DEGENERATE (a pixel that does not unproject, rays (nearly) parallel, the point
 * behind a used camera, no convergence to a finite point). */
kt_status kt_triangulate_point(const kt_camera *const *cams, const double *pixels, size_t view_count,
                               const kt_triangulate_options *opts, kt_triangulated_point *out);

typedef struct kt_multiview_tag_pose {
    kt_xform world_from_tag;
    double covariance[36]; /* row-major 6x6, world axes, (rotation vector, centre position) */
    double position_sigma; /* metres */
    double rotation_sigma; /* radians */
    double rms_px;         /* over all 8 N residuals */
    double view_rms_px[KT_TRIANGULATE_VIEWS_MAX];
    size_t start_view;     /* the view whose IPPE solution started the fit */
    int iterations;
} kt_multiview_tag_pose;

/* The pose of a tag of edge `size` from its corners in every view: corners[8 k .. 8 k + 7]
 * in cams[k] (kt_camera pixels, capture/markerset.h corner order), view_count
 * 1..KT_TRIANGULATE_VIEWS_MAX. opts as kt_tag_pose_estimate's (pixel_sigma, max_iterations).
 * Errors: as kt_tag_pose_estimate, plus KT_ERR_DEGENERATE when no view gives a start or the
 * joint fit breaks down. */
kt_status kt_triangulate_tag(const kt_camera *const *cams, const double *corners, size_t view_count, double size,
                             const kt_tag_pose_options *opts, kt_multiview_tag_pose *out);

/* One estimate of a tag's world pose for fusion. */
typedef struct kt_pose_estimate {
    kt_xform world_from_tag;
    double covariance[36]; /* as kt_multiview_tag_pose */
    double confidence;     /* [0, 1] */
} kt_pose_estimate;

/* The estimate of a single-view result's chosen solution (its quality's confidence). */
kt_pose_estimate kt_pose_estimate_from_single(const kt_tag_pose_result *r);
/* The estimate of a multi-view fit; confidence 1 / (1 + (rms / (2 pixel_sigma))^2), the
 * single-view fit factor (pixel_sigma <= 0: KT_TAG_POSE_PIXEL_SIGMA_DEFAULT). */
kt_pose_estimate kt_pose_estimate_from_multiview(const kt_multiview_tag_pose *p, double pixel_sigma);

/* Fuses count (1..KT_TRIANGULATE_VIEWS_MAX) estimates of one tag in one frame:
 *   position: the information-weighted mean, P = (sum w_i C_i^-1)^-1,
 *             x = P sum w_i C_i^-1 x_i, with C_i the position block and w_i the confidence;
 *   orientation: the weighted mean on the rotation manifold (the Karcher mean with weights
 *             w_i Cr_i^-1, Cr_i the rotation block): from the most confident estimate, repeat
 *             q <- exp(delta) q with delta = (sum W_i)^-1 sum W_i log(q_i q^-1), which for
 *             close rotations equals the eigenvector quaternion average of Markley et al.
 *             ("Averaging Quaternions", JGCD 2007) with matrix weights;
 *   covariance: block-diagonal, the two information sums' inverses (cross terms dropped);
 *   confidence: 1 - prod(1 - w_i), scaled by exp(-d2 / (2 * 6 * count)) where d2 is the
 *             summed squared Mahalanobis distance of the inputs from the fused pose, so
 *             inconsistent inputs lower it.
 * Estimates with confidence 0 are ignored. Errors: KT_ERR_INVALID_ARG (NULL, count out of
 * range, non-finite values, confidence outside [0, 1]), KT_ERR_DEGENERATE (no estimate with
 * positive confidence, a covariance block not positive definite). */
kt_status kt_pose_fuse(const kt_pose_estimate *estimates, size_t count, kt_pose_estimate *out);

#ifdef __cplusplus
}
#endif

#endif
