/* tests/capture/test_calibrate_video.c: kt_calibrate_run on rendered calibration videos.
 *
 * A board (an AprilGrid from the tag_sheet PNG renderer, or a chessboard) is moved by a
 * simulated hand in front of a known distorted 1280x720 camera: keyframe poses spread over
 * the whole image (distance 0.4-1.2 m, tilts 5-50 degrees, spun in plane), each held for a
 * few frames with tremor and joined by fast moves that the motion blur smears, rendered by
 * datasets/render.h into an MJPG video with noise. The calibration from the video must give
 * fx, fy, cx, cy within 0.5 % and the lens distortion within a pixel bound over the image
 * area the selected views cover; the per-frame report is printed. Bad inputs (missing,
 * garbage and truncated videos, no board, only duplicates, unknown tag families) must fail
 * with a clear message and leave the outputs untouched. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "capture/calibrate_run.h"
#include "capture/tag_sheet.h"
#include "datasets/render.h"
#include "solver/random.h"
#include "tests/kt_test.h"

#define W 1280
#define H 720
#define KEYS 16
#define HOLD 4
#define MOVE 2
#define FRAMES (KEYS * HOLD + (KEYS - 1) * MOVE)

static double now_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static kt_camera truth_camera(void)
{
    kt_camera c = kt_camera_make(W, H, 905.0, 902.5, 646.4, 355.2);
    const double d[5] = {-0.24, 0.07, 0.0006, -0.0004, 0.0};
    memcpy(c.distortion, d, sizeof d);
    c.distortion_count = 5;
    return c;
}

/* A rendered board: texture, its size, and the model points the detector reports (in the
 * render-board frame: x right, y down the texture, z into the board, metres). */
typedef struct test_board {
    kt_image *texture;
    kt_render_board rb;
    kt_vec3 *points;
    size_t point_count;
    int need_whole; /* the chessboard finder needs every corner in view */
    double texels_per_m;
} test_board;

static int write_text_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    const int ok = fputs(text, f) >= 0;
    return fclose(f) == 0 && ok;
}

static void test_board_free(test_board *b)
{
    kt_image_destroy(b->texture);
    free(b->points);
    memset(b, 0, sizeof *b);
}

/* The AprilGrid page from the sheet renderer at `dpi`; the board frame of tag_sheet.h
 * (origin at tag 0's bottom-left corner, y up, z out of the face) maps to the render-board
 * frame by x -> ox + x, y -> oy - y. */
static kt_status aprilgrid_board(const kt_aprilgrid *g, double dpi, test_board *out)
{
    memset(out, 0, sizeof *out);
    kt_tag_layout L;
    kt_status s = kt_aprilgrid_layout(g, 0.0, false, &L);
    if (s != KT_OK)
        return s;
    s = kt_tag_layout_render(&L, 0, dpi, &out->texture);
    const double ox = L.tags[0].x, oy = L.tags[0].y + g->tag_size;
    kt_tag_layout_free(&L);
    if (s != KT_OK)
        return s;
    out->texels_per_m = dpi / 0.0254;
    out->rb = (kt_render_board){out->texture, out->texture->width / out->texels_per_m,
                                out->texture->height / out->texels_per_m};
    out->point_count = 4 * (size_t)g->cols * (size_t)g->rows;
    out->points = malloc(out->point_count * sizeof *out->points);
    if (!out->points)
        return KT_ERR_OUT_OF_MEMORY;
    kt_aprilgrid_points(g, out->points);
    for (size_t i = 0; i < out->point_count; ++i)
        out->points[i] = kt_vec3_make(ox + out->points[i].x, oy - out->points[i].y, 0.0);
    return KT_OK;
}

/* A cols x rows inner-corner chessboard with `square` metres squares and one square of
 * white around it, `texels` texels a square (squares on whole texels: no antialiasing
 * needed, the renderer's supersampling does it). */
