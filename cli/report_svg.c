/* cli/report_svg.c: inline SVG charts for the HTML report, drawn in C so the page needs no
 * plotting library: line charts with gaps, rasters and interval rows. Axis ticks are the
 * "nice numbers" of Heckbert, "Nice numbers for graph labels" (Graphics Gems, 1990): steps
 * of 1, 2 or 5 times a power of ten. */
#include <math.h>

#include "cli/report_internal.h"

/* Chart geometry in SVG user units; the page scales the svg to its container's width. */
enum { KT__W = 960, KT__LEFT = 64, KT__RIGHT = 170, KT__TOP = 28, KT__BOTTOM = 36 };

static double kt__nice_step(double range, int ticks)
{
    if (!(range > 0.0))
        return 1.0;
    const double raw = range / ticks;
    const double mag = pow(10.0, floor(log10(raw)));
    const double r = raw / mag;
    return (r < 1.5 ? 1.0 : r < 3.5 ? 2.0 : r < 7.5 ? 5.0 : 10.0) * mag;
}

static void kt__svg_open(FILE *f, const kt__chart *c, int height)
{
    fprintf(f, "<svg id=\"%s\" class=\"plot\" viewBox=\"0 0 %d %d\" "
               "role=\"img\" aria-label=\"",
            c->id, KT__W, height);
    kt__html_write(f, c->title);
    fprintf(f, "\">\n<text x=\"%d\" y=\"18\" class=\"t\">", KT__LEFT);
    kt__html_write(f, c->title);
    fputs("</text>\n", f);
}

/* The x axis (time or frames) along the bottom of the plot area [x0, x1] at y = yb. */
static void kt__x_axis(FILE *f, const kt__chart *c, size_t frames, double x0, double x1, double yb, double yt)
{
    const double span = frames > 1 ? (double)(frames - 1) : 1.0;
    const double units = c->fps > 0 ? span / c->fps : span;
    const double step = kt__nice_step(units, 8);
    for (double v = 0.0; v <= units + 1e-9; v += step) {
        const double x = x0 + (x1 - x0) * (v / units);
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" class=\"g\"/>", x, yt, x, yb);
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"xt\">%g</text>\n", x, yb + 14, v);
    }
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"xl\">%s</text>\n", x1, yb + 30,
            c->fps > 0 ? "time (s)" : "frame");
}

void kt__svg_line_chart(FILE *f, const kt__chart *c, const kt__series *s, size_t count)
{
    const int height = 230;
    size_t frames = 0;
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < count; ++i) {
        if (s[i].n > frames)
            frames = s[i].n;
        const double k = s[i].scale != 0.0 ? s[i].scale : 1.0;
        for (size_t j = 0; j < s[i].n; ++j)
            if (isfinite(s[i].y[j])) {
                lo = fmin(lo, k * s[i].y[j]);
                hi = fmax(hi, k * s[i].y[j]);
            }
    }
    if (!(lo <= hi)) {
        lo = 0.0;
        hi = 1.0;
    }
    if (c->y_from_zero) {
        lo = fmin(lo, 0.0);
        hi = fmax(hi, 0.0);
    }
    if (hi - lo < 1e-9) {
        lo -= 0.5;
        hi += 0.5;
    }
    const double step = kt__nice_step(hi - lo, 5);
    lo = floor(lo / step) * step;
    hi = ceil(hi / step) * step;

    const double x0 = KT__LEFT, x1 = KT__W - KT__RIGHT, yt = KT__TOP, yb = height - KT__BOTTOM;
    kt__svg_open(f, c, height);
    for (double v = lo; v <= hi + step * 1e-6; v += step) {
        const double y = yb - (yb - yt) * (v - lo) / (hi - lo);
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" class=\"g\"/>", x0, y, x1, y);
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"yt\">%g</text>\n", x0 - 6, y + 4, fabs(v) < step * 1e-6 ? 0.0 : v);
    }
    fprintf(f, "<text x=\"14\" y=\"%.1f\" class=\"yl\" transform=\"rotate(-90 14 %.1f)\">", (yt + yb) / 2,
            (yt + yb) / 2);
    kt__html_write(f, c->y_label);
    fputs("</text>\n", f);
    kt__x_axis(f, c, frames, x0, x1, yb, yt);
    fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" class=\"frame\"/>\n", x0, yt, x1 - x0,
            yb - yt);

    const double span = frames > 1 ? (double)(frames - 1) : 1.0;
    for (size_t i = 0; i < count; ++i) {
        const double k = s[i].scale != 0.0 ? s[i].scale : 1.0;
        int open = 0;
        for (size_t j = 0; j < s[i].n; ++j) {
            const double v = k * s[i].y[j];
            if (!isfinite(v)) {
                if (open)
                    fputs("\"/>\n", f);
                open = 0;
                continue;
            }
            if (!open)
                fprintf(f, "<polyline class=\"ln\" stroke=\"%s\"%s points=\"", s[i].color,
                        s[i].dashed ? " stroke-dasharray=\"6 3\"" : "");
            open = 1;
            fprintf(f, "%.1f,%.1f ", x0 + (x1 - x0) * ((double)j / span), yb - (yb - yt) * (v - lo) / (hi - lo));
        }
        if (open)
            fputs("\"/>\n", f);
        const double ly = yt + 8 + 16.0 * (double)i;
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" class=\"ln\" stroke=\"%s\"%s/>", x1 + 12, ly,
                x1 + 36, ly, s[i].color, s[i].dashed ? " stroke-dasharray=\"6 3\"" : "");
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"lg\">", x1 + 42, ly + 4);
        kt__html_write(f, s[i].label);
        fputs("</text>\n", f);
    }
    fputs("</svg>\n", f);
}

