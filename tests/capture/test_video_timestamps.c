/* tests/capture/test_video_timestamps.c: dropped and repeated frames in a real video file,
 * placed by their container timestamps (kt_track_clock_place, docs/capture.md "Frames by
 * time") end to end through the FFmpeg-backed reader and the tracker.
 *
 * The renderer writes one camera's constant-rate clip of the built-in walk (MJPG .avi,
 * 30 fps) with its ground truth; the ffmpeg CLI (a real tool, not a mock: the test fails
 * when it is missing) re-encodes it into a variable-frame-rate Matroska file that keeps
 * the capture times as PTS, the way a camera that loses and repeats frames writes them:
 * frames 10-12 and 40 are left out, frames 5 and 20 appear twice. Three files:
 *   "exact": each repeat has the same PTS as its original;
 *   "near":  each repeat is 5 ms after its original and every frame carries 0/4/8 ms of
 *            timestamp jitter;
 *   "mp4":   "near" in an MP4, whose stated rate is frames over duration (29.0 fps here):
 *            the tracker is given the capture's rate (force_frame_rate, `track --fps`).
 * ffprobe confirms the PTS; the reader must return them; the tracker must give one slot
 * per capture frame (61), empty slots at the drops, the repeats counted and ignored, and
 * positions matching the truth of the same frame: in the image, where a one-frame shift
 * is 6-18 px against ~0.1 px of tracking error (in 3D a single view's depth error, up to
 * ~4 cm for these 20-35 px tags, is as large as the walk's 4 cm per frame). Frame 5's
 * repeat comes before any drop on purpose: with the old reader (frame / rate for a repeated
 * PTS) it took slot 6 and frames 6-8 moved one slot on, yet the counts (4 dropped, 2
 * duplicated) and the set of filled slots came out right; only the timestamps and the
 * positions showed it.
 *
 * Why these ffmpeg 5.1 options: `-filter_complex` with select (drops) and a second select
 * of the repeated frames, offset, merged back by `interleave` (which orders by PTS);
 * `-fps_mode passthrough` passes every frame with its PTS (no constant-rate duplication or
 * dropping); `-r 30` makes the Matroska muxer write DefaultDuration, where OpenCV's
 * CAP_PROP_FPS comes from (without it OpenCV reports 1000 fps, the ms time base, and the
 * tracker's grid would be wrong); `-enc_time_base 1/1000` keeps millisecond offsets (with
 * `-r 30` alone the encoder's time base is 1/30). The encoder refuses a PTS equal to the
 * previous one ("Invalid pts <= last"), so the "exact" repeats are encoded 1 ms late and
 * the `setts` bitstream filter then gives each packet 1 ms after its predecessor the
 * predecessor's PTS (Matroska accepts equal timestamps). MP4 has no nominal rate: its
 * average of frames over duration (29.0 fps for "near") would drift the grid, so that file
 * is tracked with the rate forced. AVI with `-fps_mode vfr` keeps the drops but discards
 * the repeats itself. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "capture/tracker.h"
#include "capture/video.h"
#include "tests/datasets/test_render_fixture.h"
#include "tests/kt_test.h"

extern char **environ;

#define SECONDS 2.0
#define W 640
#define H 480
#define RATE 30.0
#define MAX_FRAMES 64
#define MAX_TAGS KT_SAMPLE_MARKERSET_TAG_COUNT
#define MAX_PACKETS 128
/* Tags at least this large in the image enter the accuracy figures. */
#define MIN_SIZE_PX 20.0
/* Accuracy bounds (measured figures at the assertions): centre RMS over the clip, image
 * RMS per stretch between edits, and how much further the neighbouring frames' truth must
 * be. */
#define POS_RMS_MAX_MM 20.0
#define IMAGE_RMS_MAX_PX 1.0
#define SHIFT_FACTOR 4.0

static const int drops[] = {10, 11, 12, 40};
static const int repeats[] = {5, 20};
#define N_DROPS (sizeof drops / sizeof drops[0])
#define N_REPEATS (sizeof repeats / sizeof repeats[0])

static const char *dir = KT_TEST_TMP "/video_timestamps";
static fixture fx;
static kt_camera cam;
static int rendered = 0;
static size_t frames = 0;
static kt_xform truth[MAX_FRAMES][MAX_TAGS];
static unsigned char vis[MAX_FRAMES][MAX_TAGS];
static double vis_size[MAX_FRAMES][MAX_TAGS];

