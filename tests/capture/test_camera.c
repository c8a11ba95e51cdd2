/* tests/capture/test_camera.c: the OpenCV camera model, its Jacobian, undistortion, the
 * world pose and camera.json. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "capture/camera.h"
#include "tests/kt_test.h"

typedef struct rng {
    uint64_t s;
} rng;

static uint64_t rng_next(rng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/* Uniform in [lo, hi). */
static double rng_uniform(rng *r, double lo, double hi)
{
    return lo + (hi - lo) * (double)(rng_next(r) >> 11) * (1.0 / 9007199254740992.0);
}

/* The camera of the hand-computed cases: fx 500, fy 510, principal point (320, 240). */
static kt_camera hand_camera(void) { return kt_camera_make(640, 480, 500.0, 510.0, 320.0, 240.0); }

/* OpenCV's sample calibration of calib_opencv/left*.jpg (../shared/data/README.md). */
static kt_camera opencv_sample_camera(void)
{
    kt_camera c = kt_camera_make(640, 480, 532.80992189, 532.93346422, 342.4952186, 233.8879292);
    const double k[5] = {-0.281325576, 0.0291130406, 0.0012123433, -0.000140825372, 0.154865844};
    memcpy(c.distortion, k, sizeof k);
    c.distortion_count = 5;
    return c;
}

/* A wide-angle lens in the rational model, coefficients of the size calibrateCamera gives
 * with CALIB_RATIONAL_MODEL. */
static kt_camera rational_camera(void)
{
    kt_camera c = kt_camera_make(1280, 720, 640.0, 641.5, 652.25, 355.75);
    const double k[8] = {1.8, 0.45, -0.0006, 0.0011, 0.012, 2.1, 0.9, 0.06};
    memcpy(c.distortion, k, sizeof k);
    c.distortion_count = 8;
    return c;
}

/* --- projection against hand-computed values ---------------------------------------
 * The point (0.1, -0.2, 2) in the camera frame: x' = 0.05, y' = -0.1, r^2 = 0.0125. */

KT_TEST(project_pinhole_by_hand)
{
    kt_camera c = hand_camera();
    double px[2];
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.1, -0.2, 2.0), px, NULL));
    KT_ASSERT_NEAR(px[0], 320.0 + 500.0 * 0.05, 1e-12); /* 345 */
    KT_ASSERT_NEAR(px[1], 240.0 - 510.0 * 0.1, 1e-12);  /* 189 */
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.0, 0.0, 7.0), px, NULL));
    KT_ASSERT(px[0] == 320.0 && px[1] == 240.0);
}

KT_TEST(project_k1_by_hand)
{
    kt_camera c = hand_camera();
    c.distortion[0] = -0.2;
    c.distortion_count = 5;
    double px[2];
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.1, -0.2, 2.0), px, NULL));
    /* radial 1 - 0.2 * 0.0125 = 0.9975: x'' = 0.049875, y'' = -0.09975 */
    KT_ASSERT_NEAR(px[0], 344.9375, 1e-12);
    KT_ASSERT_NEAR(px[1], 189.1275, 1e-12);
}

KT_TEST(project_tangential_by_hand)
{
    kt_camera c = hand_camera();
    c.distortion[2] = 0.01;  /* p1 */
    c.distortion[3] = -0.02; /* p2 */
    c.distortion_count = 4;
    double px[2];
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.1, -0.2, 2.0), px, NULL));
    /* dx = 2 p1 x y + p2 (r^2 + 2 x^2) = -0.0001 - 0.00035 = -0.00045
     * dy = p1 (r^2 + 2 y^2) + 2 p2 x y = 0.000325 + 0.0002 = 0.000525 */
    KT_ASSERT_NEAR(px[0], 320.0 + 500.0 * 0.04955, 1e-12);  /* 344.775 */
    KT_ASSERT_NEAR(px[1], 240.0 - 510.0 * 0.099475, 1e-12); /* 189.26775 */
}

