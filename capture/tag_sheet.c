/* capture/tag_sheet.c: layout of tag sheets and AprilGrid boards (tag_sheet.h), and the
 * black-run decomposition both writers (tag_sheet_write.c) share. */
#include "capture/tag_sheet.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/detect.h"

#define MM 0.001
#define A4_W (210.0 * MM)
#define A4_H (297.0 * MM)
#define LETTER_W (8.5 * 0.0254)
#define LETTER_H (11.0 * 0.0254)
#define LEGEND_CHARS_WIDE 40.0 /* "size = 60.0 mm across the black square" */
#define LEGEND_CHAR_ASPECT 0.6 /* sans-serif advance / height, a generous estimate */

static double legend_height(double font)
{
    /* bar with ticks (3 mm), two text lines, 1 mm below */
    return 3.0 * MM + 2.0 * 1.3 * font + 1.0 * MM;
}

static kt_status resolve_family(const char *family, char out[KT_TAG_SHEET_FAMILY_MAX],
                                size_t *codes, kt_tag_pattern *sample)
{
    const char *f = (family && family[0]) ? family : "tag36h11";
    if (strlen(f) >= KT_TAG_SHEET_FAMILY_MAX)
        return kt_fail(KT_ERR_NOT_FOUND, "tag sheet: unknown family \"%.40s...\"", f);
    kt_status s = kt_tag_family_code_count(f, codes);
    if (s != KT_OK)
        return s;
    s = kt_tag_pattern_get(f, 0, sample);
    if (s != KT_OK)
        return s;
    strcpy(out, f);
    return KT_OK;
}

static int finite_pos(double v) { return isfinite(v) && v > 0.0; }

