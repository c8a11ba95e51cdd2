/* bench/load.c: load figures (docs/robustness.md, "Load").
 *
 * 1. A long 1280x720 video, cheap to make and to encode: four tag36h11 tags on a flat
 *    grey background drifting slowly (MJPG .avi), tracked by the real tracker
 *    (capture/tracker.h). Every --every seconds of video it prints the throughput so far
 *    and the peak resident memory (getrusage ru_maxrss), which must not grow with the
 *    video's length beyond the tracks themselves (4 tags x frames x one sample).
 * 2. --jobs N parallel `kinetag convert` processes (each a 2751-frame BVH to TRC) on
 *    however many cores there are; all must exit 0.
 * 3. --batch B: `kinetag batch -j B` over B takes of real work (bench/load_batch.h: render
 *    --take-seconds of the built-in walk or wave, track, solve the actor, retarget), then the
 *    same B takes with -j 1 (the peer); every take must be "ok" in the table and its outputs
 *    must read back valid. Prints wall time, takes per minute, each take's time and the peak
 *    memory of the batch process tree, and the -j 1 / -j B wall ratio.
 * --seconds 0 leaves out part 1. The smoke ctest runs 20 s of video, 8 jobs and a batch of 8
 * takes of 0.2 s; the documented full run is
 *   build/bench/bench_load --seconds 3600 --every 300 --kinetag build/kinetag --jobs 8 \
 *       --batch 8 --take-seconds 1 --data ../shared/data --dir /tmp/kt-load
 * Last line: "load: N frames tracked at F fps, peak memory M MiB, J of J jobs completed" and,
 * with --batch B, ", B of B batch takes completed at -j B in W s, X.XXx faster than -j 1,
 * batch memory P MiB (tree PSS), largest process Q MiB". */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "bench/load_batch.h"
#include "capture/detect.h"
#include "capture/image.h"
#include "capture/markerset.h"
#include "capture/tracker.h"
#include "capture/video.h"

#define W 1280
#define H 720
#define TAGS 4
#define TAG_PX 96 /* the tag's whole pattern (10 cells), px */

static double kt__now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double kt__peak_mib(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return (double)ru.ru_maxrss / 1024.0; /* Linux: kilobytes */
}

typedef struct kt__progress {
    double start, every, rate;
    size_t next;
} kt__progress;

static void kt__on_frame(void *user, size_t camera, int64_t frame, const kt_tag_detection *d, size_t count)
{
    (void)camera;
    (void)d;
    (void)count;
    kt__progress *p = user;
    if ((size_t)frame + 1 < p->next)
        return;
    const double t = kt__now() - p->start;
    printf("  tracked %7.0f s of video (%8lld frames): %6.1f fps, peak memory %7.1f MiB\n",
           (double)(frame + 1) / p->rate, (long long)frame + 1, (double)(frame + 1) / t, kt__peak_mib());
    fflush(stdout);
    p->next += (size_t)(p->every * p->rate);
}

/* Four tags drifting on circles of 150 px over a minute, so the tracker's regions follow. */
static void kt__draw(kt_image *img, const kt_tag_pattern *pat, size_t frame, double rate)
{
    memset(img->buf, 128, img->stride * (size_t)img->height);
    const double t = (double)frame / rate;
    for (int k = 0; k < TAGS; ++k) {
        const double a = 2.0 * 3.14159265358979 * (t / 60.0 + 0.25 * k);
        const int x0 = 200 + 280 * k + (int)lround(60.0 * cos(a)), y0 = 300 + (int)lround(150.0 * sin(a));
        const int n = pat[k].total_width, cell = TAG_PX / n;
        for (int r = 0; r < n * cell; ++r)
            for (int c = 0; c < n * cell; ++c)
                img->buf[(size_t)(y0 + r) * img->stride + (size_t)(x0 + c)] = pat[k].cells[(r / cell) * n + c / cell];
    }
}

