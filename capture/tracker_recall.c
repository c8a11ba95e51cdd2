/* capture/tracker_recall.c: finding tags that are not tracked in a camera between its
 * full-frame passes.
 *
 * Region tracking (tracker_roi.c) follows only the tags found in the previous frame, so a
 * tag coming out of occlusion or turning towards the camera would wait for the next
 * periodic full-frame pass. Three cheap searches propose regions for the tags not found
 * yet in this frame:
 *   - memory: a tag seen within recall_frames frames is searched around its last place,
 *     extrapolated at its last velocity for a few frames, the region growing with the
 *     time it has been gone (occlusions are mostly short: an arm passing in front);
 *   - body structure: a tag on the same bone as a tag found in this frame sits at a fixed
 *     pose relative to it (capture/markerset.h), so the found tag's single-view pose
 *     (both IPPE solutions, capture/tag_pose.h, as the planar ambiguity is not settled
 *     from one view) places it; the region covers both predictions (of those facing the
 *     camera: most of a limb's tags are on its far side);
 *   - a coarse full-frame pass at high quad decimation (cost ~ 1 / decimation^2 of the
 *     quad stage; off by default, tracker.h), whose detections are only proposals: every
 *     region is detected again at the tracker's own decimation so the corners are those
 *     region tracking gives.
 * Regions are merged and each is detected once; only ids not found yet are added.
 */
#include <math.h>
#include <string.h>

#include "capture/tracker_internal.h"

/* Frames of extrapolation at the last velocity before the region only grows. */
#define KT__RECALL_VELOCITY_FRAMES 3
/* Region growth per frame gone, px, and its cap: the region must stay small (its cost is
 * its area), and a tag that moved further is left to the coarse and full-frame passes. */
#define KT__RECALL_GROWTH_PX 2.0
#define KT__RECALL_GROWTH_MAX_PX 24.0

static int kt__found(const kt__trk_cam *c, int id, size_t count)
{
    for (size_t j = 0; j < count; ++j)
        if (c->acc[j].id == id)
            return 1;
    return 0;
}

/* Tag `t`'s corners (detector pixels) in camera c from found tag detection `a` (index ta)
 * on the same bone: the union of both single-view solutions in p[0..8), p[8..16). */
static size_t kt__from_bone(const kt__trk_cam *c, size_t ta, const kt_tag_detection *a, size_t t, double p[16])
{
    kt_tag_pose_result r;
    if (kt_tag_pose_from_detection(c->camera, a, kt_markerset_tag_size(c->ms, ta), NULL, &c->o->pose, &r) != KT_OK)
        return 0;
    kt_xform a_from_b = kt_xform_mul(kt_xform_inverse(c->ms->tags[ta].pose), c->ms->tags[t].pose);
    kt_vec3 corners[4];
    kt_markerset_tag_corners(kt_markerset_tag_size(c->ms, t), corners);
    /* A tag whose printed face turns away from the camera in both solutions cannot be
     * decoded, and at any time most of a limb's tags are on its far side (the body
     * structure search spent most of the recall regions on them). */
    int facing = 0;
    for (size_t s = 0; s < r.count && s < 2; ++s) {
        kt_xform cam_from_b = kt_xform_mul(r.solutions[s].camera_from_tag, a_from_b);
        kt_vec3 normal = kt_quat_rotate(cam_from_b.q, kt_vec3_make(0, 0, 1));
        facing |= kt_vec3_dot(normal, cam_from_b.t) < 0.0;
    }
    if (!facing)
        return 0;
    size_t n = 0;
    for (size_t s = 0; s < r.count && s < 2; ++s) {
        kt_xform cam_from_b = kt_xform_mul(r.solutions[s].camera_from_tag, a_from_b);
        int ok = 1;
        for (int q = 0; q < 4 && ok; ++q) {
            double px[2];
            ok = kt_camera_project_camera(c->camera, kt_xform_point(cam_from_b, corners[q]), px, NULL);
            p[8 * n + 2 * q] = px[0] + 0.5;
            p[8 * n + 2 * q + 1] = px[1] + 0.5;
        }
        n += ok;
    }
    return n;
}

static void kt__add_box(kt__trk_cam *c, const double p[8], double extra, size_t *nb)
{
    if (*nb < 3 * c->ms->tag_count && kt__trk_box_around(c, p, extra, &c->boxes[*nb]))
        ++*nb;
}

kt_status kt__trk_recall(kt__trk_cam *c, const kt_image *img, int64_t k, size_t *count)
{
    const size_t nt = c->ms->tag_count;
    size_t nb = 0;
    for (size_t t = 0; t < nt && c->o->recall_frames > 0; ++t) {
        const kt__trk_seen *s = &c->seen[t];
        if (!s->ever || k - s->slot_last > c->o->recall_frames || kt__found(c, c->ms->tags[t].id, *count))
            continue;
        double gone = (double)(k - s->slot_last), steps = fmin(gone, KT__RECALL_VELOCITY_FRAMES), p[8], motion = 0.0;
        double speed = 0.0;
        for (int q = 0; q < 8; ++q) {
            double v = s->have_vel ? s->vel[q] : 0.0;
            p[q] = s->c_last[q] + v * steps;
            motion = fmax(motion, fabs(v * steps));
            speed = fmax(speed, fabs(v));
        }
        /* The region covers the extrapolation and one more frame of the tag's motion: a
         * tag lost from its region usually changed speed (a foot striking the floor). */
        kt__add_box(c, p, motion + speed + fmin(KT__RECALL_GROWTH_PX * gone, KT__RECALL_GROWTH_MAX_PX), &nb);
    }
    /* Body structure: only the regions' detections so far serve as anchors. */
    const size_t anchors = *count;
    for (size_t t = 0; t < nt; ++t) {
        if (kt__found(c, c->ms->tags[t].id, *count))
            continue;
        for (size_t j = 0; j < anchors; ++j) {
            int ta = kt__trk_tag_index(c->ms, c->acc[j].id);
            if (ta < 0 || strcmp(c->ms->tags[ta].bone, c->ms->tags[t].bone) != 0)
                continue;
            double p[16];
            size_t n = kt__from_bone(c, (size_t)ta, &c->acc[j], t, p);
            for (size_t i = 0; i < n; ++i)
                kt__add_box(c, p + 8 * i, 0.0, &nb);
            break;
        }
    }
    if (c->coarse) {
        kt_tag_detection *d = NULL;
        size_t n = 0;
        kt_status st = kt_tag_detector_detect(c->coarse, img, &d, &n);
        if (st != KT_OK)
            return st;
        for (size_t i = 0; i < n; ++i)
            if (kt__trk_tag_index(c->ms, d[i].id) >= 0 && !kt__found(c, d[i].id, *count)) {
                double p[8];
                for (int q = 0; q < 4; ++q) {
                    p[2 * q] = d[i].corners[q][0];
                    p[2 * q + 1] = d[i].corners[q][1];
                }
                kt__add_box(c, p, 2.0 * c->o->coarse_decimate, &nb);
            }
    }
    nb = kt__trk_merge_boxes(c->boxes, nb);
    size_t before = *count;
    for (size_t i = 0; i < nb; ++i) {
        kt_status st = kt__trk_detect_box(c, img, &c->boxes[i], 1, count);
        if (st != KT_OK)
            return st;
    }
    c->rep.recall_regions += nb;
    c->rep.recall_hits += *count - before;
    return KT_OK;
}
