/* tests/retarget/test_actor_calibrate.c: actor calibration (retarget/actor_calibrate.h)
 * on synthetic captures of an actor whose segments differ from the template by up to
 * +-15 % (fixed seed) wearing tags up to 3 cm / 15 deg off the markerset's nominal
 * poses, over the built-in walk and wave; then OpenSim's static trial. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/markerset.h"
#include "datasets/sample_markerset.h"
#include "datasets/sample_motion.h"
#include "datasets/trc.h"
#include "retarget/actor.h"
#include "retarget/actor_calibrate.h"
#include "retarget/actor_solve.h"
#include "solver/humanoid.h"
#include "tests/kt_test.h"
#include "tests/retarget/actor_synth.h"

#define OPENSIM_DIR KT_SHARED_DATA "/opensim"
#define GAIT_MARKERSET KT_SOURCE_DIR "/data/markersets/opensim_gait.json"

/* The aims of the brief: lengths within 1 cm, tags within 1 cm and 5 deg. */
#define AIM_LENGTH 0.01
#define AIM_OFFSET 0.01
#define AIM_ANGLE (5.0 * KT_PI / 180.0)

/* Tracks of a then b, one after the other (same markers). */
static kt_marker_tracks *concat_tracks(const kt_marker_tracks *a, const kt_marker_tracks *b)
{
    kt_marker_tracks *t = NULL;
    if (kt_marker_tracks_create(a->marker_count, a->frame_count + b->frame_count, a->frame_rate, &t) != KT_OK)
        return NULL;
    memcpy(t->names, a->names, a->marker_count * sizeof *t->names);
    memcpy(t->tag_ids, a->tag_ids, a->marker_count * sizeof *t->tag_ids);
    memcpy(t->samples, a->samples, a->frame_count * a->marker_count * sizeof *t->samples);
    memcpy(t->samples + a->frame_count * a->marker_count, b->samples,
           b->frame_count * b->marker_count * sizeof *t->samples);
    return t;
}

/* Named markers at the tags' positions (the position-only variant of a tag set). */
static kt_markerset *tags_as_markers(const kt_markerset *ms)
{
    kt_markerset *m = NULL;
    if (kt_markerset_create(ms->family, ms->tag_size, &m) != KT_OK)
        return NULL;
    for (size_t i = 0; i < ms->tag_count; ++i) {
        char name[32];
        snprintf(name, sizeof name, "m%d", ms->tags[i].id);
        kt_markerset_add_marker(m, name, ms->tags[i].bone, &ms->tags[i].pose.t);
    }
    return m;
}

