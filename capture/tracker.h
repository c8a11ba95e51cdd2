/* capture/tracker.h: videos of calibrated cameras + a markerset -> 3D tag tracks.
 *
 * Pipeline per camera (docs/capture.md, "Tracking"):
 *   1. decode frames in order (capture/video.h) and place each on the capture's frame
 *      grid by its container timestamp (kt_track_clock below; a camera's frame slot k is
 *      capture frame k + camera.frame_offset);
 *   2. detect the markerset's tags (capture/detect.h), either on the full frame or in
 *      regions of interest around each tracked tag's predicted corners (constant velocity
 *      on the corners; by default one body region around all of them, see
 *      no_body_region), with a full-frame pass every full_frame_interval frames, and
 *      recall searches for the tags not tracked (their last place, tags on the same bone,
 *      a coarse full-frame pass; see the options);
 * Then per capture frame and tag (on the calling thread, in frame order):
 *   2b. recall across cameras: tags a camera missed are searched where another camera's
 *      detection of the same frame, or the tag's 3D track, puts them;
 *   3. single-view poses (capture/tag_pose.h: both IPPE solutions, refined, chosen by
 *      continuity with the tag's previous world orientation);
 *   4. tags seen by >= 2 cameras: the joint multi-view pose (kt_triangulate_tag); each
 *      single view's choice is then re-made against it (agreement between cameras) and the
 *      multi-view and single-view estimates are fused by quality (kt_pose_fuse);
 *   5. the track filters (capture/track_filter.h): outliers, gaps, optional smoothing.
 *
 * Threads: steps 1-2 of each camera run on a worker thread (camera c on worker
 * c % min(threads, cameras)); with threads >= 2 x cameras each camera also decodes on a
 * thread of its own; steps 2b-5 on the caller's thread. A camera's own detections depend
 * only on its frames and history, step 2b only on the frame's detections and the poses
 * of earlier frames, and steps 2b-5 see them in capture-frame order, so the result is
 * bit-identical for any thread count.
 *
 * Memory: a bounded queue of decoded frames with their detection lists per camera;
 * nothing grows with the video except the tracks being built.
 */
#ifndef KT_CAPTURE_TRACKER_H
#define KT_CAPTURE_TRACKER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "capture/camera.h"
#include "capture/detect.h"
#include "capture/markerset.h"
#include "capture/tag_pose.h"
#include "capture/track_filter.h"
#include "capture/tracks.h"
#include "core/progress.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_TRACKER_MAX_CAMERAS 32 /* KT_TRIANGULATE_VIEWS_MAX */
#define KT_TRACKER_FULL_FRAME_INTERVAL_DEFAULT 7
#define KT_TRACKER_ROI_PAD_PX_DEFAULT 24.0
#define KT_TRACKER_ROI_PAD_FRACTION_DEFAULT 0.5
#define KT_TRACKER_ROI_MAX_AREA_DEFAULT 0.5
#define KT_TRACKER_CONTINUITY_FRAMES_DEFAULT 5
#define KT_TRACKER_VIEW_AGREEMENT_DEFAULT 0.5 /* rad */
#define KT_TRACKER_RECALL_FRAMES_DEFAULT 10
#define KT_TRACKER_COARSE_DECIMATE_DEFAULT (-1.0) /* off (see coarse_decimate) */
#define KT_TRACKER_BODY_FULL_FRAME_INTERVAL_DEFAULT 14

/* One camera: its video and its calibration. */
typedef struct kt_track_camera {
    const char *video_path; /* borrowed */
    kt_camera camera;
    const char *name;       /* borrowed, for messages (e.g. the camera.json path); NULL: "camera <i>" */
} kt_track_camera;

typedef struct kt_track_input {
    const kt_track_camera *cameras; /* borrowed [camera_count], 1..KT_TRACKER_MAX_CAMERAS */
    size_t camera_count;
    const kt_markerset *markerset;  /* borrowed; its tags (>= 1) are tracked, each at its own size */
} kt_track_input;

/* Called on the caller's thread for every camera frame placed on the grid, in
 * capture-frame order (cameras in index order within a frame), with that frame's
 * detections of markerset tags (detector pixel convention, sorted by id). For tests and
 * tools; may be NULL. */
typedef void (*kt_track_detections_fn)(void *user, size_t camera, int64_t capture_frame,
                                       const kt_tag_detection *detections, size_t count);

