/* tests/capture/test_tracker.c: the tracker on rendered video of the built-in walk
 * (datasets/render.h, rendered once into KT_TEST_TMP/tracker and shared by every test):
 * accuracy against the renderer's ground truth (one camera, and two cameras beating one),
 * ROI tracking with recall against full-frame detection (same detections, speed),
 * determinism over thread counts, placement by timestamps, bad inputs (truncated video,
 * wrong camera size, unknown family, ids outside the markerset).
 * The clip is short (0.7 s, 22 frames per camera) at 1280x720 so the one-camera accuracy
 * figures are those of a real 720p camera; the render dominates the run time. */
#include <stdio.h>
#include <sys/stat.h>

#include "capture/tracker.h"
#include "capture/video.h"
#include "datasets/tracks_file.h"
#include "tests/datasets/test_render_fixture.h"
#include "tests/kt_test.h"

#define SECONDS 0.7
#define CAMS 3
#define W 1280
#define H 720
#define MIN_SIZE_PX 30.0
#define MAX_FRAMES 128
#define MAX_TAGS KT_SAMPLE_MARKERSET_TAG_COUNT
/* One-camera bounds (see one_camera_accuracy_and_two_cameras_do_better). */
#define ONE_CAM_RECALL_MIN 0.97
#define ONE_CAM_POS_RMS_MM 10.0
#define ONE_CAM_ORI_RMS_DEG 1.5

static const char *dir = KT_TEST_TMP "/tracker";
static fixture fx;
static int rendered = 0;
static size_t frames = 0;
/* truth[frame][tag] world pose; vis[frame][tag] = cameras that see it; size[..] largest px. */
static kt_xform truth[MAX_FRAMES][MAX_TAGS];
static int vis[MAX_FRAMES][MAX_TAGS];
static double vis_size[MAX_FRAMES][MAX_TAGS];
/* Per camera: visible, and the projected size. */
static unsigned char vis_cam[CAMS][MAX_FRAMES][MAX_TAGS];
static double size_cam[CAMS][MAX_FRAMES][MAX_TAGS];

static char paths[CAMS][512];
static kt_track_camera tcams[CAMS];

static void free_fixture(void) { fixture_free(&fx); }

static int setup(void)
{
    if (rendered)
        return rendered > 0;
    rendered = -1;
    if (!fixture_make(&fx, SECONDS, CAMS, 2.4, W, H))
        return 0;
    atexit(free_fixture);
    /* Camera 2 moves next to camera 0 (45 degrees apart, the rig's eighth-circle step) so
     * the two share many tags: the evenly spaced rig's cameras, 120 degrees apart, see
     * nearly disjoint sets, and two-view accuracy needs views of one tag. */
    kt_render_rig_options rig = {0};
    rig.width = W;
    rig.height = H;
    rig.hfov_deg = 50.0;
    rig.radius = 2.4;
    rig.camera_height = 1.3;
    rig.start_deg = 30.0;
    kt_vec3 mid = fixture_hips(fx.motion, 0.5 * kt_motion_duration(fx.motion));
    rig.target = kt_vec3_make(mid.x, 0.95, mid.z);
    kt_camera eight[8];
    if (kt_render_rig_default(8, &rig, eight) != KT_OK)
        return 0;
    fx.cams[2] = eight[1];
    mkdir(KT_TEST_TMP, 0755);
    mkdir(dir, 0755);
    kt_render_options ro = {0};
    ro.seed = 7;
    ro.noise_sigma = 2.0;
    double t0 = fixture_now();
    if (kt_render_capture(fx.motion, fx.ms, fx.cams, CAMS, &ro, dir) != KT_OK) {
        fprintf(stderr, "render: %s\n", kt_status_detail());
        return 0;
    }
    printf("rendered %d cameras x %.1f s at %dx%d in %.1f s\n", CAMS, SECONDS, W, H, fixture_now() - t0);
    kt_render_scene *scene = NULL;
    if (kt_render_scene_create(fx.motion, fx.ms, fx.cams, CAMS, &ro, &scene) != KT_OK)
        return 0;
    frames = kt_render_scene_frame_count(scene);
    if (frames > MAX_FRAMES || kt_render_scene_tag_count(scene) != MAX_TAGS)
        return 0;
    kt_render_tag_truth tt[MAX_TAGS];
    for (size_t c = 0; c < CAMS; ++c)
        for (size_t f = 0; f < frames; ++f) {
            if (kt_render_scene_truth(scene, c, f, tt) != KT_OK)
                return 0;
            for (size_t t = 0; t < MAX_TAGS; ++t) {
                truth[f][t] = tt[t].world;
                vis_cam[c][f][t] = (unsigned char)(tt[t].visible != 0);
                size_cam[c][f][t] = tt[t].size_px;
                if (tt[t].visible) {
                    vis[f][t]++;
                    vis_size[f][t] = fmax(vis_size[f][t], tt[t].size_px);
                }
            }
        }
    kt_render_scene_destroy(scene);
    for (size_t c = 0; c < CAMS; ++c) {
        snprintf(paths[c], sizeof paths[c], "%s/cam%zu.avi", dir, c);
        tcams[c].video_path = paths[c];
        tcams[c].camera = fx.cams[c];
        tcams[c].name = NULL;
    }
    rendered = 1;
    return 1;
}

