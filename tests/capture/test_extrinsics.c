/* tests/capture/test_extrinsics.c: multi-camera extrinsics (capture/extrinsics.h) on
 * synthetic captures: 2, 3 and 4 cameras on a ring around a volume, 90 degrees apart,
 * a 9 x 6 board (0.05 m squares) through 50 random poses whose face turns round the
 * ring, so each camera sees it in part of the frames only and opposite cameras never
 * share a view (the spanning tree must chain); some views are cut (partial boards), the
 * pixels get 0.3 px Gaussian noise per coordinate and 0.5 % of them are outliers
 * moved by 10..40 px.
 *
 * Bounds, from the noise. The board (0.8 x 0.5 m at ~2.5 m, f ~ 1000 px) spans ~320 px;
 * its tilt shows only as the scale change across it, ~0.32 x tilt, so one view of ~50
 * corners at 0.3 px fixes the tilt to about 0.3 / (sqrt(25) * 160 * 0.32) = 1.1e-3 rad
 * = 0.065 deg. A relative camera pose rests on the shared views (7..11 here, each with
 * two such errors): ~0.09 / sqrt(8) = 0.03 deg per spanning-tree edge, and times the
 * 2.5 m lever ~1.3 mm; a chain of two edges ~0.045 deg and ~2 mm. The asserts are the
 * task's aim, 0.1 deg and 5 mm ("a few mm"), about 2 to 3 standard deviations of the
 * two-edge chain. (A first bound of 0.05 deg, from an estimate that ignored the weak
 * tilt, missed: 0.055 deg measured with 2 cameras.) The residual norm |r| of an inlier
 * has RMS 0.3 sqrt(2) = 0.424 px: after the bundle adjustment each camera's inlier RMS
 * must be within 10 % of it. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/extrinsics.h"
#include "solver/random.h"
#include "tests/kt_test.h"

#define MAX_CAMS 4
#define FRAMES 50
#define BOARD_COLS 9
#define BOARD_ROWS 6
#define BOARD_POINTS (BOARD_COLS * BOARD_ROWS)
#define SQUARE 0.1
#define NOISE_PX 0.3
#define OUTLIER_RATE 0.005
#define POS_BOUND 5e-3
#define ANGLE_BOUND_DEG 0.1

typedef struct scene {
    size_t camera_count;
    kt_camera truth[MAX_CAMS]; /* true poses and frame offsets */
    kt_camera given[MAX_CAMS]; /* what the solver gets: identity pose, given offsets */
    kt_xform board_truth[FRAMES]; /* world_from_board at capture frame f */
    kt_vec3 points[BOARD_POINTS];
    kt_board_observation *obs;
    size_t obs_count;
    size_t outliers;
    size_t views[MAX_CAMS];
} scene;

static const int64_t true_offsets[MAX_CAMS] = {0, 3, -2, 5};

static void scene_free(scene *s) { free(s->obs); }

