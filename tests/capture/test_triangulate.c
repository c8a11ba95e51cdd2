/* tests/capture/test_triangulate.c: points and tags in 2..4 distorted cameras, and fusion. */
#include "capture/triangulate.h"

#include <math.h>
#include <string.h>

#include "tests/capture/tag_pose_fixture.h"
#include "tests/kt_test.h"

/* Four cameras around a capture volume centred at (0, 1, 0). */
static void rig(kt_camera cams[4], const kt_camera *ptrs[4])
{
    kt_vec3 c = kt_vec3_make(0, 1, 0);
    cams[0] = fx_camera(kt_vec3_make(0.2, 1.5, 3.0), c);
    cams[1] = fx_camera(kt_vec3_make(2.8, 1.2, 1.0), c);
    cams[2] = fx_camera(kt_vec3_make(-2.6, 1.8, 1.5), c);
    cams[3] = fx_camera(kt_vec3_make(1.5, 2.2, 2.6), c);
    for (int k = 0; k < 4; ++k)
        ptrs[k] = &cams[k];
}

static kt_vec3 random_point(kt_rng *rng)
{
    return kt_vec3_make(kt_rng_range(rng, -0.4, 0.4), kt_rng_range(rng, 0.6, 1.4), kt_rng_range(rng, -0.4, 0.4));
}

KT_TEST(exact_points_in_2_to_4_views)
{
    kt_camera cams[4];
    const kt_camera *p[4];
    rig(cams, p);
    kt_rng rng = kt_rng_make(21);
    double worst = 0.0;
    for (size_t n = 2; n <= 4; ++n)
        for (int i = 0; i < 200; ++i) {
            kt_vec3 x = random_point(&rng);
            double px[8];
            for (size_t k = 0; k < n; ++k)
                KT_ASSERT(kt_camera_project(p[k], x, px + 2 * k, NULL));
            kt_triangulated_point r;
            KT_ASSERT_OK(kt_triangulate_point(p, px, n, NULL, &r));
            double e = kt_vec3_norm(kt_vec3_sub(r.position, x));
            worst = fmax(worst, e);
            KT_ASSERT_MSG(e < 1e-9, "%zu views: error %.3g m", n, e);
            KT_ASSERT(r.used_count == n && r.rms_px < 1e-9);
        }
    printf("  exact: worst error %.3g m\n", worst);
}

KT_TEST(noisy_points_error_matches_sigma)
{
    kt_camera cams[4];
    const kt_camera *p[4];
    rig(cams, p);
    kt_rng rng = kt_rng_make(22);
    const double sigma = 0.5;
    kt_triangulate_options o = {0};
    o.pixel_sigma = sigma;
    o.outlier_sigmas = -1.0; /* all views kept: the covariance's own statistics */
    for (size_t n = 2; n <= 4; ++n) {
        double z2 = 0.0, se = 0.0, ss = 0.0;
        const int trials = 2000;
        for (int i = 0; i < trials; ++i) {
            kt_vec3 x = random_point(&rng);
            double px[8];
            for (size_t k = 0; k < n; ++k) {
                KT_ASSERT(kt_camera_project(p[k], x, px + 2 * k, NULL));
                px[2 * k] += sigma * kt_rng_gaussian(&rng);
                px[2 * k + 1] += sigma * kt_rng_gaussian(&rng);
            }
            kt_triangulated_point r;
            KT_ASSERT_OK(kt_triangulate_point(p, px, n, &o, &r));
            double e = kt_vec3_norm(kt_vec3_sub(r.position, x));
            z2 += e * e / (r.sigma * r.sigma);
            se += e;
            ss += r.sigma;
        }
        double z = sqrt(z2 / trials);
        printf("  %zu views, noise %.1f px: mean error %.3f mm, mean sigma %.3f mm, RMS |e|/sigma %.3f\n", n, sigma,
               1e3 * se / trials, 1e3 * ss / trials, z);
        KT_ASSERT(z > 0.9 && z < 1.1);
    }
}