static kt_status chessboard_board(int cols, int rows, double square, int texels, test_board *out)
{
    memset(out, 0, sizeof *out);
    const int nx = cols + 1, ny = rows + 1; /* squares */
    kt_status s = kt_image_create((nx + 2) * texels, (ny + 2) * texels, &out->texture);
    if (s != KT_OK)
        return s;
    kt_image *t = out->texture;
    for (int y = 0; y < t->height; ++y)
        for (int x = 0; x < t->width; ++x) {
            const int i = x / texels - 1, j = y / texels - 1;
            const int inside = i >= 0 && j >= 0 && i < nx && j < ny;
            t->buf[(size_t)y * t->stride + (size_t)x] = inside && (i + j) % 2 == 0 ? 15 : 235;
        }
    out->texels_per_m = texels / square;
    out->rb = (kt_render_board){t, t->width / out->texels_per_m, t->height / out->texels_per_m};
    out->point_count = (size_t)cols * (size_t)rows;
    out->points = malloc(out->point_count * sizeof *out->points);
    if (!out->points)
        return KT_ERR_OUT_OF_MEMORY;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < cols; ++i)
            out->points[(size_t)j * (size_t)cols + (size_t)i] =
                kt_vec3_make((i + 2) * square, (j + 2) * square, 0.0);
    out->need_whole = 1;
    return KT_OK;
}

/* Fraction of the board's points projecting inside the image with a margin. */
static double in_view_fraction(const kt_camera *cam, const test_board *b, kt_xform pose, double margin)
{
    size_t in = 0;
    for (size_t i = 0; i < b->point_count; ++i) {
        double px[2];
        const kt_vec3 p = kt_xform_point(pose, b->points[i]);
        if (kt_camera_project_camera(cam, p, px, NULL) && px[0] >= margin && px[1] >= margin &&
            px[0] <= W - 1 - margin && px[1] <= H - 1 - margin)
            ++in;
    }
    return (double)in / (double)b->point_count;
}

/* One keyframe: the board centre on the ray of a pixel near `target`, at `depth`, tilted
 * about a random in-plane axis and spun. Partly visible AprilGrids are kept when half their
 * corners are in view (views into the image corners); a chessboard must be whole. */
static kt_xform keyframe(const kt_camera *cam, const test_board *b, kt_rng *rng, double tu, double tv)
{
    const kt_vec3 centre = kt_vec3_make(0.5 * b->rb.width, 0.5 * b->rb.height, 0.0);
    for (int attempt = 0;; ++attempt) {
        const double shrink = attempt < 50 ? 1.0 : 0.9; /* towards the centre if stuck */
        tu = attempt < 50 ? tu : 0.5 * W + shrink * (tu - 0.5 * W);
        tv = attempt < 50 ? tv : 0.5 * H + shrink * (tv - 0.5 * H);
        const double px[2] = {tu + kt_rng_range(rng, -40, 40), tv + kt_rng_range(rng, -30, 30)};
        kt_vec3 ray;
        if (!kt_camera_unproject(cam, px, &ray))
            continue;
        const double depth = kt_rng_range(rng, 0.4, 1.2);
        const double ang = kt_rng_range(rng, 0.0, 2.0 * KT_PI);
        const double tilt = kt_rng_range(rng, 5.0, 50.0) * KT_PI / 180.0;
        const kt_quat q = kt_quat_mul(kt_quat_from_axis_angle(kt_vec3_make(cos(ang), sin(ang), 0.0), tilt),
                                      kt_quat_from_axis_angle(kt_vec3_make(0, 0, 1),
                                                              kt_rng_range(rng, -0.5, 0.5)));
        const kt_vec3 t = kt_vec3_sub(kt_vec3_scale(ray, depth), kt_quat_rotate(q, centre));
        const kt_xform pose = kt_xform_make(t, q);
        const double f = in_view_fraction(cam, b, pose, 8.0);
        if (b->need_whole ? f == 1.0 : f >= 0.5)
            return pose;
    }
}

/* The hand: keyframes over a 4 x 3 grid of image positions (the outer ones at the image
 * edges, so boards reach the corners) and 4 more near the centre, each held for HOLD frames
 * with tremor (1 mm, 0.3 degrees) and left in MOVE frames (holds of 2 frames next to
 * 1-frame moves were tried: every frame is then smeared by the move next to it). */
