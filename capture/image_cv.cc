// capture/image_cv.cc: kt_image_read_gray, kt_image_write_png and kt_image_thumbnail_png over OpenCV's imgcodecs. Every entry point
// catches all exceptions; OpenCV types never leave this file.
#include "capture/image.h"
#include "core/atomic_file.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace {

// cv::imread returns an empty Mat both for a missing file and for an undecodable one; opening
// the file first tells KT_ERR_IO from KT_ERR_PARSE.
kt_status check_readable(const char *path)
{
    std::FILE *f = std::fopen(path, "rb");
    if (!f)
        return kt_fail(KT_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
    errno = 0;
    int c = std::fgetc(f);
    int err = std::ferror(f) ? errno : 0;
    std::fclose(f);
    if (c == EOF && err != 0)
        return kt_fail(KT_ERR_IO, "%s: cannot read: %s", path, std::strerror(err));
    return KT_OK;
}

kt_status copy_out(const cv::Mat &m, const char *path, kt_image **out)
{
    if (m.type() != CV_8UC1 || m.dims != 2)
        return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV returned type %d, expected CV_8UC1", path,
                       m.type());
    if (m.cols > KT_IMAGE_MAX_SIDE || m.rows > KT_IMAGE_MAX_SIDE)
        return kt_fail(KT_ERR_UNSUPPORTED, "%s: image %dx%d, sides up to %d supported", path,
                       m.cols, m.rows, KT_IMAGE_MAX_SIDE);
    kt_image *img = nullptr;
    kt_status s = kt_image_create(m.cols, m.rows, &img);
    if (s != KT_OK)
        return s;
    for (int y = 0; y < m.rows; ++y)
        std::memcpy(img->buf + (size_t)y * img->stride, m.ptr<unsigned char>(y), (size_t)m.cols);
    *out = img;
    return KT_OK;
}

// CRC-32 of the PNG specification (ISO/IEC 15948, annex D), bitwise: it runs once per file
// over 13 bytes.
uint32_t png_crc(const unsigned char *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; ++i) {
        c ^= p[i];
        for (int k = 0; k < 8; ++k)
            c = (c & 1u) ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xffffffffu;
}

void put_be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24);
    p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8);
    p[3] = (unsigned char)v;
}

// OpenCV writes no physical size, so a pHYs chunk (PNG specification 11.3.5.3: pixels per
// unit, unit 1 = metre) goes right after IHDR, which is where the chunk must precede IDAT.
bool insert_phys(std::vector<unsigned char> &png, double dpi)
{
    const size_t ihdr_end = 8 + 4 + 4 + 13 + 4; // signature, IHDR length, type, data, CRC
    if (png.size() < ihdr_end || std::memcmp(&png[12], "IHDR", 4) != 0)
        return false;
    const uint32_t ppm = (uint32_t)std::lround(dpi / 0.0254);
    unsigned char chunk[4 + 4 + 9 + 4];
    put_be32(chunk, 9);
    std::memcpy(chunk + 4, "pHYs", 4);
    put_be32(chunk + 8, ppm);
    put_be32(chunk + 12, ppm);
    chunk[16] = 1;
    put_be32(chunk + 17, png_crc(chunk + 4, 4 + 9));
    png.insert(png.begin() + (std::ptrdiff_t)ihdr_end, chunk, chunk + sizeof chunk);
    return true;
}

} // namespace

extern "C" kt_status kt_image_read_gray(const char *path, kt_image **out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_image_read_gray: path or out is NULL");
    try {
        kt_status s = check_readable(path);
        if (s != KT_OK)
            return s;
        cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
        if (m.empty())
            return kt_fail(KT_ERR_PARSE, "%s: not an image format OpenCV can decode", path);
        return copy_out(m, path, out);
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory while decoding", path);
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV: %s", path, e.what());
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: %s", path, e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: unknown exception while decoding", path);
    }
}

extern "C" kt_status kt_image_write_png(const kt_image *img, const char *path, double dpi)
{
    if (!path)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_image_write_png: path is NULL");
    kt_status s = kt_image_validate(img);
    if (s != KT_OK)
        return s;
    if (!std::isfinite(dpi) || dpi < 0.0 || dpi > 1e6)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: dpi %g, expected 0 (none) or in (0, 1e6]", path,
                       dpi);
    try {
        const cv::Mat m(img->height, img->width, CV_8UC1, img->buf, img->stride);
        std::vector<unsigned char> png;
        if (!cv::imencode(".png", m, png))
            return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV could not encode the PNG", path);
        if (dpi > 0.0 && !insert_phys(png, dpi))
            return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV's PNG does not start with IHDR", path);
        return kt_file_write_atomic(path, png.data(), png.size());
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory while encoding", path);
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV: %s", path, e.what());
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: %s", path, e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: unknown exception while encoding", path);
    }
}

extern "C" kt_status kt_image_thumbnail_png(const char *path, int max_side, uint8_t **png, size_t *size, int *width,
                                            int *height)
{
    if (!path || !png || !size)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_image_thumbnail_png: path, png or size is NULL");
    try {
        kt_status s = check_readable(path);
        if (s != KT_OK)
            return s;
        cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
        if (m.empty())
            return kt_fail(KT_ERR_PARSE, "%s: not an image format OpenCV can decode", path);
        const int side = m.cols > m.rows ? m.cols : m.rows;
        if (max_side > 0 && side > max_side) {
            // INTER_AREA averages the source pixels under each output pixel, the resampling
            // OpenCV's documentation recommends for shrinking (no aliasing of thin lines).
            const double f = (double)max_side / (double)side;
            cv::Size to((int)(m.cols * f + 0.5), (int)(m.rows * f + 0.5));
            if (to.width < 1)
                to.width = 1;
            if (to.height < 1)
                to.height = 1;
            cv::Mat small;
            cv::resize(m, small, to, 0, 0, cv::INTER_AREA);
            m = small;
        }
        std::vector<unsigned char> bytes;
        if (!cv::imencode(".png", m, bytes) || bytes.empty())
            return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV could not encode the thumbnail as PNG", path);
        uint8_t *buf = (uint8_t *)std::malloc(bytes.size());
        if (!buf)
            return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory for a %zu-byte thumbnail", path,
                           bytes.size());
        std::memcpy(buf, bytes.data(), bytes.size());
        *png = buf;
        *size = bytes.size();
        if (width)
            *width = m.cols;
        if (height)
            *height = m.rows;
        return KT_OK;
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory while making a thumbnail", path);
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV: %s", path, e.what());
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: %s", path, e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: unknown exception while making a thumbnail", path);
    }
}
