/* tests/capture/test_tag_pose.c: IPPE tag pose in one distorted camera. */
#include "capture/tag_pose.h"

#include <math.h>
#include <string.h>

#include "capture/pnp_cv.h"
#include "tests/kt_test.h"
#include "tests/capture/tag_pose_fixture.h"

static kt_camera test_camera(void) { return fx_camera(kt_vec3_make(0.3, 1.4, 2.5), kt_vec3_make(0, 1.0, 0)); }

/* A random tag in the camera's view at depth [zmin, zmax]; its world pose and exact corners. */
static bool random_tag(kt_rng *rng, const kt_camera *cam, double size, double zmin, double zmax, double tilt,
                       kt_xform *world_from_tag, double px[8])
{
    for (int attempt = 0; attempt < 100; ++attempt) {
        double z = kt_rng_range(rng, zmin, zmax);
        kt_vec3 t = kt_vec3_make(kt_rng_range(rng, -0.4, 0.4) * z, kt_rng_range(rng, -0.3, 0.3) * z, z);
        kt_xform ct = fx_tag_in_camera(rng, t, tilt);
        *world_from_tag = kt_xform_mul(cam->world_from_camera, ct);
        if (fx_project_tag(cam, *world_from_tag, size, px)) {
            bool inside = true;
            for (int k = 0; k < 4; ++k)
                inside = inside && px[2 * k] > 0 && px[2 * k] < cam->width - 1 && px[2 * k + 1] > 0 &&
                         px[2 * k + 1] < cam->height - 1;
            if (inside)
                return true;
        }
    }
    return false;
}

static size_t nearest_solution(const kt_tag_pose_result *r, kt_quat q)
{
    if (r->count < 2)
        return 0;
    return kt_quat_angle_between(q, r->solutions[1].world_from_tag.q) <
                   kt_quat_angle_between(q, r->solutions[0].world_from_tag.q)
               ? 1
               : 0;
}

KT_TEST(exact_corners_recover_the_pose)
{
    kt_camera cam = test_camera();
    kt_rng rng = kt_rng_make(11);
    double worst_t = 0.0, worst_r = 0.0;
    for (int i = 0; i < 300; ++i) {
        double size = kt_rng_range(&rng, 0.03, 0.12);
        kt_xform truth;
        double px[8];
        KT_ASSERT(random_tag(&rng, &cam, size, 0.4, 2.5, 1.1, &truth, px));
        kt_tag_pose_result r;
        KT_ASSERT_OK(kt_tag_pose_estimate(&cam, px, size, -1.0, NULL, NULL, &r));
        /* Exact data: the right solution has zero error, so it is the lower one. */
        const kt_tag_pose_solution *s = &r.solutions[r.chosen];
        KT_ASSERT(r.chosen == 0);
        double et = kt_vec3_norm(kt_vec3_sub(s->world_from_tag.t, truth.t));
        double er = kt_quat_angle_between(s->world_from_tag.q, truth.q);
        worst_t = fmax(worst_t, et);
        worst_r = fmax(worst_r, er);
        KT_ASSERT_MSG(et < 1e-9 && er < 1e-9, "tag %d: position error %.3g m, rotation %.3g rad, rms %.3g", i, et,
                      er, s->rms_px);
        KT_ASSERT(s->rms_px < 1e-9);
        kt_xform ct = kt_xform_mul(kt_xform_inverse(cam.world_from_camera), truth);
        KT_ASSERT(kt_vec3_norm(kt_vec3_sub(s->camera_from_tag.t, ct.t)) < 1e-9);
    }
    printf("  exact: worst position error %.3g m, rotation %.3g rad over 300 tags\n", worst_t, worst_r);
}