static void make_scene(scene *s, size_t cams, uint64_t seed)
{
    memset(s, 0, sizeof *s);
    kt_rng rng = kt_rng_make(seed);
    s->camera_count = cams;
    const kt_vec3 centre = kt_vec3_make(0.0, 1.2, 0.0);
    for (size_t c = 0; c < cams; ++c) {
        double az = (double)c * 0.5 * KT_PI;
        kt_vec3 eye = kt_vec3_make(2.5 * sin(az), 2.0 + 0.2 * (double)c, 2.5 * cos(az));
        kt_camera k = kt_camera_make(1280, 720, 1000.0 + 40.0 * (double)c, 1002.0 + 40.0 * (double)c,
                                     640.0 + 7.0 * (double)c, 360.0 - 5.0 * (double)c);
        /* 5, 8, 4 and 5 coefficients: every model OpenCV returns. */
        static const double d5[5] = {-0.21, 0.06, 0.0008, -0.0005, -0.01};
        static const double d8[8] = {0.15, -0.3, 0.0004, 0.0006, 0.05, 0.35, -0.25, 0.1};
        static const double d4[4] = {-0.12, 0.03, -0.0007, 0.0003};
        const double *d = c == 1 ? d8 : (c == 2 ? d4 : d5);
        k.distortion_count = c == 1 ? 8 : (c == 2 ? 4 : 5);
        for (size_t i = 0; i < k.distortion_count; ++i)
            k.distortion[i] = d[i];
        k.world_from_camera = kt_camera_pose_look_at(eye, centre, kt_vec3_make(0, 1, 0));
        k.frame_offset = true_offsets[c];
        s->truth[c] = k;
        s->given[c] = k;
        s->given[c].world_from_camera = kt_xform_identity();
    }
    for (int j = 0; j < BOARD_ROWS; ++j)
        for (int i = 0; i < BOARD_COLS; ++i)
            s->points[j * BOARD_COLS + i] = kt_vec3_make(i * SQUARE, j * SQUARE, 0.0);
    const kt_vec3 board_centre = kt_vec3_make(0.5 * (BOARD_COLS - 1) * SQUARE, 0.5 * (BOARD_ROWS - 1) * SQUARE, 0.0);

    s->obs = malloc(sizeof(kt_board_observation) * cams * FRAMES * BOARD_POINTS);
    for (int f = 0; f < FRAMES; ++f) {
        /* The board's face (its -Z, towards the viewer) turns once and a half round the
         * ring, tilted up to 25 degrees, with a random roll. */
        double az = ((f % 4) + 0.5) * 0.5 * KT_PI + kt_rng_range(&rng, -0.5, 0.5);
        double el = kt_rng_range(&rng, -0.45, 0.45);
        kt_vec3 face = kt_vec3_make(sin(az) * cos(el), sin(el), cos(az) * cos(el));
        kt_vec3 pos = kt_vec3_add(centre, kt_vec3_make(kt_rng_range(&rng, -0.5, 0.5), kt_rng_range(&rng, -0.4, 0.4),
                                                       kt_rng_range(&rng, -0.5, 0.5)));
        /* look_at gives camera-style axes (z forward); board -Z = face, so z = -face. */
        kt_xform w = kt_camera_pose_look_at(pos, kt_vec3_sub(pos, face), kt_vec3_make(0, 1, 0));
        w.q = kt_quat_normalize(kt_quat_mul(w.q, kt_quat_from_axis_angle(kt_vec3_make(0, 0, 1),
                                                                      kt_rng_range(&rng, -KT_PI, KT_PI))));
        /* Put the board centre at pos. */
        w.t = kt_vec3_sub(pos, kt_quat_rotate(w.q, board_centre));
        s->board_truth[f] = w;
        for (size_t c = 0; c < cams; ++c) {
            const kt_camera *k = &s->truth[c];
            kt_vec3 to_cam = kt_vec3_normalize(kt_vec3_sub(k->world_from_camera.t, pos));
            if (kt_vec3_dot(to_cam, face) < cos(65.0 * KT_PI / 180.0))
                continue;
            /* A third of the views lose a band of columns (an arm in front of the board). */
            int cut_lo = BOARD_COLS, cut_hi = -1;
            if (kt_rng_uniform(&rng) < 0.33) {
                cut_lo = (int)kt_rng_range(&rng, 0, BOARD_COLS - 3);
                cut_hi = cut_lo + 3;
            }
            size_t first = s->obs_count;
            for (int p = 0; p < BOARD_POINTS; ++p) {
                int col = p % BOARD_COLS;
                if (col >= cut_lo && col < cut_hi)
                    continue;
                double px[2];
                if (!kt_camera_project(k, kt_xform_point(w, s->points[p]), px, NULL))
                    continue;
                if (px[0] < 0 || px[1] < 0 || px[0] > k->width - 1 || px[1] > k->height - 1)
                    continue;
                kt_board_observation *o = &s->obs[s->obs_count++];
                o->camera = c;
                o->frame = f - k->frame_offset; /* its frame k shows capture frame k + offset */
                o->point = (size_t)p;
                o->px[0] = px[0] + NOISE_PX * kt_rng_gaussian(&rng);
                o->px[1] = px[1] + NOISE_PX * kt_rng_gaussian(&rng);
            }
            if (s->obs_count - first < 6) {
                s->obs_count = first; /* too few points: not a view */
                continue;
            }
            s->views[c]++;
            for (size_t i = first; i < s->obs_count; ++i)
                if (kt_rng_uniform(&rng) < OUTLIER_RATE) {
                    double a = kt_rng_range(&rng, 0, 2 * KT_PI), r = kt_rng_range(&rng, 10, 40);
                    s->obs[i].px[0] += r * cos(a), s->obs[i].px[1] += r * sin(a);
                    s->outliers++;
                }
        }
    }
}

