/* capture/calibrate.h: intrinsic camera calibration from images of a chessboard.
 *
 * Zhang's method as OpenCV implements it (calib3d, "Camera Calibration and 3D
 * Reconstruction"): inner corners found with cv::findChessboardCorners (default flags,
 * adaptive threshold + image normalisation) and refined with cv::cornerSubPix, then
 * cv::calibrateCamera over every view where the whole board was found. The board lies in
 * its own Z = 0 plane with corner (i, j) (column i, row j) at (i s, j s, 0), s the square size.
 *
 * The OpenCV calls live in capture/calibrate_cv.cc; argument checks, defaults and the
 * result's lifetime in capture/calibrate.c. Not per-frame code: it allocates.
 */
#ifndef KT_CAPTURE_CALIBRATE_H
#define KT_CAPTURE_CALIBRATE_H

#include <stdbool.h>
#include <stddef.h>

#include "capture/camera.h"
#include "capture/image.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_chessboard {
    int cols, rows;     /* inner corners along a row and along a column, each >= 2 */
    double square_size; /* edge of one square in metres, finite and > 0 */
} kt_chessboard;

/* kt_calib_options.flags: which parameters calibrateCamera holds fixed or which model it
 * fits; 0 is OpenCV's default, all of fx, fy, cx, cy and 5 coefficients k1 k2 p1 p2 k3. */
#define KT_CALIB_FIX_ASPECT_RATIO     (1u << 0) /* fx / fy fixed at 1 (no initial guess given) */
#define KT_CALIB_FIX_PRINCIPAL_POINT  (1u << 1) /* cx, cy fixed at the image centre */
#define KT_CALIB_ZERO_TANGENT_DIST    (1u << 2) /* p1 = p2 = 0 */
#define KT_CALIB_FIX_K3               (1u << 3) /* k3 = 0 */
#define KT_CALIB_RATIONAL_MODEL       (1u << 4) /* 8 coefficients k1 k2 p1 p2 k3 k4 k5 k6 */
#define KT_CALIB_FLAGS_ALL            ((1u << 5) - 1u)

/* A zeroed struct means OpenCV's own settings of its calibration test: cornerSubPix with
 * winSize (5, 5) (an 11x11 search window), zeroZone (-1, -1) (none), stopping after 30
 * iterations or a corner move below 0.1 px; calibrateCamera flags 0. */
typedef struct kt_calib_options {
    int subpix_half_window;    /* cornerSubPix winSize half-side in px; 0: 5 */
    int subpix_max_iterations; /* 0: 30 */
    double subpix_epsilon;     /* px; 0: 0.1 */
    unsigned flags;            /* KT_CALIB_* bits; 0: default 5-coefficient model */
} kt_calib_options;

typedef struct kt_calib_view {
    bool found; /* the whole board was found in this image, so the view was used */
    double rms; /* reprojection RMS of this view's corners in px (cv::projectPoints with the
                   calibrated camera and this view's board pose); 0 when not found */
} kt_calib_view;

typedef struct kt_calib_result {
    kt_camera camera;     /* image size, intrinsics, distortion (5 or 8 coefficients),
                             rms = calibrateCamera's overall RMS in px; identity pose */
    kt_calib_view *views; /* owned, one per input path, in input order */
    size_t view_count;    /* == the number of paths */
    size_t views_used;    /* views with found == true */
} kt_calib_result;

/* Calibrates from `count` images read with kt_image_read_gray; options NULL means a zeroed
 * struct. An image where the board is not found is logged as a warning (index and path),
 * marked found = false and skipped.
 * Errors: KT_ERR_INVALID_ARG (NULL pointers, a bad board, negative or unknown options),
 * KT_ERR_IO / KT_ERR_PARSE from reading an image (the detail names it), KT_ERR_INVALID_ARG
 * for images of different sizes (naming the first one that differs), KT_ERR_DEGENERATE
 * when fewer than 3 views show the board, KT_ERR_OUT_OF_MEMORY, KT_ERR_DEPENDENCY for an
 * OpenCV exception or a non-finite result. On success the caller owns out->views
 * (kt_calib_result_free); *out is untouched on failure. */
kt_status kt_calibrate_chessboard_images(const char *const *paths, size_t count,
                                         const kt_chessboard *board,
                                         const kt_calib_options *options,
                                         kt_calib_result *out);