KT_TEST(project_rational_by_hand)
{
    kt_camera c = hand_camera();
    const double k[8] = {-0.2, 0.05, 0.0, 0.0, 0.01, 0.1, 0.02, 0.005};
    memcpy(c.distortion, k, sizeof k);
    c.distortion_count = 8;
    double px[2];
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.1, -0.2, 2.0), px, NULL));
    /* r^2 = 0.0125, r^4 = 0.00015625, r^6 = 1.953125e-6:
     * numerator   1 - 0.0025 + 0.0000078125 + 0.00000001953125 = 0.99750783203125
     * denominator 1 + 0.00125 + 0.000003125 + 0.000000009765625 = 1.001253134765625 */
    double rad = 0.99750783203125 / 1.001253134765625;
    KT_ASSERT_NEAR(px[0], 320.0 + 500.0 * 0.05 * rad, 1e-12);
    KT_ASSERT_NEAR(px[1], 240.0 - 510.0 * 0.1 * rad, 1e-12);
    KT_ASSERT_NEAR(px[0], 344.906484619016, 1e-12);
    /* and with p1 = 0.01, p2 = -0.02 on top, the tangential terms of the case above */
    c.distortion[2] = 0.01;
    c.distortion[3] = -0.02;
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.1, -0.2, 2.0), px, NULL));
    KT_ASSERT_NEAR(px[0], 320.0 + 500.0 * (0.05 * rad - 0.00045), 1e-12);
    KT_ASSERT_NEAR(px[1], 240.0 + 510.0 * (-0.1 * rad + 0.000525), 1e-12);
}

/* The 5-coefficient model is the 8-coefficient one with k4 = k5 = k6 = 0, and the
 * projection is invariant to the point's scale along its ray. */
KT_TEST(project_scale_invariant_along_ray)
{
    kt_camera c = opencv_sample_camera();
    double a[2], b[2];
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.3, 0.2, 1.0), a, NULL));
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(1.2, 0.8, 4.0), b, NULL));
    KT_ASSERT_NEAR(a[0], b[0], 1e-12);
    KT_ASSERT_NEAR(a[1], b[1], 1e-12);
    c.distortion_count = 8;
    KT_ASSERT(kt_camera_project_camera(&c, kt_vec3_make(0.3, 0.2, 1.0), b, NULL));
    KT_ASSERT(a[0] == b[0] && a[1] == b[1]);
}

/* --- undistortion ------------------------------------------------------------------- */

/* Every 4th pixel of the image, corners included: pixel -> ray -> pixel. */
static double pixel_round_trip_max_error(const kt_camera *c, size_t *failures)
{
    double worst = 0.0;
    *failures = 0;
    for (double v = -0.5; v <= c->height - 0.5; v += c->height <= 480 ? 4.0 : 8.0)
        for (double u = -0.5; u <= c->width - 0.5; u += c->width <= 640 ? 4.0 : 8.0) {
            double px[2] = {u, v}, back[2];
            kt_vec3 ray;
            if (!kt_camera_unproject(c, px, &ray) || !kt_camera_project_camera(c, ray, back, NULL)) {
                ++*failures;
                continue;
            }
            worst = fmax(worst, hypot(back[0] - u, back[1] - v));
        }
    return worst;
}

KT_TEST(round_trip_opencv_sample_calibration)
{
    kt_camera c = opencv_sample_camera();
    size_t failures;
    double worst = pixel_round_trip_max_error(&c, &failures);
    printf("  opencv sample: pixel -> ray -> pixel max error %.3g px\n", worst);
    KT_ASSERT(failures == 0);
    KT_ASSERT_MSG(worst < 1e-6, "max error %g px", worst);

    /* The other way: rays over the field of view -> pixel -> undistorted pixel must be the
     * ideal pinhole pixel fx x' + cx, fy y' + cy. */
    rng r = {42};
    double in[2 * 2000], ideal[2 * 2000], out[2 * 2000];
    size_t n = 0;
    while (n < 2000) {
        kt_vec3 p = kt_vec3_make(rng_uniform(&r, -0.75, 0.75), rng_uniform(&r, -0.6, 0.6), 1.0);
        double px[2];
        KT_ASSERT(kt_camera_project_camera(&c, p, px, NULL));
        if (px[0] < -0.5 || px[0] > 639.5 || px[1] < -0.5 || px[1] > 479.5)
            continue;
        in[2 * n] = px[0], in[2 * n + 1] = px[1];
        ideal[2 * n] = c.fx * p.x + c.cx, ideal[2 * n + 1] = c.fy * p.y + c.cy;
        ++n;
    }
    KT_ASSERT(kt_camera_undistort_pixels(&c, in, out, n) == 0);
    double worst_ideal = 0.0;
    for (size_t i = 0; i < n; ++i)
        worst_ideal = fmax(worst_ideal, hypot(out[2 * i] - ideal[2 * i], out[2 * i + 1] - ideal[2 * i + 1]));
    printf("  opencv sample: undistorted vs ideal pixel max error %.3g px\n", worst_ideal);
    KT_ASSERT_MSG(worst_ideal < 1e-6, "max error %g px", worst_ideal);
    /* in place */
    KT_ASSERT(kt_camera_undistort_pixels(&c, in, in, n) == 0);
    KT_ASSERT(memcmp(in, out, n * 2 * sizeof(double)) == 0);
}

