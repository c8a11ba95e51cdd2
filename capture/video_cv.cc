// capture/video_cv.cc: kt_video_* over OpenCV's videoio. Every entry point catches all
// exceptions; OpenCV types never leave this file.
#include "capture/video.h"

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <cstring>
#include <new>
#include <string>

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

struct kt_video_reader {
    cv::VideoCapture cap;
    std::string path;
    kt_video_info info;
    cv::Mat frame, gray;
    size_t next;        // index of the frame the next read returns
    double last_time;   // timestamp returned for the last frame read, -1 before any
    double stamp_time;  // the last container timestamp read (seconds) ...
    size_t stamp_index; // ... and its frame index; SIZE_MAX before any
};

struct kt_video_writer {
    cv::VideoWriter vw;
    std::string path, tmp_path;
    kt_video_writer_options opt;
    cv::Mat conv, gray; // conversion buffers, allocated on the first frame
    size_t frames;
};

namespace {

template <class F> kt_status guarded(const char *what, F &&body)
{
    try {
        return body();
    } catch (const std::bad_alloc &) {
        return kt_fail(KT_ERR_OUT_OF_MEMORY, "%s: out of memory", what);
    } catch (const cv::Exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: OpenCV: %s", what, e.what());
    } catch (const std::exception &e) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: %s", what, e.what());
    } catch (...) {
        return kt_fail(KT_ERR_DEPENDENCY, "%s: unknown exception", what);
    }
}

kt_status check_readable(const char *path)
{
    std::FILE *f = std::fopen(path, "rb");
    if (!f)
        return kt_fail(KT_ERR_IO, "%s: cannot open: %s", path, std::strerror(errno));
    struct stat st;
    int is_dir = fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode);
    std::fclose(f);
    if (is_dir)
        return kt_fail(KT_ERR_IO, "%s: is a folder, expected a video file", path);
    return KT_OK;
}

void fourcc_text(double code, char out[5])
{
    int c = (int)code;
    for (int i = 0; i < 4; ++i) {
        char ch = (char)((c >> (8 * i)) & 0xff);
        out[i] = (ch >= 32 && ch < 127) ? ch : '\0';
    }
    out[4] = '\0';
    if (std::strlen(out) != 4)
        out[0] = '\0';
}

// The extension including its dot, or "" when the base name has none.
std::string extension_of(const std::string &path)
{
    size_t slash = path.rfind('/');
    size_t base = slash == std::string::npos ? 0 : slash + 1;
    size_t dot = path.rfind('.');
    if (dot == std::string::npos || dot <= base)
        return std::string();
    return path.substr(dot);
}

std::string lower(std::string s)
{
    for (char &c : s)
        if (c >= 'A' && c <= 'Z')
            c = (char)(c - 'A' + 'a');
    return s;
}

// Reads a decimal number as printf's %ld / %lu writes it (no sign, no leading zero unless
// it is 0, at most `max_digits`) from `s` at `*at`; false when there is none.
bool canonical_number(const std::string &s, size_t *at, size_t max_digits, unsigned long long *value)
{
    size_t i = *at;
    unsigned long long v = 0;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9' && i - *at < max_digits)
        v = v * 10 + (unsigned long long)(s[i++] - '0');
    if (i == *at || (s[*at] == '0' && i - *at > 1) || (i < s.size() && s[i] >= '0' && s[i] <= '9'))
        return false;
    *at = i;
    *value = v;
    return true;
}

