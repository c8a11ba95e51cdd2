/* tests/retarget/test_effector_keys.c: effector keys (retarget/effector_keys.h): the file
 * format and its errors, the curves, and keys held as hard targets together with the
 * foot contacts (the lecture's hand on the steering wheel). */
#include "datasets/character.h"
#include "datasets/sample_motion.h"
#include "retarget/retarget.h"
#include "solver/fk.h"
#include "solver/humanoid.h"
#include "tests/kt_test.h"
#include "tests/retarget/retarget_test_util.h"

KT_TEST(parse_errors)
{
    kt_effector_keys *k = NULL;
    KT_ASSERT_STATUS(KT_ERR_PARSE,
                     kt_effector_keys_parse("{\"effectors\": [{\"bone\": \"rightHand\",\n \"keys\": [{\"time\": 1, "
                                            "\"position\": [0, 1, 0], \"colour\": 1}]}]}",
                                            "keys.json", &k));
    printf("unknown key: %s\n", kt_status_detail());
    KT_ASSERT(strstr(kt_status_detail(), "keys.json:2:") != NULL);
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_effector_keys_parse("{\"effectors\": [{\"bone\": \"rightPaw\", \"keys\": "
                                                          "[{\"time\": 1, \"position\": [0, 1, 0]}]}]}",
                                                          "keys.json", &k));
    KT_ASSERT(strstr(kt_status_detail(), "rightPaw") != NULL);
    KT_ASSERT_STATUS(KT_ERR_PARSE,
                     kt_effector_keys_parse("{\"effectors\": [{\"bone\": \"leftHand\", \"keys\": [{\"time\": 1, "
                                            "\"position\": [0, 1, 0]},\n{\"time\": 1, \"position\": [0, 1, 0]}]}]}",
                                            "keys.json", &k));
    printf("times: %s\n", kt_status_detail());
    KT_ASSERT(strstr(kt_status_detail(), "keys.json:2:") != NULL);
    KT_ASSERT_STATUS(KT_ERR_PARSE,
                     kt_effector_keys_parse("{\"effectors\": [{\"bone\": \"leftHand\", \"keys\": [{\"time\": 1, "
                                            "\"position\": [0, 1, 0], \"hold\": [2, 1]}]}]}",
                                            "keys.json", &k));
    KT_ASSERT_STATUS(KT_ERR_PARSE,
                     kt_effector_keys_parse("{\"effectors\": [{\"bone\": \"leftHand\", \"keys\": [{\"time\": 1, "
                                            "\"position\": [0, 1, 0], \"orientation\": [0, 0, 0, 1]}, {\"time\": 2, "
                                            "\"position\": [0, 1, 0]}]}]}",
                                            "keys.json", &k));
    KT_ASSERT_STATUS(KT_ERR_IO, kt_effector_keys_read(KT_TEST_TMP "/no/such/keys.json", &k));
    KT_ASSERT(k == NULL);
}

/* The position curve passes through its keys, is C1 at an interior key, and holds
 * widen by half a frame; orientation in degrees is XYZ Euler. */
KT_TEST(curves)
{
    kt_effector_keys *k = NULL;
    KT_ASSERT_OK(kt_effector_keys_parse(
        "{\"effectors\": [{\"bone\": \"leftFoot\", \"blend\": 0.5, \"keys\": ["
        "{\"time\": 0.0, \"position\": [0, 0, 0], \"orientation_deg\": [0, 0, 0]},"
        "{\"time\": 1.0, \"position\": [1, 2, 0], \"orientation_deg\": [0, 90, 0], \"hold\": [1.0, 1.2]},"
        "{\"time\": 3.0, \"position\": [2, 0, 1], \"orientation_deg\": [0, 0, 90]}]}]}",
        "curve.json", &k));
    KT_ASSERT(kt_effector_keys_count(k) == 1 && kt_effector_keys_bone(k, 0) == KT_HUMANOID_LEFT_FOOT);
    kt_effector_sample s, a, b;
    kt_effector_keys_eval(k, 0, 1.0, 0.01, &s);
    KT_ASSERT_VEC3_NEAR(s.position, kt_vec3_make(1, 2, 0), 1e-12);
    KT_ASSERT(s.weight == 1.0 && s.has_orientation);
    KT_ASSERT_QUAT_NEAR(s.orientation, kt_quat_from_axis_angle(kt_vec3_make(0, 1, 0), KT_PI / 2), 1e-12);
    double h = 1e-6;
    kt_effector_keys_eval(k, 0, 1.0 - h, 0.01, &a);
    kt_effector_keys_eval(k, 0, 1.0 + h, 0.01, &b);
    kt_vec3 vl = kt_vec3_scale(kt_vec3_sub(s.position, a.position), 1 / h);
    kt_vec3 vr = kt_vec3_scale(kt_vec3_sub(b.position, s.position), 1 / h);
    KT_ASSERT_VEC3_NEAR(vl, vr, 1e-4);
    kt_effector_keys_eval(k, 0, 3.0, 0.01, &s);
    KT_ASSERT_VEC3_NEAR(s.position, kt_vec3_make(2, 0, 1), 1e-12);
    KT_ASSERT(s.weight == 1.0); /* a key without hold is held at its own frame */
    kt_effector_keys_eval(k, 0, 1.204, 0.01, &s);
    KT_ASSERT(s.weight == 1.0);
    kt_effector_keys_eval(k, 0, 1.45, 0.01, &s);
    KT_ASSERT(s.weight > 0.0 && s.weight < 1.0);
    kt_effector_keys_eval(k, 0, 2.0, 0.01, &s);
    KT_ASSERT(s.weight == 0.0);
    kt_effector_keys_destroy(k);
}