static kt_track_input input(size_t cams)
{
    kt_track_input in;
    in.cameras = tcams;
    in.camera_count = cams;
    in.markerset = fx.ms;
    return in;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Detections recorded per camera, frame and tag through the tracker's callback. */
typedef struct record {
    unsigned char found[CAMS][MAX_FRAMES][MAX_TAGS];
    double corners[CAMS][MAX_FRAMES][MAX_TAGS][8];
} record;

static void on_det(void *user, size_t camera, int64_t frame, const kt_tag_detection *d, size_t n)
{
    record *r = user;
    if (camera >= CAMS || frame < 0 || frame >= MAX_FRAMES)
        return;
    for (size_t k = 0; k < n; ++k) {
        int t = kt_markerset_find_tag(fx.ms, d[k].id);
        if (t < 0)
            continue;
        r->found[camera][frame][t] = 1;
        memcpy(r->corners[camera][frame][t], &d[k].corners[0][0], 8 * sizeof(double));
    }
}

static void stats(double *v, size_t n, double *mean, double *p95, double *mx)
{
    qsort(v, n, sizeof *v, cmp_double);
    *mean = 0.0;
    for (size_t i = 0; i < n; ++i)
        *mean += v[i] / (double)n;
    *p95 = n ? v[(size_t)(0.95 * (double)(n - 1))] : NAN;
    *mx = n ? v[n - 1] : NAN;
}

/* Errors of the tracks against the truth over tag-frames visible to >= min_views cameras. */
static void accuracy(int *kt__failed, const char *label, const kt_marker_tracks *t, int min_views, double mean_mm_max,
                     double p95_mm_max, double mean_deg_max)
{
    static double pe[MAX_FRAMES * MAX_TAGS], oe[MAX_FRAMES * MAX_TAGS];
    size_t n = 0, visible = 0, visible_big = 0, tracked_big = 0;
    KT_ASSERT(t->frame_count == frames);
    for (size_t f = 0; f < frames; ++f)
        for (size_t k = 0; k < MAX_TAGS; ++k) {
            if (vis[f][k] < min_views)
                continue;
            ++visible;
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, k);
            int ok = (s->flags & KT_SAMPLE_VALID) != 0;
            if (vis_size[f][k] >= MIN_SIZE_PX) {
                ++visible_big;
                tracked_big += ok;
            }
            if (!ok || !(s->flags & KT_SAMPLE_HAS_ORIENTATION))
                continue;
            pe[n] = 1e3 * kt_vec3_norm(kt_vec3_sub(s->position, truth[f][k].t));
            oe[n] = kt_quat_angle_between(s->orientation, truth[f][k].q) * 180.0 / KT_PI;
            ++n;
        }
    double pm, pp, px, om, op, ox;
    stats(pe, n, &pm, &pp, &px);
    stats(oe, n, &om, &op, &ox);
    double frac = visible_big ? (double)tracked_big / (double)visible_big : 0.0;
    printf("%s: %zu tag-frames visible to >= %d camera(s), %zu tracked; of those >= %.0f px: %.1f %% tracked\n"
           "  position error mean %.2f mm, p95 %.2f, max %.2f; orientation error mean %.2f deg, p95 %.2f, max %.2f\n",
           label, visible, min_views, n, MIN_SIZE_PX, 100.0 * frac, pm, pp, px, om, op, ox);
    KT_ASSERT(n > 50);
    /* Aim 95 %; measured 98.9 % (>= 1 camera and >= 2) with the recall searches (93.9 %
     * and 91.8 % without, when a tag coming out of occlusion waited for the next full
     * pass). The rest: oblique tags the detector itself misses (render_detect: 96 %). */
    KT_ASSERT_MSG(frac >= 0.97, "tracked %.3f of visible tags >= 30 px", frac);
    KT_ASSERT_MSG(pm <= mean_mm_max && pp <= p95_mm_max, "position mean %.2f / p95 %.2f mm", pm, pp);
    KT_ASSERT_MSG(om <= mean_deg_max, "orientation mean %.2f deg", om);
}

