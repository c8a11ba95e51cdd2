/* cli/pipeline_accuracy.c: a synthetic take's results against its ground truth (the
 * rendered motion and markerset in synth/): tag centres, joint angles, end effectors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/markerset.h"
#include "cli/pipeline.h"
#include "cli/pipeline_internal.h"
#include "core/log.h"
#include "datasets/bvh.h"
#include "datasets/tracks_file.h"
#include "solver/fk.h"
#include "solver/humanoid.h"

static int kt__cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Joint j's rotation in its parent's frame: the same measure on both skeletons whatever
 * their segment lengths (both are the humanoid template with identity rest rotations: the
 * truth is the rendered template, the solve its calibrated copy, segments rescaled). */
static kt_quat kt__local_q(const kt_skeleton *sk, const kt_xform *w, size_t j)
{
    int p = sk->joints[j].parent;
    return p < 0 ? w[j].q : kt_quat_mul(kt_quat_conj(w[p].q), w[j].q);
}

/* The bone's axis in its own frame: towards its first child at rest, for a leaf along its
 * own offset from the parent (the segment continues). Zero when there is none. */
static kt_vec3 kt__bone_axis(const kt_skeleton *sk, size_t j)
{
    for (size_t c = 0; c < sk->joint_count; ++c)
        if (sk->joints[c].parent == (int)j && kt_vec3_norm(sk->joints[c].rest.t) > 1e-9)
            return kt_vec3_normalize(sk->joints[c].rest.t);
    kt_vec3 t = sk->joints[j].rest.t;
    return kt_vec3_norm(t) > 1e-9 ? kt_vec3_normalize(t) : kt_vec3_zero();
}

/* The angle of d's swing: d = swing * twist with the twist about axis a (the swing-twist
 * decomposition, e.g. Dobrowolski 2015, "Swing-twist decomposition in Clifford algebra"). */
static double kt__swing_angle(kt_quat d, kt_vec3 a)
{
    kt_vec3 v = kt_quat_vec(d);
    double p = kt_vec3_dot(v, a);
    kt_quat tw = kt_quat_make(p * a.x, p * a.y, p * a.z, d.w);
    double n = sqrt(p * p + d.w * d.w);
    if (!(n > 1e-12))
        return 2.0 * atan2(kt_vec3_norm(v), fabs(d.w)); /* a half turn about a perpendicular */
    tw = kt_quat_scale(tw, 1.0 / n);
    return kt_quat_angle_between(tw, d);
}

