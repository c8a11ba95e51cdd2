/* tests/capture/test_tag_sheet.c: printable tag sheets and AprilGrid boards. The PNG of a
 * sheet and of a board, read back from disk, is detected by the real AprilTag detector with
 * every id and the corners where the layout puts them; the SVG has the physical size and
 * the black cells the patterns say; bad options are errors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/detect.h"
#include "capture/image.h"
#include "capture/tag_sheet.h"
#include "core/atomic_file.h"
#include "tests/kt_test.h"

#define MM 0.001

/* Detects the written PNG and checks every tag of `L` on page 0 is found with its corners
 * within tol px of the layout; returns the worst corner error through *worst. */
static void check_png(int *kt__failed, const kt_tag_layout *L, double dpi, double quad_sigma,
                      const char *path, double *worst)
{
    KT_ASSERT_OK(kt_tag_layout_write_png(L, 0, dpi, path));
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_read_gray(path, &img));
    const double k = dpi / 0.0254;
    KT_ASSERT(img->width == (int)ceil(L->page_width * k - 1e-6));
    kt_tag_detector_options o;
    memset(&o, 0, sizeof o);
    o.family = L->family;
    o.quad_sigma = quad_sigma;
    kt_tag_detector *det = NULL;
    KT_ASSERT_OK(kt_tag_detector_create(&o, &det));
    kt_tag_detection *d = NULL;
    size_t n = 0;
    KT_ASSERT_OK(kt_tag_detector_detect(det, img, &d, &n));
    size_t on_page = 0;
    *worst = 0.0;
    for (size_t i = 0; i < L->tag_count; ++i) {
        const kt_sheet_tag *t = &L->tags[i];
        if (t->page != 0)
            continue;
        ++on_page;
        const kt_tag_detection *hit = NULL;
        for (size_t j = 0; j < n; ++j)
            if (d[j].id == t->id)
                hit = &d[j];
        KT_ASSERT_MSG(hit != NULL, "tag %d not detected", t->id);
        /* bottom-left, bottom-right, top-right, top-left of the black square */
        const double ex[4] = {t->x, t->x + t->size, t->x + t->size, t->x};
        const double ey[4] = {t->y + t->size, t->y + t->size, t->y, t->y};
        for (int c = 0; c < 4; ++c) {
            const double e = hypot(hit->corners[c][0] - ex[c] * k, hit->corners[c][1] - ey[c] * k);
            if (e > *worst)
                *worst = e;
        }
    }
    KT_ASSERT(n == on_page);
    kt_tag_detector_destroy(det);
    kt_image_destroy(img);
    KT_ASSERT_MSG(*worst <= 0.5, "worst corner error %.3f px", *worst);
}

KT_TEST(sheet_png_is_detected_where_laid_out)
{
    static const int ids[] = {3, 7, 11, 42, 100, 586};
    kt_tag_sheet_options o;
    memset(&o, 0, sizeof o);
    o.ids = ids;
    o.id_count = 6;
    o.tag_size = 30.0 * MM;
    kt_tag_layout L;
    KT_ASSERT_OK(kt_tag_sheet_layout(&o, &L));
    KT_ASSERT(L.page_count == 1);
    KT_ASSERT_NEAR(L.page_width, 0.210, 1e-12);
    double worst = 0.0;
    check_png(kt__failed, &L, 150.0, 0.0, KT_TEST_TMP "/sheet.png", &worst);
    if (*kt__failed)
        return;
    printf("sheet: 6 tags of 30 mm at 150 dpi, worst corner error %.3f px\n", worst);
    kt_tag_layout_free(&L);
}