static int kt__make_video(const char *path, double seconds, double rate)
{
    kt_tag_pattern pat[TAGS];
    for (int k = 0; k < TAGS; ++k)
        if (kt_tag_pattern_get("tag36h11", k, &pat[k]) != KT_OK)
            return 0;
    kt_video_writer_options o;
    memset(&o, 0, sizeof o);
    o.width = W;
    o.height = H;
    o.frame_rate = rate;
    o.quality = 80;
    kt_video_writer *w = NULL;
    kt_image *img = NULL;
    if (kt_video_writer_open(path, &o, &w) != KT_OK || kt_image_create(W, H, &img) != KT_OK) {
        fprintf(stderr, "load: %s\n", kt_status_detail());
        kt_video_writer_abort(w);
        return 0;
    }
    const size_t frames = (size_t)(seconds * rate);
    int ok = 1;
    for (size_t f = 0; f < frames && ok; ++f) {
        kt__draw(img, pat, f, rate);
        ok = kt_video_writer_write_gray(w, img) == KT_OK;
    }
    kt_image_destroy(img);
    if (!ok || kt_video_writer_commit(w) != KT_OK) {
        if (!ok)
            kt_video_writer_abort(w);
        fprintf(stderr, "load: %s\n", kt_status_detail());
        return 0;
    }
    return 1;
}

static size_t kt__parallel_jobs(const char *kinetag, const char *data, const char *dir, int jobs)
{
    pid_t pids[64];
    char in[1024], out[1024];
    snprintf(in, sizeof in, "%s/bvh/01_01.bvh", data);
    const double t0 = kt__now();
    for (int j = 0; j < jobs; ++j) {
        snprintf(out, sizeof out, "%s/job%d.trc", dir, j);
        pids[j] = fork();
        if (pids[j] == 0) {
            execl(kinetag, kinetag, "convert", "-q", in, out, (char *)NULL);
            _exit(127);
        }
    }
    size_t completed = 0;
    for (int j = 0; j < jobs; ++j) {
        int st = 0;
        if (pids[j] > 0 && waitpid(pids[j], &st, 0) == pids[j] && WIFEXITED(st) && WEXITSTATUS(st) == 0)
            ++completed;
    }
    printf("%d parallel kinetag convert jobs on %ld cores: %zu exited 0 in %.1f s\n", jobs, sysconf(_SC_NPROCESSORS_ONLN),
           completed, kt__now() - t0);
    return completed;
}

/* Part 1: makes the video, tracks it and prints the figures; 0 on failure (printed). */
static int kt__track_part(const char *dir, double seconds, double every, double rate, size_t *out_frames,
                          double *out_took)
{
    char video[1024];
    snprintf(video, sizeof video, "%s/load.avi", dir);
    double t0 = kt__now();
    if (!kt__make_video(video, seconds, rate))
        return 0;
    struct stat sb;
    stat(video, &sb);
    printf("wrote %s: %.0f s of %dx%d at %.0f fps, %.1f MiB, in %.1f s; peak memory %.1f MiB\n", video, seconds, W, H,
           rate, (double)sb.st_size / 1048576.0, kt__now() - t0, kt__peak_mib());

    /* The camera looks along +Z from 1 m in front of the tags' plane; the markerset puts
     * each tag on the hips (the pose does not matter: only the tags' tracks are used). */
    static const char *const ms_json =
        "{\"family\": \"tag36h11\", \"tag_size\": 0.08, \"tags\": ["
        "{\"id\": 0, \"bone\": \"hips\", \"position\": [0, 0, 0], \"rotation\": [0, 0, 0, 1]},"
        "{\"id\": 1, \"bone\": \"hips\", \"position\": [0, 0, 0], \"rotation\": [0, 0, 0, 1]},"
        "{\"id\": 2, \"bone\": \"hips\", \"position\": [0, 0, 0], \"rotation\": [0, 0, 0, 1]},"
        "{\"id\": 3, \"bone\": \"hips\", \"position\": [0, 0, 0], \"rotation\": [0, 0, 0, 1]}]}";
    kt_markerset *ms = NULL;
    if (kt_markerset_read_string(ms_json, "load markerset", &ms) != KT_OK) {
        fprintf(stderr, "load: %s\n", kt_status_detail());
        return 0;
    }
    kt_track_camera cam;
    memset(&cam, 0, sizeof cam);
    cam.video_path = video;
    cam.camera = kt_camera_make(W, H, 900.0, 900.0, 0.5 * (W - 1), 0.5 * (H - 1));
    kt_track_input in = {&cam, 1, ms};
    kt__progress p = {kt__now(), every, rate, (size_t)(every * rate)};
    kt_tracker_options o;
    memset(&o, 0, sizeof o);
    o.on_detections = kt__on_frame;
    o.on_detections_user = &p;
    kt_marker_tracks *tracks = NULL;
    kt_track_report rep;
    memset(&rep, 0, sizeof rep);
    kt_status st = kt_track_videos(&in, &o, NULL, &tracks, &rep);
    const double took = kt__now() - p.start;
    if (st != KT_OK) {
        fprintf(stderr, "load: tracking: %s\n", kt_status_detail());
        kt_track_report_free(&rep);
        kt_markerset_destroy(ms);
        return 0;
    }
    size_t tracked = 0;
    for (size_t i = 0; i < rep.tag_count; ++i)
        tracked += rep.tags[i].frames_tracked;
    const size_t frames = tracks->frame_count;
    *out_frames = frames;
    *out_took = took;
    printf("tracked %zu frames x %zu tags in %.1f s: %.1f fps; %.1f %% of tag-frames tracked; tracks %.1f MiB\n",
           frames, tracks->marker_count, took, (double)frames / took,
           100.0 * (double)tracked / (double)(frames * tracks->marker_count),
           (double)(frames * tracks->marker_count * sizeof(kt_marker_sample)) / 1048576.0);
    kt_marker_tracks_destroy(tracks);
    kt_track_report_free(&rep);
    kt_markerset_destroy(ms);
    remove(video);
    return 1;
}

