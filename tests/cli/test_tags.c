/* tests/cli/test_tags.c: `kinetag tags` through the real binary: an SVG whose physical size
 * is the layout's, a PNG the real AprilTag detector reads every requested id from, and bad
 * option values rejected with exit 2 before any file is written. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/detect.h"
#include "capture/image.h"
#include "capture/tag_sheet.h"
#include "core/atomic_file.h"
#include "tests/cli/kt_cli_run.h"
#include "tests/kt_test.h"

/* Reads the number before "mm\"" after `key` in the SVG's <svg> element; -1 when missing. */
static double svg_mm(const char *text, const char *key)
{
    const char *svg = strstr(text, "<svg");
    const char *p = svg ? strstr(svg, key) : NULL;
    if (!p)
        return -1.0;
    char *end = NULL;
    double v = strtod(p + strlen(key), &end);
    return strncmp(end, "mm\"", 3) == 0 ? v : -1.0;
}

KT_TEST(svg_has_the_layout_size)
{
    const char *dir = kt_run_scratch("tags");
    char args[2048], out[600];
    snprintf(out, sizeof out, "%s/sheet.svg", dir);
    snprintf(args, sizeof args, "tags --family tag36h11 --ids 0-3 --size 0.03 --page single -o '%s'", out);
    KT_ASSERT(kt_run(args) == 0);
    kt_tag_sheet_options o;
    memset(&o, 0, sizeof o);
    o.id_first = 0;
    o.id_last = 3;
    o.tag_size = 0.03;
    o.page = KT_PAGE_SINGLE;
    kt_tag_layout layout;
    KT_ASSERT_OK(kt_tag_sheet_layout(&o, &layout));
    char *text = NULL;
    size_t size = 0;
    KT_ASSERT_OK(kt_file_read_all(out, &text, &size));
    const double w = svg_mm(text, "width=\""), h = svg_mm(text, "height=\"");
    printf("svg: %.4f x %.4f mm, layout %.4f x %.4f mm, %zu tags\n", w, h, 1e3 * layout.page_width,
           1e3 * layout.page_height, layout.tag_count);
    KT_ASSERT_NEAR(w, 1e3 * layout.page_width, 1e-3);
    KT_ASSERT_NEAR(h, 1e3 * layout.page_height, 1e-3);
    KT_ASSERT(layout.page_count == 1 && layout.tag_count == 4);
    free(text);
    kt_tag_layout_free(&layout);

    /* A4 is 210 x 297 mm; an AprilGrid board sizes its own page. */
    snprintf(args, sizeof args, "tags --ids 0-1 --size 0.05 -o '%s'", out);
    KT_ASSERT(kt_run(args) == 0);
    KT_ASSERT_OK(kt_file_read_all(out, &text, &size));
    KT_ASSERT_NEAR(svg_mm(text, "width=\""), 210.0, 1e-3);
    KT_ASSERT_NEAR(svg_mm(text, "height=\""), 297.0, 1e-3);
    free(text);
    snprintf(out, sizeof out, "%s/board.svg", dir);
    snprintf(args, sizeof args, "tags --board aprilgrid:6x6:0.04:0.3 -o '%s'", out);
    KT_ASSERT(kt_run(args) == 0);
    kt_aprilgrid g = {6, 6, 0.04, 0.3, 0};
    KT_ASSERT_OK(kt_aprilgrid_layout(&g, 0.0, true, &layout));
    KT_ASSERT_OK(kt_file_read_all(out, &text, &size));
    KT_ASSERT_NEAR(svg_mm(text, "width=\""), 1e3 * layout.page_width, 1e-3);
    KT_ASSERT_NEAR(svg_mm(text, "height=\""), 1e3 * layout.page_height, 1e-3);
    KT_ASSERT(layout.tag_count == 36);
    free(text);
    kt_tag_layout_free(&layout);
}