// Removes the temporaries ".<stem>.<pid>-<n>.tmp<ext>" of this target in `dir` whose writer
// no longer exists: a writer killed before commit (SIGKILL, power loss) leaves its temporary
// behind, and its process id is in the name. kill(pid, 0) failing with ESRCH means no such
// process; any other answer (alive, EPERM: alive under another user) keeps the file, and so
// does anything not of exactly that form, not a regular file, or this process's own. A dead
// writer's id reused by a new process only keeps a stale file longer. Best effort: errors
// leave files in place. Process ids are per PID namespace, so writers sharing the folder from
// another container would look dead (docs/robustness.md, "Faults").
void remove_stale_temps(const std::string &dir, const std::string &stem, const std::string &ext)
{
    DIR *d = opendir(dir.empty() ? "." : dir.c_str());
    if (!d)
        return;
    const std::string head = "." + stem + ".", tail = ".tmp" + ext;
    const pid_t self = getpid();
    while (struct dirent *e = readdir(d)) {
        const std::string n = e->d_name;
        if (n.size() <= head.size() + tail.size() || n.compare(0, head.size(), head) != 0)
            continue;
        size_t at = head.size();
        unsigned long long pid = 0, count = 0;
        if (!canonical_number(n, &at, 10, &pid) || at >= n.size() || n[at] != '-')
            continue;
        ++at;
        if (!canonical_number(n, &at, 20, &count) || n.compare(at, std::string::npos, tail) != 0)
            continue;
        if (pid == 0 || pid > (unsigned long long)INT32_MAX || (pid_t)pid == self)
            continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH)
            continue;
        const std::string full = dir + n;
        struct stat sb;
        if (lstat(full.c_str(), &sb) == 0 && S_ISREG(sb.st_mode))
            unlink(full.c_str());
    }
    closedir(d);
}

// Reserves a fresh temporary next to `path`, keeping the extension, with O_EXCL so two
// writers never share one; OpenCV then opens it again and truncates it. Dead writers'
// temporaries of the same target go first.
kt_status reserve_temp(const std::string &path, const std::string &ext, std::string *tmp)
{
    static std::atomic<unsigned long> counter(0);
    size_t slash = path.rfind('/');
    std::string dir = slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
    std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
    std::string stem = base.substr(0, base.size() - ext.size());
    remove_stale_temps(dir, stem, ext);
    for (int attempt = 0; attempt < 100; ++attempt) {
        char mid[64];
        std::snprintf(mid, sizeof mid, ".%ld-%lu.tmp", (long)getpid(), counter.fetch_add(1));
        std::string t = dir + "." + stem + mid + ext;
        int fd = open(t.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            close(fd);
            *tmp = t;
            return KT_OK;
        }
        if (errno != EEXIST)
            return kt_fail(KT_ERR_IO, "%s: cannot create a temporary in '%s': %s", path.c_str(),
                           dir.empty() ? "." : dir.c_str(), std::strerror(errno));
    }
    return kt_fail(KT_ERR_IO, "%s: no free temporary name", path.c_str());
}

kt_status sync_path(const std::string &p, int flags, const std::string &target)
{
    int fd = open(p.c_str(), flags | O_CLOEXEC);
    if (fd < 0)
        return kt_fail(KT_ERR_IO, "%s: cannot open for sync: %s", target.c_str(), std::strerror(errno));
    int rc = fsync(fd);
    int err = errno;
    close(fd);
    if (rc != 0 && err != EINVAL) // EINVAL: a folder on a file system that cannot sync one
        return kt_fail(KT_ERR_IO, "%s: fsync failed: %s", target.c_str(), std::strerror(err));
    return KT_OK;
}

} // namespace