KT_TEST(board_png_is_detected_and_matches_board_frame)
{
    const kt_aprilgrid b = {6, 5, 0.04, 0.3, 0};
    kt_tag_layout L;
    KT_ASSERT_OK(kt_aprilgrid_layout(&b, 0.0, true, &L));
    KT_ASSERT(L.tag_count == 30 && L.square_count == 42);
    double worst = 0.0;
    /* The corner squares touch the tags' corners; on a crisp rendering the AprilTag 3
     * segmentation then joins a tag's border to its squares through the touching pixels and
     * loses the quad (measured on this board: 4 of 30 tags missed at the default settings,
     * none with a 0.8 px blur before quad detection), hence KT_APRILGRID_QUAD_SIGMA. */
    check_png(kt__failed, &L, 120.0, 0.8, KT_TEST_TMP "/board.png", &worst);
    if (*kt__failed)
        return;
    printf("aprilgrid 6x5: 30 tags at 120 dpi, worst corner error %.3f px\n", worst);
    /* Board frame: origin at tag 0's bottom-left corner, x right, y up the page; tag 0 at
     * the bottom left, tag 5 (end of the first row) at the bottom right. */
    const double ox = L.tags[0].x, oy = L.tags[0].y + b.tag_size;
    for (int i = 0; i < 30; ++i) {
        const kt_vec3 tl = kt_aprilgrid_corner(&b, i, 3);
        KT_ASSERT_NEAR(ox + tl.x, L.tags[i].x, 1e-12);
        KT_ASSERT_NEAR(oy - tl.y, L.tags[i].y, 1e-12);
        KT_ASSERT(L.tags[i].id == i);
    }
    KT_ASSERT(L.tags[5].x > L.tags[0].x && L.tags[6].y < L.tags[0].y);
    KT_ASSERT_NEAR(kt_aprilgrid_corner(&b, 7, 1).x, 0.052 + 0.04, 1e-12);
    KT_ASSERT_NEAR(kt_aprilgrid_corner(&b, 7, 2).y, 0.052 + 0.04, 1e-12);
    kt_tag_layout_free(&L);
}

/* Reads attribute `name` of the tag starting at `p` as a number. */
static double attr(const char *p, const char *name)
{
    char key[32];
    snprintf(key, sizeof key, " %s=\"", name);
    const char *a = strstr(p, key);
    return a ? strtod(a + strlen(key), NULL) : NAN;
}

KT_TEST(svg_has_physical_size_and_every_black_cell)
{
    kt_tag_sheet_options o;
    memset(&o, 0, sizeof o);
    o.id_first = 0;
    o.id_last = 9;
    o.tag_size = 25.0 * MM;
    o.page = KT_PAGE_LETTER;
    kt_tag_layout L;
    KT_ASSERT_OK(kt_tag_sheet_layout(&o, &L));
    const char *path = KT_TEST_TMP "/sheet.svg";
    KT_ASSERT_OK(kt_tag_layout_write_svg(&L, 0, path));
    char *text = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(path, &text, &size));
    const char *svg = strstr(text, "<svg");
    KT_ASSERT(svg != NULL);
    KT_ASSERT_NEAR(attr(svg, "width"), 215.9, 1e-4);
    KT_ASSERT_NEAR(attr(svg, "height"), 279.4, 1e-4);
    KT_ASSERT(strstr(svg, "width=\"215.9000mm\"") != NULL);
    KT_ASSERT(strstr(svg, "viewBox=\"0 0 215.9000 279.4000\"") != NULL);
    KT_ASSERT(strstr(svg, "shape-rendering=\"crispEdges\"") != NULL);
    KT_ASSERT(strstr(svg, "size = 25.0 mm across the black square") != NULL);

    size_t black = 0;
    for (int id = 0; id <= 9; ++id) {
        kt_tag_pattern p;
        KT_ASSERT_OK(kt_tag_pattern_get("tag36h11", id, &p));
        for (int i = 0; i < p.total_width * p.total_width; ++i)
            black += p.cells[i] == 0;
    }
    const double cell = 25.0 / 8.0;
    const char *g = strstr(svg, "<g id=\"cells\"");
    const char *end = strstr(g, "</g>");
    KT_ASSERT(g && end);
    size_t rects = 0;
    double area = 0.0;
    for (const char *r = strstr(g, "<rect"); r && r < end; r = strstr(r + 1, "<rect")) {
        const double w = attr(r, "width"), h = attr(r, "height");
        KT_ASSERT_NEAR(h, cell, 1e-4);
        KT_ASSERT_NEAR(fmod(w + 1e-6, cell), 0.0, 1e-4);
        area += w * h;
        ++rects;
    }
    printf("svg: %zu black cells in %zu rects, %zu bytes\n", black, rects, size);
    KT_ASSERT_NEAR(area / (cell * cell), (double)black, 1e-3);
    KT_ASSERT(rects < black);
    free(text);
    kt_tag_layout_free(&L);
}

