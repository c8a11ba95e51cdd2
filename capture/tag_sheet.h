/* capture/tag_sheet.h: printable AprilTag sheets and AprilGrid calibration boards.
 *
 * Both are built as a kt_tag_layout: pages of a physical size holding tags (each the
 * family's printed pattern, kt_tag_pattern_get) and plain black squares, every position in
 * metres from the page's top-left corner, x right, y down the page. The SVG and PNG writers
 * render the same layout, so what is printed from either is what the layout says.
 *
 * AprilGrid (Kalibr's target, ethz-asl/kalibr wiki "Calibration targets" and its
 * kalibr_create_target_pdf / GridCalibrationTargetAprilgrid): tagCols x tagRows tag36h11
 * tags, edge tagSize (the black square), tagSpacing * tagSize of white between neighbours,
 * ids row by row from the first id, tag 0 at the bottom left of the printed board, ids
 * growing to the right and then upwards. A black square of side tagSpacing * tagSize fills
 * every crossing of the gaps, touching the four tag corners around it, so each tag corner
 * is also a checkerboard-like X corner (Kalibr: "to make corners symmetric"). Board frame
 * (Kalibr's): origin at the bottom-left corner of tag 0's black square, x along the rows
 * to the right, y up the printed board, z out of the printed face towards the viewer (the
 * tag frame of capture/markerset.h). One difference from Kalibr's own PDF: its tags have a
 * 2-bit black border for its detector; ours are the family's standard pattern (1-cell
 * border for tag36h11) that the AprilTag 3 detector (capture/detect.h) decodes, with
 * tagSize still the edge of the black square.
 */
#ifndef KT_CAPTURE_TAG_SHEET_H
#define KT_CAPTURE_TAG_SHEET_H

#include <stdbool.h>
#include <stddef.h>

#include "capture/image.h"
#include "core/status.h"
#include "solver/math.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KT_TAG_SHEET_FAMILY_MAX 32
#define KT_TAG_SHEET_MAX_TAGS 100000
#define KT_TAG_SHEET_DPI_DEFAULT 300.0

typedef enum kt_page_kind {
    KT_PAGE_A4 = 0,  /* 210 x 297 mm, the default */
    KT_PAGE_LETTER,  /* 8.5 x 11 in */
    KT_PAGE_CUSTOM,  /* page_width x page_height */
    KT_PAGE_SINGLE   /* one sheet just large enough for all tags, in a near-square grid */
} kt_page_kind;

/* A zeroed struct plus tag_size and ids means: tag36h11, quiet zone 2 cells, spacing
 * 5 mm, A4 pages with 10 mm margins, as many pages as needed, legends on. */
typedef struct kt_tag_sheet_options {
    const char *family;   /* borrowed; NULL or "": "tag36h11" */
    const int *ids;       /* borrowed list of id_count ids, or NULL: id_first..id_last */
    size_t id_count;
    int id_first, id_last;
    double tag_size;      /* metres, edge of the black square, > 0 */
    double quiet_zone;    /* metres of white beyond the black square on every side; 0: 2 cells */
    double spacing;       /* metres between neighbouring quiet zones; 0: 5 mm; < 0 invalid */
    kt_page_kind page;
    double page_width, page_height; /* metres, KT_PAGE_CUSTOM only */
    double margin;        /* metres of page left blank on every side; 0: 10 mm */
    size_t max_pages;     /* 0: no limit; else more tags than fit is an error */
    bool no_legend;       /* true: no text or measuring bar under the tags */
} kt_tag_sheet_options;

/* Kalibr's AprilGrid parameters (aprilgrid.yaml: tagCols, tagRows, tagSize, tagSpacing). */
typedef struct kt_aprilgrid {
    int cols, rows;     /* tags along x and along y, >= 1 */
    double tag_size;    /* metres, black square edge, > 0 */
    double spacing;     /* gap between tags / tag_size, in (0, 1] as Kalibr's */
    int first_id;       /* id of tag 0, >= 0 (Kalibr: 0) */
} kt_aprilgrid;

typedef struct kt_sheet_tag {
    int id;
    size_t page;
    double x, y;  /* top-left corner of the black square on the page, metres */
    double size;  /* black square edge, metres */
} kt_sheet_tag;

typedef struct kt_sheet_rect {
    size_t page;
    double x, y, w, h; /* metres, top-left corner and size */
} kt_sheet_rect;