extern "C" kt_status kt_video_open(const char *path, kt_video_reader **out)
{
    if (!path || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_video_open: path or out is NULL");
    return guarded(path, [&]() -> kt_status {
        kt_status s = check_readable(path);
        if (s != KT_OK)
            return s;
        kt_video_reader *r = new kt_video_reader();
        r->path = path;
        r->next = 0;
        r->last_time = -1.0;
        r->stamp_time = 0.0;
        r->stamp_index = SIZE_MAX;
        // FFmpeg decodes nearly every container; OpenCV's own MJPEG reader covers builds
        // without it. CAP_ANY would also try GStreamer and image sequences, which print
        // exceptions to stderr for every file they do not recognise.
        bool opened = r->cap.open(path, cv::CAP_FFMPEG) && r->cap.isOpened();
        if (!opened)
            opened = r->cap.open(path, cv::CAP_OPENCV_MJPEG) && r->cap.isOpened();
        if (!opened) {
            delete r;
            return kt_fail(KT_ERR_PARSE, "%s: not a video OpenCV can decode", path);
        }
        kt_video_info &in = r->info;
        in.width = (int)r->cap.get(cv::CAP_PROP_FRAME_WIDTH);
        in.height = (int)r->cap.get(cv::CAP_PROP_FRAME_HEIGHT);
        double fps = r->cap.get(cv::CAP_PROP_FPS);
        in.frame_rate = std::isfinite(fps) && fps > 0.0 ? fps : 0.0;
        double n = r->cap.get(cv::CAP_PROP_FRAME_COUNT);
        in.frame_count = std::isfinite(n) && n > 0.0 ? (size_t)std::llround(n) : 0;
        fourcc_text(r->cap.get(cv::CAP_PROP_FOURCC), in.fourcc);
        if (in.width <= 0 || in.height <= 0 || in.width > KT_IMAGE_MAX_SIDE || in.height > KT_IMAGE_MAX_SIDE) {
            int w = in.width, h = in.height;
            delete r;
            return kt_fail(KT_ERR_PARSE, "%s: frame size %dx%d, expected 1..%d a side", path, w, h,
                           KT_IMAGE_MAX_SIDE);
        }
        *out = r;
        return KT_OK;
    });
}

extern "C" kt_video_info kt_video_reader_info(const kt_video_reader *r)
{
    kt_video_info none;
    std::memset(&none, 0, sizeof none);
    return r ? r->info : none;
}

extern "C" size_t kt_video_reader_position(const kt_video_reader *r) { return r ? r->next : 0; }

extern "C" kt_status kt_video_read_gray(kt_video_reader *r, kt_image *img, double *time_s, int *end)
{
    if (!r || !end)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_video_read_gray: reader or end is NULL");
    kt_status s = kt_image_validate(img);
    if (s != KT_OK)
        return s;
    if (img->width != r->info.width || img->height != r->info.height)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: image is %dx%d, the video's frames are %dx%d", r->path.c_str(),
                       img->width, img->height, r->info.width, r->info.height);
    return guarded(r->path.c_str(), [&]() -> kt_status {
        size_t index = r->next;
        if (!r->cap.read(r->frame) || r->frame.empty()) {
            // The container's count is an estimate for some backends: FFmpeg derives it
            // from the duration, which for a variable-rate file with dropped frames counts
            // slots of the stated rate, not frames. So a failure at its last frame, or
            // after a frame stamped in the last slot, is the end, not an error.
            const double rate = r->info.frame_rate, count = (double)r->info.frame_count;
            bool last_slot = rate > 0.0 && r->last_time >= 0.0 && r->last_time * rate + 1.5 >= count;
            if (r->info.frame_count == 0 || index + 1 >= r->info.frame_count || last_slot) {
                *end = 1;
                return KT_OK;
            }
            return kt_fail(KT_ERR_PARSE, "%s: frame %zu of %zu could not be decoded", r->path.c_str(), index,
                           r->info.frame_count);
        }
        const cv::Mat *g = &r->frame;
        if (r->frame.channels() == 3) {
            cv::cvtColor(r->frame, r->gray, cv::COLOR_BGR2GRAY);
            g = &r->gray;
        } else if (r->frame.channels() == 4) {
            cv::cvtColor(r->frame, r->gray, cv::COLOR_BGRA2GRAY);
            g = &r->gray;
        }
        if (g->depth() != CV_8U || g->channels() != 1 || g->cols != img->width || g->rows != img->height)
            return kt_fail(KT_ERR_PARSE, "%s: frame %zu decoded as %dx%d type %d, expected %dx%d 8-bit",
                           r->path.c_str(), index, g->cols, g->rows, g->type(), img->width, img->height);
        for (int y = 0; y < g->rows; ++y)
            std::memcpy(img->buf + (size_t)y * img->stride, g->ptr<unsigned char>(y), (size_t)g->cols);
        // The container's timestamp as it is, even when it repeats or goes back: a camera
        // that sends a frame twice stamps it twice, and the tracker's clock must see that
        // to ignore it (kt_track_clock_place); replacing it with frame / rate would place
        // the repeat on the next slot and shift every later frame by one. A backend without
        // timestamps reports 0 (FFmpeg for packets without PTS): such frames are put one
        // stated interval per frame after the last stamped one (frame / rate if none was).
        double ms = r->cap.get(cv::CAP_PROP_POS_MSEC);
        const double rate = r->info.frame_rate;
        double t;
        if (std::isfinite(ms) && ms >= 0.0 && !(index > 0 && ms == 0.0)) {
            t = ms * 1e-3;
            r->stamp_time = t;
            r->stamp_index = index;
        } else if (rate <= 0.0) {
            t = 0.0;
        } else if (r->stamp_index != SIZE_MAX && index > r->stamp_index) {
            t = r->stamp_time + (double)(index - r->stamp_index) / rate;
        } else {
            t = (double)index / rate;
        }
        r->last_time = t;
        if (time_s)
            *time_s = t;
        r->next = index + 1;
        *end = 0;
        return KT_OK;
    });
}