static kt_status run(size_t cams, int threads, int full_only, record *rec, kt_marker_tracks **out,
                     kt_track_report *rep, double *seconds, const char *overlay)
{
    kt_track_input in = input(cams);
    kt_tracker_options o = {0};
    o.threads = threads;
    o.full_frame_only = full_only;
    o.on_detections = rec ? on_det : NULL;
    o.on_detections_user = rec;
    o.overlay_dir = overlay;
    double t0 = fixture_now();
    kt_status s = kt_track_videos(&in, &o, NULL, out, rep);
    *seconds = fixture_now() - t0;
    return s;
}

KT_TEST(three_cameras_track_within_millimetres)
{
    KT_ASSERT(setup());
    kt_marker_tracks *t = NULL;
    kt_track_report rep;
    double sec;
    KT_ASSERT_OK(run(CAMS, 2, 0, NULL, &t, &rep, &sec, NULL));
    kt_track_report_print(&rep, stdout);
    KT_ASSERT(t->marker_count == MAX_TAGS);
    KT_ASSERT(t->tag_ids[0] == fx.ms->tags[0].id);
    char name[32];
    snprintf(name, sizeof name, "tag%d", fx.ms->tags[0].id);
    KT_ASSERT(strcmp(t->names[0], name) == 0);
    KT_ASSERT(rep.cameras[0].frames_read == frames && rep.cameras[0].frames_dropped == 0);
    /* Measured: mean 3.2 / p95 10.1 mm, 0.44 deg (>= 1 camera); 2.5 / 9.4 mm, 0.32 deg
     * (>= 2; session 1, 1 s clip: 3.3 / 9.3, 0.41 and 4.1 / 10.8, 0.44). Bounds from the
     * measured figures with about 2x headroom: single views
     * are limited by depth from a tag's apparent size (~1 % of the distance for a 5 cm
     * tag at 2.4 m with 0.1 px corner noise), joint views by the baseline. */
    accuracy(kt__failed, "all visible (>= 1 camera)", t, 1, 10.0, 30.0, 3.0);
    accuracy(kt__failed, "visible to >= 2 cameras", t, 2, 8.0, 20.0, 2.0);
    kt_marker_tracks_destroy(t);
    kt_track_report_free(&rep);
}

