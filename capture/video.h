/* capture/video.h: reading and writing video files (OpenCV videoio behind
 * capture/video_cv.cc).
 *
 * Reading (FFmpeg, else OpenCV's own MJPEG reader) decodes frame after frame into a caller-owned gray kt_image (capture/image.h):
 * colour frames go through OpenCV's BGR -> gray weights. Timestamps are the
 * container's (CAP_PROP_POS_MSEC, relative to the stream's start), also when they repeat
 * or go back (a frame sent twice); a frame without one (the backend reports 0 after the
 * first) gets the last stamped time plus one stated interval per frame, frame / rate when
 * none was stamped.
 *
 * Writing is atomic in the sense of core/atomic_file.h: OpenCV writes into a temporary
 * ".<stem>.<pid>-<n>.tmp<ext>" in the target's folder (the extension is kept because
 * OpenCV chooses the container from it), commit fsyncs it and renames it over the
 * target, abort or any failure removes it. A failed render never leaves a truncated
 * video and never replaces a good one. A writer killed before commit leaves its temporary;
 * the next open of the same target removes every ".<stem>.<pid>-<n>.tmp<ext>" beside it
 * whose process no longer exists (kill(pid, 0) fails with ESRCH), never one of a live
 * process or of another target.
 *
 * Codecs: "MJPG" in .avi goes through OpenCV's own Motion-JPEG writer
 * (cv::CAP_OPENCV_MJPEG), which needs no FFmpeg, honours the quality setting and gives
 * byte-identical files for identical frames. Other fourccs ("mp4v" in .mp4, "XVID") go
 * through whatever backend OpenCV has (FFmpeg, GStreamer); quality is then the
 * backend's default.
 *
 * Per-frame calls (read, write) do not allocate after the first frame. A reader or
 * writer is used by one thread at a time.
 */
#ifndef KT_CAPTURE_VIDEO_H
#define KT_CAPTURE_VIDEO_H

#include <stddef.h>
#include <stdint.h>

#include "capture/image.h"
#include "core/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct kt_video_info {
    int width, height;  /* pixels */
    double frame_rate;  /* frames per second as the container states it; 0 if unknown */
    size_t frame_count; /* the container's frame count; 0 if unknown */
    char fourcc[5];     /* codec tag, NUL-terminated ("MJPG"); "" if unknown */
} kt_video_info;

typedef struct kt_video_reader kt_video_reader;

/* Opens `path` (copied). Errors: KT_ERR_INVALID_ARG (NULL), KT_ERR_IO (missing or
 * unreadable file, named), KT_ERR_PARSE (a file no backend decodes, or one without a
 * frame size), KT_ERR_OUT_OF_MEMORY, KT_ERR_DEPENDENCY. The caller owns *out
 * (kt_video_close); untouched on failure. */
kt_status kt_video_open(const char *path, kt_video_reader **out);

/* The container's description. */
kt_video_info kt_video_reader_info(const kt_video_reader *r);

/* Decodes the next frame into `img` (borrowed; must be width x height of the video:
 * KT_ERR_INVALID_ARG otherwise) as gray. *time_s (optional) gets its timestamp in
 * seconds. At the end of the video *end is set to 1, img and *time_s untouched, KT_OK.
 * A frame that fails to decode before the container's last frame is KT_ERR_PARSE
 * naming the file and the frame index (0-based), not a silent end; the last frame is the
 * count's, or one stamped in the last slot of count frames at the stated rate (FFmpeg's
 * count comes from the duration, so a variable-rate file with drops holds fewer). */
kt_status kt_video_read_gray(kt_video_reader *r, kt_image *img, double *time_s, int *end);

/* Positions the reader so the next read returns frame `frame` (0-based).
 * KT_ERR_INVALID_ARG when frame >= frame_count (a known count), KT_ERR_DEPENDENCY when
 * the backend cannot seek. */
kt_status kt_video_seek(kt_video_reader *r, size_t frame);

/* Index of the frame the next read returns. */
size_t kt_video_reader_position(const kt_video_reader *r);

/* Closes and frees; NULL is fine. */
void kt_video_close(kt_video_reader *r);

/* Zero-initialised fields mean defaults where a default is named. */
typedef struct kt_video_writer_options {
    int width, height;  /* required, 1..KT_IMAGE_MAX_SIDE */
    double frame_rate;  /* required, finite, > 0 */
    const char *fourcc; /* borrowed; 4 characters; NULL: "MJPG" for .avi, "mp4v" for .mp4 */
    int is_color;       /* nonzero: colour frames kept; zero: frames reduced to gray. Both are
                         * stored with three channels (OpenCV 4.6's MJPEG encoder corrupts
                         * single-channel frames), gray ones with B = G = R. */
    int quality;        /* MJPG quality 1..100; 0 = 95 */
} kt_video_writer_options;

typedef struct kt_video_writer kt_video_writer;

/* Opens a writer for `path` (copied; the extension picks the container: .avi, .mp4,
 * .mkv, .mov). Errors: KT_ERR_INVALID_ARG (bad options, no extension, no default fourcc
 * for the extension), KT_ERR_IO (the folder is not writable: the temporary cannot be
 * created), KT_ERR_UNSUPPORTED (no OpenCV backend writes this fourcc and container),
 * KT_ERR_OUT_OF_MEMORY, KT_ERR_DEPENDENCY. The caller owns *out and must commit or
 * abort it; untouched on failure. */
kt_status kt_video_writer_open(const char *path, const kt_video_writer_options *o, kt_video_writer **out);

/* Appends one gray frame of the writer's size (KT_ERR_INVALID_ARG otherwise); a colour
 * writer repeats it in the three channels. */
kt_status kt_video_writer_write_gray(kt_video_writer *w, const kt_image *img);

/* Appends one frame of width x height pixels of 3 bytes B, G, R; rows `stride` bytes
 * apart (>= 3 * width). A gray writer converts it with OpenCV's weights. */
kt_status kt_video_writer_write_bgr(kt_video_writer *w, const uint8_t *bgr, size_t stride);

/* Number of frames written so far. */
size_t kt_video_writer_frame_count(const kt_video_writer *w);

/* Finishes the file, syncs it and renames it over the target. On failure the temporary
 * is removed and an existing target is left as it was (KT_ERR_IO naming the path; a
 * writer with no frames is KT_ERR_INVALID_ARG). Frees `w` either way (NULL:
 * KT_ERR_INVALID_ARG). */
kt_status kt_video_writer_commit(kt_video_writer *w);

/* Closes and removes the temporary; the target is untouched. Frees `w`; NULL is fine. */
void kt_video_writer_abort(kt_video_writer *w);

#ifdef __cplusplus
}
#endif

#endif
