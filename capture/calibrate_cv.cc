// capture/calibrate_cv.cc: chessboard calibration over OpenCV's calib3d. Every entry point
// catches all exceptions; OpenCV types never leave this file.
#include "capture/calibrate.h"

#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "capture/image.h"
#include "core/log.h"

namespace {

// Images wider than this are searched for a chessboard at half size.
constexpr int KT__CHESS_FULL_WIDTH = 1000;

struct image_deleter {
    void operator()(kt_image *img) const { kt_image_destroy(img); }
};
using image_ptr = std::unique_ptr<kt_image, image_deleter>;

struct views_deleter {
    void operator()(kt_calib_view *v) const { std::free(v); }
};

int cv_flags(unsigned flags)
{
    int f = 0;
    if (flags & KT_CALIB_FIX_ASPECT_RATIO)
        f |= cv::CALIB_FIX_ASPECT_RATIO;
    if (flags & KT_CALIB_FIX_PRINCIPAL_POINT)
        f |= cv::CALIB_FIX_PRINCIPAL_POINT;
    if (flags & KT_CALIB_ZERO_TANGENT_DIST)
        f |= cv::CALIB_ZERO_TANGENT_DIST;
    if (flags & KT_CALIB_FIX_K3)
        f |= cv::CALIB_FIX_K3;
    if (flags & KT_CALIB_RATIONAL_MODEL)
        f |= cv::CALIB_RATIONAL_MODEL;
    return f;
}

// Corners of the board in its own plane, in the order findChessboardCorners reports them:
// row by row, along each row first.
std::vector<cv::Point3f> board_points(const kt_chessboard *board)
{
    std::vector<cv::Point3f> pts;
    pts.reserve((size_t)board->cols * (size_t)board->rows);
    for (int j = 0; j < board->rows; ++j)
        for (int i = 0; i < board->cols; ++i)
            pts.emplace_back((float)(i * board->square_size), (float)(j * board->square_size), 0.0f);
    return pts;
}

// Reprojection RMS in px of one view's points through its own board pose from
// calibrateCamera (rvec, tvec) and the calibrated K and distortion.
double view_rms(const std::vector<cv::Point3f> &object, const std::vector<cv::Point2f> &image,
                const cv::Mat &rvec, const cv::Mat &tvec, const cv::Mat &K, const cv::Mat &dist)
{
    std::vector<cv::Point2f> proj;
    cv::projectPoints(object, rvec, tvec, K, dist, proj);
    double sum = 0.0;
    for (size_t i = 0; i < proj.size(); ++i) {
        const double du = (double)proj[i].x - (double)image[i].x;
        const double dv = (double)proj[i].y - (double)image[i].y;
        sum += du * du + dv * dv;
    }
    return std::sqrt(sum / (double)proj.size());
}

// One cv::calibrateCamera (Zhang's method) over the views: the camera it found, checked with
// kt_camera_validate (rms = calibrateCamera's overall RMS), and each view's RMS (view_rms,
// in the order of the views). `who` leads the error details. *camera is untouched on failure.
kt_status fit_views(const char *who, const std::vector<std::vector<cv::Point3f>> &object_points,
                    const std::vector<std::vector<cv::Point2f>> &image_points, int width, int height,
                    unsigned flags, kt_camera *camera, std::vector<double> *rms_of_view)
{
    // With CALIB_FIX_ASPECT_RATIO and no intrinsic guess OpenCV keeps the input fx / fy,
    // so the identity matrix asks for square pixels.
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
    cv::Mat dist;
    std::vector<cv::Mat> rvecs, tvecs;
    const double rms = cv::calibrateCamera(object_points, image_points, cv::Size(width, height), K,
                                           dist, rvecs, tvecs, cv_flags(flags));

    kt_camera cam = kt_camera_make(width, height, K.at<double>(0, 0), K.at<double>(1, 1),
                                   K.at<double>(0, 2), K.at<double>(1, 2));
    cv::Mat d;
    dist.convertTo(d, CV_64F);
    const size_t n_dist = (size_t)d.total();
    const size_t want = (flags & KT_CALIB_RATIONAL_MODEL) ? 8 : 5;
    if (n_dist < want)
        return kt_fail(KT_ERR_DEPENDENCY,
                       "%s: calibrateCamera returned %zu distortion coefficients, expected at "
                       "least %zu",
                       who, n_dist, want);
    for (size_t i = 0; i < want; ++i)
        cam.distortion[i] = d.at<double>((int)i);
    cam.distortion_count = want;
    cam.rms = rms;
    kt_status s = kt_camera_validate(&cam);
    if (s != KT_OK) {
        const std::string why = kt_status_detail(); // kt_fail overwrites the detail buffer
        return kt_fail(KT_ERR_DEPENDENCY, "%s: calibrateCamera gave an invalid camera: %s", who,
                       why.c_str());
    }

    std::vector<double> per_view(object_points.size());
    for (size_t v = 0; v < object_points.size(); ++v)
        per_view[v] = view_rms(object_points[v], image_points[v], rvecs[v], tvecs[v], K, dist);
    *camera = cam;
    *rms_of_view = std::move(per_view);
    return KT_OK;
}

kt_status calibrate(const char *const *paths, size_t count, const kt_chessboard *board,
                    const kt__calib_settings *settings, kt_calib_result *out)
{
    std::unique_ptr<kt_calib_view, views_deleter> views(
        static_cast<kt_calib_view *>(std::calloc(count, sizeof(kt_calib_view))));
    if (!views)
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_calibrate_chessboard_images: %zu views", count);

    const cv::Size pattern(board->cols, board->rows);
    const cv::Size win(settings->subpix_half_window, settings->subpix_half_window);
    const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                settings->subpix_max_iterations, settings->subpix_epsilon);
    const std::vector<cv::Point3f> object = board_points(board);

