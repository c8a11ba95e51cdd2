/* tests/datasets/test_render.c: the renderer's contract: determinism, occlusion and
 * back-face culling (in the truth and in the image, checked with the real detector),
 * the capture folder's files, the rig file, bad input without partial output. */
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include "capture/video.h"
#include "core/atomic_file.h"
#include "core/config.h"
#include "tests/datasets/test_render_fixture.h"
#include "tests/kt_test.h"

static int same_file(const char *a, const char *b)
{
    char *da = NULL, *db = NULL;
    size_t na = 0, nb = 0;
    int same = kt_file_read_all(a, &da, &na) == KT_OK && kt_file_read_all(b, &db, &nb) == KT_OK && na == nb &&
               memcmp(da, db, na) == 0;
    free(da);
    free(db);
    return same;
}

static void fresh_dir(char *buf, size_t cap, const char *name)
{
    snprintf(buf, cap, "%s/render_%s", KT_TEST_TMP, name);
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "rm -rf '%s' && mkdir -p '%s'", buf, buf);
    if (system(cmd) != 0)
        buf[0] = '\0';
}

/* Files in a folder, hidden ones included. */
static int dir_entries(const char *dir)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "ls -A '%s' | wc -l", dir);
    FILE *p = popen(cmd, "r");
    int n = -1;
    if (p && fscanf(p, "%d", &n) != 1)
        n = -1;
    if (p)
        pclose(p);
    return n;
}

static kt_status small_capture_threads(const fixture *f, uint64_t seed, int threads, const char *dir)
{
    kt_render_options o = {0};
    o.seed = seed;
    o.threads = threads;
    o.noise_sigma = 2.0;
    o.blur_samples = 2;
    return kt_render_capture(f->motion, f->ms, f->cams, f->cam_count, &o, dir);
}

static kt_status small_capture(const fixture *f, uint64_t seed, const char *dir)
{
    return small_capture_threads(f, seed, 0, dir);
}

KT_TEST(capture_is_deterministic_per_seed_and_writes_every_file)
{
    fixture f;
    KT_ASSERT(fixture_make(&f, 0.3, 2, 2.6, 320, 240));
    char a[512], b[512], c[512], pa[600], pb[600];
    fresh_dir(a, sizeof a, "seed_a");
    fresh_dir(b, sizeof b, "seed_b");
    fresh_dir(c, sizeof c, "seed_c");
    double t0 = fixture_now();
    KT_ASSERT_OK(small_capture(&f, 7, a));
    printf("capture of 2 x %zu frames at 320x240: %.2f s\n", (size_t)(0.3 * 30) + 1, fixture_now() - t0);
    KT_ASSERT_OK(small_capture(&f, 7, b));
    KT_ASSERT_OK(small_capture(&f, 8, c));
    static const char *const files[] = {"cam0.avi", "cam1.avi", "cam0.json", "cam1.json", "truth.json", "actor.bvh"};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; ++i) {
        snprintf(pa, sizeof pa, "%s/%s", a, files[i]);
        snprintf(pb, sizeof pb, "%s/%s", b, files[i]);
        KT_ASSERT_MSG(same_file(pa, pb), "%s differs between two renders with one seed", files[i]);
    }
    KT_ASSERT(dir_entries(a) == 6); /* no temporaries left */
    snprintf(pa, sizeof pa, "%s/cam0.avi", a);
    snprintf(pb, sizeof pb, "%s/cam0.avi", c);
    KT_ASSERT(!same_file(pa, pb));
    /* The video has the scene's frames; the camera reads back; the truth parses. */
    kt_video_reader *r = NULL;
    KT_ASSERT_OK(kt_video_open(pa, &r));
    kt_video_info in = kt_video_reader_info(r);
    kt_video_close(r);
    KT_ASSERT(in.width == 320 && in.height == 240 && in.frame_count == 10);
    KT_ASSERT_NEAR(in.frame_rate, 30.0, 1e-9);
    kt_camera cam;
    snprintf(pa, sizeof pa, "%s/cam1.json", a);
    KT_ASSERT_OK(kt_camera_read(pa, &cam));
    KT_ASSERT_NEAR(cam.fx, f.cams[1].fx, 1e-12);
    kt_config *cfg = NULL;
    snprintf(pa, sizeof pa, "%s/truth.json", a);
    KT_ASSERT_OK(kt_config_load(pa, &cfg));
    const json_t *frames = json_object_get(kt_config_root(cfg), "frames");
    KT_ASSERT(json_array_size(frames) == 10);
    const json_t *cams = json_object_get(json_array_get(frames, 0), "cameras");
    KT_ASSERT(json_array_size(cams) == 2 && json_array_size(json_array_get(cams, 0)) == f.ms->tag_count);
    kt_config_destroy(cfg);
    fixture_free(&f);
}

