/* tests/retarget/test_actor_solve.c: binding and the per-frame actor solve
 * (retarget/actor.h, retarget/actor_solve.h) on synthetic captures of the built-in walk
 * and on OpenSim's gait example (subject01_walk1.trc). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tests/retarget/actor_synth.h"
#include "capture/markerset.h"
#include "datasets/bvh.h"
#include "datasets/sample_markerset.h"
#include "datasets/sample_motion.h"
#include "datasets/trc.h"
#include "tests/kt_test.h"
#include "retarget/actor.h"
#include "retarget/actor_solve.h"
#include "solver/humanoid.h"

#define OPENSIM_DIR KT_SHARED_DATA "/opensim"
#define GAIT_MARKERSET KT_SOURCE_DIR "/data/markersets/opensim_gait.json"
/* Bounds on the measured figures (see opensim_walk). */
#define OPENSIM_UNCALIBRATED_RMS_MEAN 0.025
#define OPENSIM_UNCALIBRATED_RMS_MAX 0.030

KT_TEST(bind_matches_and_reports)
{
    kt_skeleton *skel = NULL;
    kt_markerset *ms = NULL;
    kt_marker_tracks *t = NULL;
    kt_actor_binding *b = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&skel));
    KT_ASSERT_OK(kt_markerset_create("tag36h11", 0.05, &ms));
    kt_markerset_tag_desc d = {3, "hips", 0.0, kt_xform_identity(), 0};
    KT_ASSERT_OK(kt_markerset_add_tag(ms, &d));
    d.id = 4;
    d.bone = "head";
    KT_ASSERT_OK(kt_markerset_add_tag(ms, &d));
    kt_vec3 off = kt_vec3_make(0.1, 0, 0);
    KT_ASSERT_OK(kt_markerset_add_marker(ms, "R.ASIS", "hips", &off));
    KT_ASSERT_OK(kt_markerset_add_marker(ms, "Top.Head", "head", NULL));
    KT_ASSERT_OK(kt_marker_tracks_create(4, 1, 60.0, &t));
    t->tag_ids[0] = 4;
    KT_ASSERT_OK(kt_marker_tracks_set_name(t, 1, "r.asis"));
    KT_ASSERT_OK(kt_marker_tracks_set_name(t, 2, "Extra"));
    KT_ASSERT_OK(kt_marker_tracks_set_name(t, 3, "TOP.HEAD"));
    KT_ASSERT_OK(kt_actor_bind(t, ms, skel, &b));
    KT_ASSERT(b->count == 3);
    KT_ASSERT(b->unmatched_set == 1);    /* tag 3 */
    KT_ASSERT(b->unmatched_tracks == 1); /* Extra */
    KT_ASSERT(b->missing_offsets == 1);  /* Top.Head */
    KT_ASSERT(b->items[0].is_tag && b->items[0].track == 0 && b->items[0].joint == KT_HUMANOID_HEAD);
    KT_ASSERT(!b->items[1].is_tag && b->items[1].track == 1);
    KT_ASSERT_NEAR(b->items[1].local.t.x, 0.1, 1e-15);
    KT_ASSERT(b->items[2].track == 3 && !b->items[2].has_offset);
    kt_actor_binding_destroy(b);
    b = NULL;

    /* Nothing in common: a clear error naming both sides. */
    t->tag_ids[0] = 99;
    KT_ASSERT_OK(kt_marker_tracks_set_name(t, 1, "X1"));
    KT_ASSERT_OK(kt_marker_tracks_set_name(t, 3, "X3"));
    KT_ASSERT_STATUS(KT_ERR_NOT_FOUND, kt_actor_bind(t, ms, skel, &b));
    KT_ASSERT(b == NULL);
    KT_ASSERT(strstr(kt_status_detail(), "tag 3") != NULL);
    /* An unknown bone is an argument error. */
    KT_ASSERT_OK(kt_markerset_add_marker(ms, "Nose", "snout", &off));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_actor_bind(t, ms, skel, &b));
    KT_ASSERT(strstr(kt_status_detail(), "snout") != NULL);
    kt_marker_tracks_destroy(t);
    kt_markerset_destroy(ms);
    kt_skeleton_destroy(skel);
}

typedef struct walk_case {
    kt_skeleton *skel;
    kt_motion *truth;
    kt_markerset *ms;
} walk_case;

static int walk_setup(walk_case *c, double seconds)
{
    memset(c, 0, sizeof *c);
    if (kt_humanoid_create(&c->skel) != KT_OK)
        return 0;
    if (kt_sample_motion_create(KT_SAMPLE_WALK, c->skel, 60.0, seconds, &c->truth) != KT_OK)
        return 0;
    return kt_sample_markerset_create(c->skel, &c->ms) == KT_OK;
}

