/* capture/calibrate_points.c: calibration from board correspondences with outlier-view
 * rejection and an image-coverage figure (calibrate.h); the fit itself is
 * cv::calibrateCamera in calibrate_cv.cc. */
#include "capture/calibrate.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/log.h"

/* Views whose RMS is below this are never outliers: with near-perfect corners the median
 * is tiny and ordinary view-to-view variation would exceed any multiple of it. */
#define KT__OUTLIER_FLOOR_PX 0.3

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static kt_status check_views(const kt_calib_points *views, size_t count, int width, int height,
                             const kt_calib_points_options *o)
{
    if (width < 1 || height < 1 || width > KT_IMAGE_MAX_SIDE || height > KT_IMAGE_MAX_SIDE)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_calibrate_points: image size %dx%d", width, height);
    if (o->flags & ~KT_CALIB_FLAGS_ALL)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_calibrate_points: unknown flag bits 0x%x",
                       o->flags & ~KT_CALIB_FLAGS_ALL);
    if (!isfinite(o->outlier_factor) || (o->outlier_factor > 0.0 && o->outlier_factor < 1.0))
        return kt_fail(KT_ERR_INVALID_ARG,
                       "kt_calibrate_points: outlier factor %g, expected >= 1, 0 (default 3) or "
                       "< 0 (off)",
                       o->outlier_factor);
    if (o->grid_cols < 0 || o->grid_rows < 0 || o->grid_cols > 1000 || o->grid_rows > 1000 ||
        !isfinite(o->coverage_warn) || o->coverage_warn < 0.0 || o->coverage_warn > 1.0)
        return kt_fail(KT_ERR_INVALID_ARG,
                       "kt_calibrate_points: coverage grid %dx%d or warning level %g out of range",
                       o->grid_cols, o->grid_rows, o->coverage_warn);
    if (count < KT_CALIB_MIN_VIEWS)
        return kt_fail(KT_ERR_DEGENERATE, "kt_calibrate_points: %zu views, at least %d needed",
                       count, KT_CALIB_MIN_VIEWS);
    for (size_t v = 0; v < count; ++v) {
        if (!views[v].object || !views[v].image || views[v].count < 4)
            return kt_fail(KT_ERR_INVALID_ARG,
                           "kt_calibrate_points: view %zu has %zu points, expected >= 4", v,
                           views[v].count);
        for (size_t i = 0; i < views[v].count; ++i)
            if (!isfinite(views[v].object[3 * i]) || !isfinite(views[v].object[3 * i + 1]) ||
                !isfinite(views[v].object[3 * i + 2]) || !isfinite(views[v].image[2 * i]) ||
                !isfinite(views[v].image[2 * i + 1]))
                return kt_fail(KT_ERR_INVALID_ARG,
                               "kt_calibrate_points: view %zu point %zu is not finite", v, i);
    }
    return KT_OK;
}

static double coverage(const kt_calib_points *views, const bool *rejected, size_t count,
                       int width, int height, int gc, int gr)
{
    unsigned char *hit = calloc((size_t)gc * (size_t)gr, 1);
    if (!hit)
        return 0.0;
    size_t covered = 0;
    for (size_t v = 0; v < count; ++v) {
        if (rejected[v])
            continue;
        for (size_t i = 0; i < views[v].count; ++i) {
            int cx = (int)floor((views[v].image[2 * i] + 0.5) * gc / width);
            int cy = (int)floor((views[v].image[2 * i + 1] + 0.5) * gr / height);
            if (cx < 0 || cy < 0 || cx >= gc || cy >= gr)
                continue;
            if (!hit[cy * gc + cx]++)
                ++covered;
        }
    }
    free(hit);
    return (double)covered / ((double)gc * (double)gr);
}

kt_status kt_calibrate_points(const kt_calib_points *views, size_t count, int width, int height,
                              const kt_calib_points_options *options, kt_calib_points_result *out)
{
    if (!views || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_calibrate_points: views or out is NULL");
    kt_calib_points_options o;
    memset(&o, 0, sizeof o);
    if (options)
        o = *options;
    kt_status s = check_views(views, count, width, height, &o);
    if (s != KT_OK)
        return s;
    const double factor = o.outlier_factor == 0.0 ? 3.0 : o.outlier_factor;
    const int gc = o.grid_cols ? o.grid_cols : 8, gr = o.grid_rows ? o.grid_rows : 6;
    const double warn = o.coverage_warn ? o.coverage_warn : 0.5;

    kt_calib_points_result r;
    memset(&r, 0, sizeof r);
    r.view_count = count;
    r.view_rms = calloc(count, sizeof *r.view_rms);
    r.rejected = calloc(count, sizeof *r.rejected);
    bool *use = calloc(count, sizeof *use);
    double *sorted = calloc(count, sizeof *sorted);
    if (!r.view_rms || !r.rejected || !use || !sorted) {
        s = kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_calibrate_points: %zu views", count);
        goto fail;
    }
    for (;;) {
        size_t kept = 0;
        for (size_t v = 0; v < count; ++v)
            if ((use[v] = !r.rejected[v]))
                ++kept;
        s = kt__calibrate_points_cv(views, use, count, width, height, o.flags, &r.camera, r.view_rms);
        if (s != KT_OK)
            goto fail;
        ++r.rounds;
        if (factor < 0.0)
            break;
        size_t k = 0;
        for (size_t v = 0; v < count; ++v)
            if (use[v])
                sorted[k++] = r.view_rms[v];
        qsort(sorted, k, sizeof *sorted, cmp_double);
        const double median = k % 2 ? sorted[k / 2] : 0.5 * (sorted[k / 2 - 1] + sorted[k / 2]);
        const double limit = fmax(factor * median, KT__OUTLIER_FLOOR_PX);
        size_t drop = 0;
        for (size_t v = 0; v < count; ++v)
            if (use[v] && r.view_rms[v] > limit)
                ++drop;
        if (drop == 0 || kept - drop < KT_CALIB_MIN_VIEWS)
            break;
        for (size_t v = 0; v < count; ++v)
            if (use[v] && r.view_rms[v] > limit) {
                KT_LOG_WARN("calibration: view %zu rejected, RMS %.3f px > %.3f px (%.1f x median "
                            "%.3f px)",
                            v, r.view_rms[v], limit, factor, median);
                r.rejected[v] = true;
                ++r.rejected_count;
            }
    }
    r.coverage = coverage(views, r.rejected, count, width, height, gc, gr);
    if (r.coverage < warn)
        KT_LOG_WARN("calibration: the board covered %.0f %% of a %dx%d grid over the image "
                    "(below %.0f %%): the distortion is extrapolated near the edges; add views "
                    "with the board near the corners",
                    100.0 * r.coverage, gc, gr, 100.0 * warn);
    free(use);
    free(sorted);
    *out = r;
    return KT_OK;
fail:
    free(use);
    free(sorted);
    kt_calib_points_result_free(&r);
    return s;
}

void kt_calib_points_result_free(kt_calib_points_result *result)
{
    if (!result)
        return;
    free(result->view_rms);
    free(result->rejected);
    memset(result, 0, sizeof *result);
}