/* Cameras render in parallel (thread i: cameras i, i + T, ...), each thread with its own
 * scratch; every file must be the same for 1, 2 and 3 threads over 3 cameras (2 threads:
 * one renders two cameras, so a frame's cameras finish in different orders). */
KT_TEST(capture_files_are_the_same_for_any_thread_count)
{
    fixture f;
    KT_ASSERT(fixture_make(&f, 0.3, 3, 2.6, 320, 240));
    char dirs[3][512];
    const int threads[3] = {1, 2, 3};
    for (int i = 0; i < 3; ++i) {
        char name[32];
        snprintf(name, sizeof name, "threads_%d", threads[i]);
        fresh_dir(dirs[i], sizeof dirs[i], name);
        double t0 = fixture_now();
        KT_ASSERT_OK(small_capture_threads(&f, 7, threads[i], dirs[i]));
        printf("3 cameras x 10 frames at 320x240 on %d thread(s): %.2f s wall\n", threads[i], fixture_now() - t0);
    }
    static const char *const files[] = {"cam0.avi", "cam1.avi", "cam2.avi", "truth.json"};
    for (int i = 1; i < 3; ++i)
        for (size_t k = 0; k < sizeof files / sizeof files[0]; ++k) {
            char pa[600], pb[600];
            snprintf(pa, sizeof pa, "%s/%s", dirs[0], files[k]);
            snprintf(pb, sizeof pb, "%s/%s", dirs[i], files[k]);
            KT_ASSERT_MSG(same_file(pa, pb), "%s differs between 1 and %d threads", files[k], threads[i]);
        }
    kt_render_options o = {0};
    o.threads = -1;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_capture(f.motion, f.ms, f.cams, f.cam_count, &o, dirs[0]));
    fixture_free(&f);
}

/* A hand-made skeleton: a vertical bone carrying three tags (front, side, back) and a
 * second bone 0.3 m in front of the first, in front of the front tag. */
static kt_status blocker_scene(kt_motion **motion, kt_markerset **ms)
{
    kt_joint_desc j[4];
    memset(j, 0, sizeof j);
    j[0].name = "root";
    j[0].type = KT_JOINT_FREE;
    j[0].rest = kt_xform_make(kt_vec3_make(0, 1.0, 0), kt_quat_identity());
    j[1].name = "root_end";
    j[1].parent = "root";
    j[1].rest = kt_xform_make(kt_vec3_make(0, 0.4, 0), kt_quat_identity());
    j[2].name = "arm";
    j[2].parent = "root";
    j[2].rest = kt_xform_make(kt_vec3_make(0, 0, 0.3), kt_quat_identity());
    j[3].name = "arm_end";
    j[3].parent = "arm";
    j[3].rest = kt_xform_make(kt_vec3_make(0, 0.4, 0), kt_quat_identity());
    kt_skeleton_desc d = {j, 4};
    kt_skeleton *skel = NULL;
    kt_status s = kt_skeleton_create(&d, &skel);
    if (s != KT_OK)
        return s;
    s = kt_motion_create(skel, 30.0, 1, motion);
    kt_skeleton_destroy(skel);
    if (s != KT_OK || (s = kt_markerset_create("tag36h11", 0.06, ms)) != KT_OK)
        return s;
    kt_markerset_tag_desc t = {0, "root", 0.0, kt_xform_make(kt_vec3_make(0, 0.2, 0.06), kt_quat_identity()), 0};
    kt_markerset_add_tag(*ms, &t);
    t.id = 1;
    t.pose.t = kt_vec3_make(0.25, 0.2, 0.0);
    kt_markerset_add_tag(*ms, &t);
    t.id = 2;
    t.pose = kt_xform_make(kt_vec3_make(0, 0.2, -0.06), kt_quat_from_axis_angle(kt_vec3_make(0, 1, 0), 3.14159265358979));
    return kt_markerset_add_tag(*ms, &t);
}

