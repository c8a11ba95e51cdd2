/* tests/retarget/actor_synth.h: synthetic captures for the actor tests: tracks made by
 * forward kinematics from a clip and a markerset, with optional noise, dropouts and
 * outliers (fixed seeds). Header-only, included by the tests of retarget/actor*. */
#ifndef KT_TESTS_RETARGET_ACTOR_SYNTH_H
#define KT_TESTS_RETARGET_ACTOR_SYNTH_H

#include <math.h>
#include <stdlib.h>

#include "capture/markerset.h"
#include "capture/tracks.h"
#include "solver/fk.h"
#include "solver/motion.h"
#include "solver/random.h"

typedef struct synth_noise {
    double position_sigma;  /* m per axis */
    double angle_rms;       /* rad, RMS rotation angle of the orientation noise */
    double missing;         /* fraction of samples dropped */
    double outliers;        /* fraction of samples displaced by outlier_distance */
    double outlier_distance;
    int position_only;      /* named markers "m<id>" without orientation instead of tags */
    uint64_t seed;
} synth_noise;

/* Tracks of `truth` (tags on the true actor) over `motion`; the markers are tags with
 * tag_ids set, or named "m<id>" when position_only. *outlier_mask (optional,
 * [frames * markers], malloc'd) marks the outlier samples. */
static inline kt_status synth_tracks(const kt_motion *motion, const kt_markerset *truth, const synth_noise *nz,
                              kt_marker_tracks **out, unsigned char **outlier_mask)
{
    const kt_skeleton *skel = motion->skel;
    kt_marker_tracks *t = NULL;
    kt_status st = kt_marker_tracks_create(truth->tag_count, motion->frame_count, motion->frame_rate, &t);
    if (st != KT_OK)
        return st;
    kt_xform *world = malloc(skel->joint_count * sizeof *world);
    unsigned char *mask = calloc(truth->tag_count * motion->frame_count + 1, 1);
    kt_rng rng = kt_rng_make(nz ? nz->seed : 1);
    for (size_t i = 0; i < truth->tag_count; ++i) {
        char name[32];
        snprintf(name, sizeof name, nz && nz->position_only ? "m%d" : "tag%d", truth->tags[i].id);
        kt_marker_tracks_set_name(t, i, name);
        t->tag_ids[i] = (nz && nz->position_only) ? -1 : truth->tags[i].id;
    }
    for (size_t f = 0; f < motion->frame_count; ++f) {
        kt_fk_run(skel, kt_motion_pose_const(motion, f), world);
        for (size_t i = 0; i < truth->tag_count; ++i) {
            const int j = kt_skeleton_find(skel, truth->tags[i].bone);
            kt_xform w = kt_fk_attached(world, (size_t)j, truth->tags[i].pose);
            kt_marker_sample *s = kt_marker_tracks_at(t, f, i);
            s->confidence = 1.0f;
            s->std_dev = 0.0f;
            s->flags = KT_SAMPLE_VALID | ((nz && nz->position_only) ? 0u : KT_SAMPLE_HAS_ORIENTATION);
            s->position = w.t;
            s->orientation = (nz && nz->position_only) ? kt_quat_identity() : w.q;
            if (!nz)
                continue;
            if (nz->position_sigma > 0.0) {
                s->position.x += nz->position_sigma * kt_rng_gaussian(&rng);
                s->position.y += nz->position_sigma * kt_rng_gaussian(&rng);
                s->position.z += nz->position_sigma * kt_rng_gaussian(&rng);
            }
            if (nz->angle_rms > 0.0 && !nz->position_only) {
                const double a = nz->angle_rms / sqrt(3.0);
                kt_vec3 v = kt_vec3_make(a * kt_rng_gaussian(&rng), a * kt_rng_gaussian(&rng),
                                         a * kt_rng_gaussian(&rng));
                s->orientation = kt_quat_normalize(kt_quat_mul(kt_quat_from_rotvec(v), s->orientation));
            }
            if (nz->outliers > 0.0 && kt_rng_uniform(&rng) < nz->outliers) {
                s->position = kt_vec3_madd(s->position, kt_rng_unit_vec3(&rng), nz->outlier_distance);
                mask[f * truth->tag_count + i] = 1;
            }
            if (nz->missing > 0.0 && kt_rng_uniform(&rng) < nz->missing) {
                s->flags = 0;
                s->confidence = 0.0f;
                mask[f * truth->tag_count + i] = 0;
            }
        }
    }
    free(world);
    if (outlier_mask)
        *outlier_mask = mask;
    else
        free(mask);
    *out = t;
    return KT_OK;
}

/* Mean and max distance between the joints of two clips on skeletons with the same
 * joint order (FK per frame). */
static inline void synth_joint_errors(const kt_motion *a, const kt_motion *b, double *mean, double *max)
{
    const size_t nj = a->skel->joint_count;
    kt_xform *wa = malloc(nj * sizeof *wa), *wb = malloc(nj * sizeof *wb);
    double sum = 0.0, mx = 0.0;
    size_t n = 0;
    for (size_t f = 0; f < a->frame_count && f < b->frame_count; ++f) {
        kt_fk_run(a->skel, kt_motion_pose_const(a, f), wa);
        kt_fk_run(b->skel, kt_motion_pose_const(b, f), wb);
        for (size_t j = 0; j < nj; ++j) {
            double d = kt_vec3_norm(kt_vec3_sub(wa[j].t, wb[j].t));
            sum += d;
            n++;
            if (d > mx)
                mx = d;
        }
    }
    free(wa);
    free(wb);
    *mean = n ? sum / (double)n : 0.0;
    *max = mx;
}

#endif
