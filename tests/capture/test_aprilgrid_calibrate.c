/* tests/capture/test_aprilgrid_calibrate.c: AprilGrid correspondences and calibration from
 * correspondences. The board is detected in its own rendered PNG (points where the board
 * frame says, foreign ids ignored, cornerSubPix measured against none); calibration runs on
 * views synthesised by projecting the board through a known distorted camera, with noise
 * and one corrupted view that the outlier rejection must drop. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/aprilgrid.h"
#include "capture/calibrate.h"
#include "capture/tag_sheet.h"
#include "solver/random.h"
#include "tests/kt_test.h"

static const kt_aprilgrid board = {6, 6, 0.04, 0.3, 0};

/* Detects the board in its own rendering at `dpi`; returns the worst distance between the
 * detected pixels and where the board frame puts them. */
static double flat_board_error(int *kt__failed, int half_window, size_t *points)
{
    const double dpi = 100.0, k = dpi / 0.0254;
    kt_tag_layout L;
    if (kt_aprilgrid_layout(&board, 0.0, false, &L) != KT_OK)
        return INFINITY;
    kt_image *img = NULL;
    kt_status s = kt_tag_layout_render(&L, 0, dpi, &img);
    const double ox = L.tags[0].x, oy = L.tags[0].y + board.tag_size;
    kt_tag_layout_free(&L);
    if (s != KT_OK)
        return INFINITY;
    kt_tag_detector *det = NULL;
    if (kt_aprilgrid_detector_create(0, &det) != KT_OK)
        return INFINITY;
    double obj[3 * 144], px[2 * 144];
    size_t n = 0, tags = 0;
    kt_aprilgrid_detect_options o;
    memset(&o, 0, sizeof o);
    o.subpix_half_window = half_window;
    s = kt_aprilgrid_detect(det, &board, img, &o, obj, px, 144, &n, &tags);
    kt_tag_detector_destroy(det);
    kt_image_destroy(img);
    if (s != KT_OK || tags != 36 || n != 144) {
        *kt__failed = 1;
        return INFINITY;
    }
    double worst = 0.0;
    for (size_t i = 0; i < n; ++i) {
        /* kt_camera convention: pixel centres on integers, so the page point x is at x k - 0.5 */
        const double u = (ox + obj[3 * i]) * k - 0.5, v = (oy - obj[3 * i + 1]) * k - 0.5;
        worst = fmax(worst, hypot(px[2 * i] - u, px[2 * i + 1] - v));
    }
    *points = n;
    return worst;
}

KT_TEST(board_detected_in_its_rendering)
{
    size_t n = 0;
    const double raw = flat_board_error(kt__failed, 0, &n);
    if (*kt__failed)
        return;
    const double sub = flat_board_error(kt__failed, 5, &n);
    if (*kt__failed)
        return;
    printf("flat board at 100 dpi, %zu corners: worst error %.3f px from AprilTag, %.3f px "
           "after cornerSubPix\n",
           n, raw, sub);
    KT_ASSERT(raw < 0.5);
    KT_ASSERT(sub < 0.5);
}

KT_TEST(foreign_ids_are_ignored)
{
    kt_tag_sheet_options o;
    memset(&o, 0, sizeof o);
    o.id_first = 36;
    o.id_last = 39;
    o.tag_size = 0.04;
    kt_tag_layout L;
    KT_ASSERT_OK(kt_tag_sheet_layout(&o, &L));
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_tag_layout_render(&L, 0, 60.0, &img));
    kt_tag_layout_free(&L);
    kt_tag_detector *det = NULL;
    KT_ASSERT_OK(kt_aprilgrid_detector_create(0, &det));
    double obj[3 * 144], px[2 * 144];
    size_t n = 99, tags = 99;
    KT_ASSERT_OK(kt_aprilgrid_detect(det, &board, img, NULL, obj, px, 144, &n, &tags));
    KT_ASSERT(n == 0 && tags == 0);
    /* the same tags are a board when the board starts at id 36 */
    const kt_aprilgrid shifted = {2, 2, 0.04, 0.3, 36};
    KT_ASSERT_OK(kt_aprilgrid_detect(det, &shifted, img, NULL, obj, px, 144, &n, &tags));
    KT_ASSERT(n == 16 && tags == 4);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_aprilgrid_detect(det, &board, img, NULL, obj, px, 100, &n, &tags));
    kt_tag_detector_destroy(det);
    kt_image_destroy(img);
}

static kt_camera truth_camera(void)
{
    kt_camera c = kt_camera_make(1280, 720, 910.0, 905.0, 642.3, 358.7);
    const double d[5] = {-0.28, 0.09, 0.0008, -0.0004, -0.012};
    memcpy(c.distortion, d, sizeof d);
    c.distortion_count = 5;
    return c;
}

#define VIEWS 24
#define NPTS 144

/* Largest difference, in pixels (times fx), between the two distortion maps at the rays of
 * a 20 px grid of the image with a `border` px border left out. The distortion alone: a
 * principal point a fraction of a pixel off is absorbed by the view poses, so the full
 * pixel map would measure that instead of the lens. */