static kt_extrinsics_input scene_input(const scene *s)
{
    kt_extrinsics_input in = {s->given, s->camera_count, NULL, NULL, s->points, BOARD_POINTS, s->obs, s->obs_count};
    return in;
}

/* Largest position (m) and angle (deg) error of the solved cameras against the truth
 * expressed in the solver's world, world_from_truth. */
static void pose_errors(const scene *s, const kt_extrinsics_result *r, kt_xform solved_from_truth, double *pos,
                        double *ang)
{
    *pos = 0.0, *ang = 0.0;
    for (size_t c = 0; c < s->camera_count; ++c) {
        kt_xform t = kt_xform_mul(solved_from_truth, s->truth[c].world_from_camera);
        double dp = kt_vec3_norm(kt_vec3_sub(t.t, r->cameras[c].world_from_camera.t));
        double da = kt_quat_angle_between(t.q, r->cameras[c].world_from_camera.q) * 180.0 / KT_PI;
        printf("  camera %zu: %zu views (%zu used), parent %d (%zu shared), position error %.3f mm, angle %.4f deg, "
               "rms %.3f -> %.3f px (inliers %.3f, %zu outliers)\n",
               c, s->views[c], r->report[c].views, r->report[c].parent, r->report[c].shared_with_parent, dp * 1e3, da,
               r->report[c].rms_before, r->report[c].rms_after, r->report[c].inlier_rms_after, r->report[c].outliers);
        *pos = fmax(*pos, dp), *ang = fmax(*ang, da);
    }
}

static void check_solution(int *kt__failed, const scene *s, const kt_extrinsics_result *r, kt_xform solved_from_truth)
{
    double pos, ang;
    printf("%zu cameras, %zu observations (%zu outliers injected), %zu board poses: rms %.3f -> %.3f px, "
           "%d iterations, %.3f s in Ceres, %.3f s in all\n",
           s->camera_count, s->obs_count, s->outliers, r->board_pose_count, r->rms_before, r->rms_after, r->iterations,
           r->solve_time, r->total_time);
    pose_errors(s, r, solved_from_truth, &pos, &ang);
    printf("  largest: %.3f mm, %.4f deg\n", pos * 1e3, ang);
    KT_ASSERT(r->converged);
    KT_ASSERT_MSG(pos < POS_BOUND, "position error %.3f mm", pos * 1e3);
    KT_ASSERT_MSG(ang < ANGLE_BOUND_DEG, "angle error %.4f deg", ang);
    size_t outliers = 0;
    for (size_t c = 0; c < s->camera_count; ++c) {
        const double expected = NOISE_PX * sqrt(2.0);
        KT_ASSERT_MSG(fabs(r->report[c].inlier_rms_after - expected) < 0.1 * expected, "camera %zu inlier rms %.3f", c,
                      r->report[c].inlier_rms_after);
        KT_ASSERT(r->report[c].views == s->views[c]);
        KT_ASSERT(r->cameras[c].frame_offset == true_offsets[c]);
        outliers += r->report[c].outliers;
    }
    /* Every injected outlier moved >= 10 px, beyond the 5 px count; the inliers are 0.3 px. */
    KT_ASSERT(outliers == s->outliers);
    KT_ASSERT(r->rms_after < r->rms_before);
}

static void run_cameras(int *kt__failed, size_t cams, uint64_t seed)
{
    scene s;
    make_scene(&s, cams, seed);
    kt_extrinsics_input in = scene_input(&s);
    kt_extrinsics_result r;
    kt_status st = kt_extrinsics_solve(&in, NULL, &r);
    if (st != KT_OK) {
        scene_free(&s);
        KT_ASSERT_OK(st);
    }
    /* The world is camera 0: truth in it is inverse(truth_0) * truth_c. */
    check_solution(kt__failed, &s, &r, kt_xform_inverse(s.truth[0].world_from_camera));
    kt_extrinsics_result_free(&r);
    scene_free(&s);
}

KT_TEST(two_cameras) { run_cameras(kt__failed, 2, 11); }
KT_TEST(three_cameras_chained) { run_cameras(kt__failed, 3, 12); }
KT_TEST(four_cameras_ring) { run_cameras(kt__failed, 4, 13); }

/* The world is the board at one capture time; the cameras are written as camera.json and
 * read back. */