KT_TEST(round_trip_rational_model)
{
    kt_camera c = rational_camera();
    size_t failures;
    double worst = pixel_round_trip_max_error(&c, &failures);
    printf("  rational 8-coefficient: pixel -> ray -> pixel max error %.3g px\n", worst);
    KT_ASSERT(failures == 0);
    KT_ASSERT_MSG(worst < 1e-6, "max error %g px", worst);
}

KT_TEST(undistort_meets_documented_tolerance)
{
    kt_camera c = opencv_sample_camera();
    rng r = {7};
    for (int i = 0; i < 5000; ++i) {
        double d[2] = {rng_uniform(&r, -0.65, 0.6), rng_uniform(&r, -0.45, 0.5)}, x[2], back[2];
        KT_ASSERT(kt_camera_undistort_normalized(&c, d, x));
        KT_ASSERT(kt_camera_distort(&c, x, back, NULL));
        KT_ASSERT(hypot(back[0] - d[0], back[1] - d[1]) <= KT_CAMERA_UNDISTORT_TOLERANCE);
    }
}

/* k1 = -0.5 alone: the radial map r (1 - r^2 / 2) peaks at r = sqrt(2/3) with value
 * 0.544, so a distorted radius of 0.7 has no preimage; it must fail, not return garbage. */
KT_TEST(undistort_without_preimage_fails)
{
    kt_camera c = hand_camera();
    c.distortion[0] = -0.5;
    c.distortion_count = 5;
    double good[2] = {0.2, -0.1}, x[2] = {123.0, 456.0};
    double bad[2] = {0.7, 0.0};
    KT_ASSERT(!kt_camera_undistort_normalized(&c, bad, x));
    KT_ASSERT(x[0] == 123.0 && x[1] == 456.0);
    double px[4] = {c.fx * good[0] + c.cx, c.fy * good[1] + c.cy, c.fx * bad[0] + c.cx, c.cy}, out[4];
    KT_ASSERT(kt_camera_undistort_pixels(&c, px, out, 2) == 1);
    KT_ASSERT(isfinite(out[0]) && isfinite(out[1]) && isnan(out[2]) && isnan(out[3]));
    kt_vec3 ray = {9, 9, 9};
    KT_ASSERT(!kt_camera_unproject(&c, px + 2, &ray));
    KT_ASSERT(ray.x == 9 && ray.y == 9 && ray.z == 9);
    const double nan_px[2] = {NAN, 1.0};
    KT_ASSERT(!kt_camera_unproject(&c, nan_px, &ray));
}

/* --- Jacobian ------------------------------------------------------------------------ */

static void check_jacobian(int *kt__failed, const kt_camera *c, kt_vec3 p)
{
    double px[2], jac[6];
    KT_ASSERT(kt_camera_project_camera(c, p, px, jac));
    double scale = 0.0;
    for (int i = 0; i < 6; ++i)
        scale = fmax(scale, fabs(jac[i]));
    for (int k = 0; k < 3; ++k) {
        double h = 1e-6 * p.z;
        kt_vec3 a = p, b = p;
        double *ak = k == 0 ? &a.x : (k == 1 ? &a.y : &a.z), *bk = k == 0 ? &b.x : (k == 1 ? &b.y : &b.z);
        *ak += h;
        *bk -= h;
        double pa[2], pb[2];
        KT_ASSERT(kt_camera_project_camera(c, a, pa, NULL) && kt_camera_project_camera(c, b, pb, NULL));
        for (int row = 0; row < 2; ++row) {
            double fd = (pa[row] - pb[row]) / (2.0 * h);
            KT_ASSERT_MSG(fabs(fd - jac[3 * row + k]) <= 1e-6 * scale, "d%c/d%c: analytic %.12g, fd %.12g",
                          row ? 'v' : 'u', "XYZ"[k], jac[3 * row + k], fd);
        }
    }
}

