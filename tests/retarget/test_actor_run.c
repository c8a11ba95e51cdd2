/* tests/retarget/test_actor_run.c: the actor stage in one call (retarget/actor_run.h)
 * and input frames (retarget/actor_axes.h) on OpenSim's gait example: calibrate on
 * subject01_static.trc (optionally with the first part of subject01_walk1.trc), then
 * solve subject01_walk1.trc on the calibrated actor. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/markerset.h"
#include "datasets/bvh.h"
#include "retarget/actor.h"
#include "retarget/actor_axes.h"
#include "retarget/actor_run.h"
#include "tests/kt_test.h"

#define OPENSIM_DIR KT_SHARED_DATA "/opensim"
#define GAIT_MARKERSET KT_SOURCE_DIR "/data/markersets/opensim_gait.json"

KT_TEST(axes_named_and_detected)
{
    kt_marker_tracks *t = NULL, *k = NULL;
    kt_markerset *ms = NULL;
    KT_ASSERT_OK(kt_actor_tracks_load(OPENSIM_DIR "/subject01_walk1.trc", &t));
    KT_ASSERT_OK(kt_markerset_read(GAIT_MARKERSET, &ms));
    kt_xform x, named;
    kt_actor_axes a = KT_ACTOR_AXES_KINETAG;
    KT_ASSERT_OK(kt_actor_axes_detect(t, ms, &x, &a));
    KT_ASSERT(a == KT_ACTOR_AXES_OPENSIM);
    KT_ASSERT_OK(kt_actor_axes_xform(KT_ACTOR_AXES_OPENSIM, &named));
    KT_ASSERT_QUAT_NEAR(named.q, kt_actor_opensim_to_kinetag().q, 1e-12);
    /* Into kinetag's frame, then into a Z-up lab: each is detected. */
    KT_ASSERT_OK(kt_actor_tracks_clone(t, &k));
    kt_actor_tracks_transform(k, x);
    KT_ASSERT_OK(kt_actor_axes_detect(k, ms, &x, &a));
    KT_ASSERT(a == KT_ACTOR_AXES_KINETAG);
    KT_ASSERT_OK(kt_actor_axes_xform(KT_ACTOR_AXES_Z_UP, &named));
    kt_actor_tracks_transform(k, kt_xform_inverse(named));
    KT_ASSERT_OK(kt_actor_axes_detect(k, ms, &x, &a));
    KT_ASSERT(a == KT_ACTOR_AXES_Z_UP);
    /* Z-up: up is file +Z. */
    kt_vec3 up = kt_xform_point(kt_xform_inverse(named), kt_vec3_make(0, 1, 0));
    KT_ASSERT_NEAR(up.z, 1.0, 1e-12);
    kt_actor_axes p;
    KT_ASSERT_OK(kt_actor_axes_parse("OpenSim", &p));
    KT_ASSERT(p == KT_ACTOR_AXES_OPENSIM);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_actor_axes_parse("y-down", &p));
    /* A markerset with nothing on the head: not detectable, a clear error. */
    kt_markerset *legs = NULL;
    KT_ASSERT_OK(kt_markerset_create("tag36h11", 0.05, &legs));
    kt_vec3 o = kt_vec3_zero();
    KT_ASSERT_OK(kt_markerset_add_marker(legs, "R.Heel", "rightFoot", &o));
    KT_ASSERT_STATUS(KT_ERR_NOT_FOUND, kt_actor_axes_detect(t, legs, &x, &a));
    KT_ASSERT(strstr(kt_status_detail(), "head") != NULL);
    kt_markerset_destroy(legs);
    kt_markerset_destroy(ms);
    kt_marker_tracks_destroy(k);
    kt_marker_tracks_destroy(t);
}

/* The static trial's frames [0, n_static) by `stride`, then the walk's first n_walk
 * frames, as one set of tracks over the static trial's markers (the walk lacks the
 * static-only knee and ankle markers: invalid there). */
