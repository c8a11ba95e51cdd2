// capture/pnp_cv.cc: cv::solvePnPGeneric(SOLVEPNP_IPPE_SQUARE) behind a C entry point, for
// tests. Every exception is caught; OpenCV types never leave this file.
#include "capture/pnp_cv.h"

#include <cmath>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

extern "C" kt_status kt_pnp_cv_ippe_square(const kt_camera *cam, const double corners[8], double size,
                                           kt_xform camera_from_tag[2], double rms_px[2], size_t *count)
{
    if (!cam || !corners || !camera_from_tag || !rms_px || !count)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_pnp_cv_ippe_square: NULL argument");
    if (!(size > 0.0) || !std::isfinite(size))
        return kt_fail(KT_ERR_INVALID_ARG, "kt_pnp_cv_ippe_square: size %g", size);
    for (int i = 0; i < 8; ++i)
        if (!std::isfinite(corners[i]))
            return kt_fail(KT_ERR_INVALID_ARG, "kt_pnp_cv_ippe_square: corner %d not finite", i / 2);
    try {
        const double h = 0.5 * size;
        // OpenCV's required order is kinetag's corners 3, 2, 1, 0 (same frame: x right, y up).
        std::vector<cv::Point3d> obj = {{-h, h, 0}, {h, h, 0}, {h, -h, 0}, {-h, -h, 0}};
        std::vector<cv::Point2d> img;
        for (int k = 3; k >= 0; --k)
            img.emplace_back(corners[2 * k], corners[2 * k + 1]);
        cv::Matx33d k(cam->fx, 0, cam->cx, 0, cam->fy, cam->cy, 0, 0, 1);
        std::vector<double> dist(cam->distortion, cam->distortion + (cam->distortion_count ? cam->distortion_count : 0));
        std::vector<cv::Mat> rvecs, tvecs;
        cv::Mat err;
        int n = cv::solvePnPGeneric(obj, img, k, dist, rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE,
                                    cv::noArray(), cv::noArray(), err);
        if (n <= 0)
            return kt_fail(KT_ERR_DEPENDENCY, "kt_pnp_cv_ippe_square: OpenCV found no pose");
        size_t m = n > 2 ? 2 : (size_t)n;
        for (size_t i = 0; i < m; ++i) {
            cv::Mat r, t;
            rvecs[i].convertTo(r, CV_64F);
            tvecs[i].convertTo(t, CV_64F);
            camera_from_tag[i].q = kt_quat_from_rotvec(kt_vec3_make(r.at<double>(0), r.at<double>(1), r.at<double>(2)));
            camera_from_tag[i].t = kt_vec3_make(t.at<double>(0), t.at<double>(1), t.at<double>(2));
            cv::Mat e;
            err.convertTo(e, CV_64F);
            rms_px[i] = e.total() > i ? e.at<double>((int)i) : NAN;
        }
        *count = m;
        return KT_OK;
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "kt_pnp_cv_ippe_square: OpenCV: %s", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "kt_pnp_cv_ippe_square: unknown exception");
    }
}