KT_TEST(noisy_corners_error_statistics_match_the_covariance)
{
    kt_camera cam = test_camera();
    kt_rng rng = kt_rng_make(12);
    const double sigma = 0.3;
    kt_tag_pose_options o = {0};
    o.pixel_sigma = sigma;
    const int n = 2000;
    double sum_t = 0, sum_r = 0, z2t = 0, z2r = 0, max_t = 0;
    int wrong_choice = 0;
    for (int i = 0; i < n; ++i) {
        double size = 0.08, px[8];
        kt_xform truth;
        KT_ASSERT(random_tag(&rng, &cam, size, 0.5, 1.5, 0.9, &truth, px));
        for (int k = 0; k < 8; ++k)
            px[k] += sigma * kt_rng_gaussian(&rng);
        kt_tag_pose_result r;
        KT_ASSERT_OK(kt_tag_pose_estimate(&cam, px, size, -1.0, NULL, &o, &r));
        size_t near = nearest_solution(&r, truth.q);
        wrong_choice += near != r.chosen;
        const kt_tag_pose_solution *s = &r.solutions[near];
        KT_ASSERT(isfinite(s->position_sigma) && s->position_sigma > 0.0);
        double et = kt_vec3_norm(kt_vec3_sub(s->world_from_tag.t, truth.t));
        double er = kt_quat_angle_between(s->world_from_tag.q, truth.q);
        sum_t += et;
        sum_r += er;
        max_t = fmax(max_t, et);
        z2t += et * et / (s->position_sigma * s->position_sigma);
        z2r += er * er / (s->rotation_sigma * s->rotation_sigma);
        KT_ASSERT(r.quality.confidence >= 0.0 && r.quality.confidence <= 1.0);
    }
    double zt = sqrt(z2t / n), zr = sqrt(z2r / n);
    printf("  noise %.2f px, 8 cm tags at 0.5-1.5 m: mean position error %.3g mm (max %.3g), rotation %.3g deg; "
           "RMS |e|/sigma position %.3f, rotation %.3f; lower-error choice wrong in %d of %d\n",
           sigma, 1e3 * sum_t / n, 1e3 * max_t, sum_r / n * 180 / KT_PI, zt, zr, wrong_choice, n);
    /* Linearised covariance of an LSQ with the true noise: the normalised RMS is 1 up to
     * nonlinearity; 2000 samples put its sampling error near 2 %. */
    KT_ASSERT(zt > 0.85 && zt < 1.15);
    KT_ASSERT(zr > 0.85 && zr < 1.15);
}

/* A small tag far away, moderately tilted: both IPPE solutions explain the corners. */
KT_TEST(small_far_tag_has_both_solutions)
{
    kt_camera cam = test_camera();
    kt_rng rng = kt_rng_make(13);
    int both = 0;
    for (int i = 0; i < 50; ++i) {
        double size = 0.04, px[8];
        kt_xform ct = fx_tag_in_camera(&rng, kt_vec3_make(0.1, -0.05, 4.0), 0.0);
        kt_quat tilt = kt_quat_from_axis_angle(kt_vec3_make(0, 1, 0), 0.5);
        ct.q = kt_quat_mul(tilt, ct.q);
        kt_xform truth = kt_xform_mul(cam.world_from_camera, ct);
        KT_ASSERT(fx_project_tag(&cam, truth, size, px));
        kt_tag_pose_result r;
        KT_ASSERT_OK(kt_tag_pose_estimate(&cam, px, size, -1.0, NULL, NULL, &r));
        KT_ASSERT(r.count == 2);
        both++;
        double sep = kt_quat_angle_between(r.solutions[0].world_from_tag.q, r.solutions[1].world_from_tag.q);
        KT_ASSERT_MSG(sep > 0.3, "solutions only %.3g rad apart", sep);
        /* The true one is exact; the mirrored one explains the corners to well under a pixel. */
        KT_ASSERT(kt_quat_angle_between(r.solutions[0].world_from_tag.q, truth.q) < 1e-8);
        KT_ASSERT(r.solutions[1].rms_px < 0.5);
        KT_ASSERT(r.quality.ambiguity < 1e-3);
        if (i == 0)
            printf("  4 cm tag at 4 m, tilt 0.5 rad: solutions %.3f rad apart, rms %.2g and %.3f px\n", sep,
                   r.solutions[0].rms_px, r.solutions[1].rms_px);
    }
    KT_ASSERT(both == 50);
}

/* A slowly turning small far tag with noisy corners: the lower-error solution flips, the
 * continuity rule stays on the true branch. */
KT_TEST(continuity_follows_the_true_branch)
{
    kt_camera cam = test_camera();
    kt_rng rng = kt_rng_make(14);
    const double sigma = 0.1, size = 0.06;
    kt_tag_pose_options o = {0};
    o.pixel_sigma = sigma;
    kt_quat face = kt_quat_from_axis_angle(kt_vec3_make(1, 0, 0), KT_PI);
    kt_quat prev;
    int lower_wrong = 0, cont_wrong = 0, frames = 200, ambiguous = 0;
    for (int f = 0; f < frames; ++f) {
        double a = 0.45 + 0.1 * sin(f * 0.05);
        kt_quat tilt = kt_quat_from_axis_angle(kt_vec3_make(cos(0.01 * f), sin(0.01 * f), 0), a);
        kt_xform ct = kt_xform_make(kt_vec3_make(0.05, 0.02, 2.5), kt_quat_mul(tilt, face));
        kt_xform truth = kt_xform_mul(cam.world_from_camera, ct);
        double px[8];
        KT_ASSERT(fx_project_tag(&cam, truth, size, px));
        for (int k = 0; k < 8; ++k)
            px[k] += sigma * kt_rng_gaussian(&rng);
        if (f == 0)
            prev = truth.q;
        kt_tag_pose_result r, plain;
        KT_ASSERT_OK(kt_tag_pose_estimate(&cam, px, size, -1.0, &prev, &o, &r));
        plain = r;
        kt_tag_pose_choose(&plain, NULL, &o);
        KT_ASSERT(plain.chosen == 0 && !plain.used_previous);
        double ec = kt_quat_angle_between(r.solutions[r.chosen].world_from_tag.q, truth.q);
        double el = kt_quat_angle_between(plain.solutions[0].world_from_tag.q, truth.q);
        cont_wrong += ec > 0.3;
        lower_wrong += el > 0.3;
        ambiguous += r.quality.ambiguity > 0.5;
        prev = r.solutions[r.chosen].world_from_tag.q;
    }
    printf("  %d frames, 6 cm tag at 2.5 m, noise %.1f px: lowest error on the wrong branch in %d, continuity in %d; "
           "ambiguity > 0.5 in %d\n", frames, sigma, lower_wrong, cont_wrong, ambiguous);
    KT_ASSERT(lower_wrong >= 10);
    KT_ASSERT(cont_wrong == 0);
}