extern "C" kt_status kt_video_seek(kt_video_reader *r, size_t frame)
{
    if (!r)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_video_seek: reader is NULL");
    if (r->info.frame_count > 0 && frame >= r->info.frame_count)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: seek to frame %zu, the video has %zu", r->path.c_str(), frame,
                       r->info.frame_count);
    return guarded(r->path.c_str(), [&]() -> kt_status {
        if (!r->cap.set(cv::CAP_PROP_POS_FRAMES, (double)frame))
            return kt_fail(KT_ERR_DEPENDENCY, "%s: the backend cannot seek to frame %zu", r->path.c_str(), frame);
        r->next = frame;
        r->last_time = -1.0;
        r->stamp_index = SIZE_MAX;
        return KT_OK;
    });
}

extern "C" void kt_video_close(kt_video_reader *r)
{
    try {
        delete r;
    } catch (...) {
    }
}

extern "C" kt_status kt_video_writer_open(const char *path, const kt_video_writer_options *o, kt_video_writer **out)
{
    if (!path || !path[0] || !o || !out)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_video_writer_open: path, options and out must be given");
    if (o->width < 1 || o->height < 1 || o->width > KT_IMAGE_MAX_SIDE || o->height > KT_IMAGE_MAX_SIDE)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: frame size %dx%d, expected 1..%d a side", path, o->width, o->height,
                       KT_IMAGE_MAX_SIDE);
    if (!std::isfinite(o->frame_rate) || !(o->frame_rate > 0.0))
        return kt_fail(KT_ERR_INVALID_ARG, "%s: frame rate %g, expected finite and > 0", path, o->frame_rate);
    if (o->quality < 0 || o->quality > 100)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: quality %d, expected 1..100 (0: 95)", path, o->quality);
    return guarded(path, [&]() -> kt_status {
        std::string p(path);
        std::string ext = extension_of(p);
        if (ext.empty())
            return kt_fail(KT_ERR_INVALID_ARG, "%s: no extension; OpenCV picks the container from it (.avi, .mp4)",
                           path);
        std::string fcc;
        if (o->fourcc)
            fcc = o->fourcc;
        else if (lower(ext) == ".avi")
            fcc = "MJPG";
        else if (lower(ext) == ".mp4")
            fcc = "mp4v";
        else
            return kt_fail(KT_ERR_INVALID_ARG, "%s: no default codec for '%s'; give a fourcc", path, ext.c_str());
        if (fcc.size() != 4)
            return kt_fail(KT_ERR_INVALID_ARG, "%s: fourcc '%s' is not 4 characters", path, fcc.c_str());
        std::string tmp;
        kt_status s = reserve_temp(p, ext, &tmp);
        if (s != KT_OK)
            return s;
        kt_video_writer *w = new kt_video_writer();
        w->path = p;
        w->tmp_path = tmp;
        w->opt = *o;
        w->opt.fourcc = nullptr;
        w->opt.quality = o->quality ? o->quality : 95;
        w->frames = 0;
        int code = cv::VideoWriter::fourcc(fcc[0], fcc[1], fcc[2], fcc[3]);
        cv::Size size(o->width, o->height);
        // Always three channels: OpenCV 4.6's MJPEG encoder corrupts single-channel frames
        // (decoded gray levels off by ~100 at quality <= 75, an assertion in put_bits at
        // >= 90; measured), so gray frames are written with B = G = R.
        bool color = true;
        // OpenCV's own MJPEG writer for MJPG in AVI: no FFmpeg needed, quality honoured,
        // deterministic output.
        bool ok = false;
        if (fcc == "MJPG" && lower(ext) == ".avi") {
            ok = w->vw.open(tmp, cv::CAP_OPENCV_MJPEG, code, o->frame_rate, size, color);
            if (ok)
                w->vw.set(cv::VIDEOWRITER_PROP_QUALITY, (double)w->opt.quality);
        }
        if (!ok)
            ok = w->vw.open(tmp, cv::CAP_ANY, code, o->frame_rate, size, color);
        if (!ok || !w->vw.isOpened()) {
            std::remove(tmp.c_str());
            delete w;
            return kt_fail(KT_ERR_UNSUPPORTED, "%s: no OpenCV backend writes fourcc '%s' into '%s'", path, fcc.c_str(),
                           ext.c_str());
        }
        *out = w;
        return KT_OK;
    });
}