/* Shade of a cell: from a pale to a deep blue as the value rises to full. */
static void kt__shade(unsigned v, unsigned full, char out[8])
{
    const double t = full > 0 ? fmin(1.0, (double)v / (double)full) : 1.0;
    const int r = (int)(200 - 190 * t), g = (int)(220 - 160 * t), b = (int)(250 - 110 * t);
    snprintf(out, 8, "#%02x%02x%02x", r, g, b);
}

void kt__svg_raster(FILE *f, const kt__chart *c, const unsigned char *value, size_t rows, size_t frames,
                    const int *row_labels, unsigned full)
{
    const double row_h = rows > 0 && rows <= 40 ? 8.0 : 320.0 / (double)(rows ? rows : 1);
    const int height = KT__TOP + KT__BOTTOM + (int)ceil(row_h * (double)rows);
    const double x0 = KT__LEFT, x1 = KT__W - KT__RIGHT, yt = KT__TOP, yb = yt + row_h * (double)rows;
    const double cell = (x1 - x0) / (double)(frames ? frames : 1);
    kt__svg_open(f, c, height);
    fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"#fff\"/>\n", x0, yt, x1 - x0,
            yb - yt);
    const size_t label_every = rows > 24 ? (rows + 11) / 12 : 1;
    for (size_t r = 0; r < rows; ++r) {
        const double y = yt + row_h * (double)r;
        if (r % label_every == 0)
            fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"yt\">%d</text>", x0 - 6, y + row_h - 1,
                    row_labels ? row_labels[r] : (int)r);
        /* Runs of equal values become one rectangle, so a long clip stays a small file. */
        size_t k = 0;
        while (k < frames) {
            const unsigned char v = value[r * frames + k];
            size_t e = k + 1;
            while (e < frames && value[r * frames + e] == v)
                ++e;
            if (v > 0) {
                char col[8];
                kt__shade(v, full, col);
                fprintf(f, "<rect x=\"%.2f\" y=\"%.2f\" width=\"%.2f\" height=\"%.2f\" fill=\"%s\"/>",
                        x0 + cell * (double)k, y, cell * (double)(e - k), row_h, col);
            }
            k = e;
        }
        fputc('\n', f);
    }
    fprintf(f, "<text x=\"14\" y=\"%.1f\" class=\"yl\" transform=\"rotate(-90 14 %.1f)\">tag</text>\n",
            (yt + yb) / 2, (yt + yb) / 2);
    kt__x_axis(f, c, frames, x0, x1, yb, yt);
    fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" class=\"frame\"/>\n", x0, yt, x1 - x0,
            yb - yt);
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"lg\">cameras</text>\n", x1 + 12, yt + 8);
    for (unsigned v = 1; v <= full && v <= 16; ++v) {
        char col[8];
        kt__shade(v, full, col);
        const double ly = yt + 14 + 14.0 * (double)(v - 1);
        fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"20\" height=\"10\" fill=\"%s\"/>", x1 + 12, ly, col);
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"lg\">%u</text>\n", x1 + 38, ly + 9, v);
    }
    fputs("</svg>\n", f);
}

void kt__svg_intervals(FILE *f, const kt__chart *c, const kt__interval_row *rows, size_t row_count, size_t frames)
{
    const double row_h = 22.0;
    const int height = KT__TOP + KT__BOTTOM + (int)(row_h * (double)row_count) + 4;
    const double x0 = KT__LEFT, x1 = KT__W - KT__RIGHT, yt = KT__TOP, yb = yt + row_h * (double)row_count;
    const double cell = (x1 - x0) / (double)(frames ? frames : 1);
    kt__svg_open(f, c, height);
    for (size_t r = 0; r < row_count; ++r) {
        const double y = yt + row_h * (double)r;
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" class=\"yt\">", x0 - 6, y + row_h * 0.65);
        kt__html_write(f, rows[r].label);
        fputs("</text>", f);
        for (size_t i = 0; i < rows[r].count; ++i) {
            size_t b = rows[r].iv[i].begin, e = rows[r].iv[i].end;
            if (e > frames)
                e = frames;
            if (b >= e)
                continue;
            fprintf(f, "<rect x=\"%.2f\" y=\"%.1f\" width=\"%.2f\" height=\"%.1f\" fill=\"%s\" rx=\"2\"/>",
                    x0 + cell * (double)b, y + 3, cell * (double)(e - b), row_h - 6, rows[r].color);
        }
        fputc('\n', f);
    }
    kt__x_axis(f, c, frames, x0, x1, yb, yt);
    fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" class=\"frame\"/>\n", x0, yt, x1 - x0,
            yb - yt);
    fputs("</svg>\n", f);
}