kt_status kt_tag_sheet_layout(const kt_tag_sheet_options *o, kt_tag_layout *out)
{
    if (!o || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_sheet_layout: options or out is NULL");
    kt_tag_layout L;
    memset(&L, 0, sizeof L);
    size_t codes = 0;
    kt_tag_pattern pat;
    kt_status s = resolve_family(o->family, L.family, &codes, &pat);
    if (s != KT_OK)
        return s;

    size_t n = 0;
    if (o->ids) {
        n = o->id_count;
        if (n == 0)
            return kt_fail(KT_ERR_INVALID_ARG, "tag sheet: empty id list");
        for (size_t i = 0; i < n; ++i)
            if (o->ids[i] < 0 || (size_t)o->ids[i] >= codes)
                return kt_fail(KT_ERR_INVALID_ARG,
                               "tag sheet: id %d (entry %zu) out of range, %s has ids 0..%zu",
                               o->ids[i], i, L.family, codes - 1);
    } else {
        if (o->id_first < 0 || o->id_last < o->id_first || (size_t)o->id_last >= codes)
            return kt_fail(KT_ERR_INVALID_ARG,
                           "tag sheet: id range %d..%d, expected first <= last within 0..%zu (%s)",
                           o->id_first, o->id_last, codes - 1, L.family);
        n = (size_t)(o->id_last - o->id_first) + 1;
    }
    if (n > KT_TAG_SHEET_MAX_TAGS)
        return kt_fail(KT_ERR_INVALID_ARG, "tag sheet: %zu tags, at most %d", n,
                       KT_TAG_SHEET_MAX_TAGS);
    if (!finite_pos(o->tag_size) || o->tag_size > 10.0)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "tag sheet: tag size %g m, expected > 0 and <= 10 (edge of the black "
                       "square in metres)",
                       o->tag_size);
    if (!isfinite(o->quiet_zone) || o->quiet_zone < 0.0 || !isfinite(o->spacing) ||
        o->spacing < 0.0 || !isfinite(o->margin) || o->margin < 0.0)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "tag sheet: quiet zone %g, spacing %g, margin %g m, expected finite and >= 0",
                       o->quiet_zone, o->spacing, o->margin);
    const double t = o->tag_size;
    const double cell = t / pat.width_at_border;
    const double q = o->quiet_zone > 0.0 ? o->quiet_zone : 2.0 * cell;
    const double sp = o->spacing > 0.0 ? o->spacing : 5.0 * MM;
    const double m = o->margin > 0.0 ? o->margin : 10.0 * MM;
    L.legend = !o->no_legend;
    L.quiet_zone = q;

    double box_w = t + 2.0 * q, box_h = t + 2.0 * q;
    if (L.legend) {
        double font = box_w / (LEGEND_CHARS_WIDE * LEGEND_CHAR_ASPECT);
        if (font > 3.0 * MM)
            font = 3.0 * MM;
        if (font < 1.8 * MM)
            font = 1.8 * MM;
        L.legend_font = font;
        const double text_w = LEGEND_CHARS_WIDE * LEGEND_CHAR_ASPECT * font;
        if (text_w > box_w)
            box_w = text_w;
        box_h += legend_height(font);
    }

    size_t cols, rows;
    switch (o->page) {
    case KT_PAGE_A4: L.page_width = A4_W; L.page_height = A4_H; break;
    case KT_PAGE_LETTER: L.page_width = LETTER_W; L.page_height = LETTER_H; break;
    case KT_PAGE_CUSTOM:
        if (!finite_pos(o->page_width) || !finite_pos(o->page_height))
            return kt_fail(KT_ERR_INVALID_ARG,
                           "tag sheet: custom page %g x %g m, expected finite and > 0",
                           o->page_width, o->page_height);
        L.page_width = o->page_width;
        L.page_height = o->page_height;
        break;
    case KT_PAGE_SINGLE: {
        cols = (size_t)ceil(sqrt((double)n));
        rows = (n + cols - 1) / cols;
        L.page_width = 2.0 * m + (double)cols * box_w + (double)(cols - 1) * sp;
        L.page_height = 2.0 * m + (double)rows * box_h + (double)(rows - 1) * sp;
        break;
    }
    default:
        return kt_fail(KT_ERR_INVALID_ARG, "tag sheet: unknown page kind %d", (int)o->page);
    }
    const double uw = L.page_width - 2.0 * m, uh = L.page_height - 2.0 * m;
    /* 1e-9 m slack so a page sized exactly for its tags (KT_PAGE_SINGLE) keeps them all. */
    const double fc = floor((uw + sp + 1e-9) / (box_w + sp)), fr = floor((uh + sp + 1e-9) / (box_h + sp));
    if (fc < 1.0 || fr < 1.0)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "tag sheet: a %.1f x %.1f mm tag (with quiet zone%s) does not fit on a "
                       "%.1f x %.1f mm page with %.1f mm margins",
                       box_w / MM, box_h / MM, L.legend ? " and legend" : "",
                       L.page_width / MM, L.page_height / MM, m / MM);
    cols = (size_t)fc;
    rows = (size_t)fr;
    const size_t per_page = cols * rows;
    L.page_count = (n + per_page - 1) / per_page;
    if (o->max_pages > 0 && L.page_count > o->max_pages)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "tag sheet: %zu tags need %zu pages (%zu per page), more than max_pages %zu",
                       n, L.page_count, per_page, o->max_pages);

    L.tags = calloc(n, sizeof *L.tags);
    if (!L.tags)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "tag sheet: %zu tags", n);
    L.tag_count = n;
    for (size_t i = 0; i < n; ++i) {
        const size_t k = i % per_page, c = k % cols, r = k / cols;
        kt_sheet_tag *g = &L.tags[i];
        g->id = o->ids ? o->ids[i] : o->id_first + (int)i;
        g->page = i / per_page;
        g->size = t;
        g->x = m + (double)c * (box_w + sp) + 0.5 * (box_w - t);
        g->y = m + (double)r * (box_h + sp) + q;
    }
    *out = L;
    return KT_OK;
}

kt_status kt_aprilgrid_validate(const kt_aprilgrid *b)
{
    if (!b)
        return kt_fail(KT_ERR_INVALID_ARG, "aprilgrid: board is NULL");
    if (b->cols < 1 || b->rows < 1 || b->cols > 1000 || b->rows > 1000)
        return kt_fail(KT_ERR_INVALID_ARG, "aprilgrid: %dx%d tags, expected 1..1000 each way",
                       b->cols, b->rows);
    if (!finite_pos(b->tag_size) || b->tag_size > 10.0)
        return kt_fail(KT_ERR_INVALID_ARG, "aprilgrid: tag size %g m, expected in (0, 10]",
                       b->tag_size);
    if (!finite_pos(b->spacing) || b->spacing > 1.0)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "aprilgrid: tag spacing %g, expected a fraction of the tag size in (0, 1] "
                       "(Kalibr's tagSpacing)",
                       b->spacing);
    size_t codes = 0;
    kt_status s = kt_tag_family_code_count("tag36h11", &codes);
    if (s != KT_OK)
        return s;
    const long long last = (long long)b->first_id + (long long)b->cols * b->rows - 1;
    if (b->first_id < 0 || last >= (long long)codes)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "aprilgrid: ids %d..%lld, tag36h11 has ids 0..%zu", b->first_id, last,
                       codes - 1);
    return KT_OK;
}

