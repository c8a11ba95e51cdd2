/* capture/camera.h: the pinhole camera with OpenCV's lens distortion (DESIGN.md, kt_camera).
 *
 * Conventions:
 *   - Camera frame: OpenCV, x right, y down, z forward (the optical axis); metres.
 *   - World frame: right-handed, Y up, metres. world_from_camera maps camera-frame points
 *     to world points, p_world = rotate(q, p_cam) + t, so t is the camera's position in the
 *     world and a world point is seen at p_cam = rotate(q^-1, p_world - t).
 *   - Pixels: (u, v) with u along image columns, v along rows, (0, 0) the centre of the
 *     top-left pixel (OpenCV's convention), so an image of width w spans u in [-0.5, w - 0.5].
 *   - Pixel arrays are interleaved doubles u0 v0 u1 v1 ...; a 2x3 Jacobian is row-major
 *     [du/dX du/dY du/dZ dv/dX dv/dY dv/dZ].
 *
 * The model is OpenCV's (calib3d documentation, "Camera Calibration and 3D Reconstruction"):
 *     x' = X / Z, y' = Y / Z, r^2 = x'^2 + y'^2
 *     x'' = x' (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
 *           + 2 p1 x' y' + p2 (r^2 + 2 x'^2)
 *     y'' = y' (same radial factor) + p1 (r^2 + 2 y'^2) + 2 p2 x' y'
 *     u = fx x'' + cx,  v = fy y'' + cy
 * with the coefficients in OpenCV's order k1 k2 p1 p2 [k3 [k4 k5 k6]]; missing ones are 0,
 * so the 4-, 5- and 8-coefficient vectors OpenCV's calibrateCamera returns are read as is.
 * The thin-prism and tilt terms (12 and 14 coefficients) are not supported.
 *
 * Everything here except reading and writing files is per-frame code: no allocation, no
 * status detail; numeric outcomes (behind the camera, no convergence) are return flags.
 */
#ifndef KT_CAPTURE_CAMERA_H
#define KT_CAPTURE_CAMERA_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_CAMERA_DISTORTION_MAX 8

/* Newton's method on the distortion map stops when |distort(x) - x_d| <= this (normalised
 * image units, about 5e-10 px at f = 500) or after KT_CAMERA_UNDISTORT_MAX_ITERATIONS. */
#define KT_CAMERA_UNDISTORT_TOLERANCE 1e-12
#define KT_CAMERA_UNDISTORT_MAX_ITERATIONS 50

typedef struct kt_camera {
    int width, height;        /* image size in pixels, > 0 */
    double fx, fy;            /* focal lengths in pixels, > 0 */
    double cx, cy;            /* principal point in pixels */
    double distortion[KT_CAMERA_DISTORTION_MAX]; /* k1 k2 p1 p2 k3 k4 k5 k6; unused entries 0 */
    size_t distortion_count;  /* 0 (none), 4, 5 or 8, as read and written */
    kt_xform world_from_camera; /* q unit length (within 1e-6; the maths uses q exactly) */
    double rms;               /* reprojection RMS of the calibration in pixels; 0 if unknown */
    int64_t frame_offset;     /* this camera's frame k shows capture frame k + frame_offset */
} kt_camera;

/* A camera of the given size and intrinsics, no distortion, at the world origin with the
 * identity rotation (looking along world +Z with image "down" along world +Y). */
kt_camera kt_camera_make(int width, int height, double fx, double fy, double cx, double cy);

/* World-from-camera pose of a camera at `eye` looking at `target`, with `up` (world) pointing
 * up in the image. A degenerate view (eye == target, up parallel to the view) gives a pose
 * at `eye` with an arbitrary but valid rotation about the view direction. */
kt_xform kt_camera_pose_look_at(kt_vec3 eye, kt_vec3 target, kt_vec3 up);

/* KT_OK, or KT_ERR_INVALID_ARG naming the first bad field: size not positive, fx or fy not
 * finite and positive, cx, cy, a distortion coefficient, position, rms not finite, a
 * distortion count other than 0, 4, 5, 8, non-zero coefficients beyond the count, rms
 * negative, rotation not unit length within 1e-6. */
kt_status kt_camera_validate(const kt_camera *cam);

/* World point -> camera frame. */
kt_vec3 kt_camera_to_camera(const kt_camera *cam, kt_vec3 p_world);

/* Camera-frame point -> world. */
kt_vec3 kt_camera_to_world(const kt_camera *cam, kt_vec3 p_cam);

/* OpenCV's distortion on normalised image coordinates: xy = (x', y') -> out = (x'', y'').
 * jac (optional, row-major 2x2) receives d(x'', y'')/d(x', y'). Returns false, outputs
 * untouched, when the input is not finite or the rational denominator
 * 1 + k4 r^2 + k5 r^4 + k6 r^6 is not positive (the model's pole). */
bool kt_camera_distort(const kt_camera *cam, const double xy[2], double out[2], double jac[4]);

/* Camera-frame point -> pixel. jac (optional, row-major 2x3) receives d(u, v)/d(X, Y, Z),
 * analytic; d/d(world point) is jac times the transpose of the world_from_camera rotation.
 * Returns false, outputs untouched, for a point not in front of the camera (Z <= 0 or not
 * finite) or when kt_camera_distort fails. */
bool kt_camera_project_camera(const kt_camera *cam, kt_vec3 p_cam, double px[2], double jac[6]);

/* World point -> pixel: kt_camera_to_camera, then kt_camera_project_camera (jac as there,
 * with respect to the camera-frame point). */
