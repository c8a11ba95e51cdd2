/* capture/calibrate_run.c: board specs, frame examination and the calibrate entry point
 * (calibrate_run.h); view selection is in calib_select.c. */
#include "capture/calibrate_run.h"

#include <ctype.h>
#include <stdio.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "capture/aprilgrid.h"
#include "capture/calib_select.h"
#include "capture/image.h"
#include "capture/video.h"
#include "core/log.h"
#include "core/progress.h"

static kt_status spec_error(const char *spec, const char *what)
{
    return kt_fail(KT_ERR_PARSE,
                   "board \"%s\": %s; expected \"chessboard:COLSxROWS:SQUARE_M\" or "
                   "\"aprilgrid:COLSxROWS:TAGSIZE_M:SPACING[:FIRST_ID][:tag36h11]\"",
                   spec, what);
}

/* The FAMILY field of an AprilGrid spec: tag36h11 only, since Kalibr's AprilGrid
 * (capture/tag_sheet.h) and its detector (capture/aprilgrid.h) are built on it. */
static kt_status check_family(const char *spec, const char *family)
{
    char known[512];
    size_t len = 0;
    int found = 0;
    known[0] = '\0';
    for (size_t i = 0; i < kt_tag_family_count(); ++i) {
        const char *name = kt_tag_family_name(i);
        found = found || strcmp(name, family) == 0;
        const int w = snprintf(known + len, sizeof known - len, "%s%s", i ? ", " : "", name);
        if (w > 0 && (size_t)w < sizeof known - len)
            len += (size_t)w;
    }
    if (strcmp(family, "tag36h11") == 0)
        return KT_OK;
    if (!found)
        return kt_fail(KT_ERR_PARSE,
                       "board \"%s\": unknown tag family \"%s\" (known: %s); an AprilGrid is tag36h11",
                       spec, family, known);
    return kt_fail(KT_ERR_UNSUPPORTED,
                   "board \"%s\": tag family \"%s\" is known but AprilGrid boards are tag36h11 only "
                   "(Kalibr's target)", spec, family);
}

/* Reads "AxB" at *p. */
static int parse_dims(const char **p, int *a, int *b)
{
    char *e;
    errno = 0;
    long x = strtol(*p, &e, 10);
    if (e == *p || (*e != 'x' && *e != 'X') || errno)
        return 0;
    const char *q = e + 1;
    long y = strtol(q, &e, 10);
    if (e == q || errno || x < 1 || y < 1 || x > 1000 || y > 1000)
        return 0;
    *a = (int)x;
    *b = (int)y;
    *p = e;
    return 1;
}

static int parse_num(const char **p, double *v)
{
    if (**p != ':')
        return 0;
    char *e;
    *v = strtod(*p + 1, &e);
    if (e == *p + 1 || !isfinite(*v))
        return 0;
    *p = e;
    return 1;
}