static void free_fixture(void) { fixture_free(&fx); }

static int is_dropped(int n)
{
    for (size_t i = 0; i < N_DROPS; ++i)
        if (drops[i] == n)
            return 1;
    return 0;
}

static int is_repeated(int n)
{
    for (size_t i = 0; i < N_REPEATS; ++i)
        if (repeats[i] == n)
            return 1;
    return 0;
}

/* Renders the clip once: one 640x480 camera 45 degrees off the walking direction at
 * 2.6 m (tags 20-35 px over frames 0-46; the actor leaves the view after ~50). */
static int setup(void)
{
    if (rendered)
        return rendered > 0;
    rendered = -1;
    if (!fixture_make(&fx, SECONDS, 1, 2.6, W, H))
        return 0;
    atexit(free_fixture);
    double d = kt_motion_duration(fx.motion);
    kt_vec3 a = fixture_hips(fx.motion, 0.0), b = fixture_hips(fx.motion, d);
    kt_render_rig_options rig = {0};
    rig.width = W;
    rig.height = H;
    rig.hfov_deg = 35.0;
    rig.radius = 2.6;
    rig.camera_height = 1.3;
    rig.start_deg = atan2(b.x - a.x, b.z - a.z) * 180.0 / KT_PI + 45.0;
    rig.target = kt_vec3_make(0.5 * (a.x + b.x), 0.95, 0.5 * (a.z + b.z));
    if (kt_render_rig_default(1, &rig, &cam) != KT_OK)
        return 0;
    mkdir(KT_TEST_TMP, 0755);
    mkdir(dir, 0755);
    kt_render_options ro = {0};
    ro.seed = 11;
    ro.noise_sigma = 2.0;
    double t0 = fixture_now();
    if (kt_render_capture(fx.motion, fx.ms, &cam, 1, &ro, dir) != KT_OK) {
        fprintf(stderr, "render: %s\n", kt_status_detail());
        return 0;
    }
    kt_render_scene *scene = NULL;
    if (kt_render_scene_create(fx.motion, fx.ms, &cam, 1, &ro, &scene) != KT_OK)
        return 0;
    frames = kt_render_scene_frame_count(scene);
    if (frames > MAX_FRAMES || kt_render_scene_tag_count(scene) != MAX_TAGS)
        return 0;
    kt_render_tag_truth tt[MAX_TAGS];
    for (size_t f = 0; f < frames; ++f) {
        if (kt_render_scene_truth(scene, 0, f, tt) != KT_OK)
            return 0;
        for (size_t t = 0; t < MAX_TAGS; ++t) {
            truth[f][t] = tt[t].world;
            vis[f][t] = (unsigned char)(tt[t].visible != 0);
            vis_size[f][t] = tt[t].size_px;
        }
    }
    kt_render_scene_destroy(scene);
    printf("rendered %zu frames at %dx%d in %.1f s\n", frames, W, H, fixture_now() - t0);
    rendered = 1;
    return 1;
}

/* Runs argv[0] (searched on PATH) with stdout to out_path and stderr to err_path; returns
 * its exit status, or -1 with *spawn_errno set when it could not be started. */
static int run_tool(char *const argv[], const char *out_path, const char *err_path, int *spawn_errno)
{
    posix_spawn_file_actions_t fa;
    *spawn_errno = 0;
    if (posix_spawn_file_actions_init(&fa) != 0)
        return -1;
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, out_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid;
    int rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        *spawn_errno = rc;
        return -1;
    }
    int st = 0;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR)
            return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static void print_file(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return;
    char line[512];
    while (fgets(line, sizeof line, f))
        fputs(line, stderr);
    fclose(f);
}

/* One variable-frame-rate file: how its repeats are stamped. */
typedef struct clip {
    const char *name;
    int repeat_offset_ms; /* a repeat's PTS minus its original's */
    int jitter_ms;        /* frame n is stamped n / 30 s + (n mod 3) x jitter_ms */
    int raw;              /* 1: the tracker without filters (dropped slots stay empty) */
    const char *ext;      /* the container */
    double force_rate;    /* kt_tracker_options.force_frame_rate; 0: the file's stated rate */
} clip;

static const clip exact_clip = {"exact", 0, 0, 1, "mkv", 0.0};
static const clip near_clip = {"near", 5, 4, 0, "mkv", 0.0};
static const clip mp4_clip = {"mp4", 5, 4, 0, "mp4", RATE};

