/* capture/tag_pose_internal.h: the tag-pose refinement shared by the one-camera
 * (capture/tag_pose.c) and the multi-camera (capture/triangulate.c) fits. */
#ifndef KT_CAPTURE_TAG_POSE_INTERNAL_H
#define KT_CAPTURE_TAG_POSE_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>

#include "capture/camera.h"
#include "solver/math.h"

/* Levenberg-Marquardt over world_from_tag (perturbed R <- exp([w]x) R, t <- t + dt, world
 * axes) on the 8 * view_count pixel residuals of a tag of edge `size`: view k is cams[k]
 * with corners[8 k .. 8 k + 7]. *pose is the start and receives the optimum. Writes the RMS
 * residual, the covariance sigma^2 (J^T J)^-1 (row-major 6x6, NULL to skip) and the number
 * of iterations. Returns false (outputs untouched) when the start projects a corner behind a
 * camera, or the normal matrix is singular at the optimum. */
bool kt__tag_pose_refine(const kt_camera *const *cams, const double *corners, size_t view_count, double size,
                         double pixel_sigma, int max_iterations, kt_xform *pose, double *rms,
                         double covariance[36], int *iterations);

/* RMS pixel residual of a tag pose over the views; false when a corner is behind a camera. */
bool kt__tag_pose_rms(const kt_camera *const *cams, const double *corners, size_t view_count, double size,
                      kt_xform world_from_tag, double *rms);

/* Inverts the symmetric positive definite n x n (n <= 6) row-major a into inv; false when
 * not positive definite. */
bool kt__spd_inverse(const double *a, size_t n, double *inv);

#endif
