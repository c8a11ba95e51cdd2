/* capture/aprilgrid.h: finding a Kalibr AprilGrid (capture/tag_sheet.h) in an image.
 *
 * The AprilTag 3 detector finds the board's tags; each corner of a tag whose id lies in the
 * board's range becomes one correspondence: the board-frame point (kt_aprilgrid_corner) and
 * its pixel, in the kt_camera convention (pixel centres on integers; the detector's +0.5 is
 * removed), after re-fitting each tag's corners from the middle of its edges
 * (kt__aprilgrid_refine_quad: the corner squares bias AprilTag's own quad corners; a tag
 * whose edges cannot be re-fitted is dropped). Tags of other ids are ignored, so a board partly hidden or seen next to other
 * tags still gives its visible corners. Optionally the corners are refined with
 * cv::cornerSubPix: the board's corner squares make each tag corner an X corner, the
 * pattern cornerSubPix's gradient condition is made for.
 */
#ifndef KT_CAPTURE_APRILGRID_H
#define KT_CAPTURE_APRILGRID_H

#include <stddef.h>

#include "capture/detect.h"
#include "capture/image.h"
#include "capture/tag_sheet.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Gaussian blur (px) before quad detection in kt_aprilgrid_detector_create: on crisp images
 * the corner squares touching the tags join a tag's black border to them and its quad is
 * lost (tests/capture/test_tag_sheet.c measures 4 of 30 tags lost without it, 0 with it). */
#define KT_APRILGRID_QUAD_SIGMA 0.8

typedef struct kt_aprilgrid_detect_options {
    int subpix_half_window;  /* 0: no refinement; else cornerSubPix winSize half-side, px,
                                capped at a quarter of the tag's corner-square side */
    int subpix_max_iterations; /* 0: 30 */
    double subpix_epsilon;   /* px; 0: 0.01 */
    size_t min_tags;         /* fewer tags found: the view gives no points; 0: 1 */
} kt_aprilgrid_detect_options;

/* A tag36h11 detector with KT_APRILGRID_QUAD_SIGMA, other options AprilTag's defaults
 * (nthreads as given, 0: 1). Caller owns *out. */
kt_status kt_aprilgrid_detector_create(int nthreads, kt_tag_detector **out);

/* Detects `board` in `img`. object (3 * capacity doubles) and image (2 * capacity) receive
 * *count correspondences, four per found tag in tag order, corners in detector order;
 * capacity must be >= 4 * cols * rows. tags_out (optional) receives the number of board
 * tags found. Errors: KT_ERR_INVALID_ARG (NULL, a bad board, capacity too small, a
 * detector of another family), the detector's and cornerSubPix's errors. */
kt_status kt_aprilgrid_detect(kt_tag_detector *det, const kt_aprilgrid *board, const kt_image *img,
                              const kt_aprilgrid_detect_options *options, double *object,
                              double *image, size_t capacity, size_t *count, size_t *tags_out);

/* What kt_aprilgrid_detect_stats saw besides the correspondences. */
typedef struct kt_aprilgrid_detect_stats {
    size_t tags;      /* board tags used (0 when fewer than min_tags were found) */
    size_t foreign;   /* tag36h11 detections whose id is outside the board: ignored */
    size_t repeated;  /* second and later detections of one board id: ignored */
    size_t unrefined; /* board tags whose edges could not be re-fitted: dropped */
} kt_aprilgrid_detect_stats;

/* As kt_aprilgrid_detect, with the counts of ignored detections (stats optional). */
kt_status kt_aprilgrid_detect_counted(kt_tag_detector *det, const kt_aprilgrid *board, const kt_image *img,
                                    const kt_aprilgrid_detect_options *options, double *object,
                                    double *image, size_t capacity, size_t *count,
                                    kt_aprilgrid_detect_stats *stats);

/* Internal (capture/aprilgrid_refine.c): re-fits a tag quad's corners (kt_camera pixel
 * convention, detector order) from the middle 60 % of its edges, dark inside, light
 * outside. Returns 1 with c updated, 0 (c untouched) when an edge has too few clear steps
 * or a corner would move by more than 0.3 of the edge. No allocation. */
int kt__aprilgrid_refine_quad(const kt_image *img, double c[4][2]);

#ifdef __cplusplus
}
#endif

#endif