KT_TEST(roi_tracking_matches_full_frame_and_is_faster)
{
    KT_ASSERT(setup());
    static record full, roi;
    memset(&full, 0, sizeof full);
    memset(&roi, 0, sizeof roi);
    kt_marker_tracks *tf = NULL, *tr = NULL;
    kt_track_report rf, rr;
    double sf, sr;
    KT_ASSERT_OK(run(CAMS, 1, 1, &full, &tf, &rf, &sf, NULL));
    KT_ASSERT_OK(run(CAMS, 1, 0, &roi, &tr, &rr, &sr, NULL));
    size_t n_full = 0, both = 0, same = 0, roi_only = 0;
    double worst = 0.0;
    for (size_t c = 0; c < CAMS; ++c)
        for (size_t f = 0; f < frames; ++f)
            for (size_t k = 0; k < MAX_TAGS; ++k) {
                roi_only += roi.found[c][f][k] && !full.found[c][f][k];
                if (!full.found[c][f][k])
                    continue;
                ++n_full;
                if (!roi.found[c][f][k]) {
                    if (getenv("KT_TRACKER_DEBUG"))
                        printf("  missed: cam %zu frame %zu tag %zu (in frame %zu: %d)\n", c, f, k, f - 1,
                               f > 0 ? roi.found[c][f - 1][k] : -1);
                    continue;
                }
                ++both;
                double d = 0.0;
                for (int q = 0; q < 8; ++q)
                    d = fmax(d, fabs(roi.corners[c][f][k][q] - full.corners[c][f][k][q]));
                worst = fmax(worst, d);
                same += d <= 0.01;
                if (d > 0.01 && getenv("KT_TRACKER_DEBUG"))
                    printf("  differ: cam %zu frame %zu tag %zu by %.3f px\n", c, f, k, d);
            }
    double det_s_full = 0.0, det_s_roi = 0.0, hits = 0.0;
    for (size_t c = 0; c < CAMS; ++c) {
        det_s_full += rf.cameras[c].seconds_detect;
        det_s_roi += rr.cameras[c].seconds_detect;
        hits += rr.cameras[c].roi_hit_rate / CAMS;
    }
    double cam_frames = (double)(CAMS * frames);
    printf("full-frame: %.1f fps detection (%.1f fps end to end); ROI: %.1f fps detection (%.1f fps end to end); "
           "detection speed-up %.2fx, end to end %.2fx, 1 thread, %dx%d\n",
           cam_frames / det_s_full, cam_frames / sf, cam_frames / det_s_roi, cam_frames / sr, det_s_full / det_s_roi,
           sf / sr, W, H);
    printf("agreement: full-frame found %zu tag-views; ROI mode found %zu of them (%.2f %%), %zu (%.2f %%) within "
           "0.01 px (worst %.4f px); %zu found only in ROI mode; ROI hit rate %.3f; ROI full-frame passes %zu of %zu\n",
           n_full, both, 100.0 * (double)both / (double)n_full, same, 100.0 * (double)same / (double)n_full, worst,
           roi_only, hits, rr.cameras[0].full_frame_passes, rr.cameras[0].frames_read);
    /* Corners of tags found both ways: 81 % within 0.01 px, worst 0.15 px. The rest is
     * AprilTag's own arithmetic, not the crop: its quad fit works in float on coordinates
     * relative to the image origin, so a crop changes the rounding by ~1e-4 px, and
     * refine_edges samples the image at integer-truncated positions, which turns that
     * into up to ~0.15 px (with refine_edges off, crops agree to 1e-4 px). Tags cut by a
     * region's edge (once 1.3-3.7 px off) are dropped and searched again centred. */
    KT_ASSERT(n_full > 400);
    /* Aim 99 %; measured 98.8 % (the misses: small tags coming into view that no other
     * camera sees and the coarse pass cannot resolve, found at the next full pass). */
    KT_ASSERT_MSG((double)both >= 0.98 * (double)n_full, "ROI mode found %zu of %zu", both, n_full);
    KT_ASSERT_MSG((double)same >= 0.7 * (double)n_full && worst < 0.5, "%zu of %zu within 0.01 px, worst %.3f",
                  same, n_full, worst);
    KT_ASSERT_MSG(det_s_roi < det_s_full, "ROI detection %.2f s vs full %.2f s", det_s_roi, det_s_full);
    kt_marker_tracks_destroy(tf);
    kt_marker_tracks_destroy(tr);
    kt_track_report_free(&rf);
    kt_track_report_free(&rr);
}

static int read_all(const char *path, char **buf, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return 0;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    *buf = malloc((size_t)n + 1);
    *len = *buf ? fread(*buf, 1, (size_t)n, f) : 0;
    fclose(f);
    return *buf && *len == (size_t)n;
}

