/* capture/extrinsics.h: the world poses of several cameras from views of one planar board.
 *
 * Each camera is calibrated on its own first (calibrate.h); here its intrinsics are given
 * and only where it stands is found, from frames in which it and other cameras see the
 * same board (a chessboard, an AprilGrid: any set of board-frame points with ids, so a
 * view may show part of the board). The steps:
 *
 *   1. Timing. An observation of camera c at its frame k happened at the capture time
 *        t = (k + cameras[c].frame_offset) / rate[c] + time_offset[c]
 *      (rate in frames per second, 1 when none is given, so times are then in frames).
 *      Observations whose times agree within the tolerance are one board pose.
 *      Optionally each camera's integer frame_offset is searched (see
 *      kt_extrinsics_options.estimate_offsets).
 *   2. Board pose per camera view: planar PnP written here in C (board_pnp.c): the
 *      homography from board (X, Y) to undistorted normalised image points (linear
 *      least squares with h33 = 1), its decomposition into [r1 r2 t] (Zhang 2000,
 *      "A flexible new technique for camera calibration", section 3.1), then
 *      Gauss-Newton on the full distortion model with Huber weights (IRLS), so a few
 *      outlier corners do not bias it.
 *   3. Relative poses: for every camera pair, every shared time gives one sample of
 *      a_from_b = a_from_board (b_from_board)^-1; the robust average is the rotation
 *      medoid (the sample with the least summed angle to the others), the chordal mean
 *      of the samples within 2 degrees of it, and the component-wise median of the
 *      translations of those samples.
 *   4. A maximum spanning tree over the camera graph (edge weight = shared times, Prim
 *      from camera 0) chains every camera to camera 0; a camera not reachable is
 *      KT_ERR_DEGENERATE naming it. Each time's board pose starts from the view with the
 *      most points.
 *   5. Bundle adjustment (bundle_ceres.cc, Ceres): every camera pose but camera 0's and
 *      every board pose (quaternions on Ceres' EigenQuaternionManifold) minimise the
 *      pixel reprojection error through the full distortion model under a Huber loss;
 *      intrinsics fixed unless refine_intrinsics.
 *
 * The world is camera 0's frame (camera 0 at the origin, identity rotation), or with
 * world_from_board set, the board's frame at the capture time world_board_time
 * (after the bundle adjustment, every pose is re-expressed in it).
 *
 * Not per-frame code: it allocates.
 */
#ifndef KT_CAPTURE_EXTRINSICS_H
#define KT_CAPTURE_EXTRINSICS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "capture/camera.h"
#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One board point seen by one camera in one of its frames. */
typedef struct kt_board_observation {
    size_t camera; /* index into the cameras */
    int64_t frame; /* the camera's own frame index */
    size_t point;  /* index into the board points */
    double px[2];  /* the pixel where it was seen (distorted, as in the image) */
} kt_board_observation;

typedef struct kt_extrinsics_input {
    const kt_camera *cameras; /* [camera_count]: intrinsics, distortion, frame_offset used;
                                 the pose is ignored */
    size_t camera_count;      /* >= 2 */
    const double *rates;      /* [camera_count] frames per second (> 0), NULL: all 1 */
    const double *time_offsets; /* [camera_count] seconds (time units) added, NULL: all 0 */
    const kt_vec3 *board_points; /* [board_point_count] in the board frame (metres) */
    size_t board_point_count;
    const kt_board_observation *observations; /* any order; a (camera, frame, point)
                                                  triple at most once */
    size_t observation_count;
} kt_extrinsics_input;

/* A zeroed struct means the defaults given here. */
typedef struct kt_extrinsics_options {
    double loss_scale;      /* Huber scale in px; 0: 1 */
    double outlier_px;      /* a residual above this is counted as an outlier in the
                               report; 0: 5 * loss_scale */
    int refine_intrinsics;  /* nonzero: fx, fy, cx, cy and the camera's distortion_count
                               coefficients are refined too (camera 0's as well) */
    int max_iterations;     /* Ceres iterations; 0: 100 */
    int threads;            /* 0: 1 */
    double time_tolerance;  /* observations within this are the same instant; 0: a
                               quarter of the shortest frame period */
    size_t min_view_points; /* a view with fewer points is not used; 0: 6 */
    size_t min_shared;      /* a camera pair needs this many shared times to be an edge
                               of the camera graph; 0: 3 */
    int estimate_offsets;   /* nonzero: search every camera's frame_offset, see below */
    int max_offset_search;  /* the search tries frame_offset + s, |s| <= this; 0: 10 */
    int world_from_board;   /* nonzero: the world is the board at world_board_time */
    double world_board_time;
} kt_extrinsics_options;