static kt_marker_tracks *merge_trials(const kt_marker_tracks *st, size_t stride, const kt_marker_tracks *walk,
                                      size_t n_walk)
{
    size_t ns = (st->frame_count + stride - 1) / stride;
    kt_marker_tracks *t = NULL;
    if (kt_marker_tracks_create(st->marker_count, ns + n_walk, st->frame_rate, &t) != KT_OK)
        return NULL;
    memcpy(t->names, st->names, st->marker_count * sizeof *t->names);
    memcpy(t->tag_ids, st->tag_ids, st->marker_count * sizeof *t->tag_ids);
    for (size_t f = 0; f < ns; ++f)
        for (size_t m = 0; m < st->marker_count; ++m)
            *kt_marker_tracks_at(t, f, m) = *kt_marker_tracks_at_const(st, f * stride, m);
    for (size_t m = 0; m < st->marker_count; ++m) {
        int w = kt_marker_tracks_find(walk, st->names[m]);
        if (w < 0)
            continue;
        for (size_t f = 0; f < n_walk && f < walk->frame_count; ++f)
            *kt_marker_tracks_at(t, ns + f, m) = *kt_marker_tracks_at_const(walk, f, (size_t)w);
    }
    return t;
}

static void print_result(const char *label, const kt_actor_result *r)
{
    printf("%s: %zu frames; per-frame marker RMS mean %.1f mm, max %.1f mm; marker max %.1f mm (%s, frame %zu); "
           "converged %zu/%zu; %.2f s\n",
           label, r->summary.frames, 1e3 * r->summary.rms_mean, 1e3 * r->summary.rms_max, 1e3 * r->summary.marker_max,
           r->summary.worst_name, r->summary.worst_frame, r->summary.converged, r->summary.solved, r->summary.seconds);
    if (r->calibrated) {
        const kt_actor_calibration *c = &r->calibration;
        printf("%s: calibration over %zu frames, %zu samples: RMS %.1f -> %.1f mm, max %.1f -> %.1f mm; %d iterations "
               "(%s), %.2f s\n",
               label, c->frames, c->observations, 1e3 * c->rms_before, 1e3 * c->rms_after, 1e3 * c->max_before,
               1e3 * c->max_after, c->iterations, c->converged ? "converged" : c->message, c->seconds);
        printf("%s: scales", label);
        for (size_t j = 0; j < KT_HUMANOID_BONE_COUNT; ++j)
            if (c->segment_scale[j] != 1.0)
                printf(" %s %.3f", r->skeleton->joints[j].name, c->segment_scale[j]);
        printf("\n");
    }
}

/* Measured bounds (see the report): the template at 1.80 m with the markerset as read off
 * the static trial; after calibration. */
#define OPENSIM_TEMPLATE_RMS_MEAN 0.022 /* measured 20.1 mm */
#define OPENSIM_TEMPLATE_RMS_MAX 0.024  /* measured 21.3 mm */
#define OPENSIM_CAL_RMS_MEAN 0.017      /* static only: measured 14.9-15.0 mm (OpenSim's tutorial: 10-20 mm) */
#define OPENSIM_CAL_RMS_MAX 0.019       /* measured 16.5 mm; run to run (Ceres threads) up to 17.5 */
#define OPENSIM_CAL_MARKER_MAX 0.074    /* measured 69.7-70.7 mm (OpenSim's aim: < 40 mm; missed) */
/* Static + walk window, with the solve's joint limits and natural pose in the window
 * problem (actor_calibrate.h); before that the solve gave 15.3 / 19.0 / 81.3 mm. */
#define OPENSIM_WALK_RMS_MEAN 0.0055    /* measured 4.3 mm */
#define OPENSIM_WALK_RMS_MAX 0.008      /* measured 6.7 mm */
#define OPENSIM_WALK_MARKER_MAX 0.04    /* measured 34.7 mm (OpenSim's aim: < 40 mm; met) */

