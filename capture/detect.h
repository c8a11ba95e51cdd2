/* capture/detect.h: AprilTag fiducial detection in grayscale images.
 *
 * A thin layer over the AprilTag 3 library (E. Olson, "AprilTag: A robust and flexible visual
 * fiducial system", ICRA 2011; J. Wang and E. Olson, "AprilTag 2: Efficient and robust
 * fiducial detection", IROS 2016), so the rest of kinetag never includes its headers and
 * never meets its failure modes (exit() on a decode table that does not fit in memory, an
 * input image blurred in place, "no tags" for a detector without families).
 *
 * Corner order and pixel convention (AprilTag's own, unchanged so results compare directly
 * with the library's and its test data):
 *   - corners[i] is the image of the tag-frame point (-1, +1), (+1, +1), (+1, -1), (-1, -1)
 *     for i = 0..3, tag frame x right, y down across the printed tag (the frame of AprilTag's
 *     apriltag_pose.c). For a tag seen upright: bottom-left, bottom-right, top-right,
 *     top-left. The corners wrap counter-clockwise as seen in the image (the shoelace sum in
 *     pixel coordinates, y down, is negative).
 *   - For the classic families (tag36h11, tag25h9, tag16h5, ...) the corners are the outer
 *     corners of the black border square.
 *   - Pixel coordinates: x along columns, y down the rows, in AprilTag's convention where the
 *     centre of pixel (i, j) is at (i + 0.5, j + 0.5). Subtract 0.5 from both to get the
 *     kt_camera convention (capture/camera.h: pixel centres on integers).
 *
 * Threads: a detector is used by one thread at a time; separate detectors are independent.
 */
#ifndef KT_CAPTURE_DETECT_H
#define KT_CAPTURE_DETECT_H

#include <stddef.h>
#include <stdint.h>

#include "capture/image.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bits corrected: KT_TAG_MAX_HAMMING_NONE asks for exact codes only (0 is the default). */
#define KT_TAG_MAX_HAMMING_NONE (-1)
#define KT_TAG_MAX_HAMMING_DEFAULT 2
#define KT_TAG_MAX_HAMMING_LIMIT 3

/* decode_sharpening: KT_TAG_SHARPENING_NONE turns it off (0.0 is the default). */
#define KT_TAG_SHARPENING_NONE (-1.0)
#define KT_TAG_SHARPENING_DEFAULT 0.25

#define KT_TAG_QUAD_DECIMATE_DEFAULT 2.0
#define KT_TAG_QUAD_DECIMATE_MAX 64.0
#define KT_TAG_THREADS_MAX 256

/* The quick-decode table AprilTag builds per family grows with ncodes * nbits^max_hamming;
 * creation fails with KT_ERR_INVALID_ARG above this size rather than let the library exit()
 * on a failed allocation (tagStandard52h13 needs max_hamming <= 1 under it). */
#define KT_TAG_DECODE_TABLE_MAX_BYTES ((size_t)1 << 30)

/* Tri-state for a boolean whose library default is on: zero keeps the default. */
typedef enum kt_tag_switch {
    KT_TAG_SWITCH_DEFAULT = 0,
    KT_TAG_SWITCH_ON,
    KT_TAG_SWITCH_OFF
} kt_tag_switch;

/* Zero-initialised = AprilTag's defaults for tag36h11. */
typedef struct kt_tag_detector_options {
    /* Borrowed during create. NULL or "" = "tag36h11"; also "tag25h9", "tag16h5",
     * "tag36h10", "tagStandard41h12", "tagStandard52h13", "tagCircle21h7",
     * "tagCircle49h12", "tagCustom48h12" (see kt_tag_family_name). */
    const char *family;
    /* Quads are found on an image decimated by this factor (faster, coarser corners when
     * refine_edges is off); decoding is always at full resolution. 0 = 2.0; else in
     * [1, KT_TAG_QUAD_DECIMATE_MAX]. */
    double quad_decimate;
    /* Gaussian blur sigma (pixels) applied before quad detection; negative sharpens; 0 (the
     * default) neither. Finite, |sigma| <= 100. */
    double quad_sigma;
    /* Snap quad edges to strong nearby gradients; default on. The library skips it when
     * quad_decimate is 1. */
    kt_tag_switch refine_edges;
    /* Sharpening of the sampled bit grid; 0 = 0.25, KT_TAG_SHARPENING_NONE = off, else finite
     * and in (0, 100]. */
    double decode_sharpening;
    /* Worker threads; 0 = 1, else 1..KT_TAG_THREADS_MAX. */
    int nthreads;
    /* Bit errors corrected: 0 = KT_TAG_MAX_HAMMING_DEFAULT, KT_TAG_MAX_HAMMING_NONE, or
     * 1..KT_TAG_MAX_HAMMING_LIMIT, further limited by KT_TAG_DECODE_TABLE_MAX_BYTES. */
    int max_hamming;
    /* Non-zero: AprilTag writes its debug images (debug_*.pnm, *.ps) to the current
     * directory on every detect. Slow; off by default. */
    int debug;
} kt_tag_detector_options;

