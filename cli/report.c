/* cli/report.c: kt_report_write, the page around the sections: head and style, summary table,
 * plots (report_plots.c), thumbnails and the 3D viewer (report_viewer.c). The page is built
 * in the atomic file's temporary and committed at the end, so a failure anywhere leaves an
 * earlier report in place. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "capture/image.h"
#include "cli/report_internal.h"
#include "core/atomic_file.h"

static const char kt__style[] =
    "body{font:14px/1.45 system-ui,sans-serif;margin:0;background:#eef1f5;color:#1d2430}"
    "header{background:#1d2a3a;color:#fff;padding:18px 28px}header h1{margin:0;font-size:22px}"
    "header p{margin:4px 0 0;color:#b8c4d4}main{max-width:1100px;margin:0 auto;padding:16px}"
    ".card{background:#fff;border-radius:8px;box-shadow:0 1px 3px #0002;padding:14px 18px;margin:14px 0}"
    "h2{font-size:17px;margin:0 0 8px}.note{color:#5a6577;margin:0 0 8px}"
    "table.kv{border-collapse:collapse;width:100%}table.kv td,table.kv th{padding:4px 10px;"
    "border-bottom:1px solid #e3e7ee;text-align:left;vertical-align:top}table.kv th{background:#f6f8fb}"
    "table.kv td.k{color:#5a6577;width:34%}table.kv tr.h td{font-weight:600;background:#f6f8fb}"
    "svg.plot{width:100%;height:auto;display:block;margin:6px 0}svg .t{font-size:14px;font-weight:600}"
    "svg .g{stroke:#e3e7ee}svg .frame{fill:none;stroke:#9aa5b5}svg .ln{fill:none;stroke-width:1.6}"
    "svg .xt{font-size:11px;text-anchor:middle;fill:#5a6577}svg .yt{font-size:11px;text-anchor:end;fill:#5a6577}"
    "svg .xl{font-size:12px;text-anchor:end;fill:#5a6577}svg .yl{font-size:12px;text-anchor:middle;fill:#5a6577}"
    "svg .lg{font-size:12px;fill:#1d2430}"
    "#thumbnails{display:flex;flex-wrap:wrap;gap:10px}#thumbnails figure{margin:0}"
    "#thumbnails img{display:block;max-width:100%;border-radius:4px}#thumbnails figcaption{color:#5a6577;font-size:12px}"
    "#viewer{width:100%;height:520px;background:#f4f6fa;border-radius:6px;overflow:hidden}"
    ".controls{display:flex;gap:10px;align-items:center;margin:8px 0}.controls input{flex:1}"
    "#viewer-status{font-family:monospace;color:#5a6577;margin:4px 0 0}";

static void kt__summary(FILE *f, const kt_report *r)
{
    if (r->summary_count == 0)
        return;
    fputs("<section class=\"card\"><h2>Summary</h2>\n<table class=\"kv\" id=\"summary\">\n", f);
    for (size_t i = 0; i < r->summary_count; ++i) {
        const kt_report_line *l = &r->summary[i];
        if (!l->value) {
            fputs("<tr class=\"h\"><td colspan=\"2\">", f);
            kt__html_write(f, l->key);
        } else {
            fputs("<tr><td class=\"k\">", f);
            kt__html_write(f, l->key);
            fputs("</td><td>", f);
            kt__html_write(f, l->value);
        }
        fputs("</td></tr>\n", f);
    }
    fputs("</table>\n</section>\n", f);
}

static kt_status kt__thumbnails(FILE *f, const kt_report *r)
{
    if (r->thumbnail_count == 0)
        return KT_OK;
    const int side = r->thumbnail_side > 0 ? r->thumbnail_side : 480;
    fputs("<section class=\"card\"><h2>Overlay frames</h2>\n<div id=\"thumbnails\">\n", f);
    for (size_t i = 0; i < r->thumbnail_count; ++i) {
        const kt_report_thumbnail *t = &r->thumbnails[i];
        uint8_t *png = NULL;
        size_t size = 0;
        int w = 0, h = 0;
        kt_status st = kt_image_thumbnail_png(t->path, side, &png, &size, &w, &h);
        if (st != KT_OK) {
            char why[KT_STATUS_DETAIL_MAX];
            snprintf(why, sizeof why, "%s", kt_status_detail());
            return kt_fail(st, "report: thumbnail %zu: %s", i, why);
        }
        const char *slash = strrchr(t->path, '/');
        const char *caption = t->caption ? t->caption : slash ? slash + 1 : t->path;
        fprintf(f, "<figure><img width=\"%d\" height=\"%d\" alt=\"", w, h);
        kt__html_write(f, caption);
        fputs("\" src=\"data:image/png;base64,", f);
        kt__base64_write(f, png, size);
        fputs("\"><figcaption>", f);
        kt__html_write(f, caption);
        fputs("</figcaption></figure>\n", f);
        free(png);
    }
    fputs("</div>\n</section>\n", f);
    return KT_OK;
}

static kt_status kt__check(const kt_report *r)
{
    if (!r->title || !*r->title)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: the report has no title");
    const int per_frame = r->residual_rms_mm || r->residual_max_mm || r->visibility;
    int feet_traces = 0;
    for (size_t i = 0; i < r->foot_count; ++i)
        feet_traces |= r->feet[i].height_before || r->feet[i].height_after || r->feet[i].slide_before ||
                       r->feet[i].slide_after || r->feet[i].contact_count;
    if ((per_frame || feet_traces) && r->frame_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: per-frame data given with frame_count 0");
    if (r->visibility && r->tag_count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: visibility given with tag_count 0");
    if ((r->target_count && !r->targets) || (r->foot_count && !r->feet) || (r->thumbnail_count && !r->thumbnails) ||
        (r->summary_count && !r->summary))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: a count is set but its array is NULL");
    for (size_t i = 0; i < r->thumbnail_count; ++i)
        if (!r->thumbnails[i].path)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: thumbnail %zu has no path", i);
    for (size_t i = 0; i < r->summary_count; ++i)
        if (!r->summary[i].key)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: summary line %zu has no key", i);
    for (size_t i = 0; i < r->foot_count; ++i)
        if (r->feet[i].contact_count && !r->feet[i].contacts)
            return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: foot %zu has contacts counted but none given", i);
    return KT_OK;
}

kt_status kt_report_write(const kt_report *r, const char *html_path)
{
    if (!r || !html_path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_report_write: report or path is NULL");
    kt_status st = kt__check(r);
    if (st != KT_OK)
        return st;
    kt_atomic_file *af = NULL;
    st = kt_atomic_file_open(html_path, &af);
    if (st != KT_OK)
        return st;
    FILE *f = kt_atomic_file_stream(af);
    fputs("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
          "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>",
          f);
    kt__html_write(f, r->title);
    fprintf(f, "</title>\n<style>%s</style>\n</head>\n<body>\n<header><h1>", kt__style);
    kt__html_write(f, r->title);
    fputs("</h1>", f);
    if (r->subtitle) {
        fputs("<p>", f);
        kt__html_write(f, r->subtitle);
        fputs("</p>", f);
    }
    fputs("</header>\n<main>\n", f);
    kt__summary(f, r);
    if (kt__report_has_viewer(r))
        st = kt__report_viewer(f, r);
    if (st == KT_OK)
        st = kt__thumbnails(f, r);
    if (st == KT_OK)
        st = kt__report_plots(f, r);
    if (st != KT_OK) {
        kt_atomic_file_abort(af);
        return st;
    }
    fputs("</main>\n</body>\n</html>\n", f);
    return kt_atomic_file_commit(af);
}
