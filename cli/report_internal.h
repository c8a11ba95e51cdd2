/* cli/report_internal.h: the pieces kt_report_write (cli/report.c) puts together: text
 * encodings for the page (report_encode.c), SVG charts (report_svg.c), the plots of a run
 * (report_plots.c) and the 3D viewer with its embedded three.js (report_viewer.c). All write
 * to a stream and leave error checking of the stream to the atomic file's commit. */
#ifndef KT_CLI_REPORT_INTERNAL_H
#define KT_CLI_REPORT_INTERNAL_H

#include <stddef.h>
#include <stdio.h>

#include "cli/report.h"

/* ---- report_encode.c ------------------------------------------------------------------ */

/* RFC 4648 base64 (standard alphabet, '=' padding), no line breaks. */
void kt__base64_write(FILE *f, const void *data, size_t size);
/* Text as HTML character data or attribute value: & < > " ' escaped. NULL writes nothing. */
void kt__html_write(FILE *f, const char *s);
/* A JSON string literal (quotes included) that is also safe inside <script>: '<' is written
 * as \u003c so no "</script>" can appear. NULL writes null. */
void kt__json_string_write(FILE *f, const char *s);

/* ---- report_svg.c --------------------------------------------------------------------- */

/* One line of a chart: y[k] at frame k (NaN leaves a gap), multiplied by scale. */
typedef struct kt__series {
    const char *label;
    const double *y; /* [n] */
    size_t n;
    double scale;    /* 0 means 1 */
    const char *color;
    int dashed;
} kt__series;

typedef struct kt__chart {
    const char *id;      /* the <svg> element's id */
    const char *title;
    const char *y_label; /* with the unit, e.g. "mm" */
    double fps;          /* x axis in seconds; 0: in frames */
    int y_from_zero;     /* nonzero: the y range includes 0 */
} kt__chart;

/* A line chart with axes, ticks, gridlines and a legend. */
void kt__svg_line_chart(FILE *f, const kt__chart *c, const kt__series *s, size_t count);

/* A raster of rows x frames: value[r * frames + k] in 0..full shades the cell (0 blank). */
void kt__svg_raster(FILE *f, const kt__chart *c, const unsigned char *value, size_t rows, size_t frames,
                    const int *row_labels, unsigned full);

/* Intervals per row (e.g. contacts per foot) on a frame axis. */
typedef struct kt__interval_row {
    const char *label;
    const kt_report_interval *iv;
    size_t count;
    const char *color;
} kt__interval_row;
void kt__svg_intervals(FILE *f, const kt__chart *c, const kt__interval_row *rows, size_t row_count,
                       size_t frames);

/* ---- report_plots.c ------------------------------------------------------------------- */

/* The frame rate the plots use (kt_report.frame_rate, else the source motion's, else 0). */
double kt__report_fps(const kt_report *r);
/* The plot sections present in r: residuals, visibility, joint angles, feet. */
kt_status kt__report_plots(FILE *f, const kt_report *r);

/* ---- report_viewer.c ------------------------------------------------------------------ */

/* Nonzero when r has something for the viewer (a glb or a source motion). */
int kt__report_has_viewer(const kt_report *r);
/* The viewer section: canvas, controls, the source skeleton as JSON, the glb as base64 and
 * three.js as data: URLs in an import map. Reads the assets and the glb first, so a missing
 * file fails before anything is written. */
kt_status kt__report_viewer(FILE *f, const kt_report *r);

#endif
