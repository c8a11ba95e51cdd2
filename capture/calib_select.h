/* capture/calib_select.h (internal): the frames kt_calibrate_run examined, with their
 * correspondences, and the view selection of calibrate_run.h. */
#ifndef KT_CAPTURE_CALIB_SELECT_H
#define KT_CAPTURE_CALIB_SELECT_H

#include <stddef.h>

#include "capture/calibrate.h"
#include "capture/calibrate_run.h"

typedef struct kt__calib_pool {
    kt_calib_frame *frames;
    size_t count, cap;
    size_t *offset;       /* first point of each frame in obj / uv */
    double *obj, *uv;     /* 3 and 2 doubles per point */
    size_t points, points_cap;
} kt__calib_pool;

/* Appends a frame (n == 0: no board) with copies of its points. */
kt_status kt__calib_pool_add(kt__calib_pool *pool, size_t input, size_t frame, const double *obj,
                             const double *uv, size_t n, double sharpness);

void kt__calib_pool_free(kt__calib_pool *pool);

/* Selects views (always_select: apply the filters even under the cap), calibrates, and
 * fills *camera and *report (frames copied from the pool). */
kt_status kt__calib_select_and_calibrate(const kt__calib_pool *pool, int width, int height,
                                         size_t max_views, int always_select,
                                         const kt_calib_points_options *po, kt_camera *camera,
                                         kt_calibrate_report *report);

#endif
