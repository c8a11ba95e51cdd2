/* capture/tracker_cross.c: recall across cameras and from the tags' 3D tracks, on the
 * merging thread, once every camera's own detection of a capture frame is in.
 *
 * A tag camera B missed in frame f is looked for where the other cameras put it: its
 * single-view pose from the first camera that found it in f (both IPPE solutions, as one
 * view does not settle the planar ambiguity, capture/tag_pose.h), mapped into B through
 * the calibrated poses; failing that, where its 3D track (the measured poses of the last
 * two frames, constant velocity) puts it. The region is detected in B's frame f at the
 * tracker's decimation with a detector of this thread's own. Everything used is complete
 * before frame f is merged (its cameras' detections, the poses of earlier frames), so the
 * result does not depend on the thread count.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "capture/tracker_internal.h"

static int kt__has(const kt__trk_slot *s, int id)
{
    for (size_t j = 0; j < s->count; ++j)
        if (s->d[j].id == id)
            return 1;
    return 0;
}

/* The corners (detector pixels) of tag t at world_from_tag in camera b; false when the
 * tag faces away or a corner does not project. */
static bool kt__project_tag(const kt__trk_cam *b, size_t t, kt_xform world_from_tag, double p[8])
{
    kt_vec3 corners[4];
    kt_markerset_tag_corners(kt_markerset_tag_size(b->ms, t), corners);
    /* Only a tag whose printed face turns towards the camera can be detected. */
    kt_vec3 normal = kt_quat_rotate(world_from_tag.q, kt_vec3_make(0, 0, 1));
    kt_vec3 centre_cam = kt_camera_to_camera(b->camera, world_from_tag.t);
    kt_vec3 tip_cam = kt_camera_to_camera(b->camera, kt_vec3_add(world_from_tag.t, normal));
    kt_vec3 n = kt_vec3_sub(tip_cam, centre_cam);
    if (kt_vec3_dot(n, centre_cam) > 0.0)
        return false;
    for (int q = 0; q < 4; ++q) {
        double px[2];
        if (!kt_camera_project(b->camera, kt_xform_point(world_from_tag, corners[q]), px, NULL))
            return false;
        p[2 * q] = px[0] + 0.5;
        p[2 * q + 1] = px[1] + 0.5;
    }
    return true;
}

/* Detects in b's region and adds new markerset ids away from cut edges to slot `s`. */
static kt_status kt__detect_into(const kt__trk_cam *b, kt_tag_detector *det, const kt__trk_box *r, kt__trk_slot *s,
                                 size_t *hits)
{
    kt_image view;
    view.width = r->x1 - r->x0;
    view.height = r->y1 - r->y0;
    view.stride = s->img->stride;
    view.buf = s->img->buf + (size_t)r->y0 * s->img->stride + (size_t)r->x0;
    kt_tag_detection *d = NULL;
    size_t n = 0;
    kt_status st = kt_tag_detector_detect(det, &view, &d, &n);
    if (st != KT_OK)
        return st;
    for (size_t i = 0; i < n; ++i) {
        if (kt__trk_tag_index(b->ms, d[i].id) < 0 || d[i].decision_margin < b->o->min_decision_margin ||
            kt__has(s, d[i].id) || s->count >= b->capacity)
            continue;
        if (!kt__trk_away_from_cut(b, r, &d[i]))
            continue;
        kt_tag_detection e = d[i];
        e.center[0] += r->x0;
        e.center[1] += r->y0;
        for (int q = 0; q < 4; ++q) {
            e.corners[q][0] += r->x0;
            e.corners[q][1] += r->y0;
        }
        /* Keep the slot sorted by id (ids are unique in it). */
        size_t j = s->count;
        while (j > 0 && s->d[j - 1].id > e.id) {
            s->d[j] = s->d[j - 1];
            --j;
        }
        s->d[j] = e;
        s->count++;
        ++*hits;
    }
    return KT_OK;
}

kt_status kt__trk_cross_recall(kt__trk_cross *x, kt__trk_cam *cams, size_t nc, kt__trk_slot *const *heads,
                               const kt_marker_sample *rows, size_t row_frames, int64_t f)
{
    const kt_markerset *ms = cams[0].ms;
    const size_t nt = ms->tag_count;
    for (size_t cb = 0; cb < nc; ++cb) {
        kt__trk_slot *sb = heads[cb];
        if (!sb)
            continue;
        kt__trk_cam *b = &cams[cb];
        size_t nb = 0;
        for (size_t t = 0; t < nt; ++t) {
            const int id = ms->tags[t].id;
            if (kt__has(sb, id))
                continue;
            size_t before = nb;
            for (size_t ca = 0; ca < nc && nb == before; ++ca) {
                if (ca == cb || !heads[ca])
                    continue;
                for (size_t j = 0; j < heads[ca]->count; ++j) {
                    if (heads[ca]->d[j].id != id)
                        continue;
                    kt_tag_pose_result r;
                    const double size = kt_markerset_tag_size(ms, t);
                    if (kt_tag_pose_from_detection(cams[ca].camera, &heads[ca]->d[j], size, NULL, &b->o->pose, &r) !=
                        KT_OK)
                        break;
                    for (size_t k = 0; k < r.count && k < 2; ++k) {
                        double p[8];
                        if (kt__project_tag(b, t, r.solutions[k].world_from_tag, p) && nb < x->box_capacity &&
                            kt__trk_box_around(b, p, 0.0, &x->boxes[nb]))
                            ++nb;
                    }
                    break;
                }
            }
            if (nb != before || f < 1 || (size_t)f > row_frames)
                continue;
            /* The 3D track: the previous frame's measured pose, moved at the velocity
             * from the frame before it when that was measured too. */
            const kt_marker_sample *s1 = &rows[(size_t)(f - 1) * nt + t];
            if (!(s1->flags & KT_SAMPLE_VALID) || !(s1->flags & KT_SAMPLE_HAS_ORIENTATION))
                continue;
            kt_xform w = kt_xform_make(s1->position, s1->orientation);
            if (f >= 2) {
                const kt_marker_sample *s0 = &rows[(size_t)(f - 2) * nt + t];
                if (s0->flags & KT_SAMPLE_VALID)
                    w.t = kt_vec3_add(s1->position, kt_vec3_sub(s1->position, s0->position));
            }
            double p[8];
            if (kt__project_tag(b, t, w, p) && nb < x->box_capacity && kt__trk_box_around(b, p, 0.0, &x->boxes[nb]))
                ++nb;
        }
        nb = kt__trk_merge_boxes(x->boxes, nb);
        x->regions[cb] += nb;
        for (size_t i = 0; i < nb; ++i) {
            kt_status st = kt__detect_into(b, x->det, &x->boxes[i], sb, &x->hits[cb]);
            if (st != KT_OK)
                return st;
        }
    }
    return KT_OK;
}