KT_TEST(jacobian_matches_finite_differences)
{
    kt_camera cams[4] = {hand_camera(), opencv_sample_camera(), rational_camera(), opencv_sample_camera()};
    cams[3].distortion[2] = 0.02; /* strong tangential terms exercise the off-diagonal */
    cams[3].distortion[3] = -0.03;
    rng r = {2024};
    for (int ci = 0; ci < 4; ++ci)
        for (int i = 0; i < 300; ++i) {
            double z = rng_uniform(&r, 0.3, 8.0);
            kt_vec3 p = kt_vec3_make(rng_uniform(&r, -0.7, 0.7) * z, rng_uniform(&r, -0.55, 0.55) * z, z);
            check_jacobian(kt__failed, &cams[ci], p);
            if (*kt__failed)
                return;
        }
    /* The distortion map's own 2x2 Jacobian. */
    kt_camera c = rational_camera();
    for (int i = 0; i < 200; ++i) {
        double x[2] = {rng_uniform(&r, -0.8, 0.8), rng_uniform(&r, -0.6, 0.6)}, d[2], j[4];
        KT_ASSERT(kt_camera_distort(&c, x, d, j));
        for (int k = 0; k < 2; ++k) {
            double a[2] = {x[0], x[1]}, b[2] = {x[0], x[1]}, da[2], db[2];
            a[k] += 1e-7;
            b[k] -= 1e-7;
            KT_ASSERT(kt_camera_distort(&c, a, da, NULL) && kt_camera_distort(&c, b, db, NULL));
            KT_ASSERT_NEAR((da[0] - db[0]) / 2e-7, j[k], 1e-7);
            KT_ASSERT_NEAR((da[1] - db[1]) / 2e-7, j[2 + k], 1e-7);
        }
    }
}

/* --- behind the camera --------------------------------------------------------------- */

KT_TEST(points_behind_camera_flagged)
{
    kt_camera c = opencv_sample_camera();
    double px[2] = {-1.0, -2.0}, jac[6] = {7, 7, 7, 7, 7, 7};
    const kt_vec3 bad[] = {{0.1, 0.2, -1.0}, {0.0, 0.0, 0.0}, {0.1, 0.1, -1e-300}, {0.0, 0.0, NAN},
                           {NAN, 0.0, 1.0}, {0.0, INFINITY, 1.0}, {0.0, 0.0, INFINITY}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        KT_ASSERT_MSG(!kt_camera_project_camera(&c, bad[i], px, jac), "point %zu", i);
        KT_ASSERT(px[0] == -1.0 && px[1] == -2.0 && jac[0] == 7 && jac[5] == 7);
    }
    /* In world coordinates: a camera at (0, 1.5, 3) looking at the origin does not see a
     * point behind its back, even one whose mirror image would fall in the image. */
    c.world_from_camera = kt_camera_pose_look_at(kt_vec3_make(0, 1.5, 3), kt_vec3_zero(), kt_vec3_make(0, 1, 0));
    KT_ASSERT(kt_camera_project(&c, kt_vec3_zero(), px, NULL));
    KT_ASSERT(!kt_camera_project(&c, kt_vec3_make(0, 3.0, 6.0), px, NULL));
    /* the rational model's pole: 1 + k4 r^2 <= 0 */
    kt_camera pole = hand_camera();
    pole.distortion[5] = -4.0;
    pole.distortion_count = 8;
    KT_ASSERT(kt_camera_project_camera(&pole, kt_vec3_make(0.1, 0.0, 1.0), px, NULL));
    KT_ASSERT(!kt_camera_project_camera(&pole, kt_vec3_make(0.6, 0.0, 1.0), px, NULL));
}

/* --- the world pose ------------------------------------------------------------------ */