    std::vector<std::vector<cv::Point3f>> object_points;
    std::vector<std::vector<cv::Point2f>> image_points;
    std::vector<size_t> used; // input index of each used view
    int width = 0, height = 0;
    for (size_t k = 0; k < count; ++k) {
        kt_image *raw = nullptr;
        kt_status s = kt_image_read_gray(paths[k], &raw);
        if (s != KT_OK)
            return s;
        image_ptr img(raw);
        if (k == 0) {
            width = img->width;
            height = img->height;
        } else if (img->width != width || img->height != height) {
            return kt_fail(KT_ERR_INVALID_ARG,
                           "%s: image %zu is %dx%d, expected %dx%d like %s", paths[k], k,
                           img->width, img->height, width, height, paths[0]);
        }
        cv::Mat gray(img->height, img->width, CV_8UC1, img->buf, img->stride);
        std::vector<cv::Point2f> corners;
        bool found = cv::findChessboardCorners(
            gray, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
        if (!found) {
            KT_LOG_WARN("calibration: view %zu (%s): %dx%d chessboard not found, skipped", k,
                        paths[k], board->cols, board->rows);
            continue;
        }
        cv::cornerSubPix(gray, corners, win, cv::Size(-1, -1), crit);
        object_points.push_back(object);
        image_points.push_back(std::move(corners));
        used.push_back(k);
    }
    if (used.size() < KT_CALIB_MIN_VIEWS)
        return kt_fail(KT_ERR_DEGENERATE,
                       "kt_calibrate_chessboard_images: the %dx%d board was found in %zu of %zu "
                       "images, calibration needs at least %d views",
                       board->cols, board->rows, used.size(), count, KT_CALIB_MIN_VIEWS);

    kt_camera cam;
    std::vector<double> rms;
    kt_status s = fit_views("kt_calibrate_chessboard_images", object_points, image_points, width,
                            height, settings->flags, &cam, &rms);
    if (s != KT_OK)
        return s;
    for (size_t v = 0; v < used.size(); ++v) {
        if (!std::isfinite(rms[v]))
            return kt_fail(KT_ERR_DEPENDENCY,
                           "%s: view %zu reprojection RMS is not finite", paths[used[v]], used[v]);
        views.get()[used[v]].found = true;
        views.get()[used[v]].rms = rms[v];
    }

    out->camera = cam;
    out->views = views.release();
    out->view_count = count;
    out->views_used = used.size();
    return KT_OK;
}

kt_status calibrate_points(const kt_calib_points *views, const bool *use, size_t count, int width,
                           int height, unsigned flags, kt_camera *camera, double *view_rms_out)
{
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    std::vector<size_t> used;
    for (size_t v = 0; v < count; ++v) {
        if (!use[v])
            continue;
        std::vector<cv::Point3f> o(views[v].count);
        std::vector<cv::Point2f> p(views[v].count);
        for (size_t i = 0; i < views[v].count; ++i) {
            o[i] = cv::Point3f((float)views[v].object[3 * i], (float)views[v].object[3 * i + 1],
                               (float)views[v].object[3 * i + 2]);
            p[i] = cv::Point2f((float)views[v].image[2 * i], (float)views[v].image[2 * i + 1]);
        }
        obj.push_back(std::move(o));
        img.push_back(std::move(p));
        used.push_back(v);
    }
    kt_camera cam;
    std::vector<double> rms;
    kt_status s = fit_views("kt_calibrate_points", obj, img, width, height, flags, &cam, &rms);
    if (s != KT_OK)
        return s;
    for (size_t k = 0; k < used.size(); ++k) {
        view_rms_out[used[k]] = rms[k];
        if (!std::isfinite(rms[k]))
            return kt_fail(KT_ERR_DEPENDENCY, "kt_calibrate_points: view %zu RMS is not finite",
                           used[k]);
    }
    *camera = cam;
    return KT_OK;
}

} // namespace

