/* capture/tracker_internal.h: the tracker's per-camera state, shared by tracker.c (the
 * driver and threads), tracker_roi.c (prediction and region detection), tracker_pose.c
 * (per-frame poses) and tracker_overlay.c. Not a public header. */
#ifndef KT_CAPTURE_TRACKER_INTERNAL_H
#define KT_CAPTURE_TRACKER_INTERNAL_H

#include <pthread.h>

#include "capture/tracker.h"
#include "capture/video.h"

/* Detection lists queued per camera between its worker and the pose stage. */
#define KT__TRK_QUEUE 8

typedef enum { KT__SLOT_FRAME = 0, KT__SLOT_END, KT__SLOT_ERROR } kt__trk_slot_kind;

typedef struct kt__trk_slot {
    kt__trk_slot_kind kind;
    int64_t capture_frame;
    size_t count;
    kt_tag_detection *d; /* [capacity] */
    kt_status status;
    char detail[KT_STATUS_DETAIL_MAX];
    kt_image *img; /* the frame (swapped with the camera's decode buffer) */
} kt__trk_slot;

/* Decoded frames queued between a camera's decoding thread and its detection. */
#define KT__DEC_RING 3

typedef struct kt__trk_decoder {
    kt_video_reader *reader; /* borrowed from the camera */
    kt_image *img[KT__DEC_RING];
    double time[KT__DEC_RING];
    int end[KT__DEC_RING];   /* this entry ends the stream (end of video or error) */
    size_t head, count;
    kt_status status;
    char detail[KT_STATUS_DETAIL_MAX];
    double seconds;          /* decode time (read by the owner after the thread ends) */
    int stop, started, sync_ok;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    pthread_t tid;
} kt__trk_decoder;

/* Starts decoding `reader` on its own thread into a ring of frames of width x height. */
kt_status kt__trk_decoder_start(kt__trk_decoder *d, kt_video_reader *reader, int width, int height);
/* The next frame, swapped into *frame (same size); *end at the end of the video; the
 * reader's error once the frames before it are consumed. */
kt_status kt__trk_decoder_next(kt__trk_decoder *d, kt_image **frame, double *time_s, int *end);
/* Stops and joins the thread, frees the ring. Safe on a zeroed or failed decoder. */
void kt__trk_decoder_stop(kt__trk_decoder *d);

/* A markerset tag as one camera last saw it. */
typedef struct kt__trk_seen {
    int tracked;      /* detected in this camera's last processed frame */
    int have_prev;    /* c_prev / slot_prev hold the detection before that (consecutive run) */
    int ever;         /* c_last / slot_last hold a detection (kept after the tag is lost) */
    int have_vel;     /* vel: corner velocity (px per slot) at the last detection */
    int64_t slot_last, slot_prev;
    double c_last[8], c_prev[8], vel[8];
} kt__trk_seen;

typedef struct kt__trk_box {
    int x0, y0, x1, y1; /* half-open pixel rectangle */
} kt__trk_box;

typedef struct kt__trk_cam {
    size_t index;
    const kt_track_camera *src;
    const kt_markerset *ms;
    const kt_tracker_options *o; /* resolved */
    kt_video_reader *reader;
    kt__trk_decoder *decoder; /* NULL: the detecting thread decodes */
    kt__trk_decoder decoder_store;
    kt_image *frame;
    int width, height;
    kt_tag_detector *det;
    kt_tag_detector *coarse; /* the recall pass's high-decimation detector; NULL: none */
    const kt_camera *camera;
    kt_track_clock clock;
    kt__trk_seen *seen;  /* [tag_count] */
    kt__trk_box *boxes;  /* [3 * tag_count]: regions, then recall regions */
    kt_tag_detection *acc; /* [capacity] */
    struct {
        int id;
        double p[8];
    } *redo;               /* [capacity] detections dropped near a cut region edge */
    size_t redo_count;
    size_t capacity;
    int frames_since_full;
    int body_last; /* the last frame was detected in the body region (tracker_roi.c) */
    kt_video_writer *overlay;
    kt_track_camera_report rep;
    int ended;
    /* queue (guarded by the tracker's mutex) */
    kt__trk_slot slots[KT__TRK_QUEUE];
    size_t q_head, q_count;
    int worker_done;
} kt__trk_cam;

/* Options with the defaults filled in. */
kt_tracker_options kt__trk_resolve(const kt_tracker_options *in);

