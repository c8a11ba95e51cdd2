/* cli/cmd_tags.c: `kinetag tags`, printable AprilTag sheets and AprilGrid calibration boards
 * (capture/tag_sheet.h) as SVG (exact physical size, for printing) or PNG (for screens and
 * quick checks), chosen by the output's extension. Every bad option value is a usage error
 * caught before anything is laid out, so no output is written. */
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "capture/calibrate_run.h"
#include "capture/detect.h"
#include "capture/tag_sheet.h"
#include "cli/args.h"
#include "cli/cli.h"
#include "core/log.h"

static void kt__tags_help(FILE *out)
{
    fprintf(out,
            "usage: kinetag tags [options] --ids LIST --size METRES -o OUT.svg|OUT.png\n"
            "       kinetag tags [options] --board aprilgrid:COLSxROWS:TAGSIZE:SPACING[:FIRST_ID] -o OUT\n"
            "\n"
            "Writes printable AprilTags, as many pages as they need, or an AprilGrid calibration\n"
            "board (Kalibr's target) on one page. SVG pages have their exact physical size in mm:\n"
            "print at 100 %% (no 'fit to page'). A PNG is rendered at --dpi. Each tag's legend\n"
            "shows its id and a bar exactly as long as the black square, to check the print.\n"
            "With more than one page, page k (k >= 2) goes to OUT-k.svg / OUT-k.png.\n"
            "Every file is written atomically: a failed run leaves existing files untouched.\n"
            "\n"
            "options:\n"
            "  --family F        tag family (default tag36h11; also tag25h9, tag16h5, tag36h10,\n"
            "                    tagStandard41h12, tagStandard52h13, tagCircle21h7, ...)\n"
            "  --ids LIST        ids to print: 0-23, or 0,3,7-9 (must be in the family's range)\n"
            "  --size S          edge of the black square in metres (e.g. 0.06)\n"
            "  --board SPEC      an AprilGrid (tag36h11) instead of a sheet: aprilgrid:6x6:0.04:0.3\n"
            "                    is 6x6 tags of 4 cm with 0.3 x 4 cm gaps (kinetag calibrate's spec)\n"
            "  --page P          a4 (default), letter, WxHmm (e.g. 300x400mm), or single (one sheet\n"
            "                    just large enough); boards size their own page\n"
            "  --dpi D           PNG resolution (default 300)\n"
            "  --quiet-zone Q    metres of white around each black square (default 2 cells)\n"
            "  --spacing S       metres between neighbouring quiet zones (default 0.005)\n"
            "  --margin M        metres of blank page edge (default 0.01; boards: 2 tag cells)\n"
            "  --no-legend       no id / size text or measuring bar\n"
            "  -o, --output OUT  the file to write (.svg or .png)\n"
            "  -q, --quiet       print errors only\n"
            "  -v, --verbose     print more\n"
            "  -h, --help        show this help\n"
            "\n"
            "examples:\n"
            "  kinetag tags --family tag36h11 --ids 0-23 --size 0.06 -o tags.svg\n"
            "  kinetag tags --ids 0-35 --size 0.04 --page letter --dpi 200 -o tags.png\n"
            "  kinetag tags --board aprilgrid:6x6:0.04:0.3 -o board.svg\n");
}

/* Parses "0-23" or "0,3,7-9" into ids[0..*count) (at most cap), each in [0, ncodes).
 * Returns NULL on success, else a message. */
static const char *kt__parse_ids(const char *s, size_t ncodes, int *ids, size_t cap, size_t *count)
{
    static char msg[160];
    size_t n = 0;
    const char *p = s;
    if (!*p)
        return "is empty; expected ids like 0-23 or 0,3,7-9";
    for (;;) {
        char *end = NULL;
        if (!isdigit((unsigned char)*p))
            return "expected ids like 0-23 or 0,3,7-9";
        errno = 0;
        long a = strtol(p, &end, 10), b = a;
        if (errno == ERANGE)
            return "holds a number out of range";
        p = end;
        if (*p == '-') {
            ++p;
            if (!isdigit((unsigned char)*p))
                return "expected ids like 0-23 or 0,3,7-9";
            errno = 0;
            b = strtol(p, &end, 10);
            if (errno == ERANGE)
                return "holds a number out of range";
            p = end;
            if (b < a) {
                snprintf(msg, sizeof msg, "holds the reversed range %ld-%ld; expected FIRST-LAST with FIRST <= LAST",
                         a, b);
                return msg;
            }
        }
        if ((unsigned long)b >= ncodes) {
            snprintf(msg, sizeof msg, "holds id %ld, but the family has ids 0-%zu only", b, ncodes - 1);
            return msg;
        }
        for (long i = a; i <= b; ++i) {
            if (n >= cap) {
                snprintf(msg, sizeof msg, "names more than %zu tags", cap);
                return msg;
            }
            ids[n++] = (int)i;
        }
        if (*p == '\0')
            break;
        if (*p != ',')
            return "expected ids like 0-23 or 0,3,7-9";
        ++p;
    }
    *count = n;
    return NULL;
}