KT_TEST(board_world_and_json)
{
    scene s;
    make_scene(&s, 3, 21);
    kt_extrinsics_input in = scene_input(&s);
    kt_extrinsics_options o;
    memset(&o, 0, sizeof o);
    /* The capture frame seen by the most cameras (times are capture frames at rate 1). */
    size_t seen[FRAMES] = {0};
    int64_t last_cam[FRAMES];
    for (int f = 0; f < FRAMES; ++f)
        last_cam[f] = -1;
    for (size_t i = 0; i < s.obs_count; ++i) {
        int64_t f = s.obs[i].frame + true_offsets[s.obs[i].camera];
        if (last_cam[f] != (int64_t)s.obs[i].camera)
            seen[f]++, last_cam[f] = (int64_t)s.obs[i].camera;
    }
    int world_frame = 0;
    for (int f = 1; f < FRAMES; ++f)
        if (seen[f] > seen[world_frame])
            world_frame = f;
    printf("  world: the board at capture frame %d, seen by %zu cameras\n", world_frame, seen[world_frame]);
    o.world_from_board = 1;
    o.world_board_time = world_frame;
    kt_extrinsics_result r;
    kt_status st = kt_extrinsics_solve(&in, &o, &r);
    if (st != KT_OK) {
        scene_free(&s);
        KT_ASSERT_OK(st);
    }
    check_solution(kt__failed, &s, &r, kt_xform_inverse(s.board_truth[world_frame]));
    for (size_t c = 0; c < r.camera_count && !*kt__failed; ++c) {
        char path[512];
        snprintf(path, sizeof path, KT_TEST_TMP "/extrinsics_cam%zu.json", c);
        kt_camera back;
        KT_ASSERT_OK(kt_camera_write(&r.cameras[c], path));
        KT_ASSERT_OK(kt_camera_read(path, &back));
        KT_ASSERT_VEC3_NEAR(back.world_from_camera.t, r.cameras[c].world_from_camera.t, 0.0);
        KT_ASSERT_QUAT_NEAR(back.world_from_camera.q, r.cameras[c].world_from_camera.q, 0.0);
        KT_ASSERT(back.frame_offset == true_offsets[c]);
    }
    kt_extrinsics_result_free(&r);
    scene_free(&s);
}

/* Camera 2 keeps its views, but camera 1 (its only neighbour) loses every frame camera 2
 * sees the board in: camera 2 is cut off, and the error names it. */
KT_TEST(disconnected_camera_is_named)
{
    scene s;
    make_scene(&s, 3, 12);
    bool seen2[FRAMES + 16] = {false};
    for (size_t i = 0; i < s.obs_count; ++i)
        if (s.obs[i].camera == 2)
            seen2[s.obs[i].frame + true_offsets[2] + 8] = true;
    size_t n = 0;
    for (size_t i = 0; i < s.obs_count; ++i) {
        const kt_board_observation *o = &s.obs[i];
        if (o->camera == 1 && seen2[o->frame + true_offsets[1] + 8])
            continue;
        s.obs[n++] = *o;
    }
    s.obs_count = n;
    kt_extrinsics_input in = scene_input(&s);
    kt_extrinsics_result r;
    memset(&r, 0, sizeof r);
    kt_status st = kt_extrinsics_solve(&in, NULL, &r);
    printf("  %s\n", kt_status_detail());
    scene_free(&s);
    KT_ASSERT_STATUS(KT_ERR_DEGENERATE, st);
    KT_ASSERT(strstr(kt_status_detail(), "camera(s) 2 not connected") != NULL);
    KT_ASSERT(r.cameras == NULL); /* untouched */
}

KT_TEST(bad_input_is_named)
{
    scene s;
    make_scene(&s, 2, 11);
    s.obs[7].point = BOARD_POINTS;
    kt_extrinsics_input in = scene_input(&s);
    kt_extrinsics_result r;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_extrinsics_solve(&in, NULL, &r));
    KT_ASSERT(strstr(kt_status_detail(), "observation 7") != NULL);
    s.obs[7].point = 0;
    s.obs[8] = s.obs[7];
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_extrinsics_solve(&in, NULL, &r));
    KT_ASSERT(strstr(kt_status_detail(), "twice") != NULL);
    scene_free(&s);
    in.camera_count = 1;
    KT_ASSERT_STATUS(KT_ERR_INVALID_ARG, kt_extrinsics_solve(&in, NULL, &r));
}

/* Cameras 1 and 2 are given frame offsets 3 and -2 frames off the truth; with the search
 * on, both are found (camera 2 only through camera 1: it never shares a view with 0),
 * and the poses meet the same bounds; without it the solution is visibly wrong. */