KT_TEST(world_pose_right_way_round)
{
    kt_camera c = opencv_sample_camera();
    /* Built by hand: forward f = (0, -1.5, -3) / |..|, right = (1, 0, 0),
     * down = f x right = (0, -3, 1.5) / |..|; the columns of world_from_camera. */
    double n = sqrt(1.5 * 1.5 + 3.0 * 3.0);
    kt_mat3 r = {{1, 0, 0, 0, -3.0 / n, 1.5 / n, 0, -1.5 / n, -3.0 / n}};
    c.world_from_camera = kt_xform_make(kt_vec3_make(0, 1.5, 3), kt_quat_from_mat3(&r));
    KT_ASSERT_OK(kt_camera_validate(&c));
    double px[2];
    KT_ASSERT(kt_camera_project(&c, kt_vec3_zero(), px, NULL));
    KT_ASSERT_NEAR(px[0], c.cx, 1e-9);
    KT_ASSERT_NEAR(px[1], c.cy, 1e-9);
    kt_vec3 pc = kt_camera_to_camera(&c, kt_vec3_zero());
    KT_ASSERT_VEC3_NEAR(pc, kt_vec3_make(0, 0, n), 1e-12);
    /* world +X is image right, world +Y (up) is image up (smaller v) */
    KT_ASSERT(kt_camera_project(&c, kt_vec3_make(0.2, 0, 0), px, NULL));
    KT_ASSERT(px[0] > c.cx + 10.0 && fabs(px[1] - c.cy) < 1.0);
    KT_ASSERT(kt_camera_project(&c, kt_vec3_make(0, 0.2, 0), px, NULL));
    KT_ASSERT(px[1] < c.cy - 10.0 && fabs(px[0] - c.cx) < 1.0); /* tangential terms shift u a little */
    /* look_at gives the same pose */
    kt_xform la = kt_camera_pose_look_at(kt_vec3_make(0, 1.5, 3), kt_vec3_zero(), kt_vec3_make(0, 1, 0));
    KT_ASSERT_QUAT_NEAR(la.q, c.world_from_camera.q, 1e-12);
    KT_ASSERT_VEC3_NEAR(la.t, c.world_from_camera.t, 0.0);
    /* the principal point's world ray runs from the camera to the origin */
    kt_vec3 o, d;
    double pp[2] = {c.cx, c.cy};
    KT_ASSERT(kt_camera_unproject_world(&c, pp, &o, &d));
    KT_ASSERT_VEC3_NEAR(o, kt_vec3_make(0, 1.5, 3), 0.0);
    KT_ASSERT_VEC3_NEAR(d, kt_vec3_make(0, -1.5 / n, -3.0 / n), 1e-12);
}

KT_TEST(world_camera_transforms_inverse)
{
    kt_camera c = rational_camera();
    rng r = {99};
    for (int i = 0; i < 100; ++i) {
        kt_vec3 axis = kt_vec3_make(rng_uniform(&r, -1, 1), rng_uniform(&r, -1, 1), rng_uniform(&r, -1, 1));
        c.world_from_camera = kt_xform_make(kt_vec3_make(rng_uniform(&r, -5, 5), rng_uniform(&r, 0, 3), rng_uniform(&r, -5, 5)),
                                            kt_quat_from_axis_angle(axis, rng_uniform(&r, -3, 3)));
        kt_vec3 p = kt_vec3_make(rng_uniform(&r, -2, 2), rng_uniform(&r, -2, 2), rng_uniform(&r, -2, 2));
        KT_ASSERT_VEC3_NEAR(kt_camera_to_world(&c, kt_camera_to_camera(&c, p)), p, 1e-12);
        KT_ASSERT_VEC3_NEAR(kt_camera_to_camera(&c, p), kt_xform_point(kt_xform_inverse(c.world_from_camera), p), 1e-12);
        /* a world point on a pixel's world ray projects back onto that pixel */
        double px[2] = {rng_uniform(&r, 0, 1280), rng_uniform(&r, 0, 720)}, back[2];
        kt_vec3 o, d;
        KT_ASSERT(kt_camera_unproject_world(&c, px, &o, &d));
        KT_ASSERT(kt_camera_project(&c, kt_vec3_madd(o, d, rng_uniform(&r, 0.5, 10)), back, NULL));
        KT_ASSERT_NEAR(back[0], px[0], 1e-7);
        KT_ASSERT_NEAR(back[1], px[1], 1e-7);
    }
}