static void run_case(int *kt__failed, const char *label, double noise, int position_only, int symmetric)
{
    /* The sample walk solves each leg for its planned foot path and refuses proportions
     * that push a foot past its limits; draws that it refuses are redrawn (same seed
     * sequence, so the actor is fixed). */
    kt_rng rng = kt_rng_make(20240501);
    double scale[KT_HUMANOID_BONE_COUNT];
    kt_skeleton *tmpl = NULL, *actor = NULL, *est = NULL;
    kt_markerset *nominal = NULL, *truth = NULL, *cal = NULL, *given = NULL, *true_set = NULL;
    kt_motion *walk = NULL, *wave = NULL;
    int draws = 0;
    while (!walk || !wave) {
        KT_ASSERT(draws++ < 100);
        kt_motion_destroy(walk);
        kt_motion_destroy(wave);
        walk = wave = NULL;
        kt_skeleton_destroy(actor);
        actor = NULL;
        for (size_t i = 0; i < KT_HUMANOID_BONE_COUNT; ++i)
            scale[i] = kt_rng_range(&rng, 0.85, 1.15);
        if (symmetric)
            for (size_t i = 0; i < KT_HUMANOID_BONE_COUNT; ++i)
                scale[i] = scale[kt_humanoid_bone_mirror(i) < (int)i ? (size_t)kt_humanoid_bone_mirror(i) : i];
        KT_ASSERT_OK(kt_humanoid_create_scaled(KT_HUMANOID_DEFAULT_HEIGHT, scale, &actor));
        if (kt_sample_motion_create(KT_SAMPLE_WALK, actor, 30.0, 2.0, &walk) != KT_OK)
            continue;
        if (kt_sample_motion_create(KT_SAMPLE_WAVE, actor, 30.0, 4.0, &wave) != KT_OK)
            continue;
    }
    double smin = 2.0, smax = 0.0;
    for (size_t i = 0; i < KT_HUMANOID_BONE_COUNT; ++i)
        smin = fmin(smin, scale[i]), smax = fmax(smax, scale[i]);
    printf("%s: actor drawn in %d tries, segment scales %.3f .. %.3f\n", label, draws, smin, smax);
    KT_ASSERT_OK(kt_humanoid_create(&tmpl));
    KT_ASSERT_OK(kt_sample_markerset_create(tmpl, &nominal));
    KT_ASSERT_OK(kt_markerset_clone(nominal, &truth));
    for (size_t i = 0; i < truth->tag_count; ++i) {
        kt_xform *p = &truth->tags[i].pose;
        p->t = kt_vec3_madd(p->t, kt_rng_unit_vec3(&rng), 0.03 * kt_rng_uniform(&rng));
        p->q = kt_quat_normalize(kt_quat_mul(
            p->q, kt_quat_from_axis_angle(kt_rng_unit_vec3(&rng), 15.0 * KT_PI / 180.0 * kt_rng_uniform(&rng))));
    }
    synth_noise nz = {noise, noise > 0 ? 1.0 * KT_PI / 180.0 : 0.0, 0.0, 0.0, 0.0, position_only, 11};
    kt_marker_tracks *ta = NULL, *tb = NULL, *t = NULL;
    KT_ASSERT_OK(synth_tracks(walk, truth, &nz, &ta, NULL));
    nz.seed = 12;
    KT_ASSERT_OK(synth_tracks(wave, truth, &nz, &tb, NULL));
    KT_ASSERT((t = concat_tracks(ta, tb)) != NULL);
    given = position_only ? tags_as_markers(nominal) : nominal;
    true_set = position_only ? tags_as_markers(truth) : truth;
    KT_ASSERT(given && true_set);

    kt_actor_calibrate_options o;
    memset(&o, 0, sizeof o);
    o.max_frames = 30;
    o.symmetric = symmetric;
    kt_actor_calibration rep;
    KT_ASSERT_OK(kt_actor_calibrate(t, given, &o, &cal, &est, &rep));

    /* Segment length errors: every rest offset of a child joint, estimated vs true. */
    double len_err = 0.0, len_before = 0.0;
    size_t worst_len = 0;
    for (size_t j = 1; j < actor->joint_count; ++j) {
        double lt = kt_vec3_norm(actor->joints[j].rest.t), le = kt_vec3_norm(est->joints[j].rest.t);
        double l0 = kt_vec3_norm(tmpl->joints[j].rest.t);
        if (fabs(le - lt) > len_err)
            len_err = fabs(le - lt), worst_len = j;
        if (fabs(l0 - lt) > len_before)
            len_before = fabs(l0 - lt);
    }
    double off_err = 0.0, ang_err = 0.0, off_before = 0.0, ang_before = 0.0;
    size_t n = position_only ? cal->marker_count : cal->tag_count;
    for (size_t i = 0; i < n; ++i) {
        if (position_only) {
            double e = kt_vec3_norm(kt_vec3_sub(cal->markers[i].offset, true_set->markers[i].offset));
            double e0 = kt_vec3_norm(kt_vec3_sub(given->markers[i].offset, true_set->markers[i].offset));
            off_err = fmax(off_err, e), off_before = fmax(off_before, e0);
        } else {
            off_err = fmax(off_err, kt_vec3_norm(kt_vec3_sub(cal->tags[i].pose.t, truth->tags[i].pose.t)));
            ang_err = fmax(ang_err, kt_quat_angle_between(cal->tags[i].pose.q, truth->tags[i].pose.q));
            off_before = fmax(off_before, kt_vec3_norm(kt_vec3_sub(nominal->tags[i].pose.t, truth->tags[i].pose.t)));
            ang_before = fmax(ang_before, kt_quat_angle_between(nominal->tags[i].pose.q, truth->tags[i].pose.q));
        }
    }
    printf("%s: %zu frames, %zu samples; RMS %.2f -> %.2f mm (max %.1f -> %.1f mm), orientation RMS %.2f -> %.2f "
           "deg; %d iterations, %s, Ceres %.2f s, total %.2f s\n",
           label, rep.frames, rep.observations, 1e3 * rep.rms_before, 1e3 * rep.rms_after, 1e3 * rep.max_before,
           1e3 * rep.max_after, rep.orientation_rms_before * 180 / KT_PI, rep.orientation_rms_after * 180 / KT_PI,
           rep.iterations, rep.converged ? "converged" : rep.message, rep.solve_seconds, rep.seconds);
    printf("%s: max length error %.2f mm (%s; template %.1f mm); max offset error %.2f mm (nominal %.1f mm); "
           "max tag angle error %.2f deg (nominal %.1f deg)\n",
           label, 1e3 * len_err, actor->joints[worst_len].name, 1e3 * len_before, 1e3 * off_err, 1e3 * off_before,
           ang_err * 180 / KT_PI, ang_before * 180 / KT_PI);
    KT_ASSERT(rep.rms_after < rep.rms_before);
    KT_ASSERT_MSG(len_err < AIM_LENGTH, "%s: length error %.2f mm over the 10 mm aim", label, 1e3 * len_err);
    KT_ASSERT_MSG(off_err < AIM_OFFSET, "%s: offset error %.2f mm over the 10 mm aim", label, 1e3 * off_err);
    KT_ASSERT_MSG(ang_err < AIM_ANGLE, "%s: angle error %.2f deg over the 5 deg aim", label, ang_err * 180 / KT_PI);

    /* The calibrated set writes and reads back. */
    char path[512];
    snprintf(path, sizeof path, "%s/calibrated_%s.json", KT_TEST_TMP, position_only ? "markers" : "tags");
    KT_ASSERT_OK(kt_markerset_write(cal, path));
    kt_markerset *back = NULL;
    KT_ASSERT_OK(kt_markerset_read(path, &back));
    KT_ASSERT(back->tag_count == cal->tag_count && back->marker_count == cal->marker_count);
    kt_markerset_destroy(back);

    kt_marker_tracks_destroy(ta);
    kt_marker_tracks_destroy(tb);
    kt_marker_tracks_destroy(t);
    if (position_only) {
        kt_markerset_destroy(given);
        kt_markerset_destroy(true_set);
    }
    kt_markerset_destroy(cal);
    kt_markerset_destroy(nominal);
    kt_markerset_destroy(truth);
    kt_motion_destroy(walk);
    kt_motion_destroy(wave);
    kt_skeleton_destroy(est);
    kt_skeleton_destroy(actor);
    kt_skeleton_destroy(tmpl);
}

KT_TEST(calibrate_tags_exact) { run_case(kt__failed, "tags exact", 0.0, 0, 0); }
KT_TEST(calibrate_tags_noisy) { run_case(kt__failed, "tags 2 mm / 1 deg", 0.002, 0, 0); }
KT_TEST(calibrate_markers_noisy) { run_case(kt__failed, "position-only 2 mm", 0.002, 1, 0); }

KT_TEST_MAIN(calibrate_tags_exact, calibrate_tags_noisy, calibrate_markers_noisy)