KT_TEST(pages_as_needed_or_single_sheet)
{
    kt_tag_sheet_options o;
    memset(&o, 0, sizeof o);
    o.id_first = 0;
    o.id_last = 39;
    o.tag_size = 50.0 * MM;
    kt_tag_layout L;
    KT_ASSERT_OK(kt_tag_sheet_layout(&o, &L));
    printf("40 tags of 50 mm on A4: %zu pages\n", L.page_count);
    KT_ASSERT(L.page_count > 1);
    for (size_t i = 0; i < L.tag_count; ++i) {
        KT_ASSERT(L.tags[i].page < L.page_count);
        KT_ASSERT(L.tags[i].x >= 0.01 && L.tags[i].x + L.tags[i].size <= L.page_width - 0.01);
        KT_ASSERT(L.tags[i].y >= 0.01 && L.tags[i].y + L.tags[i].size <= L.page_height - 0.01);
    }
    kt_tag_layout_free(&L);
    o.page = KT_PAGE_SINGLE;
    KT_ASSERT_OK(kt_tag_sheet_layout(&o, &L));
    KT_ASSERT(L.page_count == 1 && L.tag_count == 40);
    kt_tag_layout_free(&L);
}

KT_TEST(bad_options_are_clear_errors)
{
    kt_tag_sheet_options o;
    memset(&o, 0, sizeof o);
    o.id_last = 3;
    o.tag_size = 0.03;
    kt_tag_layout L;
    memset(&L, 0, sizeof L);
    o.family = "tag99h99";
    KT_ASSERT_STATUS(KT_ERR_NOT_FOUND, kt_tag_sheet_layout(&o, &L));
    o.family = NULL;
    o.id_last = 587;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_sheet_layout(&o, &L));
    KT_ASSERT(strstr(kt_status_detail(), "587") != NULL);
    o.id_last = 3;
    o.tag_size = 0.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_sheet_layout(&o, &L));
    KT_ASSERT(strstr(kt_status_detail(), "tag size") != NULL);
    o.tag_size = -0.01;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_sheet_layout(&o, &L));
    o.tag_size = 0.3; /* 30 cm does not fit on A4 with its legend */
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_sheet_layout(&o, &L));
    KT_ASSERT(strstr(kt_status_detail(), "does not fit") != NULL);
    o.tag_size = 0.05;
    o.id_last = 39;
    o.max_pages = 1;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_sheet_layout(&o, &L));
    KT_ASSERT(strstr(kt_status_detail(), "max_pages") != NULL);
    KT_ASSERT(L.tags == NULL); /* untouched */

    kt_aprilgrid b = {6, 6, 0.04, 0.3, 0};
    b.spacing = 0.0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_aprilgrid_layout(&b, 0.0, true, &L));
    b.spacing = 0.3;
    b.first_id = 570;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_aprilgrid_layout(&b, 0.0, true, &L));
    b.first_id = 0;
    b.tag_size = NAN;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_aprilgrid_layout(&b, 0.0, true, &L));
}

KT_TEST_MAIN(sheet_png_is_detected_where_laid_out, board_png_is_detected_and_matches_board_frame,
             svg_has_physical_size_and_every_black_cell, pages_as_needed_or_single_sheet,
             bad_options_are_clear_errors)
