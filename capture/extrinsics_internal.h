/* capture/extrinsics_internal.h: what the files of the extrinsics solve (extrinsics.h)
 * share: extrinsics.c (checks, views and their board poses, the initial estimate, the
 * bundle adjustment call and the report), extrinsics_tree.c (capture times, relative
 * poses and the camera spanning tree: steps 1, 3 and 4) and extrinsics_offsets.c (the
 * frame-offset search). Not a public header. */
#ifndef KT_CAPTURE_EXTRINSICS_INTERNAL_H
#define KT_CAPTURE_EXTRINSICS_INTERNAL_H

#include "capture/extrinsics.h"

/* One camera frame's observations: a view of the board. */
typedef struct kt__ext_view {
    size_t camera;
    int64_t frame;
    size_t first, count; /* into the sorted observation order */
    bool ok;             /* enough points and the PnP succeeded */
    kt_xform cam_from_board;
    size_t time;         /* board-pose index */
} kt__ext_view;

/* The options with defaults filled in (check_input in extrinsics.c). */
typedef struct kt__ext_settings {
    double loss_scale, outlier_px, tolerance;
    size_t min_view_points, min_shared;
    int max_iterations, threads, refine, estimate, max_offset;
} kt__ext_settings;

/* The state of one solve. */
typedef struct kt__ext_ctx {
    const kt_extrinsics_input *in;
    kt__ext_settings s;
    size_t *order; /* observation indices sorted by camera, frame, point */
    kt__ext_view *views;
    size_t view_count;
    int64_t *shift; /* [camera_count] added to frame_offset */
} kt__ext_ctx;

/* Buffers of the pair sampling, sized for every view (cap). */
typedef struct kt__ext_scratch {
    kt_xform *samples;  /* [cap] a_from_b samples */
    size_t (*pairs)[2]; /* [cap] the view pair of each sample */
    double *d;          /* [cap] kt__ext_robust_average's scratch */
    double *errs;       /* [cap * camera_count] per-view scores of the offset search */
    size_t cap;
} kt__ext_scratch;

static inline double kt__ext_rate(const kt_extrinsics_input *in, size_t c) { return in->rates ? in->rates[c] : 1.0; }

/* qsort order of doubles. */
int kt__ext_cmp_double(const void *a, const void *b);

/* The capture time of a view (step 1 of extrinsics.h) under the current shifts. */
double kt__ext_view_time(const kt__ext_ctx *x, const kt__ext_view *v);

/* Robust average of n >= 1 rigid transforms (step 3 of extrinsics.h); scratch[n]. */
kt_xform kt__ext_robust_average(const kt_xform *s, size_t n, double *scratch);

/* Pairs of usable views of cameras a and b at the same time under the current shifts:
 * writes a_from_b samples and the view pairs; returns the count (<= cap). */
size_t kt__ext_pair_samples(const kt__ext_ctx *x, size_t a, size_t b, kt_xform *samples, size_t (*pairs)[2],
                            size_t cap);

/* Assigns every usable view a board-pose index; times[] receives the cluster times
 * (the first view's time of each cluster); returns the count. */
size_t kt__ext_cluster_times(kt__ext_ctx *x, double *times);

/* Steps 3 and 4 of extrinsics.h: the relative pose of every camera pair with at least
 * min_shared shared times (shared[a * nc + b] the count, rel[a * nc + b] = a_from_b), then
 * Prim's maximum spanning tree from camera 0 over them: parent[], cam_from_world[] chained
 * along the tree, and the report's parent and shared_with_parent. unreached[c] is set for
 * every camera the tree does not reach (false for the others). */
void kt__ext_camera_tree(const kt__ext_ctx *x, kt__ext_scratch *sc, size_t *shared, kt_xform *rel, int *parent,
                         kt_xform *cam_from_world, kt_extrinsics_camera_report *rep, bool *unreached);

/* The offset search of extrinsics.h: sets x->shift and the report's offset_shift and
 * offset_score of every camera it fixes. */
kt_status kt__ext_search_offsets(kt__ext_ctx *x, kt__ext_scratch *sc, kt_extrinsics_camera_report *rep);

#endif