/* The PTS (ms, before the container's rounding) of each packet the file should hold, in
 * order, with the capture frame each shows; the count. */
static size_t expected_packets(const clip *c, double *pts_ms, int *frame)
{
    size_t n = 0;
    for (int f = 0; f < (int)frames; ++f) {
        if (is_dropped(f))
            continue;
        double t = 1000.0 * f / RATE + (double)((f % 3) * c->jitter_ms);
        pts_ms[n] = t;
        frame[n++] = f;
        if (is_repeated(f)) {
            pts_ms[n] = t + c->repeat_offset_ms;
            frame[n++] = f;
        }
    }
    return n;
}

/* Writes <dir>/<name>.<ext> from cam0.avi with ffmpeg. */
static void make_clip(int *kt__failed, const clip *c, char *path, size_t cap)
{
    char src[600], log[600], err[600], graph[600];
    snprintf(src, sizeof src, "%s/cam0.avi", dir);
    snprintf(path, cap, "%s/%s.%s", dir, c->name, c->ext);
    snprintf(log, sizeof log, "%s/%s.ffmpeg.out", dir, c->name);
    snprintf(err, sizeof err, "%s/%s.ffmpeg.err", dir, c->name);
    /* In the 1/1000 time base: jitter on every frame by its index, then the main stream
     * without the drops and the repeats offset, merged in PTS order. */
    snprintf(graph, sizeof graph,
             "settb=1/1000,setpts=PTS+mod(N\\,3)*%d,split[a][b];"
             "[a]select='not(between(n\\,%d\\,%d)+eq(n\\,%d))'[m];"
             "[b]select='eq(n\\,%d)+eq(n\\,%d)',setpts=PTS+%d[r];[m][r]interleave",
             c->jitter_ms, drops[0], drops[2], drops[3], repeats[0], repeats[1],
             c->repeat_offset_ms > 0 ? c->repeat_offset_ms : 1);
    char *argv[32];
    size_t a = 0;
    argv[a++] = "ffmpeg";
    argv[a++] = "-nostdin";
    argv[a++] = "-v";
    argv[a++] = "error";
    argv[a++] = "-y";
    argv[a++] = "-i";
    argv[a++] = src;
    argv[a++] = "-filter_complex";
    argv[a++] = graph;
    argv[a++] = "-fps_mode";
    argv[a++] = "passthrough";
    argv[a++] = "-r";
    argv[a++] = "30";
    argv[a++] = "-enc_time_base";
    argv[a++] = "1/1000";
    argv[a++] = "-c:v";
    argv[a++] = "mjpeg";
    argv[a++] = "-q:v";
    argv[a++] = "2";
    if (c->repeat_offset_ms == 0) {
        argv[a++] = "-bsf:v";
        argv[a++] = "setts=ts='if(eq(PTS-PREV_INPTS\\,1)\\,PREV_INPTS\\,PTS)'";
    }
    argv[a++] = path;
    argv[a] = NULL;
    printf("%s:", c->name);
    for (size_t i = 0; i < a; ++i)
        printf(strpbrk(argv[i], ";'") ? " \"%s\"" : " %s", argv[i]);
    printf("\n");
    int se = 0;
    int rc = run_tool(argv, log, err, &se);
    KT_ASSERT_MSG(rc != -1 || se == 0, "cannot run ffmpeg (%s): it is required, scripts/setup.sh installs it",
                  strerror(se));
    if (rc != 0)
        print_file(err);
    KT_ASSERT_MSG(rc == 0, "ffmpeg exited with %d", rc);
}

/* ffprobe's packet PTS (seconds) of the first video stream and its stated average rate. */
static void probe_clip(int *kt__failed, const char *path, const char *name, double *pts, size_t *n, double *avg_rate)
{
    char out[600], err[600];
    snprintf(out, sizeof out, "%s/%s.ffprobe.out", dir, name);
    snprintf(err, sizeof err, "%s/%s.ffprobe.err", dir, name);
    char *argv[] = {"ffprobe", "-v", "error", "-select_streams", "v:0", "-show_entries",
                    "stream=avg_frame_rate:packet=pts_time", "-of", "csv=p=0", (char *)path, NULL};
    int se = 0;
    int rc = run_tool(argv, out, err, &se);
    KT_ASSERT_MSG(rc != -1 || se == 0, "cannot run ffprobe (%s): it is required, scripts/setup.sh installs it",
                  strerror(se));
    if (rc != 0)
        print_file(err);
    KT_ASSERT_MSG(rc == 0, "ffprobe exited with %d", rc);
    FILE *f = fopen(out, "r");
    KT_ASSERT(f);
    char line[256];
    *n = 0;
    *avg_rate = 0.0;
    while (fgets(line, sizeof line, f)) {
        int num = 0, den = 0;
        double t = 0.0;
        char rest = 0;
        if (sscanf(line, "%d/%d", &num, &den) == 2 && den > 0) {
            *avg_rate = (double)num / den;
        } else if (sscanf(line, "%lf%c", &t, &rest) >= 1 && *n < MAX_PACKETS) {
            pts[(*n)++] = t;
        } else {
            fclose(f);
            KT_ASSERT_MSG(0, "ffprobe line '%s'", line);
        }
    }
    fclose(f);
}