bool kt_camera_project(const kt_camera *cam, kt_vec3 p_world, double px[2], double jac[6]);

/* Inverse of kt_camera_distort: distorted normalised (x'', y'') -> undistorted (x', y') by
 * Newton's method from x' = x'' with step halving when a step does not reduce the
 * residual (OpenCV's undistortPoints uses a fixed-point iteration instead; Newton
 * converges quadratically: 1 to 4 steps for every pixel of OpenCV's 640x480 sample calibration).
 * Returns true, with |distort(out) - xy| <= KT_CAMERA_UNDISTORT_TOLERANCE, on
 * convergence; false, out untouched, otherwise (non-finite input, a singular step, no
 * descent, the iteration cap). Measured: pixel -> ray -> pixel within 5.4e-10 px over the
 * whole image for OpenCV's sample calibration (tests/capture/test_camera.c). A point whose
 * distortion has no preimage (beyond the radius where a strongly barrel-distorting radial
 * map turns back) fails; where the map folds over, Newton from x' = x'' usually finds the
 * branch nearest the start, the in-image one for a lens calibrated on that image. */
bool kt_camera_undistort_normalized(const kt_camera *cam, const double xy[2], double out[2]);

/* Pixel -> ray in the camera frame through it, scaled to Z = 1: (x', y', 1). Returns
 * false, ray untouched, when the undistortion does not converge. */
bool kt_camera_unproject(const kt_camera *cam, const double px[2], kt_vec3 *ray);

/* Pixel -> world ray: origin the camera centre, unit direction. False as unproject. */
bool kt_camera_unproject_world(const kt_camera *cam, const double px[2], kt_vec3 *origin, kt_vec3 *dir);

/* Undistorts `count` pixels (in[2 * count], out[2 * count]; out may equal in) to the pixels
 * an ideal camera with the same fx, fy, cx, cy would see: fx x' + cx, fy y' + cy (OpenCV's
 * undistortPoints with P = the camera matrix). A pixel whose undistortion fails gets NaN
 * in both coordinates. Returns the number of such pixels. */
size_t kt_camera_undistort_pixels(const kt_camera *cam, const double *in, double *out, size_t count);

/* camera.json:
 *
 *     {
 *       "image_size": [640, 480],
 *       "intrinsics": {"fx": 532.8, "fy": 532.9, "cx": 342.5, "cy": 233.9},
 *       "distortion": [-0.28, 0.029, 0.0012, -0.00014, 0.15],
 *       "pose": {"position": [0, 1.5, 3], "rotation": [0, 0, 0, 1]},
 *       "rms": 0.196,
 *       "frame_offset": 0
 *     }
 *
 * image_size: two integers >= 1 (pixels). intrinsics: all four keys, fx and fy > 0.
 * distortion (optional, default none): 0, 4, 5 or 8 numbers k1 k2 p1 p2 [k3 [k4 k5 k6]].
 * pose: world from camera, position in metres, rotation a unit quaternion x y z w
 * (|q| within 1e-6 of 1). rms (optional, default 0): pixels, >= 0. frame_offset (optional,
 * default 0): an integer. Unknown keys anywhere are errors. Errors are KT_ERR_IO (file) or
 * KT_ERR_PARSE with "camera.json:line:column: ..." in kt_status_detail(); *out is
 * untouched on failure. */
kt_status kt_camera_read(const char *path, kt_camera *out);

/* kt_camera_read dispatches by extension (case-insensitive): .yml, .yaml and .xml go to
 * kt_camera_read_opencv, everything else is camera.json. */

/* An OpenCV FileStorage calibration (YAML or XML, by the extension: .xml is XML, anything
 * else YAML; the "%YAML:1.0" directive is optional) or a ROS camera_info YAML, read
 * through cv::FileStorage (capture/camera_cv.cc). Keys, the first one found of each:
 *   image size: image_width + image_height (OpenCV's calibration sample, ROS; also
 *               imageWidth/imageHeight, width/height), else image_size / imageSize [w, h];
 *   camera matrix: camera_matrix, cameraMatrix, K, intrinsics, M: 3x3, no skew;
 *   distortion: distortion_coefficients, distCoeffs, D, dist_coeffs, distortion: 0, 4, 5
 *               or 8 coefficients (trailing zeros of a 12- or 14-vector dropped);
 *   optional: avg_reprojection_error (-> rms), distortion_model (ROS: plumb_bob or
 *             rational_polynomial; others such as equidistant are refused).
 * Matrices may be !!opencv-matrix / <opencv-matrix> nodes, ROS {rows, cols, data} maps or
 * plain lists. The pose is the identity, frame_offset 0. Errors: KT_ERR_IO (the file),
 * KT_ERR_PARSE "path: ..." naming the missing or bad key (and the alternatives tried) or
 * OpenCV's syntax error; *out untouched on failure. */
kt_status kt_camera_read_opencv(const char *path, kt_camera *out);

/* As kt_camera_read from NUL-terminated text; display_name (NULL: "<string>") stands for
 * the file name in messages. */
kt_status kt_camera_read_string(const char *text, const char *display_name, kt_camera *out);

/* Writes the camera (validated first: KT_ERR_INVALID_ARG, nothing written) atomically, with
 * every number printed to round-trip exactly. KT_ERR_IO when the file cannot be written. */
kt_status kt_camera_write(const kt_camera *cam, const char *path);

#ifdef __cplusplus
}
#endif

#endif