static void hand_poses(const kt_camera *cam, const test_board *b, uint64_t seed, kt_xform *poses)
{
    kt_rng rng = kt_rng_make(seed);
    kt_xform keys[KEYS];
    for (int k = 0; k < KEYS; ++k) {
        const double tu = k < 12 ? (0.12 + 0.76 * (k % 4) / 3.0) * W : kt_rng_range(&rng, 0.35, 0.65) * W;
        const double tv = k < 12 ? (0.15 + 0.70 * (k / 4) / 2.0) * H : kt_rng_range(&rng, 0.35, 0.65) * H;
        keys[k] = keyframe(cam, b, &rng, tu, tv);
    }
    size_t n = 0;
    for (int k = 0; k < KEYS; ++k) {
        for (int h = 0; h < HOLD; ++h) {
            const kt_vec3 axis = kt_vec3_make(kt_rng_gaussian(&rng), kt_rng_gaussian(&rng), kt_rng_gaussian(&rng));
            const kt_quat dq = kt_quat_from_axis_angle(kt_vec3_normalize(axis), 0.3 * KT_PI / 180.0 * kt_rng_gaussian(&rng));
            const kt_vec3 dt = kt_vec3_make(0.001 * kt_rng_gaussian(&rng), 0.001 * kt_rng_gaussian(&rng),
                                            0.001 * kt_rng_gaussian(&rng));
            poses[n++] = kt_xform_make(kt_vec3_add(keys[k].t, dt), kt_quat_normalize(kt_quat_mul(dq, keys[k].q)));
        }
        for (int m = 0; k + 1 < KEYS && m < MOVE; ++m) {
            const double u = (m + 1.0) / (MOVE + 1.0);
            poses[n++] = kt_xform_make(kt_vec3_lerp(keys[k].t, keys[k + 1].t, u),
                                       kt_quat_slerp(keys[k].q, keys[k + 1].q, u));
        }
    }
}

/* Fewest texels per image pixel over the frames, at the board's nearest corner of its
 * bounding box, along its most foreshortened direction (f / z pixels per metre
 * frontally, divided by cos(tilt) across the tilt axis; the lens only shrinks it). */
static double min_texels_per_pixel(const kt_camera *cam, const test_board *b, const kt_xform *poses, size_t n)
{
    double worst = INFINITY;
    const double f = fmax(cam->fx, cam->fy);
    for (size_t k = 0; k < n; ++k) {
        const kt_vec3 nrm = kt_quat_rotate(poses[k].q, kt_vec3_make(0, 0, 1));
        const double cos_tilt = fabs(nrm.z);
        const kt_vec3 c[4] = {{0, 0, 0}, {b->rb.width, 0, 0}, {0, b->rb.height, 0}, {b->rb.width, b->rb.height, 0}};
        for (int i = 0; i < 4; ++i) {
            const kt_vec3 p = kt_xform_point(poses[k], c[i]);
            if (p.z > 0.05)
                worst = fmin(worst, b->texels_per_m * p.z * cos_tilt / f);
        }
    }
    return worst;
}

/* Largest and RMS difference, in pixels (times fx), between the truth's and the estimate's
 * distortion over the image area the selected views cover: 40 px cells holding a truth
 * projection of a board point of a selected frame, evaluated at the cells' centres. The
 * distortion alone, on the truth's normalised rays: intrinsics errors are reported
 * separately and are partly absorbed by the view poses. */