/* Both hands on a steering wheel (a circle in front of the chest) over [1, 2.5] s while
 * the wave plays and the feet stay planted: the keys are reached to 1e-6 m where held,
 * the hands move smoothly elsewhere. */
KT_TEST(steering_wheel)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = NULL;
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WAVE, h, 60.0, 4.0, &src));
    kt_character *c = NULL;
    KT_ASSERT_OK(kt_character_create(KT_CHARACTER_TALL, &c));
    kt_bonemap sm = rt_map_by_name(h), tm = rt_map_by_name(c->skeleton);
    /* the wheel's centre from the target's chest at rest */
    kt_xform *w = malloc(c->skeleton->joint_count * sizeof *w);
    KT_ASSERT(w);
    double *rest = malloc(c->skeleton->param_count * sizeof *rest);
    kt_skeleton_rest_pose(c->skeleton, rest);
    kt_fk_run(c->skeleton, rest, w);
    kt_vec3 centre = kt_vec3_add(w[KT_HUMANOID_UPPER_CHEST].t, kt_vec3_make(0, -0.15, 0.35));
    free(rest);
    free(w);
    char text[4096];
    size_t len = (size_t)snprintf(text, sizeof text, "{\"effectors\": [");
    for (int hand = 0; hand < 2; ++hand) {
        len += (size_t)snprintf(text + len, sizeof text - len, "%s{\"bone\": \"%s\", \"blend\": 0.4, \"keys\": [",
                                hand ? "," : "", hand ? "rightHand" : "leftHand");
        for (int i = 0; i < 4; ++i) {
            double t = 1.0 + 0.5 * i, ang = (hand ? KT_PI : 0.0) + 0.4 * i;
            kt_vec3 p = kt_vec3_add(centre, kt_vec3_make(0.18 * cos(ang), 0.18 * sin(ang), 0));
            len += (size_t)snprintf(text + len, sizeof text - len,
                                    "%s{\"time\": %.3f, \"position\": [%.6f, %.6f, %.6f], \"hold\": [%.3f, %.3f]%s}",
                                    i ? "," : "", t, p.x, p.y, p.z, t, i < 3 ? t + 0.5 : t,
                                    hand ? ", \"orientation_deg\": [0, 90, 0]" : "");
        }
        len += (size_t)snprintf(text + len, sizeof text - len, "]}");
    }
    snprintf(text + len, sizeof text - len, "]}");
    kt_effector_keys *keys = NULL;
    KT_ASSERT_OK(kt_effector_keys_parse(text, "wheel.json", &keys));

    kt_retarget_options opt = {0};
    opt.contacts = 1;
    opt.keys = keys;
    kt_motion *out = NULL;
    kt_retarget_report rep;
    KT_ASSERT_OK(kt_retarget_run(src, &sm, c->skeleton, &tm, &opt, &out, &rep));
    KT_ASSERT_OK(kt_motion_validate(out));
    kt_xform *wa = malloc(out->skel->joint_count * sizeof *wa), *wb = malloc(out->skel->joint_count * sizeof *wb);
    double held_err = 0.0, held_rot = 0.0, step = 0.0;
    size_t held = 0;
    for (size_t f = 0; f < out->frame_count; ++f) {
        kt_fk_run(out->skel, kt_motion_pose_const(out, f), wb);
        for (size_t e = 0; e < 2; ++e) {
            kt_effector_sample s;
            kt_effector_keys_eval(keys, e, (double)f / out->frame_rate, 1.0 / out->frame_rate, &s);
            size_t j = (size_t)tm.joint[kt_effector_keys_bone(keys, e)];
            if (s.weight >= 1.0) {
                held_err = fmax(held_err, kt_vec3_norm(kt_vec3_sub(wb[j].t, s.position)));
                if (s.has_orientation)
                    held_rot = fmax(held_rot, kt_quat_angle_between(wb[j].q, s.orientation));
                ++held;
            }
            if (f > 0)
                step = fmax(step, kt_vec3_norm(kt_vec3_sub(wb[j].t, wa[j].t)));
        }
        kt_xform *t = wa;
        wa = wb;
        wb = t;
    }
    for (size_t f = 0; f < rep.frame_count; ++f)
        if (rep.frames[f].unreachable)
            printf("frame %zu: unreachable, residual %.3g, %d iterations, %zu hard\n", f, rep.frames[f].hard_residual, rep.frames[f].iterations, rep.frames[f].hard_targets);
    printf("wheel: %zu held hand-frames, position error %.3g m, orientation error %.3g rad, largest hand step %.1f "
           "mm/frame; feet: %zu contacts, sliding %.6f mm, penetration %.6f mm; %zu unreachable frames\n",
           held, held_err, held_rot, 1e3 * step, rep.contact_count, 1e3 * rep.after.sliding_max,
           1e3 * rep.after.penetration, rep.unreachable_frames);
    KT_ASSERT(held > 100);
    KT_ASSERT(held_err < 1e-6);
    KT_ASSERT(held_rot < 1e-6);
    /* the wave itself swings the hands fast: no frame-to-frame hand step may exceed the
     * plain transfer's largest by more than half again (blending adds no jump) */
    double plain_step = 0.0;
    {
        kt_motion *plain = NULL;
        KT_ASSERT_OK(kt_transfer_run(src, &sm, c->skeleton, &tm, NULL, &plain, NULL));
        for (size_t f = 1; f < plain->frame_count; ++f) {
            kt_fk_run(plain->skel, kt_motion_pose_const(plain, f - 1), wa);
            kt_fk_run(plain->skel, kt_motion_pose_const(plain, f), wb);
            for (int e = 0; e < 2; ++e) {
                size_t j = (size_t)tm.joint[kt_effector_keys_bone(keys, (size_t)e)];
                plain_step = fmax(plain_step, kt_vec3_norm(kt_vec3_sub(wb[j].t, wa[j].t)));
            }
        }
        kt_motion_destroy(plain);
    }
    printf("wheel: plain transfer's largest hand step %.1f mm/frame\n", 1e3 * plain_step);
    KT_ASSERT(step < 1.5 * plain_step);
    KT_ASSERT(rep.unreachable_frames == 0);
    KT_ASSERT(rep.after.sliding_max < 1e-3);
    free(wa);
    free(wb);
    kt_retarget_report_free(&rep);
    kt_motion_destroy(out);
    kt_effector_keys_destroy(keys);
    kt_character_destroy(c);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