KT_TEST(outlier_view_is_rejected)
{
    kt_camera cams[4];
    const kt_camera *p[4];
    rig(cams, p);
    kt_rng rng = kt_rng_make(23);
    kt_triangulate_options o = {0};
    o.pixel_sigma = 0.3;
    for (int i = 0; i < 100; ++i) {
        kt_vec3 x = random_point(&rng);
        double px[8];
        for (size_t k = 0; k < 4; ++k) {
            KT_ASSERT(kt_camera_project(p[k], x, px + 2 * k, NULL));
            px[2 * k] += 0.3 * kt_rng_gaussian(&rng);
            px[2 * k + 1] += 0.3 * kt_rng_gaussian(&rng);
        }
        size_t bad = (size_t)i % 4;
        px[2 * bad] += 25.0;
        px[2 * bad + 1] -= 10.0;
        kt_triangulated_point r;
        KT_ASSERT_OK(kt_triangulate_point(p, px, 4, &o, &r));
        KT_ASSERT_MSG(!r.used[bad] && r.used_count == 3, "trial %d: view %zu kept, residual %.2f px", i, bad,
                      r.residual_px[bad]);
        KT_ASSERT(kt_vec3_norm(kt_vec3_sub(r.position, x)) < 5.0 * r.sigma);
        KT_ASSERT(r.residual_px[bad] > 10.0);
    }
    /* Three views with one bad: rejected too (two remain). */
    kt_vec3 x = random_point(&rng);
    double px[6];
    for (size_t k = 0; k < 3; ++k)
        KT_ASSERT(kt_camera_project(p[k], x, px + 2 * k, NULL));
    px[2] += 40.0;
    kt_triangulated_point r;
    KT_ASSERT_OK(kt_triangulate_point(p, px, 3, &o, &r));
    KT_ASSERT(!r.used[1] && r.used_count == 2);
    KT_ASSERT(kt_vec3_norm(kt_vec3_sub(r.position, x)) < 1e-9);
}

KT_TEST(points_behind_and_degenerate_views_fail)
{
    kt_camera a = fx_camera(kt_vec3_make(0, 1, -3), kt_vec3_make(0, 1, 0));
    kt_camera b = fx_camera(kt_vec3_make(0.5, 1, 3), kt_vec3_make(0, 1, 0));
    const kt_camera *p[2] = {&a, &b};
    /* A point beyond camera b: its pixel in b is the pinhole image through the sign flip. */
    kt_vec3 x = kt_vec3_make(0.3, 1.1, 5.0);
    kt_camera pin_b = kt_camera_make(640, 480, b.fx, b.fy, b.cx, b.cy);
    pin_b.world_from_camera = b.world_from_camera;
    const kt_camera *pp[2] = {&a, &pin_b};
    double px[4];
    KT_ASSERT(kt_camera_project(&a, x, px, NULL));
    kt_vec3 pc = kt_camera_to_camera(&pin_b, x);
    KT_ASSERT(pc.z < 0.0);
    px[2] = pin_b.fx * pc.x / pc.z + pin_b.cx;
    px[3] = pin_b.fy * pc.y / pc.z + pin_b.cy;
    kt_triangulated_point r, sentinel;
    memset(&sentinel, 0x33, sizeof sentinel);
    r = sentinel;
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_triangulate_point(pp, px, 2, NULL, &r));
    KT_ASSERT(memcmp(&r, &sentinel, sizeof r) == 0);
    /* Parallel rays: the same camera twice. */
    const kt_camera *same[2] = {&a, &a};
    double q[4];
    KT_ASSERT(kt_camera_project(&a, kt_vec3_make(0, 1, 0), q, NULL));
    q[2] = q[0];
    q[3] = q[1];
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_triangulate_point(same, q, 2, NULL, &r));
    double nanpx[4] = {NAN, 1, 2, 3};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_triangulate_point(p, nanpx, 2, NULL, &r));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_triangulate_point(p, q, 1, NULL, &r));
    KT_ASSERT(memcmp(&r, &sentinel, sizeof r) == 0);
}

