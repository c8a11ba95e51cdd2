/* docs/readme_image: renders the picture README.md shows (docs/images/walk_frame.png) — one
 * frame of the built-in walk, wearing the 36-tag default markerset, seen by camera 0 of
 * the default rig (datasets/render.h) — writes it as PNG (capture/image.h) into the
 * scratch folder and checks the file and the render: the PNG reads back pixel for pixel,
 * a quarter of the tags or more are visible, and every visible tag shows its printed
 * black and white.
 * To refresh the committed picture: cp build/tests/tmp/walk_frame.png docs/images/. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/image.h"
#include "datasets/render.h"
#include "datasets/sample_markerset.h"
#include "datasets/sample_motion.h"
#include "tests/kt_test.h"
#include "solver/humanoid.h"

#define FRAME 0

KT_TEST(readme_image_renders_and_round_trips)
{
    kt_skeleton *actor = NULL;
    kt_motion *walk = NULL;
    kt_markerset *ms = NULL;
    kt_render_scene *scene = NULL;
    kt_image *img = NULL, *back = NULL;
    kt_render_tag_truth *truth = NULL;
    KT_ASSERT_STATUS(KT_OK, kt_humanoid_create(&actor));
    KT_ASSERT_STATUS(KT_OK, kt_sample_motion_create(KT_SAMPLE_WALK, actor, 30.0, 2.0, &walk));
    KT_ASSERT_STATUS(KT_OK, kt_sample_markerset_create(actor, &ms));
    kt_render_rig_options rig = {0};
    rig.width = 1280;
    rig.height = 720;
    rig.radius = 3.0; /* the whole body in view, tags 20-50 px across */
    rig.start_deg = 30.0; /* off the axis of the walk, so limbs do not hide each other */
    kt_camera cam;
    KT_ASSERT_STATUS(KT_OK, kt_render_rig_default(1, &rig, &cam));
    kt_render_options opt = {0};
    opt.noise_sigma = 1.0;
    opt.seed = 7;
    KT_ASSERT_STATUS(KT_OK, kt_render_scene_create(walk, ms, &cam, 1, &opt, &scene));
    KT_ASSERT(kt_render_scene_frame_count(scene) > FRAME);
    size_t tags = kt_render_scene_tag_count(scene);
    truth = calloc(tags, sizeof *truth);
    KT_ASSERT(truth != NULL);
    KT_ASSERT_STATUS(KT_OK, kt_image_create(cam.width, cam.height, &img));
    KT_ASSERT_STATUS(KT_OK, kt_render_scene_frame(scene, 0, FRAME, img, truth));

    size_t visible = 0, contrasted = 0;
    for (size_t t = 0; t < tags; t++) {
        if (!truth[t].visible || truth[t].size_px < 20.0)
            continue;
        visible++;
        /* A printed tag is black cells on white: both must survive lighting, the lens and
         * the noise, as the detector needs them. Darkest and brightest pixel over the
         * bounding box of the projected black square. */
        double u0 = 1e9, u1 = -1e9, v0 = 1e9, v1 = -1e9;
        for (int k = 0; k < 4; k++) {
            u0 = fmin(u0, truth[t].corners[k][0]);
            u1 = fmax(u1, truth[t].corners[k][0]);
            v0 = fmin(v0, truth[t].corners[k][1]);
            v1 = fmax(v1, truth[t].corners[k][1]);
        }
        int lo = 255, hi = 0;
        for (int v = (int)v0; v <= (int)v1; v++)
            for (int u = (int)u0; u <= (int)u1; u++) {
                if (u < 0 || v < 0 || u >= img->width || v >= img->height)
                    continue;
                int g = img->buf[(size_t)v * img->stride + (size_t)u];
                lo = g < lo ? g : lo;
                hi = g > hi ? g : hi;
            }
        if (hi - lo >= 80)
            contrasted++;
    }
    printf("readme image: %zu of %zu tags visible at >= 20 px, %zu with black and white\n", visible, tags,
           contrasted);
    /* One camera sees one side of the body: about a quarter of the tags. */
    KT_ASSERT(visible >= tags / 4);
    KT_ASSERT(contrasted == visible);

    const char *path = KT_TEST_TMP "/walk_frame.png";
    KT_ASSERT_STATUS(KT_OK, kt_image_write_png(img, path, 0.0));
    KT_ASSERT_STATUS(KT_OK, kt_image_read_gray(path, &back));
    KT_ASSERT(back->width == img->width && back->height == img->height);
    int same = 1;
    for (int v = 0; v < img->height && same; v++)
        same = memcmp(back->buf + (size_t)v * back->stride, img->buf + (size_t)v * img->stride,
                      (size_t)img->width) == 0;
    KT_ASSERT(same);

    kt_image_destroy(back);
    kt_image_destroy(img);
    free(truth);
    kt_render_scene_destroy(scene);
    kt_markerset_destroy(ms);
    kt_motion_destroy(walk);
    kt_skeleton_destroy(actor);
}

/* The picture's writer refuses a folder that does not exist, naming the path, rather than
 * leaving a stale picture looking fresh. */
KT_TEST(readme_image_into_missing_folder_is_io_error)
{
    kt_image *img = NULL;
    KT_ASSERT_STATUS(KT_OK, kt_image_create(8, 8, &img));
    const char *path = KT_TEST_TMP "/no_such_folder/walk_frame.png";
    KT_ASSERT_STATUS(KT_ERR_IO, kt_image_write_png(img, path, 0.0));
    KT_ASSERT(strstr(kt_status_detail(), "no_such_folder") != NULL);
    kt_image_destroy(img);
}

KT_TEST_MAIN(readme_image_renders_and_round_trips, readme_image_into_missing_folder_is_io_error)
