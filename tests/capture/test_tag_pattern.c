/* tests/capture/test_tag_pattern.c: kt_tag_pattern_get, checked by drawing the pattern and
 * detecting it with the real AprilTag detector: the id comes back and the corners come back
 * in the order capture/markerset.h documents (bottom-left, bottom-right, top-right, top-left
 * of the upright tag). */
#include <string.h>

#include "capture/detect.h"
#include "capture/image.h"
#include "tests/kt_test.h"

#define CELL 12
#define MARGIN 40

/* The pattern drawn upright, CELL pixels per cell, on a white margin. */
static kt_image *draw(const kt_tag_pattern *p)
{
    int side = p->total_width * CELL + 2 * MARGIN;
    kt_image *img = NULL;
    if (kt_image_create(side, side, &img) != KT_OK)
        return NULL;
    memset(img->buf, 255, img->stride * (size_t)side);
    for (int y = 0; y < p->total_width * CELL; ++y)
        for (int x = 0; x < p->total_width * CELL; ++x)
            img->buf[(size_t)(y + MARGIN) * img->stride + (size_t)(x + MARGIN)] =
                p->cells[(y / CELL) * p->total_width + x / CELL];
    return img;
}

static void check_family(int *kt__failed, const char *family, const int *ids, size_t id_count)
{
    kt_tag_detector_options o;
    memset(&o, 0, sizeof o);
    o.family = family;
    o.quad_decimate = 1.0;
    kt_tag_detector *det = NULL;
    KT_ASSERT_STATUS(kt_tag_detector_create(&o, &det), KT_OK);
    for (size_t k = 0; k < id_count; ++k) {
        kt_tag_pattern p;
        KT_ASSERT_STATUS(kt_tag_pattern_get(family, ids[k], &p), KT_OK);
        KT_ASSERT(p.total_width > p.width_at_border);
        kt_image *img = draw(&p);
        KT_ASSERT(img != NULL);
        kt_tag_detection *d = NULL;
        size_t n = 0;
        KT_ASSERT_STATUS(kt_tag_detector_detect(det, img, &d, &n), KT_OK);
        KT_ASSERT(n == 1);
        KT_ASSERT(d[0].id == ids[k]);
        /* The black square's corners in pixels (cell edges, so the pixel-centre shift of
         * half a pixel does not matter at this tolerance). */
        double lo = MARGIN + p.border_start * CELL, hi = lo + p.width_at_border * CELL;
        const double expect[4][2] = {{lo, hi}, {hi, hi}, {hi, lo}, {lo, lo}};
        for (int c = 0; c < 4; ++c) {
            KT_ASSERT_NEAR(d[0].corners[c][0], expect[c][0], 1.0);
            KT_ASSERT_NEAR(d[0].corners[c][1], expect[c][1], 1.0);
        }
        kt_image_destroy(img);
    }
    kt_tag_detector_destroy(det);
}

KT_TEST(tag36h11_patterns_detect_with_documented_corner_order)
{
    static const int ids[] = {0, 1, 7, 23, 586};
    check_family(kt__failed, "tag36h11", ids, sizeof ids / sizeof ids[0]);
    size_t count = 0;
    KT_ASSERT_STATUS(kt_tag_family_code_count("tag36h11", &count), KT_OK);
    KT_ASSERT(count == 587);
}

KT_TEST(other_families_detect)
{
    static const int ids[] = {0, 5};
    check_family(kt__failed, "tag25h9", ids, 2);
    check_family(kt__failed, "tag16h5", ids, 2);
}

KT_TEST(bad_family_and_id_are_errors)
{
    kt_tag_pattern p;
    KT_ASSERT_STATUS(kt_tag_pattern_get("tag99h1", 0, &p), KT_ERR_NOT_FOUND);
    KT_ASSERT_STATUS(kt_tag_pattern_get("tag36h11", 587, &p), KT_ERR_INVALID_ARG);
    KT_ASSERT_STATUS(kt_tag_pattern_get("tag36h11", -1, &p), KT_ERR_INVALID_ARG);
    size_t n = 0;
    KT_ASSERT_STATUS(kt_tag_family_code_count(NULL, &n), KT_ERR_NOT_FOUND);
}

KT_TEST_MAIN(tag36h11_patterns_detect_with_documented_corner_order, other_families_detect,
             bad_family_and_id_are_errors)