KT_TEST(one_and_two_threads_give_identical_sidecars)
{
    KT_ASSERT(setup());
    kt_marker_tracks *a = NULL, *b = NULL;
    kt_track_report ra, rb;
    double sa, sb;
    KT_ASSERT_OK(run(CAMS, 1, 0, NULL, &a, &ra, &sa, NULL));
    KT_ASSERT_OK(run(CAMS, 2, 0, NULL, &b, &rb, &sb, dir));
    printf("1 thread %.2f s, 2 threads %.2f s (%.2fx)\n", sa, sb, sa / sb);
    char pa[512], pb[512];
    snprintf(pa, sizeof pa, "%s/t1.tracks", dir);
    snprintf(pb, sizeof pb, "%s/t2.tracks", dir);
    KT_ASSERT_OK(kt_tracks_sidecar_write(pa, a));
    KT_ASSERT_OK(kt_tracks_sidecar_write(pb, b));
    char *ba = NULL, *bb = NULL;
    size_t la = 0, lb = 0;
    KT_ASSERT(read_all(pa, &ba, &la) && read_all(pb, &bb, &lb));
    KT_ASSERT(la > 1000 && la == lb && memcmp(ba, bb, la) == 0);
    free(ba);
    free(bb);
    /* The overlay video of the 2-thread run: one frame per camera frame. */
    char po[512];
    snprintf(po, sizeof po, "%s/cam1_overlay.avi", dir);
    kt_video_reader *rd = NULL;
    KT_ASSERT_OK(kt_video_open(po, &rd));
    KT_ASSERT(kt_video_reader_info(rd).width == W);
    size_t n = 0;
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    for (int end = 0; !end;) {
        KT_ASSERT_OK(kt_video_read_gray(rd, img, NULL, &end));
        n += !end;
    }
    kt_image_destroy(img);
    kt_video_close(rd);
    KT_ASSERT(n == frames);
    kt_marker_tracks_destroy(a);
    kt_marker_tracks_destroy(b);
    kt_track_report_free(&ra);
    kt_track_report_free(&rb);
    /* One camera, two threads: decoding runs on its own thread ahead of detection. */
    KT_ASSERT_OK(run(1, 1, 0, NULL, &a, &ra, &sa, NULL));
    KT_ASSERT_OK(run(1, 2, 0, NULL, &b, &rb, &sb, NULL));
    printf("one camera: 1 thread %.2f s, 2 threads (decode + detect) %.2f s (%.2fx)\n", sa, sb, sa / sb);
    KT_ASSERT(a->frame_count == b->frame_count && a->marker_count == b->marker_count);
    KT_ASSERT(memcmp(a->samples, b->samples, a->frame_count * a->marker_count * sizeof *a->samples) == 0);
    kt_marker_tracks_destroy(a);
    kt_marker_tracks_destroy(b);
    kt_track_report_free(&ra);
    kt_track_report_free(&rb);
}

/* Errors against the truth over the tag-frames camera `cam` sees (>= MIN_SIZE_PX; `both`
 * non-NULL: and cameras 0 and 1 of that record detected), and the
 * fraction of them tracked. Only tag-frames tracked by both runs enter the comparison
 * when `other` is given, so two runs are compared on the same set. */
typedef struct cam0_errors {
    double pos_rms_mm, ori_rms_deg, recall;
    size_t visible, n;
} cam0_errors;

static cam0_errors cam_accuracy(const kt_marker_tracks *t, const kt_marker_tracks *other, size_t cam,
                                const record *both)
{
    cam0_errors e = {0};
    double sp = 0.0, so = 0.0;
    size_t tracked = 0;
    for (size_t f = 0; f < frames && f < t->frame_count; ++f)
        for (size_t k = 0; k < MAX_TAGS; ++k) {
            if (!vis_cam[cam][f][k] || size_cam[cam][f][k] < MIN_SIZE_PX)
                continue;
            if (both && (!both->found[0][f][k] || !both->found[1][f][k]))
                continue;
            ++e.visible;
            const kt_marker_sample *s = kt_marker_tracks_at_const(t, f, k);
            if (!(s->flags & KT_SAMPLE_VALID) || !(s->flags & KT_SAMPLE_HAS_ORIENTATION))
                continue;
            ++tracked;
            if (other) {
                const kt_marker_sample *o = kt_marker_tracks_at_const(other, f, k);
                if (f >= other->frame_count || !(o->flags & KT_SAMPLE_VALID) || !(o->flags & KT_SAMPLE_HAS_ORIENTATION))
                    continue;
            }
            double dp = 1e3 * kt_vec3_norm(kt_vec3_sub(s->position, truth[f][k].t));
            double dq = kt_quat_angle_between(s->orientation, truth[f][k].q) * 180.0 / KT_PI;
            sp += dp * dp;
            so += dq * dq;
            ++e.n;
        }
    e.pos_rms_mm = e.n ? sqrt(sp / (double)e.n) : NAN;
    e.ori_rms_deg = e.n ? sqrt(so / (double)e.n) : NAN;
    e.recall = e.visible ? (double)tracked / (double)e.visible : 0.0;
    return e;
}