KT_TEST(png_is_detected_with_every_id)
{
    const char *dir = kt_run_scratch("tags");
    char args[2048], out[600];
    snprintf(out, sizeof out, "%s/sheet.png", dir);
    /* 12 ids, a non-contiguous list, on one custom page. */
    snprintf(args, sizeof args, "tags --ids 0-5,100,200-203,586 --size 0.03 --page 250x200mm --dpi 150 -o '%s'",
             out);
    KT_ASSERT(kt_run(args) == 0);
    KT_ASSERT(kt_run_exists(out));
    char extra[700];
    snprintf(extra, sizeof extra, "%s/sheet-2.png", dir);
    KT_ASSERT(!kt_run_exists(extra)); /* everything fit on one page */
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_read_gray(out, &img));
    printf("png: %d x %d px\n", img->width, img->height);
    KT_ASSERT(abs(img->width - (int)(0.25 * 150 / 0.0254 + 0.5)) <= 1);
    KT_ASSERT(abs(img->height - (int)(0.20 * 150 / 0.0254 + 0.5)) <= 1);
    kt_tag_detector *det = NULL;
    KT_ASSERT_OK(kt_tag_detector_create(NULL, &det));
    kt_tag_detection *d = NULL;
    size_t n = 0;
    KT_ASSERT_OK(kt_tag_detector_detect(det, img, &d, &n));
    static const int want[] = {0, 1, 2, 3, 4, 5, 100, 200, 201, 202, 203, 586};
    int found[12] = {0};
    for (size_t i = 0; i < n; ++i)
        for (size_t k = 0; k < 12; ++k)
            if (d[i].id == want[k] && d[i].hamming == 0)
                found[k]++;
    printf("png: %zu detections\n", n);
    KT_ASSERT(n == 12);
    for (size_t k = 0; k < 12; ++k)
        KT_ASSERT_MSG(found[k] == 1, "id %d found %d times", want[k], found[k]);
    kt_tag_detector_destroy(det);
    kt_image_destroy(img);
}

KT_TEST(bad_options_write_nothing)
{
    const char *dir = kt_run_scratch("tags");
    char args[2048], out[600];
    snprintf(out, sizeof out, "%s/bad.svg", dir);
    static const char *const bad[] = {
        "--ids 5-2 --size 0.06",      "--ids 0-9999 --size 0.06",   "--family tag99h1 --ids 0-2 --size 0.06",
        "--ids 0-3 --size 0",         "--ids 0-3 --size -1",        "--ids 0-3",
        "--size 0.06",                "--ids 0-3x --size 0.06",     "--ids , --size 0.06",
        "--ids 0-3 --size 0.06 --page a5", "--board chessboard:9x6:0.02", "--board aprilgrid:6x6:0.04",
        "--ids 0-3 --size nan",
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
        snprintf(args, sizeof args, "tags %s -o '%s'", bad[i], out);
        const int rc = kt_run(args);
        KT_ASSERT_MSG(rc == 2, "'%s': exit %d, output: %s", bad[i], rc, kt_run_out);
        KT_ASSERT(strstr(kt_run_out, "kinetag tags:") != NULL);
        KT_ASSERT(!kt_run_exists(out));
    }
    KT_ASSERT(kt_run("tags --ids 0-9999 --size 0.06 -o x.svg") == 2);
    KT_ASSERT(strstr(kt_run_out, "0-586") != NULL); /* names the family's range */
    KT_ASSERT(kt_run("tags --family nope --ids 0 --size 0.06 -o x.svg") == 2);
    KT_ASSERT(strstr(kt_run_out, "tag36h11") != NULL); /* lists the known families */
    KT_ASSERT(kt_run("tags --ids 0 --size 0.06 -o x.pdf") == 2);
    /* A tag larger than the page is invalid data (the layout's error), still nothing written. */
    snprintf(args, sizeof args, "tags --ids 0 --size 0.5 -o '%s'", out);
    KT_ASSERT(kt_run(args) == 3);
    KT_ASSERT(!kt_run_exists(out));
    /* An unwritable folder: exit 1. */
    snprintf(args, sizeof args, "tags --ids 0 --size 0.05 -o '%s/no/such/dir/t.svg'", dir);
    KT_ASSERT(kt_run(args) == 1);
}

KT_TEST_MAIN(svg_has_the_layout_size, png_is_detected_with_every_id, bad_options_write_nothing)