/* Capture frames the tracker placed, through its callback. */
typedef struct placed {
    int count[MAX_FRAMES];
    int out_of_range;
} placed;

static void on_det(void *user, size_t camera, int64_t frame, const kt_tag_detection *d, size_t n)
{
    (void)d;
    (void)n;
    placed *p = user;
    if (camera != 0 || frame < 0 || frame >= MAX_FRAMES)
        p->out_of_range++;
    else
        p->count[frame]++;
}

/* Errors of the measured tag centres at frames [f0, f1) against the truth `shift` frames
 * later: RMS in 3D (mm) and RMS in the image (px, both centres projected; a single view's
 * error is mostly depth, which a one-frame shift barely changes, while the image error of
 * a shift is the motion across the view). Visible tags >= MIN_SIZE_PX only. */
typedef struct errs {
    double mm, px;
    size_t n;
} errs;

static errs errors(const kt_marker_tracks *t, int f0, int f1, int shift)
{
    errs e = {0.0, 0.0, 0};
    for (int f = f0; f < f1 && f < (int)t->frame_count; ++f) {
        int g = f + shift;
        if (g < 0 || g >= (int)frames)
            continue;
        for (size_t k = 0; k < MAX_TAGS; ++k) {
            if (!vis[f][k] || vis_size[f][k] < MIN_SIZE_PX)
                continue;
            const kt_marker_sample *m = kt_marker_tracks_at_const(t, (size_t)f, k);
            if (!(m->flags & KT_SAMPLE_VALID) || (m->flags & KT_SAMPLE_FILLED))
                continue;
            double a[2], b[2];
            if (!kt_camera_project(&cam, m->position, a, NULL) || !kt_camera_project(&cam, truth[g][k].t, b, NULL))
                continue;
            double d = 1e3 * kt_vec3_norm(kt_vec3_sub(m->position, truth[g][k].t));
            e.mm += d * d;
            e.px += (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]);
            e.n++;
        }
    }
    e.mm = e.n ? sqrt(e.mm / (double)e.n) : NAN;
    e.px = e.n ? sqrt(e.px / (double)e.n) : NAN;
    return e;
}