/* A random tag near the volume centre facing roughly towards all cameras (+z towards them). */
static kt_xform random_tag(kt_rng *rng)
{
    kt_vec3 t = random_point(rng);
    kt_quat q = kt_quat_from_rotvec(kt_vec3_make(kt_rng_range(rng, -0.4, 0.4), kt_rng_range(rng, -0.4, 0.4),
                                                 kt_rng_range(rng, -0.4, 0.4)));
    return kt_xform_make(t, q);
}

/* Views of the tag that see its face; returns their count. */
static size_t tag_views(const kt_camera *const *p, size_t n, kt_xform tag, double size, double sigma, kt_rng *rng,
                        const kt_camera **seen, double *corners)
{
    size_t m = 0;
    for (size_t k = 0; k < n; ++k) {
        kt_vec3 to_cam = kt_vec3_sub(p[k]->world_from_camera.t, tag.t);
        if (kt_vec3_dot(kt_quat_rotate(tag.q, kt_vec3_make(0, 0, 1)), to_cam) < 0.3 * kt_vec3_norm(to_cam))
            continue;
        if (!fx_project_tag(p[k], tag, size, corners + 8 * m))
            continue;
        for (int i = 0; i < 8; ++i)
            corners[8 * m + i] += sigma * kt_rng_gaussian(rng);
        seen[m++] = p[k];
    }
    return m;
}

KT_TEST(multiview_tag_pose_exact_and_better_than_single)
{
    kt_camera cams[4];
    const kt_camera *p[4];
    rig(cams, p);
    kt_rng rng = kt_rng_make(24);
    const double size = 0.06;
    double worst = 0.0;
    for (int i = 0; i < 100; ++i) {
        kt_xform tag = random_tag(&rng);
        const kt_camera *seen[4];
        double corners[32];
        size_t m = tag_views(p, 4, tag, size, 0.0, &rng, seen, corners);
        if (m < 2)
            continue;
        kt_multiview_tag_pose r;
        KT_ASSERT_OK(kt_triangulate_tag(seen, corners, m, size, NULL, &r));
        double e = fmax(kt_vec3_norm(kt_vec3_sub(r.world_from_tag.t, tag.t)), kt_quat_angle_between(r.world_from_tag.q, tag.q));
        worst = fmax(worst, e);
        KT_ASSERT_MSG(e < 1e-9, "tag %d: error %.3g", i, e);
    }
    printf("  exact multi-view tag: worst error %.3g\n", worst);

    const double sigma = 0.5;
    kt_tag_pose_options o = {0};
    o.pixel_sigma = sigma;
    double e_multi = 0, e_single = 0, e_fused = 0, r_multi = 0, r_single = 0, z2 = 0;
    int trials = 0;
    for (int i = 0; i < 1000; ++i) {
        kt_xform tag = random_tag(&rng);
        const kt_camera *seen[4];
        double corners[32];
        size_t m = tag_views(p, 4, tag, size, sigma, &rng, seen, corners);
        if (m < 2)
            continue;
        kt_multiview_tag_pose r;
        KT_ASSERT_OK(kt_triangulate_tag(seen, corners, m, size, &o, &r));
        kt_pose_estimate est[4];
        size_t ne = 0;
        double single_best = INFINITY, single_rot = 0.0, conf_best = -1.0;
        for (size_t k = 0; k < m; ++k) {
            kt_tag_pose_result s;
            if (kt_tag_pose_estimate(seen[k], corners + 8 * k, size, -1.0, NULL, &o, &s) != KT_OK)
                continue;
            est[ne++] = kt_pose_estimate_from_single(&s);
            /* The single view a one-camera tracker would trust: the most confident. */
            if (s.quality.confidence > conf_best) {
                conf_best = s.quality.confidence;
                single_best = kt_vec3_norm(kt_vec3_sub(s.solutions[s.chosen].world_from_tag.t, tag.t));
                single_rot = kt_quat_angle_between(s.solutions[s.chosen].world_from_tag.q, tag.q);
            }
        }
        KT_ASSERT(ne >= 1);
        kt_pose_estimate fused;
        KT_ASSERT_OK(kt_pose_fuse(est, ne, &fused));
        KT_ASSERT(fused.confidence >= 0.0 && fused.confidence <= 1.0);
        double em = kt_vec3_norm(kt_vec3_sub(r.world_from_tag.t, tag.t));
        e_multi += em;
        r_multi += kt_quat_angle_between(r.world_from_tag.q, tag.q);
        e_single += single_best;
        r_single += single_rot;
        e_fused += kt_vec3_norm(kt_vec3_sub(fused.world_from_tag.t, tag.t));
        z2 += em * em / (r.position_sigma * r.position_sigma);
        ++trials;
    }
    KT_ASSERT(trials > 300);
    double z = sqrt(z2 / trials);
    printf("  %d tags, 2-4 views, noise %.1f px: mean position error multi-view %.2f mm, most confident single view "
           "%.2f mm, fused singles %.2f mm; rotation multi %.3f deg, single %.3f deg; multi RMS |e|/sigma %.3f\n",
           trials, sigma, 1e3 * e_multi / trials, 1e3 * e_single / trials, 1e3 * e_fused / trials,
           r_multi / trials * 180 / KT_PI, r_single / trials * 180 / KT_PI, z);
    KT_ASSERT(e_multi < 0.5 * e_single);
    KT_ASSERT(r_multi < r_single);
    KT_ASSERT(e_fused < e_single);
    KT_ASSERT(z > 0.85 && z < 1.15);
}