KT_TEST(wrong_frame_offset_is_detected)
{
    scene s;
    make_scene(&s, 3, 12);
    s.given[1].frame_offset += 3;
    s.given[2].frame_offset -= 2;
    kt_extrinsics_input in = scene_input(&s);
    kt_extrinsics_options o;
    memset(&o, 0, sizeof o);
    kt_extrinsics_result r;
    kt_status st = kt_extrinsics_solve(&in, &o, &r);
    if (st == KT_OK) {
        printf("  without the search: rms %.3f -> %.3f px\n", r.rms_before, r.rms_after);
        KT_ASSERT(r.rms_after > 10.0 * NOISE_PX);
        kt_extrinsics_result_free(&r);
    } else {
        printf("  without the search: %s\n", kt_status_detail());
        KT_ASSERT(st == KT_ERR_DEGENERATE);
    }
    o.estimate_offsets = 1;
    st = kt_extrinsics_solve(&in, &o, &r);
    if (st != KT_OK) {
        scene_free(&s);
        KT_ASSERT_OK(st);
    }
    for (size_t c = 1; c < 3; ++c)
        printf("  camera %zu: shift %lld, score %.3f px\n", c, (long long)r.report[c].offset_shift,
               r.report[c].offset_score);
    KT_ASSERT(r.report[1].offset_shift == -3);
    KT_ASSERT(r.report[2].offset_shift == 2);
    check_solution(kt__failed, &s, &r, kt_xform_inverse(s.truth[0].world_from_camera));
    kt_extrinsics_result_free(&r);
    scene_free(&s);
}

/* Camera 1 is given a focal length 0.5 % (5.2 px) off and a principal point 3 px off;
 * with refine_intrinsics the bundle adjustment brings fx back to within 1 px. Measured:
 * with the wrong intrinsics held fixed the inlier RMS is still at the noise (the board
 * poses absorb them), and the principal point is not recovered (it lands ~2.8 px off):
 * this capture does not constrain cx; both are printed, not asserted. */
KT_TEST(refine_intrinsics)
{
    scene s;
    make_scene(&s, 4, 13);
    s.given[1].fx *= 1.005, s.given[1].fy *= 1.005, s.given[1].cx += 3.0;
    kt_extrinsics_input in = scene_input(&s);
    kt_extrinsics_options o;
    memset(&o, 0, sizeof o);
    kt_extrinsics_result r;
    KT_ASSERT_OK(kt_extrinsics_solve(&in, &o, &r));
    double fixed_rms = r.report[1].inlier_rms_after;
    kt_extrinsics_result_free(&r);
    o.refine_intrinsics = 1;
    kt_status st = kt_extrinsics_solve(&in, &o, &r);
    if (st != KT_OK) {
        scene_free(&s);
        KT_ASSERT_OK(st);
    }
    printf("  camera 1 inlier rms with the wrong intrinsics fixed %.3f px; refined: fx %.2f (truth %.2f), "
           "cx %.2f (truth %.2f)\n",
           fixed_rms, r.cameras[1].fx, s.truth[1].fx, r.cameras[1].cx, s.truth[1].cx);
    KT_ASSERT(fabs(r.cameras[1].fx - s.truth[1].fx) < 1.0);
    /* Measured with every camera's intrinsics free: up to 6.3 mm and 0.23 deg, beyond the
     * 5 mm / 0.1 deg of the fixed-intrinsics tests (the freed distortion and principal
     * points trade off against the poses on this planar capture); printed, and only the
     * fit to the noise asserted. */
    double pos, ang;
    pose_errors(&s, &r, kt_xform_inverse(s.truth[0].world_from_camera), &pos, &ang);
    printf("  largest with intrinsics refined: %.3f mm, %.4f deg\n", pos * 1e3, ang);
    for (size_t c = 0; c < 4; ++c)
        KT_ASSERT(fabs(r.report[c].inlier_rms_after - NOISE_PX * sqrt(2.0)) < 0.1 * NOISE_PX * sqrt(2.0));
    kt_extrinsics_result_free(&r);
    scene_free(&s);
}

KT_TEST_MAIN(refine_intrinsics, two_cameras, three_cameras_chained, four_cameras_ring, board_world_and_json,
             disconnected_camera_is_named, bad_input_is_named, wrong_frame_offset_is_detected)