/* "a4", "letter", "single", "WxHmm". Returns 1 on success. */
static int kt__parse_page(const char *s, kt_tag_sheet_options *o)
{
    if (!strcasecmp(s, "a4")) {
        o->page = KT_PAGE_A4;
        return 1;
    }
    if (!strcasecmp(s, "letter")) {
        o->page = KT_PAGE_LETTER;
        return 1;
    }
    if (!strcasecmp(s, "single")) {
        o->page = KT_PAGE_SINGLE;
        return 1;
    }
    char *end = NULL;
    double w = strtod(s, &end);
    if (end == s || (*end != 'x' && *end != 'X'))
        return 0;
    const char *q = end + 1;
    double h = strtod(q, &end);
    if (end == q || strcmp(end, "mm") != 0 || !(w > 0.0 && w < 1e5) || !(h > 0.0 && h < 1e5))
        return 0;
    o->page = KT_PAGE_CUSTOM;
    o->page_width = w * 1e-3;
    o->page_height = h * 1e-3;
    return 1;
}

/* OUT for page 0, OUT-<page+1>.ext for the others. */
static void kt__page_path(const char *out, size_t page, char *buf, size_t size)
{
    if (page == 0) {
        snprintf(buf, size, "%s", out);
        return;
    }
    const char *dot = strrchr(out, '.'), *slash = strrchr(out, '/');
    if (!dot || (slash && dot < slash))
        dot = out + strlen(out);
    snprintf(buf, size, "%.*s-%zu%s", (int)(dot - out), out, page + 1, dot);
}

static int kt__ends_with(const char *s, const char *ext)
{
    size_t n = strlen(s), m = strlen(ext);
    return n > m && strcasecmp(s + n - m, ext) == 0;
}