/* OpenCV undistorts with a fixed number of fixed-point iterations (cv::undistortPoints'
 * default criteria), so through a distorted lens its poses of exact corners are only
 * as good as that approximation; through a pinhole camera both are exact. */
static void compare_with_opencv(int *kt__failed, const kt_camera *cam, double exact_tol, const char *label)
{
    kt_rng rng = kt_rng_make(15);
    double worst_exact = 0.0, worst_noisy_t = 0.0, worst_noisy_z = 0.0;
    for (int i = 0; i < 200; ++i) {
        double size = 0.08, px[8];
        kt_xform truth;
        KT_ASSERT(random_tag(&rng, cam, size, 0.5, 2.0, 1.0, &truth, px));
        for (int noisy = 0; noisy < 2; ++noisy) {
            if (noisy)
                for (int k = 0; k < 8; ++k)
                    px[k] += 0.3 * kt_rng_gaussian(&rng);
            kt_tag_pose_result r;
            kt_tag_pose_options o = {0};
            o.pixel_sigma = 0.3;
            KT_ASSERT_OK(kt_tag_pose_estimate(cam, px, size, -1.0, NULL, &o, &r));
            kt_xform cv[2];
            double cv_rms[2];
            size_t n = 0;
            KT_ASSERT_OK(kt_pnp_cv_ippe_square(cam, px, size, cv, cv_rms, &n));
            KT_ASSERT(n >= 1);
            const kt_tag_pose_solution *s = &r.solutions[r.chosen];
            /* Compare on the branch OpenCV ranks first. */
            if (r.count == 2 && kt_quat_angle_between(r.solutions[1 - r.chosen].camera_from_tag.q, cv[0].q) <
                                    kt_quat_angle_between(s->camera_from_tag.q, cv[0].q))
                s = &r.solutions[1 - r.chosen];
            double dt = kt_vec3_norm(kt_vec3_sub(s->camera_from_tag.t, cv[0].t));
            double dr = kt_quat_angle_between(s->camera_from_tag.q, cv[0].q);
            if (!noisy) {
                worst_exact = fmax(worst_exact, fmax(dt, dr));
                KT_ASSERT_MSG(dt < exact_tol && dr < exact_tol, "exact tag %d: %.3g m %.3g rad from OpenCV", i, dt, dr);
            } else {
                /* OpenCV does not refine in pixels; after refinement the two differ by a
                 * fraction of the estimated standard deviation. */
                worst_noisy_t = fmax(worst_noisy_t, dt);
                worst_noisy_z = fmax(worst_noisy_z, dt / s->position_sigma);
                KT_ASSERT_MSG(dt < 3.0 * s->position_sigma, "noisy tag %d: %.3g m from OpenCV, sigma %.3g", i, dt,
                              s->position_sigma);
            }
        }
    }
    printf("  vs OpenCV IPPE_SQUARE, %s: exact worst %.3g (m or rad); noisy 0.3 px worst %.3g mm (%.2f sigma)\n", label,
           worst_exact, 1e3 * worst_noisy_t, worst_noisy_z);
}

KT_TEST(agrees_with_opencv_ippe_square)
{
    kt_camera cam = test_camera();
    kt_camera pin = cam;
    memset(pin.distortion, 0, sizeof pin.distortion);
    pin.distortion_count = 0;
    compare_with_opencv(kt__failed, &pin, 1e-9, "pinhole");
    if (*kt__failed)
        return;
    compare_with_opencv(kt__failed, &cam, 1e-4, "distorted");
}