KT_TEST(fusion_of_identical_and_bad_inputs)
{
    kt_pose_estimate e;
    memset(&e, 0, sizeof e);
    e.world_from_tag = kt_xform_make(kt_vec3_make(1, 2, 3), kt_quat_normalize(kt_quat_make(0.1, 0.2, 0.3, 0.9)));
    for (int i = 0; i < 6; ++i)
        e.covariance[i * 7] = 1e-4;
    e.confidence = 0.5;
    kt_pose_estimate two[2] = {e, e}, f;
    KT_ASSERT_OK(kt_pose_fuse(two, 2, &f));
    KT_ASSERT(kt_vec3_norm(kt_vec3_sub(f.world_from_tag.t, e.world_from_tag.t)) < 1e-12);
    KT_ASSERT(kt_quat_angle_between(f.world_from_tag.q, e.world_from_tag.q) < 1e-12);
    KT_ASSERT_NEAR(f.covariance[21], 0.5e-4 / 0.5, 1e-12);
    KT_ASSERT_NEAR(f.confidence, 0.75, 1e-12);
    /* Two inconsistent inputs: the fused confidence drops. */
    two[1].world_from_tag.t.x += 0.2;
    kt_pose_estimate g;
    KT_ASSERT_OK(kt_pose_fuse(two, 2, &g));
    KT_ASSERT(g.confidence < 0.1 * f.confidence);
    KT_ASSERT_NEAR(g.world_from_tag.t.x, 1.1, 1e-12);
    two[1].confidence = 2.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_pose_fuse(two, 2, &g));
    two[1].confidence = 0.0;
    two[0].confidence = 0.0;
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_pose_fuse(two, 2, &g));
}

KT_TEST_MAIN(exact_points_in_2_to_4_views, noisy_points_error_matches_sigma, outlier_view_is_rejected,
             points_behind_and_degenerate_views_fail, multiview_tag_pose_exact_and_better_than_single,
             fusion_of_identical_and_bad_inputs)