/* --- validation ---------------------------------------------------------------------- */

KT_TEST(validate_accepts_good_cameras)
{
    kt_camera a = hand_camera(), b = opencv_sample_camera(), c = rational_camera();
    KT_ASSERT_OK(kt_camera_validate(&a));
    KT_ASSERT_OK(kt_camera_validate(&b));
    KT_ASSERT_OK(kt_camera_validate(&c));
}

KT_TEST(validate_rejects_invalid_cameras)
{
    static const struct {
        int field;
        double value;
        const char *expect;
    } cases[] = {
        {0, 0, "image size must be positive"},       {1, -3, "image size must be positive"},
        {2, 0.0, "fx and fy must be finite and positive"}, {3, -1.0, "fx and fy must be finite and positive"},
        {2, INFINITY, "fx and fy"},                  {3, NAN, "fx and fy"},
        {4, NAN, "cx and cy must be finite"},        {5, INFINITY, "cx and cy"},
        {6, NAN, "distortion[0] must be finite"},    {7, 6, "distortion_count must be 0, 4, 5 or 8"},
        {8, 0.1, "distortion[6] is 0.1 but distortion_count is 5"},
        {9, 0.9, "rotation must be a unit quaternion"}, {9, 0.0, "rotation must be a unit quaternion"},
        {10, NAN, "position must be finite"},        {11, -0.1, "rms must be finite and >= 0"},
        {11, NAN, "rms"},
    };
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_camera_validate(NULL));
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        kt_camera c = opencv_sample_camera();
        double v = cases[i].value;
        switch (cases[i].field) {
        case 0: c.width = (int)v; break;
        case 1: c.height = (int)v; break;
        case 2: c.fx = v; break;
        case 3: c.fy = v; break;
        case 4: c.cx = v; break;
        case 5: c.cy = v; break;
        case 6: c.distortion[0] = v; break;
        case 7: c.distortion_count = (size_t)v; break;
        case 8: c.distortion[6] = v; break;
        case 9: c.world_from_camera.q = kt_quat_scale(kt_quat_identity(), v); break;
        case 10: c.world_from_camera.t.y = v; break;
        default: c.rms = v; break;
        }
        KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_camera_validate(&c));
        KT_ASSERT_MSG(strstr(kt_status_detail(), cases[i].expect) != NULL, "case %zu: %s", i, kt_status_detail());
    }
    /* just inside the rotation tolerance is fine, and the rotation then is exact */
    kt_camera c = opencv_sample_camera();
    c.world_from_camera.q = kt_quat_scale(kt_quat_from_axis_angle(kt_vec3_make(0, 1, 0), 0.5), 1.0 + 5e-7);
    KT_ASSERT_OK(kt_camera_validate(&c));
    kt_vec3 p = kt_camera_to_camera(&c, kt_vec3_make(1, 2, 3));
    KT_ASSERT_NEAR(kt_vec3_norm(p), sqrt(14.0), 1e-14);
}

/* --- camera.json --------------------------------------------------------------------- */

static int cameras_equal(const kt_camera *a, const kt_camera *b)
{
    if (a->width != b->width || a->height != b->height || a->fx != b->fx || a->fy != b->fy || a->cx != b->cx ||
        a->cy != b->cy || a->distortion_count != b->distortion_count || a->rms != b->rms ||
        a->frame_offset != b->frame_offset)
        return 0;
    for (int i = 0; i < KT_CAMERA_DISTORTION_MAX; ++i)
        if (a->distortion[i] != b->distortion[i])
            return 0;
    kt_xform x = a->world_from_camera, y = b->world_from_camera;
    return x.t.x == y.t.x && x.t.y == y.t.y && x.t.z == y.t.z && x.q.x == y.q.x && x.q.y == y.q.y &&
           x.q.z == y.q.z && x.q.w == y.q.w;
}