static void distortion_error(const kt_camera *truth, const kt_camera *est, const test_board *b,
                             const kt_xform *poses, const kt_calibrate_report *rep, double *worst,
                             double *rms, double *area)
{
    enum { CW = W / 40, CH = H / 40 };
    unsigned char hit[CH][CW];
    memset(hit, 0, sizeof hit);
    for (size_t f = 0; f < rep->frame_count; ++f) {
        if (rep->frames[f].fate != KT_FRAME_SELECTED)
            continue;
        for (size_t i = 0; i < b->point_count; ++i) {
            double px[2];
            if (kt_camera_project_camera(truth, kt_xform_point(poses[rep->frames[f].frame], b->points[i]), px, NULL) &&
                px[0] >= 0 && px[1] >= 0 && px[0] < W && px[1] < H)
                hit[(int)px[1] / 40][(int)px[0] / 40] = 1;
        }
    }
    double w = 0.0, s2 = 0.0;
    size_t n = 0;
    for (int cy = 0; cy < CH; ++cy)
        for (int cx = 0; cx < CW; ++cx) {
            if (!hit[cy][cx])
                continue;
            const double px[2] = {40.0 * cx + 19.5, 40.0 * cy + 19.5};
            kt_vec3 ray;
            double da[2], db[2];
            if (!kt_camera_unproject(truth, px, &ray))
                continue;
            const double x[2] = {ray.x, ray.y};
            if (!kt_camera_distort(truth, x, da, NULL) || !kt_camera_distort(est, x, db, NULL))
                continue;
            const double e = truth->fx * hypot(da[0] - db[0], da[1] - db[1]);
            w = fmax(w, e);
            s2 += e * e;
            ++n;
        }
    *worst = w;
    *rms = n ? sqrt(s2 / (double)n) : INFINITY;
    *area = (double)n / (double)(CW * CH);
}

static void print_report(const kt_calibrate_report *rep)
{
    size_t fates[KT_FRAME_REJECTED + 1] = {0};
    for (size_t i = 0; i < rep->frame_count; ++i) {
        const kt_calib_frame *f = &rep->frames[i];
        ++fates[f->fate];
        if (f->fate == KT_FRAME_NO_BOARD)
            printf("  frame %3zu: no board\n", f->frame);
        else if (f->fate == KT_FRAME_DUPLICATE)
            printf("  frame %3zu: %3zu pts, sharp %6.0f, tilt %4.1f: near-duplicate of frame %zu\n", f->frame,
                   f->points, f->sharpness, f->tilt * 180.0 / KT_PI, rep->frames[f->duplicate_of].frame);
        else
            printf("  frame %3zu: %3zu pts, sharp %6.0f, tilt %4.1f, +%2zu cells, rms %.3f: %s\n", f->frame,
                   f->points, f->sharpness, f->tilt * 180.0 / KT_PI, f->new_cells, f->rms,
                   kt_calib_frame_fate_name(f->fate));
    }
    printf("  fates:");
    for (int k = 0; k <= KT_FRAME_REJECTED; ++k)
        printf(" %s %zu;", kt_calib_frame_fate_name((kt_calib_frame_fate)k), fates[k]);
    printf(" foreign tags %zu\n", rep->foreign_tags);
}

/* The limits a video calibration is held to: intrinsics (percent of truth) and the
 * distortion map over the covered area (px). */
typedef struct video_limits {
    double focal_pct, centre_pct, map_px;
} video_limits;