typedef struct kt_tag_layout {
    char family[KT_TAG_SHEET_FAMILY_MAX];
    double page_width, page_height; /* metres */
    size_t page_count;
    kt_sheet_tag *tags;      /* owned */
    size_t tag_count;
    kt_sheet_rect *squares;  /* owned: black squares that are not tag cells (AprilGrid) */
    size_t square_count;
    bool legend;             /* per-tag legends (sheets), drawn below the quiet zone */
    double quiet_zone;       /* metres of white around each black square */
    double legend_font;      /* metres, legend text height */
    char title[160];         /* board legend line under the board ("" for sheets) */
    double title_y;          /* metres, top of the board legend */
} kt_tag_layout;

/* Lays out a tag sheet. Errors (KT_ERR_INVALID_ARG unless noted, the detail names the
 * option): NULL options or out, KT_ERR_NOT_FOUND for an unknown family, an id out of the
 * family's range, an empty or reversed id range, tag_size not finite or <= 0, negative
 * quiet zone, spacing or margin, a custom page not finite and > 0, a tag that does not fit
 * on the page, more tags than max_pages hold, KT_ERR_OUT_OF_MEMORY. The caller owns *out
 * (kt_tag_layout_free); untouched on failure. */
kt_status kt_tag_sheet_layout(const kt_tag_sheet_options *options, kt_tag_layout *out);

/* Checks a board: KT_ERR_INVALID_ARG naming the bad field; tag ids beyond tag36h11's 587
 * codes are KT_ERR_INVALID_ARG too. */
kt_status kt_aprilgrid_validate(const kt_aprilgrid *board);

/* Lays out the board on one page: white margin `margin` metres (0: 2 tag cells) around the
 * outer corner squares, plus a legend line below when legend is true. */
kt_status kt_aprilgrid_layout(const kt_aprilgrid *board, double margin, bool legend,
                              kt_tag_layout *out);

/* Board-frame position of corner `corner` (0..3, detector order: bottom-left, bottom-right,
 * top-right, top-left of the upright tag, capture/markerset.h) of the tag with board index
 * `index` (0 .. cols * rows - 1, id - first_id). No checks: per-view code. */
kt_vec3 kt_aprilgrid_corner(const kt_aprilgrid *board, int index, int corner);

/* All 4 * cols * rows corners, tag by tag in index order, corners in detector order;
 * points[4 * index + corner]. `points` holds 4 * cols * rows entries. */
void kt_aprilgrid_points(const kt_aprilgrid *board, kt_vec3 *points);

void kt_tag_layout_free(kt_tag_layout *layout);

/* Writes page `page` as SVG of exact physical size (width/height in mm, viewBox in mm),
 * black cells merged into horizontal runs, one <rect> per run, shape-rendering="crispEdges".
 * The tag cells are in <g id="cells">, the board squares in <g id="squares">, legends
 * (measuring bar the length of the black square, text: id, family, size) in
 * <g id="legend">. Atomic (core/atomic_file.h). Errors: KT_ERR_INVALID_ARG (NULL, page out
 * of range), KT_ERR_NOT_FOUND (family), KT_ERR_IO naming the path. */
kt_status kt_tag_layout_write_svg(const kt_tag_layout *layout, size_t page, const char *path);

/* Renders page `page` at `dpi` (0: KT_TAG_SHEET_DPI_DEFAULT): white paper, black cells and
 * squares antialiased by exact pixel-area coverage; legend bars drawn, legend text not (no
 * font in kinetag). A point (x, y) metres on the page is at pixel coordinate
 * (x, y) * dpi / 0.0254 in AprilTag's convention (capture/detect.h: pixel centres at
 * i + 0.5). Errors: KT_ERR_INVALID_ARG (NULL, page out of range, dpi out of (0, 10000],
 * image over KT_IMAGE_MAX_SIDE), KT_ERR_NOT_FOUND, KT_ERR_OUT_OF_MEMORY. The caller owns
 * *out. */
kt_status kt_tag_layout_render(const kt_tag_layout *layout, size_t page, double dpi,
                               kt_image **out);

/* kt_tag_layout_render then kt_image_write_png with the DPI recorded. */
kt_status kt_tag_layout_write_png(const kt_tag_layout *layout, size_t page, double dpi,
                                  const char *path);

#ifdef __cplusplus
}
#endif

#endif