KT_TEST(json_round_trip_equal)
{
    const char *path = KT_TEST_TMP "/camera_round_trip.json";
    kt_camera cams[3] = {rational_camera(), opencv_sample_camera(), hand_camera()};
    cams[0].world_from_camera = kt_camera_pose_look_at(kt_vec3_make(0.1, 1.5, 3), kt_vec3_make(0, 1, 0),
                                                       kt_vec3_make(0, 1, 0));
    cams[0].rms = 0.196334638;
    cams[0].frame_offset = -17;
    cams[1].world_from_camera.t = kt_vec3_make(1.0 / 3.0, -2e-9, 1e5);
    cams[1].frame_offset = 4000000000ll;
    for (int i = 0; i < 3; ++i) {
        kt_camera back;
        memset(&back, 0xab, sizeof back);
        KT_ASSERT_OK(kt_camera_write(&cams[i], path));
        KT_ASSERT_OK(kt_camera_read(path, &back));
        KT_ASSERT_MSG(cameras_equal(&cams[i], &back), "camera %d differs after the round trip", i);
    }
    /* an invalid camera writes nothing and leaves the good file */
    kt_camera bad = rational_camera();
    bad.fx = -1.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_camera_write(&bad, path));
    kt_camera back;
    KT_ASSERT_OK(kt_camera_read(path, &back));
    KT_ASSERT(cameras_equal(&cams[2], &back));
    KT_ASSERT_STATUS(KT_ERR_IO, kt_camera_write(&cams[0], KT_TEST_TMP "/no_such_dir/camera.json"));
    KT_ASSERT(unlink(path) == 0);
}

KT_TEST(json_reads_documented_example)
{
    kt_camera c;
    KT_ASSERT_OK(kt_camera_read_string("{\n"
                                       "  \"image_size\": [640, 480],\n"
                                       "  \"intrinsics\": {\"fx\": 532.8, \"fy\": 532.9, \"cx\": 342.5, \"cy\": 233.9},\n"
                                       "  \"distortion\": [-0.28, 0.029, 0.0012, -0.00014, 0.15],\n"
                                       "  \"pose\": {\"position\": [0, 1.5, 3], \"rotation\": [0, 0, 0, 1]},\n"
                                       "  \"rms\": 0.196,\n"
                                       "  \"frame_offset\": 0\n"
                                       "}\n",
                                       "camera.json", &c));
    KT_ASSERT(c.width == 640 && c.height == 480 && c.fx == 532.8 && c.cy == 233.9);
    KT_ASSERT(c.distortion_count == 5 && c.distortion[4] == 0.15 && c.distortion[5] == 0.0);
    KT_ASSERT(c.world_from_camera.t.y == 1.5 && c.world_from_camera.q.w == 1.0 && c.rms == 0.196);
    /* distortion, rms and frame_offset are optional */
    KT_ASSERT_OK(kt_camera_read_string("{\"image_size\": [2, 1], \"intrinsics\": {\"fx\": 1, \"fy\": 2, \"cx\": 0, "
                                       "\"cy\": 0}, \"pose\": {\"position\": [0, 0, 0], \"rotation\": [0, 1, 0, 0]}}",
                                       NULL, &c));
    KT_ASSERT(c.distortion_count == 0 && c.rms == 0.0 && c.frame_offset == 0 && c.world_from_camera.q.y == 1.0);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_camera_read(KT_TEST_TMP "/no_such_camera.json", &c));
    KT_ASSERT(strstr(kt_status_detail(), "no_such_camera.json") != NULL);
}

#define GOOD_SIZE "\"image_size\": [640, 480]"
#define GOOD_INTR "\"intrinsics\": {\"fx\": 500, \"fy\": 500, \"cx\": 320, \"cy\": 240}"
#define GOOD_POSE "\"pose\": {\"position\": [0, 0, 0], \"rotation\": [0, 0, 0, 1]}"