kt_vec3 kt_aprilgrid_corner(const kt_aprilgrid *b, int index, int corner)
{
    static const double ox[4] = {0.0, 1.0, 1.0, 0.0}, oy[4] = {0.0, 0.0, 1.0, 1.0};
    const double pitch = (1.0 + b->spacing) * b->tag_size;
    const int tx = index % b->cols, ty = index / b->cols;
    kt_vec3 p = {tx * pitch + ox[corner & 3] * b->tag_size, ty * pitch + oy[corner & 3] * b->tag_size,
                 0.0};
    return p;
}

void kt_aprilgrid_points(const kt_aprilgrid *b, kt_vec3 *points)
{
    const int n = b->cols * b->rows;
    for (int i = 0; i < n; ++i)
        for (int c = 0; c < 4; ++c)
            points[4 * i + c] = kt_aprilgrid_corner(b, i, c);
}

kt_status kt_aprilgrid_layout(const kt_aprilgrid *b, double margin, bool legend, kt_tag_layout *out)
{
    if (!out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_aprilgrid_layout: out is NULL");
    kt_status s = kt_aprilgrid_validate(b);
    if (s != KT_OK)
        return s;
    if (!isfinite(margin) || margin < 0.0)
        return kt_fail(KT_ERR_INVALID_ARG, "aprilgrid: margin %g m, expected >= 0", margin);
    kt_tag_layout L;
    memset(&L, 0, sizeof L);
    strcpy(L.family, "tag36h11");
    const double t = b->tag_size, g = b->spacing * t, pitch = t + g;
    const double m = margin > 0.0 ? margin : 2.0 * t / 8.0;
    L.quiet_zone = g;
    /* Board extent including the outer corner squares. */
    const double bw = b->cols * pitch + g, bh = b->rows * pitch + g;
    L.page_width = bw + 2.0 * m;
    L.page_height = bh + 2.0 * m;
    if (legend) {
        L.legend_font = fmin(fmax(bw / 90.0, 2.0 * MM), 6.0 * MM);
        L.title_y = L.page_height - m + 1.0 * MM;
        L.page_height += legend_height(L.legend_font);
        snprintf(L.title, sizeof L.title,
                 "AprilGrid %dx%d tag36h11 ids %d..%d, tagSize = %.1f mm across the black "
                 "square, tagSpacing = %.3g",
                 b->cols, b->rows, b->first_id, b->first_id + b->cols * b->rows - 1, t / MM,
                 b->spacing);
    }
    L.page_count = 1;
    const size_t n = (size_t)b->cols * (size_t)b->rows;
    const size_t nsq = (size_t)(b->cols + 1) * (size_t)(b->rows + 1);
    L.tags = calloc(n, sizeof *L.tags);
    L.squares = calloc(nsq, sizeof *L.squares);
    if (!L.tags || !L.squares) {
        free(L.tags);
        free(L.squares);
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "aprilgrid: %zu tags", n);
    }
    L.tag_count = n;
    L.square_count = nsq;
    /* Page y grows downwards, board y upwards: board y = Y maps to page y = top + bh - g - Y
     * where top + bh - g is the page y of the board origin (tag 0's bottom edge). */
    const double ox = m + g, oy = m + bh - g;
    for (size_t i = 0; i < n; ++i) {
        const kt_vec3 tl = kt_aprilgrid_corner(b, (int)i, 3);
        kt_sheet_tag *tag = &L.tags[i];
        tag->id = b->first_id + (int)i;
        tag->size = t;
        tag->x = ox + tl.x;
        tag->y = oy - tl.y;
    }
    size_t k = 0;
    for (int j = 0; j <= b->rows; ++j)
        for (int i = 0; i <= b->cols; ++i) {
            kt_sheet_rect *r = &L.squares[k++];
            r->x = ox + i * pitch - g;
            r->y = oy - (j * pitch - g) - g;
            r->w = g;
            r->h = g;
        }
    *out = L;
    return KT_OK;
}

void kt_tag_layout_free(kt_tag_layout *layout)
{
    if (!layout)
        return;
    free(layout->tags);
    free(layout->squares);
    memset(layout, 0, sizeof *layout);
}