static void walk_teardown(walk_case *c)
{
    kt_motion_destroy(c->truth);
    kt_markerset_destroy(c->ms);
    kt_skeleton_destroy(c->skel);
}

KT_TEST(walk_exact)
{
    walk_case c;
    KT_ASSERT(walk_setup(&c, 2.0));
    kt_marker_tracks *t = NULL;
    kt_actor_binding *b = NULL;
    kt_motion *m = NULL;
    KT_ASSERT_OK(synth_tracks(c.truth, c.ms, NULL, &t, NULL));
    KT_ASSERT_OK(kt_actor_bind(t, c.ms, c.skel, &b));
    KT_ASSERT(b->count == KT_SAMPLE_MARKERSET_TAG_COUNT && b->unmatched_set == 0 && b->unmatched_tracks == 0);
    kt_actor_frame_report *rep = calloc(t->frame_count, sizeof *rep);
    kt_actor_solve_summary sum;
    KT_ASSERT_OK(kt_actor_solve_clip(c.skel, b, t, NULL, &m, rep, &sum));
    double jmean, jmax;
    synth_joint_errors(m, c.truth, &jmean, &jmax);
    printf("walk exact: %zu frames in %.3f s (%.2f ms/frame); marker RMS mean %.3g mm, max %.3g mm; "
           "marker max %.3g mm (%s); joints mean %.3g mm, max %.3g mm; converged %zu/%zu\n",
           sum.frames, sum.seconds, 1e3 * sum.seconds / (double)sum.frames, 1e3 * sum.rms_mean, 1e3 * sum.rms_max,
           1e3 * sum.marker_max, sum.worst_name, 1e3 * jmean, 1e3 * jmax, sum.converged, sum.solved);
    KT_ASSERT(sum.solved == t->frame_count);
    /* Exact data: the only bias is the weak natural-pose and prior terms. */
    KT_ASSERT(sum.rms_max < 1e-3);
    KT_ASSERT(jmax < 2e-3);
    KT_ASSERT(rep[10].used == KT_SAMPLE_MARKERSET_TAG_COUNT && rep[10].orientations == KT_SAMPLE_MARKERSET_TAG_COUNT);
    KT_ASSERT(sum.converged >= sum.solved * 9 / 10);

    /* The clip round-trips through BVH (the caller's output path). */
    char path[512];
    snprintf(path, sizeof path, "%s/actor_walk.bvh", KT_TEST_TMP);
    KT_ASSERT_OK(kt_bvh_write(path, m, NULL));
    kt_motion *back = NULL;
    KT_ASSERT_OK(kt_bvh_read(path, NULL, &back));
    KT_ASSERT(back->frame_count == m->frame_count);
    kt_motion_destroy(back);
    free(rep);
    kt_motion_destroy(m);
    kt_actor_binding_destroy(b);
    kt_marker_tracks_destroy(t);
    walk_teardown(&c);
}

/* 2 mm / 1 deg noise, 10 % missing, 1 % outliers of 20 cm; with and without IRLS. */
KT_TEST(walk_noisy_robust)
{
    walk_case c;
    KT_ASSERT(walk_setup(&c, 3.0));
    synth_noise nz = {0.002, 1.0 * KT_PI / 180.0, 0.10, 0.01, 0.20, 0, 7};
    kt_marker_tracks *t = NULL;
    kt_actor_binding *b = NULL;
    unsigned char *mask = NULL;
    KT_ASSERT_OK(synth_tracks(c.truth, c.ms, &nz, &t, &mask));
    size_t nout = 0;
    for (size_t i = 0; i < t->frame_count * t->marker_count; ++i)
        nout += mask[i];
    KT_ASSERT_OK(kt_actor_bind(t, c.ms, c.skel, &b));
    double jmean[2], jmax[2];
    for (int robust = 0; robust < 2; ++robust) {
        kt_actor_solve_options o;
        memset(&o, 0, sizeof o);
        o.robust = robust ? KT_ACTOR_ROBUST_CAUCHY : KT_ACTOR_ROBUST_NONE;
        kt_motion *m = NULL;
        kt_actor_solve_summary sum;
        KT_ASSERT_OK(kt_actor_solve_clip(c.skel, b, t, &o, &m, NULL, &sum));
        synth_joint_errors(m, c.truth, &jmean[robust], &jmax[robust]);
        printf("walk noisy (%zu outliers) %s: %.3f s; marker RMS mean %.2f mm, max %.2f mm; joints mean %.2f mm, "
               "max %.2f mm; converged %zu/%zu\n",
               nout, robust ? "Cauchy IRLS" : "plain LS", sum.seconds, 1e3 * sum.rms_mean, 1e3 * sum.rms_max,
               1e3 * jmean[robust], 1e3 * jmax[robust], sum.converged, sum.solved);
        KT_ASSERT(sum.solved == t->frame_count);
        kt_motion_destroy(m);
    }
    KT_ASSERT(nout > 0);
    /* Robust: the outliers leave the pose at the noise level (2 mm markers, 36 of them). */
    KT_ASSERT(jmean[1] < 0.005);
    KT_ASSERT(jmax[1] < 0.025);
    /* ... and clearly better than plain least squares, which the outliers pull. */
    KT_ASSERT(jmax[1] < 0.5 * jmax[0]);
    free(mask);
    kt_actor_binding_destroy(b);
    kt_marker_tracks_destroy(t);
    walk_teardown(&c);
}

