/* capture/image.h: an 8-bit grayscale image, and reading one from a file; PNG thumbnails.
 *
 * Pixel (x, y) is buf[y * stride + x]; rows are top to bottom, x along columns. The image
 * owns its buffer. kt_image_read_gray is the OpenCV shim (capture/image_cv.cc); everything
 * else here is plain C.
 */
#ifndef KT_CAPTURE_IMAGE_H
#define KT_CAPTURE_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_image {
    int width, height; /* > 0 */
    size_t stride;     /* bytes from one row to the next, >= width */
    uint8_t *buf;      /* owned, stride * height bytes */
} kt_image;

/* Largest width or height accepted, so width * height * stride arithmetic and AprilTag's
 * int32 sizes cannot overflow. */
#define KT_IMAGE_MAX_SIDE 65535

/* A zero-filled (black) image with stride == width. KT_ERR_INVALID_ARG for a side <= 0 or
 * > KT_IMAGE_MAX_SIDE, KT_ERR_OUT_OF_MEMORY. The caller owns *out (kt_image_destroy). */
kt_status kt_image_create(int width, int height, kt_image **out);

/* Frees the image and its buffer; NULL is fine. */
void kt_image_destroy(kt_image *img);

/* KT_OK, or KT_ERR_INVALID_ARG naming what is wrong: NULL, NULL buffer, a side out of
 * (0, KT_IMAGE_MAX_SIDE], stride < width. */
kt_status kt_image_validate(const kt_image *img);

/* Reads any image format OpenCV's imgcodecs decodes (PNG, JPEG, PGM, ...) as 8-bit
 * grayscale, converted by OpenCV's cv::imread(path, IMREAD_GRAYSCALE) (colour images go
 * through its BGR -> gray weights; a YCbCr JPEG yields its decoded luma channel, the same
 * plane AprilTag's own reader takes, up to +-1 IDCT rounding differences). Errors: KT_ERR_INVALID_ARG (NULL), KT_ERR_IO (file
 * missing or unreadable, detail names the path), KT_ERR_PARSE (a readable file OpenCV cannot
 * decode), KT_ERR_OUT_OF_MEMORY, KT_ERR_DEPENDENCY (any other OpenCV exception). The caller
 * owns *out; untouched on failure. */
kt_status kt_image_read_gray(const char *path, kt_image **out);

/* Writes `img` (borrowed) as an 8-bit grayscale PNG (OpenCV's imencode, default
 * compression) through core/atomic_file.h, so a failed write leaves an existing file as it
 * was. dpi > 0 is recorded in the file's pHYs chunk (pixels per metre, so printing tools
 * size the page); 0 writes none. Errors: KT_ERR_INVALID_ARG (NULL path, an invalid image,
 * dpi negative or not finite), KT_ERR_IO (the file, detail names it), KT_ERR_OUT_OF_MEMORY,
 * KT_ERR_DEPENDENCY (OpenCV failed to encode). */
kt_status kt_image_write_png(const kt_image *img, const char *path, double dpi);

/* Reads any image OpenCV decodes in colour, shrinks it (cv::INTER_AREA, aspect kept) so
 * neither side exceeds max_side (never enlarges; max_side <= 0 keeps the size), and encodes
 * it as PNG in memory (for thumbnails embedded in the HTML report). *png (malloc'd, the
 * caller frees it) gets *size bytes; width and height (either may be NULL) get the
 * thumbnail's size. Errors as kt_image_read_gray; outputs untouched on failure. */
kt_status kt_image_thumbnail_png(const char *path, int max_side, uint8_t **png, size_t *size, int *width,
                                 int *height);

#ifdef __cplusplus
}
#endif

#endif
