/* bench/track.c: the kinetag tracker's detection stage (capture/tracker.h, kt_tag_tracker:
 * region tracking with recall searches and periodic full-frame passes) against plain
 * full-frame AprilTag detection (capture/detect.h) on the same decoded frames.
 *
 * The clip: the built-in walk (datasets/sample_motion.h) wearing the default 36-tag
 * markerset, one 1920x1080 camera 2.4 m away (about 20 tags visible), rendered with noise
 * through the MJPG codec (datasets/render.h) and decoded once into memory. Both detectors
 * use the markerset's family, quad decimation 2 and one thread. Frames are timed
 * interleaved (full frame, then the tracker, on each frame) so load changes on a shared
 * machine hit both alike; the figures are CPU time of the (single) detecting thread.
 *
 * Recall: tag-views (frame, id) the tracker finds among those full-frame detection finds.
 * Agreement: of those, the fraction whose corners match within 0.01 px.
 *
 * Usage: bench_track [--seconds S] (default 3) [--coarse D] [--interval N] [--pad-px P]
 * [--pad-fraction F] [--no-recall] [--no-body-region]: the tracker's coarse_decimate,
 * full_frame_interval, roi_pad_px, roi_pad_fraction, no_recall and no_body_region options
 * (defaults otherwise).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "capture/detect.h"
#include "capture/tracker.h"
#include "capture/video.h"
#include "core/status.h"
#include "datasets/render.h"
#include "tests/datasets/test_render_fixture.h"

#define W 1920
#define H 1080

static int fail(const char *what)
{
    fprintf(stderr, "bench_track: %s: %s\n", what, kt_status_detail());
    return 1;
}

/* CPU seconds of this thread: both detectors run single-threaded on it, so a loaded
 * shared machine inflates these far less than wall time. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    double seconds = 3.0, coarse = 0.0, pad_px = 0.0, pad_fraction = 0.0;
    int no_recall = 0, no_body = 0, interval = 0;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--seconds") == 0 && i + 1 < argc)
            seconds = atof(argv[++i]);
        else if (strcmp(argv[i], "--coarse") == 0 && i + 1 < argc)
            coarse = atof(argv[++i]);
        else if (strcmp(argv[i], "--pad-px") == 0 && i + 1 < argc)
            pad_px = atof(argv[++i]);
        else if (strcmp(argv[i], "--pad-fraction") == 0 && i + 1 < argc)
            pad_fraction = atof(argv[++i]);
        else if (strcmp(argv[i], "--interval") == 0 && i + 1 < argc)
            interval = atoi(argv[++i]);
        else if (strcmp(argv[i], "--no-recall") == 0)
            no_recall = 1;
        else if (strcmp(argv[i], "--no-body-region") == 0)
            no_body = 1;
        else {
            fprintf(stderr, "usage: bench_track [--seconds S] [--coarse DECIMATE (negative: off)] "
                            "[--interval FULL_FRAME_INTERVAL] [--pad-px PX] [--pad-fraction F] [--no-recall] "
                            "[--no-body-region]\n");
            return 2;
        }
    }
    if (!(seconds > 0.0 && seconds <= 30.0)) {
        fprintf(stderr, "bench_track: --seconds %g, expected (0, 30]\n", seconds);
        return 2;
    }
    fixture fx;
    if (!fixture_make(&fx, seconds, 1, 2.4, W, H))
        return fail("fixture");
    char dir[] = "/tmp/kt_bench_track_XXXXXX";
    const char *keep = getenv("KT_BENCH_TRACK_DIR"); /* reuse a render (experiments) */
    if (keep)
        snprintf(dir, sizeof dir, "%s", keep);
    char probe[600];
    snprintf(probe, sizeof probe, "%s/cam0.avi", dir);
    struct stat st;
    if (!keep || stat(probe, &st) != 0) {
        if (!keep && !mkdtemp(dir))
            return fail("mkdtemp");
        if (keep)
            mkdir(dir, 0755);
        kt_render_options ro = {0};
        ro.seed = 11;
        ro.noise_sigma = 2.0;
        double t0 = fixture_now();
        if (kt_render_capture(fx.motion, fx.ms, fx.cams, 1, &ro, dir) != KT_OK)
            return fail("render");
        printf("rendered %.1f s at %dx%d in %.1f s\n", seconds, W, H, fixture_now() - t0);
    }

    char path[512];
    snprintf(path, sizeof path, "%s/cam0.avi", dir);
    kt_video_reader *rd = NULL;
    if (kt_video_open(path, &rd) != KT_OK)
        return fail("open");
    size_t cap = kt_video_reader_info(rd).frame_count + 2, n = 0;
    kt_image **frames = calloc(cap, sizeof *frames);
    if (!frames)
        return fail("frames");
    for (;;) {
        kt_image *img = NULL;
        int end = 0;
        if (n == cap || kt_image_create(W, H, &img) != KT_OK)
            return fail("frame buffer");
        if (kt_video_read_gray(rd, img, NULL, &end) != KT_OK)
            return fail("decode");
        if (end) {
            kt_image_destroy(img);
            break;
        }
        frames[n++] = img;
    }
    kt_video_close(rd);

    kt_tag_detector_options dopt = {0};
    dopt.family = fx.ms->family;
    dopt.quad_decimate = 2.0;
    dopt.nthreads = 1;
    kt_tag_detector *det = NULL;
    kt_tracker_options to = {0};
    to.detector = dopt;
    to.coarse_decimate = coarse;
    to.no_recall = no_recall;
    to.no_body_region = no_body;
    to.full_frame_interval = interval;
    to.roi_pad_px = pad_px;
    to.roi_pad_fraction = pad_fraction;
    kt_tag_tracker *trk = NULL;
    if (kt_tag_detector_create(&dopt, &det) != KT_OK || kt_tag_tracker_create(fx.ms, &fx.cams[0], &to, &trk) != KT_OK)
        return fail("detectors");

    const size_t nt = fx.ms->tag_count;
    double *full_c = calloc(nt * 8, sizeof *full_c);
    unsigned char *full_f = calloc(nt, 1);
    if (!full_c || !full_f)
        return fail("buffers");
    double s_full = 0.0, s_trk = 0.0, w_full = 0.0, w_trk = 0.0;
    size_t n_full = 0, n_both = 0, n_same = 0, n_extra = 0;
    for (size_t f = 0; f < n; ++f) {
        kt_tag_detection *d = NULL;
        size_t nd = 0;
        double wa = fixture_now(), a = cpu_now();
        if (kt_tag_detector_detect(det, frames[f], &d, &nd) != KT_OK)
            return fail("detect");
        double wb = fixture_now(), b = cpu_now();
        const kt_tag_detection *e = NULL;
        size_t ne = 0;
        if (kt_tag_tracker_detect(trk, frames[f], (int64_t)f, &e, &ne) != KT_OK)
            return fail("track");
        double wc = fixture_now(), c = cpu_now();
        s_full += b - a;
        s_trk += c - b;
        w_full += wb - wa;
        w_trk += wc - wb;
        memset(full_f, 0, nt);
        for (size_t i = 0; i < nd; ++i) {
            int t = kt_markerset_find_tag(fx.ms, d[i].id);
            if (t < 0)
                continue;
            full_f[t] = 1;
            memcpy(&full_c[8 * (size_t)t], &d[i].corners[0][0], 8 * sizeof(double));
            ++n_full;
        }
        for (size_t i = 0; i < ne; ++i) {
            int t = kt_markerset_find_tag(fx.ms, e[i].id);
            if (t < 0)
                continue;
            if (!full_f[t]) {
                ++n_extra;
                continue;
            }
            ++n_both;
            double dm = 0.0;
            for (int q = 0; q < 8; ++q)
                dm = fmax(dm, fabs((&e[i].corners[0][0])[q] - full_c[8 * (size_t)t + (size_t)q]));
            n_same += dm <= 0.01;
        }
    }
    kt_track_camera_report rep = kt_tag_tracker_report(trk);
    double recall = n_full ? 100.0 * (double)n_both / (double)n_full : 0.0;
    printf("%zu frames, %zu tags in the markerset, %.1f markerset tags per frame (full frame)\n", n, nt,
           (double)n_full / (double)n);
    printf("full-frame apriltag: %.1f fps (%.2f ms CPU/frame; wall %.2f ms)\n", (double)n / s_full,
           1e3 * s_full / (double)n, 1e3 * w_full / (double)n);
    printf("kinetag tracker:     %.1f fps (%.2f ms CPU/frame; wall %.2f ms); %zu full-frame passes, %zu region "
           "passes, region hit rate %.3f, %zu recall regions, %zu recall hits\n",
           (double)n / s_trk, 1e3 * s_trk / (double)n, 1e3 * w_trk / (double)n, rep.full_frame_passes, rep.roi_passes,
           rep.roi_hit_rate, rep.recall_regions, rep.recall_hits);
    printf("recall %.2f %% (%zu of %zu tag-views), corners within 0.01 px %.2f %%, %zu found only by the tracker\n",
           recall, n_both, n_full, n_both ? 100.0 * (double)n_same / (double)n_both : 0.0, n_extra);
    printf("track speedup vs full-frame apriltag: %.2fx at %.1f%% recall\n", s_full / s_trk, recall);

    for (size_t f = 0; f < n; ++f)
        kt_image_destroy(frames[f]);
    free(frames);
    free(full_c);
    free(full_f);
    kt_tag_tracker_destroy(trk);
    kt_tag_detector_destroy(det);
    fixture_free(&fx);
    const char *names[] = {"cam0.avi", "cam0.json", "truth.json", "actor.bvh"};
    for (size_t i = 0; i < 4 && !keep; ++i) {
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        remove(path);
    }
    if (!keep)
        rmdir(dir);
    return 0;
}
