// capture/camera_cv.cc: camera calibration files in OpenCV's FileStorage YAML / XML and
// ROS camera_info YAML, read through cv::FileStorage (camera.h, kt_camera_read_opencv).
// Every entry point catches all exceptions; OpenCV types never leave this file.
#include "capture/camera.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace {

struct parse_error {
    std::string what;
};

// The first of `names` present under the root, or an empty node (name set to "").
cv::FileNode find(const cv::FileNode &root, const char *const *names, size_t n, std::string &name)
{
    for (size_t i = 0; i < n; ++i) {
        cv::FileNode f = root[names[i]];
        if (!f.empty() && !f.isNone()) {
            name = names[i];
            return f;
        }
    }
    name.clear();
    return cv::FileNode();
}

std::string alternatives(const char *const *names, size_t n)
{
    std::string s;
    for (size_t i = 0; i < n; ++i)
        s += (i ? (i + 1 == n ? " or " : ", ") : "") + std::string(names[i]);
    return s;
}

void push_number(const cv::FileNode &f, const std::string &key, std::vector<double> &out)
{
    if (!f.isInt() && !f.isReal())
        throw parse_error{"\"" + key + "\": expected numbers"};
    out.push_back((double)f);
}

// A matrix as OpenCV writes it (!!opencv-matrix / <opencv-matrix>: rows, cols, dt, data),
// as ROS camera_info writes it (rows, cols, data), or a plain (nested) sequence; values
// row by row.
std::vector<double> read_values(const cv::FileNode &node, const std::string &key)
{
    std::vector<double> v;
    if (node.isMap()) {
        if (!node["dt"].empty()) {
            cv::Mat m, d;
            node >> m;
            m.convertTo(d, CV_64F);
            for (int r = 0; r < d.rows; ++r)
                for (int c = 0; c < d.cols * d.channels(); ++c)
                    v.push_back(d.ptr<double>(r)[c]);
            return v;
        }
        cv::FileNode data = node["data"];
        if (data.empty() || !data.isSeq())
            throw parse_error{"\"" + key + "\": expected a matrix with a \"data\" list"};
        for (cv::FileNodeIterator it = data.begin(); it != data.end(); ++it)
            push_number(*it, key + ".data", v);
        if (!node["rows"].empty() && !node["cols"].empty() &&
            (size_t)(int)node["rows"] * (size_t)(int)node["cols"] != v.size())
            throw parse_error{"\"" + key + "\": rows x cols is not the number of data values"};
        return v;
    }
    if (node.isSeq()) {
        for (cv::FileNodeIterator it = node.begin(); it != node.end(); ++it) {
            if ((*it).isSeq()) {
                for (cv::FileNodeIterator jt = (*it).begin(); jt != (*it).end(); ++jt)
                    push_number(*jt, key, v);
            } else {
                push_number(*it, key, v);
            }
        }
        return v;
    }
    if (node.isInt() || node.isReal()) {
        v.push_back((double)node);
        return v;
    }
    throw parse_error{"\"" + key + "\": expected a matrix or a list of numbers"};
}

int read_int(const cv::FileNode &root, const char *key, const char *const *alt, size_t nalt)
{
    std::string name;
    cv::FileNode f = find(root, alt, nalt, name);
    if (f.empty())
        throw parse_error{std::string("missing key \"") + key + "\" (the image size; also tried " +
                          alternatives(alt + 1, nalt - 1) + ")"};
    if (!f.isInt() && !f.isReal())
        throw parse_error{"\"" + name + "\": expected a whole number of pixels"};
    const double d = (double)f;
    if (!(d >= 1.0 && d <= 1e6 && d == std::floor(d)))
        throw parse_error{"\"" + name + "\": expected a whole number of pixels in [1, 1000000]"};
    return (int)d;
}

