/* capture/aprilgrid.c: AprilGrid correspondences from AprilTag detections (aprilgrid.h). */
#include "capture/aprilgrid.h"

#include <math.h>
#include <string.h>

#include "capture/calibrate.h"

kt_status kt_aprilgrid_detector_create(int nthreads, kt_tag_detector **out)
{
    kt_tag_detector_options o;
    memset(&o, 0, sizeof o);
    o.family = "tag36h11";
    o.quad_sigma = KT_APRILGRID_QUAD_SIGMA;
    o.nthreads = nthreads;
    return kt_tag_detector_create(&o, out);
}

kt_status kt_aprilgrid_detect(kt_tag_detector *det, const kt_aprilgrid *board, const kt_image *img,
                              const kt_aprilgrid_detect_options *options, double *object,
                              double *image, size_t capacity, size_t *count, size_t *tags_out)
{
    kt_aprilgrid_detect_stats st;
    kt_status s = kt_aprilgrid_detect_counted(det, board, img, options, object, image, capacity, count, &st);
    if (s == KT_OK && tags_out)
        *tags_out = st.tags;
    return s;
}

kt_status kt_aprilgrid_detect_counted(kt_tag_detector *det, const kt_aprilgrid *board, const kt_image *img,
                                    const kt_aprilgrid_detect_options *options, double *object,
                                    double *image, size_t capacity, size_t *count,
                                    kt_aprilgrid_detect_stats *stats)
{
    if (!det || !img || !object || !image || !count)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_aprilgrid_detect: NULL argument");
    kt_status s = kt_aprilgrid_validate(board);
    if (s != KT_OK)
        return s;
    const int ntags = board->cols * board->rows;
    if (capacity < 4 * (size_t)ntags)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_aprilgrid_detect: capacity %zu < %d corners",
                       capacity, 4 * ntags);
    const kt_tag_detector_options dopt = kt_tag_detector_get_options(det);
    if (strcmp(dopt.family, "tag36h11") != 0)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "kt_aprilgrid_detect: detector family %s, an AprilGrid is tag36h11",
                       dopt.family);
    kt_aprilgrid_detect_options o;
    memset(&o, 0, sizeof o);
    if (options)
        o = *options;
    if (o.subpix_half_window < 0 || o.subpix_half_window > 100 || o.subpix_max_iterations < 0 ||
        !isfinite(o.subpix_epsilon) || o.subpix_epsilon < 0.0)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_aprilgrid_detect: sub-pixel options out of range");

    kt_tag_detection *d = NULL;
    size_t n = 0;
    s = kt_tag_detector_detect(det, img, &d, &n);
    if (s != KT_OK)
        return s;
    size_t k = 0, tags = 0, foreign = 0, repeated = 0, unrefined = 0;
    double min_edge = INFINITY;
    int last = -1;
    for (size_t i = 0; i < n; ++i) {
        const int idx = d[i].id - board->first_id;
        /* Detections are sorted by id: a repeated id (a reflection, a second board) is
         * ambiguous, so only its first detection is used. */
        if (idx < 0 || idx >= ntags) {
            ++foreign;
            continue;
        }
        if (d[i].id == last) {
            ++repeated;
            continue;
        }
        last = d[i].id;
        double cc[4][2];
        for (int c = 0; c < 4; ++c) {
            cc[c][0] = d[i].corners[c][0] - 0.5;
            cc[c][1] = d[i].corners[c][1] - 0.5;
        }
        if (!kt__aprilgrid_refine_quad(img, cc)) {
            ++unrefined;
            continue;
        }
        ++tags;
        for (int c = 0; c < 4; ++c) {
            const kt_vec3 p = kt_aprilgrid_corner(board, idx, c);
            object[3 * k] = p.x;
            object[3 * k + 1] = p.y;
            object[3 * k + 2] = 0.0;
            image[2 * k] = cc[c][0];
            image[2 * k + 1] = cc[c][1];
            const int c2 = (c + 1) & 3;
            const double e = hypot(cc[c2][0] - cc[c][0], cc[c2][1] - cc[c][1]);
            if (e < min_edge)
                min_edge = e;
            ++k;
        }
    }
    const size_t min_tags = o.min_tags ? o.min_tags : 1;
    if (tags < min_tags) {
        k = 0;
        tags = 0;
    }
    if (k > 0 && o.subpix_half_window > 0) {
        /* The search window must stay within the corner square (spacing x edge) and the
         * tag's outer black cell (edge / 8), or cornerSubPix is pulled to a neighbouring
         * edge: half the smaller of the two. */
        int hw = o.subpix_half_window;
        const int cap = (int)floor(0.5 * fmin(board->spacing, 0.125) * min_edge);
        if (hw > cap)
            hw = cap;
        if (hw >= 2) {
            s = kt__corner_subpix_cv(img, image, k, hw,
                                     o.subpix_max_iterations ? o.subpix_max_iterations : 30,
                                     o.subpix_epsilon > 0.0 ? o.subpix_epsilon : 0.01);
            if (s != KT_OK)
                return s;
        }
    }
    *count = k;
    if (stats)
        *stats = (kt_aprilgrid_detect_stats){tags, foreign, repeated, unrefined};
    return KT_OK;
}