int kt_cmd_tags(int argc, char **argv)
{
    const char *family = NULL, *ids_s = NULL, *board_s = NULL, *page_s = NULL, *out = NULL;
    double size = -1.0, dpi = 0.0, quiet = -1.0, spacing = -1.0, margin = -1.0;
    int no_legend = 0;
    const kt_arg_option options[] = {
        {0, "family", KT_ARG_STRING, &family},   {0, "ids", KT_ARG_STRING, &ids_s},
        {0, "size", KT_ARG_DOUBLE, &size},       {0, "board", KT_ARG_STRING, &board_s},
        {0, "page", KT_ARG_STRING, &page_s},     {0, "dpi", KT_ARG_DOUBLE, &dpi},
        {0, "quiet-zone", KT_ARG_DOUBLE, &quiet}, {0, "spacing", KT_ARG_DOUBLE, &spacing},
        {0, "margin", KT_ARG_DOUBLE, &margin},   {0, "no-legend", KT_ARG_FLAG, &no_legend},
        {'o', "output", KT_ARG_STRING, &out},
    };
    const kt_arg_spec spec = {"tags", options, sizeof options / sizeof options[0], 0, 0, kt__tags_help};
    const char **pos = NULL;
    size_t npos = 0;
    int rc = kt_args_parse(&spec, argc, argv, &pos, &npos);
    free(pos);
    if (rc >= 0)
        return rc;
    if (!out)
        return kt_cli_usage_error("tags", "no output: give -o OUT.svg or -o OUT.png");
    const int png = kt__ends_with(out, ".png");
    if (!png && !kt__ends_with(out, ".svg"))
        return kt_cli_usage_error("tags", "%s: unknown output type, expected .svg or .png", out);
    if (png ? !(dpi >= 0.0 && dpi <= 10000.0) : dpi != 0.0)
        return kt_cli_usage_error("tags", png ? "--dpi %g: expected a resolution in (0, 10000]"
                                              : "--dpi %g: only a PNG output has a resolution", dpi);
    if (quiet != -1.0 && !(quiet >= 0.0))
        return kt_cli_usage_error("tags", "--quiet-zone %g: expected metres >= 0", quiet);
    if (spacing != -1.0 && !(spacing >= 0.0))
        return kt_cli_usage_error("tags", "--spacing %g: expected metres >= 0", spacing);
    if (margin != -1.0 && !(margin >= 0.0))
        return kt_cli_usage_error("tags", "--margin %g: expected metres >= 0", margin);

    if ((rc = kt_cli_check_output("tags", out)) >= 0)
        return rc;

    kt_tag_layout layout;
    kt_status st;
    int *ids = NULL;
    if (board_s) {
        if (ids_s || family || size != -1.0 || page_s)
            return kt_cli_usage_error("tags", "--board sets the family, ids, size and page itself; "
                                              "drop --family/--ids/--size/--page");
        kt_calib_board board;
        if (kt_calib_board_parse(board_s, &board) != KT_OK)
            return kt_cli_usage_error("tags", "--board %s: %s", board_s, kt_status_detail());
        if (board.kind != KT_BOARD_APRILGRID)
            return kt_cli_usage_error("tags", "--board %s: only an aprilgrid:... board can be printed here "
                                              "(print a chessboard from any chessboard generator)", board_s);
        st = kt_aprilgrid_layout(&board.aprilgrid, margin > 0.0 ? margin : 0.0, !no_legend, &layout);
    } else {
        size_t ncodes = 0;
        const char *fam = family ? family : "tag36h11";
        if (kt_tag_family_code_count(fam, &ncodes) != KT_OK) {
            char known[512] = "";
            for (size_t i = 0; i < kt_tag_family_count(); ++i) {
                size_t len = strlen(known);
                snprintf(known + len, sizeof known - len, "%s%s", i ? ", " : "", kt_tag_family_name(i));
            }
            return kt_cli_usage_error("tags", "--family %s: unknown family; known: %s", fam, known);
        }
        if (!ids_s)
            return kt_cli_usage_error("tags", "no tags: give --ids LIST (e.g. 0-23) or --board SPEC");
        if (size == -1.0)
            return kt_cli_usage_error("tags", "no tag size: give --size METRES (edge of the black square)");
        if (!(size > 0.0 && size <= 10.0))
            return kt_cli_usage_error("tags", "--size %g: expected the black square's edge in metres, in (0, 10]",
                                      size);
        if (!(ids = malloc(KT_TAG_SHEET_MAX_TAGS * sizeof *ids)))
            return KT_EXIT_FAILURE;
        size_t nids = 0;
        const char *why = kt__parse_ids(ids_s, ncodes, ids, KT_TAG_SHEET_MAX_TAGS, &nids);
        if (why) {
            free(ids);
            return kt_cli_usage_error("tags", "--ids %s: %s", ids_s, why);
        }
        kt_tag_sheet_options o;
        memset(&o, 0, sizeof o);
        o.family = fam;
        o.ids = ids;
        o.id_count = nids;
        o.tag_size = size;
        o.quiet_zone = quiet > 0.0 ? quiet : 0.0;
        o.spacing = spacing > 0.0 ? spacing : 0.0;
        o.margin = margin > 0.0 ? margin : 0.0;
        o.no_legend = no_legend != 0;
        if (page_s && !kt__parse_page(page_s, &o)) {
            free(ids);
            return kt_cli_usage_error("tags", "--page %s: expected a4, letter, single or WxHmm (e.g. 300x400mm)",
                                      page_s);
        }
        st = kt_tag_sheet_layout(&o, &layout);
    }
    free(ids);
    if (st != KT_OK)
        return kt_cli_report_failure("tags", st);
    KT_LOG_INFO("%zu %s tags on %zu page%s of %.0f x %.0f mm", layout.tag_count, layout.family, layout.page_count,
                layout.page_count == 1 ? "" : "s", 1e3 * layout.page_width, 1e3 * layout.page_height);
    char path[4096];
    for (size_t p = 0; p < layout.page_count && st == KT_OK; ++p) {
        kt__page_path(out, p, path, sizeof path);
        st = png ? kt_tag_layout_write_png(&layout, p, dpi, path) : kt_tag_layout_write_svg(&layout, p, path);
        if (st == KT_OK)
            KT_LOG_INFO("wrote %s", path);
    }
    kt_tag_layout_free(&layout);
    return st == KT_OK ? KT_EXIT_OK : kt_cli_report_failure("tags", st);
}