KT_TEST(occluded_and_back_facing_tags_are_hidden_in_truth_and_image)
{
    kt_motion *m = NULL;
    kt_markerset *ms = NULL;
    KT_ASSERT_OK(blocker_scene(&m, &ms));
    kt_camera cam = kt_camera_make(640, 480, 800, 800, 319.5, 239.5);
    cam.world_from_camera = kt_camera_pose_look_at(kt_vec3_make(0.1, 1.2, 1.2), kt_vec3_make(0.1, 1.2, 0),
                                                   kt_vec3_make(0, 1, 0));
    kt_render_scene *s = NULL;
    KT_ASSERT_OK(kt_render_scene_create(m, ms, &cam, 1, NULL, &s));
    kt_render_tag_truth tr[3];
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(640, 480, &img));
    KT_ASSERT_OK(kt_render_scene_frame(s, 0, 0, img, tr));
    printf("blocker: tag 0 unoccluded %.2f, tag 1 %.2f (%.0f px), tag 2 facing %d\n", tr[0].unoccluded,
           tr[1].unoccluded, tr[1].size_px, tr[2].facing);
    KT_ASSERT(tr[0].facing && tr[0].in_image && tr[0].unoccluded < 0.5 && !tr[0].visible);
    KT_ASSERT(tr[1].visible && tr[1].unoccluded == 1.0);
    KT_ASSERT(!tr[2].facing && !tr[2].visible);
    kt_tag_detector *det = NULL;
    KT_ASSERT_OK(kt_tag_detector_create(NULL, &det));
    kt_tag_detection *d = NULL;
    size_t n = 0;
    KT_ASSERT_OK(kt_tag_detector_detect(det, img, &d, &n));
    KT_ASSERT_MSG(n == 1 && d[0].id == 1, "%zu detections, first id %d", n, n ? d[0].id : -1);
    kt_tag_detector_destroy(det);
    kt_image_destroy(img);
    kt_render_scene_destroy(s);
    kt_motion_destroy(m);
    kt_markerset_destroy(ms);
}

KT_TEST(humanoid_back_tags_are_hidden_from_the_front)
{
    fixture f;
    KT_ASSERT(fixture_make(&f, 0.2, 1, 2.5, 640, 480));
    kt_render_rig_options ro = {0};
    ro.width = 640;
    ro.height = 480;
    ro.radius = 2.5;
    ro.start_deg = 0.0; /* straight in front of the actor, who faces +Z */
    kt_vec3 hips = fixture_hips(f.motion, 0.0);
    ro.target = kt_vec3_make(hips.x, 1.0, hips.z);
    KT_ASSERT_OK(kt_render_rig_default(1, &ro, f.cams));
    kt_render_scene *s = NULL;
    KT_ASSERT_OK(kt_render_scene_create(f.motion, f.ms, f.cams, 1, NULL, &s));
    kt_render_tag_truth tr[KT_SAMPLE_MARKERSET_TAG_COUNT];
    KT_ASSERT_OK(kt_render_scene_truth(s, 0, 0, tr));
    /* Ids 4/5: chest front and back; 2/3: navel and lumbar (sample_markerset.c). */
    KT_ASSERT(tr[4].id == 4 && tr[4].visible);
    KT_ASSERT(tr[2].visible);
    KT_ASSERT(tr[5].id == 5 && !tr[5].facing && !tr[5].visible);
    KT_ASSERT(!tr[3].visible);
    kt_render_scene_destroy(s);
    fixture_free(&f);
}