KT_TEST(one_camera_accuracy_and_two_cameras_do_better)
{
    KT_ASSERT(setup());
    kt_marker_tracks *t1 = NULL, *t2 = NULL;
    kt_track_report r1, r2;
    double s1;
    KT_ASSERT_OK(run(1, 1, 0, NULL, &t1, &r1, &s1, NULL));
    /* The pair of cameras sharing most visible tag-frames: camera a alone against a and b. */
    size_t a = 0, b = 1, best = 0;
    for (size_t i = 0; i < CAMS; ++i)
        for (size_t j = i + 1; j < CAMS; ++j) {
            size_t shared = 0;
            for (size_t f = 0; f < frames; ++f)
                for (size_t k = 0; k < MAX_TAGS; ++k)
                    shared += vis_cam[i][f][k] && vis_cam[j][f][k] && size_cam[i][f][k] >= MIN_SIZE_PX;
            if (shared > best) {
                best = shared;
                a = i;
                b = j;
            }
        }
    kt_track_camera pair[2] = {tcams[a], tcams[b]};
    kt_track_input in_a = {pair, 1, fx.ms}, in2 = {pair, 2, fx.ms};
    kt_marker_tracks *ta = NULL;
    kt_track_report ra;
    KT_ASSERT_OK(kt_track_videos(&in_a, NULL, NULL, &ta, &ra));
    kt_tracker_options o2 = {0};
    static record rec2;
    memset(&rec2, 0, sizeof rec2);
    o2.on_detections = on_det;
    o2.on_detections_user = &rec2;
    KT_ASSERT_OK(kt_track_videos(&in2, &o2, NULL, &t2, &r2));
    size_t mv = 0;
    for (size_t k = 0; k < r1.tag_count; ++k)
        mv += r1.tags[k].frames_multiview;
    KT_ASSERT(mv == 0);
    cam0_errors one = cam_accuracy(t1, NULL, 0, NULL), one_common = cam_accuracy(ta, t2, a, &rec2),
                two = cam_accuracy(t2, ta, a, &rec2);
    printf("one %dx%d camera, actor ~2.4 m: %zu tag-frames visible >= %.0f px, %.1f %% tracked; centre RMS %.2f mm, "
           "orientation RMS %.2f deg\n",
           W, H, one.visible, MIN_SIZE_PX, 100.0 * one.recall, one.pos_rms_mm, one.ori_rms_deg);
    printf("%zu tag-frames detected in cameras %zu and %zu, tracked by both runs: camera %zu alone %.2f mm / %.2f deg, "
           "both %.2f mm / %.2f deg\n",
           one_common.n, a, b, a,
           one_common.pos_rms_mm, one_common.ori_rms_deg, two.pos_rms_mm, two.ori_rms_deg);
    KT_ASSERT(one.visible > 100 && one_common.n >= 20);
    /* Measured: 99.4 % tracked, centre RMS 4.4 mm, orientation RMS 0.41 deg; with the
     * pair 5.4 mm / 0.49 deg alone vs 0.23 mm / 0.38 deg together. Bounds (ONE_CAM_*):
     * a single view fixes depth by the tag's apparent size: a 5 cm tag at 2.4 m is ~30 px
     * here (fx ~ 1370 px), so ~0.05 px of corner noise moves depth by ~Z * 0.05 / 30
     * ~ 4 mm, the measured figure; 10 mm leaves 2x. Orientation: 1.5 deg is far below a
     * planar-ambiguity flip (tens of degrees; one flipped tag-frame in ~170 lifts the RMS
     * above it), which is the failure this bound catches (before corners cut at region
     * edges were dropped it was 12 deg). Recall: 97 % of the visible tags >= 30 px. */
    KT_ASSERT_MSG(one.recall >= ONE_CAM_RECALL_MIN, "one camera tracked %.3f", one.recall);
    KT_ASSERT_MSG(one.pos_rms_mm <= ONE_CAM_POS_RMS_MM, "one camera centre RMS %.2f mm", one.pos_rms_mm);
    KT_ASSERT_MSG(one.ori_rms_deg <= ONE_CAM_ORI_RMS_DEG, "one camera orientation RMS %.2f deg", one.ori_rms_deg);
    /* A second view fixes depth by triangulation and settles the ambiguity. */
    KT_ASSERT_MSG(two.pos_rms_mm < one_common.pos_rms_mm, "two cameras %.2f mm vs one %.2f mm", two.pos_rms_mm,
                  one_common.pos_rms_mm);
    KT_ASSERT_MSG(two.ori_rms_deg < one_common.ori_rms_deg, "two cameras %.2f deg vs one %.2f deg", two.ori_rms_deg,
                  one_common.ori_rms_deg);
    kt_marker_tracks_destroy(t1);
    kt_marker_tracks_destroy(t2);
    kt_marker_tracks_destroy(ta);
    kt_track_report_free(&r1);
    kt_track_report_free(&r2);
    kt_track_report_free(&ra);
}

