/* capture/tracker_frame.c: the tracker's per-camera detection stage on frames the caller
 * holds (kt_tag_tracker, capture/tracker.h). */
#include <stdlib.h>
#include <string.h>

#include "capture/tracker_internal.h"

struct kt_tag_tracker {
    kt__trk_cam cam;
    kt_tracker_options o;
    kt_camera camera;
    int64_t last_slot;
};

kt_status kt_tag_tracker_create(const kt_markerset *ms, const kt_camera *camera, const kt_tracker_options *o,
                                kt_tag_tracker **out)
{
    if (!ms || !camera || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "tag tracker: NULL markerset, camera or output");
    if (ms->tag_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "tag tracker: the markerset has no tags: nothing to track");
    kt_status s = kt_markerset_validate(ms, NULL);
    if (s == KT_OK)
        s = kt_camera_validate(camera);
    if (s == KT_OK)
        s = kt_tracker_options_validate(o);
    if (s != KT_OK)
        return s;
    kt_tag_tracker *t = calloc(1, sizeof *t);
    if (!t)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "tag tracker");
    t->o = kt__trk_resolve(o);
    t->camera = *camera;
    t->last_slot = -1;
    t->cam.ms = ms;
    t->cam.o = &t->o;
    t->cam.camera = &t->camera;
    if ((s = kt__trk_cam_init(&t->cam, camera->width, camera->height)) != KT_OK) {
        kt_tag_tracker_destroy(t);
        return s;
    }
    *out = t;
    return KT_OK;
}

void kt_tag_tracker_destroy(kt_tag_tracker *t)
{
    if (!t)
        return;
    kt__trk_cam_free(&t->cam);
    free(t);
}

kt_status kt_tag_tracker_detect(kt_tag_tracker *t, const kt_image *img, int64_t slot, const kt_tag_detection **out,
                                size_t *count)
{
    if (!t || !img || !img->buf || !out || !count)
        return kt_fail(KT_ERR_INVALID_ARG, "tag tracker: NULL argument");
    if (img->width != t->camera.width || img->height != t->camera.height)
        return kt_fail(KT_ERR_INVALID_ARG, "tag tracker: frame is %dx%d, camera is %dx%d", img->width, img->height,
                       t->camera.width, t->camera.height);
    if (slot <= t->last_slot)
        return kt_fail(KT_ERR_INVALID_ARG, "tag tracker: frame slot %lld after slot %lld, expected increasing",
                       (long long)slot, (long long)t->last_slot);
    size_t n = 0;
    kt_status s = kt__trk_cam_detect(&t->cam, img, slot, &n);
    if (s != KT_OK)
        return s;
    t->last_slot = slot;
    t->cam.rep.frames_read++;
    *out = t->cam.acc;
    *count = n;
    return KT_OK;
}

kt_track_camera_report kt_tag_tracker_report(const kt_tag_tracker *t)
{
    kt_track_camera_report r;
    memset(&r, 0, sizeof r);
    if (!t)
        return r;
    r = t->cam.rep;
    r.roi_hit_rate = r.roi_predicted ? (double)r.roi_hits / (double)r.roi_predicted : 0.0;
    return r;
}