extern "C" kt_status kt__calibrate_points_cv(const kt_calib_points *views, const bool *use,
                                             size_t count, int width, int height, unsigned flags,
                                             kt_camera *camera, double *view_rms)
{
    try {
        return calibrate_points(views, use, count, width, height, flags, camera, view_rms);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_calibrate_points: out of memory");
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "kt_calibrate_points: OpenCV: %s", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "kt_calibrate_points: exception");
    }
}

extern "C" kt_status kt__corner_subpix_cv(const kt_image *img, double *uv, size_t count,
                                          int half_window, int max_iterations, double epsilon)
{
    try {
        cv::Mat gray(img->height, img->width, CV_8UC1, img->buf, img->stride);
        std::vector<cv::Point2f> pts(count);
        for (size_t i = 0; i < count; ++i)
            pts[i] = cv::Point2f((float)uv[2 * i], (float)uv[2 * i + 1]);
        cv::cornerSubPix(gray, pts, cv::Size(half_window, half_window), cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                          max_iterations, epsilon));
        for (size_t i = 0; i < count; ++i) {
            uv[2 * i] = pts[i].x;
            uv[2 * i + 1] = pts[i].y;
        }
        return KT_OK;
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "cornerSubPix: out of memory");
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "cornerSubPix: OpenCV: %s", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "cornerSubPix: exception");
    }
}

extern "C" kt_status kt__chessboard_detect_cv(const kt_image *img, const kt_chessboard *board,
                                              const kt__calib_settings *settings, double *uv,
                                              int *found)
{
    try {
        cv::Mat gray(img->height, img->width, CV_8UC1, img->buf, img->stride);
        std::vector<cv::Point2f> corners;
        *found = 0;
        const int flags = cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE;
        if (img->width > KT__CHESS_FULL_WIDTH) {
            // findChessboardCorners' quad search grows with the image: about a second per
            // 1280x720 frame on a video where most frames hold no whole board. The board is
            // found on a half-size copy (with the fast check that drops frames without one
            // early) and its corners are refined at full resolution by cornerSubPix below,
            // as OpenCV's calibration sample does for large images.
            // Boards too small or too blurred at half size get a full-size search, still with
            // the fast check.
            cv::Mat half;
            cv::resize(gray, half, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
            if (cv::findChessboardCorners(half, cv::Size(board->cols, board->rows), corners,
                                          flags | cv::CALIB_CB_FAST_CHECK)) {
                for (cv::Point2f &c : corners) // pixel centres on integers at both scales
                    c = cv::Point2f(2.0f * c.x + 0.5f, 2.0f * c.y + 0.5f);
            } else if (!cv::findChessboardCorners(gray, cv::Size(board->cols, board->rows), corners,
                                                  flags | cv::CALIB_CB_FAST_CHECK)) {
                return KT_OK;
            }
        } else if (!cv::findChessboardCorners(gray, cv::Size(board->cols, board->rows), corners, flags)) {
            return KT_OK;
        }
        const cv::Size win(settings->subpix_half_window, settings->subpix_half_window);
        cv::cornerSubPix(gray, corners, win, cv::Size(-1, -1),
                         cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                          settings->subpix_max_iterations,
                                          settings->subpix_epsilon));
        for (size_t i = 0; i < corners.size(); ++i) {
            uv[2 * i] = corners[i].x;
            uv[2 * i + 1] = corners[i].y;
        }
        *found = 1;
        return KT_OK;
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "chessboard detection: out of memory");
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "chessboard detection: OpenCV: %s", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "chessboard detection: exception");
    }
}

extern "C" kt_status kt__calibrate_chessboard_cv(const char *const *paths, size_t count,
                                                 const kt_chessboard *board,
                                                 const kt__calib_settings *settings,
                                                 kt_calib_result *out)
{
    try {
        return calibrate(paths, count, board, settings, out);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "kt_calibrate_chessboard_images: out of memory");
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "kt_calibrate_chessboard_images: OpenCV: %s", e.what());
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "kt_calibrate_chessboard_images: %s", e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "kt_calibrate_chessboard_images: unknown exception");
    }
}