KT_TEST(frames_are_placed_by_timestamp)
{
    kt_track_clock c;
    kt_track_clock_init(&c, 30.0);
    int64_t slot = -1;
    size_t dropped = 9;
    KT_ASSERT(kt_track_clock_place(&c, 10.0, &slot, &dropped) && slot == 0 && dropped == 0);
    KT_ASSERT(kt_track_clock_place(&c, 10.0 + 1.0 / 30 + 0.004, &slot, &dropped) && slot == 1 && dropped == 0);
    /* Frames 2 and 3 missing. */
    KT_ASSERT(kt_track_clock_place(&c, 10.0 + 4.0 / 30, &slot, &dropped) && slot == 4 && dropped == 2);
    /* The same frame again (a duplicate), and one 10 ms later: both on slot 4. */
    KT_ASSERT(!kt_track_clock_place(&c, 10.0 + 4.0 / 30, &slot, &dropped));
    KT_ASSERT(!kt_track_clock_place(&c, 10.0 + 4.0 / 30 + 0.01, &slot, &dropped));
    KT_ASSERT(kt_track_clock_place(&c, 10.0 + 5.0 / 30, &slot, &dropped) && slot == 5 && dropped == 0);
    KT_ASSERT(!kt_track_clock_place(&c, NAN, &slot, &dropped));
}

KT_TEST(bad_inputs_are_named)
{
    KT_ASSERT(setup());
    kt_marker_tracks *t = NULL;
    /* A camera file that does not match its video. */
    kt_track_camera bad = tcams[1];
    bad.camera.width = 640;
    bad.camera.height = 360;
    bad.name = "cam1-small.json";
    kt_track_input in = {&bad, 1, fx.ms};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_videos(&in, NULL, NULL, &t, NULL));
    printf("size mismatch: %s\n", kt_status_detail());
    KT_ASSERT(strstr(kt_status_detail(), "cam1.avi") && strstr(kt_status_detail(), "cam1-small.json"));
    KT_ASSERT(strstr(kt_status_detail(), "1280x720") && strstr(kt_status_detail(), "640x360"));
    /* A missing video. */
    kt_track_camera missing = tcams[0];
    missing.video_path = KT_TEST_TMP "/tracker/no-such.avi";
    kt_track_camera two[2] = {tcams[0], missing};
    kt_track_input in2 = {two, 2, fx.ms};
    KT_ASSERT_STATUS(KT_ERR_IO, kt_track_videos(&in2, NULL, NULL, &t, NULL));
    printf("missing video: %s\n", kt_status_detail());
    KT_ASSERT(strstr(kt_status_detail(), "no-such.avi"));
    /* A markerset without tags. */
    kt_markerset *empty = NULL;
    KT_ASSERT_OK(kt_markerset_create("tag36h11", 0.05, &empty));
    kt_track_input in3 = {tcams, 1, empty};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_videos(&in3, NULL, NULL, &t, NULL));
    KT_ASSERT(strstr(kt_status_detail(), "no tags"));
    kt_markerset_destroy(empty);
    /* No cameras, bad options. */
    kt_track_input in4 = {tcams, 0, fx.ms};
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_videos(&in4, NULL, NULL, &t, NULL));
    kt_tracker_options o = {0};
    o.threads = -1;
    kt_track_input in5 = input(1);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_track_videos(&in5, &o, NULL, &t, NULL));
    KT_ASSERT(t == NULL);
    /* The frame-by-frame API: a frame of another size, slots out of order. */
    kt_tag_tracker *tt = NULL;
    KT_ASSERT_OK(kt_tag_tracker_create(fx.ms, &fx.cams[0], NULL, &tt));
    kt_image *small = NULL, *img = NULL;
    KT_ASSERT_OK(kt_image_create(640, 360, &small));
    KT_ASSERT_OK(kt_image_create(W, H, &img));
    memset(img->buf, 128, img->stride * (size_t)H);
    const kt_tag_detection *d = NULL;
    size_t n = 99;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_tracker_detect(tt, small, 0, &d, &n));
    KT_ASSERT(strstr(kt_status_detail(), "640x360") != NULL);
    KT_ASSERT_OK(kt_tag_tracker_detect(tt, img, 3, &d, &n));
    KT_ASSERT(n == 0);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_tag_tracker_detect(tt, img, 3, &d, &n));
    KT_ASSERT(kt_tag_tracker_report(tt).full_frame_passes == 1);
    kt_image_destroy(small);
    kt_image_destroy(img);
    kt_tag_tracker_destroy(tt);
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