/* Zero-initialised = defaults. */
typedef struct kt_tracker_options {
    kt_tag_detector_options detector; /* family is taken from the markerset; nthreads forced to 1 */
    /* Regions of interest: 0 = on; nonzero = every frame full-frame. */
    int full_frame_only;
    /* A full-frame pass every this many camera frames (0: KT_TRACKER_FULL_FRAME_INTERVAL_DEFAULT;
     * 1: every frame). */
    int full_frame_interval;
    /* Region padding around the predicted corners' bounding box: max(roi_pad_px,
     * roi_pad_fraction * tag size in px) plus the predicted corner motion
     * (0: the defaults). */
    double roi_pad_px;
    double roi_pad_fraction;
    /* Regions covering more than this fraction of the image: detect the full frame instead
     * (0: KT_TRACKER_ROI_MAX_AREA_DEFAULT). */
    double roi_max_area;
    /* Nonzero: a tracked tag missing from its region does not trigger a full-frame pass on
     * the same frame (faster; newly lost tags come back at the next periodic pass). */
    int no_full_frame_on_loss;
    /* Recall searches between full-frame passes (tracker_recall.c): tags lost at most
     * recall_frames camera frames ago are searched around their last place (0:
     * KT_TRACKER_RECALL_FRAMES_DEFAULT; negative: not), tags on the bone of a found tag
     * where that tag's single-view pose puts them (when it faces the camera), and tags a
     * coarse full-frame pass at quad decimation coarse_decimate finds (0:
     * KT_TRACKER_COARSE_DECIMATE_DEFAULT, off: at decimation 8 it cost a quarter of the
     * tracker's time on bench_track's clip and found no tag the other searches missed,
     * while the tags entering view are too small for it; negative: off; >= 1: on).
     * no_recall nonzero turns all of them off. */
    int no_recall;
    int recall_frames;
    double coarse_decimate;
    /* The body region (with the recall searches on): between full-frame passes, while any
     * tag is tracked, the frame is detected in one region, the bounding box of the tracked
     * tags' regions and the last places of those lost in the previous frame, padded by
     * body_region_pad x the largest tracked tag's size in pixels (0: none), instead of a
     * region per tag plus the recall searches (those then run only on frames with nothing
     * tracked). The markerset is worn by one actor, so tags turning towards the camera or
     * coming out from behind a limb appear inside or next to the box of those tracked, and
     * are found on the frame they appear instead of at the next full-frame pass. While it runs, the full-frame
     * passes come every body_full_frame_interval frames (0:
     * KT_TRACKER_BODY_FULL_FRAME_INTERVAL_DEFAULT), full_frame_interval otherwise (nothing
     * tracked). A box over roi_max_area of the image: a full-frame pass. no_body_region
     * nonzero: off (a region per tag and the recall searches, as before). On bench_track
     * it took the 3 s clip from 2.9x at 98.1 % recall to 3.3x at 99.5 %, the 6 s clip from
     * 3.7x at 98.9 % to 4.1x at 99.4 % (docs/capture.md). */
    int no_body_region;
    double body_region_pad;
    int body_full_frame_interval;
    /* Threads for decoding and detection; 0: 2. Detection workers are min(threads,
     * cameras); threads >= 2 x cameras adds a decoding thread per camera. */
    int threads;
    /* Pose: pixel sigma, LM iterations and the continuity thresholds of kt_tag_pose_choose. */
    kt_tag_pose_options pose;
    /* A tag's previous orientation is used for the choice when it was measured at most
     * this many frames ago (0: KT_TRACKER_CONTINUITY_FRAMES_DEFAULT). */
    int continuity_frames;
    /* A single-view estimate whose orientation differs from the multi-view pose by more
     * than this (rad) after re-choosing is left out of the fusion (0: the default). */
    double view_agreement;
    /* Detections with a lower decision margin are ignored (0: none are). */
    double min_decision_margin;
    /* Track filters (outliers, gaps, smoothing when cutoff_hz > 0). */
    kt_track_filter_options filter;
    int no_filter; /* nonzero: the raw per-frame poses */
    /* Capture frame rate when a camera's container gives none (0: 30). The first camera's
     * container rate is used otherwise. */
    double frame_rate;
    /* > 0: the capture's frame rate whatever the containers state (the slots are
     * round(t x rate) of each frame's timestamp t). For a variable-frame-rate MP4, whose
     * stated rate is its frames over its duration (too low when frames were dropped), so
     * its timestamps would drift across that rate's grid. 0: as frame_rate says. */
    double force_frame_rate;
    /* Non-NULL: an overlay video per camera, <overlay_dir>/cam<i>_overlay.avi (MJPEG), with
     * the detections drawn (outlines, corner 0 marked, ids). Off by default. */
    const char *overlay_dir;
    kt_track_detections_fn on_detections;
    void *on_detections_user;
} kt_tracker_options;

typedef struct kt_track_camera_report {
    size_t frames_read;
    size_t frames_dropped;    /* grid slots skipped between consecutive timestamps */
    size_t frames_duplicated; /* frames on an already filled slot (ignored) */
    size_t frames_outside;    /* frames before capture frame 0 (negative frame_offset) */
    size_t detections;        /* markerset tags detected, summed over frames */
    size_t full_frame_passes;
    size_t roi_passes;        /* frames detected in regions only */
    size_t roi_predicted;     /* tags predicted into a region */
    size_t roi_hits;          /* ... and found there */
    double roi_hit_rate;      /* roi_hits / roi_predicted (0 when none) */
    size_t recall_regions;    /* regions searched by the recall searches (this camera's and
                               * the merge's across cameras) */
    size_t recall_hits;       /* tags found by them (included in detections) */
    size_t foreign_detections;/* detections of the family with ids outside the markerset (ignored) */
    double seconds_decode;
    double seconds_detect;
    double seconds_overlay;
} kt_track_camera_report;