int main(int argc, char **argv)
{
    double seconds = 20.0, every = 5.0, rate = 30.0;
    double take_seconds = 1.0;
    int jobs = 8, batch = 0;
    const char *dir = "/tmp/kt-load", *kinetag = NULL, *data = NULL;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (!strcmp(argv[i], "--seconds"))
            seconds = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--every"))
            every = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--jobs"))
            jobs = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--batch"))
            batch = atoi(argv[i + 1]);
        else if (!strcmp(argv[i], "--take-seconds"))
            take_seconds = atof(argv[i + 1]);
        else if (!strcmp(argv[i], "--dir"))
            dir = argv[i + 1];
        else if (!strcmp(argv[i], "--kinetag"))
            kinetag = argv[i + 1];
        else if (!strcmp(argv[i], "--data"))
            data = argv[i + 1];
    }
    if (!(seconds >= 0.0) || !(every > 0.0) || jobs < 0 || jobs > 64 || (jobs && (!kinetag || !data)) || batch < 0 ||
        batch > 64 || (batch && !kinetag) || !(take_seconds > 0.0 && take_seconds <= 60.0)) {
        fprintf(stderr, "usage: bench_load [--seconds S] [--every S] [--dir DIR] [--jobs N --kinetag BIN --data DIR]\n"
                        "                  [--batch N --take-seconds S --kinetag BIN]\n");
        return 2;
    }
    mkdir(dir, 0777);
    size_t frames = 0;
    double took = 1.0;
    if (seconds > 0.0 && !kt__track_part(dir, seconds, every, rate, &frames, &took))
        return 1;

    const size_t done = jobs ? kt__parallel_jobs(kinetag, data, dir, jobs) : 0;
    int ok = done == (size_t)jobs;
    char batch_text[256] = "";
    if (batch) {
        kt_load_batch_run par, peer;
        if (!kt_load_batch(kinetag, dir, (size_t)batch, take_seconds, batch, &par) ||
            !kt_load_batch(kinetag, dir, (size_t)batch, take_seconds, 1, &peer))
            return 1;
        printf("batch of %d takes on %ld cores: -j %d %.1f s vs -j 1 %.1f s: %.2fx faster (ideal %ldx); "
               "largest process %.1f vs %.1f MiB, whole tree %.1f vs %.1f MiB\n",
               batch, sysconf(_SC_NPROCESSORS_ONLN), batch, par.wall, peer.wall, peer.wall / par.wall,
               sysconf(_SC_NPROCESSORS_ONLN) < batch ? sysconf(_SC_NPROCESSORS_ONLN) : (long)batch, par.maxrss_mib,
               peer.maxrss_mib, par.tree_pss_mib, peer.tree_pss_mib);
        snprintf(batch_text, sizeof batch_text,
                 ", %zu of %d batch takes completed at -j %d in %.1f s, %.2fx faster than -j 1, batch memory %.1f MiB "
                 "(tree PSS), largest process %.1f MiB",
                 par.completed, batch, batch, par.wall, peer.wall / par.wall, par.tree_pss_mib, par.maxrss_mib);
        ok &= par.exit_code == 0 && peer.exit_code == 0 && par.completed == (size_t)batch &&
              peer.completed == (size_t)batch;
    }
    printf("load: %zu frames tracked at %.1f fps, peak memory %.1f MiB, %zu of %d jobs completed%s\n", frames,
           (double)frames / took, kt__peak_mib(), done, jobs, batch_text);
    return ok ? 0 : 1;
}