/* A key three metres from the body cannot be reached: reported per frame, not a crash. */
KT_TEST(unreachable_key)
{
    kt_skeleton *h = NULL;
    KT_ASSERT_OK(kt_humanoid_create(&h));
    kt_motion *src = NULL;
    KT_ASSERT_OK(kt_sample_motion_create(KT_SAMPLE_WAVE, h, 30.0, 2.0, &src));
    kt_bonemap map = rt_map_by_name(h);
    kt_effector_keys *keys = NULL;
    KT_ASSERT_OK(kt_effector_keys_parse("{\"effectors\": [{\"bone\": \"rightHand\", \"keys\": [{\"time\": 1.0, "
                                        "\"position\": [3, 1.2, 3], \"hold\": [0.8, 1.2]}]}]}",
                                        "far.json", &keys));
    kt_retarget_options opt = {0};
    opt.contacts = 1;
    opt.keys = keys;
    kt_motion *out = NULL;
    kt_retarget_report rep;
    KT_ASSERT_OK(kt_retarget_run(src, &map, h, &map, &opt, &out, &rep));
    KT_ASSERT_OK(kt_motion_validate(out));
    size_t flagged = 0;
    for (size_t f = 0; f < rep.frame_count; ++f)
        flagged += (size_t)rep.frames[f].unreachable;
    printf("unreachable key: %zu of %zu frames flagged, hard residual max %.3f m\n", rep.unreachable_frames,
           rep.frame_count, rep.hard_residual_max);
    KT_ASSERT(rep.unreachable_frames >= 12 && rep.unreachable_frames == flagged);
    KT_ASSERT(rep.hard_residual_max > 1.0);
    KT_ASSERT(!rep.frames[0].unreachable);
    kt_retarget_report_free(&rep);
    kt_motion_destroy(out);
    kt_effector_keys_destroy(keys);
    kt_motion_destroy(src);
    kt_skeleton_destroy(h);
}

KT_TEST_MAIN(parse_errors, curves, steering_wheel, unreachable_key)