typedef struct kt_track_tag_report {
    int id;
    size_t frames_tracked;      /* frames with a measured (not filled) pose after filtering */
    size_t frames_multiview;    /* frames fused from >= 2 cameras */
    size_t frames_filled;
    double fraction_tracked;    /* frames_tracked / frame_count */
    double mean_reprojection_px;/* of the pose fits over tracked frames */
    double mean_confidence;     /* over tracked frames */
    kt_track_outlier_counts outliers;
} kt_track_tag_report;

typedef struct kt_track_report {
    size_t frame_count;
    double frame_rate;
    size_t camera_count;
    kt_track_camera_report cameras[KT_TRACKER_MAX_CAMERAS];
    size_t tag_count;
    kt_track_tag_report *tags; /* owned [tag_count], markerset order; kt_track_report_free */
    size_t pose_failures;      /* single-view or multi-view fits that failed (view skipped) */
    double seconds_cross_recall; /* recall across cameras and from the 3D tracks (merging thread) */
    double seconds_pose;       /* steps 3-4 */
    double seconds_filter;
    double seconds_total;
    int threads;
} kt_track_report;

void kt_track_report_free(kt_track_report *r);
/* A human-readable summary (a few lines per camera, one per tag) into `f`. */
void kt_track_report_print(const kt_track_report *r, FILE *f);

/* Validates the options (detector options, ranges): KT_ERR_INVALID_ARG naming the field. */
kt_status kt_tracker_options_validate(const kt_tracker_options *o);

/* Tracks every markerset tag through the videos. *out: one marker per markerset tag, in
 * markerset order, tag_ids set, names "tag<id>"; frame k at k / frame_rate, k = capture
 * frame; per sample position (tag centre), orientation (world from tag), confidence and
 * std_dev = sqrt(trace of the position covariance), metres.
 * o NULL = defaults; progress (NULL: none) counts capture frames; report (NULL: none)
 * receives the figures, also on failure where it got that far (free it either way).
 * Errors: KT_ERR_INVALID_ARG (NULL, no or too many cameras, an invalid camera, a markerset
 * with no tags or invalid, a video whose size differs from its camera's, naming both),
 * KT_ERR_IO / KT_ERR_PARSE from the videos (naming the file and frame),
 * KT_ERR_OUT_OF_MEMORY, KT_ERR_DEPENDENCY. *out untouched on failure. */
kt_status kt_track_videos(const kt_track_input *in, const kt_tracker_options *o, kt_progress *progress,
                          kt_marker_tracks **out, kt_track_report *report);

/* ---- one camera, frame by frame ----------------------------------------------------------
 * The detection stage of kt_track_videos (step 2 above) on frames the caller decodes: for
 * benchmarks and tools that hold frames in memory. Same options and results as the
 * tracker's per-camera stage. */
typedef struct kt_tag_tracker kt_tag_tracker;

/* A tracker for frames of `camera`'s size with `ms`'s tags (both borrowed, must outlive
 * it). o NULL = defaults. Errors: KT_ERR_INVALID_ARG (NULL, invalid camera, markerset or
 * options), KT_ERR_NOT_FOUND (unknown family), KT_ERR_OUT_OF_MEMORY. */
kt_status kt_tag_tracker_create(const kt_markerset *ms, const kt_camera *camera, const kt_tracker_options *o,
                                kt_tag_tracker **out);
void kt_tag_tracker_destroy(kt_tag_tracker *t);
/* Detects in the next frame (camera frame slot `slot`, greater than the previous one's):
 * *out (owned by the tracker, valid until the next call) receives *count markerset tags
 * sorted by id. KT_ERR_INVALID_ARG for an image of another size or a slot out of order. */
kt_status kt_tag_tracker_detect(kt_tag_tracker *t, const kt_image *img, int64_t slot, const kt_tag_detection **out,
                                size_t *count);
/* The figures so far (decode and overlay fields zero). */
kt_track_camera_report kt_tag_tracker_report(const kt_tag_tracker *t);

/* ---- placing frames by time ---------------------------------------------------------- */

/* The rule: a camera's first frame is slot 0; a frame at container time t lands on slot
 * round((t - t_first) * rate). A slot equal to or before the last filled one is a
 * duplicate (the frame is ignored); a jump of n > 1 slots means n - 1 dropped frames
 * (left empty). So a rate error of e drifts by one slot only after 0.5 / e frames. */
typedef struct kt_track_clock {
    double rate;
    double t_first;
    int64_t last_slot; /* -1 before the first frame */
} kt_track_clock;

void kt_track_clock_init(kt_track_clock *c, double rate);
/* Places a frame at time t: *slot, *dropped (slots skipped before it); returns false for a
 * duplicate (or a non-finite time) to be ignored. */
bool kt_track_clock_place(kt_track_clock *c, double t, int64_t *slot, size_t *dropped);

#ifdef __cplusplus
}
#endif

#endif