kt_status kt_pipeline_accuracy_measure(const char *dir, kt_pipeline_accuracy *out)
{
    char path[KT_PATH_MAX];
    kt_motion *truth = NULL, *solved = NULL;
    kt_markerset *ms = NULL;
    kt_marker_tracks *tracks = NULL;
    kt_status s = kt_bvh_read((kt_pipeline__join(path, dir, "synth/actor.bvh"), path), NULL, &truth);
    if (s == KT_OK)
        s = kt_bvh_read((kt_pipeline__join(path, dir, "actor.bvh"), path), NULL, &solved);
    if (s == KT_OK)
        s = kt_markerset_read((kt_pipeline__join(path, dir, "synth/markerset.json"), path), &ms);
    if (s == KT_OK)
        s = kt_tracks_read((kt_pipeline__join(path, dir, "tracks"), path), &tracks);
    const kt_skeleton *ts = truth ? truth->skel : NULL, *ss = solved ? solved->skel : NULL;
    size_t frames = 0;
    if (s == KT_OK) {
        frames = truth->frame_count < solved->frame_count ? truth->frame_count : solved->frame_count;
        if (tracks->frame_count < frames)
            frames = tracks->frame_count;
        if (frames == 0 || ts->joint_count != ss->joint_count || ts->joint_count > 64)
            s = kt_fail(KT_ERR_INVALID_ARG, "accuracy: %s: the solve and the truth do not match (%zu vs %zu joints, "
                        "%zu frames)", dir, ss->joint_count, ts->joint_count, frames);
    }
    int map[64];
    for (size_t j = 0; s == KT_OK && j < ts->joint_count && j < 64; ++j)
        if ((map[j] = kt_skeleton_find(ss, ts->joints[j].name)) < 0)
            s = kt_fail(KT_ERR_INVALID_ARG, "accuracy: joint %s missing from the solve", ts->joints[j].name);
    kt_xform *wt = NULL, *ws = NULL;
    double *tag_err = NULL;
    if (s == KT_OK) {
        wt = malloc(ts->joint_count * sizeof *wt);
        ws = malloc(ss->joint_count * sizeof *ws);
        tag_err = malloc(frames * tracks->marker_count * sizeof *tag_err);
        if (!wt || !ws || !tag_err)
            s = kt_fail(KT_ERR_OUT_OF_MEMORY, "accuracy: out of memory");
    }
    static const char *const effectors[] = {"leftHand", "rightHand", "leftFoot", "rightFoot"};
    double ang2 = 0.0, obs2 = 0.0, swing2 = 0.0, eff_sum = 0.0, eff_max = 0.0;
    size_t nang = 0, nobs = 0, neff = 0, ntag = 0;
    /* Which truth joints carry a tag (observed), their axes and per-joint sums. */
    unsigned char observed[64] = {0};
    kt_vec3 axis[64];
    double joint2[64] = {0};
    for (size_t j = 0; s == KT_OK && j < ts->joint_count && j < 64; ++j) {
        axis[j] = kt__bone_axis(ts, j);
        for (size_t t = 0; t < ms->tag_count; ++t)
            if (strcmp(ms->tags[t].bone, ts->joints[j].name) == 0)
                observed[j] = 1;
    }
    for (size_t f = 0; s == KT_OK && f < frames; ++f) {
        kt_fk_run(ts, kt_motion_pose_const(truth, f), wt);
        kt_fk_run(ss, kt_motion_pose_const(solved, f), ws);
        for (size_t j = 0; j < ts->joint_count && j < 64; ++j) {
            kt_quat qt = kt__local_q(ts, wt, j), qs = kt__local_q(ss, ws, (size_t)map[j]);
            double a = kt_quat_angle_between(qt, qs);
            ang2 += a * a;
            ++nang;
            if (!observed[j])
                continue;
            double sw = kt__swing_angle(kt_quat_mul(kt_quat_conj(qt), qs), axis[j]);
            obs2 += a * a;
            swing2 += sw * sw;
            joint2[j] += a * a;
            ++nobs;
        }
        for (size_t e = 0; e < 4; ++e) {
            int jt = kt_skeleton_find(ts, effectors[e]), js = kt_skeleton_find(ss, effectors[e]);
            if (jt < 0 || js < 0)
                continue;
            double d = kt_vec3_norm(kt_vec3_sub(wt[jt].t, ws[js].t));
            eff_sum += d;
            eff_max = d > eff_max ? d : eff_max;
            ++neff;
        }
        for (size_t m = 0; m < tracks->marker_count; ++m) {
            const kt_marker_sample *smp = kt_marker_tracks_at_const(tracks, f, m);
            if (!(smp->flags & KT_SAMPLE_VALID))
                continue;
            for (size_t t = 0; t < ms->tag_count; ++t) {
                if (ms->tags[t].id != tracks->tag_ids[m])
                    continue;
                int b = kt_skeleton_find(ts, ms->tags[t].bone);
                if (b >= 0)
                    tag_err[ntag++] = kt_vec3_norm(kt_vec3_sub(kt_fk_attached(wt, (size_t)b, ms->tags[t].pose).t,
                                                               smp->position));
            }
        }
    }
    if (s == KT_OK) {
        double sum = 0.0;
        for (size_t i = 0; i < ntag; ++i)
            sum += tag_err[i];
        qsort(tag_err, ntag, sizeof *tag_err, kt__cmp);
        memset(out, 0, sizeof *out);
        out->frames = frames;
        out->tag_error_mm = ntag ? 1e3 * sum / (double)ntag : NAN;
        out->tag_error_p95_mm = ntag ? 1e3 * tag_err[(ntag * 95) / 100] : NAN;
        out->joint_all_rms_deg = nang ? sqrt(ang2 / (double)nang) * 180.0 / KT_PI : NAN;
        out->joint_rms_deg = nobs ? sqrt(obs2 / (double)nobs) * 180.0 / KT_PI : NAN;
        out->joint_swing_rms_deg = nobs ? sqrt(swing2 / (double)nobs) * 180.0 / KT_PI : NAN;
        out->worst_joint_rms_deg = 0.0;
        for (size_t j = 0; j < ts->joint_count && j < 64; ++j) {
            double r = sqrt(joint2[j] / (double)frames) * 180.0 / KT_PI;
            if (observed[j])
                KT_LOG_DEBUG("accuracy: %-14s local rotation RMS %.2f deg", ts->joints[j].name, r);
            if (observed[j] && r > out->worst_joint_rms_deg) {
                out->worst_joint_rms_deg = r;
                snprintf(out->worst_joint, sizeof out->worst_joint, "%s", ts->joints[j].name);
            }
        }
        out->effector_mean_cm = neff ? 100.0 * eff_sum / (double)neff : NAN;
        out->effector_max_cm = 100.0 * eff_max;
    }
    free(wt);
    free(ws);
    free(tag_err);
    kt_marker_tracks_destroy(tracks);
    kt_markerset_destroy(ms);
    kt_motion_destroy(solved);
    kt_motion_destroy(truth);
    return s;
}