kt_status kt_calib_board_parse(const char *spec, kt_calib_board *out)
{
    if (!spec || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_calib_board_parse: spec or out is NULL");
    kt_calib_board b;
    memset(&b, 0, sizeof b);
    const char *p;
    if (strncmp(spec, "chessboard:", 11) == 0) {
        p = spec + 11;
        b.kind = KT_BOARD_CHESSBOARD;
        if (!parse_dims(&p, &b.chessboard.cols, &b.chessboard.rows))
            return spec_error(spec, "inner corners must be COLSxROWS, 1..1000 each");
        if (b.chessboard.cols < 2 || b.chessboard.rows < 2)
            return spec_error(spec, "a chessboard needs at least 2x2 inner corners");
        if (!parse_num(&p, &b.chessboard.square_size) || !(b.chessboard.square_size > 0.0) ||
            b.chessboard.square_size > 10.0)
            return spec_error(spec, "square size must be a number of metres in (0, 10]");
    } else if (strncmp(spec, "aprilgrid:", 10) == 0) {
        p = spec + 10;
        b.kind = KT_BOARD_APRILGRID;
        if (!parse_dims(&p, &b.aprilgrid.cols, &b.aprilgrid.rows))
            return spec_error(spec, "tags must be COLSxROWS, 1..1000 each");
        if (!parse_num(&p, &b.aprilgrid.tag_size) || !(b.aprilgrid.tag_size > 0.0) || b.aprilgrid.tag_size > 10.0)
            return spec_error(spec, "tag size must be a number of metres in (0, 10]");
        if (!parse_num(&p, &b.aprilgrid.spacing) || b.aprilgrid.spacing <= 0.0 ||
            b.aprilgrid.spacing > 1.0)
            return spec_error(spec, "tag spacing must be a fraction of the tag size in (0, 1]");
        double first = 0.0;
        if (*p == ':' && (isdigit((unsigned char)p[1]) || p[1] == '-' || p[1] == '+' || p[1] == '.')) {
            if (!parse_num(&p, &first) || first < 0.0 || first != floor(first) || first > 586.0)
                return spec_error(spec, "first id must be an integer 0..586");
        }
        b.aprilgrid.first_id = (int)first;
        if (*p == ':') {
            kt_status fs = check_family(spec, p + 1);
            if (fs != KT_OK)
                return fs;
            p += strlen(p);
        }
        if (kt_aprilgrid_validate(&b.aprilgrid) != KT_OK) {
            char why[256];
            strncpy(why, kt_status_detail(), sizeof why - 1);
            why[sizeof why - 1] = '\0';
            return spec_error(spec, why);
        }
    } else {
        return spec_error(spec, "unknown board type");
    }
    if (*p != '\0')
        return spec_error(spec, "unexpected text after the last field");
    *out = b;
    return KT_OK;
}

static int is_video(const char *path)
{
    static const char *const ext[] = {".avi", ".mp4", ".mkv", ".mov", ".m4v", ".webm"};
    const char *dot = strrchr(path, '.');
    if (!dot)
        return 0;
    for (size_t i = 0; i < sizeof ext / sizeof ext[0]; ++i)
        if (strcasecmp(dot, ext[i]) == 0)
            return 1;
    return 0;
}

typedef struct run_state {
    const kt_calib_board *board;
    const kt_calibrate_run_options *o;
    kt_tag_detector *det;
    kt__calib_settings chess;
    double *obj, *uv;          /* scratch, 4 * tags or cols * rows points */
    size_t cap;
    kt__calib_pool pool;
    int width, height;
    const char *first_path;
} run_state;

/* Variance of the 4-neighbour Laplacian over the box [x0, x1] x [y0, y1]. */
static double laplacian_variance(const kt_image *img, int x0, int y0, int x1, int y1)
{
    if (x0 < 1) x0 = 1;
    if (y0 < 1) y0 = 1;
    if (x1 > img->width - 2) x1 = img->width - 2;
    if (y1 > img->height - 2) y1 = img->height - 2;
    double s = 0.0, s2 = 0.0;
    size_t n = 0;
    for (int y = y0; y <= y1; ++y) {
        const uint8_t *r = img->buf + (size_t)y * img->stride;
        for (int x = x0; x <= x1; ++x) {
            const double l = (double)r[x - 1] + r[x + 1] + r[x - img->stride] + r[x + img->stride] - 4.0 * r[x];
            s += l;
            s2 += l * l;
            ++n;
        }
    }
    if (n == 0)
        return 0.0;
    const double m = s / (double)n;
    return s2 / (double)n - m * m;
}

static kt_status examine(run_state *st, const kt_image *img, size_t input, size_t frame,
                         const char *path)
{
    if (st->width == 0) {
        st->width = img->width;
        st->height = img->height;
        st->first_path = path;
    } else if (img->width != st->width || img->height != st->height) {
        return kt_fail(KT_ERR_INVALID_ARG, "%s: %dx%d, expected %dx%d like %s", path, img->width,
                       img->height, st->width, st->height, st->first_path);
    }
    size_t n = 0, foreign = 0;
    if (st->board->kind == KT_BOARD_APRILGRID) {
        kt_aprilgrid_detect_options d;
        memset(&d, 0, sizeof d);
        d.subpix_half_window = st->o->subpix_half_window;
        /* Two tags (8 coplanar points on two squares) at least, so a single tag seen
         * from afar does not make a weak view. */
        d.min_tags = 2;
        kt_aprilgrid_detect_stats ds;
        kt_status s = kt_aprilgrid_detect_counted(st->det, &st->board->aprilgrid, img, &d, st->obj,
                                                st->uv, st->cap, &n, &ds);
        if (s != KT_OK)
            return s;
        foreign = ds.foreign;
    } else {
        int found = 0;
        kt_status s = kt__chessboard_detect_cv(img, &st->board->chessboard, &st->chess, st->uv, &found);
        if (s != KT_OK)
            return s;
        if (found) {
            const kt_chessboard *c = &st->board->chessboard;
            n = (size_t)c->cols * (size_t)c->rows;
            for (int j = 0; j < c->rows; ++j)
                for (int i = 0; i < c->cols; ++i) {
                    double *o = st->obj + 3 * ((size_t)j * (size_t)c->cols + (size_t)i);
                    o[0] = i * c->square_size;
                    o[1] = j * c->square_size;
                    o[2] = 0.0;
                }
        }
    }
    double sharp = 0.0;
    if (n > 0) {
        double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
        for (size_t i = 0; i < n; ++i) {
            x0 = fmin(x0, st->uv[2 * i]);
            x1 = fmax(x1, st->uv[2 * i]);
            y0 = fmin(y0, st->uv[2 * i + 1]);
            y1 = fmax(y1, st->uv[2 * i + 1]);
        }
        sharp = laplacian_variance(img, (int)x0, (int)y0, (int)ceil(x1), (int)ceil(y1));
    }
    kt_status s = kt__calib_pool_add(&st->pool, input, frame, st->obj, st->uv, n, sharp);
    if (s == KT_OK)
        st->pool.frames[st->pool.count - 1].foreign_tags = foreign;
    return s;
}

static kt_status run_inputs(run_state *st, const char *const *inputs, size_t count)
{
    const size_t step = st->o->frame_step ? st->o->frame_step : 1;
    for (size_t k = 0; k < count; ++k) {
        kt_status s;
        if (!is_video(inputs[k])) {
            kt_image *img = NULL;
            s = kt_image_read_gray(inputs[k], &img);
            if (s == KT_OK)
                s = examine(st, img, k, 0, inputs[k]);
            if (st->o->progress)
                kt_progress_add(st->o->progress, 1);
            kt_image_destroy(img);
            if (s != KT_OK)
                return s;
            continue;
        }
        kt_video_reader *r = NULL;
        s = kt_video_open(inputs[k], &r);
        if (s != KT_OK)
            return s;
        const kt_video_info info = kt_video_reader_info(r);
        kt_image *img = NULL;
        s = kt_image_create(info.width, info.height, &img);
        for (size_t f = 0; s == KT_OK; ++f) {
            int end = 0;
            s = kt_video_read_gray(r, img, NULL, &end);
            if (s != KT_OK || end)
                break;
            if (f % step == 0)
                s = examine(st, img, k, f, inputs[k]);
            if (st->o->progress)
                kt_progress_add(st->o->progress, 1);
        }
        kt_image_destroy(img);
        kt_video_close(r);
        if (s != KT_OK)
            return s;
    }
    return KT_OK;
}

kt_status kt_calibrate_run(const kt_calibrate_run_options *o, const char *const *inputs,
                           size_t count, kt_camera *camera, kt_calibrate_report *report)
{
    if (!o || !inputs || !camera || !report || !o->board)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_calibrate_run: NULL argument or no board");
    if (count == 0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_calibrate_run: no inputs");
    for (size_t i = 0; i < count; ++i)
        if (!inputs[i])
            return kt_fail(KT_ERR_INVALID_ARG, "kt_calibrate_run: inputs[%zu] is NULL", i);
    if (o->subpix_half_window < 0 || o->subpix_half_window > 100)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_calibrate_run: subpix_half_window %d, expected 0..100",
                       o->subpix_half_window);
    kt_calib_board board;
    kt_status s = kt_calib_board_parse(o->board, &board);
    if (s != KT_OK)
        return s;
    run_state st;
    memset(&st, 0, sizeof st);
    st.board = &board;
    st.o = o;
    st.chess = (kt__calib_settings){5, 30, 0.1, 0};
    st.cap = board.kind == KT_BOARD_APRILGRID
                 ? 4 * (size_t)board.aprilgrid.cols * (size_t)board.aprilgrid.rows
                 : (size_t)board.chessboard.cols * (size_t)board.chessboard.rows;
    st.obj = malloc(st.cap * 3 * sizeof *st.obj);
    st.uv = malloc(st.cap * 2 * sizeof *st.uv);
    if (!st.obj || !st.uv)
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_calibrate_run: %zu points", st.cap);
    if (s == KT_OK && board.kind == KT_BOARD_APRILGRID)
        s = kt_aprilgrid_detector_create(0, &st.det);
    if (s == KT_OK)
        s = run_inputs(&st, inputs, count);
    kt_tag_detector_destroy(st.det);
    free(st.obj);
    free(st.uv);
    if (s == KT_OK) {
        bool any_video = false;
        for (size_t i = 0; i < count; ++i)
            any_video = any_video || is_video(inputs[i]);
        kt_calib_points_options po;
        memset(&po, 0, sizeof po);
        po.flags = o->flags;
        po.outlier_factor = o->outlier_factor;
        s = kt__calib_select_and_calibrate(&st.pool, st.width, st.height,
                                           o->max_views ? o->max_views : 40, any_video, &po,
                                           camera, report);
    }
    kt__calib_pool_free(&st.pool);
    return s;
}

void kt_calibrate_report_free(kt_calibrate_report *report)
{
    if (!report)
        return;
    free(report->frames);
    memset(report, 0, sizeof *report);
}

const char *kt_calib_frame_fate_name(kt_calib_frame_fate fate)
{
    switch (fate) {
    case KT_FRAME_NO_BOARD: return "no board";
    case KT_FRAME_BLURRED: return "blurred";
    case KT_FRAME_DUPLICATE: return "near-duplicate";
    case KT_FRAME_NOT_CHOSEN: return "not chosen (cap reached)";
    case KT_FRAME_SELECTED: return "selected";
    case KT_FRAME_REJECTED: return "rejected (outlier view)";
    }
    return "?";
}