KT_TEST(degenerate_inputs_fail_cleanly)
{
    kt_camera cam = test_camera();
    kt_tag_pose_result r, sentinel;
    memset(&sentinel, 0x5a, sizeof sentinel);
    r = sentinel;
    double line[8] = {100, 100, 150, 120, 200, 140, 250, 160};
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_tag_pose_estimate(&cam, line, 0.05, -1, NULL, NULL, &r));
    double three[8] = {100, 100, 150, 100, 200, 100, 150, 200};
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_tag_pose_estimate(&cam, three, 0.05, -1, NULL, NULL, &r));
    double same[8] = {100, 100, 100, 100, 100, 100, 100, 100};
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_tag_pose_estimate(&cam, same, 0.05, -1, NULL, NULL, &r));
    double nan[8] = {100, 100, 150, 100, NAN, 150, 100, 150};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_pose_estimate(&cam, nan, 0.05, -1, NULL, NULL, &r));
    double ok[8] = {300, 260, 340, 260, 340, 220, 300, 220};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_pose_estimate(&cam, ok, NAN, -1, NULL, NULL, &r));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_pose_estimate(&cam, ok, -0.05, -1, NULL, NULL, &r));
    kt_quat bad = kt_quat_make(NAN, 0, 0, 1);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_pose_estimate(&cam, ok, 0.05, -1, &bad, NULL, &r));
    KT_ASSERT(memcmp(&r, &sentinel, sizeof r) == 0);
    /* A tag behind the camera, facing it, imaged through the pinhole's sign flip: its corners
     * are a mirrored quadrilateral, which only the tag's back could show. */
    kt_quat face = kt_quat_identity(); /* its +z face points at the camera centre */
    kt_xform ct = kt_xform_make(kt_vec3_make(0.05, 0.02, -1.0), face);
    kt_vec3 c[4];
    kt_markerset_tag_corners(0.08, c);
    double behind[8];
    for (int k = 0; k < 4; ++k) {
        kt_vec3 p = kt_xform_point(ct, c[k]);
        behind[2 * k] = cam.fx * p.x / p.z + cam.cx;
        behind[2 * k + 1] = cam.fy * p.y / p.z + cam.cy;
    }
    kt_camera pin = kt_camera_make(640, 480, cam.fx, cam.fy, cam.cx, cam.cy);
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_tag_pose_estimate(&pin, behind, 0.08, -1, NULL, NULL, &r));
    KT_ASSERT(memcmp(&r, &sentinel, sizeof r) == 0);
    /* The same corners in the detector's order but mirrored (the tag's back): also refused. */
    double back[8] = {ok[2], ok[3], ok[0], ok[1], ok[6], ok[7], ok[4], ok[5]};
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_tag_pose_estimate(&cam, back, 0.05, -1, NULL, NULL, &r));
    /* A good quadrilateral succeeds and every output is finite. */
    KT_ASSERT_OK(kt_tag_pose_estimate(&cam, ok, 0.05, 80.0, NULL, NULL, &r));
    for (size_t i = 0; i < r.count; ++i) {
        KT_ASSERT(isfinite(r.solutions[i].world_from_tag.t.x) && isfinite(r.solutions[i].world_from_tag.q.w));
        KT_ASSERT(isfinite(r.solutions[i].position_sigma));
    }
    KT_ASSERT(r.quality.confidence > 0.0 && r.quality.confidence <= 1.0);
    KT_ASSERT_NEAR(r.quality.size_px, 40.0, 1e-9);
}

/* The detection entry point shifts AprilTag's half-pixel convention. */
KT_TEST(detection_corners_are_shifted)
{
    kt_camera cam = test_camera();
    kt_rng rng = kt_rng_make(16);
    kt_xform truth;
    double px[8];
    KT_ASSERT(random_tag(&rng, &cam, 0.06, 0.5, 1.5, 0.8, &truth, px));
    kt_tag_detection det;
    memset(&det, 0, sizeof det);
    det.decision_margin = 60.0;
    for (int k = 0; k < 4; ++k) {
        det.corners[k][0] = px[2 * k] + 0.5;
        det.corners[k][1] = px[2 * k + 1] + 0.5;
    }
    kt_tag_pose_result r;
    KT_ASSERT_OK(kt_tag_pose_from_detection(&cam, &det, 0.06, NULL, NULL, &r));
    KT_ASSERT(kt_vec3_norm(kt_vec3_sub(r.solutions[r.chosen].world_from_tag.t, truth.t)) < 1e-9);
    KT_ASSERT_NEAR(r.quality.decision_margin, 60.0, 0.0);
}

KT_TEST_MAIN(exact_corners_recover_the_pose, noisy_corners_error_statistics_match_the_covariance,
             small_far_tag_has_both_solutions, continuity_follows_the_true_branch, agrees_with_opencv_ippe_square,
             degenerate_inputs_fail_cleanly, detection_corners_are_shifted)