/* The offset search (estimate_offsets): cameras are fixed one at a time, camera 0
 * first with its frame_offset as given. For each camera not yet fixed and each shift s,
 * the views it shares with fixed cameras (at least min_shared) give relative-pose
 * samples; their robust average (step 3) predicts the camera's board pose from each
 * fixed camera's view, and the score is the median over shared views of the RMS
 * reprojection error of that prediction against the camera's own observations (an
 * initial residual, no bundle adjustment). The (camera, shift) with the lowest score
 * is fixed next; so cameras that share views only through others chain. A wrong
 * offset puts a moved board in one of the two views: its score is the board's motion
 * in pixels, while the right one's is at the noise level. */

typedef struct kt_extrinsics_camera_report {
    size_t observations;  /* observations used (in views with enough points) */
    size_t views;         /* frames of this camera used */
    double rms_before;    /* px, all its observations, at the initial estimate */
    double rms_after;     /* px, all its observations, after the bundle adjustment */
    double inlier_rms_after; /* px, the observations with residual <= outlier_px */
    size_t outliers;      /* observations with residual > outlier_px after */
    int parent;           /* spanning-tree parent, -1 for camera 0 */
    size_t shared_with_parent; /* times shared with the parent */
    int64_t offset_shift; /* the shift the offset search applied (0 without it) */
    double offset_score;  /* its score in px (0 without the search) */
} kt_extrinsics_camera_report;

#define KT_EXTRINSICS_MESSAGE_MAX 256

typedef struct kt_extrinsics_result {
    kt_camera *cameras; /* owned [camera_count]: the input cameras with world_from_camera,
                           frame_offset (searched or as given), rms = rms_after and,
                           with refine_intrinsics, the refined intrinsics */
    kt_extrinsics_camera_report *report; /* owned [camera_count] */
    size_t camera_count;
    double *board_times;   /* owned [board_pose_count], ascending: the capture times */
    kt_xform *board_poses; /* owned [board_pose_count]: world_from_board at each time */
    size_t board_pose_count;
    double rms_before, rms_after; /* px over every used observation */
    int iterations;        /* Ceres minimizer iterations */
    double solve_time;     /* seconds in ceres::Solve */
    double total_time;     /* seconds in kt_extrinsics_solve */
    int converged;         /* 1 when Ceres met a tolerance */
    char message[KT_EXTRINSICS_MESSAGE_MAX]; /* Ceres' termination message */
} kt_extrinsics_result;

/* Solves for the camera poses (options NULL: defaults). Errors, *out untouched:
 * KT_ERR_INVALID_ARG for NULL pointers, fewer than 2 cameras, an invalid camera
 * (kt_camera_validate), a rate not finite and > 0, an offset not finite, a board point
 * or pixel not finite, an observation naming a camera or point out of range or repeated
 * (its index is named), a bad option; KT_ERR_DEGENERATE when a camera has no usable view
 * or is not connected to camera 0 through shared views (every such camera is named), or
 * world_board_time matches no board pose; KT_ERR_OUT_OF_MEMORY; KT_ERR_DEPENDENCY for a
 * Ceres failure or exception. Free the result with kt_extrinsics_result_free. */
kt_status kt_extrinsics_solve(const kt_extrinsics_input *input, const kt_extrinsics_options *options,
                              kt_extrinsics_result *out);

/* Frees the owned arrays and zeroes the result; NULL is fine. */
void kt_extrinsics_result_free(kt_extrinsics_result *result);

/* Planar PnP of one view (step 2; board_pnp.c): camera_from_board from n >= 4 board points
 * with Z = 0 (pts) and their pixels (px[2 n]). Huber scale in px. Returns false, *out
 * untouched, when the points are degenerate (collinear, undistortion failing) or the
 * refinement does not give a pose in front of the camera. */
bool kt_board_pnp(const kt_camera *cam, const kt_vec3 *pts, const double *px, size_t n, double huber_px,
                  kt_xform *out);

/* --- internals shared by extrinsics.c and bundle_ceres.cc -------------------------- */

typedef struct kt__bundle_obs {
    size_t camera, time, point; /* time: index into the board poses */
    double px[2];
} kt__bundle_obs;

typedef struct kt__bundle_problem {
    kt_camera *cameras;        /* [camera_count], intrinsics refined in place when asked */
    size_t camera_count;
    kt_xform *camera_from_world; /* [camera_count], [0] held fixed */
    kt_xform *world_from_board;  /* [time_count] */
    size_t time_count;
    const kt_vec3 *board_points;
    const kt__bundle_obs *obs;
    size_t obs_count;
    double loss_scale;
    int refine_intrinsics, max_iterations, threads;
} kt__bundle_problem;

typedef struct kt__bundle_summary {
    int iterations, converged, usable;
    double solve_time;
    char message[KT_EXTRINSICS_MESSAGE_MAX];
} kt__bundle_summary;

/* Ceres bundle adjustment over the problem's poses (in place when the solution is usable). */
kt_status kt__bundle_adjust(kt__bundle_problem *p, kt__bundle_summary *summary);

#ifdef __cplusplus
}
#endif

#endif