extern "C" kt_status kt_video_writer_write_gray(kt_video_writer *w, const kt_image *img)
{
    if (!w)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_video_writer_write_gray: writer is NULL");
    kt_status s = kt_image_validate(img);
    if (s != KT_OK)
        return s;
    if (img->width != w->opt.width || img->height != w->opt.height)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: frame %zu is %dx%d, the video is %dx%d", w->path.c_str(), w->frames,
                       img->width, img->height, w->opt.width, w->opt.height);
    return guarded(w->path.c_str(), [&]() -> kt_status {
        cv::Mat m(img->height, img->width, CV_8UC1, img->buf, img->stride);
        cv::cvtColor(m, w->conv, cv::COLOR_GRAY2BGR);
        w->vw.write(w->conv);
        ++w->frames;
        return KT_OK;
    });
}

extern "C" kt_status kt_video_writer_write_bgr(kt_video_writer *w, const uint8_t *bgr, size_t stride)
{
    if (!w || !bgr)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_video_writer_write_bgr: writer or pixels NULL");
    if (stride < 3 * (size_t)w->opt.width)
        return kt_fail(KT_ERR_INVALID_ARG, "%s: stride %zu < 3 * width %d", w->path.c_str(), stride, w->opt.width);
    return guarded(w->path.c_str(), [&]() -> kt_status {
        cv::Mat m(w->opt.height, w->opt.width, CV_8UC3, const_cast<uint8_t *>(bgr), stride);
        if (w->opt.is_color) {
            w->vw.write(m);
        } else {
            // Gray through OpenCV's weights, stored in three equal channels (see open).
            cv::cvtColor(m, w->gray, cv::COLOR_BGR2GRAY);
            cv::cvtColor(w->gray, w->conv, cv::COLOR_GRAY2BGR);
            w->vw.write(w->conv);
        }
        ++w->frames;
        return KT_OK;
    });
}

extern "C" size_t kt_video_writer_frame_count(const kt_video_writer *w) { return w ? w->frames : 0; }

extern "C" kt_status kt_video_writer_commit(kt_video_writer *w)
{
    if (!w)
        return kt_fail(KT_ERR_INVALID_ARG, "kt_video_writer_commit: writer is NULL");
    std::string path = w->path, tmp = w->tmp_path;
    size_t frames = w->frames;
    kt_status s = guarded(path.c_str(), [&]() -> kt_status {
        w->vw.release();
        return KT_OK;
    });
    try {
        delete w;
    } catch (...) {
    }
    if (s == KT_OK && frames == 0)
        s = kt_fail(KT_ERR_INVALID_ARG, "%s: no frames written", path.c_str());
    struct stat st;
    if (s == KT_OK && (stat(tmp.c_str(), &st) != 0 || st.st_size == 0))
        s = kt_fail(KT_ERR_IO, "%s: the video backend wrote nothing", path.c_str());
    if (s == KT_OK)
        s = sync_path(tmp, O_RDONLY, path);
    if (s == KT_OK && std::rename(tmp.c_str(), path.c_str()) != 0)
        s = kt_fail(KT_ERR_IO, "%s: cannot rename the temporary into place: %s", path.c_str(), std::strerror(errno));
    if (s != KT_OK) {
        std::remove(tmp.c_str());
        return s;
    }
    size_t slash = path.rfind('/');
    std::string dir = slash == std::string::npos ? std::string(".") : path.substr(0, slash + 1);
    kt_status ds = sync_path(dir, O_RDONLY, path);
    if (ds != KT_OK)
        return kt_fail(KT_ERR_IO, "%s: the new video is in place, but the folder fsync failed: %s", path.c_str(),
                       kt_status_detail());
    return KT_OK;
}

extern "C" void kt_video_writer_abort(kt_video_writer *w)
{
    if (!w)
        return;
    std::string tmp = w->tmp_path;
    try {
        w->vw.release();
    } catch (...) {
    }
    try {
        delete w;
    } catch (...) {
    }
    std::remove(tmp.c_str());
}