typedef struct kt_tag_detection {
    int id;                 /* code index within the family */
    int hamming;            /* bits corrected, 0..max_hamming */
    double decision_margin; /* mean distance of the bit samples from the threshold, gray levels */
    double center[2];       /* x, y: image of the tag centre (the homography's, not the mean) */
    double corners[4][2];   /* x, y per corner, in the order documented above */
} kt_tag_detection;

typedef struct kt_tag_detector kt_tag_detector;

/* Number of families known, and the i-th family name (NULL when i is out of range). */
size_t kt_tag_family_count(void);
const char *kt_tag_family_name(size_t i);

/* The printed pattern of one tag, as AprilTag draws it (apriltag_to_image): a square of
 * total_width x total_width cells, row 0 at the top of the upright tag, column 0 at its
 * left; cells[row * total_width + col] is 0 for black, 255 for white. The black square whose
 * edge is a markerset's tag size (capture/markerset.h) spans the middle width_at_border
 * cells, starting at cell border_start in both directions; the cells outside it are the
 * family's white quiet ring (tag36h11: 10 cells, border 8 starting at 1). With
 * reversed_border (tagStandard41h12 and others) the data bits reach outside that square. */
#define KT_TAG_PATTERN_MAX 16
typedef struct kt_tag_pattern {
    int id;
    int total_width;     /* cells per side, <= KT_TAG_PATTERN_MAX */
    int width_at_border; /* cells per side of the black square */
    int border_start;    /* first cell of the black square */
    int reversed_border; /* non-zero: data bits outside the black square's edge */
    uint8_t cells[KT_TAG_PATTERN_MAX * KT_TAG_PATTERN_MAX];
} kt_tag_pattern;

/* Number of codes (valid ids 0..count-1) of `family`; KT_ERR_NOT_FOUND for an unknown
 * family. */
kt_status kt_tag_family_code_count(const char *family, size_t *out);

/* The pattern of tag `id` of `family`. KT_ERR_NOT_FOUND for an unknown family,
 * KT_ERR_INVALID_ARG for an id out of range, KT_ERR_OUT_OF_MEMORY. This builds the family
 * (cheap: no decode table); callers drawing many tags should cache patterns. */
kt_status kt_tag_pattern_get(const char *family, int id, kt_tag_pattern *out);

/* Validates the options without building a detector: KT_OK, KT_ERR_NOT_FOUND for an unknown
 * family (the detail lists the known ones), KT_ERR_INVALID_ARG for a value out of range or a
 * decode table over KT_TAG_DECODE_TABLE_MAX_BYTES. NULL means all defaults. */
kt_status kt_tag_detector_options_validate(const kt_tag_detector_options *opts);

/* Builds a detector (this builds the family's decode table: milliseconds for tag36h11 at
 * max_hamming 2, more for larger families). opts NULL = defaults. Errors as
 * kt_tag_detector_options_validate, plus KT_ERR_OUT_OF_MEMORY. The caller owns *out
 * (kt_tag_detector_destroy); untouched on failure. */
kt_status kt_tag_detector_create(const kt_tag_detector_options *opts, kt_tag_detector **out);

/* Frees the detector and its last results; NULL is fine. */
void kt_tag_detector_destroy(kt_tag_detector *det);

/* The options in effect, with the defaults filled in (family never NULL). */
kt_tag_detector_options kt_tag_detector_get_options(const kt_tag_detector *det);

/* Detects the family's tags in `img` (borrowed, not modified). *out receives an array of
 * *count detections sorted by id, ties by corner coordinates (x0, y0, x1, ...), so equal
 * inputs give equal output order; *out is NULL when *count is 0. The array is owned by the
 * detector (the caller may read and modify it, not free it) and stays valid until the next detect on it or its destroy; it is reused, so
 * steady-state frames allocate nothing on kinetag's side (the library allocates its own
 * scratch). An image smaller than 4 pixels a side after decimation has no detections (the
 * library would read out of bounds). Errors: KT_ERR_INVALID_ARG (NULL argument, invalid image), KT_ERR_OUT_OF_MEMORY.
 * Outputs untouched on failure. */
kt_status kt_tag_detector_detect(kt_tag_detector *det, const kt_image *img,
                                 kt_tag_detection **out, size_t *count);

#ifdef __cplusplus
}
#endif

#endif
