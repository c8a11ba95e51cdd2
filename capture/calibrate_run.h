/* capture/calibrate_run.h: one calibration entry point for images or a video, the
 * `kinetag calibrate --board SPEC -o camera.json IMAGE... | VIDEO` command's back end.
 *
 * Board specs: "chessboard:COLSxROWS:SQUARE" (inner corners, square edge in metres) and
 * "aprilgrid:COLSxROWS:TAGSIZE:SPACING[:FIRST_ID][:FAMILY]" (Kalibr's tagCols x tagRows,
 * tagSize in metres, tagSpacing as a fraction, capture/tag_sheet.h; FAMILY, if given, must
 * be tag36h11, the family of Kalibr's AprilGrid: another known family is refused as
 * unsupported, an unknown one as unknown, both naming the known families).
 *
 * Inputs ending in .avi .mp4 .mkv .mov .m4v .webm are videos (capture/video.h), the rest
 * images. Every frame (every frame_step-th of a video) is searched for the board; frames
 * showing it are candidates. View selection when there are more candidates than
 * max_views, and always for a video:
 *   1. sharpness: variance of the 4-neighbour Laplacian over the board's bounding box
 *      (Pech-Pacheco et al., "Diatom autofocusing in brightfield microscopy", ICPR 2000);
 *      candidates below half the median are dropped as blurred;
 *   2. near-duplicates (the board origin's image, from the affine fit board -> image,
 *      within 2 % of the image size, pixels per metre within 5 %, tilt within 3 degrees
 *      of an already chosen view) are dropped;
 *   3. greedy choice (as in coverage-driven capture tools): each step takes the view
 *      adding the most uncovered cells of an 8 x 6 image grid, then a new tilt bin (tilt
 *      of the board from the singular values of the affine map board -> image, which for
 *      a weak-perspective view are f and f cos(tilt)), then the sharpest, up to
 *      max_views.
 * Then kt_calibrate_points with outlier-view rejection (calibrate.h).
 */
#ifndef KT_CAPTURE_CALIBRATE_RUN_H
#define KT_CAPTURE_CALIBRATE_RUN_H

#include <stdbool.h>
#include <stddef.h>

#include "capture/calibrate.h"
#include "capture/camera.h"
#include "capture/tag_sheet.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum kt_calib_board_kind { KT_BOARD_CHESSBOARD = 1, KT_BOARD_APRILGRID } kt_calib_board_kind;

typedef struct kt_calib_board {
    kt_calib_board_kind kind;
    kt_chessboard chessboard;
    kt_aprilgrid aprilgrid;
} kt_calib_board;

/* Parses a board spec (above). KT_ERR_PARSE naming the spec, the field and what was
 * expected (an unknown tag family lists the known ones), KT_ERR_UNSUPPORTED for a known
 * family other than tag36h11; *out untouched on failure. */
kt_status kt_calib_board_parse(const char *spec, kt_calib_board *out);

typedef struct kt_calibrate_run_options {
    const char *board;        /* spec, required */
    unsigned flags;           /* KT_CALIB_* (KT_CALIB_RATIONAL_MODEL: 8 coefficients) */
    double outlier_factor;    /* as kt_calib_points_options */
    size_t max_views;         /* 0: 40 */
    size_t frame_step;        /* videos: examine every n-th frame; 0: 1 */
    int subpix_half_window;   /* AprilGrid cornerSubPix; 0: off (AprilTag corners as is) */
    struct kt_progress *progress; /* borrowed, optional (core/progress.h): one step per
                                     examined image or video frame */
} kt_calibrate_run_options;

typedef enum kt_calib_frame_fate {
    KT_FRAME_NO_BOARD = 0,  /* board not found (or too few tags) */
    KT_FRAME_BLURRED,       /* sharpness below half the median */
    KT_FRAME_DUPLICATE,     /* near-duplicate of `duplicate_of` */
    KT_FRAME_NOT_CHOSEN,    /* the cap was reached before it added enough */
    KT_FRAME_SELECTED,      /* used in the calibration */
    KT_FRAME_REJECTED       /* selected, then dropped as an outlier view */
} kt_calib_frame_fate;

typedef struct kt_calib_frame {
    size_t input;          /* index into inputs */
    size_t frame;          /* frame index in a video, 0 for an image */
    size_t points;         /* correspondences found */
    size_t foreign_tags;   /* AprilGrid: detected tags whose id is not on the board, ignored */
    double sharpness;      /* variance of the Laplacian over the board, gray levels^2 */
    double tilt;           /* radians, board tilt estimate */
    size_t new_cells;      /* grid cells it added when chosen */
    size_t duplicate_of;   /* index into frames, for KT_FRAME_DUPLICATE */
    double rms;            /* px, for SELECTED and REJECTED */
    kt_calib_frame_fate fate;
} kt_calib_frame;

typedef struct kt_calibrate_report {
    kt_calib_frame *frames; /* owned, every examined frame in input order */
    size_t frame_count, candidates, selected, rejected;
    size_t foreign_tags;    /* sum over the frames */
    double coverage;        /* of the used views, 8 x 6 grid */
    int rounds;
} kt_calibrate_report;

/* Errors: KT_ERR_INVALID_ARG (NULL, no inputs, bad options), KT_ERR_PARSE (board spec),
 * reading errors of the inputs (named), KT_ERR_INVALID_ARG for inputs of different sizes,
 * KT_ERR_DEGENERATE (fewer than KT_CALIB_MIN_VIEWS views), kt_calibrate_points' errors.
 * On success *camera is the calibration and the caller owns report->frames
 * (kt_calibrate_report_free); both untouched on failure. */
kt_status kt_calibrate_run(const kt_calibrate_run_options *options, const char *const *inputs,
                           size_t count, kt_camera *camera, kt_calibrate_report *report);

void kt_calibrate_report_free(kt_calibrate_report *report);

/* Human-readable name of a fate ("selected", "blurred", ...). */
const char *kt_calib_frame_fate_name(kt_calib_frame_fate fate);

#ifdef __cplusplus
}
#endif

#endif
