/* tests/datasets/test_render_board.c: the planar-target renderer for calibration videos:
 * a board printed with two AprilTags, tilted in front of a distorted camera, detected by
 * the real detector at the projections of its printed corners; the video round trip. */
#include <stdio.h>
#include <string.h>

#include "capture/detect.h"
#include "capture/video.h"
#include "datasets/render.h"
#include "tests/kt_test.h"

#define TEX_W 800
#define TEX_H 600
#define CELL 20
#define BOARD_W 0.4
#define BOARD_H 0.3

static const int tag_ids[2] = {3, 11};
static const int tag_x0[2] = {100, 450}; /* texel of each printed square's top-left */
static const int tag_y0 = 150;

static kt_image *board_texture(void)
{
    kt_image *img = NULL;
    if (kt_image_create(TEX_W, TEX_H, &img) != KT_OK)
        return NULL;
    memset(img->buf, 240, img->stride * TEX_H);
    for (int k = 0; k < 2; ++k) {
        kt_tag_pattern p;
        if (kt_tag_pattern_get("tag36h11", tag_ids[k], &p) != KT_OK)
            return img;
        for (int y = 0; y < p.total_width * CELL; ++y)
            for (int x = 0; x < p.total_width * CELL; ++x)
                img->buf[(size_t)(tag_y0 + y) * img->stride + (size_t)(tag_x0[k] + x)] =
                    p.cells[(y / CELL) * p.total_width + x / CELL] ? 240 : 15;
    }
    return img;
}

static kt_camera test_camera(void)
{
    kt_camera c = kt_camera_make(640, 480, 620, 620, 322, 236);
    c.distortion[0] = -0.12;
    c.distortion[1] = 0.03;
    c.distortion_count = 5;
    return c;
}

static kt_xform board_pose(double tilt)
{
    /* The board's centre 0.55 m ahead, tilted about the vertical. */
    kt_quat q = kt_quat_from_axis_angle(kt_vec3_make(0, 1, 0), tilt);
    kt_vec3 centre = kt_quat_rotate(q, kt_vec3_make(BOARD_W / 2, BOARD_H / 2, 0));
    return kt_xform_make(kt_vec3_sub(kt_vec3_make(0.02, 0.0, 0.55), centre), q);
}

/* Matches the detections to the printed corners' projections; returns the max error. */
static double corner_error(const kt_camera *cam, kt_xform pose, const kt_tag_detection *d, size_t n, int *matched)
{
    double worst = 0.0;
    *matched = 0;
    for (int k = 0; k < 2; ++k) {
        /* 36h11: the black square spans cells 1..9 of 10. */
        double lo = tag_x0[k] + CELL, hi = tag_x0[k] + 9 * CELL, top = tag_y0 + CELL, bot = tag_y0 + 9 * CELL;
        const double tex[4][2] = {{lo, bot}, {hi, bot}, {hi, top}, {lo, top}};
        for (size_t i = 0; i < n; ++i) {
            if (d[i].id != tag_ids[k])
                continue;
            ++*matched;
            for (int c = 0; c < 4; ++c) {
                kt_vec3 pb = kt_vec3_make(tex[c][0] * BOARD_W / TEX_W, tex[c][1] * BOARD_H / TEX_H, 0.0);
                double px[2];
                if (!kt_camera_project_camera(cam, kt_xform_point(pose, pb), px, NULL))
                    return INFINITY;
                worst = fmax(worst, hypot(d[i].corners[c][0] - 0.5 - px[0], d[i].corners[c][1] - 0.5 - px[1]));
            }
        }
    }
    return worst;
}

KT_TEST(board_frames_detect_at_the_projected_corners)
{
    kt_image *tex = board_texture();
    KT_ASSERT(tex != NULL);
    kt_camera cam = test_camera();
    kt_render_board board = {tex, BOARD_W, BOARD_H};
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(640, 480, &img));
    kt_tag_detector *det = NULL;
    KT_ASSERT_OK(kt_tag_detector_create(NULL, &det));
    const double tilts[3] = {-0.5, 0.0, 0.6};
    for (int i = 0; i < 3; ++i) {
        kt_render_options o = {0};
        o.noise_sigma = 1.5;
        o.seed = (uint64_t)i;
        KT_ASSERT_OK(kt_render_board_frame(&cam, &board, board_pose(tilts[i]), &o, (uint64_t)i, img));
        kt_tag_detection *d = NULL;
        size_t n = 0;
        KT_ASSERT_OK(kt_tag_detector_detect(det, img, &d, &n));
        int matched = 0;
        double e = corner_error(&cam, board_pose(tilts[i]), d, n, &matched);
        printf("board tilt %.1f rad: %d of 2 tags, max corner error %.3f px\n", tilts[i], matched, e);
        KT_ASSERT(matched == 2);
        KT_ASSERT(e <= 0.5);
    }
    kt_tag_detector_destroy(det);
    kt_image_destroy(img);
    kt_image_destroy(tex);
}

KT_TEST(board_video_has_one_frame_per_pose_and_bad_input_fails)
{
    kt_image *tex = board_texture();
    KT_ASSERT(tex != NULL);
    kt_camera cam = test_camera();
    kt_render_board board = {tex, BOARD_W, BOARD_H};
    kt_xform poses[5];
    for (int i = 0; i < 5; ++i)
        poses[i] = board_pose(-0.4 + 0.2 * i);
    char path[512];
    snprintf(path, sizeof path, "%s/render_board.avi", KT_TEST_TMP);
    kt_render_options o = {0};
    o.blur_samples = 3;
    KT_ASSERT_OK(kt_render_board_video(&cam, &board, poses, 5, 15.0, &o, path));
    kt_video_reader *r = NULL;
    KT_ASSERT_OK(kt_video_open(path, &r));
    kt_video_info in = kt_video_reader_info(r);
    kt_video_close(r);
    KT_ASSERT(in.frame_count == 5 && in.width == 640 && in.height == 480);
    KT_ASSERT_NEAR(in.frame_rate, 15.0, 1e-9);
    board.width = 0.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_board_video(&cam, &board, poses, 5, 15.0, &o, path));
    board.width = BOARD_W;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_board_video(&cam, &board, poses, 0, 15.0, &o, path));
    KT_ASSERT_STATUS(KT_ERR_IO,
                     kt_render_board_video(&cam, &board, poses, 5, 15.0, &o, KT_TEST_TMP "/no_such_dir/b.avi"));
    kt_image_destroy(tex);
}

KT_TEST_MAIN(board_frames_detect_at_the_projected_corners, board_video_has_one_frame_per_pose_and_bad_input_fails)