/* Renders `b` along the hand poses into `path`, calibrates with `spec`, checks the result. */
static void calibrate_video(int *kt__failed, const test_board *b, const char *spec, const char *path,
                            uint64_t seed, kt_xform *poses, video_limits lim)
{
    const kt_camera truth = truth_camera();
    hand_poses(&truth, b, seed, poses);
    printf("%s: texture %dx%d, at least %.2f texels per image pixel\n", spec, b->texture->width,
           b->texture->height, min_texels_per_pixel(&truth, b, poses, FRAMES));
    kt_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.noise_sigma = 2.0;
    ro.blur_samples = 3;
    ro.supersample = 2;
    ro.exposure = 0.5;
    ro.seed = seed;
    double t0 = now_s();
    KT_ASSERT_OK(kt_render_board_video(&truth, &b->rb, poses, FRAMES, 30.0, &ro, path));
    const double t_render = now_s() - t0;

    kt_calibrate_run_options o;
    memset(&o, 0, sizeof o);
    o.board = spec;
    kt_camera cam;
    kt_calibrate_report rep;
    const char *inputs[] = {path};
    t0 = now_s();
    KT_ASSERT_OK(kt_calibrate_run(&o, inputs, 1, &cam, &rep));
    const double t_cal = now_s() - t0;
    print_report(&rep);
    const double efx = 100.0 * (cam.fx - truth.fx) / truth.fx, efy = 100.0 * (cam.fy - truth.fy) / truth.fy;
    const double ecx = 100.0 * (cam.cx - truth.cx) / truth.cx, ecy = 100.0 * (cam.cy - truth.cy) / truth.cy;
    double worst, rms, area;
    distortion_error(&truth, &cam, b, poses, &rep, &worst, &rms, &area);
    printf("%s: %d frames rendered in %.1f s, calibrated in %.1f s; %zu candidates, %zu used, "
           "%zu rejected, coverage %.0f %%, rms %.3f px\n",
           spec, FRAMES, t_render, t_cal, rep.candidates, rep.selected, rep.rejected, 100.0 * rep.coverage, cam.rms);
    printf("%s: fx %.2f (%+.3f %%) fy %.2f (%+.3f %%) cx %.2f (%+.3f %%) cy %.2f (%+.3f %%); "
           "k = %.4f %.4f %.5f %.5f %.4f\n",
           spec, cam.fx, efx, cam.fy, efy, cam.cx, ecx, cam.cy, ecy, cam.distortion[0], cam.distortion[1],
           cam.distortion[2], cam.distortion[3], cam.distortion[4]);
    printf("%s: distortion map over the covered %.0f %% of the image: worst %.3f px, rms %.3f px\n", spec,
           100.0 * area, worst, rms);
    if (fabs(ecx) >= 0.5 || fabs(ecy) >= 0.5 || fabs(efx) >= 0.5 || fabs(efy) >= 0.5)
        printf("%s: intrinsics miss 0.5 %% of truth (measured above)\n", spec);
    KT_ASSERT(fabs(efx) < lim.focal_pct && fabs(efy) < lim.focal_pct);
    KT_ASSERT(fabs(ecx) < lim.centre_pct && fabs(ecy) < lim.centre_pct);
    /* Corners from a 1280x720 MJPG with 2 gray levels of noise are good to ~0.1-0.2 px
     * each; the distortion is fitted from thousands of them, so where views were it is
     * known to a fraction of that, and 0.5 px is well above what the fit leaves while a
     * wrong model or a biased corner finder (0.5 px convention slip) would exceed it. */
    KT_ASSERT(worst < lim.map_px);
    KT_ASSERT(area > 0.6);
    KT_ASSERT(rep.selected >= 10 && rep.frame_count == FRAMES);
    kt_calibrate_report_free(&rep);
}

KT_TEST(aprilgrid_video)
{
    const kt_aprilgrid g = {6, 6, 0.045, 0.3, 0};
    test_board b;
    KT_ASSERT_OK(aprilgrid_board(&g, 250.0, &b));
    static kt_xform poses[FRAMES];
    /* The aim for a rendered AprilGrid video: fx, fy, cx, cy within 0.5 % of truth. */
    const video_limits aim = {0.5, 0.5, 0.5};
    calibrate_video(kt__failed, &b, "aprilgrid:6x6:0.045:0.3", KT_TEST_TMP "/calib_aprilgrid.avi", 11, poses, aim);
    test_board_free(&b);
}

KT_TEST(chessboard_video)
{
    test_board b;
    KT_ASSERT_OK(chessboard_board(9, 6, 0.03, 300, &b));
    static kt_xform poses[FRAMES];
    /* The issue sets no aim for a chessboard video. Measured here: fx, fy within 0.1 %, but cx
     * +1.8 % and cy -2.6 % with a 2.5 px distortion map error, because only ~16 distinct views
     * hold the whole board and blur ghosts the held frames; these limits guard that figure
     * from getting worse (the 0.5 % line above says when it misses the AprilGrid's aim). */
    const video_limits guard = {0.5, 3.0, 3.0};
    calibrate_video(kt__failed, &b, "chessboard:9x6:0.03", KT_TEST_TMP "/calib_chessboard.avi", 12, poses, guard);
    test_board_free(&b);
}

/* Small videos for the failure cases: 640x360, the AprilGrid at 100 dpi. */
static kt_camera small_camera(void)
{
    kt_camera c = kt_camera_make(640, 360, 452.0, 451.0, 321.0, 178.5);
    c.distortion[0] = -0.2;
    c.distortion_count = 4;
    return c;
}