KT_TEST(truncated_and_foreign_inputs)
{
    KT_ASSERT(setup());
    kt_marker_tracks *t = NULL;
    /* An MJPG .avi cut in half: an error naming the file, no tracks, no overlay left. */
    char *buf = NULL;
    size_t len = 0;
    KT_ASSERT(read_all(paths[0], &buf, &len) && len > 1000);
    char cut[512], odir[512], opath[600];
    snprintf(cut, sizeof cut, "%s/half.avi", dir);
    snprintf(odir, sizeof odir, "%s/half_overlay", dir);
    snprintf(opath, sizeof opath, "%s/cam0_overlay.avi", odir);
    mkdir(odir, 0755);
    remove(opath);
    FILE *f = fopen(cut, "wb");
    KT_ASSERT(f && fwrite(buf, 1, len / 2, f) == len / 2);
    fclose(f);
    free(buf);
    kt_track_camera half = tcams[0];
    half.video_path = cut;
    kt_track_input in = {&half, 1, fx.ms};
    kt_tracker_options o = {0};
    o.overlay_dir = odir;
    kt_status s = kt_track_videos(&in, &o, NULL, &t, NULL);
    printf("truncated video: status %d: %s\n", (int)s, kt_status_detail());
    KT_ASSERT(s != KT_OK && t == NULL);
    KT_ASSERT(strstr(kt_status_detail(), "half.avi") != NULL);
    KT_ASSERT(!file_exists(opath));
    /* An unreadable file (not a video at all). */
    char junk[512];
    snprintf(junk, sizeof junk, "%s/junk.avi", dir);
    f = fopen(junk, "wb");
    KT_ASSERT(f && fputs("not a video\n", f) >= 0);
    fclose(f);
    half.video_path = junk;
    s = kt_track_videos(&in, NULL, NULL, &t, NULL);
    printf("unreadable video: status %d: %s\n", (int)s, kt_status_detail());
    KT_ASSERT(s != KT_OK && t == NULL && strstr(kt_status_detail(), "junk.avi"));
    /* An unknown tag family: named in the error. */
    kt_markerset *odd = NULL;
    KT_ASSERT_OK(kt_markerset_clone(fx.ms, &odd));
    snprintf(odd->family, sizeof odd->family, "%s", "tag99h99");
    kt_track_input in2 = {tcams, 1, odd};
    s = kt_track_videos(&in2, NULL, NULL, &t, NULL);
    printf("unknown family: status %d: %s\n", (int)s, kt_status_detail());
    KT_ASSERT(s != KT_OK && t == NULL && strstr(kt_status_detail(), "tag99h99"));
    kt_markerset_destroy(odd);
    /* A markerset with half of the worn tags: the others are counted and ignored. */
    kt_markerset *sub = NULL;
    KT_ASSERT_OK(kt_markerset_create(fx.ms->family, fx.ms->tag_size, &sub));
    for (size_t k = 0; k < fx.ms->tag_count; k += 2) {
        kt_markerset_tag_desc d;
        d.id = fx.ms->tags[k].id;
        d.bone = fx.ms->tags[k].bone;
        d.size = fx.ms->tags[k].size;
        d.pose = fx.ms->tags[k].pose;
        d.calibrate = 0;
        KT_ASSERT_OK(kt_markerset_add_tag(sub, &d));
    }
    kt_track_input in3 = {tcams, 1, sub};
    kt_track_report rep;
    KT_ASSERT_OK(kt_track_videos(&in3, NULL, NULL, &t, &rep));
    printf("subset markerset: %zu of %zu tags tracked, %zu detections of other ids ignored\n", t->marker_count,
           fx.ms->tag_count, rep.cameras[0].foreign_detections);
    KT_ASSERT(t->marker_count == sub->tag_count && rep.cameras[0].foreign_detections > 0);
    for (size_t k = 0; k < t->marker_count; ++k)
        KT_ASSERT(kt_markerset_find_tag(sub, t->tag_ids[k]) == (int)k);
    kt_marker_tracks_destroy(t);
    kt_track_report_free(&rep);
    kt_markerset_destroy(sub);
}

KT_TEST_MAIN(frames_are_placed_by_timestamp, three_cameras_track_within_millimetres,
             roi_tracking_matches_full_frame_and_is_faster, one_and_two_threads_give_identical_sidecars,
             one_camera_accuracy_and_two_cameras_do_better, bad_inputs_are_named, truncated_and_foreign_inputs)