static double map_difference(const kt_camera *a, const kt_camera *b, int border)
{
    double worst = 0.0;
    for (int v = border; v <= a->height - 1 - border; v += 20)
        for (int u = border; u <= a->width - 1 - border; u += 20) {
            const double px[2] = {u, v};
            kt_vec3 ray;
            double da[2], db[2];
            if (!kt_camera_unproject(a, px, &ray))
                return INFINITY;
            const double x[2] = {ray.x, ray.y};
            if (!kt_camera_distort(a, x, da, NULL) || !kt_camera_distort(b, x, db, NULL))
                return INFINITY;
            worst = fmax(worst, a->fx * hypot(da[0] - db[0], da[1] - db[1]));
        }
    return worst;
}

KT_TEST(calibration_from_synthetic_aprilgrid_views)
{
    const kt_camera cam = truth_camera();
    kt_vec3 pts[NPTS];
    kt_aprilgrid_points(&board, pts);
    const kt_vec3 centre = {0.5 * (pts[NPTS - 2].x), 0.5 * (pts[NPTS - 2].y), 0.0};
    static double obj[VIEWS][3 * NPTS], img[VIEWS][2 * NPTS];
    kt_calib_points views[VIEWS];
    kt_rng rng = kt_rng_make(7);
    const kt_quat facing = kt_quat_from_axis_angle((kt_vec3){1, 0, 0}, KT_PI);
    for (int v = 0; v < VIEWS; ++v) {
        const double ang = kt_rng_range(&rng, 0.0, 2.0 * KT_PI);
        const kt_vec3 axis = {cos(ang), sin(ang), 0.0};
        const kt_quat q = kt_quat_mul(kt_quat_from_axis_angle(axis, kt_rng_range(&rng, 0.15, 0.75)), facing);
        const double depth = kt_rng_range(&rng, 0.45, 0.9);
        const double u = kt_rng_range(&rng, 250, 1030), w = kt_rng_range(&rng, 170, 550);
        const kt_vec3 c_cam = {(u - cam.cx) / cam.fx * depth, (w - cam.cy) / cam.fy * depth, depth};
        const kt_vec3 t = kt_vec3_sub(c_cam, kt_quat_rotate(q, centre));
        size_t n = 0;
        const double noise = v == 0 ? 3.0 : 0.1; /* view 0: corrupted corners */
        for (int i = 0; i < NPTS; ++i) {
            const kt_vec3 pc = kt_vec3_add(kt_quat_rotate(q, pts[i]), t);
            double px[2];
            if (!kt_camera_project_camera(&cam, pc, px, NULL) || px[0] < 0 || px[1] < 0 ||
                px[0] > cam.width - 1 || px[1] > cam.height - 1)
                continue;
            obj[v][3 * n] = pts[i].x;
            obj[v][3 * n + 1] = pts[i].y;
            obj[v][3 * n + 2] = 0.0;
            img[v][2 * n] = px[0] + noise * kt_rng_gaussian(&rng);
            img[v][2 * n + 1] = px[1] + noise * kt_rng_gaussian(&rng);
            ++n;
        }
        views[v] = (kt_calib_points){obj[v], img[v], n};
        KT_ASSERT(n >= 40);
    }
    kt_calib_points_result r;
    KT_ASSERT_OK(kt_calibrate_points(views, VIEWS, cam.width, cam.height, NULL, &r));
    const kt_camera *c = &r.camera;
    const double e[4] = {c->fx / cam.fx - 1, c->fy / cam.fy - 1, c->cx / cam.cx - 1, c->cy / cam.cy - 1};
    /* Over the middle of the image, where the views put most corners, and
     * over the whole image, where the corners are extrapolated. */
    const double map = map_difference(&cam, c, 120), map_all = map_difference(&cam, c, 0);
    printf("synthetic AprilGrid, %d views (0.1 px noise, view 0 at 3 px): rms %.3f px, %d rounds, "
           "%zu rejected (view 0 rms %.2f), coverage %.0f %%\n  relative errors fx %.2e fy %.2e "
           "cx %.2e cy %.2e, distortion maps within %.3f px (120 px border left out), %.3f px over the whole image\n",
           VIEWS, c->rms, r.rounds, r.rejected_count, r.view_rms[0], 100 * r.coverage, e[0], e[1],
           e[2], e[3], map, map_all);
    KT_ASSERT(r.rejected[0]);
    KT_ASSERT(r.rejected_count == 1);
    for (int i = 0; i < 4; ++i)
        KT_ASSERT(fabs(e[i]) < 0.005);
    KT_ASSERT(map < 0.1);
    KT_ASSERT(c->rms < 0.2);
    kt_calib_points_result_free(&r);

    /* rational model, outlier rejection off: 8 coefficients, view 0 kept and visible */
    kt_calib_points_options o;
    memset(&o, 0, sizeof o);
    o.flags = KT_CALIB_RATIONAL_MODEL;
    o.outlier_factor = -1.0;
    KT_ASSERT_OK(kt_calibrate_points(views, VIEWS, cam.width, cam.height, &o, &r));
    KT_ASSERT(r.camera.distortion_count == 8 && r.rejected_count == 0 && r.rounds == 1);
    KT_ASSERT(r.view_rms[0] > 5.0 * r.view_rms[1]);
    kt_calib_points_result_free(&r);

    memset(&r, 0, sizeof r);
    views[3].count = 3;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_calibrate_points(views, VIEWS, 1280, 720, NULL, &r));
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, kt_calibrate_points(views, 2, 1280, 720, NULL, &r));
    KT_ASSERT(r.view_rms == NULL);
}

KT_TEST_MAIN(board_detected_in_its_rendering, foreign_ids_are_ignored,
             calibration_from_synthetic_aprilgrid_views)
