/* capture/tracker_overlay.c: detections drawn onto a gray frame for the overlay video:
 * the outline (white, with a black halo so it shows on light and dark ground), a box on
 * corner 0 (the tag's bottom-left, capture/detect.h) and the id in a 3x5 pixel font. */
#include <math.h>

#include "capture/tracker_internal.h"

/* Rows of 3 bits, top to bottom, for 0-9. */
static const unsigned char kt__digits[10][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
    {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 1, 1, 1}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7}};

static void kt__dot(kt_image *img, int x, int y, int r, uint8_t v)
{
    for (int j = y - r; j <= y + r; ++j)
        for (int i = x - r; i <= x + r; ++i)
            if (i >= 0 && j >= 0 && i < img->width && j < img->height)
                img->buf[(size_t)j * img->stride + (size_t)i] = v;
}

/* A line by uniform steps of at most half a pixel (enough for thumbnails). */
static void kt__line(kt_image *img, double x0, double y0, double x1, double y1, int r, uint8_t v)
{
    double len = hypot(x1 - x0, y1 - y0);
    if (!isfinite(len) || len > 4.0 * (img->width + img->height))
        return;
    int n = (int)ceil(2.0 * len) + 1;
    for (int k = 0; k <= n; ++k) {
        double a = (double)k / n;
        kt__dot(img, (int)floor(x0 + a * (x1 - x0)), (int)floor(y0 + a * (y1 - y0)), r, v);
    }
}

static void kt__number(kt_image *img, int id, int x, int y, int scale)
{
    char buf[12];
    int n = 0;
    unsigned u = id < 0 ? 0u : (unsigned)id;
    do {
        buf[n++] = (char)(u % 10u);
        u /= 10u;
    } while (u && n < 11);
    int cx = x - n * 4 * scale / 2;
    for (int k = n - 1; k >= 0; --k, cx += 4 * scale)
        for (int row = 0; row < 5; ++row)
            for (int col = 0; col < 3; ++col) {
                uint8_t v = (kt__digits[(int)buf[k]][row] >> (2 - col)) & 1u ? 255 : 0;
                for (int j = 0; j < scale; ++j)
                    for (int i = 0; i < scale; ++i)
                        kt__dot(img, cx + col * scale + i, y + row * scale + j, 0, v);
            }
}

void kt__trk_draw_detections(kt_image *img, const kt_tag_detection *d, size_t count)
{
    for (size_t k = 0; k < count; ++k) {
        for (int pass = 0; pass < 2; ++pass)
            for (int q = 0; q < 4; ++q) {
                const double *a = d[k].corners[q], *b = d[k].corners[(q + 1) & 3];
                kt__line(img, a[0] - 0.5, a[1] - 0.5, b[0] - 0.5, b[1] - 0.5, pass ? 0 : 2, pass ? 255 : 0);
            }
        kt__dot(img, (int)floor(d[k].corners[0][0]), (int)floor(d[k].corners[0][1]), 3, 255);
        if (isfinite(d[k].center[0]) && isfinite(d[k].center[1]))
            kt__number(img, d[k].id, (int)floor(d[k].center[0]), (int)floor(d[k].center[1]) - 5, 2);
    }
}