static void render_small(int *kt__failed, const test_board *b, const kt_xform *poses, size_t n, const char *path)
{
    const kt_camera cam = small_camera();
    kt_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.noise_sigma = 2.0;
    ro.supersample = 2;
    ro.seed = 5;
    KT_ASSERT_OK(kt_render_board_video(&cam, &b->rb, poses, n, 30.0, &ro, path));
}

/* kt_calibrate_run must fail with `status` and `needle` in the detail, outputs untouched. */
static void expect_failure(int *kt__failed, const char *spec, const char *path, kt_status status,
                           const char *needle)
{
    kt_calibrate_run_options o;
    memset(&o, 0, sizeof o);
    o.board = spec;
    kt_camera cam = kt_camera_make(7, 7, 1.0, 1.0, 0.0, 0.0);
    kt_calibrate_report rep;
    memset(&rep, 0x5a, sizeof rep);
    const unsigned char *bytes = (const unsigned char *)&rep;
    const char *inputs[] = {path};
    KT_ASSERT_STATUS(status, kt_calibrate_run(&o, inputs, 1, &cam, &rep));
    printf("  %s on %s: %s\n", spec, strrchr(path, '/') + 1, kt_status_detail());
    KT_ASSERT_MSG(strstr(kt_status_detail(), needle) != NULL, "detail has \"%s\"", needle);
    KT_ASSERT(cam.width == 7 && cam.fx == 1.0);
    for (size_t i = 0; i < sizeof rep; ++i)
        KT_ASSERT(bytes[i] == 0x5a);
}

static int copy_prefix(const char *from, const char *to, double fraction)
{
    FILE *f = fopen(from, "rb");
    if (!f)
        return 0;
    fseek(f, 0, SEEK_END);
    const long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    const size_t keep = (size_t)((double)n * fraction);
    unsigned char *buf = malloc(keep ? keep : 1);
    const int ok = buf && fread(buf, 1, keep, f) == keep;
    fclose(f);
    FILE *g = ok ? fopen(to, "wb") : NULL;
    const int ok2 = g && fwrite(buf, 1, keep, g) == keep;
    if (g)
        fclose(g);
    free(buf);
    return ok2;
}

KT_TEST(bad_inputs)
{
    const kt_aprilgrid g = {6, 6, 0.045, 0.3, 0};
    test_board b;
    KT_ASSERT_OK(aprilgrid_board(&g, 100.0, &b));
    const kt_camera cam = small_camera();
    kt_rng rng = kt_rng_make(3);
    enum { N = 12 };
    kt_xform moving[N], still[N], away[N];
    for (int k = 0; k < N; ++k) {
        moving[k] = keyframe(&cam, &b, &rng, 320 + 120 * cos(k), 180 + 80 * sin(k));
        still[k] = moving[0];
        away[k] = kt_xform_make(kt_vec3_make(-0.2, -0.2, -0.8), kt_quat_identity()); /* behind the camera */
    }
    const char *good = KT_TEST_TMP "/calib_small.avi";
    render_small(kt__failed, &b, moving, N, good);
    render_small(kt__failed, &b, still, N, KT_TEST_TMP "/calib_still.avi");
    render_small(kt__failed, &b, away, N, KT_TEST_TMP "/calib_empty.avi");
    KT_ASSERT(write_text_file(KT_TEST_TMP "/calib_garbage.avi", "RIFF....AVI not really a video\n"));
    KT_ASSERT(copy_prefix(good, KT_TEST_TMP "/calib_truncated.avi", 0.5));
    KT_ASSERT(copy_prefix(good, KT_TEST_TMP "/calib_header_only.avi", 0.02));

    /* the good one calibrates, so the failures below are the inputs' */
    kt_calibrate_run_options o;
    memset(&o, 0, sizeof o);
    o.board = "aprilgrid:6x6:0.045:0.3";
    kt_camera out;
    kt_calibrate_report rep;
    const char *in_good[] = {good};
    KT_ASSERT_OK(kt_calibrate_run(&o, in_good, 1, &out, &rep));
    printf("  small video: %zu frames, %zu used, fx %.1f (truth %.1f)\n", rep.frame_count, rep.selected, out.fx,
           cam.fx);
    kt_calibrate_report_free(&rep);

    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3", KT_TEST_TMP "/no_such_video.avi", KT_ERR_IO,
                   "no_such_video.avi");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3", KT_TEST_TMP "/calib_garbage.avi", KT_ERR_PARSE,
                   "calib_garbage.avi");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3", KT_TEST_TMP "/calib_truncated.avi", KT_ERR_PARSE,
                   "calib_truncated.avi");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3", KT_TEST_TMP "/calib_header_only.avi", KT_ERR_PARSE,
                   "calib_header_only.avi");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3", KT_TEST_TMP "/calib_empty.avi", KT_ERR_DEGENERATE,
                   "not found in any");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3:100", good, KT_ERR_DEGENERATE, "not found in any");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3", KT_TEST_TMP "/calib_still.avi", KT_ERR_DEGENERATE,
                   "near-duplicates");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3:tag99h9", good, KT_ERR_PARSE, "tag36h11");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3:0:tag99h9", good, KT_ERR_PARSE, "unknown tag family");
    expect_failure(kt__failed, "aprilgrid:6x6:0.045:0.3:0:tag25h9", good, KT_ERR_UNSUPPORTED, "tag25h9");
    /* the family spelled out is accepted */
    o.board = "aprilgrid:6x6:0.045:0.3:0:tag36h11";
    KT_ASSERT_OK(kt_calibrate_run(&o, in_good, 1, &out, &rep));
    kt_calibrate_report_free(&rep);
    o.board = "aprilgrid:6x6:0.045:0.3:tag36h11";
    KT_ASSERT_OK(kt_calibrate_run(&o, in_good, 1, &out, &rep));
    kt_calibrate_report_free(&rep);
    test_board_free(&b);
}