KT_TEST(bad_input_fails_clearly_without_output)
{
    fixture f;
    KT_ASSERT(fixture_make(&f, 0.2, 1, 2.5, 320, 240));
    char dir[512];
    fresh_dir(dir, sizeof dir, "bad");
    KT_ASSERT(dir[0]);
    /* A markerset bone the skeleton lacks. */
    kt_markerset *ms = NULL;
    KT_ASSERT_OK(kt_markerset_clone(f.ms, &ms));
    snprintf(ms->tags[3].bone, sizeof ms->tags[3].bone, "tail");
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_capture(f.motion, ms, f.cams, 1, NULL, dir));
    KT_ASSERT_MSG(strstr(kt_status_detail(), "tail") != NULL, "%s", kt_status_detail());
    kt_markerset_destroy(ms);
    /* A camera of size 0. */
    kt_camera bad = f.cams[0];
    bad.width = 0;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_capture(f.motion, f.ms, &bad, 1, NULL, dir));
    KT_ASSERT(strstr(kt_status_detail(), "camera 0") != NULL);
    KT_ASSERT(dir_entries(dir) == 0);
    /* Output folders that are missing or not folders. */
    char missing[600];
    snprintf(missing, sizeof missing, "%s/no/such/folder", dir);
    KT_ASSERT_STATUS(KT_ERR_IO, kt_render_capture(f.motion, f.ms, f.cams, 1, NULL, missing));
    KT_ASSERT(strstr(kt_status_detail(), "no/such/folder") != NULL);
    char file[600];
    snprintf(file, sizeof file, "%s/a_file", dir);
    KT_ASSERT_OK(kt_file_write_atomic(file, "x", 1));
    KT_ASSERT_STATUS(KT_ERR_IO, kt_render_capture(f.motion, f.ms, f.cams, 1, NULL, file));
    KT_ASSERT(dir_entries(dir) == 1);
    /* Options out of range. */
    kt_render_options o = {0};
    o.noise_sigma = -1.0;
    kt_render_scene *s = NULL;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_scene_create(f.motion, f.ms, f.cams, 1, &o, &s));
    KT_ASSERT(s == NULL);
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_scene_create(f.motion, f.ms, f.cams, 0, NULL, &s));
    /* An image of the wrong size for the camera. */
    KT_ASSERT_OK(kt_render_scene_create(f.motion, f.ms, f.cams, 1, NULL, &s));
    kt_image *img = NULL;
    KT_ASSERT_OK(kt_image_create(100, 100, &img));
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_scene_frame(s, 0, 0, img, NULL));
    kt_image_destroy(img);
    kt_render_scene_destroy(s);
    fixture_free(&f);
}

KT_TEST(rig_default_and_file_round_trip)
{
    kt_camera cams[8], back[8];
    KT_ASSERT_OK(kt_render_rig_default(4, NULL, cams));
    for (int i = 0; i < 4; ++i) {
        KT_ASSERT_OK(kt_camera_validate(&cams[i]));
        /* Every camera sees the target at the image centre. */
        double px[2];
        KT_ASSERT(kt_camera_project(&cams[i], kt_vec3_make(0, 0.95, 0), px, NULL));
        KT_ASSERT_NEAR(px[0], 639.5, 1e-6);
        KT_ASSERT_NEAR(px[1], 359.5, 1e-6);
        KT_ASSERT_NEAR(kt_vec3_norm(kt_vec3_sub(cams[i].world_from_camera.t, kt_vec3_make(0, 0.95, 0))),
                       sqrt(3.5 * 3.5 + 0.45 * 0.45), 1e-9);
    }
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_render_rig_default(9, NULL, cams));
    char dir[512], path[600];
    fresh_dir(dir, sizeof dir, "rig");
    snprintf(path, sizeof path, "%s/rig.json", dir);
    KT_ASSERT_OK(kt_render_rig_write(path, cams, 4));
    size_t n = 0;
    KT_ASSERT_OK(kt_render_rig_read(path, back, 8, &n));
    KT_ASSERT(n == 4);
    for (int i = 0; i < 4; ++i) {
        KT_ASSERT_VEC3_NEAR(back[i].world_from_camera.t, cams[i].world_from_camera.t, 0.0);
        KT_ASSERT_NEAR(back[i].distortion[0], cams[i].distortion[0], 0.0);
    }
    /* Errors point into the rig file. */
    static const char bad_rig[] = "{\n  \"cameras\": [\"cam0.json\",\n    \"missing.json\"]\n}\n";
    KT_ASSERT_OK(kt_file_write_atomic(path, bad_rig, sizeof bad_rig - 1));
    KT_ASSERT_STATUS(KT_ERR_IO, kt_render_rig_read(path, back, 8, &n));
    KT_ASSERT_MSG(strstr(kt_status_detail(), "rig.json:3:5") != NULL, "%s", kt_status_detail());
    static const char bad_key[] = "{\"cams\": []}";
    KT_ASSERT_OK(kt_file_write_atomic(path, bad_key, sizeof bad_key - 1));
    KT_ASSERT_STATUS(KT_ERR_PARSE, kt_render_rig_read(path, back, 8, &n));
    KT_ASSERT(strstr(kt_status_detail(), "rig.json:1:2") != NULL);
}

KT_TEST_MAIN(capture_is_deterministic_per_seed_and_writes_every_file, capture_files_are_the_same_for_any_thread_count,
             occluded_and_back_facing_tags_are_hidden_in_truth_and_image, humanoid_back_tags_are_hidden_from_the_front,
             bad_input_fails_clearly_without_output, rig_default_and_file_round_trip)