/* OpenSim's gait example (subject01_walk1.trc: 41 markers, mm, 60 Hz, X forward, Y up,
 * Z right) with data/markersets/opensim_gait.json on the template at 1.80 m (the static
 * trial's Top.Head marker is 1.815 m above the floor). The markerset's offsets were read
 * off subject01_static.trc (the mean of its first 60 frames, a near T-pose) relative to
 * joint centres estimated there: hip joints by Bell et al. 1990 from the ASIS markers
 * (14 % of the ASIS width medial, 30 % distal, 22 % posterior), knees and ankles midway
 * between the lateral and medial markers, wrists between the wrist markers, elbows 2 cm
 * below the lateral epicondyle marker, shoulders 4 cm below the acromion, the trunk by
 * the template's proportions. Uncalibrated: the template's segment lengths are not the
 * subject's, which the calibration test (test_actor_calibrate) addresses. */
KT_TEST(opensim_walk)
{
    kt_marker_tracks *t = NULL;
    kt_trc_info info;
    KT_ASSERT_OK(kt_trc_read(OPENSIM_DIR "/subject01_walk1.trc", &t, &info));
    KT_ASSERT(info.units == KT_TRC_MILLIMETRES && info.data_rate == 60.0);
    kt_trc_info_release(&info);
    kt_actor_tracks_transform(t, kt_actor_opensim_to_kinetag());
    kt_markerset *ms = NULL;
    kt_skeleton *skel = NULL;
    kt_actor_binding *b = NULL;
    kt_motion *m = NULL;
    KT_ASSERT_OK(kt_markerset_read(GAIT_MARKERSET, &ms));
    KT_ASSERT_OK(kt_humanoid_create_scaled(1.80, NULL, &skel));
    KT_ASSERT_OK(kt_actor_bind(t, ms, skel, &b));
    printf("opensim walk: %zu markers bound, %zu markerset entries without a track (static-only), %zu tracks unbound\n",
           b->count, b->unmatched_set, b->unmatched_tracks);
    KT_ASSERT(b->count == 41 && b->unmatched_tracks == 0);
    kt_actor_frame_report *rep = calloc(t->frame_count, sizeof *rep);
    kt_actor_solve_summary sum;
    KT_ASSERT_OK(kt_actor_solve_clip(skel, b, t, NULL, &m, rep, &sum));
    printf("opensim walk (uncalibrated): %zu frames in %.3f s; marker RMS mean %.1f mm, max %.1f mm; marker max %.1f "
           "mm (%s, frame %zu); converged %zu/%zu\n",
           sum.frames, sum.seconds, 1e3 * sum.rms_mean, 1e3 * sum.rms_max, 1e3 * sum.marker_max, sum.worst_name,
           sum.worst_frame, sum.converged, sum.solved);
    for (size_t f = 0; f < t->frame_count; f += 30)
        printf("  frame %3zu: RMS %.1f mm, max %.1f mm (%s), %zu used, %zu downweighted, converged %d\n", f,
               1e3 * rep[f].marker_rms, 1e3 * rep[f].marker_max, rep[f].worst_name, rep[f].used, rep[f].downweighted,
               rep[f].converged);
    KT_ASSERT(sum.solved == t->frame_count);
    KT_ASSERT(sum.rms_mean < OPENSIM_UNCALIBRATED_RMS_MEAN);
    KT_ASSERT(sum.rms_max < OPENSIM_UNCALIBRATED_RMS_MAX);
    char path[512];
    snprintf(path, sizeof path, "%s/opensim_walk1.bvh", KT_TEST_TMP);
    KT_ASSERT_OK(kt_bvh_write(path, m, NULL));
    free(rep);
    kt_motion_destroy(m);
    kt_actor_binding_destroy(b);
    kt_skeleton_destroy(skel);
    kt_markerset_destroy(ms);
    kt_marker_tracks_destroy(t);
}

KT_TEST_MAIN(bind_matches_and_reports, walk_exact, walk_noisy_robust, opensim_walk)
