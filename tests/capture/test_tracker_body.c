/* tests/capture/test_tracker_body.c: the frame-by-frame tracker's body region
 * (capture/tracker.h, no_body_region / body_full_frame_interval) on drawn frames: two
 * tracked tags far apart, a third tag appearing between them after the first full-frame
 * pass is found on the frame it appears (with the body region off it waits for the next
 * full pass), and a tag appearing far from the tracked ones is found at the next
 * full-frame pass, body_full_frame_interval frames after the last. */
#include <string.h>

#include "capture/tracker.h"
#include "tests/kt_test.h"

#define W 1280
#define H 480
#define CELL 4 /* px per tag cell: tag36h11 is 10 cells with its quiet ring, 40 px */

/* Tags by id: A and C tracked from frame 0, B appears between them, D far right. */
enum { ID_A = 3, ID_B = 5, ID_C = 7, ID_D = 9 };

static void make_set(int *kt__failed, kt_markerset **out)
{
    kt_markerset *ms = NULL;
    KT_ASSERT_OK(kt_markerset_create("tag36h11", 0.05, &ms));
    *out = ms;
    const int ids[4] = {ID_A, ID_B, ID_C, ID_D};
    const char *bones[4] = {"hips", "spine", "head", "leftHand"}; /* one tag per bone: no body-structure recall */
    for (int i = 0; i < 4; ++i) {
        kt_markerset_tag_desc d;
        memset(&d, 0, sizeof d);
        d.id = ids[i];
        d.bone = bones[i];
        d.pose = kt_xform_identity();
        KT_ASSERT_OK(kt_markerset_add_tag(ms, &d));
    }
}

/* Draws tag `id` with its quiet ring's top-left corner at (x, y). */
static void draw_tag(int *kt__failed, kt_image *img, int id, int x, int y)
{
    kt_tag_pattern p;
    KT_ASSERT_OK(kt_tag_pattern_get("tag36h11", id, &p));
    for (int r = 0; r < p.total_width * CELL; ++r)
        for (int c = 0; c < p.total_width * CELL; ++c)
            img->buf[(size_t)(y + r) * img->stride + (size_t)(x + c)] =
                p.cells[(r / CELL) * p.total_width + c / CELL] ? 255 : 0;
}

/* Frame `k`: A and C always (moving 2 px a frame), B from frame b_from, D from d_from. */
static void draw_frame(int *kt__failed, kt_image *img, int k, int b_from, int d_from)
{
    memset(img->buf, 255, img->stride * (size_t)H);
    draw_tag(kt__failed, img, ID_A, 60 + 2 * k, 40);
    draw_tag(kt__failed, img, ID_C, 420 + 2 * k, 380);
    if (k >= b_from)
        draw_tag(kt__failed, img, ID_B, 240 + 2 * k, 210);
    if (k >= d_from)
        draw_tag(kt__failed, img, ID_D, 1150, 200);
}

static int has(const kt_tag_detection *d, size_t n, int id)
{
    for (size_t i = 0; i < n; ++i)
        if (d[i].id == id)
            return 1;
    return 0;
}

KT_TEST(tag_appearing_between_tracked_tags_is_found_on_its_first_frame)
{
    kt_markerset *ms = NULL;
    make_set(kt__failed, &ms);
    KT_ASSERT(ms != NULL && ms->tag_count == 4);
    kt_camera cam = kt_camera_make(W, H, 800.0, 800.0, 0.5 * W, 0.5 * H);
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    for (int body = 1; body >= 0; --body) {
        kt_tracker_options o;
        memset(&o, 0, sizeof o);
        o.no_body_region = !body;
        kt_tag_tracker *t = NULL;
        KT_ASSERT_OK(kt_tag_tracker_create(ms, &cam, &o, &t));
        const kt_tag_detection *d = NULL;
        size_t n = 0;
        for (int k = 0; k < 4; ++k) {
            draw_frame(kt__failed, img, k, 2, 1000);
            KT_ASSERT_OK(kt_tag_tracker_detect(t, img, k, &d, &n));
            KT_ASSERT_MSG(has(d, n, ID_A) && has(d, n, ID_C), "body %d frame %d: tracked tags lost", body, k);
            /* B is 140+ px from either tracked tag's region: only the body region (the
             * box around both) covers it before the next full pass (frame 7). */
            if (k >= 2)
                KT_ASSERT_MSG(has(d, n, ID_B) == body, "body %d frame %d: B found %d", body, k, has(d, n, ID_B));
        }
        kt_track_camera_report rep = kt_tag_tracker_report(t);
        KT_ASSERT(rep.full_frame_passes == 1);
        kt_tag_tracker_destroy(t);
    }
    kt_image_destroy(img);
    kt_markerset_destroy(ms);
}

KT_TEST(tag_far_from_the_body_waits_for_the_full_frame_pass)
{
    kt_markerset *ms = NULL;
    make_set(kt__failed, &ms);
    KT_ASSERT(ms != NULL && ms->tag_count == 4);
    kt_camera cam = kt_camera_make(W, H, 800.0, 800.0, 0.5 * W, 0.5 * H);
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    kt_tracker_options o;
    memset(&o, 0, sizeof o);
    o.body_full_frame_interval = 5;
    kt_tag_tracker *t = NULL;
    KT_ASSERT_OK(kt_tag_tracker_create(ms, &cam, &o, &t));
    const kt_tag_detection *d = NULL;
    size_t n = 0;
    for (int k = 0; k < 6; ++k) {
        draw_frame(kt__failed, img, k, 1000, 2);
        KT_ASSERT_OK(kt_tag_tracker_detect(t, img, k, &d, &n));
        /* Full passes on frames 0 and 5: D (from frame 2, 700 px right of the box) is
         * found from frame 5. */
        if (k >= 2)
            KT_ASSERT_MSG(has(d, n, ID_D) == (k >= 5), "frame %d: D found %d", k, has(d, n, ID_D));
    }
    KT_ASSERT(kt_tag_tracker_report(t).full_frame_passes == 2);
    kt_tag_tracker_destroy(t);
    /* Option ranges. */
    o.body_full_frame_interval = -1;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tracker_options_validate(&o));
    KT_ASSERT(strstr(kt_status_detail(), "body_full_frame_interval") != NULL);
    o.body_full_frame_interval = 0;
    o.body_region_pad = -0.5;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tracker_options_validate(&o));
    kt_image_destroy(img);
    kt_markerset_destroy(ms);
}

KT_TEST_MAIN(tag_appearing_between_tracked_tags_is_found_on_its_first_frame,
             tag_far_from_the_body_waits_for_the_full_frame_pass)