static void check_clip(int *kt__failed, const clip *c)
{
    KT_ASSERT(setup());
    char path[600];
    make_clip(kt__failed, c, path, sizeof path);
    if (*kt__failed)
        return;

    /* 1. The file holds what was meant: ffprobe's PTS against the plan. */
    static double want_ms[MAX_PACKETS], pts[MAX_PACKETS];
    static int want_frame[MAX_PACKETS];
    size_t want = expected_packets(c, want_ms, want_frame), got = 0;
    double avg_rate = 0.0;
    probe_clip(kt__failed, path, c->name, pts, &got, &avg_rate);
    if (*kt__failed)
        return;
    printf("%s: ffprobe: %zu packets, avg_frame_rate %.3f; PTS (ms) around the edits:", c->name, got, avg_rate);
    for (size_t i = 0; i < got; ++i)
        if (i < want && (want_frame[i] % 10 < 2 || want_frame[i] >= 39) && want_frame[i] <= 42)
            printf(" %d:%.0f", want_frame[i], 1e3 * pts[i]);
    printf("\n");
    KT_ASSERT_MSG(got == want, "%zu packets, planned %zu", got, want);
    /* Matroska states the nominal rate; MP4 frames over duration, below it with drops. */
    if (c->force_rate > 0.0)
        KT_ASSERT_MSG(avg_rate < RATE - 0.5, "stated rate %.4f: the forced rate would not be needed", avg_rate);
    else
        KT_ASSERT_MSG(fabs(avg_rate - RATE) < 1e-9, "stated rate %.4f", avg_rate);
    for (size_t i = 0; i < got; ++i)
        KT_ASSERT_MSG(fabs(1e3 * pts[i] - want_ms[i]) <= 0.51, "packet %zu (frame %d): PTS %.3f ms, planned %.3f", i,
                      want_frame[i], 1e3 * pts[i], want_ms[i]);
    for (size_t i = 1; i < got; ++i)
        if (want_frame[i] == want_frame[i - 1]) /* both containers store whole ms here */
            KT_ASSERT_MSG(fabs(1e3 * (pts[i] - pts[i - 1]) - c->repeat_offset_ms) < 1e-6,
                          "repeat of frame %d: %.3f ms after it", want_frame[i], 1e3 * (pts[i] - pts[i - 1]));

    /* 2. The reader returns the container's PTS, repeats included. */
    kt_video_reader *rd = NULL;
    KT_ASSERT_OK(kt_video_open(path, &rd));
    kt_video_info info = kt_video_reader_info(rd);
    kt_image *img = NULL;
    kt_status s = kt_image_create(W, H, &img);
    size_t read = 0;
    double worst = 0.0;
    for (int end = 0; s == KT_OK && !end;) {
        double ts = -1.0;
        s = kt_video_read_gray(rd, img, &ts, &end);
        if (s == KT_OK && !end) {
            if (read < got)
                worst = fmax(worst, fabs(ts - (pts[read] - pts[0])));
            ++read;
        }
    }
    kt_image_destroy(img);
    kt_video_close(rd);
    KT_ASSERT_OK(s);
    printf("%s: reader: %zu frames at %.3f fps (%s), timestamps within %.2g s of ffprobe's\n", c->name, read,
           info.frame_rate, info.fourcc, worst);
    KT_ASSERT(read == got);
    KT_ASSERT(c->force_rate > 0.0 ? fabs(info.frame_rate - avg_rate) < 1e-3 : fabs(info.frame_rate - RATE) < 1e-9);
    KT_ASSERT_MSG(worst < 1e-6, "reader timestamps differ from the container's by %.3g s", worst);

    /* 3. The tracker: one slot per capture frame, drops empty, repeats ignored. */
    kt_track_camera tc = {path, cam, NULL};
    kt_track_input in = {&tc, 1, fx.ms};
    kt_tracker_options o = {0};
    static placed pl;
    memset(&pl, 0, sizeof pl);
    o.on_detections = on_det;
    o.on_detections_user = &pl;
    o.no_filter = c->raw;
    o.force_frame_rate = c->force_rate;
    kt_marker_tracks *t = NULL;
    kt_track_report rep;
    double t0 = fixture_now();
    KT_ASSERT_OK(kt_track_videos(&in, &o, NULL, &t, &rep));
    double sec = fixture_now() - t0;
    char *text = NULL;
    size_t text_len = 0;
    FILE *mf = open_memstream(&text, &text_len);
    if (mf) {
        kt_track_report_print(&rep, mf);
        fclose(mf);
    }
    const kt_track_camera_report *k = &rep.cameras[0];
    printf("%s: tracked in %.2f s (%s): %zu slots, %zu read, %zu dropped, %zu duplicated, %zu outside\n", c->name,
           sec, c->raw ? "no filter" : "default filters", t->frame_count, k->frames_read, k->frames_dropped,
           k->frames_duplicated, k->frames_outside);
    KT_ASSERT_MSG(t->frame_count == frames, "%zu slots, the capture has %zu frames", t->frame_count, frames);
    KT_ASSERT(fabs(t->frame_rate - RATE) < 1e-9 && rep.frame_count == frames);
    KT_ASSERT(k->frames_read == got);
    KT_ASSERT_MSG(k->frames_dropped == N_DROPS, "%zu dropped", k->frames_dropped);
    KT_ASSERT_MSG(k->frames_duplicated == N_REPEATS, "%zu duplicated", k->frames_duplicated);
    KT_ASSERT(k->frames_outside == 0);
    /* The console line says the same. */
    char line[160];
    snprintf(line, sizeof line, "camera 0: %zu read, %zu dropped, %zu duplicated, 0 outside", got, N_DROPS,
             N_REPEATS);
    KT_ASSERT_MSG(text && strstr(text, line), "report text lacks '%s'", line);
    free(text);
    KT_ASSERT(pl.out_of_range == 0);
    for (size_t f = 0; f < frames; ++f)
        KT_ASSERT_MSG(pl.count[f] == (is_dropped((int)f) ? 0 : 1), "capture frame %zu placed %d times", f,
                      pl.count[f]);
    size_t measured_at_drops = 0, filled_at_drops = 0;
    for (size_t i = 0; i < N_DROPS; ++i)
        for (size_t m = 0; m < t->marker_count; ++m) {
            const kt_marker_sample *x = kt_marker_tracks_at_const(t, (size_t)drops[i], m);
            if (c->raw)
                KT_ASSERT_MSG(x->flags == 0, "dropped frame %d, tag %zu: flags %u", drops[i], m, (unsigned)x->flags);
            measured_at_drops += (x->flags & KT_SAMPLE_VALID) && !(x->flags & KT_SAMPLE_FILLED);
            filled_at_drops += (x->flags & KT_SAMPLE_FILLED) != 0;
        }
    KT_ASSERT(measured_at_drops == 0);

    /* 4. No shift: positions after each edit match the truth of the same frame. */
    static const int win[][2] = {{0, 5}, {6, 10}, {13, 20}, {21, 40}, {41, 50}};
    static const char *const win_name[] = {"before the edits", "after the repeat of 5", "after the drop of 10-12",
                                           "after the repeat of 20", "after the drop of 40"};
    errs all = errors(t, 0, (int)frames, 0);
    printf("%s: %.1f %% of tag-slots at the drops filled by the gap filter; %zu tag-frames >= %.0f px: centre RMS "
           "%.2f mm, %.2f px in the image\n",
           c->name, 100.0 * (double)filled_at_drops / (double)(N_DROPS * t->marker_count), all.n, MIN_SIZE_PX, all.mm,
           all.px);
    /* One 640x480 camera, tags 20-35 px at ~2.6 m: a single view's depth comes from the
     * tag's apparent size, ~Z x 0.3 px / 22 px ~ 4 cm for the smallest; measured 10.5 mm
     * RMS over the clip (both files), 23 mm on frames 0-4 where the visible tags are
     * 21-23 px. The bound is for the clip. */
    KT_ASSERT_MSG(all.n > 200 && all.mm <= POS_RMS_MAX_MM, "%zu tag-frames, %.2f mm", all.n, all.mm);
    for (size_t w = 0; w < sizeof win / sizeof win[0]; ++w) {
        errs same = errors(t, win[w][0], win[w][1], 0), before = errors(t, win[w][0], win[w][1], -1),
             after = errors(t, win[w][0], win[w][1], 1);
        printf("  frames %2d-%2d (%s): %3zu tag-frames; against the truth of the same frame %.2f mm, %.2f px; "
               "of the frame before %.2f mm, %.2f px; after %.2f mm, %.2f px\n",
               win[w][0], win[w][1] - 1, win_name[w], same.n, same.mm, same.px, before.mm, before.px, after.mm,
               after.px);
        KT_ASSERT_MSG(same.n >= 10, "%zu tag-frames tracked in frames %d-%d", same.n, win[w][0], win[w][1] - 1);
        KT_ASSERT_MSG(same.px <= IMAGE_RMS_MAX_PX, "frames %d-%d: %.2f px", win[w][0], win[w][1] - 1, same.px);
        /* A one-frame shift would show: the neighbouring frames' truth is far off. */
        KT_ASSERT_MSG(before.px > SHIFT_FACTOR * same.px && after.px > SHIFT_FACTOR * same.px,
                      "frames %d-%d: %.2f px vs %.2f / %.2f shifted", win[w][0], win[w][1] - 1, same.px, before.px,
                      after.px);
    }
    kt_marker_tracks_destroy(t);
    kt_track_report_free(&rep);
}

KT_TEST(repeats_with_the_same_timestamp_and_drops_keep_frames_on_their_slots) { check_clip(kt__failed, &exact_clip); }

KT_TEST(repeats_5_ms_later_and_jittered_timestamps_keep_frames_on_their_slots) { check_clip(kt__failed, &near_clip); }

/* The same edits in an MP4: with the capture's rate given, the slots are as in Matroska. */
KT_TEST(mp4_with_the_capture_rate_forced_keeps_frames_on_their_slots) { check_clip(kt__failed, &mp4_clip); }

KT_TEST_MAIN(repeats_with_the_same_timestamp_and_drops_keep_frames_on_their_slots,
             repeats_5_ms_later_and_jittered_timestamps_keep_frames_on_their_slots,
             mp4_with_the_capture_rate_forced_keeps_frames_on_their_slots)