KT_TEST(json_errors_with_positions)
{
    static const struct {
        const char *text, *expect;
    } cases[] = {
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n " GOOD_POSE ",\n \"lens\": 1}",
         "camera.json:4:2: unknown key 'lens' (expected one of: image_size, intrinsics, distortion, pose, rms, "
         "frame_offset)"},
        {"{" GOOD_SIZE ",\n \"intrinsics\": {\"fx\": 500, \"fy\": 500, \"cx\": 320, \"cy\": 240, \"skew\": 0},\n " GOOD_POSE "}",
         "camera.json:2:61: unknown key 'skew' in 'intrinsics' (expected one of: fx, fy, cx, cy)"},
        {"{" GOOD_SIZE ",\n \"intrinsics\": {\"fx\": -500, \"fy\": 500, \"cx\": 320, \"cy\": 240},\n " GOOD_POSE "}",
         "camera.json:2:17: key 'intrinsics.fx': focal length -500 px, expected (0, 1e7] pixels"},
        {"{" GOOD_SIZE ",\n \"intrinsics\": {\"fx\": 500, \"fy\": \"500\", \"cx\": 320, \"cy\": 240},\n " GOOD_POSE "}",
         "camera.json:2:28: key 'intrinsics.fy': expected a number, got a string"},
        {"{" GOOD_SIZE ",\n \"intrinsics\": {\"fx\": 500, \"cx\": 320, \"cy\": 240},\n " GOOD_POSE "}",
         "camera.json:2:2: missing required key 'fy' in 'intrinsics'"},
        {"{\"image_size\": [640.5, 480],\n " GOOD_INTR ",\n " GOOD_POSE "}",
         "camera.json:1:17: 'image_size[0]': image width must be a whole number of pixels in [1, 1000000], got 640.5"},
        {"{\"image_size\": [640, 0],\n " GOOD_INTR ",\n " GOOD_POSE "}",
         "camera.json:1:22: 'image_size[1]': image height must be a whole number"},
        {"{\"image_size\": [640],\n " GOOD_INTR ",\n " GOOD_POSE "}",
         "camera.json:1:2: key 'image_size': expected 2 numbers, got 1"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n \"distortion\": [0.1, 0, 0, 0, 0, 0],\n " GOOD_POSE "}",
         "camera.json:3:2: key 'distortion': expected 0, 4, 5 or 8 coefficients k1 k2 p1 p2 [k3 [k4 k5 k6]], got 6"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n \"distortion\": [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0],\n " GOOD_POSE "}",
         "got 12 (thin-prism and tilt terms are not supported)"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n \"distortion\": [0, 0, null, 0],\n " GOOD_POSE "}",
         "camera.json:3:23: 'distortion[2]': expected a number, got null"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n \"pose\": {\"position\": [0, 0, 0], \"rotation\": [0, 0, 0, 0.9]}}",
         "camera.json:3:34: key 'pose.rotation': expected a unit quaternion [x, y, z, w] (|q| within 1e-6 of 1), got "
         "|q| = 0.9"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n \"pose\": {\"position\": [0, 0, 0], \"rotation\": [0, 0, 0, 1], "
         "\"frame\": \"world\"}}",
         "camera.json:3:60: unknown key 'frame' in 'pose' (expected one of: position, rotation)"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR "}", "camera.json:1:1: missing required key 'pose'"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n " GOOD_POSE ",\n \"rms\": -0.5}",
         "camera.json:4:2: key 'rms': reprojection RMS must be >= 0 (pixels), got -0.5"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n " GOOD_POSE ",\n \"frame_offset\": 1.5}", "camera.json:4:2: key 'frame_offset'"},
        {"{" GOOD_SIZE ",\n " GOOD_INTR ",\n " GOOD_POSE ",\n}", "camera.json:4:"},
        {"[1, 2]", "camera.json:1:1: expected an object with the camera's keys, got an array"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; ++i) {
        kt_camera c = hand_camera(), before = c;
        KT_ASSERT_STATUS(KT_ERR_PARSE, kt_camera_read_string(cases[i].text, "camera.json", &c));
        KT_ASSERT_MSG(strstr(kt_status_detail(), cases[i].expect) != NULL, "case %zu: got \"%s\", expected \"%s\"", i,
                      kt_status_detail(), cases[i].expect);
        KT_ASSERT_MSG(cameras_equal(&c, &before), "case %zu: output changed on failure", i);
    }
}

KT_TEST_MAIN(project_pinhole_by_hand, project_k1_by_hand, project_tangential_by_hand, project_rational_by_hand,
             project_scale_invariant_along_ray, round_trip_opencv_sample_calibration, round_trip_rational_model,
             undistort_meets_documented_tolerance, undistort_without_preimage_fails,
             jacobian_matches_finite_differences, points_behind_camera_flagged, world_pose_right_way_round,
             world_camera_transforms_inverse, validate_accepts_good_cameras, validate_rejects_invalid_cameras,
             json_round_trip_equal, json_reads_documented_example, json_errors_with_positions)
