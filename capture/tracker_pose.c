/* capture/tracker_pose.c: one capture frame's tag poses from every camera's detections.
 *
 * One view: the single-view pose (IPPE pair, LM-refined, capture/tag_pose.h), the
 * solution chosen by continuity with the tag's previous world orientation.
 * Several views: the joint fit over every view's corners (kt_triangulate_tag) settles the
 * planar ambiguity far better than any one view (the wrong branch of one view reprojects
 * badly in the others); each single view is re-chosen against the joint orientation, views
 * still disagreeing by more than view_agreement are left out, and the joint and single-view
 * estimates are fused by confidence and covariance (kt_pose_fuse). The single views repeat
 * the joint fit's pixels, so the fused covariance is optimistic by up to a factor of two;
 * their weight is small anyway (single-view depth is poorly determined).
 */
#include <math.h>
#include <string.h>

#include "capture/tracker_internal.h"
#include "capture/triangulate.h"

static void kt__sample_from(kt_marker_sample *out, const kt_pose_estimate *e)
{
    out->position = e->world_from_tag.t;
    out->orientation = kt_quat_normalize(e->world_from_tag.q);
    out->confidence = (float)fmin(1.0, fmax(0.0, e->confidence));
    double tr = e->covariance[21] + e->covariance[28] + e->covariance[35];
    out->std_dev = (float)sqrt(fmax(tr, 0.0));
    out->flags = KT_SAMPLE_VALID | KT_SAMPLE_HAS_ORIENTATION;
}

static bool kt__finite_estimate(const kt_pose_estimate *e)
{
    double v[7] = {e->world_from_tag.t.x, e->world_from_tag.t.y, e->world_from_tag.t.z, e->world_from_tag.q.x,
                   e->world_from_tag.q.y, e->world_from_tag.q.z, e->world_from_tag.q.w};
    for (int i = 0; i < 7; ++i)
        if (!isfinite(v[i]))
            return false;
    return true;
}

void kt__trk_pose_frame(kt__trk_pose_state *s, int64_t frame, const kt__trk_view *views, const size_t *view_count,
                        kt_marker_sample *row)
{
    const size_t nc = s->camera_count;
    for (size_t t = 0; t < s->ms->tag_count; ++t) {
        kt_marker_sample *out = &row[t];
        memset(out, 0, sizeof *out);
        out->orientation = kt_quat_identity();
        size_t n = view_count[t];
        if (n == 0)
            continue;
        const double size = kt_markerset_tag_size(s->ms, t);
        const kt_quat *prev = NULL;
        if (s->prev_frame[t] != INT64_MIN && frame - s->prev_frame[t] <= s->o->continuity_frames)
            prev = &s->prev_q[t];

        kt_tag_pose_result single[KT_TRACKER_MAX_CAMERAS];
        const kt_camera *cams[KT_TRACKER_MAX_CAMERAS];
        double corners[8 * KT_TRACKER_MAX_CAMERAS];
        size_t ok = 0;
        for (size_t v = 0; v < n; ++v) {
            const kt__trk_view *w = &views[t * nc + v];
            const kt_camera *cam = &s->cams[w->camera].camera;
            if (kt_tag_pose_from_detection(cam, w->det, size, prev, &s->o->pose, &single[ok]) != KT_OK) {
                s->pose_failures++;
                continue;
            }
            cams[ok] = cam;
            for (int q = 0; q < 4; ++q) {
                corners[8 * ok + 2 * q] = w->det->corners[q][0] - 0.5;
                corners[8 * ok + 2 * q + 1] = w->det->corners[q][1] - 0.5;
            }
            ++ok;
        }
        if (ok == 0)
            continue;

        kt_pose_estimate est[KT_TRACKER_MAX_CAMERAS + 1];
        size_t ne = 0;
        double rms = 0.0;
        kt_multiview_tag_pose mv;
        if (ok >= 2 && kt_triangulate_tag(cams, corners, ok, size, &s->o->pose, &mv) == KT_OK) {
            est[ne] = kt_pose_estimate_from_multiview(&mv, s->o->pose.pixel_sigma);
            if (kt__finite_estimate(&est[ne]))
                ++ne;
            rms = mv.rms_px;
            for (size_t v = 0; v < ok; ++v) {
                kt_tag_pose_choose(&single[v], &mv.world_from_tag.q, &s->o->pose);
                const kt_tag_pose_solution *sol = &single[v].solutions[single[v].chosen];
                if (kt_quat_angle_between(sol->world_from_tag.q, mv.world_from_tag.q) > s->o->view_agreement)
                    continue;
                est[ne] = kt_pose_estimate_from_single(&single[v]);
                if (kt__finite_estimate(&est[ne]) && est[ne].confidence > 0.0)
                    ++ne;
            }
            s->multiview[t]++;
        } else {
            if (ok >= 2)
                s->pose_failures++;
            /* Without a joint fit: the most confident view leads, the others are re-chosen
             * against it. */
            size_t best = 0;
            for (size_t v = 1; v < ok; ++v)
                if (single[v].quality.confidence > single[best].quality.confidence)
                    best = v;
            const kt_quat lead = single[best].solutions[single[best].chosen].world_from_tag.q;
            for (size_t v = 0; v < ok; ++v) {
                if (v != best)
                    kt_tag_pose_choose(&single[v], prev ? prev : &lead, &s->o->pose);
                const kt_tag_pose_solution *sol = &single[v].solutions[single[v].chosen];
                if (v != best && kt_quat_angle_between(sol->world_from_tag.q, lead) > s->o->view_agreement)
                    continue;
                est[ne] = kt_pose_estimate_from_single(&single[v]);
                if (kt__finite_estimate(&est[ne]) && est[ne].confidence > 0.0) {
                    rms += single[v].quality.rms_px;
                    ++ne;
                }
            }
            if (ne > 0)
                rms /= (double)ne;
        }
        if (ne == 0)
            continue;
        kt_pose_estimate fused;
        if (ne == 1) {
            fused = est[0];
        } else if (kt_pose_fuse(est, ne, &fused) != KT_OK) {
            s->pose_failures++;
            fused = est[0]; /* the joint fit (or the leading view) alone */
        }
        kt__sample_from(out, &fused);
        s->prev_q[t] = out->orientation;
        s->prev_frame[t] = frame;
        s->sum_rms[t] += rms;
        s->measured[t]++;
    }
}