KT_TEST(opensim_static_then_walk)
{
    kt_marker_tracks *walk = NULL, *st = NULL, *both = NULL;
    kt_markerset *ms = NULL;
    KT_ASSERT_OK(kt_actor_tracks_load(OPENSIM_DIR "/subject01_walk1.trc", &walk));
    KT_ASSERT_OK(kt_actor_tracks_load(OPENSIM_DIR "/subject01_static.trc", &st));
    KT_ASSERT_OK(kt_markerset_read(GAIT_MARKERSET, &ms));

    kt_actor_run_options o;
    memset(&o, 0, sizeof o);
    o.calibrate.height = 1.80;
    o.no_calibration = 1;
    kt_actor_result r0, r1, r2;
    KT_ASSERT_OK(kt_actor_run(walk, ms, &o, &r0));
    KT_ASSERT(r0.axes == KT_ACTOR_AXES_OPENSIM && !r0.calibrated);
    print_result("template", &r0);

    /* Static alone: one pose, so a segment's length and the offsets of its markers along
     * it trade freely; the offsets (read off this trial by joint-centre rules) keep a
     * strong prior (5 mm), the scales a weak one (0.2), so the lengths take up the misfit. */
    o.no_calibration = 0;
    o.calibration = st;
    o.calibrate.symmetric = 1;
    o.calibrate.max_frames = 10;
    o.calibrate.offset_sigma = 0.005;
    KT_ASSERT_OK(kt_actor_run(walk, ms, &o, &r1));
    print_result("static", &r1);

    /* Static + the first 60 walk frames (1 s, one stride): the walk's knee and hip
     * flexion separate lengths from offsets along the thigh and shank. */
    KT_ASSERT((both = merge_trials(st, 30, walk, 60)) != NULL);
    o.calibration = both;
    o.calibrate.max_frames = 0;
    {
        static size_t frames[80];
        size_t n = 0;
        for (size_t f = 0; f < both->frame_count; ++f)
            if (f < 10 || (f - 10) % 4 == 0)
                frames[n++] = f;
        o.calibrate.frames = frames;
        o.calibrate.frame_count = n;
    }
    o.calibrate.offset_sigma = 0.02;
    o.calibrate.max_iterations = 50;
    KT_ASSERT_OK(kt_actor_run(walk, ms, &o, &r2));
    print_result("static+walk[0,60)", &r2);

    KT_ASSERT(r0.summary.solved == walk->frame_count && r2.summary.solved == walk->frame_count);
    KT_ASSERT(r0.summary.rms_mean < OPENSIM_TEMPLATE_RMS_MEAN);
    KT_ASSERT(r0.summary.rms_max < OPENSIM_TEMPLATE_RMS_MAX);
    KT_ASSERT(r1.summary.rms_mean < OPENSIM_CAL_RMS_MEAN);
    KT_ASSERT(r1.summary.rms_max < OPENSIM_CAL_RMS_MAX);
    KT_ASSERT(r1.summary.marker_max < OPENSIM_CAL_MARKER_MAX);
    if (r1.summary.marker_max >= 0.04)
        printf("static: AIM MISSED: marker max %.1f mm over OpenSim's 40 mm\n", 1e3 * r1.summary.marker_max);
    /* Static + walk: the window fit carries over to the whole walk. */
    KT_ASSERT(r2.calibration.rms_after < 0.5 * r2.calibration.rms_before);
    KT_ASSERT(r2.summary.rms_mean < OPENSIM_WALK_RMS_MEAN);
    KT_ASSERT(r2.summary.rms_max < OPENSIM_WALK_RMS_MAX);
    KT_ASSERT(r2.summary.marker_max < OPENSIM_WALK_MARKER_MAX);

    char path[512];
    snprintf(path, sizeof path, "%s/opensim_walk1_calibrated.bvh", KT_TEST_TMP);
    KT_ASSERT_OK(kt_bvh_write(path, r1.motion, NULL));
    snprintf(path, sizeof path, "%s/opensim_calibrated_markerset.json", KT_TEST_TMP);
    KT_ASSERT_OK(kt_markerset_write(r1.markerset, path));
    kt_actor_result_release(&r0);
    kt_actor_result_release(&r1);
    kt_actor_result_release(&r2);
    kt_marker_tracks_destroy(both);
    kt_marker_tracks_destroy(st);
    kt_marker_tracks_destroy(walk);
    kt_markerset_destroy(ms);
}

KT_TEST_MAIN(axes_named_and_detected, opensim_static_then_walk)