void read_camera(const cv::FileStorage &fs, kt_camera *out)
{
    const cv::FileNode root = fs.root();
    static const char *const k_names[] = {"camera_matrix", "cameraMatrix", "K", "intrinsics", "M"};
    static const char *const d_names[] = {"distortion_coefficients", "distCoeffs", "D",
                                          "dist_coeffs", "distortion"};
    static const char *const w_names[] = {"image_width", "imageWidth", "width"};
    static const char *const h_names[] = {"image_height", "imageHeight", "height"};
    std::string kname, dname;

    int width = 0, height = 0;
    std::string sname;
    static const char *const s_names[] = {"image_size", "imageSize"};
    cv::FileNode size = find(root, s_names, 2, sname);
    if (root["image_width"].empty() && !size.empty()) {
        // cv::Size as FileStorage writes it: [width, height]
        const std::vector<double> s = read_values(size, sname);
        if (s.size() != 2 || !(s[0] >= 1 && s[1] >= 1 && s[0] <= 1e6 && s[1] <= 1e6) ||
            s[0] != std::floor(s[0]) || s[1] != std::floor(s[1]))
            throw parse_error{"\"" + sname + "\": expected [width, height] in whole pixels"};
        width = (int)s[0];
        height = (int)s[1];
    } else {
        width = read_int(root, "image_width", w_names, 3);
        height = read_int(root, "image_height", h_names, 3);
    }

    cv::FileNode kn = find(root, k_names, sizeof k_names / sizeof *k_names, kname);
    if (kn.empty())
        throw parse_error{"missing key \"camera_matrix\" (also tried " +
                          alternatives(k_names + 1, sizeof k_names / sizeof *k_names - 1) + ")"};
    const std::vector<double> K = read_values(kn, kname);
    if (K.size() != 9)
        throw parse_error{"\"" + kname + "\": expected a 3x3 camera matrix, got " +
                          std::to_string(K.size()) + " values"};
    if (!(K[0] > 0.0) || !(K[4] > 0.0) || !std::isfinite(K[0]) || !std::isfinite(K[4]) ||
        K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0)
        throw parse_error{"\"" + kname + "\": expected [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0"};
    if (K[1] != 0.0)
        throw parse_error{"\"" + kname + "\": skew (row 0, column 1) must be 0, kinetag's model has none"};
    kt_camera cam = kt_camera_make(width, height, K[0], K[4], K[2], K[5]);

    cv::FileNode model = root["distortion_model"];
    if (!model.empty() && model.isString()) {
        const std::string m = (std::string)model;
        if (m != "plumb_bob" && m != "rational_polynomial")
            throw parse_error{"\"distortion_model\": \"" + m +
                              "\" is not supported (plumb_bob or rational_polynomial, OpenCV's "
                              "pinhole model)"};
    }
    cv::FileNode dn = find(root, d_names, sizeof d_names / sizeof *d_names, dname);
    if (dn.empty())
        throw parse_error{"missing key \"distortion_coefficients\" (also tried " +
                          alternatives(d_names + 1, sizeof d_names / sizeof *d_names - 1) + ")"};
    std::vector<double> D = read_values(dn, dname);
    // ROS writes 5 coefficients, or 8 for rational_polynomial; trailing zeros of a 12- or
    // 14-vector (unused thin-prism and tilt terms) carry nothing.
    while (D.size() > 8 && D.back() == 0.0)
        D.pop_back();
    if (D.size() != 0 && D.size() != 4 && D.size() != 5 && D.size() != 8)
        throw parse_error{"\"" + dname + "\": expected 0, 4, 5 or 8 coefficients k1 k2 p1 p2 [k3 [k4 k5 k6]], got " +
                          std::to_string(D.size()) +
                          (D.size() > 8 ? " (thin-prism and tilt terms are not supported)" : "")};
    for (size_t i = 0; i < D.size(); ++i)
        cam.distortion[i] = D[i];
    cam.distortion_count = D.size();

    cv::FileNode rms = root["avg_reprojection_error"];
    if (!rms.empty() && (rms.isReal() || rms.isInt()))
        cam.rms = (double)rms;
    if (kt_camera_validate(&cam) != KT_OK)
        throw parse_error{kt_status_detail()};
    *out = cam;
}

bool ends_with(const std::string &s, const char *ext)
{
    const size_t n = std::strlen(ext);
    if (s.size() < n)
        return false;
    for (size_t i = 0; i < n; ++i)
        if (std::tolower((unsigned char)s[s.size() - n + i]) != ext[i])
            return false;
    return true;
}

kt_status read_opencv(const char *path, kt_camera *out)
{
    std::FILE *f = std::fopen(path, "rb");
    if (!f)
        return kt_fail(KT_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
    std::string text;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0)
        text.append(buf, n);
    const bool bad = std::ferror(f) != 0;
    std::fclose(f);
    if (bad)
        return kt_fail(KT_ERR_IO, "%s: read error", path);
    const bool xml = ends_with(path, ".xml");
    // OpenCV's YAML reader wants its "%YAML:1.0" directive; ROS camera_info files and
    // hand-written ones start without it, which YAML itself allows.
    size_t lead = 0;
    while (lead < text.size() && std::isspace((unsigned char)text[lead]))
        ++lead;
    if (!xml && text.compare(lead, 5, "%YAML") != 0)
        text = "%YAML:1.0\n" + text.substr(lead);
    if (text.find_first_not_of(" \t\r\n") == std::string::npos || (!xml && text.size() <= 11))
        return kt_fail(KT_ERR_PARSE, "%s: empty file, expected an OpenCV calibration", path);
    cv::FileStorage fs;
    try {
        fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY |
                          (xml ? cv::FileStorage::FORMAT_XML : cv::FileStorage::FORMAT_YAML));
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_PARSE, "%s: not a valid OpenCV %s file: %s", path, xml ? "XML" : "YAML",
                       e.err.c_str());
    }
    if (!fs.isOpened() || !fs.root().isMap())
        return kt_fail(KT_ERR_PARSE, "%s: not a valid OpenCV %s file (expected a map of keys)", path,
                       xml ? "XML" : "YAML");
    try {
        read_camera(fs, out);
    } catch (const parse_error &e) {
        return kt_fail(KT_ERR_PARSE, "%s: %s", path, e.what.c_str());
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_PARSE, "%s: %s", path, e.err.c_str());
    }
    return KT_OK;
}

} // namespace

extern "C" kt_status kt_camera_read_opencv(const char *path, kt_camera *out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_camera_read_opencv: path and out must be given");
    try {
        return read_opencv(path, out);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", path);
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_PARSE, "%s: OpenCV: %s", path, e.err.c_str());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: exception while reading", path);
    }
}
