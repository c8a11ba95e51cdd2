/* capture/pnp_cv.h: OpenCV's planar-square PnP (cv::solvePnPGeneric with SOLVEPNP_IPPE_SQUARE),
 * the reference that tests hold kinetag's own tag pose (capture/tag_pose.h) against. Not used
 * by the pipeline. */
#ifndef KT_CAPTURE_PNP_CV_H
#define KT_CAPTURE_PNP_CV_H

#include <stddef.h>

#include "capture/camera.h"
#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Poses camera_from_tag[0..*count-1] (at most 2, sorted by OpenCV's reprojection error,
 * which goes to rms_px[]) of a tag of edge `size` from corners[8] (kt_camera pixels,
 * capture/markerset.h corner order), through the camera's intrinsics and distortion.
 * KT_ERR_INVALID_ARG for bad arguments, KT_ERR_DEPENDENCY when OpenCV throws or finds none. */
kt_status kt_pnp_cv_ippe_square(const kt_camera *cam, const double corners[8], double size,
                                kt_xform camera_from_tag[2], double rms_px[2], size_t *count);

#ifdef __cplusplus
}
#endif

#endif