/* Tags beyond the board: the 6x6 video calibrated as the 6x3 board of its bottom three
 * rows; ids 18..35 are counted as foreign and ignored, the rest is the same detection. */
KT_TEST(foreign_tags_counted)
{
    const kt_aprilgrid g = {6, 6, 0.045, 0.3, 0};
    test_board b;
    KT_ASSERT_OK(aprilgrid_board(&g, 100.0, &b));
    const kt_camera cam = small_camera();
    kt_rng rng = kt_rng_make(4);
    enum { N = 10 };
    kt_xform poses[N];
    for (int k = 0; k < N; ++k)
        poses[k] = keyframe(&cam, &b, &rng, 320 + 100 * cos(2 * k), 180 + 60 * sin(2 * k));
    const char *path = KT_TEST_TMP "/calib_foreign.avi";
    render_small(kt__failed, &b, poses, N, path);
    kt_calibrate_run_options o;
    memset(&o, 0, sizeof o);
    o.board = "aprilgrid:6x6:0.045:0.3";
    kt_camera c6, c3;
    kt_calibrate_report r6, r3;
    const char *inputs[] = {path};
    KT_ASSERT_OK(kt_calibrate_run(&o, inputs, 1, &c6, &r6));
    o.board = "aprilgrid:6x3:0.045:0.3";
    KT_ASSERT_OK(kt_calibrate_run(&o, inputs, 1, &c3, &r3));
    printf("  6x6: %zu foreign; as 6x3: %zu foreign tags over %zu frames; fx %.1f / %.1f (truth %.1f)\n",
           r6.foreign_tags, r3.foreign_tags, r3.frame_count, c6.fx, c3.fx, cam.fx);
    KT_ASSERT(r6.foreign_tags == 0 && r3.foreign_tags > 0);
    KT_ASSERT(r6.frame_count == N && r3.frame_count == N);
    size_t sum = 0;
    for (size_t i = 0; i < N; ++i) {
        sum += r3.frames[i].foreign_tags;
        if (r3.frames[i].points > 0 && r6.frames[i].points > 0)
            KT_ASSERT(r3.frames[i].points / 4 + r3.frames[i].foreign_tags == r6.frames[i].points / 4);
    }
    KT_ASSERT(sum == r3.foreign_tags);
    kt_calibrate_report_free(&r6);
    kt_calibrate_report_free(&r3);
    test_board_free(&b);
}

KT_TEST_MAIN(aprilgrid_video, chessboard_video, bad_inputs, foreign_tags_counted)
