/* capture/tag_sheet_write.c: SVG and raster output of a kt_tag_layout (tag_sheet.h). Both
 * walk the same black rectangles (tag cells merged into horizontal runs, board squares,
 * legend bars), so the PNG is the SVG rasterised with a box filter. */
#include "capture/tag_sheet.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/detect.h"
#include "core/atomic_file.h"

#define MM 0.001

enum rect_kind { RECT_CELL, RECT_SQUARE, RECT_LEGEND };

typedef void (*rect_fn)(void *ctx, enum rect_kind kind, double x, double y, double w, double h);

/* Measuring bar under a tag (or a board): `len` long, 0.5 mm thick, with 2 mm end ticks. */
static void legend_bar(rect_fn fn, void *ctx, double x, double y, double len)
{
    const double th = 0.5 * MM, tick = 2.0 * MM;
    fn(ctx, RECT_LEGEND, x, y + 0.5 * (tick - th), len, th);
    fn(ctx, RECT_LEGEND, x, y, th, tick);
    fn(ctx, RECT_LEGEND, x + len - th, y, th, tick);
}

/* Top of a tag's legend: 1 mm below its quiet zone. */
static double tag_quiet_bottom(const kt_tag_layout *L, const kt_sheet_tag *t)
{
    return t->y + t->size + L->quiet_zone + 1.0 * MM;
}

/* Calls fn for every black rectangle of `page`. Pattern lookups fail only for a corrupt
 * layout (unknown family or id). */
static kt_status walk_rects(const kt_tag_layout *L, size_t page, rect_fn fn, void *ctx)
{
    for (size_t i = 0; i < L->tag_count; ++i) {
        const kt_sheet_tag *t = &L->tags[i];
        if (t->page != page)
            continue;
        kt_tag_pattern p;
        kt_status s = kt_tag_pattern_get(L->family, t->id, &p);
        if (s != KT_OK)
            return s;
        const double cell = t->size / p.width_at_border;
        const double x0 = t->x - p.border_start * cell, y0 = t->y - p.border_start * cell;
        for (int r = 0; r < p.total_width; ++r) {
            int c = 0;
            while (c < p.total_width) {
                if (p.cells[r * p.total_width + c] != 0) {
                    ++c;
                    continue;
                }
                int e = c;
                while (e < p.total_width && p.cells[r * p.total_width + e] == 0)
                    ++e;
                fn(ctx, RECT_CELL, x0 + c * cell, y0 + r * cell, (e - c) * cell, cell);
                c = e;
            }
        }
        if (L->legend)
            legend_bar(fn, ctx, t->x, tag_quiet_bottom(L, t), t->size);
    }
    for (size_t i = 0; i < L->square_count; ++i) {
        const kt_sheet_rect *r = &L->squares[i];
        if (r->page == page)
            fn(ctx, RECT_SQUARE, r->x, r->y, r->w, r->h);
    }
    if (L->title[0] && page == 0 && L->tag_count > 0)
        legend_bar(fn, ctx, L->tags[0].x, L->title_y, L->tags[0].size);
    return KT_OK;
}

/* --- SVG ------------------------------------------------------------------------------ */

typedef struct svg_ctx {
    FILE *f;
    enum rect_kind want;
} svg_ctx;

static void svg_rect(void *vctx, enum rect_kind kind, double x, double y, double w, double h)
{
    svg_ctx *c = vctx;
    if (kind != c->want)
        return;
    /* mm with 4 decimals: 0.1 um, far below any printer's dot. */
    fprintf(c->f, "<rect x=\"%.4f\" y=\"%.4f\" width=\"%.4f\" height=\"%.4f\"/>\n", x / MM, y / MM,
            w / MM, h / MM);
}

static void svg_text(FILE *f, double x, double y, double font, const char *text)
{
    fprintf(f, "<text x=\"%.4f\" y=\"%.4f\" font-size=\"%.3f\">%s</text>\n", x / MM, y / MM,
            font / MM, text);
}

kt_status kt_tag_layout_write_svg(const kt_tag_layout *L, size_t page, const char *path)
{
    if (!L || !path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_layout_write_svg: layout or path is NULL");
    if (page >= L->page_count)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: page %zu, the layout has %zu", path, page,
                       L->page_count);
    kt_atomic_file *af = NULL;
    kt_status s = kt_atomic_file_open(path, &af);
    if (s != KT_OK)
        return s;
    FILE *f = kt_atomic_file_stream(af);
    const double W = L->page_width / MM, H = L->page_height / MM;
    fprintf(f,
            "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
            "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"%.4fmm\" "
            "height=\"%.4fmm\" viewBox=\"0 0 %.4f %.4f\">\n"
            "<rect x=\"0\" y=\"0\" width=\"%.4f\" height=\"%.4f\" fill=\"#fff\"/>\n",
            W, H, W, H, W, H);
    static const char *const groups[3] = {"cells", "squares", "legend"};
    for (int g = 0; g < 3 && s == KT_OK; ++g) {
        fprintf(f, "<g id=\"%s\" fill=\"#000\" stroke=\"none\" shape-rendering=\"crispEdges\">\n",
                groups[g]);
        svg_ctx c = {f, (enum rect_kind)g};
        s = walk_rects(L, page, svg_rect, &c);
        fprintf(f, "</g>\n");
    }
    if (s == KT_OK) {
        fprintf(f, "<g id=\"legend-text\" fill=\"#000\" font-family=\"Helvetica, Arial, sans-serif\">\n");
        char line[128];
        for (size_t i = 0; L->legend && i < L->tag_count; ++i) {
            const kt_sheet_tag *t = &L->tags[i];
            if (t->page != page)
                continue;
            const double y = tag_quiet_bottom(L, t) + 2.0 * MM;
            snprintf(line, sizeof line, "id %d  %s", t->id, L->family);
            svg_text(f, t->x, y + 1.3 * L->legend_font, L->legend_font, line);
            snprintf(line, sizeof line, "size = %.1f mm across the black square", t->size / MM);
            svg_text(f, t->x, y + 2.6 * L->legend_font, L->legend_font, line);
        }
        if (s == KT_OK && L->title[0] && page == 0)
            svg_text(f, L->tag_count ? L->tags[0].x : 0.0, L->title_y + 2.0 * MM + 1.3 * L->legend_font,
                     L->legend_font, L->title);
        fprintf(f, "</g>\n</svg>\n");
    }
    if (s != KT_OK) {
        kt_atomic_file_abort(af);
        return s;
    }
    return kt_atomic_file_commit(af);
}