/* Per-camera detection state (detectors, tag memory, buffers) for frames of width x height;
 * c->index, c->src (may be NULL), c->ms, c->o and c->camera set by the caller. */
kt_status kt__trk_cam_init(kt__trk_cam *c, int width, int height);
/* Frees what kt__trk_cam_init and the driver allocated (reader, frame, overlay too). */
void kt__trk_cam_free(kt__trk_cam *c);

/* Detects the markerset's tags in img (camera frame slot k, slots increasing) with the
 * regions and recall searches: c->acc[0..*count), sorted by id. */
kt_status kt__trk_cam_detect(kt__trk_cam *c, const kt_image *img, int64_t k, size_t *count);

/* The recall searches (tracker_recall.c) after the regions of a frame: tags not found yet
 * that were seen within recall_frames, that share a bone with a found tag, or that the
 * coarse pass finds, each searched in its own region at the detector's decimation.
 * Adds to c->acc (new ids only). */
kt_status kt__trk_recall(kt__trk_cam *c, const kt_image *img, int64_t k, size_t *count);

/* Detects in img's rectangle b and adds the markerset's detections to c->acc (new_only:
 * only ids not there yet). */
kt_status kt__trk_detect_box(kt__trk_cam *c, const kt_image *img, const kt__trk_box *b, int new_only, size_t *count);

/* The region around corners p[8] (detector pixels) padded by the tag-size rule plus
 * extra, aligned and clipped; false when it falls outside the image. */
bool kt__trk_box_around(const kt__trk_cam *c, const double p[8], double extra, kt__trk_box *out);

/* Merges overlapping boxes of b[0..n) in place; returns the new count. */
size_t kt__trk_merge_boxes(kt__trk_box *b, size_t n);

/* True when detection d (region coordinates) keeps a tag-size margin from every cut
 * edge of region r (edges on the image border do not count). */
bool kt__trk_away_from_cut(const kt__trk_cam *c, const kt__trk_box *r, const kt_tag_detection *d);

/* The merging thread's recall state (tracker_cross.c). */
typedef struct kt__trk_cross {
    kt_tag_detector *det;
    kt__trk_box *boxes; /* [box_capacity] */
    size_t box_capacity;
    size_t regions[KT_TRACKER_MAX_CAMERAS], hits[KT_TRACKER_MAX_CAMERAS];
    double seconds;
} kt__trk_cross;

/* Capture frame f: heads[c] is camera c's slot of frame f (NULL: none); rows the poses of
 * frames 0..row_frames-1. Adds the tags found in other cameras' predicted places to the
 * slots (sorted by id). */
kt_status kt__trk_cross_recall(kt__trk_cross *x, kt__trk_cam *cams, size_t nc, kt__trk_slot *const *heads,
                               const kt_marker_sample *rows, size_t row_frames, int64_t f);

/* Index of the markerset tag with this id, or -1. */
int kt__trk_tag_index(const kt_markerset *ms, int id);

/* Reads the next placed frame of `c` and detects in it, into `slot` (KT__SLOT_FRAME with
 * the capture frame, or KT__SLOT_END). Errors are returned (the caller records them). */
kt_status kt__trk_cam_step(kt__trk_cam *c, kt__trk_slot *slot);

/* Draws `count` detections onto img (outline, corner 0 box, id digits). */
void kt__trk_draw_detections(kt_image *img, const kt_tag_detection *d, size_t count);

/* Per-frame pose stage state, over the markerset's tags. */
typedef struct kt__trk_view {
    size_t camera;
    const kt_tag_detection *det;
} kt__trk_view;

typedef struct kt__trk_pose_state {
    const kt_markerset *ms;
    const kt_tracker_options *o;
    const kt_track_camera *cams;
    size_t camera_count;
    kt_quat *prev_q;        /* [tag_count] last measured world orientation */
    int64_t *prev_frame;    /* [tag_count] its capture frame; INT64_MIN: none */
    double *sum_rms;        /* [tag_count] */
    size_t *multiview;      /* [tag_count] frames fused from >= 2 views */
    size_t *measured;       /* [tag_count] frames with a pose (before filtering) */
    size_t pose_failures;
} kt__trk_pose_state;

/* Poses of every tag seen in capture frame `frame`: views[t * camera_count ..] holds
 * view_count[t] views of tag t; writes row[t] (invalid when unseen or every fit failed). */
void kt__trk_pose_frame(kt__trk_pose_state *s, int64_t frame, const kt__trk_view *views, const size_t *view_count,
                        kt_marker_sample *row);

#endif