/* Frees out->views and zeroes the result; NULL is fine. */
void kt_calib_result_free(kt_calib_result *result);

/* The fewest views kt_calibrate_chessboard_images accepts. */
#define KT_CALIB_MIN_VIEWS 3

/* --- calibration from correspondences (any planar board: chessboard, AprilGrid) ------- */

/* One view: `count` board points (object[3 * i ..], board frame, metres, z = 0) seen at
 * pixels (image[2 * i ..], kt_camera convention: pixel centres on integers). Borrowed. */
typedef struct kt_calib_points {
    const double *object;
    const double *image;
    size_t count; /* >= 4 */
} kt_calib_points;

/* Zeroed = 5 coefficients, outlier factor 3, 8 x 6 coverage grid, warning below 50 %. */
typedef struct kt_calib_points_options {
    unsigned flags;          /* KT_CALIB_* bits (KT_CALIB_RATIONAL_MODEL: 8 coefficients) */
    double outlier_factor;   /* reject views with RMS > factor x median (and > 0.3 px); 0: 3;
                                < 0: never reject */
    int grid_cols, grid_rows;/* coverage grid over the image; 0: 8 x 6 */
    double coverage_warn;    /* warn when the covered fraction is below this; 0: 0.5 */
} kt_calib_points_options;

typedef struct kt_calib_points_result {
    kt_camera camera;        /* rms = calibrateCamera's RMS over the kept views */
    double *view_rms;        /* owned, per view: RMS with the final camera for kept views,
                                the RMS that got a view rejected otherwise */
    bool *rejected;          /* owned, per view */
    size_t view_count, rejected_count;
    int rounds;              /* calibrations run (1 + rounds that rejected something) */
    double coverage;         /* fraction of grid cells holding a point of a kept view */
} kt_calib_points_result;

/* Zhang's calibration (cv::calibrateCamera) from `count` views with outlier rejection: after
 * each fit the views with RMS > outlier_factor x median RMS are dropped and the fit is
 * redone, until none is dropped or fewer than KT_CALIB_MIN_VIEWS would remain (each dropped
 * view is logged as a warning). Errors: KT_ERR_INVALID_ARG (NULL, fewer than 4 points in a
 * view, non-finite numbers, a bad size or option), KT_ERR_DEGENERATE (fewer than
 * KT_CALIB_MIN_VIEWS views), KT_ERR_DEPENDENCY (OpenCV), KT_ERR_OUT_OF_MEMORY. The caller
 * owns the result (kt_calib_points_result_free); untouched on failure. */
kt_status kt_calibrate_points(const kt_calib_points *views, size_t count, int width, int height,
                              const kt_calib_points_options *options, kt_calib_points_result *out);

void kt_calib_points_result_free(kt_calib_points_result *result);

/* --- internals shared by calibrate.c and calibrate_cv.cc ---------------------------- */

/* Options with zeros replaced by the defaults above. */
typedef struct kt__calib_settings {
    int subpix_half_window;
    int subpix_max_iterations;
    double subpix_epsilon;
    unsigned flags;
} kt__calib_settings;

/* The OpenCV part, called by kt_calibrate_chessboard_images with checked arguments. */
kt_status kt__calibrate_chessboard_cv(const char *const *paths, size_t count,
                                      const kt_chessboard *board,
                                      const kt__calib_settings *settings,
                                      kt_calib_result *out);

/* One cv::calibrateCamera over `count` checked views (views[i] used when use[i]); writes the
 * camera (rms set) and, for used views, their RMS. */
kt_status kt__calibrate_points_cv(const kt_calib_points *views, const bool *use, size_t count,
                                  int width, int height, unsigned flags, kt_camera *camera,
                                  double *view_rms);

/* findChessboardCorners + cornerSubPix on one image: *found = 1 and cols * rows corners in
 * uv (kt_camera convention, row by row) when the whole board is seen, else *found = 0. */
kt_status kt__chessboard_detect_cv(const kt_image *img, const kt_chessboard *board,
                                   const kt__calib_settings *settings, double *uv, int *found);

/* cv::cornerSubPix on `count` pixels (uv, kt_camera convention) of `img`, in place. */
kt_status kt__corner_subpix_cv(const kt_image *img, double *uv, size_t count,
                               int half_window, int max_iterations, double epsilon);

#ifdef __cplusplus
}
#endif

#endif