/* --- raster --------------------------------------------------------------------------- */

typedef struct raster_ctx {
    float *cover; /* black area fraction per pixel */
    int w, h;
    double k;     /* pixels per metre */
} raster_ctx;

/* Exact area coverage of an axis-aligned rectangle (a box filter), so edges land at their
 * sub-pixel position in the gray levels and the detector's corners can be checked to a
 * fraction of a pixel. */
static void raster_rect(void *vctx, enum rect_kind kind, double x, double y, double w, double h)
{
    (void)kind;
    raster_ctx *c = vctx;
    const double x0 = x * c->k, x1 = (x + w) * c->k, y0 = y * c->k, y1 = (y + h) * c->k;
    int ix0 = (int)floor(x0), ix1 = (int)ceil(x1), iy0 = (int)floor(y0), iy1 = (int)ceil(y1);
    if (ix0 < 0) ix0 = 0;
    if (iy0 < 0) iy0 = 0;
    if (ix1 > c->w) ix1 = c->w;
    if (iy1 > c->h) iy1 = c->h;
    for (int iy = iy0; iy < iy1; ++iy) {
        const double oy = fmin(iy + 1.0, y1) - fmax((double)iy, y0);
        if (oy <= 0.0)
            continue;
        for (int ix = ix0; ix < ix1; ++ix) {
            const double ox = fmin(ix + 1.0, x1) - fmax((double)ix, x0);
            if (ox > 0.0)
                c->cover[(size_t)iy * (size_t)c->w + (size_t)ix] += (float)(ox * oy);
        }
    }
}

kt_status kt_tag_layout_render(const kt_tag_layout *L, size_t page, double dpi, kt_image **out)
{
    if (!L || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_layout_render: layout or out is NULL");
    if (page >= L->page_count)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_layout_render: page %zu, the layout has %zu",
                       page, L->page_count);
    if (dpi == 0.0)
        dpi = KT_TAG_SHEET_DPI_DEFAULT;
    if (!isfinite(dpi) || dpi <= 0.0 || dpi > 10000.0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_layout_render: dpi %g, expected (0, 10000]", dpi);
    const double k = dpi / 0.0254;
    const double wf = ceil(L->page_width * k - 1e-6), hf = ceil(L->page_height * k - 1e-6);
    if (wf < 1.0 || hf < 1.0 || wf > KT_IMAGE_MAX_SIDE || hf > KT_IMAGE_MAX_SIDE)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "kt_tag_layout_render: %.0f x %.0f px at %g dpi, sides 1..%d supported", wf,
                       hf, dpi, KT_IMAGE_MAX_SIDE);
    raster_ctx c = {NULL, (int)wf, (int)hf, k};
    c.cover = calloc((size_t)c.w * (size_t)c.h, sizeof *c.cover);
    if (!c.cover)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_tag_layout_render: %d x %d px", c.w, c.h);
    kt_status s = walk_rects(L, page, raster_rect, &c);
    kt_image *img = NULL;
    if (s == KT_OK)
        s = kt_image_create(c.w, c.h, &img);
    if (s == KT_OK)
        for (int y = 0; y < c.h; ++y)
            for (int x = 0; x < c.w; ++x) {
                double v = c.cover[(size_t)y * (size_t)c.w + (size_t)x];
                v = v > 1.0 ? 1.0 : v;
                img->buf[(size_t)y * img->stride + (size_t)x] = (uint8_t)lround(255.0 * (1.0 - v));
            }
    free(c.cover);
    if (s != KT_OK)
        return s;
    *out = img;
    return KT_OK;
}

kt_status kt_tag_layout_write_png(const kt_tag_layout *L, size_t page, double dpi, const char *path)
{
    if (!path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_tag_layout_write_png: path is NULL");
    if (dpi == 0.0)
        dpi = KT_TAG_SHEET_DPI_DEFAULT;
    kt_image *img = NULL;
    kt_status s = kt_tag_layout_render(L, page, dpi, &img);
    if (s != KT_OK)
        return s;
    s = kt_image_write_png(img, path, dpi);
    kt_image_destroy(img);
    return s;
}
